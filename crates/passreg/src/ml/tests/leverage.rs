//! The rows' leverages at an estimate with a motion model (math.md §11, "Leverages",
//! `ml/motion/leverage.rs`): against their definition `h_j = ∂ŷ_j/∂z_j` (the fitted
//! bearing's derivative by its own measurement, by re-estimating with one bearing moved),
//! and their sum, the number of unknowns, for CV and known tracks; without being asked for
//! only NCV computes them.

use super::motion_reference::*;
use super::*;
use crate::motion::{KnownPoint, KnownTracks, Motion, MotionConfig, TimeKey};

/// `m` with row `row`'s azimuth moved by `by` radians (every other row as it is).
fn moved(m: &Measurements, row: usize, by: f64) -> Measurements {
    let u = m.offsets().partition_point(|&o| o <= row) - 1;
    let sensor = m.sensor_indices()[row] as usize;
    m.mapped(|v, i, z| if (v, i) == (u, sensor) { z + by } else { z })
}

/// Two CV targets seen asynchronously by the paper's sensors, with B's clock 0.4 s off,
/// at a twentieth of the sensors' noise (so that the Gauss–Newton leverage is the
/// derivative of the nonlinear fit to well within the tolerance).
fn fixture() -> (Vec<Sensor>, Measurements) {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 30.0, 0.0, -0.5);
    let b = straight(50.0, -50.0, 0.3, 0.2);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 240.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0, 0.4, 0.0],
        0.05,
        3,
    );
    (sensors, m)
}

/// The leverage of a few rows against `1 − ∂r_j/∂z_j` by a central difference of the
/// estimate (to 1 %; measured: 0.1 % at most).
fn assert_leverages_are_derivatives(sensors: &[Sensor], m: &Measurements, cfg: MotionConfig) {
    let e = estimate_with(m, sensors, cfg.clone());
    let h = &motion_details(&e).leverage;
    assert_eq!(h.len(), m.len());
    let eps = 1e-4;
    for row in [0, m.len() / 3, m.len() / 2, m.len() - 1] {
        let r = |by: f64| {
            let e = estimate_with(&moved(m, row, by), sensors, cfg.clone());
            assert!(e.converged());
            motion_details(&e).residual_rad[row]
        };
        // ŷ_j = z_j − r_j, so h_j = 1 − ∂r_j/∂z_j.
        let fd = 1.0 - (r(eps) - r(-eps)) / (2.0 * eps);
        println!(
            "{:?} row {row}: leverage {:.6} against {:.6}",
            cfg.motion, h[row], fd
        );
        assert!(
            (h[row] - fd).abs() < 0.01 * fd,
            "row {row}: {} vs {fd}",
            h[row]
        );
    }
}

/// CV with clock offsets, and NCV.
#[test]
fn leverages_are_the_fit_s_derivative_by_its_own_bearing() {
    let (sensors, m) = fixture();
    let cv = MotionConfig {
        motion: Motion::Cv,
        estimate_time_offsets: true,
        leverages: true,
        ..Default::default()
    };
    assert_leverages_are_derivatives(&sensors, &m, cv);
    let ncv = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1e-4,
        ..Default::default()
    };
    assert_leverages_are_derivatives(&sensors, &m, ncv);
}

/// Uncertain known positions (a nuisance per unit with its prior).
#[test]
fn leverages_of_uncertain_known_positions_are_derivatives() {
    let (sensors, m) = fixture();
    let a = straight(130.0, 30.0, 0.0, -0.5);
    let points = (0..m.n_units())
        .filter(|&u| m.target_label(m.unit_keys()[u]) == "a")
        .map(|u| {
            let p = a(m.unit_time_s(u, 1.0));
            KnownPoint {
                target: "a".into(),
                at: TimeKey::Time(m.unit_timestamp(u).unwrap()),
                x: p.x,
                y: p.y,
                std: Some((0.3, 0.5)),
            }
        })
        .collect();
    let only_a = m.filtered(|u, _| m.target_label(m.unit_keys()[u]) == "a");
    let cfg = MotionConfig {
        known_tracks: Some(KnownTracks { points }),
        leverages: true,
        ..Default::default()
    };
    assert_leverages_are_derivatives(&sensors, &only_a, cfg);
}

/// With CV (and with clock offsets) and no bias prior the leverages add up to the number
/// of unknowns, `4 · targets + n + offsets`; NCV's add up to less than its states' count
/// (its prior takes the rest) and more than CV's.
#[test]
fn cv_leverages_add_up_to_the_unknowns() {
    let (sensors, m) = fixture();
    for offsets in [false, true] {
        let e = estimate_with(
            &m,
            &sensors,
            MotionConfig {
                motion: Motion::Cv,
                estimate_time_offsets: offsets,
                leverages: true,
                ..Default::default()
            },
        );
        let sum: f64 = motion_details(&e).leverage.iter().sum();
        let unknowns = 4 * 2 + 3 + if offsets { 2 } else { 0 };
        assert!((sum - unknowns as f64).abs() < 1e-8, "{sum} vs {unknowns}");
    }
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Ncv,
            process_noise: 1e-4,
            ..Default::default()
        },
    );
    let d = motion_details(&e);
    let sum: f64 = d.leverage.iter().sum();
    let cv = MotionConfig {
        motion: Motion::Cv,
        ..Default::default()
    };
    let cv = estimate_with(&m, &sensors, cv);
    assert!(motion_details(&cv).leverage.is_empty());
    let states: usize = d.ncv_states.iter().map(Vec::len).sum();
    println!("NCV: leverages add up to {sum:.3} over {states} states");
    assert!(
        sum > 4.0 * 2.0 + 3.0 && sum < (4 * states + 3) as f64,
        "{sum}"
    );
    assert!(d.leverage.iter().all(|&h| (0.0..=1.0).contains(&h)));
}

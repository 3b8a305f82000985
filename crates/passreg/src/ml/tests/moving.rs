//! Exact ML with a moving sensor (math.md §19): each measurement's bearing line starts at
//! its station, its bias is its sensor's.

use super::*;
use crate::platform::{Fix, Place, Track};
use crate::simulation::simulate_trajectory_moving;

/// The paper's sensors and track, with C on a platform that steams east from 60 km west of
/// its file position to 60 km east of it over the 100 scans.
pub(super) fn moving_paper(noise: f64, seed: u64) -> (Vec<Sensor>, Measurements) {
    let s = paper_sensors();
    let c = s[2].position;
    let fix = |at: i64, dx: f64| Fix {
        at,
        place: Place::Planar(c + Point::new(dx, 0.0)),
        heading_rad: None,
    };
    let track = Track::new(vec![fix(1, -60.0), fix(100, 60.0)]).unwrap();
    let truth = paper_truth();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let platforms = [None, None, Some(track)];
    let m = simulate_trajectory_moving(&s, &platforms, &truth, noise, &mut rng, |_, _, _| true)
        .unwrap();
    (s, m)
}

/// The paper's track as a trajectory.
fn paper_truth() -> Trajectory {
    Trajectory {
        points: paper_targets()
            .into_iter()
            .map(|(target, scan, position)| TrajectoryPoint {
                target,
                scan,
                position,
            })
            .collect(),
    }
}

/// `m` read as if no sensor moved: every bearing from its sensor-file position.
fn without_stations(m: &Measurements) -> Measurements {
    let records: Vec<Record> = m
        .units()
        .flat_map(|u| {
            let target = m.target_label(u.key).to_owned();
            u.sensors
                .iter()
                .zip(u.azimuth_rad)
                .map(move |(&i, &z)| Record {
                    target: target.clone(),
                    scan: u.key.scan,
                    sensor: i as usize,
                    azimuth_rad: z,
                })
        })
        .collect();
    let flat = Measurements::from_records(m.n_sensors(), &records).unwrap();
    assert!(!flat.has_stations());
    flat
}

#[test]
fn noise_free_moving_sensor_recovers_truth() {
    let (s, m) = moving_paper(0.0, 1);
    assert!(m.has_stations() && m.stations().len() == 100);
    let e = MlEstimator::new().estimate(&s, &m).unwrap();
    assert!(e.converged());
    assert!(
        (&e.bias_rad - true_bias(&s)).amax() < 1e-9,
        "{}",
        e.bias_rad
    );
    for (u, x) in e.positions.iter().enumerate() {
        assert!((x.unwrap() - paper_point(u as i64 + 1)).norm() < 1e-6);
    }
}

/// Over random seeds the estimate is the dense reference's optimum (which reads each
/// bearing from its station), with its covariance; reading C as fixed at its file position
/// instead gives biases many standard deviations off.
#[test]
fn moving_sensor_matches_dense_reference() {
    let mut worst = 0.0_f64;
    // PASSREG_MOVING_CASES seeds (default 3).
    let seeds: u64 = count_from_env("PASSREG_MOVING_CASES", 3);
    for seed in 1..=seeds {
        let (s, m) = moving_paper(1.0, seed);
        let e = MlEstimator::new().estimate(&s, &m).unwrap();
        assert!(e.converged(), "seed {seed}");
        let start: Vec<Point> = (1..=100).map(paper_point).collect();
        let (b, cov) = dense_newton(&s, &m, &start, &true_bias(&s));
        worst = worst.max((&e.bias_rad - &b).amax().to_degrees());
        // Within a few of the solver's step tolerance (1e-11 rad = 5.7e-10°): over 40 seeds
        // the largest difference is 1.5e-9° (seed 15).
        assert!(
            (&e.bias_rad - &b).amax() < 1e-8f64.to_radians(),
            "seed {seed}: {} vs {}",
            e.bias_rad,
            b
        );
        for i in 0..3 {
            let (a, r) = (e.covariance_rad2[(i, i)], cov[(i, i)]);
            assert!((a - r).abs() < 1e-6 * r, "{a} vs {r}");
        }
        let std = e.std_rad();
        let flat = without_stations(&m);
        let wrong = MlEstimator::new().estimate(&s, &flat).unwrap();
        let off = (0..3)
            .map(|i| ((wrong.bias_rad[i] - s[i].bias_rad.unwrap()) / std[i]).abs())
            .fold(0.0, f64::max);
        assert!(off > 5.0, "seed {seed}: read as fixed, only {off:.1} σ off");
    }
    println!("a moving sensor, exact ML vs the dense reference over {seeds} seeds: {worst:.2e}°");
}

/// The bound with the measured (moving) pairs is `J_β⁻¹` at the truth: on noise-free data
/// exact ML's covariance, which is its information at its (true) positions.
#[test]
fn bound_of_a_moving_sensor_is_the_information_at_the_truth() {
    let (s, m) = moving_paper(0.0, 1);
    let e = MlEstimator::new().estimate(&s, &m).unwrap();
    let truth = paper_truth();
    let options = crate::bound::BoundOptions {
        measured: Some(&m),
        ..Default::default()
    };
    let b = crate::bound::bound(&s, &truth, &options).unwrap().crlb;
    for i in 0..3 {
        let (a, r) = (e.covariance_rad2[(i, i)], b.covariance_rad2[(i, i)]);
        assert!((a - r).abs() < 1e-7 * r, "{i}: {a} vs {r}");
    }
    // The fixed reading's bound differs: the stations matter to it.
    let fixed = without_stations(&m);
    let options = crate::bound::BoundOptions {
        measured: Some(&fixed),
        ..Default::default()
    };
    let other = crate::bound::bound(&s, &truth, &options).unwrap().crlb;
    assert!((other.std_rad[2] / b.std_rad[2] - 1.0).abs() > 0.01);
}

/// The diagnostics read each bearing from its station: on a right answer the χ² is
/// plausible and nothing is warned of; the exact-ML shortcut (its own positions and
/// information) equals the re-fit (the path of the MLRs), and the robust ML lands within
/// its noise of exact ML.
#[test]
fn diagnostics_and_robust_read_the_stations() {
    use crate::diagnostics::{DiagnosticsOptions, analyse};
    for seed in 1..4 {
        let (s, m) = moving_paper(1.0, seed);
        let e = MlEstimator::new().estimate(&s, &m).unwrap();
        let a = analyse(&s, &m, &e, &DiagnosticsOptions::default());
        let d = &a.diagnostics;
        assert!(d.warnings.is_empty(), "seed {seed}: {:?}", d.warnings);
        assert!(d.chi2_p_value.unwrap() > 1e-3);
        assert!((d.cost - e.cost.unwrap()).abs() < 1e-6 * d.cost);
        // The re-fit path: a robust weighting of 1 everywhere forces it.
        let refit = analyse(
            &s,
            &m,
            &e,
            &DiagnosticsOptions {
                weights: Some(vec![1.0; m.len()]),
                ..Default::default()
            },
        );
        assert!((refit.diagnostics.cost - d.cost).abs() < 1e-6 * d.cost);
        let (c0, c1) = (
            d.condition_number.unwrap(),
            refit.diagnostics.condition_number.unwrap(),
        );
        assert!((c0 - c1).abs() < 1e-6 * c0, "{c0} vs {c1}");
        for (x, y) in a.residual_rad.iter().zip(&refit.residual_rad) {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
        let std = e.std_rad();
        let robust = crate::robust::Robust::new(MlEstimator::new())
            .estimate(&s, &m)
            .unwrap();
        for i in 0..3 {
            let dr = (robust.bias_rad[i] - e.bias_rad[i]).abs();
            assert!(
                dr < 0.5 * std[i],
                "seed {seed} robust {i}: {dr:e} vs σ {:e}",
                std[i]
            );
        }
    }
}

/// MLR and the modified MLR triangulate from the stations: noise-free they find the
/// truth (read at the file position they cannot), and with noise they stay within their
/// noise of it.
#[test]
fn mlrs_triangulate_from_the_stations() {
    for variant in [
        crate::mlr::MlrConfig::mlr(),
        crate::mlr::MlrConfig::modified(),
    ] {
        let est = variant
            .epsilon_rad(1e-12)
            .max_iterations(500)
            .check()
            .unwrap();
        let (s, m) = moving_paper(0.0, 1);
        let e = est.estimate(&s, &m).unwrap();
        assert!(
            (&e.bias_rad - true_bias(&s)).amax() < 1e-8,
            "{}",
            e.bias_rad
        );
        for seed in 1..4 {
            let (s, m) = moving_paper(1.0, seed);
            let e = est.estimate(&s, &m).unwrap();
            let std = e.std_rad();
            for i in 0..3 {
                let d = (e.bias_rad[i] - s[i].bias_rad.unwrap()).abs();
                assert!(d < 4.0 * std[i], "seed {seed} {i}: {d:e} vs σ {:e}", std[i]);
            }
        }
    }
}

/// The built-in `coastal_ship`: a geodetic field, the ship's stations on its track with
/// its heading, a beacon's bearings; exact ML (the beacon's units left out here) is within
/// its noise of the truth, and reading the ship at its sensor-file position is not.
#[test]
fn coastal_ship_registers_the_ship() {
    let sc = crate::scenario::load_scenario("coastal_ship").unwrap();
    assert_eq!(sc.beacons.len(), 1);
    let light = sc.targets.iter().position(|t| t.id == "LIGHT").unwrap() as u32;
    for seed in 1..4 {
        let sim = crate::simulation::simulate(&sc, &mut crate::simulation::run_rng(seed, 0));
        let m = &sim.measurements;
        assert!(m.has_stations());
        assert!(
            m.stations()
                .iter()
                .all(|s| s.heading_rad.is_some() && s.geodetic.is_some())
        );
        let keys = m.unit_keys();
        let targets = m.filtered(|u, _| keys[u].target != light);
        let e = MlEstimator::new().estimate(&sim.sensors, &targets).unwrap();
        assert!(e.converged(), "seed {seed}");
        let std = e.std_rad();
        for i in 0..3 {
            let d = (e.bias_rad[i] - sim.sensors[i].bias_rad.unwrap()).abs();
            assert!(d < 4.0 * std[i], "seed {seed} {i}: {d:e} vs σ {:e}", std[i]);
        }
        let fixed = without_stations(&targets);
        if let Ok(w) = MlEstimator::new().estimate(&sim.sensors, &fixed) {
            let off = (0..3)
                .map(|i| ((w.bias_rad[i] - sim.sensors[i].bias_rad.unwrap()) / std[i]).abs())
                .fold(0.0, f64::max);
            assert!(
                off > 5.0,
                "seed {seed}: the ship read as fixed is only {off:.1} σ off"
            );
        }
    }
}

/// A moving sensor of a scenario measures only on its track: before its first scan and
/// after its last it takes no bearing (not one from its sensor-file position).
#[test]
fn a_scenario_sensor_measures_only_on_its_track() {
    let text = r#"
[[sensors]]
id = "A"
x = 0.0
y = 0.0
sigma_deg = 1.0
[[sensors]]
id = "B"
x = 50.0
y = 0.0
sigma_deg = 1.0
[[sensors]]
id = "SHIP"
sigma_deg = 1.0
track = { kind = "table", first_scan = 5, positions = [[20.0, -30.0], [22.0, -30.0], [24.0, -30.0]] }
[[targets]]
kind = "parametric"
scans = 10
x = { offset = 10.0, rate = 2.0 }
y = { offset = 40.0 }
"#;
    let sc = crate::scenario::Scenario::from_toml_str(text, "t.toml", "t").unwrap();
    let m = crate::simulation::simulate_measurements(&sc, &mut crate::simulation::run_rng(1, 0));
    let ship_scans: Vec<i64> = m
        .units()
        .filter(|u| u.sensors.contains(&2))
        .map(|u| u.key.scan)
        .collect();
    assert_eq!(ship_scans, [5, 6, 7]);
    assert_eq!(m.stations().len(), 3);
}

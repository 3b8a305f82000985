//! Invariants every estimator must respect (issue 6): the estimated biases do not depend on
//! where the scene is, how it is turned, in which order sensors, rows and targets come, or on
//! units that carry no information; the positions move with the scene.

use nalgebra::{Matrix2, Vector2};
use passreg::estimator::{Estimate, Method};
use passreg::scenario::{Scenario, load_scenario};
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::simulation::{run_rng, simulate};
use passreg::{Measurements, Record, Sensor};
use proptest::prelude::*;

/// A simulated data set as plain records, so that it can be transformed.
struct Scene {
    sensors: Vec<Sensor>,
    records: Vec<Record>,
}

fn records_of(m: &Measurements) -> Vec<Record> {
    let mut out = Vec::with_capacity(m.len());
    for u in m.units() {
        for (&s, &z) in u.sensors.iter().zip(u.azimuth_rad) {
            out.push(Record {
                target: m.target_label(u.key).to_owned(),
                scan: u.key.scan,
                sensor: s as usize,
                azimuth_rad: z,
            });
        }
    }
    out
}

fn scene(name: &str, seed: u64) -> Scene {
    let sc = load_scenario(name).unwrap();
    let sim = simulate(&sc, &mut run_rng(seed, 0));
    Scene {
        sensors: sim.sensors,
        records: records_of(&sim.measurements),
    }
}

fn estimate(method: Method, primary: (usize, usize), s: &Scene) -> Estimate {
    let settings = EstimatorSettings {
        primary: Some(primary),
        max_iterations: Some(1000),
        ..EstimatorSettings::default()
    };
    let est = build_estimator(method, &settings).unwrap();
    let m = Measurements::from_records(s.sensors.len(), &s.records).unwrap();
    est.estimate(&s.sensors, &m).unwrap()
}

/// MLR's tolerance, degrees: see [`tol_deg`].
const TOL_MLR: f64 = 1e-2;
/// The modified MLR's tolerance, degrees: see [`tol_deg`].
const TOL_MMLR: f64 = 1e-3;

/// Tolerance on the biases in degrees.
///
/// Exact ML is run to its tight default tolerance and reaches the same optimum to rounding.
/// MLR and the modified MLR stop at their default ε = 1e-3° (a fixed point iteration that
/// converges linearly, and near the blind spot may never settle below 1e-10 rad), and their
/// early, oscillating iterates amplify rounding: plain MLR keeps the primary pair's
/// triangulation in the blind spot, where a unit's reference point moves by r/sin γ per
/// radian of bearing, so an 8e-9° difference at iteration 15 became 8e-4° at iteration 19
/// (paper scenario, seed 554). The differences are heavy-tailed: over 300 cases of each
/// property the largest were 1.7e-5° (MLR), 2.9e-7° (modified MLR) and 1.9e-12° (ML), but
/// single cases reach 7e-4° (MLR, a 9,000 km shift) and 2e-5° (modified MLR). The MLR
/// tolerances are therefore tied to the stopping threshold: 10 ε for MLR, ε for the modified
/// MLR; a real equivariance bug moves the biases by degrees. The case generator has a fixed
/// seed, so every run sees the same cases; set `PASSREG_INVARIANT_CASES` for more.
fn tol_deg(method: Method) -> f64 {
    if method == Method::Ml {
        1e-7
    } else if method == Method::Mmlr {
        TOL_MMLR
    } else {
        TOL_MLR
    }
}

fn assert_biases_eq(a: &[f64], b: &[f64], method: Method, what: &str) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let d = (x - y).to_degrees().abs();
        if std::env::var_os("PASSREG_INVARIANT_REPORT").is_some() {
            eprintln!("DIFF {method} {d:e}");
        }
        assert!(
            d < tol_deg(method),
            "{method} {what}: sensor {i} differs by {d:e}°"
        );
    }
}

/// Rotation of the plane by `phi` clockwise, which adds `phi` to every azimuth.
fn rotation(phi: f64) -> Matrix2<f64> {
    let (s, c) = phi.sin_cos();
    Matrix2::new(c, s, -s, c)
}

fn check_translation_and_rotation(
    method: Method,
    name: &str,
    seed: u64,
    shift: Vector2<f64>,
    phi: f64,
) {
    let base = scene(name, seed);
    let e0 = estimate(method, (0, 1), &base);

    let mut moved = Scene {
        sensors: base.sensors.clone(),
        records: base.records.clone(),
    };
    let r = rotation(phi);
    for s in &mut moved.sensors {
        s.position = r * s.position + shift;
    }
    for rec in &mut moved.records {
        rec.azimuth_rad += phi;
    }
    let e1 = estimate(method, (0, 1), &moved);
    assert_biases_eq(
        e0.bias_rad.as_slice(),
        e1.bias_rad.as_slice(),
        method,
        "rotated and translated",
    );
    assert_eq!(e0.units_used, e1.units_used);
    // Positions move with the scene.
    for (p0, p1) in e0.positions.iter().zip(&e1.positions) {
        if let (Some(p0), Some(p1)) = (p0, p1) {
            let want = r * p0 + shift;
            // A bias error δ moves a position at range r by about r·δ.
            let tol = (1.0 + p0.norm()) * tol_deg(method).to_radians().max(1e-7) * 100.0;
            assert!(
                (want - p1).norm() < tol,
                "{method}: position {p1} should be {want}"
            );
        }
    }
    // The covariance does not change either.
    // (MLR's F⁻¹ is evaluated at its slightly different final β̂: relative tolerance.)
    let d = (&e0.covariance_rad2 - &e1.covariance_rad2).abs().max();
    let tol = if method == Method::Ml {
        1e-9
    } else {
        1e-2 * e0.covariance_rad2.abs().max()
    };
    assert!(d < tol, "{method}: covariance differs by {d:e} rad²");
}

fn check_sensor_and_row_order(method: Method, name: &str, seed: u64, perm_seed: u64) {
    let base = scene(name, seed);
    let e0 = estimate(method, (0, 1), &base);
    let n = base.sensors.len();
    // A permutation of the sensors from the seed (Fisher–Yates with a simple LCG).
    let mut perm: Vec<usize> = (0..n).collect();
    let mut state = perm_seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = |k: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % k
    };
    for i in (1..n).rev() {
        perm.swap(i, next(i + 1));
    }
    // new index of old sensor i is inv[i]
    let mut inv = vec![0; n];
    for (new, &old) in perm.iter().enumerate() {
        inv[old] = new;
    }
    let sensors: Vec<Sensor> = perm.iter().map(|&old| base.sensors[old].clone()).collect();
    let mut records: Vec<Record> = base
        .records
        .iter()
        .cloned()
        .map(|mut r| {
            r.sensor = inv[r.sensor];
            r
        })
        .collect();
    // Reverse and interleave the rows.
    records.reverse();
    let half = records.len() / 2;
    records.rotate_left(half);
    let shuffled = Scene { sensors, records };
    let e1 = estimate(method, (inv[0], inv[1]), &shuffled);
    let back: Vec<f64> = (0..n).map(|old| e1.bias_rad[inv[old]]).collect();
    assert_biases_eq(
        e0.bias_rad.as_slice(),
        &back,
        method,
        "sensors and rows reordered",
    );
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: proptest::test_runner::RngSeed::Fixed(20071129),
        cases: std::env::var("PASSREG_INVARIANT_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(6), ..ProptestConfig::default() })]

    #[test]
    fn ml_is_equivariant_under_rigid_motion(
        seed in 0u64..1000, dx in -1e4f64..1e4, dy in -1e4f64..1e4, phi in -3.1f64..3.1
    ) {
        check_translation_and_rotation(Method::Ml, "paper", seed, Vector2::new(dx, dy), phi);
    }

    #[test]
    fn mlr_methods_are_equivariant_under_rigid_motion(
        seed in 0u64..1000, dx in -1e4f64..1e4, dy in -1e4f64..1e4, phi in -3.1f64..3.1
    ) {
        check_translation_and_rotation(Method::Mlr, "paper", seed, Vector2::new(dx, dy), phi);
        check_translation_and_rotation(Method::Mmlr, "paper", seed, Vector2::new(dx, dy), phi);
    }

    #[test]
    fn estimates_ignore_sensor_and_row_order(seed in 0u64..1000, perm_seed in any::<u64>()) {
        for method in Method::all() {
            check_sensor_and_row_order(method, "four_sensors", seed, perm_seed);
        }
    }
}

#[test]
fn relabelling_targets_changes_nothing() {
    let base = scene("four_sensors", 3);
    let labels: Vec<String> = {
        let mut l: Vec<String> = base.records.iter().map(|r| r.target.clone()).collect();
        l.dedup();
        l.sort();
        l.dedup();
        l
    };
    // Rename every target (and reverse their order of first appearance).
    let mut renamed = Scene {
        sensors: base.sensors.clone(),
        records: base.records.clone(),
    };
    for r in &mut renamed.records {
        let i = labels.iter().position(|l| *l == r.target).unwrap();
        r.target = format!("track-{}", labels.len() - i);
    }
    renamed.records.reverse();
    for method in Method::all() {
        let e0 = estimate(method, (0, 1), &base);
        let e1 = estimate(method, (0, 1), &renamed);
        assert_biases_eq(
            e0.bias_rad.as_slice(),
            e1.bias_rad.as_slice(),
            method,
            "targets relabelled",
        );
    }
}

#[test]
fn a_unit_with_one_measurement_is_the_same_as_no_unit() {
    // A scan seen by a single sensor carries no information about the biases: exact ML must
    // give the same estimate whether it is there or dropped.
    let base = scene("paper", 11);
    let mut thinned = Scene {
        sensors: base.sensors.clone(),
        records: Vec::new(),
    };
    let mut dropped = Scene {
        sensors: base.sensors.clone(),
        records: Vec::new(),
    };
    for r in &base.records {
        let keep_all = r.scan % 7 != 0;
        if keep_all || r.sensor == 0 {
            thinned.records.push(r.clone());
        }
        if keep_all {
            dropped.records.push(r.clone());
        }
    }
    let e_thin = estimate(Method::Ml, (0, 1), &thinned);
    let e_drop = estimate(Method::Ml, (0, 1), &dropped);
    assert_biases_eq(
        e_thin.bias_rad.as_slice(),
        e_drop.bias_rad.as_slice(),
        Method::Ml,
        "single-measurement units",
    );
    assert_eq!(e_thin.units_used, e_drop.units_used);
}

#[test]
fn dropping_a_scan_never_lowers_the_bound() {
    use passreg::bound::{BoundOptions, bound};
    let sim = simulate(&Scenario::paper(), &mut run_rng(5, 0));
    let crlb = |m| {
        let options = BoundOptions {
            measured: Some(m),
            ..Default::default()
        };
        bound(&sim.sensors, &sim.truth, &options).unwrap().crlb
    };
    let full = crlb(&sim.measurements);
    let recs: Vec<Record> = records_of(&sim.measurements)
        .into_iter()
        .filter(|r| r.scan != 40)
        .collect();
    let m = Measurements::from_records(sim.sensors.len(), &recs).unwrap();
    let less = crlb(&m);
    for i in 0..sim.sensors.len() {
        assert!(
            less.std_rad[i] >= full.std_rad[i] * (1.0 - 1e-12),
            "sensor {i}"
        );
    }
    assert!(
        less.std_rad
            .iter()
            .zip(full.std_rad.iter())
            .any(|(a, b)| a > b)
    );
}

//! Estimates of exact ML against the truth, a dense reference and golden values.

use super::*;

#[test]
fn noise_free_paper_recovers_truth() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 0.0, 1, |_, _, _| true);
    let e = MlEstimator::new().estimate(&s, &m).unwrap();
    assert!(e.converged());
    let truth = true_bias(&s);
    assert!(
        (&e.bias_rad - &truth).amax() < 1e-9,
        "{} vs {}",
        e.bias_rad,
        truth
    );
    assert!(e.cost.unwrap() < 1e-15);
    assert_eq!(e.units_used, 100);
    assert_eq!(e.measurements_used, 300);
    for (u, x) in e.positions.iter().enumerate() {
        assert!((x.unwrap() - paper_point(u as i64 + 1)).norm() < 1e-6);
    }
    assert_eq!(e.history_rad.len(), e.iterations + 1);
    assert_eq!(e.history_rad.last().unwrap(), &e.bias_rad);
    assert!(e.history_rad[0].iter().all(|&b| b == 0.0));
}

#[test]
fn noisy_paper_matches_dense_reference() {
    let s = paper_sensors();
    for seed in 1..4 {
        let m = simulate(&s, &paper_targets(), 1.0, seed, |_, _, _| true);
        let e = MlEstimator::new().estimate(&s, &m).unwrap();
        assert!(e.converged(), "seed {seed}: {} iterations", e.iterations);
        let start: Vec<Point> = (1..=100).map(paper_point).collect();
        let (b, cov) = dense_newton(&s, &m, &start, &true_bias(&s));
        assert!(
            (&e.bias_rad - &b).amax() < 1e-9f64.to_radians(),
            "seed {seed}: {} vs {}",
            e.bias_rad,
            b
        );
        for i in 0..3 {
            let (a, r) = (e.covariance_rad2[(i, i)], cov[(i, i)]);
            assert!((a - r).abs() < 1e-6 * r, "{a} vs {r}");
        }
        // The estimate is within a few CRLB of the truth and the covariance is close to it.
        let std = e.std_rad();
        for i in 0..3 {
            assert!((e.bias_rad[i] - s[i].bias_rad.unwrap()).abs() < 5.0 * std[i]);
            assert!((std[i].to_degrees() - [0.1833, 0.1587, 0.2576][i]).abs() < 0.03);
        }
        assert!(e.iterations <= 30, "{}", e.iterations);
    }
}

/// Four and five sensors, two targets crossing the baselines, dropped measurements and
/// azimuths given outside (−π, π].
#[test]
fn several_targets_dropped_measurements_match_reference() {
    let mut s = paper_sensors();
    s.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(3.0)));
    s.push(Sensor::from_degrees("E", -100.0, -50.0, 1.5, Some(-2.0)));
    let mut targets = Vec::new();
    for k in 0..60i64 {
        // Target p slides along the A–C baseline (y = −200) from beyond C to beyond A, then
        // turns north; target q crosses the B–C line.
        let t = k as f64;
        let pp = if k < 40 {
            Point::new(-60.0 + 10.0 * t, -200.0 + 2.0)
        } else {
            Point::new(340.0, -198.0 + 8.0 * (t - 40.0))
        };
        targets.push(("p".to_string(), k, pp));
        targets.push((
            "q".to_string(),
            k,
            Point::new(-50.0 + 5.0 * t, 50.0 - 6.0 * t),
        ));
    }
    for n_sensors in [4usize, 5] {
        let sens = &s[..n_sensors];
        let m = simulate(sens, &targets, 1.0, 7, |t, k, i| {
            !(t + k as usize * 3 + i * 7).is_multiple_of(5)
        });
        // Shift some azimuths by ±2π: wrapping must make this irrelevant.
        let e = MlEstimator::new().estimate(sens, &m).unwrap();
        assert!(
            e.converged(),
            "{:?} after {} iterations",
            e.termination,
            e.iterations
        );
        let truth: Vec<Point> = (0..m.n_units())
            .map(|u| {
                let key = m.unit_keys()[u];
                let label = m.target_label(key);
                targets
                    .iter()
                    .find(|(l, k, _)| l == label && *k == key.scan)
                    .unwrap()
                    .2
            })
            .collect();
        let (b, cov) = dense_newton(sens, &m, &truth, &true_bias(sens));
        assert!(
            (&e.bias_rad - &b).amax() < 1e-9f64.to_radians(),
            "{} vs {}",
            e.bias_rad,
            b
        );
        for i in 0..n_sensors {
            assert!((e.covariance_rad2[(i, i)] - cov[(i, i)]).abs() < 1e-6 * cov[(i, i)]);
        }
        let mut recs = Vec::new();
        for u in m.units() {
            for (j, (&i, &z)) in u.sensors.iter().zip(u.azimuth_rad).enumerate() {
                recs.push(Record {
                    target: m.target_label(u.key).to_string(),
                    scan: u.key.scan,
                    sensor: i as usize,
                    azimuth_rad: z + std::f64::consts::TAU * (j as f64 - 1.0),
                });
            }
        }
        let shifted = Measurements::from_records(n_sensors, &recs).unwrap();
        let e2 = MlEstimator::new().estimate(sens, &shifted).unwrap();
        assert!((&e2.bias_rad - &e.bias_rad).amax() < 1e-9);
    }
}

#[test]
fn units_with_fewer_than_three_measurements_are_left_out() {
    let s = paper_sensors();
    let keep = |_: usize, k: i64, i: usize| (k % 10 != 0 || i == 0) && (k % 10 != 5 || i != 2);
    let m = simulate(&s, &paper_targets(), 0.0, 3, keep);
    let e = MlEstimator::new().estimate(&s, &m).unwrap();
    assert_eq!(e.units_used, 80);
    assert_eq!(e.measurements_used, 240);
    assert!(e.positions[9].is_none());
    assert!(e.positions[8].is_some());
    // A unit of two: the intersection of its corrected bearing lines, here the truth.
    assert!((e.positions[4].unwrap() - paper_point(5)).norm() < 1e-6);
}

#[test]
fn same_result_on_one_or_two_threads_and_sequentially() {
    let s = paper_sensors();
    let targets: Vec<(String, i64, Point)> = (1..=5000)
        .map(|k| {
            (
                String::new(),
                k,
                paper_point(k % 100 + 1) + Point::new(0.0, 0.01 * k as f64),
            )
        })
        .collect();
    let m = simulate(&s, &targets, 1.0, 11, |_, k, i| (k + i as i64) % 7 != 0);
    let par = MlConfig::default()
        .parallel_threshold_units(0)
        .check()
        .unwrap();
    let seq = MlConfig::default()
        .parallel_threshold_units(usize::MAX)
        .check()
        .unwrap();
    let run = |threads: usize, est: &MlEstimator| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| est.estimate(&s, &m).unwrap())
    };
    let a = run(1, &par);
    let b = run(2, &par);
    let c = run(2, &seq);
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert!(a.converged());
}

#[test]
fn not_observable_cases_are_errors() {
    let s = paper_sensors();
    // A target that never moves.
    let still: Vec<(String, i64, Point)> = (1..=50)
        .map(|k| (String::new(), k, Point::new(100.0, 0.0)))
        .collect();
    let m = simulate(&s, &still, 0.0, 1, |_, _, _| true);
    match MlEstimator::new().estimate(&s, &m) {
        Err(Error::NotObservable {
            condition_number: Some(c),
            ..
        }) => assert!(c > 1e12),
        other => panic!("{:?}", other.map(|e| e.bias_rad)),
    }
    // With noise the scatter of the estimated positions hides the singularity from the
    // numbers, but the reported uncertainty is honest: degrees, not tenths of a degree.
    let m = simulate(&s, &still, 1.0, 1, |_, _, _| true);
    match MlEstimator::new().estimate(&s, &m) {
        Err(Error::NotObservable { .. }) => {}
        Ok(e) => assert!(e.std_rad().amax().to_degrees() > 2.0),
        Err(other) => panic!("{other}"),
    }
    // Two sensors.
    let m2 = simulate(&s[..2], &paper_targets(), 1.0, 1, |_, _, _| true);
    assert!(matches!(
        MlEstimator::new().estimate(&s[..2], &m2),
        Err(Error::NotObservable { .. })
    ));
    // Three sensors at one place.
    let same: Vec<Sensor> = ["A", "B", "C"]
        .iter()
        .map(|id| Sensor::from_degrees(*id, 0.0, 0.0, 1.0, Some(1.0)))
        .collect();
    let m3 = simulate(&same, &paper_targets(), 1.0, 1, |_, _, _| true);
    assert!(matches!(
        MlEstimator::new().estimate(&same, &m3),
        Err(Error::NotObservable { .. })
    ));
    // A sensor that only ever reports alone with one other.
    let m4 = simulate(&s, &paper_targets(), 1.0, 1, |_, k, i| i != 2 || k % 2 == 0);
    assert!(MlEstimator::new().estimate(&s, &m4).is_ok());
    let m5 = simulate(&s, &paper_targets(), 1.0, 1, |_, _, i| i != 2);
    assert!(matches!(
        MlEstimator::new().estimate(&s, &m5),
        Err(Error::NotObservable { .. })
    ));
}

#[test]
fn config_is_validated() {
    assert!(MlConfig::default().check().is_ok());
    for bad in [
        MlConfig::default().max_iterations(0),
        MlConfig::default().cost_tolerance(-1.0),
        MlConfig::default().step_tolerance_rad(f64::NAN),
        MlConfig {
            initial_damping: 0.0,
            ..Default::default()
        },
    ] {
        assert!(matches!(bad.check(), Err(Error::InvalidParameter { .. })));
    }
}

#[test]
fn iteration_limit_reports_not_converged() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 1.0, 2, |_, _, _| true);
    let e = MlConfig::default()
        .max_iterations(1)
        .check()
        .unwrap()
        .estimate(&s, &m)
        .unwrap();
    assert!(!e.converged());
    assert_eq!(e.iterations, 1);
    assert!(e.bias_rad.iter().all(|b| b.is_finite()));
}

/// The fast mode (biases damped, one pass per iteration) and Marquardt damping of every
/// block reach the same optimum.
#[test]
fn fast_and_fully_damped_modes_agree() {
    let s = paper_sensors();
    // Converged tightly, both land on the same point to well below 1e-9°.
    let tight = MlConfig::default().step_tolerance_rad(1e-13);
    let fast = tight.clone().check().unwrap();
    let full = MlConfig {
        damp_positions: true,
        ..tight
    }
    .check()
    .unwrap();
    for seed in 1..4 {
        let m = simulate(&s, &paper_targets(), 1.0, seed, |_, k, i| {
            (k + i as i64) % 9 != 0
        });
        let a = fast.estimate(&s, &m).unwrap();
        let b = full.estimate(&s, &m).unwrap();

        assert!(a.converged() && b.converged());
        let d = (&a.bias_rad - &b.bias_rad).amax();
        assert!(
            d < 1e-9f64.to_radians(),
            "seed {seed}: {d:e} rad, {} vs {} iterations",
            a.iterations,
            b.iterations
        );
        assert!((&a.covariance_rad2 - &b.covariance_rad2).amax() < 1e-9 * b.covariance_rad2.amax());
    }
}

/// A track that passes 22 m from sensor 0 on the line towards the other two (which stand
/// 30 m apart, 450 m away): the β = 0 starts of the last units land next to sensor 0 or
/// hundreds of metres off, which led the single-stage iteration to a false minimum (bias of
/// sensor 0 ≈ −23°, cost 18). Proptest case n = 3, seed = 4274.
#[test]
fn track_near_a_sensor_reaches_the_global_optimum() {
    let sensors = vec![
        Sensor::from_degrees(
            "S0",
            117.35091241145898,
            -78.99638673866409,
            0.9916035868704978,
            Some(-3.764861072856587),
        ),
        Sensor::from_degrees(
            "S1",
            -190.99519808840353,
            235.7903842384129,
            0.9839850323461304,
            Some(-4.1287715588136775),
        ),
        Sensor::from_degrees(
            "S2",
            -212.12349980362274,
            258.01838606914873,
            0.9938987493243959,
            Some(-2.910932018869663),
        ),
    ];
    let start = Point::new(-196.03735744044917, -44.360088507756586);
    let vel = Point::new(4.836795706543207, -0.23055522933103312);
    let targets: Vec<(String, i64, Point)> = (0..60)
        .map(|k| (String::new(), k, start + vel * k as f64))
        .collect();
    let m = simulate(&sensors, &targets, 0.0, 1, |_, _, _| true);
    for damp_positions in [false, true] {
        let e = MlConfig {
            damp_positions,
            ..Default::default()
        }
        .check()
        .unwrap()
        .estimate(&sensors, &m)
        .unwrap();
        assert!(e.converged(), "{} iterations", e.iterations);
        assert!(
            (&e.bias_rad - true_bias(&sensors)).amax() < 1e-9,
            "{damp_positions}: error {:e} rad, cost {:?}, {} iterations",
            (&e.bias_rad - true_bias(&sensors)).amax(),
            e.cost,
            e.iterations
        );
        assert!(e.cost.unwrap() < 1e-12);
        for (u, x) in e.positions.iter().enumerate() {
            assert!((x.unwrap() - targets[u].2).norm() < 1e-6, "unit {u}");
        }
        assert_eq!(e.history_rad.len(), e.iterations + 1);
        assert!(e.history_rad[0].iter().all(|&b| b == 0.0));
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(4274),
        ..proptest::prelude::ProptestConfig::default()
    })]
    /// On noise-free data from random geometry, ML either recovers the true biases and
    /// positions or reports that they are not observable: never a wrong or non-finite answer.
    #[test]
    fn noise_free_random_geometry_recovers_truth(
        n in 3usize..6,
        seed in 0u64..1_000_000,
    ) {
        use rand::RngExt;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sensors: Vec<Sensor> = (0..n)
            .map(|i| {
                Sensor::from_degrees(
                    format!("S{i}"),
                    rng.random_range(-300.0..300.0),
                    rng.random_range(-300.0..300.0),
                    rng.random_range(0.3..2.0),
                    Some(rng.random_range(-5.0..5.0)),
                )
            })
            .collect();
        let start = Point::new(rng.random_range(-200.0..200.0), rng.random_range(-200.0..200.0));
        let vel = Point::new(rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
        let targets: Vec<(String, i64, Point)> =
            (0..60).map(|k| (String::new(), k, start + vel * k as f64)).collect();
        let clear = targets.iter().all(|(_, _, x)| {
            sensors.iter().all(|s| (x - s.position).norm() > 30.0)
        });
        proptest::prop_assume!(clear);
        let m = simulate(&sensors, &targets, 0.0, seed, |_, _, _| true);
        match MlEstimator::new().estimate(&sensors, &m) {
            Ok(e) => {
                proptest::prop_assert!(e.converged());
                let err = (&e.bias_rad - true_bias(&sensors)).amax();
                proptest::prop_assert!(err < 1e-8, "bias error {err:e} rad");
                proptest::prop_assert!(e.covariance_rad2.iter().all(|v| v.is_finite()));
            }
            Err(Error::NotObservable { .. }) => {}
            Err(other) => proptest::prop_assert!(false, "{other}"),
        }
    }
}

/// The optimum found before the speed work of issue 5 (commit b5df0a7: Gauss–Newton blocks
/// throughout), on the paper's scenario with three noise seeds and on four sensors with two
/// targets and dropped measurements: the estimator must land on the same point to 1e-9°.
#[test]
fn optimum_unchanged_by_the_speed_work() {
    let golden = [GOLDEN_PAPER_1, GOLDEN_PAPER_2, GOLDEN_PAPER_3, GOLDEN_FOUR];
    for (case, want) in golden.iter().enumerate() {
        let (s, m) = golden_case(case);
        let e = MlEstimator::new().estimate(&s, &m).unwrap();
        for (i, (&got, &want)) in e.bias_rad.iter().zip(want.iter()).enumerate() {
            assert!(
                (got - want).abs() < 1e-9f64.to_radians(),
                "case {case}, sensor {i}: {got} vs {want} rad"
            );
        }
    }
}

pub(super) fn golden_case(case: usize) -> (Vec<Sensor>, Measurements) {
    if case < 3 {
        let s = paper_sensors();
        let m = simulate(&s, &paper_targets(), 1.0, case as u64 + 11, |_, _, _| true);
        (s, m)
    } else {
        let mut s = paper_sensors();
        s.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(3.0)));
        let mut targets = paper_targets();
        targets.extend((1..=60).map(|k| {
            (
                "T2".to_string(),
                k,
                Point::new(40.0 + 4.0 * k as f64, -150.0 + 3.0 * k as f64),
            )
        }));
        let m = simulate(&s, &targets, 1.0, 17, |t, k, i| {
            (t as i64 + k + i as i64) % 7 != 0
        });
        (s, m)
    }
}

// Printed by commit b5df0a7's estimator for `golden_case` (radians).
const GOLDEN_PAPER_1: &[f64] = &[
    -0.08073216427334233,
    0.12622353158029018,
    -0.11503401613816529,
];
const GOLDEN_PAPER_2: &[f64] = &[
    -0.06800445561513864,
    0.11863289356368835,
    -0.12611360181964074,
];
const GOLDEN_PAPER_3: &[f64] = &[
    -0.07621782717031494,
    0.1229463776683736,
    -0.11715932846508155,
];
const GOLDEN_FOUR: &[f64] = &[
    -0.07048274320608089,
    0.12513854937939772,
    -0.12018612838845788,
    0.053307493757199516,
];

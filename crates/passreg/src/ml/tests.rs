//! Tests of the exact ML estimator, including an independent dense Gauss–Newton solver.

use super::*;
use crate::angle::wrap_pi;
use crate::geometry::azimuth;
use crate::measurements::Record;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn paper_sensors() -> Vec<Sensor> {
    vec![
        Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
        Sensor::from_degrees("B", 80.0, 75.0, 1.0, Some(7.0)),
        Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
    ]
}

fn paper_point(k: i64) -> Point {
    Point::new(
        130.0 + 150.0 * (0.06 * k as f64).sin(),
        30.0 - 5.0 * k as f64,
    )
}

/// Simulated measurements of `targets` (label, scan, position) with noise scaled by
/// `noise` (0 = noise free), keeping a record only when `keep(target, scan, sensor)`.
fn simulate(
    sensors: &[Sensor],
    targets: &[(String, i64, Point)],
    noise: f64,
    seed: u64,
    keep: impl Fn(usize, i64, usize) -> bool,
) -> Measurements {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let std = Normal::new(0.0, 1.0).unwrap();
    let mut recs = Vec::new();
    for (t, (label, scan, x)) in targets.iter().enumerate() {
        for (i, s) in sensors.iter().enumerate() {
            let e: f64 = std.sample(&mut rng);
            if !keep(t, *scan, i) {
                continue;
            }
            recs.push(Record {
                target: label.clone(),
                scan: *scan,
                sensor: i,
                azimuth_rad: azimuth(&s.position, x)
                    + s.bias_rad.unwrap_or(0.0)
                    + noise * s.sigma_rad * e,
            });
        }
    }
    Measurements::from_records(sensors.len(), &recs).unwrap()
}

fn paper_targets() -> Vec<(String, i64, Point)> {
    (1..=100)
        .map(|k| (String::new(), k, paper_point(k)))
        .collect()
}

fn true_bias(sensors: &[Sensor]) -> DVector<f64> {
    DVector::from_iterator(sensors.len(), sensors.iter().map(|s| s.bias_rad.unwrap()))
}

/// An independent reference: dense Gauss–Newton over the full parameter vector
/// `(x(1), …, x(K), β)` with a step-halving line search, started at `start_beta` and the
/// given positions. Only for small problems.
fn dense_gauss_newton(
    sensors: &[Sensor],
    m: &Measurements,
    start: &[Point],
    start_beta: &DVector<f64>,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = sensors.len();
    let k = m.n_units();
    let p = 2 * k + n;
    let mut theta = DVector::<f64>::zeros(p);
    for (u, x) in start.iter().enumerate() {
        theta[2 * u] = x.x;
        theta[2 * u + 1] = x.y;
    }
    for i in 0..n {
        theta[2 * k + i] = start_beta[i];
    }
    let cost = |th: &DVector<f64>| {
        let mut c = 0.0;
        for (u, unit) in m.units().enumerate() {
            let x = Point::new(th[2 * u], th[2 * u + 1]);
            for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                let s = &sensors[i as usize];
                let r = wrap_pi(z - th[2 * k + i as usize] - azimuth(&s.position, &x));
                c += r * r / (s.sigma_rad * s.sigma_rad);
            }
        }
        c
    };
    let mut fisher = DMatrix::<f64>::zeros(p, p);
    for _ in 0..40 {
        let mut a = DMatrix::<f64>::zeros(p, p);
        let mut g = DVector::<f64>::zeros(p);
        for (u, unit) in m.units().enumerate() {
            let x = Point::new(theta[2 * u], theta[2 * u + 1]);
            for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                let s = &sensors[i as usize];
                let w = 1.0 / (s.sigma_rad * s.sigma_rad);
                let r = wrap_pi(z - theta[2 * k + i as usize] - azimuth(&s.position, &x));
                let h = crate::geometry::bearing_jacobian(&s.position, &x);
                let mut row = DVector::<f64>::zeros(p);
                row[2 * u] = h[0];
                row[2 * u + 1] = h[1];
                row[2 * k + i as usize] = 1.0;
                a += &row * row.transpose() * w;
                g += &row * (w * r);
            }
        }
        fisher = a.clone();
        let step = a.lu().solve(&g).unwrap();
        let c0 = cost(&theta);
        let mut t = 1.0;
        while cost(&(&theta + &step * t)) > c0 && t > 1e-6 {
            t *= 0.5;
        }
        theta += &step * t;
        if step.rows(2 * k, n).amax() < 1e-12 {
            break;
        }
    }
    let cov = fisher
        .try_inverse()
        .unwrap()
        .view((2 * k, 2 * k), (n, n))
        .into_owned();
    (theta.rows(2 * k, n).into_owned(), cov)
}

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
        let (b, cov) = dense_gauss_newton(&s, &m, &start, &true_bias(&s));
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
        assert!(e.converged());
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
        let (b, cov) = dense_gauss_newton(sens, &m, &truth, &true_bias(sens));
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

/// `U` and `g_x` of a unit are the Gauss–Newton quantities of the cost:
/// `∂J/∂x = −2 g_x` by finite differences, and `U = JᵀWJ` with `J` from finite differences.
#[test]
fn unit_gradient_matches_finite_differences() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets()[..1], 1.0, 5, |_, _, _| true);
    let prob = Problem::new(&s, &m, false);
    let beta = [0.01, -0.02, 0.03];
    let x0 = paper_point(1) + Point::new(3.0, -2.0);
    let mut st = UnitState {
        unit: 0,
        x: x0,
        ..Default::default()
    };
    let mut gb = vec![0.0; 3];
    let rot = |b: &[f64]| -> Vec<Row> {
        let mut rows = Row::table(&prob.table);
        for (r, v) in rows.iter_mut().zip(b) {
            r.cb = v.cos();
            r.sb = v.sin();
        }
        rows
    };
    let mut pw = vec![(Vector2::zeros(), Vector2::zeros()); 3];
    prob.evaluate_unit::<false>(&mut st, &rot(&beta), &mut gb, &mut pw);
    let cost_at = |x: Point, b: &[f64]| {
        let mut t = UnitState {
            unit: 0,
            x,
            ..Default::default()
        };
        prob.evaluate_unit::<false>(&mut t, &rot(b), &mut [0.0; 3], &mut pw.clone())
    };
    let h = 1e-5;
    for d in 0..2 {
        let mut e = Point::zeros();
        e[d] = h;
        let fd = (cost_at(x0 + e, &beta) - cost_at(x0 - e, &beta)) / (2.0 * h);
        assert!(
            (fd + 2.0 * st.g[d]).abs() < 1e-6 * (1.0 + fd.abs()),
            "{fd} vs {}",
            st.g[d]
        );
    }
    for i in 0..3 {
        let mut bp = beta;
        let mut bm = beta;
        bp[i] += h;
        bm[i] -= h;
        let fd = (cost_at(x0, &bp) - cost_at(x0, &bm)) / (2.0 * h);
        assert!((fd + 2.0 * gb[i]).abs() < 1e-6 * (1.0 + fd.abs()));
    }
    // U from finite-difference bearing Jacobians.
    let mut u = [0.0; 3];
    for sen in &s {
        let jx = (azimuth(&sen.position, &(x0 + Point::new(h, 0.0)))
            - azimuth(&sen.position, &(x0 - Point::new(h, 0.0))))
            / (2.0 * h);
        let jy = (azimuth(&sen.position, &(x0 + Point::new(0.0, h)))
            - azimuth(&sen.position, &(x0 - Point::new(0.0, h))))
            / (2.0 * h);
        let w = 1.0 / (sen.sigma_rad * sen.sigma_rad);
        u[0] += w * jx * jx;
        u[1] += w * jx * jy;
        u[2] += w * jy * jy;
    }
    for j in 0..3 {
        assert!((u[j] - st.u[j]).abs() < 1e-6 * u[0].abs().max(u[2].abs()));
    }
}

#[test]
fn start_uses_widest_pair_in_front_of_both_sensors() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 0.0, 1, |_, _, _| true);
    let prob = Problem::new(&s, &m, false);
    let mut dirs = vec![Vector2::zeros(); 3];
    for u in 0..m.n_units() {
        let got = prob.start_of(u as u32, &mut dirs);
        let unit = m.unit(u);
        let mut best: Option<(f64, Point)> = None;
        for a in 0..3 {
            for b in a + 1..3 {
                if let Ok(t) = crate::geometry::classify_pair(
                    &s[a].position,
                    unit.azimuth_rad[a],
                    &s[b].position,
                    unit.azimuth_rad[b],
                    0.0,
                ) && best.is_none_or(|(q, _)| t.sin_crossing.abs() > q)
                {
                    best = Some((t.sin_crossing.abs(), t.point));
                }
            }
        }
        match (got, best) {
            (Some(g), Some((_, p))) => assert!((g - p).norm() < 1e-9),
            (None, None) => {}
            other => panic!("unit {u}: {other:?}"),
        }
    }
}

/// The residual from sines and cosines equals the wrapped difference of angles, on both
/// branches (series and `atan2`), including across ±π.
#[test]
fn residual_identity_matches_wrapped_difference() {
    // Plain and fused arithmetic.
    for residual in [residual::<false>, residual::<true>] {
        residual_identity_with(residual);
    }
}

fn residual_identity_with(residual: fn(f64, f64, (f64, f64), f64, f64) -> f64) {
    let mut worst: f64 = 0.0;
    for &z in &[0.3, -2.9, 3.1, -std::f64::consts::PI + 1e-4, 1.0e-3, 2.0] {
        for &b in &[0.0, 0.12, -0.12, 0.5, -3.0] {
            for k in 0..64 {
                let th = -3.2 + 0.1 * k as f64;
                let rho = 1.0 + k as f64;
                let (dx, dy) = (rho * th.sin(), rho * th.cos());
                let want = wrap_pi(z - b - dx.atan2(dy));
                let (sz, cz) = z.sin_cos();
                let got = residual(sz, cz, (b.cos(), b.sin()), dx, dy);
                assert!(got > -std::f64::consts::PI && got <= std::f64::consts::PI);
                worst = worst.max(wrap_pi(got - want).abs());
            }
        }
    }
    assert!(worst < 1e-14, "{worst}");
    // The series branch up to its limit.
    for &t in &[0.1f64, -0.1, 0.0999, 1e-9, 0.0] {
        let r = residual(0.0, 1.0, (1.0, 0.0), -t, 1.0);
        assert!((r - t.atan()).abs() <= 2e-17, "{t}: {r} vs {}", t.atan());
    }
    // The table of eighths, |t| up to 1, at and around every switch point.
    for k in -200_000..=200_000 {
        let t = k as f64 * 5e-6;
        for t in [t, t + 1.0 / 16.0, t - 1.0 / 16.0] {
            let t = t.clamp(-1.0, 1.0);
            let r = residual(0.0, 1.0, (1.0, 0.0), -t, 1.0);
            assert!(
                (r - t.atan()).abs() <= 2.0 * f64::EPSILON * t.abs(),
                "{t}: {r} vs {}",
                t.atan()
            );
        }
    }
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

/// Five sensors, 30 scans of the paper's track: scans 3j keep all five sensors, 3j + 1 drop
/// one, 3j + 2 drop two (units of 5, 4 and 3 measurements).
fn units_of_three_to_five() -> (Vec<Sensor>, Measurements) {
    let mut s = paper_sensors();
    s.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(3.0)));
    s.push(Sensor::from_degrees("E", -100.0, -50.0, 1.5, Some(-2.0)));
    let m = simulate(&s, &paper_targets()[..30], 1.0, 9, |_, k, i| match k % 3 {
        1 => i != k as usize % 5,
        2 => i > 1,
        _ => true,
    });
    (s, m)
}

/// The fixed-size kernels (units of 3, 4, 5 measurements) give bit-identical cost,
/// gradients, position blocks and reduced system to the dynamic one.
#[test]
fn fixed_size_kernels_match_dynamic_kernel_bitwise() {
    let (s, m) = units_of_three_to_five();
    let prob = Problem::new(&s, &m, false);
    let mut rows = Row::table(&prob.table);
    for (i, r) in rows.iter_mut().enumerate() {
        (r.sb, r.cb) = (0.01 * i as f64 - 0.02).sin_cos();
    }
    let mut sizes = std::collections::BTreeSet::new();
    for u in 0..m.n_units() {
        sizes.insert(m.unit(u).sensors.len());
        let x = paper_point(u as i64 + 1) + Point::new(2.0, -1.5);
        let mut a = UnitState {
            unit: u as u32,
            x,
            ..Default::default()
        };
        let mut b = a;
        let (mut pa, mut pb) = (Partial::new(5, 5), Partial::new(5, 5));
        prob.settle_unit::<false>(&mut a, &rows, &mut pa, true);
        prob.settle_dynamic::<false>(&mut b, &rows, &mut pb, true);
        assert_eq!((a.u, a.g, a.ug), (b.u, b.g, b.ug));
        assert_eq!(pa.t, pb.t);
        assert_eq!(pa.cost.to_bits(), pb.cost.to_bits());
        assert_eq!((&pa.s, &pa.rhs, &pa.gb), (&pb.s, &pb.rhs, &pb.gb));
        // The same with fused multiply–add, which agrees with the plain kernels to rounding.
        let (mut c, mut d) = (b, b);
        let (mut pc, mut pd) = (Partial::new(5, 5), Partial::new(5, 5));
        prob.settle_unit::<true>(&mut c, &rows, &mut pc, true);
        prob.settle_dynamic::<true>(&mut d, &rows, &mut pd, true);
        assert_eq!((c.u, c.g, c.ug), (d.u, d.g, d.ug));
        assert_eq!(pc.t, pd.t);
        assert_eq!(pc.cost.to_bits(), pd.cost.to_bits());
        assert_eq!((&pc.s, &pc.rhs, &pc.gb), (&pd.s, &pd.rhs, &pd.gb));
        let close = |x: &[f64], y: &[f64]| {
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            x.iter().zip(y).all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
        };
        assert!(close(&c.u, &a.u) && close(c.g.as_slice(), a.g.as_slice()));
        assert!(close(&[pc.cost], &[pa.cost]) && close(&pc.s, &pa.s) && close(&pc.gb, &pa.gb));
    }
    assert!([3, 4, 5].iter().all(|k| sizes.contains(k)), "{sizes:?}");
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

/// The unit sums against finite differences of the unit's cost `J(x) = Σ w r²`:
/// `∇J = −2 g_x` and `∇²J = 2 (U − Q)`, the Newton block.
#[test]
fn newton_block_is_the_hessian_of_the_unit_cost() {
    let sensors = paper_sensors();
    let table = SensorTable::new(&sensors);
    let mut rows = Row::table(&table);
    let beta: [f64; 3] = [0.01, -0.02, 0.015];
    for (r, b) in rows.iter_mut().zip(beta) {
        (r.sb, r.cb) = b.sin_cos();
    }
    let truth = Point::new(160.0, -60.0);
    // Bearings with residuals of a few degrees, so that Q matters.
    let z: Vec<f64> = sensors
        .iter()
        .zip([0.05, -0.04, 0.07])
        .map(|(s, e)| azimuth(&s.position, &truth) + e)
        .collect();
    let sums = |x: &Point| {
        let mut acc = UnitSums::default();
        for (i, &zi) in z.iter().enumerate() {
            let (sz, cz) = zi.sin_cos();
            acc.add::<false>(&rows[i], sz, cz, x);
        }
        acc
    };
    let cost = |x: &Point| sums(x).cost;
    let x = Point::new(158.0, -57.0);
    let acc = sums(&x);
    let h = 1e-3;
    let e = [Point::new(h, 0.0), Point::new(0.0, h)];
    for a in 0..2 {
        let grad = (cost(&(x + e[a])) - cost(&(x - e[a]))) / (2.0 * h);
        assert!(
            (grad + 2.0 * acc.g[a]).abs() < 1e-6 * grad.abs().max(1.0),
            "{grad}"
        );
        for b in 0..2 {
            let hess =
                (cost(&(x + e[a] + e[b])) - cost(&(x + e[a] - e[b])) - cost(&(x - e[a] + e[b]))
                    + cost(&(x - e[a] - e[b])))
                    / (4.0 * h * h);
            let [u11, u12, u22] = acc.u;
            let [q11, q12] = acc.q;
            let newton = [[u11 - q11, u12 - q12], [u12 - q12, u22 + q11]];
            let gn = [[u11, u12], [u12, u22]];
            assert!(
                (hess - 2.0 * newton[a][b]).abs() < 1e-5 * hess.abs().max(1.0),
                "({a}, {b}): finite differences {hess}, Newton {}, Gauss–Newton {}",
                2.0 * newton[a][b],
                2.0 * gn[a][b]
            );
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

fn golden_case(case: usize) -> (Vec<Sensor>, Measurements) {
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

/// The undamped back-substitution from the stored `t_i = U⁻¹ p_i` and `U⁻¹ g_x` equals the
/// one that recomputes the Jacobians, to rounding.
#[test]
fn stored_back_substitution_matches_recomputed() {
    let s = paper_sensors();
    let m = simulate(&s, &paper_targets(), 1.0, 5, |_, k, i| {
        (k + i as i64) % 7 != 0
    });
    let prob = Problem::new(&s, &m, false);
    let mut cur: Vec<UnitState> = (0..m.n_units())
        .filter(|&u| m.unit(u).len() >= 3)
        .map(|u| UnitState {
            unit: u as u32,
            x: paper_point(m.unit_keys()[u].scan) + Point::new(1.5, -2.0),
            ..Default::default()
        })
        .collect();
    let mut t0 = 0;
    for st in &mut cur {
        st.t0 = t0;
        t0 += m.unit(st.unit as usize).len() as u32;
    }
    let mut parts = vec![Partial::new(3, t0 as usize)];
    let rows = Row::table(&prob.table);
    prob.evaluate_all(&mut parts, &mut cur, &rows, true);
    let dbeta = [0.01, -0.02, 0.005];
    let (mut a, mut b) = (cur.clone(), cur.clone());
    prob.trial_all(&mut parts, &cur, &mut a, &dbeta, &rows, 0.0, false, true);
    let pred_stored = parts[0].pred;
    prob.trial_all(&mut parts, &cur, &mut b, &dbeta, &rows, 0.0, false, false);
    assert!((pred_stored - parts[0].pred).abs() < 1e-9 * parts[0].pred.abs());
    for ((a, b), c) in a.iter().zip(&b).zip(&cur) {
        let step = (b.x - c.x).norm();
        assert!(
            step > 1e-6 && (a.x - b.x).norm() < 1e-10 * step,
            "{} vs {}",
            a.x,
            b.x
        );
    }
}

/// The fixed-size information kernels agree with the dynamic one to rounding.
#[test]
fn fixed_size_information_matches_dynamic() {
    let (s, m) = units_of_three_to_five();
    let prob = Problem::new(&s, &m, false);
    for u in 0..m.n_units() {
        let st = UnitState {
            unit: u as u32,
            x: paper_point(u as i64 + 1) + Point::new(2.0, -1.5),
            ..Default::default()
        };
        let (mut pa, mut pb) = (Partial::new(5, 5), Partial::new(5, 5));
        match m.unit(u).len() {
            3 => prob.information_fixed::<3>(&st, &mut pa),
            4 => prob.information_fixed::<4>(&st, &mut pa),
            5 => prob.information_fixed::<5>(&st, &mut pa),
            k => panic!("unit of {k}"),
        }
        prob.information_dynamic(&st, &mut pb);
        let scale = pb.s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (a, b) in pa.s.iter().zip(&pb.s) {
            assert!((a - b).abs() <= 1e-12 * scale, "unit {u}: {a} vs {b}");
        }
    }
}

/// Two stages only when the unreliable starts weigh: two narrow crossings far from the
/// sensors among many good starts do not, one unit next to a sensor does.
#[test]
fn two_stages_only_when_unreliable_starts_weigh() {
    let start = |kappa: f64, range_km: f64| {
        Some(Start {
            x: Point::zeros(),
            kappa,
            weight: 2.0 / (range_km * range_km),
        })
    };
    let mut starts: Vec<Option<Start>> = (0..10_000).map(|_| start(3.0, 150.0)).collect();
    assert!(!needs_two_stages(&starts));
    starts[17] = start(21.0, 150.0);
    starts[4711] = start(24.0, 120.0);
    starts.push(None);
    assert!(!needs_two_stages(&starts));
    // A unit 100 m from a sensor holds most of the information.
    starts[99] = start(80.0, 0.1);
    assert!(needs_two_stages(&starts));
    // Many moderately unreliable units far away also count.
    let mut many: Vec<Option<Start>> = (0..100).map(|_| start(3.0, 150.0)).collect();
    for s in many.iter_mut().take(10) {
        *s = start(30.0, 150.0);
    }
    assert!(needs_two_stages(&many));
}

//! Motion models (math.md §11) against the independent dense reference of
//! `motion_reference.rs`: CV and NCV on scans and on asynchronous times, clock offsets, known
//! tracks exact and uncertain, and randomized cases.

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::motion_reference::*;
use super::*;
use crate::motion::{KnownPoint, KnownTracks, Motion, MotionConfig, TimeKey};
use crate::time::Timestamp;
use rand::RngExt;
use rand_distr::StandardNormal;

#[test]
fn cv_on_scans_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 30.0, 0.0, -5.0);
    let b = straight(50.0, -50.0, 3.0, 2.0);
    let schedule: Vec<Vec<f64>> = (0..3)
        .map(|_| (1..=40).map(|k| k as f64).collect())
        .collect();
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        1,
    );
    let cfg = MotionConfig {
        motion: Motion::Cv,
        ..Default::default()
    };
    let e = estimate_with(&m, &sensors, cfg);
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
        model: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
    assert_eq!(motion_details(&e).target_parameters, 8);
}

#[test]
fn cv_on_asynchronous_data_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 80.0, 0.5, -4.0);
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 40.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        2,
    );
    // No two rows share a time: there is no per-scan alternative.
    assert!(m.units().all(|u| u.len() == 1));
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Cv,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
        model: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn cv_with_clock_offsets_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 80.0, 0.5, -4.0);
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let c = straight(250.0, 50.0, -4.0, -1.0);
    let offsets = [0.0, 2.5, -1.75];
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 40.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b), ("c", &c)],
        &schedule,
        &offsets,
        1.0,
        3,
    );
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Cv,
            estimate_time_offsets: true,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None, Some(0), Some(1)],
        scan_period: 1.0,
        groups: None,
        model: None,
    };
    let dense = d.solve(truth_start(&d, &offsets, &[&a, &b, &c]));
    assert_matches_dense(&e, &dense, 3);
    let md = motion_details(&e);
    assert_eq!(md.time_offset_s[0], Some(0.0));
    assert!(md.time_offset_std_s[1].unwrap() > 0.0);
}

#[test]
fn ncv_on_scans_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = paper_path();
    let schedule: Vec<Vec<f64>> = (0..3)
        .map(|_| (1..=30).map(|k| k as f64).collect())
        .collect();
    let m = timed(&sensors, &[("", &a)], &schedule, &[0.0; 3], 1.0, 4);
    let q = 1.0;
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Ncv,
            process_noise: q,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Ncv,
        q,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
        model: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn ncv_on_asynchronous_data_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = paper_path();
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 30.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        5,
    );
    let q = 0.5;
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Ncv,
            process_noise: q,
            ..Default::default()
        },
    );
    // The estimator merged the times closer than its merge window: the same model here.
    let groups = motion_details(&e).ncv_states.clone();
    assert!(groups.iter().map(Vec::len).sum::<usize>() <= m.n_units());
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Ncv,
        q,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: Some(groups),
        model: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn a_single_sensor_is_registered_by_a_known_track() {
    let sensors = vec![Sensor::from_degrees("S", 0.0, 0.0, 0.5, Some(3.0))];
    let a = straight(50.0, 20.0, 1.0, -0.5);
    let schedule = vec![(0..50).map(|k| k as f64 * 0.5).collect::<Vec<_>>()];
    let m = timed(&sensors, &[("gps", &a)], &schedule, &[0.0], 1.0, 6);
    let points = (0..=30)
        .map(|k| {
            let t = k as f64;
            let p = a(t);
            KnownPoint {
                target: "gps".into(),
                at: TimeKey::Time(Timestamp(EPOCH_NS + k * 1_000_000_000)),
                x: p.x,
                y: p.y,
                std: None,
            }
        })
        .collect();
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::None,
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        },
    );
    // The ML estimate is the mean residual; its std σ/√N.
    let mean: f64 = m
        .units()
        .map(|u| {
            let p = a(m.unit_time_s(m.unit_keys().iter().position(|k| *k == u.key).unwrap(), 1.0));
            wrap_pi(u.azimuth_rad[0] - azimuth(&sensors[0].position, &p))
        })
        .sum::<f64>()
        / m.len() as f64;
    // Within the solver's step tolerance (1e-11 rad): the start, a circular mean, is that close.
    assert!(
        (e.bias_rad[0] - mean).abs() < 1.5e-11,
        "{} vs {mean}",
        e.bias_rad[0]
    );
    let std = e.std_rad()[0];
    assert!((std - sensors[0].sigma_rad / (m.len() as f64).sqrt()).abs() < 1e-12);
}

/// Randomized geometries, biases, tracks and schedules: every estimate that says
/// `converged` is the dense reference's optimum (started from the truth) to 1e-9° (or to
/// 1e-6 of its standard deviation where that is larger), or one of lower cost; the others
/// say they did not converge or are errors.
#[test]
fn random_cases_converged_means_right() {
    let (agreed, flagged) = random_cases(8, 14.0);
    assert!(
        agreed >= 6,
        "only {agreed} of 8 converged ({flagged} flagged)"
    );
}

/// The larger run: `cargo test --release -p passreg --lib random_cases_many -- --ignored --nocapture`.
#[test]
#[ignore]
fn random_cases_many() {
    let (agreed, flagged) = random_cases(200, 25.0);
    eprintln!("{agreed} converged and agreed with the dense reference, {flagged} flagged, of 200");
    assert!(agreed >= 150);
}

/// `count` random cases over `horizon` seconds; returns (converged and right, flagged).
fn random_cases(count: usize, horizon: f64) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut agreed, mut flagged) = (0, 0);
    for case in 0..count {
        let n = 3 + case % 3;
        let sensors: Vec<Sensor> = (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64 + rng.random_range(-0.3..0.3);
                Sensor::from_degrees(
                    format!("S{i}"),
                    100.0 * a.cos(),
                    100.0 * a.sin(),
                    rng.random_range(0.3..1.0),
                    Some(rng.random_range(-10.0..10.0)),
                )
            })
            .collect();
        let motion = if case % 2 == 0 {
            Motion::Cv
        } else {
            Motion::Ncv
        };
        let offsets_on = motion == Motion::Cv && case % 4 == 0;
        let offsets: Vec<f64> = (0..n)
            .map(|i| {
                if offsets_on && i > 0 {
                    rng.random_range(-3.0..3.0)
                } else {
                    0.0
                }
            })
            .collect();
        let paths: Vec<Path> = (0..1 + case % 2)
            .map(|_| {
                straight(
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                )
            })
            .collect();
        let periods: Vec<f64> = (0..n).map(|_| rng.random_range(0.8..1.6)).collect();
        let phases: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.8)).collect();
        let schedule = async_schedule(&periods, &phases, horizon);
        let labels = ["p", "q"];
        let named: Vec<(&str, &Path)> = paths
            .iter()
            .enumerate()
            .map(|(j, p)| (labels[j], p))
            .collect();
        let m = timed(
            &sensors,
            &named,
            &schedule,
            &offsets,
            1.0,
            100 + case as u64,
        );
        let q = 0.2;
        let cfg = MotionConfig {
            motion,
            process_noise: q,
            estimate_time_offsets: offsets_on,
            ..Default::default()
        };
        let e = match MlConfig::default()
            .motion(cfg)
            .check()
            .unwrap()
            .estimate(&sensors, &m)
        {
            Ok(e) => e,
            Err(Error::NotObservable { .. }) => {
                flagged += 1;
                continue;
            }
            Err(other) => panic!("case {case}: {other}"),
        };
        if !e.converged() {
            flagged += 1;
            continue;
        }
        let groups = motion_details(&e).ncv_states.clone();
        let d = Dense {
            sensors: &sensors,
            m: &m,
            motion,
            q,
            offset_of: (0..n)
                .map(|i| (offsets_on && i > 0).then(|| i - 1))
                .collect(),
            scan_period: 1.0,
            groups: (motion == Motion::Ncv).then_some(groups),
            model: None,
        };
        let path_refs: Vec<&Path> = paths.iter().collect();
        let dense = d.solve(truth_start(&d, &offsets, &path_refs));
        let worst = (0..n)
            .map(|i| (e.bias_rad[i] - dense.0[i]).to_degrees().abs())
            .fold(0.0, f64::max);
        // In units of the bias std: where the geometry barely determines a bias, the two
        // solvers' rounding (cost differences of 1e-15 relative) moves the optimum by more
        // than 1e-9° while staying a millionth of a standard deviation.
        let worst_sigma = (0..n)
            .map(|i| (e.bias_rad[i] - dense.0[i]).abs() / e.std_rad()[i])
            .fold(0.0, f64::max);
        let cost = e.cost.unwrap();
        assert!(
            worst < 1e-9 || worst_sigma < 1e-6 || cost < dense.2 * (1.0 - 1e-12),
            "case {case} ({motion:?}, offsets {offsets_on}): converged {worst:e}° \
             ({worst_sigma:e} σ) from the reference, cost {cost} vs {}",
            dense.2
        );
        agreed += 1;
    }
    (agreed, flagged)
}

/// Known positions with an uncertainty (`std_x`, `std_y`): two sensors and a GPS-tracked
/// target whose positions carry 0.3 km / 0.5 km errors, against a dense LM over the biases
/// and every unit's position with the Gaussian prior as whitened residuals.
#[test]
fn uncertain_known_track_matches_dense() {
    let sensors = vec![
        Sensor::from_degrees("S", 0.0, 0.0, 0.5, Some(3.0)),
        Sensor::from_degrees("R", 60.0, -10.0, 0.8, Some(-2.0)),
    ];
    let a = straight(40.0, 30.0, 0.8, -0.4);
    let schedule = async_schedule(&[1.0, 1.5], &[0.0, 0.3], 40.0);
    let m = timed(&sensors, &[("gps", &a)], &schedule, &[0.0; 2], 1.0, 9);
    let (sx, sy) = (0.3, 0.5);
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // The known points: the truth plus their own error, at every unit's time.
    let known: Vec<(Point, Timestamp)> = (0..m.n_units())
        .map(|u| {
            let p = a(m.unit_time_s(u, 1.0));
            let (ex, ey): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
            (
                Point::new(p.x + sx * ex, p.y + sy * ey),
                m.unit_timestamp(u).unwrap(),
            )
        })
        .collect();
    let points = known
        .iter()
        .map(|(p, t)| KnownPoint {
            target: "gps".into(),
            at: TimeKey::Time(*t),
            x: p.x,
            y: p.y,
            std: Some((sx, sy)),
        })
        .collect();
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        },
    );
    assert!(e.converged());
    // Dense: θ = (β_S, β_R, p_1, …, p_T).
    let n = 2;
    let t_count = m.n_units();
    let residuals = |th: &DVector<f64>, jac: &mut DMatrix<f64>| -> DVector<f64> {
        let rows = m.len() + 2 * t_count;
        *jac = DMatrix::zeros(rows, n + 2 * t_count);
        let mut r = DVector::zeros(rows);
        let mut row = 0;
        for u in 0..t_count {
            let unit = m.unit(u);
            let p = Point::new(th[n + 2 * u], th[n + 2 * u + 1]);
            for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                let s = &sensors[i as usize];
                let sw = 1.0 / s.sigma_rad;
                let h = crate::geometry::bearing_jacobian(&s.position, &p);
                r[row] = sw * wrap_pi(z - th[i as usize] - azimuth(&s.position, &p));
                jac[(row, i as usize)] = -sw;
                jac[(row, n + 2 * u)] = -sw * h[0];
                jac[(row, n + 2 * u + 1)] = -sw * h[1];
                row += 1;
            }
            r[row] = (p.x - known[u].0.x) / sx;
            jac[(row, n + 2 * u)] = 1.0 / sx;
            r[row + 1] = (p.y - known[u].0.y) / sy;
            jac[(row + 1, n + 2 * u + 1)] = 1.0 / sy;
            row += 2;
        }
        r
    };
    let mut th = DVector::zeros(n + 2 * t_count);
    for i in 0..n {
        th[i] = sensors[i].bias_rad.unwrap();
    }
    for u in 0..t_count {
        th[n + 2 * u] = known[u].0.x;
        th[n + 2 * u + 1] = known[u].0.y;
    }
    let mut jac = DMatrix::zeros(0, 0);
    for _ in 0..40 {
        let r = residuals(&th, &mut jac);
        let step = (jac.transpose() * &jac)
            .cholesky()
            .unwrap()
            .solve(&(-(jac.transpose() * r)));
        th += &step;
        if step.amax() < 1e-15 {
            break;
        }
    }
    let r = residuals(&th, &mut jac);
    let cov = (jac.transpose() * &jac).try_inverse().unwrap();
    assert!(e.positions.iter().all(Option::is_some));
    for i in 0..n {
        let d = (e.bias_rad[i] - th[i]).to_degrees().abs();
        assert!(d < 1e-9, "bias {i}: {d:e}°");
        let c = e.covariance_rad2[(i, i)];
        assert!(
            (c - cov[(i, i)]).abs() <= 1e-6 * cov[(i, i)],
            "{c} vs {}",
            cov[(i, i)]
        );
    }
    assert!((e.cost.unwrap() - r.norm_squared()).abs() <= 1e-9 * r.norm_squared());
    assert_eq!(motion_details(&e).target_parameters, 0);
}

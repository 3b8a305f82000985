use super::*;
use crate::config::Config;
use crate::estimator::{Estimate, Estimator};
use crate::ml::MlEstimator;
use crate::mlr::MlrConfig;
use crate::scenario::Scenario;
use crate::simulation::{run_rng, simulate_measurements};

const PAPER_SENSORS: &str = r#"
[[sensors]]
id = "A"
x = 300.0
y = -200.0
sigma_deg = 0.5
bias_deg = -4.0

[[sensors]]
id = "B"
x = 80.0
y = 75.0
sigma_deg = 1.0
bias_deg = 7.0

[[sensors]]
id = "C"
x = 0.0
y = -200.0
sigma_deg = 1.0
bias_deg = -7.0
"#;

const SENSOR_D: &str = r#"
[[sensors]]
id = "D"
x = 260.0
y = 120.0
sigma_deg = 0.8
bias_deg = 3.0
"#;

/// A target standing still at (x, y) for `scans` scans.
fn still(id: &str, x: f64, y: f64, scans: usize) -> String {
    format!(
        "\n[[targets]]\nid = \"{id}\"\nkind = \"parametric\"\nfirst_scan = 1\nscans = {scans}\n\
         x = {{ offset = {x} }}\ny = {{ offset = {y} }}\n"
    )
}

fn scenario(body: &str) -> Scenario {
    Scenario::from_toml_str(&format!("name = \"t\"\n{body}"), "test.toml", "t").unwrap()
}

fn methods() -> Vec<Box<dyn Estimator>> {
    vec![
        Box::new(MlEstimator::new()),
        Box::new(MlrConfig::mlr().check().unwrap()),
        Box::new(MlrConfig::modified().check().unwrap()),
    ]
}

fn not_observable(r: Result<Estimate>) -> (String, Option<f64>) {
    match r {
        Err(Error::NotObservable {
            reason,
            condition_number,
        }) => (reason, condition_number),
        Ok(e) => panic!("{}: estimated {:?}", e.method, e.std_rad()),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn normal_and_chi_square_quantiles() {
    for (p, z) in [
        (0.5, 0.0),
        (0.975, 1.959_963_985),
        (0.999, 3.090_232_306),
        (0.001, -3.090_232_306),
        (0.01, -2.326_347_874),
    ] {
        assert!((normal_quantile(p) - z).abs() < 1e-8, "{p}");
    }
    // Tables of χ²_0.999(ν) against Wilson–Hilferty (2.3 % high at ν = 2, 0.6 % at 10).
    for (nu, q, tol) in [
        (2.0, 13.816, 0.025),
        (10.0, 29.588, 0.007),
        (20.0, 45.315, 0.004),
        (50.0, 86.661, 0.002),
        (100.0, 149.449, 0.001),
    ] {
        let got = chi_square_quantile(0.999, nu);
        assert!((got / q - 1.0).abs() < tol, "ν = {nu}: {got} vs {q}");
    }
}

/// The paper's data with only its first 5, 10 or 20 scans is weak (condition numbers
/// 1e2–1e3 at the estimate) but observable: every method returns an estimate.
#[test]
fn short_paper_tracks_stay_valid() {
    let paper = Scenario::paper();
    for seed in [1, 2, 3, 4] {
        let all = simulate_measurements(&paper, &mut run_rng(seed, 0));
        for k in [5, 10, 20] {
            let m = all.first_scans(k);
            for est in methods() {
                let e = est
                    .estimate(&paper.sensors, &m)
                    .unwrap_or_else(|e| panic!("seed {seed}, {k} scans, {}: {e}", est.method()));
                let cond = check_observable(&paper.sensors, &m, &e.positions).unwrap();
                let t = &target_motion(&paper.sensors, &m, &e.positions)[0];
                eprintln!(
                    "seed {seed} scans {k:>2} {:>4}: cond {cond:.3e}, T² {:.1} (dof {}) vs threshold {:.1}",
                    est.method(),
                    t.t2,
                    t.dof,
                    t.threshold
                );
                assert!(t.moves());
            }
        }
    }
}

#[test]
fn a_static_target_is_rejected_a_moving_one_is_not() {
    let s = scenario(&format!(
        "{PAPER_SENSORS}{}",
        still("T1", 130.0, -100.0, 30)
    ));
    for seed in [1, 2, 3] {
        let m = simulate_measurements(&s, &mut run_rng(seed, 0));
        for est in methods() {
            let (reason, cond) = not_observable(est.estimate(&s.sensors, &m));
            eprintln!("seed {seed} {:>4}: {reason} (cond {cond:?})", est.method());
            assert!(
                reason.contains("target T1 does not move measurably"),
                "{reason}"
            );
            assert!(cond.is_some_and(|c| c > 1e8), "{cond:?}");
        }
    }
    // The same sensors with the target moving: valid, and T² far above the threshold
    // (13 411 against 145.7).
    let paper = Scenario::paper();
    let m = simulate_measurements(&paper, &mut run_rng(1, 0)).first_scans(30);
    let e = MlEstimator::new().estimate(&paper.sensors, &m).unwrap();
    let t = &target_motion(&paper.sensors, &m, &e.positions)[0];
    assert!(t.t2 > 50.0 * t.threshold, "{t:?}");
}

/// With the biases known, the positions fitted to each scan of a static target give
/// `T² ~ χ²(2(K − 1))`: mean 58 for 30 scans (standard deviation of the mean of 20 data
/// sets ≈ 2.4).
#[test]
fn statistic_of_a_static_target_follows_its_chi_square_law() {
    let s = scenario(&format!(
        "{PAPER_SENSORS}{}",
        still("T1", 130.0, -100.0, 30)
    ));
    let table = SensorTable::new(&s.sensors);
    let runs = 20;
    let mut sum = 0.0;
    for run in 0..runs {
        let m = simulate_measurements(&s, &mut run_rng(7, run));
        let mut pos = Vec::new();
        for u in m.units() {
            // Gauss–Newton on the unit's position with the true biases.
            let mut x = Point::new(130.0, -100.0);
            for _ in 0..5 {
                let mut g = Point::zeros();
                for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
                    let sen = &s.sensors[i as usize];
                    let r = crate::angle::wrap_pi(
                        z - sen.bias_rad.unwrap() - crate::geometry::azimuth(&sen.position, &x),
                    );
                    g += table.weighted_jacobian(i as usize, &x) * r;
                }
                x += inverse_psd(position_information(&table, &x, u.sensors)) * g;
            }
            pos.push(Some(x));
        }
        let t = &target_motion(&s.sensors, &m, &pos)[0];
        assert_eq!(t.dof, 58.0);
        sum += t.t2;
    }
    let mean = sum / runs as f64;
    eprintln!("mean T² {mean:.1} over {runs} data sets, dof 58");
    assert!((mean - 58.0).abs() < 10.0, "{mean}");
}

#[test]
fn two_static_targets_with_four_sensors_are_valid_with_three_not() {
    let targets = format!(
        "{}{}",
        still("T1", 130.0, -100.0, 30),
        still("T2", -50.0, 150.0, 30)
    );
    let four = scenario(&format!("{PAPER_SENSORS}{SENSOR_D}{targets}"));
    let three = scenario(&format!("{PAPER_SENSORS}{targets}"));
    for seed in [1, 2] {
        let m = simulate_measurements(&four, &mut run_rng(seed, 0));
        for est in methods() {
            let e = est.estimate(&four.sensors, &m).unwrap();
            let motion = target_motion(&four.sensors, &m, &e.positions);
            assert_eq!(motion.len(), 2);
            assert!(motion.iter().all(|t| !t.moves()), "{motion:?}");
            let cond = check_observable(&four.sensors, &m, &e.positions).unwrap();
            eprintln!(
                "four sensors, seed {seed} {}: cond {cond:.3e}",
                est.method()
            );
        }
        let m = simulate_measurements(&three, &mut run_rng(seed, 0));
        for est in methods() {
            let (reason, _) = not_observable(est.estimate(&three.sensors, &m));
            assert!(
                reason.contains("targets T1, T2 do not move measurably"),
                "{reason}"
            );
        }
    }
}

#[test]
fn a_static_target_beside_a_moving_one_is_valid() {
    let body = format!(
        "{PAPER_SENSORS}{}\n[[targets]]\nid = \"T2\"\nkind = \"parametric\"\nfirst_scan = 1\n\
         scans = 30\nx = {{ offset = 130.0, amplitude = 150.0, omega_rad = 0.06 }}\n\
         y = {{ offset = 30.0, rate = -5.0 }}\n",
        still("T1", 130.0, -100.0, 30)
    );
    let s = scenario(&body);
    let m = simulate_measurements(&s, &mut run_rng(3, 0));
    for est in methods() {
        let e = est.estimate(&s.sensors, &m).unwrap();
        let motion = target_motion(&s.sensors, &m, &e.positions);
        assert!(!motion[0].moves() && motion[1].moves(), "{motion:?}");
    }
}

#[test]
fn a_single_scan_is_rejected() {
    let paper = Scenario::paper();
    let m = simulate_measurements(&paper, &mut run_rng(1, 0)).first_scans(1);
    for est in methods() {
        let (reason, cond) = not_observable(est.estimate(&paper.sensors, &m));
        assert!(reason.contains("singular or ill-conditioned"), "{reason}");
        assert!(cond.is_some_and(|c| c > 1e12), "{cond:?}");
    }
    // Directly, at the true position: rank |S| − 2 = 1 < 3.
    let x = paper.truth().points[0].position;
    let e = check_observable(&paper.sensors, &m, &[Some(x)]).unwrap_err();
    assert!(matches!(e, Error::NotObservable { .. }), "{e}");
}

#[test]
fn co_located_sensors_are_rejected() {
    let body = r#"
[[sensors]]
id = "A"
x = 300.0
y = -200.0
sigma_deg = 0.5
bias_deg = -4.0

[[sensors]]
id = "A2"
x = 300.0
y = -200.0
sigma_deg = 0.5
bias_deg = 2.0

[[sensors]]
id = "C"
x = 0.0
y = -200.0
sigma_deg = 1.0
bias_deg = -7.0

[[targets]]
kind = "parametric"
first_scan = 1
scans = 40
x = { offset = 130.0, amplitude = 150.0, omega_rad = 0.06 }
y = { offset = 30.0, rate = -5.0 }
"#;
    let s = scenario(body);
    let m = simulate_measurements(&s, &mut run_rng(1, 0));
    let truth: Vec<Option<Point>> = s.truth().points.iter().map(|p| Some(p.position)).collect();
    assert!(check_observable(&s.sensors, &m, &truth).is_err());
    for est in methods() {
        not_observable(est.estimate(&s.sensors, &m));
    }
}

#[test]
fn mismatched_positions_are_an_error() {
    let paper = Scenario::paper();
    let m = simulate_measurements(&paper, &mut run_rng(1, 0)).first_scans(3);
    let e = check_observable(&paper.sensors, &m, &[None]).unwrap_err();
    assert!(matches!(e, Error::InvalidParameter { .. }), "{e}");
}

/// The trigonometry-free bound never exceeds the minimised `T²`, for static targets (where it
/// is small) and moving ones (where it proves motion on its own), so leaving out the
/// targets it proves moving cannot change the outcome of the test.
#[test]
fn motion_lower_bound_is_below_the_minimised_t2() {
    let paper = Scenario::paper();
    let table = SensorTable::new(&paper.sensors);
    let mut acc = vec![BearingSpread::default(); paper.sensors.len()];
    let static_target = scenario(&format!("{PAPER_SENSORS}{}", still("T", 130.0, -100.0, 30)));
    let mut proven = 0;
    for (s, scans) in [
        (&paper, 5),
        (&paper, 10),
        (&paper, 100),
        (&static_target, 30),
    ] {
        for seed in 0..10 {
            let m = simulate_measurements(s, &mut run_rng(seed, 0)).first_scans(scans);
            let e = MlEstimator::new().estimate(&s.sensors, &m);
            // Positions at the estimate where there is one, else at the bearing triangulation.
            let positions: Vec<Option<Point>> = match e {
                Ok(e) => e.positions,
                Err(_) => m
                    .units()
                    .map(|u| {
                        crate::geometry::triangulate(
                            &s.sensors[u.sensors[0] as usize].position,
                            u.azimuth_rad[0],
                            &s.sensors[u.sensors[1] as usize].position,
                            u.azimuth_rad[1],
                        )
                        .map(|t| t.point)
                    })
                    .collect(),
            };
            let t = &target_motion(&s.sensors, &m, &positions)[0];
            let units = m
                .units()
                .zip(&positions)
                .filter_map(|(u, x)| x.map(|x| (x, u.sensors)));
            let bound = motion_lower_bound(&table, units, &mut acc);
            assert!(
                bound >= 0.0 && bound <= t.t2 * (1.0 + 1e-12),
                "{scans} scans, seed {seed}: bound {bound} above T² {}",
                t.t2
            );
            if bound >= t.threshold {
                proven += 1;
                assert!(t.moves());
            }
            if !t.moves() {
                assert!(bound < t.threshold);
            }
        }
    }
    // The full paper track proves its motion from the bound alone.
    assert!(proven >= 10, "{proven}");
}

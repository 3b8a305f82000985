//! The bias prior (math.md §15) against independent computations: on random small fields
//! the MAP biases of exact ML equal those of a dense Gauss–Newton minimiser of the full MAP
//! cost over every position and bias, written here from the cost alone, and the reported
//! std is `√diag((J + P⁻¹)⁻¹)` at the estimate; the Bayesian bound of `crlb` is
//! `(J + P⁻¹)⁻¹` formed directly, and tends to the plain bound as the prior widens.

use nalgebra::{DMatrix, DVector};
use passreg::bound::{BoundOptions, bound};
use passreg::geometry::{Point, azimuth};
use passreg::ml::MlConfig;
use passreg::trajectory::{Trajectory, TrajectoryPoint};
use passreg::{Config, Estimator, Measurements, Sensor};

/// A small deterministic generator (xorshift64*), uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A random field: 3–4 sensors, 8–14 units along a random line, noisy bearings with
/// biases of a few degrees; the sensors, the true positions and the measurements.
fn field(rng: &mut Rng) -> (Vec<Sensor>, Vec<Point>, Measurements) {
    let n = 3 + (rng.uniform() * 2.0) as usize;
    let sensors: Vec<Sensor> = (0..n)
        .map(|i| {
            Sensor::from_degrees(
                format!("S{i}"),
                rng.range(-100.0, 100.0),
                rng.range(-100.0, 100.0),
                rng.range(0.3, 1.0),
                Some(rng.range(-3.0, 3.0)),
            )
        })
        .collect();
    let k = 8 + (rng.uniform() * 7.0) as usize;
    let (a, b) = (
        Point::new(rng.range(-300.0, 300.0), rng.range(200.0, 400.0)),
        Point::new(rng.range(-300.0, 300.0), rng.range(-400.0, -200.0)),
    );
    let truth: Vec<Point> = (0..k)
        .map(|j| a + (b - a) * (j as f64 / (k - 1) as f64))
        .filter(|x| sensors.iter().all(|s| (x - s.position).norm() > 20.0))
        .collect();
    let obs: Vec<Vec<(usize, f64)>> = truth
        .iter()
        .map(|x| {
            sensors
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let z =
                        azimuth(&s.position, x) + s.bias_rad.unwrap() + s.sigma_rad * rng.normal();
                    (i, z)
                })
                .collect()
        })
        .collect();
    let m = Measurements::from_units(
        n,
        obs.iter()
            .enumerate()
            .map(|(j, o)| ("", j as i64, o.as_slice())),
    )
    .unwrap();
    (sensors, truth, m)
}

/// The residual `wrap(z − β − h(x))` of sensor `s` at `x`.
fn residual(z: f64, beta: f64, s: &Sensor, x: &Point) -> f64 {
    passreg::angle::wrap_pi(z - beta - azimuth(&s.position, x))
}

/// Dense Gauss–Newton on the full MAP cost `Σ r²/σ² + Σ (β − μ)²/s²` over the unknowns
/// `(β_1..n, x_1, y_1, …, x_K, y_K)`, from `x0` and `beta0`, with step halving. Returns the
/// biases, the Gauss–Newton information of the whole vector at the end, and the cost.
fn dense_map(
    sensors: &[Sensor],
    obs: &[Vec<(usize, f64)>],
    x0: &[Point],
    beta0: &[f64],
    mean: &[f64],
    prior_w: &[f64],
) -> (Vec<f64>, DMatrix<f64>, f64) {
    let n = sensors.len();
    let k = x0.len();
    let dim = n + 2 * k;
    let mut theta = DVector::zeros(dim);
    theta.rows_mut(0, n).copy_from_slice(beta0);
    for (j, x) in x0.iter().enumerate() {
        theta[n + 2 * j] = x.x;
        theta[n + 2 * j + 1] = x.y;
    }
    let point = |t: &DVector<f64>, j: usize| Point::new(t[n + 2 * j], t[n + 2 * j + 1]);
    let cost = |t: &DVector<f64>| {
        let mut c = 0.0;
        for (j, o) in obs.iter().enumerate() {
            for &(i, z) in o {
                let r = residual(z, t[i], &sensors[i], &point(t, j));
                c += r * r / sensors[i].sigma_rad.powi(2);
            }
        }
        for i in 0..n {
            c += prior_w[i] * (t[i] - mean[i]).powi(2);
        }
        c
    };
    let system = |t: &DVector<f64>| {
        let mut h = DMatrix::zeros(dim, dim);
        let mut g = DVector::zeros(dim);
        for (j, o) in obs.iter().enumerate() {
            let x = point(t, j);
            for &(i, z) in o {
                let s = &sensors[i];
                let d = x - s.position;
                let r2 = d.norm_squared();
                // ∂r/∂β = −1, ∂r/∂x = −∂h/∂x, h = atan2(dx, dy).
                let mut a = DVector::zeros(dim);
                a[i] = -1.0;
                a[n + 2 * j] = -d.y / r2;
                a[n + 2 * j + 1] = d.x / r2;
                let w = 1.0 / s.sigma_rad.powi(2);
                let r = residual(z, t[i], s, &x);
                h += w * &a * a.transpose();
                g += w * r * &a;
            }
        }
        for i in 0..n {
            h[(i, i)] += prior_w[i];
            g[i] += prior_w[i] * (t[i] - mean[i]);
        }
        (h, g)
    };
    let mut c = cost(&theta);
    for _ in 0..200 {
        let (h, g) = system(&theta);
        // Gauss–Newton, with a little Levenberg damping where a unit's 2×2 block is
        // singular at the current point (nearly parallel bearings).
        let step = match h.clone().cholesky() {
            Some(ch) => ch.solve(&(-g)),
            None => {
                let damping = 1e-9 * (0..h.nrows()).map(|i| h[(i, i)]).fold(0.0, f64::max);
                let damped = &h + DMatrix::<f64>::identity(h.nrows(), h.nrows()) * damping;
                damped.cholesky().expect("positive definite").solve(&(-g))
            }
        };
        let mut t = 1.0;
        let mut moved = false;
        while t > 1e-6 {
            let trial = &theta + t * &step;
            let ct = cost(&trial);
            if ct <= c {
                theta = trial;
                c = ct;
                moved = true;
                break;
            }
            t *= 0.5;
        }
        if !moved || step.rows(0, n).amax() < 1e-14 {
            break;
        }
    }
    let (h, _) = system(&theta);
    (theta.rows(0, n).iter().copied().collect(), h, c)
}

fn observations(m: &Measurements) -> Vec<Vec<(usize, f64)>> {
    m.units()
        .map(|u| {
            u.sensors
                .iter()
                .zip(u.azimuth_rad)
                .map(|(&i, &z)| (i as usize, z))
                .collect()
        })
        .collect()
}

/// On random small fields with a prior (a flag and, on some sensors, a column of their own
/// with a mean), the MAP biases of exact ML equal the dense minimiser's to 1e-6°, and its
/// std is `√diag((J + P⁻¹)⁻¹)` of the dense information at the estimate.
#[test]
fn map_estimate_matches_a_dense_minimiser_of_the_map_cost() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut checked = 0;
    // More cases on request: PASSREG_PRIOR_CASES=500 cargo test -p passreg --test bias_prior.
    let cases = std::env::var("PASSREG_PRIOR_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(25);
    for case in 0..cases {
        let (mut sensors, truth, m) = field(&mut rng);
        let flag_deg = rng.range(0.5, 5.0);
        if case % 2 == 1 {
            sensors[0].bias_prior_std_rad = Some(rng.range(0.2, 2.0).to_radians());
            sensors[0].bias_prior_mean_rad = Some(rng.range(-2.0, 2.0).to_radians());
        }
        let e = MlConfig::default()
            .bias_prior_std_rad(Some(flag_deg.to_radians()))
            .check()
            .unwrap()
            .estimate(&sensors, &m)
            .unwrap();
        assert!(e.converged(), "case {case}");
        let (mean, w): (Vec<f64>, Vec<f64>) = sensors
            .iter()
            .map(|s| {
                let (mu, sd) = s.bias_prior_rad(Some(flag_deg.to_radians())).unwrap();
                (mu, 1.0 / (sd * sd))
            })
            .unzip();
        // The dense minimiser from the truth, and from the estimate (where it must not
        // move if the estimate is a minimum): the lower of its two optima. From the truth
        // alone it stalls in the flat valleys of a few fields (PASSREG_PRIOR_CASES=500:
        // case 103, cost 4.4521 against the estimate's 4.4450).
        let obs = observations(&m);
        let from_truth = dense_map(&sensors, &obs, &truth, &vec![0.0; sensors.len()], &mean, &w);
        let at: Vec<Point> = (e.positions.iter().zip(&truth))
            .map(|(p, t)| p.unwrap_or(*t))
            .collect();
        let from_estimate = dense_map(&sensors, &obs, &at, e.bias_rad.as_slice(), &mean, &w);
        let (beta, info, _) = if from_estimate.2 < from_truth.2 {
            from_estimate
        } else {
            from_truth
        };
        for (i, b) in beta.iter().enumerate() {
            let d = passreg::angle::wrap_pi(e.bias_rad[i] - b).to_degrees();
            assert!(d.abs() < 1e-6, "case {case} sensor {i}: {d:e}°");
        }
        let cov = info.try_inverse().unwrap();
        for (i, got) in e.std_rad().iter().enumerate() {
            let want = cov[(i, i)].sqrt();
            assert!(
                (got - want).abs() < 1e-6 * want,
                "case {case} sensor {i}: std {got} vs {want}"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, cases);
}

/// The prior changes the estimate: without it the same data give other biases (so the
/// test above cannot pass by ignoring the prior).
#[test]
fn a_prior_moves_the_estimate_and_narrows_its_std() {
    let mut rng = Rng(7);
    let (sensors, _, m) = field(&mut rng);
    let plain = MlConfig::default()
        .check()
        .unwrap()
        .estimate(&sensors, &m)
        .unwrap();
    let map = MlConfig::default()
        .bias_prior_std_rad(Some(0.5f64.to_radians()))
        .check()
        .unwrap()
        .estimate(&sensors, &m)
        .unwrap();
    let moved = (0..sensors.len())
        .map(|i| (plain.bias_rad[i] - map.bias_rad[i]).abs().to_degrees())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "{moved}");
    for i in 0..sensors.len() {
        assert!(map.std_rad()[i] < plain.std_rad()[i]);
    }
}

/// The Bayesian bound is `(J + P⁻¹)⁻¹` with `J` the plain bound's inverse, per sensor
/// (a column overriding the flag), and tends to the plain bound as S grows.
#[test]
fn bayesian_bound_is_the_posterior_of_the_plain_information() {
    let mut rng = Rng(11);
    let (mut sensors, truth, _) = field(&mut rng);
    let traj = Trajectory {
        points: truth
            .iter()
            .enumerate()
            .map(|(j, &p)| TrajectoryPoint {
                target: String::new(),
                scan: j as i64,
                position: p,
            })
            .collect(),
    };
    let plain = bound(&sensors, &traj, &BoundOptions::default())
        .unwrap()
        .crlb
        .covariance_rad2;
    let j = plain.clone().try_inverse().unwrap();
    sensors[1].bias_prior_std_rad = Some(0.3f64.to_radians());
    let s = 2f64.to_radians();
    let with = |sensors: &[Sensor], std: f64| {
        let options = BoundOptions {
            bias_prior_std_rad: Some(std),
            ..Default::default()
        };
        bound(sensors, &traj, &options).unwrap().crlb
    };
    let mut p_inv = DMatrix::zeros(sensors.len(), sensors.len());
    for i in 0..sensors.len() {
        let sd = sensors[i].bias_prior_std_rad.unwrap_or(s);
        p_inv[(i, i)] = 1.0 / (sd * sd);
    }
    let want = (&j + p_inv).try_inverse().unwrap();
    let got = with(&sensors, s);
    for a in 0..sensors.len() {
        for b in 0..sensors.len() {
            let (g, w) = (got.covariance_rad2[(a, b)], want[(a, b)]);
            assert!((g - w).abs() < 1e-9 * want[(a, a)], "({a},{b}): {g} vs {w}");
        }
        assert!(got.std_rad[a] < plain[(a, a)].sqrt());
    }
    // S → ∞ (and no column): the plain bound.
    sensors[1].bias_prior_std_rad = None;
    let wide = with(&sensors, 1e6f64.to_radians());
    for a in 0..sensors.len() {
        let (g, w) = (wide.std_rad[a], plain[(a, a)].sqrt());
        assert!((g - w).abs() < 1e-6 * w, "{a}: {g} vs {w}");
    }
}

/// Short data (the paper's first 10 scans, where the global search finds far minima of
/// nearly equal cost): with a prior of S = 10° every estimate stays within its ±4 S
/// window, while without it some runs land beyond 40° (so the window is what holds them).
#[test]
fn the_global_search_stays_within_the_prior_window() {
    let paper = passreg::scenario::Scenario::paper();
    let (mut far_plain, mut far_map) = (0, 0);
    for run in 0..40 {
        let m = passreg::simulation::simulate_measurements(
            &paper,
            &mut passreg::simulation::run_rng(2007, run),
        )
        .first_scans(10);
        let far = |cfg: MlConfig| match cfg.check().unwrap().estimate(&paper.sensors, &m) {
            Ok(e) => e.bias_rad.iter().any(|b| b.abs().to_degrees() > 40.0) as usize,
            Err(_) => 0,
        };
        far_plain += far(MlConfig::default());
        far_map += far(MlConfig::default().bias_prior_std_rad(Some(10f64.to_radians())));
    }
    assert_eq!(far_map, 0);
    assert!(far_plain > 0, "no run of plain ML went beyond 40°");
}

/// The motion-model path takes the prior too (math.md §15): on `async_four` with `cv` and
/// clock offsets, a narrow prior of sensor A's own pins its bias to the prior's mean and
/// every std is the posterior one, below the plain estimate's.
#[test]
fn the_motion_model_takes_the_prior() {
    let path = format!(
        "{}/../../scenarios/async_four.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let scenario = passreg::scenario::load_scenario(&path).unwrap();
    let m = passreg::simulation::simulate_measurements(
        &scenario,
        &mut passreg::simulation::run_rng(1, 0),
    );
    let motion = passreg::motion::MotionConfig {
        motion: passreg::motion::Motion::Cv,
        estimate_time_offsets: true,
        ..Default::default()
    };
    let cfg = MlConfig::default().motion(motion);
    let plain = cfg
        .clone()
        .check()
        .unwrap()
        .estimate(&scenario.sensors, &m)
        .unwrap();
    let mut sensors = scenario.sensors.clone();
    sensors[0].bias_prior_std_rad = Some(1e-4f64.to_radians());
    sensors[0].bias_prior_mean_rad = Some((-3.5f64).to_radians());
    let map = cfg
        .bias_prior_std_rad(Some(0.05f64.to_radians()))
        .check()
        .unwrap()
        .estimate(&sensors, &m)
        .unwrap();
    assert!(map.converged());
    assert!(
        (map.bias_rad[0].to_degrees() + 3.5).abs() < 1e-3,
        "{}",
        map.bias_rad[0].to_degrees()
    );
    for i in 0..sensors.len() {
        assert!(map.std_rad()[i] < plain.std_rad()[i], "sensor {i}");
    }
}

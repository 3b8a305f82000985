//! Monte Carlo study of MLR and the modified MLR (math.md §4–5, §8), with exact ML
//! (default settings) for comparison.
//!
//! ```text
//! cargo run --release -p passreg --example mlr_study [-- [--seed N] [--min-crossing-deg G] [SCENARIO=RUNS ...]]
//! cargo run --release -p passreg --example mlr_study -- --speed N      # N paper estimates of each MLR
//! ```
//!
//! `--speed N` times N estimates of MLR and of the modified MLR (and exact ML with `--method ml`) on one simulated data set
//! of the paper's scenario (`run_rng(seed, 0)`, ε = 0.0107°) and prints µs per estimate and
//! the iterations; under `valgrind --tool=callgrind` (with `--method mlr` or `--method mmlr`
//! or `--method ml` to time one of them) it gives repeatable instruction counts.
//!
//! `SCENARIO` is a built-in name, a TOML file, or `paper_then_linger` (built here). Defaults:
//! `paper=100 baseline_linger=20 paper_then_linger=20`,
//! seed 2007,
//! ε = 0.0107° (the paper's), γ_min = 10°. Run `r` uses `run_rng(seed, r)`. Prints per
//! sensor the mean error, its standard deviation, the RMSE, the mean of the estimator's own
//! reported standard deviation (degrees), √CRLB and the median
//! number of iterations.

use nalgebra::{DMatrix, DVector};
use passreg::Config;
use passreg::Point;
use passreg::geometry::bearing_jacobian;
use passreg::ml::MlEstimator;
use passreg::mlr::MlrConfig;
use passreg::scenario::{Motion, Scenario, Target, load_scenario};
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Estimator, Method};

/// √CRLB per sensor (degrees) at the scenario's true positions, every sensor at every unit
/// (math.md §7).
fn sqrt_crlb_deg(scenario: &Scenario) -> Vec<f64> {
    let s = &scenario.sensors;
    let n = s.len();
    let w = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        s.iter().map(|q| 1.0 / (q.sigma_rad * q.sigma_rad)),
    ));
    let mut j = DMatrix::zeros(n, n);
    for t in &scenario.targets {
        for x in &t.positions {
            let mut a = DMatrix::zeros(n, 2);
            for (i, q) in s.iter().enumerate() {
                let h = bearing_jacobian(&q.position, x);
                a[(i, 0)] = h[0];
                a[(i, 1)] = h[1];
            }
            let m = (a.transpose() * &w * &a)
                .try_inverse()
                .expect("unit geometry");
            j += &w - &w * &a * m * a.transpose() * &w;
        }
    }
    let c = j.try_inverse().expect("CRLB information singular");
    c.diagonal().iter().map(|v| v.sqrt().to_degrees()).collect()
}

/// The paper's scenario with 40 more scans (101–140) sliding along the A–B baseline from
/// 20 % to 80 % of the way from A to B, 3 km off it on the north-east side: the case of
/// math.md §8 where plain MLR is biased (the same construction as the library's test).
fn paper_then_linger() -> Scenario {
    let mut s = Scenario::paper();
    let (a, b) = (s.sensors[0].position, s.sensors[1].position);
    let d = b - a;
    let normal = Point::new(d.y, -d.x).normalize();
    let mut positions = s.targets[0].positions.clone();
    positions.extend((0..40).map(|k| a + d * (0.2 + 0.6 * k as f64 / 39.0) + normal * 3.0));
    s.name = "paper_then_linger".into();
    s.targets = vec![Target {
        id: String::new(),
        first_scan: 1,
        motion: Motion::Table,
        positions,
    }];
    s
}

fn study(scenario: &Scenario, runs: u64, seed: u64, epsilon_deg: f64, gamma_min_deg: f64) {
    let truth: Vec<f64> = scenario.true_biases_rad();
    let n = truth.len();
    let crlb = sqrt_crlb_deg(scenario);
    println!(
        "\n## scenario `{}`: {runs} runs, seed {seed}, epsilon {epsilon_deg} deg, gamma_min {gamma_min_deg} deg",
        scenario.name
    );
    println!("sqrt(CRLB) deg: {}", fmt(&crlb));
    let data: Vec<_> = (0..runs)
        .map(|r| simulate_measurements(scenario, &mut run_rng(seed, r)))
        .collect();
    for method in [Method::Ml, Method::Mlr, Method::Mmlr] {
        let est: Box<dyn Estimator> = match MlrConfig::for_method(method) {
            Some(config) => Box::new(
                config
                    .epsilon_rad(epsilon_deg.to_radians())
                    .min_crossing_rad(gamma_min_deg.to_radians())
                    .check()
                    .unwrap(),
            ),
            None => Box::new(MlEstimator::new()),
        };
        let mut errors = vec![Vec::new(); n];
        let mut iterations = Vec::new();
        let mut not_converged = 0;
        let mut failures = 0;
        let mut substituted = 0usize;
        let mut own_std = vec![0.0; n];
        let started = std::time::Instant::now();
        for m in &data {
            match est.estimate(&scenario.sensors, m) {
                Ok(e) => {
                    for i in 0..n {
                        errors[i].push((e.bias_rad[i] - truth[i]).to_degrees());
                    }
                    iterations.push(e.iterations);
                    not_converged += usize::from(!e.converged());
                    substituted += e.substituted_units().len();
                    for (o, v) in own_std.iter_mut().zip(e.std_rad().iter()) {
                        *o += v.to_degrees();
                    }
                }
                Err(_) => failures += 1,
            }
        }
        let secs = started.elapsed().as_secs_f64();
        let k = errors[0].len() as f64;
        let mean: Vec<f64> = errors.iter().map(|e| e.iter().sum::<f64>() / k).collect();
        let std: Vec<f64> = errors
            .iter()
            .zip(&mean)
            .map(|(e, m)| (e.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (k - 1.0)).sqrt())
            .collect();
        let rmse: Vec<f64> = errors
            .iter()
            .map(|e| (e.iter().map(|v| v * v).sum::<f64>() / k).sqrt())
            .collect();
        own_std.iter_mut().for_each(|v| *v /= k);
        iterations.sort_unstable();
        let median = iterations.get(iterations.len() / 2).copied().unwrap_or(0);
        println!(
            "{:<13} mean {}  std {}  rmse {}  own std (mean) {}  | iterations median {median} (min {}, max {}), \
             not converged {not_converged}, failed {failures}, substituted units/run {:.1}, {:.1} ms/run",
            method.label(),
            fmt(&mean),
            fmt(&std),
            fmt(&rmse),
            fmt(&own_std),
            iterations.first().unwrap_or(&0),
            iterations.last().unwrap_or(&0),
            substituted as f64 / k,
            1e3 * secs / runs as f64,
        );
    }
}

fn fmt(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:+.4}")).collect();
    format!("[{}]", parts.join(", "))
}

/// `--speed`: `reps` estimates of each selected method on one paper data set.
fn speed(reps: u32, seed: u64, methods: &[Method]) {
    let scenario = Scenario::paper();
    let m = simulate_measurements(&scenario, &mut run_rng(seed, 0));
    for &method in methods {
        let est: Box<dyn Estimator> = match MlrConfig::for_method(method) {
            Some(config) => Box::new(config.epsilon_rad(0.0107f64.to_radians()).check().unwrap()),
            None => Box::new(MlEstimator::new()),
        };
        let started = std::time::Instant::now();
        let mut iterations = 0;
        for _ in 0..reps {
            iterations += est
                .estimate(std::hint::black_box(&scenario.sensors), &m)
                .unwrap()
                .iterations;
        }
        let secs = started.elapsed().as_secs_f64();
        println!(
            "{:<13} {:.1} µs per estimate ({} iterations, {:.2} µs per iteration), {reps} estimates",
            method.label(),
            1e6 * secs / reps as f64,
            iterations / reps as usize,
            1e6 * secs / iterations as f64,
        );
    }
}

fn main() {
    const USAGE: &str = "usage: mlr_study [--seed N] [--min-crossing-deg G] [SCENARIO=RUNS ...] | --speed N [--method ml|mlr|mmlr]";
    let mut seed = 2007;
    let mut gamma_min_deg = 10.0;
    let mut studies: Vec<(String, u64)> = Vec::new();
    let mut speed_reps = None;
    let mut methods = vec![Method::Mlr, Method::Mmlr];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seed" => seed = args.next().and_then(|v| v.parse().ok()).expect(USAGE),
            "--speed" => speed_reps = args.next().and_then(|v| v.parse().ok()),
            "--method" => {
                let m: Method = args.next().and_then(|v| v.parse().ok()).expect(USAGE);
                methods = vec![m];
            }
            "--min-crossing-deg" => {
                gamma_min_deg = args.next().and_then(|v| v.parse().ok()).expect(USAGE)
            }
            other => {
                let (name, runs) = other.split_once('=').expect(USAGE);
                studies.push((name.to_owned(), runs.parse().expect(USAGE)));
            }
        }
    }
    if let Some(reps) = speed_reps {
        speed(reps, seed, &methods);
        return;
    }
    if studies.is_empty() {
        studies = vec![
            ("paper".into(), 100),
            ("baseline_linger".into(), 20),
            ("paper_then_linger".into(), 20),
        ];
    }
    for (name, runs) in studies {
        let scenario = if name == "paper_then_linger" {
            paper_then_linger()
        } else {
            load_scenario(&name).unwrap_or_else(|e| panic!("{e}"))
        };
        if runs > 0 {
            study(&scenario, runs, seed, 0.0107, gamma_min_deg);
        }
    }
}

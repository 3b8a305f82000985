//! Monte Carlo study of the bias prior (math.md §15, issue 20 "Deliver 4"): the paper's
//! scenario cut to its first scans, the true biases drawn from `N(0, S²)` in every run, and
//! exact ML with the prior `N(0, S²)` (a MAP estimate) against MLR (no prior; the paper's
//! ε = 0.0107°) and against the Bayesian bound `(J + P⁻¹)⁻¹`.
//!
//! ```text
//! cargo run --release -p passreg --example prior_study [-- [--runs N] [--scans K] [--std-deg S] [--seed N]]
//! ```
//!
//! Defaults: 300 runs, 15 scans, S = 10°, seed 2007; run `r` draws its biases and its noise
//! from `run_rng(seed, r)`. Prints per sensor the RMSE of ML with the prior and of MLR, the
//! √ of the Bayesian bound (its diagonal, averaged over the runs' bounds: the bound does
//! not depend on the biases, so it is one number), the mean std that ML reports, and the
//! ratios asked for (ML's RMSE / MLR's, ML's RMSE / √bound), and the spread of ML's
//! absolute errors (median, 90 %, largest, and how many are beyond four standard
//! deviations); runs where an estimator
//! failed are counted and left out of its RMSE.

use passreg::bound::{BoundOptions, bound};
use passreg::ml::MlConfig;
use passreg::scenario::Scenario;
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Config, Estimator, Method};
use rand_distr::{Distribution, StandardNormal};

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

#[allow(clippy::needless_range_loop)] // per-sensor sums over parallel arrays
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: u64 = arg(&args, "--runs").map_or(300, |v| v.parse().unwrap());
    let scans: usize = arg(&args, "--scans").map_or(15, |v| v.parse().unwrap());
    let s_deg: f64 = arg(&args, "--std-deg").map_or(10.0, |v| v.parse().unwrap());
    let seed: u64 = arg(&args, "--seed").map_or(2007, |v| v.parse().unwrap());
    let s = s_deg.to_radians();
    let paper = Scenario::paper();
    let n = paper.sensors.len();
    let ml = MlConfig::default()
        .bias_prior_std_rad(Some(s))
        .check()
        .unwrap();
    let mlr = build_estimator(Method::Mlr, &EstimatorSettings::for_scenario(&paper)).unwrap();
    let (mut se_ml, mut se_mlr) = (vec![0.0; n], vec![0.0; n]);
    let (mut ok_ml, mut ok_mlr) = (0usize, 0usize);
    let mut reported = vec![0.0; n];
    let mut abs_ml: Vec<Vec<f64>> = vec![Vec::new(); n];
    let mut bound_var = vec![0.0; n];
    let truth = paper.truth();
    for r in 0..runs {
        let mut rng = run_rng(seed, r);
        let mut scenario = paper.clone();
        for sensor in &mut scenario.sensors {
            let z: f64 = StandardNormal.sample(&mut rng);
            sensor.bias_rad = Some(s * z);
        }
        let m = simulate_measurements(&scenario, &mut rng).first_scans(scans);
        let truth_b = scenario.true_biases_rad();
        let err = |b: f64, i: usize| passreg::angle::wrap_pi(b - truth_b[i]);
        if let Ok(e) = ml.estimate(&paper.sensors, &m) {
            ok_ml += 1;
            for i in 0..n {
                se_ml[i] += err(e.bias_rad[i], i).powi(2);
                abs_ml[i].push(err(e.bias_rad[i], i).abs().to_degrees());
                reported[i] += e.std_rad()[i];
            }
        }
        if let Ok(e) = mlr.estimate(&paper.sensors, &m) {
            ok_mlr += 1;
            for i in 0..n {
                se_mlr[i] += err(e.bias_rad[i], i).powi(2);
            }
        }
        let options = BoundOptions {
            measured: Some(&m),
            bias_prior_std_rad: Some(s),
            ..Default::default()
        };
        let b = bound(&paper.sensors, &truth, &options).unwrap().crlb;
        for i in 0..n {
            bound_var[i] += b.covariance_rad2[(i, i)];
        }
    }
    println!(
        "paper scenario, first {scans} scans, {runs} runs, true biases ~ N(0, {s_deg}²) per run, seed {seed}"
    );
    println!("ML (prior S = {s_deg}°) estimated {ok_ml}/{runs} runs, MLR {ok_mlr}/{runs}");
    println!(
        "{:<7} {:>12} {:>12} {:>14} {:>14} {:>14} {:>16}",
        "sensor",
        "ML_RMSE_deg",
        "MLR_RMSE_deg",
        "sqrt_bound_deg",
        "ML_mean_std",
        "ML/MLR",
        "ML/sqrt_bound"
    );
    for i in 0..n {
        let rml = (se_ml[i] / ok_ml.max(1) as f64).sqrt().to_degrees();
        let rmlr = (se_mlr[i] / ok_mlr.max(1) as f64).sqrt().to_degrees();
        let sb = (bound_var[i] / runs as f64).sqrt().to_degrees();
        let rep = (reported[i] / ok_ml.max(1) as f64).to_degrees();
        abs_ml[i].sort_by(f64::total_cmp);
        let q = |p: f64| abs_ml[i][((abs_ml[i].len() - 1) as f64 * p) as usize];
        let beyond = abs_ml[i].iter().filter(|&&a| a > 4.0 * rep.max(sb)).count();
        println!(
            "{:<7} {:>12.3} {:>12.3} {:>14.3} {:>14.3} {:>14.3} {:>16.3}",
            paper.sensors[i].id,
            rml,
            rmlr,
            sb,
            rep,
            rml / rmlr,
            rml / sb
        );
        println!(
            "        ML |error| median {:.3}, 90 % {:.3}, max {:.3}°; beyond 4 × max(std, √bound): {beyond}",
            q(0.5),
            q(0.9),
            q(1.0)
        );
    }
}

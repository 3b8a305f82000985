//! Tests of the Monte Carlo engine, with an oracle estimator that knows the truth.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{DMatrix, DVector};

use super::config::scan_curve_points;
use super::*;
use crate::angle::wrap_pi;
use crate::error::Error;
use crate::estimator::{Estimate, Method};
use crate::geometry::{Point, azimuth};
use crate::measurements::Measurements;
use crate::sensor::Sensor;

/// A test estimator that knows the true positions: `β̂_i = mean_k wrap(z_i(k) − h_i(x(k)))`,
/// unbiased with covariance `diag(σ_i² / K_i)`. History: 0, β̂/2, β̂ (two iterations).
/// With `flaky`, it fails on about half of the runs (by the parity of the first
/// azimuth in microradians).
struct Oracle {
    method: Method,
    truth: HashMap<(String, i64), Point>,
    flaky: bool,
}

impl Oracle {
    fn boxed(scenario: &Scenario, method: Method, flaky: bool) -> Box<dyn Estimator> {
        let truth = scenario
            .truth()
            .points
            .into_iter()
            .map(|p| ((p.target, p.scan), p.position))
            .collect();
        Box::new(Oracle {
            method,
            truth,
            flaky,
        })
    }
}

impl Estimator for Oracle {
    fn method(&self) -> Method {
        self.method
    }
    fn estimate(&self, sensors: &[Sensor], m: &Measurements) -> Result<Estimate> {
        if self.flaky && ((m.azimuths_rad()[0] * 1e6) as i64) % 2 == 0 {
            return Err(Error::NotObservable {
                reason: "test failure".into(),
                condition_number: None,
            });
        }
        let n = sensors.len();
        let mut sum = DVector::zeros(n);
        let mut count = DVector::<f64>::zeros(n);
        for u in m.units() {
            let p = self.truth[&(m.target_label(u.key).to_owned(), u.key.scan)];
            for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
                let i = i as usize;
                sum[i] += wrap_pi(z - azimuth(&sensors[i].position, &p));
                count[i] += 1.0;
            }
        }
        let bias = sum.component_div(&count);
        let cov = DMatrix::from_diagonal(&DVector::from_iterator(
            n,
            (0..n).map(|i| sensors[i].sigma_rad.powi(2) / count[i]),
        ));
        Ok(Estimate {
            method: self.method,
            history_rad: vec![DVector::zeros(n), &bias * 0.5, bias.clone()],
            bias_rad: bias,
            covariance_rad2: cov,
            termination: crate::Termination::Converged,
            iterations: 2,
            units_used: m.n_units(),
            measurements_used: m.len(),
            positions: vec![None; m.n_units()],
            cost: None,
            details: crate::MethodDetails::Mlr(Default::default()),
            warnings: Vec::new(),
        })
    }
}

fn config(runs: usize) -> MonteCarloConfig {
    MonteCarloConfig {
        runs,
        seed: 42,
        ..MonteCarloConfig::default()
    }
}

#[test]
fn oracle_statistics_are_honest() {
    let s = Scenario::paper();
    let est = vec![Oracle::boxed(&s, Method::Ml, false)];
    let runs = 200;
    let r = run_monte_carlo(&s, &est, &config(runs), None).unwrap();
    let ml = &r.methods["ml"];
    assert_eq!(ml.estimates, runs);
    assert_eq!(ml.failures, 0);
    assert_eq!(ml.convergence_rate, 1.0);
    assert_eq!(ml.iterations.median, Some(2.0));
    for (i, st) in ml.sensors.iter().enumerate() {
        let expected = s.sensors[i].sigma_rad.to_degrees() / 10.0; // σ/√100
        let sd = st.std_deg.unwrap();
        // Relative standard error of a std from 200 samples is 5 %; allow 4 of them.
        assert!(
            (sd / expected - 1.0).abs() < 0.2,
            "{} std {sd} vs {expected}",
            st.id
        );
        let me = st.mean_error_deg.unwrap();
        assert!(
            me.abs() < 4.0 * expected / (runs as f64).sqrt(),
            "mean {me}"
        );
        let rmse = st.rmse_deg.unwrap();
        assert!((rmse * rmse - sd * sd * (runs - 1) as f64 / runs as f64 - me * me).abs() < 1e-9);
        assert!((st.nees.unwrap() - 1.0).abs() < 0.4);
        assert!((st.mean_reported_std_deg.unwrap() - expected).abs() < 1e-9);
        assert!((st.mean_estimate_deg.unwrap() - st.true_bias_deg - me).abs() < 1e-9);
    }
    // χ²₃ has mean 3 and variance 6: the mean of 200 has sd 0.17.
    assert!((ml.nees.unwrap() - 3.0).abs() < 0.7, "nees {:?}", ml.nees);
    assert_eq!(ml.nees_runs, runs);
    // The bound of the paper's scenario (math.md §8).
    let c = r.crlb.std_deg.as_ref().unwrap();
    for (got, want) in c.iter().zip([0.1833, 0.1587, 0.2576]) {
        assert!((got - want).abs() < 5e-4, "crlb {got} vs {want}");
    }
    assert_eq!(ml.sensors[0].crlb_std_deg, Some(c[0]));
    assert!(
        (ml.sensors[0].efficiency.unwrap() - ml.sensors[0].std_deg.unwrap() / c[0]).abs() < 1e-12
    );
    assert_eq!(r.crlb.runs_used, 1);
}

#[test]
fn curves_over_scans_and_iterations() {
    let s = Scenario::paper();
    let est = vec![Oracle::boxed(&s, Method::Ml, false)];
    let r = run_monte_carlo(&s, &est, &config(50), None).unwrap();
    let ml = &r.methods["ml"];
    let ks: Vec<usize> = ml.scan_curve.iter().map(|p| p.scans).collect();
    assert_eq!(ks, (1..=10).map(|j| j * 10).collect::<Vec<_>>());
    assert_eq!(r.crlb_scan_curve.len(), 10);
    // The last point uses all the data: the same as the summary.
    let last = ml.scan_curve.last().unwrap();
    assert_eq!(last.sensors, ml.sensors);
    assert_eq!(r.crlb_scan_curve[9], r.crlb);
    // The oracle's std grows like 1/√k.
    let first = &ml.scan_curve[0];
    let ratio = first.sensors[0].std_deg.unwrap() / last.sensors[0].std_deg.unwrap();
    assert!((ratio / 10f64.sqrt() - 1.0).abs() < 0.35, "ratio {ratio}");
    // Iterations: the start has error −β, the end equals the summary.
    assert_eq!(ml.iteration_curve.len(), 3);
    let start = &ml.iteration_curve[0];
    for (st, sensor) in start.sensors.iter().zip(&s.sensors) {
        assert!((st.mean_error_deg.unwrap() + sensor.bias_rad.unwrap().to_degrees()).abs() < 1e-12);
        assert!(st.std_deg.unwrap() < 1e-12);
    }
    let end = &ml.iteration_curve[2];
    assert_eq!(end.sensors[1].mean_error_deg, ml.sensors[1].mean_error_deg);
    assert_eq!(end.active_runs, 50);
    assert_eq!(scan_curve_points(25, Some(10)), vec![10, 20, 25]);
    assert_eq!(scan_curve_points(20, Some(10)), vec![10, 20]);
    assert!(scan_curve_points(20, None).is_empty());
    assert!(scan_curve_points(20, Some(0)).is_empty());
}

#[test]
fn failures_are_counted_not_fatal() {
    let s = Scenario::paper();
    let est = vec![
        Oracle::boxed(&s, Method::Ml, false),
        Oracle::boxed(&s, Method::Mlr, true),
    ];
    let mut cfg = config(40);
    cfg.keep_runs = true;
    let r = run_monte_carlo(&s, &est, &cfg, None).unwrap();
    let mlr = &r.methods["mlr"];
    assert_eq!(mlr.estimates + mlr.failures, 40);
    let runs = r.run_estimates.as_ref().unwrap();
    let failed = runs
        .iter()
        .filter(|r| r.methods["mlr"].error.is_some())
        .count();
    assert_eq!(failed, mlr.failures);
    assert!(
        mlr.failures > 5 && mlr.failures < 35,
        "{} failures",
        mlr.failures
    );
    assert_eq!(mlr.failure_reasons.len(), 1);
    assert_eq!(mlr.failure_reasons[0].count, mlr.failures);
    assert!(mlr.failure_reasons[0].message.contains("test failure"));
    assert_eq!(mlr.sensors[0].std_deg.is_some(), mlr.estimates > 1);
    assert_eq!(r.methods["ml"].failures, 0);
    assert_eq!(runs[3].methods["ml"].bias_deg.as_ref().unwrap().len(), 3);
}

#[test]
fn same_report_on_one_and_two_threads() {
    let s = crate::scenario::load_scenario("four_sensors").unwrap();
    let est = vec![
        Oracle::boxed(&s, Method::Ml, false),
        Oracle::boxed(&s, Method::Mmlr, true),
    ];
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let calls = AtomicUsize::new(0);
        let progress = |_: usize| {
            calls.fetch_add(1, Ordering::Relaxed);
        };
        let mut r = pool
            .install(|| run_monte_carlo(&s, &est, &config(24), Some(&progress)))
            .unwrap();
        assert_eq!(calls.load(Ordering::Relaxed), 24);
        assert_eq!(r.timings.threads, threads);
        r.timings = Timings::default();
        r
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    // Missed detections make the bound depend on the run: averaged over the runs.
    assert_eq!(one.crlb.runs_used, 24);
    assert!(one.crlb.std_deg.is_some());
}

#[test]
fn bad_configurations_are_rejected() {
    let s = Scenario::paper();
    let est = vec![Oracle::boxed(&s, Method::Ml, false)];
    assert!(
        run_monte_carlo(&s, &est, &config(0), None)
            .unwrap_err()
            .is_input_error()
    );
    assert!(
        run_monte_carlo(&s, &[], &config(1), None)
            .unwrap_err()
            .is_input_error()
    );
    let twice = vec![
        Oracle::boxed(&s, Method::Ml, false),
        Oracle::boxed(&s, Method::Ml, false),
    ];
    let e = run_monte_carlo(&s, &twice, &config(1), None).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
}

#[test]
fn report_serialises_in_degrees_without_nan() {
    let s = Scenario::paper();
    let est = vec![Oracle::boxed(&s, Method::Ml, false)];
    let r = run_monte_carlo(&s, &est, &config(1), None).unwrap();
    // One run: no std; serialised as null.
    let v = serde_json::to_value(&r).unwrap();
    let a = &v["methods"]["ml"]["sensors"][0];
    assert_eq!(a["id"], "A");
    assert!(a["std_deg"].is_null());
    assert!(a["mean_error_deg"].is_number());
    assert!(v["crlb"]["std_deg"][0].is_number());
    assert!(v["timings"]["methods"]["ml"]["mean_us"].is_number());
    let back: MonteCarloReport = serde_json::from_value(v).unwrap();
    assert_eq!(back.methods["ml"].sensors, r.methods["ml"].sensors);
}

/// The report without its timings (the only part that differs between identical runs).
fn untimed(mut r: MonteCarloReport) -> MonteCarloReport {
    r.timings = Timings::default();
    r
}

#[test]
fn split_runs_reduce_to_the_one_shot_report() {
    for (name, runs) in [("paper", 12usize), ("four_sensors", 11)] {
        let s = crate::scenario::load_scenario(name).unwrap();
        let est = vec![
            Oracle::boxed(&s, Method::Ml, false),
            Oracle::boxed(&s, Method::Mmlr, true),
        ];
        let mut cfg = config(runs);
        cfg.keep_runs = true;
        let one_shot = untimed(run_monte_carlo(&s, &est, &cfg, None).unwrap());
        let n = runs as u64;
        for cuts in [
            vec![],
            vec![1],
            vec![5],
            vec![n - 1],
            vec![2, 3, 7],
            vec![0, 4, n],
        ] {
            let mut bounds = vec![0];
            bounds.extend(&cuts);
            bounds.push(n);
            let mut results = Vec::new();
            for w in bounds.windows(2) {
                results.extend(run_range(&s, &est, &cfg, w[0]..w[1]).unwrap());
            }
            assert_eq!(results.len(), runs);
            // Any order: the reduction sorts by run.
            results.reverse();
            let swept = untimed(reduce(&s, &cfg, &results).unwrap());
            assert_eq!(swept, one_shot, "{name} cut at {cuts:?}");
        }
        // Through JSON, the wire format of a distributed sweep: bit for bit the same.
        let wire = serde_json::to_string(&run_range(&s, &est, &cfg, 0..n).unwrap()).unwrap();
        let back: Vec<RunResult> = serde_json::from_str(&wire).unwrap();
        assert_eq!(
            untimed(reduce(&s, &cfg, &back).unwrap()),
            one_shot,
            "{name} via JSON"
        );
        assert_eq!(serde_json::to_string(&back).unwrap(), wire);
    }
}

#[test]
fn real_estimators_split_and_merge_identically() {
    use crate::settings::{EstimatorSettings, build_estimators};
    let s = crate::scenario::load_scenario("four_sensors").unwrap();
    let est = build_estimators(
        &Method::all().collect::<Vec<_>>(),
        &EstimatorSettings::for_scenario(&s),
    )
    .unwrap();
    let cfg = MonteCarloConfig {
        runs: 5,
        seed: 3,
        scan_step: Some(30),
        iteration_curve: true,
        keep_runs: true,
        ..Default::default()
    };
    let one_shot = untimed(run_monte_carlo(&s, &est, &cfg, None).unwrap());
    let mut results = run_range(&s, &est, &cfg, 3..5).unwrap();
    let wire = serde_json::to_string(&run_range(&s, &est, &cfg, 0..3).unwrap()).unwrap();
    results.extend(serde_json::from_str::<Vec<RunResult>>(&wire).unwrap());
    let swept = untimed(reduce(&s, &cfg, &results).unwrap());
    assert_eq!(swept, one_shot);
    assert_eq!(
        serde_json::to_string(&swept).unwrap(),
        serde_json::to_string(&one_shot).unwrap()
    );
}

#[test]
fn failed_runs_keep_the_estimator_error() {
    let s = Scenario::paper();
    let est = vec![
        Oracle::boxed(&s, Method::Ml, false),
        Oracle::boxed(&s, Method::Mlr, true),
    ];
    let cfg = config(20);
    let results = run_range(&s, &est, &cfg, 0..20).unwrap();
    let failed: Vec<&Error> = results
        .iter()
        .filter_map(|r| r.methods[1].full.result.as_ref().err())
        .collect();
    assert!(!failed.is_empty());
    for e in &failed {
        assert!(
            matches!(e, Error::NotObservable { reason, .. } if reason == "test failure"),
            "{e:?}"
        );
    }
    let back: Vec<RunResult> =
        serde_json::from_str(&serde_json::to_string(&results).unwrap()).unwrap();
    for (a, b) in results.iter().zip(&back) {
        match (&a.methods[1].full.result, &b.methods[1].full.result) {
            (Err(x), Err(y)) => {
                assert_eq!(x.to_string(), y.to_string());
                assert!(matches!(y, Error::NotObservable { .. }));
            }
            (Ok(x), Ok(y)) => assert_eq!(x, y),
            _ => panic!("run {} changed its outcome", a.run),
        }
    }
    let report = reduce(&s, &cfg, &results).unwrap();
    assert_eq!(report.methods["mlr"].failures, failed.len());
    assert_eq!(report.methods["mlr"].failure_reasons[0].count, failed.len());
    // The warnings name the failed runs with their reason; ML, whose runs all worked, has none.
    assert_eq!(
        report.warnings(&[Method::Ml, Method::Mlr]),
        vec![crate::warning::Warning::new(
            crate::warning::WarningCode::RunsFailed,
            format!(
                "mlr: {} of 20 runs failed (biases not observable: test failure)",
                failed.len()
            )
        )]
    );
    assert_eq!(report.every_estimate_failed(), None);
}

#[test]
fn reduce_rejects_runs_of_another_experiment() {
    let s = Scenario::paper();
    let est = vec![Oracle::boxed(&s, Method::Ml, false)];
    let cfg = config(6);
    let message = |r: Result<MonteCarloReport>| match r {
        Err(Error::InvalidParameter { name, message }) => {
            assert_eq!(name, "results");
            message
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted"),
    };
    let all = || run_range(&s, &est, &cfg, 0..6).unwrap();
    // A run missing, a run twice, too many runs.
    let mut r = all();
    r.remove(2);
    assert!(message(reduce(&s, &cfg, &r)).contains("run 2 is missing"));
    let mut r = all();
    r.extend(run_range(&s, &est, &cfg, 4..5).unwrap());
    assert!(message(reduce(&s, &cfg, &r)).contains("run 4 is twice"));
    let mut r = all();
    r.truncate(5);
    let fewer = MonteCarloConfig {
        runs: 4,
        ..cfg.clone()
    };
    assert!(message(reduce(&s, &fewer, &r)).contains("5 runs given"));
    assert!(message(reduce(&s, &cfg, &[])).contains("0 runs given"));
    // Another seed, scan curve, set of methods, scenario.
    let other_seed = MonteCarloConfig {
        seed: 43,
        ..cfg.clone()
    };
    assert!(message(reduce(&s, &other_seed, &all())).contains("seed 42, not 43"));
    let other_curve = MonteCarloConfig {
        scan_step: Some(25),
        ..cfg.clone()
    };
    assert!(message(reduce(&s, &other_curve, &all())).contains("scan curve"));
    let mut r = all();
    let two = vec![
        Oracle::boxed(&s, Method::Ml, false),
        Oracle::boxed(&s, Method::Mlr, false),
    ];
    r[3] = run_range(&s, &two, &cfg, 3..4).unwrap().remove(0);
    assert!(message(reduce(&s, &cfg, &r)).contains("other methods"));
    let four = crate::scenario::load_scenario("four_sensors").unwrap();
    let msg = message(reduce(&four, &cfg, &all()));
    assert!(
        msg.contains("scan curve") || msg.contains("sensors"),
        "{msg}"
    );
    // Ranges outside the experiment.
    for bad in [5..7, 0..7] {
        let e = run_range(&s, &est, &cfg, bad).unwrap_err();
        assert!(e.to_string().contains("not within"), "{e}");
    }
    assert!(run_range(&s, &est, &cfg, 6..6).unwrap().is_empty());
    assert!(run_range(&s, &[], &cfg, 0..1).unwrap_err().is_input_error());
}

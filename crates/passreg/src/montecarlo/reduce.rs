//! The reduction: every run's outcomes, in run order, into the report.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::DMatrix;

use super::config::{MonteCarloConfig, check_runs, scan_curve_points};
use super::report::{
    CrlbSummary, FailureCount, MethodReport, MethodTiming, MonteCarloReport, RunEstimate,
    RunEstimates, ScanCurvePoint, SensorTruth, Timings,
};
use super::run::{Fit, Outcome, RunResult, bound, needs_per_run_bound};
use super::stats::{fits, iteration_curve, iteration_stats, median, summarise, summarise_bound};
use crate::error::{Error, Result};
use crate::estimator::Method;
use crate::scenario::Scenario;
use crate::simulation::{run_rng, simulate_measurements};

/// Reduces the runs `0..config.runs` of an experiment into its report. `results` may come
/// in any order and from any number of [`super::run_range`] calls (on other threads,
/// processes or machines, through serde); the report equals the one of
/// [`super::run_monte_carlo`] with the same scenario, estimators and `config`, apart from
/// [`MonteCarloReport::timings`] (whose `total_s` and `threads` are the reduction's own).
///
/// Fails with [`Error::InvalidParameter`] (`results`) when the runs are not exactly
/// `0..config.runs` of `config.seed` with the same methods and curve, or do not fit the
/// scenario's sensors.
pub fn reduce(
    scenario: &Scenario,
    config: &MonteCarloConfig,
    results: &[RunResult],
) -> Result<MonteCarloReport> {
    let started = Instant::now();
    check_runs(config)?;
    let ks = scan_curve_points(scenario.max_scans(), config.scan_step);
    let results = in_run_order(scenario, config, &ks, results)?;
    let (crlb, crlb_scan_curve, crlb_s) = bounds(scenario, config, &ks, &results);
    let sensor_ids: Vec<&str> = scenario.sensors.iter().map(|s| s.id.as_str()).collect();
    let truth_rad = scenario.true_biases_rad();
    let mut methods = BTreeMap::new();
    let mut timing = BTreeMap::new();
    for (j, run) in results[0].methods.iter().enumerate() {
        let method = run.method;
        let full: Vec<&Outcome> = results.iter().map(|r| &r.methods[j].full).collect();
        let (summary, nees, nees_runs) =
            summarise(&full, &sensor_ids, &truth_rad, crlb.std_deg.as_deref());
        let kept = fits(&full);
        let converged = kept.iter().filter(|k| k.converged).count();
        let mean_of = |f: &dyn Fn(&Fit) -> f64| {
            (!kept.is_empty()).then(|| kept.iter().map(|k| f(k)).sum::<f64>() / kept.len() as f64)
        };
        let scan_curve = ks
            .iter()
            .enumerate()
            .map(|(p, &k)| {
                let outs: Vec<&Outcome> = results
                    .iter()
                    .map(|r| &r.methods[j].scan_curve[p])
                    .collect();
                let std = crlb_scan_curve[p].std_deg.as_deref();
                scan_curve_point(k, &outs, &sensor_ids, &truth_rad, std, config.runs)
            })
            .collect();
        let iteration_curve = if config.iteration_curve {
            iteration_curve(&kept, &sensor_ids, &truth_rad)
        } else {
            Vec::new()
        };
        methods.insert(
            method.name().to_owned(),
            MethodReport {
                method,
                label: method.label().to_owned(),
                estimates: kept.len(),
                failures: config.runs - kept.len(),
                failure_reasons: failure_reasons(&full),
                converged,
                convergence_rate: converged as f64 / config.runs as f64,
                iterations: iteration_stats(kept.iter().map(|k| k.iterations).collect()),
                nees,
                nees_runs,
                mean_units_used: mean_of(&|k| k.units_used as f64),
                mean_substituted_units: mean_of(&|k| k.substituted as f64),
                mean_skipped_units: mean_of(&|k| k.skipped as f64),
                sensors: summary,
                scan_curve,
                iteration_curve,
            },
        );
        timing.insert(method.name().to_owned(), method_timing(&results, j));
    }
    let run_estimates = config.keep_runs.then(|| {
        results
            .iter()
            .map(|res| RunEstimates {
                run: res.run,
                methods: res
                    .methods
                    .iter()
                    .map(|m| (m.method.name().to_owned(), run_estimate(&m.full)))
                    .collect(),
            })
            .collect()
    });
    Ok(MonteCarloReport {
        scenario: scenario.name.clone(),
        runs: config.runs,
        seed: config.seed,
        sensors: sensor_truths(scenario),
        crlb,
        crlb_scan_curve,
        methods,
        run_estimates,
        timings: Timings {
            total_s: started.elapsed().as_secs_f64(),
            threads: rayon::current_num_threads(),
            simulate_s: results.iter().map(|r| r.simulate_s).sum(),
            crlb_s,
            methods: timing,
        },
    })
}

/// The results sorted by run, after checking that they are the runs `0..config.runs` of
/// this experiment (one each, same seed, methods and curve, vectors of the sensors' size),
/// so that the reduction below cannot index out of bounds.
fn in_run_order<'a>(
    scenario: &Scenario,
    config: &MonteCarloConfig,
    ks: &[usize],
    results: &'a [RunResult],
) -> Result<Vec<&'a RunResult>> {
    let bad = |message: String| Error::InvalidParameter {
        name: "results".into(),
        message,
    };
    let mut sorted: Vec<&RunResult> = results.iter().collect();
    sorted.sort_by_key(|r| r.run);
    for (expected, r) in (0u64..).zip(&sorted) {
        if r.run != expected {
            let what = if r.run < expected { "twice" } else { "missing" };
            let run = if r.run < expected { r.run } else { expected };
            return Err(bad(format!("run {run} is {what}")));
        }
    }
    if sorted.len() != config.runs {
        return Err(bad(format!(
            "{} runs given, the experiment has {}",
            sorted.len(),
            config.runs
        )));
    }
    let methods: Vec<Method> = sorted[0].methods.iter().map(|m| m.method).collect();
    if methods.is_empty() {
        return Err(bad("run 0 has no method".into()));
    }
    let n = scenario.sensors.len();
    let per_run_bound = needs_per_run_bound(scenario);
    for r in &sorted {
        let run = r.run;
        if r.seed != config.seed {
            return Err(bad(format!(
                "run {run} has seed {}, not {}",
                r.seed, config.seed
            )));
        }
        if r.scan_curve != ks {
            return Err(bad(format!(
                "run {run} has the scan curve {:?}, not {ks:?}",
                r.scan_curve
            )));
        }
        if !r
            .methods
            .iter()
            .map(|m| m.method)
            .eq(methods.iter().copied())
        {
            return Err(bad(format!("run {run} has other methods than run 0")));
        }
        for m in &r.methods {
            let sized = |f: &Fit| {
                f.error_rad.len() == n
                    && f.estimate_rad.len() == n
                    && f.var_rad2.len() == n
                    && f.history_error_rad.iter().all(|h| h.len() == n)
            };
            let ok = m.scan_curve.len() == ks.len()
                && std::iter::once(&m.full)
                    .chain(&m.scan_curve)
                    .all(|o| o.result.as_ref().map_or(true, sized));
            if !ok {
                return Err(bad(format!(
                    "run {run} of {} does not fit the scenario's {n} sensors and scan curve",
                    m.method
                )));
            }
        }
        let bounds_ok = match &r.bounds {
            None => !per_run_bound,
            Some(b) => {
                per_run_bound
                    && b.len() == ks.len() + 1
                    && b.iter()
                        .flatten()
                        .all(|c| c.len() == n && c.iter().all(|row| row.len() == n))
            }
        };
        if !bounds_ok {
            return Err(bad(format!(
                "run {run} has bounds that do not fit the scenario"
            )));
        }
    }
    Ok(sorted)
}

/// The bound over all scans and over the first `k` scans, and the time spent on bounds.
/// With missed detections every run has its own bound: they are averaged. Otherwise every
/// run has the same (unit, sensor) pairs, and one bound, from run 0's data, is for all.
fn bounds(
    scenario: &Scenario,
    config: &MonteCarloConfig,
    ks: &[usize],
    results: &[&RunResult],
) -> (CrlbSummary, Vec<CrlbSummary>, f64) {
    let mut crlb_s: f64 = results.iter().map(|r| r.crlb_s).fold(0.0, |a, b| a + b);
    if needs_per_run_bound(scenario) {
        let matrices: Vec<Vec<Option<DMatrix<f64>>>> = results
            .iter()
            .map(|r| {
                r.bounds
                    .iter()
                    .flatten()
                    .map(|b| b.as_ref().map(|rows| matrix(rows)))
                    .collect()
            })
            .collect();
        let avg = |j: usize, scans: usize| {
            summarise_bound(scans, matrices.iter().map(|c| c[j].as_ref()), config.runs)
        };
        let full = avg(0, scenario.max_scans());
        let curve = ks.iter().enumerate().map(|(j, &k)| avg(j + 1, k)).collect();
        return (full, curve, crlb_s);
    }
    let t = Instant::now();
    let sensors = &scenario.sensors;
    let truth = scenario.truth();
    let m = simulate_measurements(scenario, &mut run_rng(config.seed, 0));
    let one =
        |mk: &crate::measurements::Measurements, scans: usize| match bound(sensors, &truth, mk) {
            Ok(c) => summarise_bound(scans, std::iter::once(Some(&c)), 1),
            Err(e) => CrlbSummary {
                scans,
                std_deg: None,
                covariance_deg2: None,
                runs_used: 0,
                note: Some(e.to_string()),
            },
        };
    let full = one(&m, scenario.max_scans());
    let curve = ks.iter().map(|&k| one(&m.first_scans(k), k)).collect();
    crlb_s += t.elapsed().as_secs_f64();
    (full, curve, crlb_s)
}

/// A square matrix from its rows.
fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    let n = rows.len();
    DMatrix::from_fn(n, n, |i, j| rows[i][j])
}

/// The statistics of one point of the scan curve.
fn scan_curve_point(
    scans: usize,
    outs: &[&Outcome],
    ids: &[&str],
    truth_rad: &[f64],
    crlb_std_deg: Option<&[f64]>,
    runs: usize,
) -> ScanCurvePoint {
    let (sensors, nees, _) = summarise(outs, ids, truth_rad, crlb_std_deg);
    let ok = fits(outs);
    ScanCurvePoint {
        scans,
        estimates: ok.len(),
        failures: outs.len() - ok.len(),
        convergence_rate: ok.iter().filter(|k| k.converged).count() as f64 / runs as f64,
        nees,
        mean_iterations: (!ok.is_empty())
            .then(|| ok.iter().map(|k| k.iterations as f64).sum::<f64>() / ok.len() as f64),
        sensors,
    }
}

/// The distinct error messages (the first five, in run order) with their counts.
fn failure_reasons(outs: &[&Outcome]) -> Vec<FailureCount> {
    let mut reasons: Vec<FailureCount> = Vec::new();
    for o in outs {
        if let Err(e) = &o.result {
            let message = e.to_string();
            if let Some(f) = reasons.iter_mut().find(|f| f.message == message) {
                f.count += 1;
            } else if reasons.len() < 5 {
                reasons.push(FailureCount { message, count: 1 });
            }
        }
    }
    reasons
}

/// The estimation times of method `j`.
fn method_timing(results: &[&RunResult], j: usize) -> MethodTiming {
    let mut times: Vec<f64> = results.iter().map(|r| r.methods[j].full.seconds).collect();
    let total_s: f64 = times.iter().sum();
    times.sort_by(f64::total_cmp);
    MethodTiming {
        estimates: times.len(),
        total_s,
        mean_us: total_s / times.len() as f64 * 1e6,
        median_us: median(&times).unwrap_or(0.0) * 1e6,
        scan_curve_s: results
            .iter()
            .flat_map(|r| r.methods[j].scan_curve.iter().map(|c| c.seconds))
            .fold(0.0, |a, b| a + b), // `sum` of nothing is −0.0
    }
}

/// One run's estimate in degrees (with [`MonteCarloConfig::keep_runs`]).
fn run_estimate(o: &Outcome) -> RunEstimate {
    match &o.result {
        Ok(k) => RunEstimate {
            bias_deg: Some(k.estimate_rad.iter().map(|b| b.to_degrees()).collect()),
            std_deg: Some(
                k.var_rad2
                    .iter()
                    .map(|v| v.max(0.0).sqrt().to_degrees())
                    .collect(),
            ),
            converged: k.converged,
            iterations: k.iterations,
            error: None,
        },
        Err(e) => RunEstimate {
            bias_deg: None,
            std_deg: None,
            converged: false,
            iterations: 0,
            error: Some(e.to_string()),
        },
    }
}

/// The scenario's sensors with their true values, in degrees.
fn sensor_truths(scenario: &Scenario) -> Vec<SensorTruth> {
    scenario
        .sensors
        .iter()
        .zip(&scenario.detection_probability)
        .map(|(s, &pd)| SensorTruth {
            id: s.id.clone(),
            x: s.position.x,
            y: s.position.y,
            sigma_deg: s.sigma_rad.to_degrees(),
            bias_deg: s.bias_rad.unwrap_or(0.0).to_degrees(),
            detection_probability: pd,
        })
        .collect()
}

//! The Monte Carlo engine: many simulated runs of a scenario, every chosen estimator on
//! the same measurements, statistics per method and sensor.
//!
//! # API
//!
//! ```text
//! run_monte_carlo(&scenario, &estimators: &[Box<dyn Estimator>], &MonteCarloConfig, progress)
//!     -> Result<MonteCarloReport>
//! ```
//!
//! * Run `r` (0-based) simulates with [`run_rng`]`(seed, r)` and gives the **same**
//!   measurements to every estimator. Runs execute in parallel with rayon (the current
//!   pool: wrap the call in `ThreadPool::install` to choose the threads); results are
//!   collected per run and reduced **in run order**, so the report, apart from
//!   [`MonteCarloReport::timings`], is identical on 1 or many threads.
//! * `progress`, when given, is called once per finished run with the number of runs
//!   finished so far (from worker threads; each value `1..=runs` once, not necessarily in
//!   order): drive a progress bar with `inc(1)` or `set_position`.
//! * An estimator error in a run is counted in [`MethodReport::failures`] (with its
//!   message), never fatal.
//! * Everything in the report is in **degrees** (names end in `_deg`), serde-serialisable.
//!   `methods` is keyed by the method name (`ml`, `mlr`, `mmlr`). Undefined statistics
//!   (no successful run, a singular bound) are `None` (JSON `null`), never NaN.
//! * Curves: [`MethodReport::scan_curve`] repeats the statistics on
//!   `Measurements::first_scans(k)` for `k = step, 2·step, …, N` (always ending at the
//!   full `N`; [`MonteCarloConfig::scan_step`]), with the CRLB of the same data;
//!   [`MethodReport::iteration_curve`] gives the error of β̂ after iteration `j`
//!   (`Estimate::history_rad[j]`, runs that stopped earlier padded with their final value).
//!
//! Statistics, for the errors `e_r = wrap(β̂_r − β)` of the `M` successful runs of a method:
//! mean `ē = Σ e_r / M`, standard deviation `s = √(Σ (e_r − ē)² / (M − 1))`, RMSE
//! `√(Σ e_r² / M)`, efficiency `s / √CRLB_ii`, NEES `Σ e_rᵀ P_r⁻¹ e_r / M` with `P_r` the
//! estimator's own covariance (expected value: the number of sensors) and per sensor
//! `Σ e_r,i² / P_r,ii / M` (expected 1).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::angle::wrap_pi;
use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method};
use crate::measurements::Measurements;
use crate::scenario::Scenario;
use crate::sensor::Sensor;
use crate::simulation::{run_rng, simulate_measurements};
use crate::trajectory::Trajectory;

/// Settings of a Monte Carlo experiment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MonteCarloConfig {
    /// Number of runs, ≥ 1.
    pub runs: usize,
    /// Seed; run `r` uses ChaCha8 stream `r` of this seed ([`run_rng`]).
    pub seed: u64,
    /// Step of the curve over the number of scans used: `k = step, 2·step, …, N`.
    /// `None` (or `Some(0)`): no scan curve (the fastest).
    pub scan_step: Option<usize>,
    /// Record the curve over iterations ([`MethodReport::iteration_curve`]).
    pub iteration_curve: bool,
    /// Keep every run's estimates in [`MonteCarloReport::run_estimates`].
    pub keep_runs: bool,
}

impl Default for MonteCarloConfig {
    /// 100 runs, seed 1, scan curve every 10 scans, iteration curve, no per-run records.
    fn default() -> Self {
        MonteCarloConfig {
            runs: 100,
            seed: 1,
            scan_step: Some(10),
            iteration_curve: true,
            keep_runs: false,
        }
    }
}

/// The result of [`run_monte_carlo`]. Degrees throughout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloReport {
    /// The scenario's name.
    pub scenario: String,
    /// Number of runs.
    pub runs: usize,
    /// The seed.
    pub seed: u64,
    /// The sensors with their true biases, in sensor order.
    pub sensors: Vec<SensorTruth>,
    /// The Cramér–Rao bound over all scans.
    pub crlb: CrlbSummary,
    /// The CRLB over the first `k` scans, for every `k` of the scan curve.
    pub crlb_scan_curve: Vec<CrlbSummary>,
    /// Statistics per method, keyed by the method name (`ml`, `mlr`, `mmlr`).
    pub methods: BTreeMap<String, MethodReport>,
    /// The estimates of every run, when [`MonteCarloConfig::keep_runs`] is set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_estimates: Option<Vec<RunEstimates>>,
    /// Wall and CPU times; the only part of the report that changes between identical runs.
    pub timings: Timings,
}

/// A sensor and its true values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorTruth {
    /// Sensor id.
    pub id: String,
    /// Position x.
    pub x: f64,
    /// Position y.
    pub y: f64,
    /// Noise standard deviation σ, degrees.
    pub sigma_deg: f64,
    /// True bias β, degrees.
    pub bias_deg: f64,
    /// Detection probability.
    pub detection_probability: f64,
}

/// The Cramér–Rao lower bound of the biases for some data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrlbSummary {
    /// Number of scans used (the full data: the largest number of scans of a target).
    pub scans: usize,
    /// `√CRLB_ii` per sensor, degrees; `None` when the biases are not observable.
    pub std_deg: Option<Vec<f64>>,
    /// The bound, degrees², when observable.
    pub covariance_deg2: Option<Vec<Vec<f64>>>,
    /// Number of runs the bound was averaged over (1 when every sensor always reports:
    /// the bound is the same in every run; otherwise every run's bound of its own
    /// detections, averaged over the runs where it exists).
    pub runs_used: usize,
    /// Why the bound is missing, when it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// Statistics of one method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodReport {
    /// The method.
    pub method: Method,
    /// Its label (`exact ML`, `MLR`, `modified MLR`).
    pub label: String,
    /// Runs where the estimator returned an estimate.
    pub estimates: usize,
    /// Runs where it returned an error.
    pub failures: usize,
    /// The distinct error messages (first five, in run order) with their counts.
    pub failure_reasons: Vec<FailureCount>,
    /// Runs whose estimate met the stopping rule.
    pub converged: usize,
    /// `converged / runs`.
    pub convergence_rate: f64,
    /// Iteration counts over the estimates.
    pub iterations: IterationStats,
    /// Mean `eᵀ P⁻¹ e` over the estimates with a positive definite covariance (expected:
    /// the number of sensors).
    pub nees: Option<f64>,
    /// Number of estimates in `nees`.
    pub nees_runs: usize,
    /// Mean number of units (target, scan) the estimator used.
    pub mean_units_used: Option<f64>,
    /// Mean number of substituted units (modified MLR) per estimate.
    pub mean_substituted_units: Option<f64>,
    /// Mean number of skipped units per estimate.
    pub mean_skipped_units: Option<f64>,
    /// Error statistics per sensor, in sensor order.
    pub sensors: Vec<SensorStats>,
    /// The same statistics over the number of scans used.
    pub scan_curve: Vec<ScanCurvePoint>,
    /// Error after each iteration.
    pub iteration_curve: Vec<IterationCurvePoint>,
}

/// An error message and how many runs gave it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FailureCount {
    /// The estimator's error message.
    pub message: String,
    /// Number of runs.
    pub count: usize,
}

/// Summary of iteration counts.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationStats {
    /// Mean.
    pub mean: Option<f64>,
    /// Median (the mean of the two middle values for an even count).
    pub median: Option<f64>,
    /// Smallest.
    pub min: Option<usize>,
    /// Largest.
    pub max: Option<usize>,
}

/// Error statistics of one sensor's bias estimate (degrees). Fields that do not apply
/// (e.g. the bound in the iteration curve) are `None`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorStats {
    /// Sensor id.
    pub id: String,
    /// True bias β.
    pub true_bias_deg: f64,
    /// Mean of β̂.
    pub mean_estimate_deg: Option<f64>,
    /// Mean of β̂ − β.
    pub mean_error_deg: Option<f64>,
    /// Sample standard deviation of β̂ − β (divisor M − 1).
    pub std_deg: Option<f64>,
    /// Root mean square of β̂ − β.
    pub rmse_deg: Option<f64>,
    /// `√CRLB_ii`.
    pub crlb_std_deg: Option<f64>,
    /// `std / √CRLB_ii` (1 for an efficient estimator).
    pub efficiency: Option<f64>,
    /// Mean of `e_i² / P_ii` with `P` the estimator's covariance (expected 1).
    pub nees: Option<f64>,
    /// Mean of the estimator's own `√P_ii`.
    pub mean_reported_std_deg: Option<f64>,
}

/// Statistics when only the first `scans` scans of every target are used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScanCurvePoint {
    /// Number of scans used.
    pub scans: usize,
    /// Runs with an estimate.
    pub estimates: usize,
    /// Runs with an error.
    pub failures: usize,
    /// Converged runs / runs.
    pub convergence_rate: f64,
    /// Mean `eᵀ P⁻¹ e`.
    pub nees: Option<f64>,
    /// Mean iterations.
    pub mean_iterations: Option<f64>,
    /// Per sensor.
    pub sensors: Vec<SensorStats>,
}

/// Error of β̂ after `iteration` iterations (0: the starting point).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationCurvePoint {
    /// Iteration index into `Estimate::history_rad`.
    pub iteration: usize,
    /// Runs still iterating at this point (the others contribute their final value).
    pub active_runs: usize,
    /// Per sensor (mean error, std, RMSE).
    pub sensors: Vec<SensorStats>,
}

/// The estimates of one run (with [`MonteCarloConfig::keep_runs`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEstimates {
    /// Run index (its ChaCha8 stream).
    pub run: u64,
    /// Per method name.
    pub methods: BTreeMap<String, RunEstimate>,
}

/// One estimate of one run, degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEstimate {
    /// β̂ per sensor, `None` when the estimator failed.
    pub bias_deg: Option<Vec<f64>>,
    /// The estimator's own `√P_ii`.
    pub std_deg: Option<Vec<f64>>,
    /// Whether it converged.
    pub converged: bool,
    /// Iterations.
    pub iterations: usize,
    /// The error message of a failed estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Times of the experiment, seconds. Not deterministic: compare reports without them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Wall time of the whole experiment.
    pub total_s: f64,
    /// Worker threads of the rayon pool.
    pub threads: usize,
    /// Simulation time summed over runs (CPU seconds).
    pub simulate_s: f64,
    /// CRLB time summed over runs.
    pub crlb_s: f64,
    /// Per method.
    pub methods: BTreeMap<String, MethodTiming>,
}

/// Estimation time of one method.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MethodTiming {
    /// Estimates timed (one per run, the full data; scan-curve estimates excluded).
    pub estimates: usize,
    /// Their summed time, seconds.
    pub total_s: f64,
    /// Mean time per estimate, microseconds.
    pub mean_us: f64,
    /// Median time per estimate, microseconds.
    pub median_us: f64,
    /// Time of the scan-curve estimates, summed, seconds.
    pub scan_curve_s: f64,
}

// ---------------------------------------------------------------------------------------
// One run.

/// What one estimator gave on one data set (radians).
struct Outcome {
    result: std::result::Result<Kept, String>,
    seconds: f64,
}

struct Kept {
    error_rad: DVector<f64>,
    estimate_rad: DVector<f64>,
    /// Diagonal of the estimator's covariance.
    var_rad2: DVector<f64>,
    /// `eᵀ P⁻¹ e`, when P is positive definite.
    nees: Option<f64>,
    converged: bool,
    iterations: usize,
    units_used: usize,
    substituted: usize,
    skipped: usize,
    /// Errors after each iteration (empty unless the iteration curve is on).
    history_err_rad: Vec<DVector<f64>>,
}

struct RunResult {
    /// Per estimator, the full data.
    full: Vec<Outcome>,
    /// Per scan-curve point, per estimator.
    curve: Vec<Vec<Outcome>>,
    /// Per-run CRLB (full, then per curve point) when the bound depends on the run.
    crlb: Option<Vec<Option<DMatrix<f64>>>>,
    simulate_s: f64,
    crlb_s: f64,
}

fn evaluate(
    estimator: &dyn Estimator,
    sensors: &[Sensor],
    m: &Measurements,
    truth_rad: &DVector<f64>,
    history: bool,
) -> Outcome {
    let t0 = Instant::now();
    let r = estimator.estimate(sensors, m);
    let seconds = t0.elapsed().as_secs_f64();
    let result = match r {
        Ok(e) => Ok(keep(&e, truth_rad, history)),
        Err(e) => Err(e.to_string()),
    };
    Outcome { result, seconds }
}

fn error_of(estimate: &DVector<f64>, truth_rad: &DVector<f64>) -> DVector<f64> {
    estimate.zip_map(truth_rad, |b, t| wrap_pi(b - t))
}

fn keep(e: &Estimate, truth_rad: &DVector<f64>, history: bool) -> Kept {
    let error_rad = error_of(&e.bias_rad, truth_rad);
    let nees = e
        .covariance_rad2
        .clone()
        .cholesky()
        .map(|c| error_rad.dot(&c.solve(&error_rad)))
        .filter(|v| v.is_finite());
    Kept {
        estimate_rad: e.bias_rad.clone(),
        var_rad2: e.covariance_rad2.diagonal(),
        nees,
        converged: e.converged(),
        iterations: e.iterations,
        units_used: e.units_used,
        substituted: e.substituted_units().len(),
        skipped: e.skipped_units().len(),
        history_err_rad: if history {
            e.history_rad
                .iter()
                .map(|h| error_of(h, truth_rad))
                .collect()
        } else {
            Vec::new()
        },
        error_rad,
    }
}

/// The scan counts of the curve: `step, 2·step, …` below `n`, then `n`.
pub fn scan_curve_points(n: usize, step: Option<usize>) -> Vec<usize> {
    match step {
        Some(s) if s > 0 && n > 0 => {
            let mut v: Vec<usize> = (1..).map(|j| j * s).take_while(|&k| k < n).collect();
            v.push(n);
            v
        }
        _ => Vec::new(),
    }
}

/// The Cramér–Rao bound (radians²) of the (unit, sensor) pairs of `m` at the true
/// positions ([`crate::crlb::crlb`], math.md §7).
fn bound(sensors: &[Sensor], truth: &Trajectory, m: &Measurements) -> Result<DMatrix<f64>> {
    crate::crlb::crlb(sensors, truth, Some(m)).map(|c| c.covariance_rad2)
}

/// Runs the experiment: `config.runs` simulations of `scenario`, each estimated by every
/// estimator in `estimators` (their methods must differ). See the module docs.
pub fn run_monte_carlo(
    scenario: &Scenario,
    estimators: &[Box<dyn Estimator>],
    config: &MonteCarloConfig,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<MonteCarloReport> {
    if config.runs == 0 {
        return Err(Error::InvalidParameter {
            name: "runs".into(),
            message: "must be at least 1".into(),
        });
    }
    if estimators.is_empty() {
        return Err(Error::InvalidParameter {
            name: "methods".into(),
            message: "at least one method is needed".into(),
        });
    }
    for (i, e) in estimators.iter().enumerate() {
        if estimators[..i].iter().any(|o| o.method() == e.method()) {
            return Err(Error::InvalidParameter {
                name: "methods".into(),
                message: format!("{} is listed twice", e.method()),
            });
        }
    }
    let started = Instant::now();
    let sensors = &scenario.sensors;
    let truth = scenario.truth();
    let truth_rad = DVector::from_vec(scenario.true_biases_rad());
    let ks = scan_curve_points(scenario.max_scans(), config.scan_step);
    let per_run_bound = scenario.detection_probability.iter().any(|&p| p < 1.0);
    let history = config.iteration_curve;
    let done = AtomicUsize::new(0);

    let results: Vec<RunResult> = (0..config.runs as u64)
        .into_par_iter()
        .map(|r| {
            let t0 = Instant::now();
            let m = simulate_measurements(scenario, &mut run_rng(config.seed, r));
            let simulate_s = t0.elapsed().as_secs_f64();
            let full: Vec<Outcome> = estimators
                .iter()
                .map(|e| evaluate(e.as_ref(), sensors, &m, &truth_rad, history))
                .collect();
            let mut crlb_s = 0.0;
            let mut curve = Vec::with_capacity(ks.len());
            let mut crlb = per_run_bound.then(|| Vec::with_capacity(ks.len() + 1));
            if let Some(c) = crlb.as_mut() {
                let t = Instant::now();
                c.push(bound(sensors, &truth, &m).ok());
                crlb_s += t.elapsed().as_secs_f64();
            }
            for &k in &ks {
                let mk = m.first_scans(k);
                curve.push(
                    estimators
                        .iter()
                        .map(|e| evaluate(e.as_ref(), sensors, &mk, &truth_rad, false))
                        .collect(),
                );
                if let Some(c) = crlb.as_mut() {
                    let t = Instant::now();
                    c.push(bound(sensors, &truth, &mk).ok());
                    crlb_s += t.elapsed().as_secs_f64();
                }
            }
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(finished);
            }
            RunResult {
                full,
                curve,
                crlb,
                simulate_s,
                crlb_s,
            }
        })
        .collect();

    // ---- Reduction, in run order. ----
    let mut crlb_s: f64 = results.iter().map(|r| r.crlb_s).fold(0.0, |a, b| a + b);
    let (crlb, crlb_scan_curve) = if per_run_bound {
        let avg = |j: usize, scans: usize| {
            summarise_bound(
                scans,
                results
                    .iter()
                    .map(|r| r.crlb.as_ref().and_then(|c| c[j].as_ref())),
                config.runs,
            )
        };
        (
            avg(0, scenario.max_scans()),
            ks.iter()
                .enumerate()
                .map(|(j, &k)| avg(j + 1, k))
                .collect::<Vec<_>>(),
        )
    } else {
        // Every run has the same (unit, sensor) pairs: one bound for all.
        let t = Instant::now();
        let m = simulate_measurements(scenario, &mut run_rng(config.seed, 0));
        let one = |mk: &Measurements, scans: usize| {
            let b = bound(sensors, &truth, mk);
            match b {
                Ok(c) => summarise_bound(scans, std::iter::once(Some(&c)), 1),
                Err(e) => CrlbSummary {
                    scans,
                    std_deg: None,
                    covariance_deg2: None,
                    runs_used: 0,
                    note: Some(e.to_string()),
                },
            }
        };
        let full = one(&m, scenario.max_scans());
        let curve = ks.iter().map(|&k| one(&m.first_scans(k), k)).collect();
        crlb_s += t.elapsed().as_secs_f64();
        (full, curve)
    };

    let sensor_ids: Vec<&str> = sensors.iter().map(|s| s.id.as_str()).collect();
    let mut methods = BTreeMap::new();
    let mut timing = BTreeMap::new();
    for (j, est) in estimators.iter().enumerate() {
        let method = est.method();
        let full: Vec<&Outcome> = results.iter().map(|r| &r.full[j]).collect();
        let (summary, nees, nees_runs) = summarise(
            &full,
            &sensor_ids,
            &truth_rad,
            crlb.std_deg.as_deref(),
            true,
        );
        let kept: Vec<&Kept> = full.iter().filter_map(|o| o.result.as_ref().ok()).collect();
        let mut failure_reasons: Vec<FailureCount> = Vec::new();
        for o in &full {
            if let Err(msg) = &o.result {
                if let Some(f) = failure_reasons.iter_mut().find(|f| &f.message == msg) {
                    f.count += 1;
                } else if failure_reasons.len() < 5 {
                    failure_reasons.push(FailureCount {
                        message: msg.clone(),
                        count: 1,
                    });
                }
            }
        }
        let converged = kept.iter().filter(|k| k.converged).count();
        let mean_of = |f: &dyn Fn(&Kept) -> f64| {
            (!kept.is_empty()).then(|| kept.iter().map(|k| f(k)).sum::<f64>() / kept.len() as f64)
        };
        let scan_curve = ks
            .iter()
            .enumerate()
            .map(|(p, &k)| {
                let outs: Vec<&Outcome> = results.iter().map(|r| &r.curve[p][j]).collect();
                let (sensors, nees, _) = summarise(
                    &outs,
                    &sensor_ids,
                    &truth_rad,
                    crlb_scan_curve[p].std_deg.as_deref(),
                    true,
                );
                let ok: Vec<&Kept> = outs.iter().filter_map(|o| o.result.as_ref().ok()).collect();
                ScanCurvePoint {
                    scans: k,
                    estimates: ok.len(),
                    failures: outs.len() - ok.len(),
                    convergence_rate: ok.iter().filter(|k| k.converged).count() as f64
                        / config.runs as f64,
                    nees,
                    mean_iterations: (!ok.is_empty()).then(|| {
                        ok.iter().map(|k| k.iterations as f64).sum::<f64>() / ok.len() as f64
                    }),
                    sensors,
                }
            })
            .collect();
        let iteration_curve = if history {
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
                failure_reasons,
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
        let mut times: Vec<f64> = full.iter().map(|o| o.seconds).collect();
        let total_s: f64 = times.iter().sum();
        times.sort_by(f64::total_cmp);
        timing.insert(
            method.name().to_owned(),
            MethodTiming {
                estimates: times.len(),
                total_s,
                mean_us: total_s / times.len() as f64 * 1e6,
                median_us: median(&times).unwrap_or(0.0) * 1e6,
                scan_curve_s: results
                    .iter()
                    .flat_map(|r| r.curve.iter().map(move |c| c[j].seconds))
                    .fold(0.0, |a, b| a + b), // `sum` of nothing is −0.0
            },
        );
    }

    let run_estimates = config.keep_runs.then(|| {
        results
            .iter()
            .enumerate()
            .map(|(r, res)| RunEstimates {
                run: r as u64,
                methods: estimators
                    .iter()
                    .zip(&res.full)
                    .map(|(e, o)| (e.method().name().to_owned(), run_estimate(o)))
                    .collect(),
            })
            .collect()
    });

    Ok(MonteCarloReport {
        scenario: scenario.name.clone(),
        runs: config.runs,
        seed: config.seed,
        sensors: sensors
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
            .collect(),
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
        Err(msg) => RunEstimate {
            bias_deg: None,
            std_deg: None,
            converged: false,
            iterations: 0,
            error: Some(msg.clone()),
        },
    }
}

/// Averages the bounds that exist (radians²) into a summary in degrees.
fn summarise_bound<'a>(
    scans: usize,
    bounds: impl Iterator<Item = Option<&'a DMatrix<f64>>>,
    runs: usize,
) -> CrlbSummary {
    let mut sum: Option<DMatrix<f64>> = None;
    let mut used = 0usize;
    for b in bounds.flatten() {
        used += 1;
        match sum.as_mut() {
            Some(s) => *s += b,
            None => sum = Some(b.clone()),
        }
    }
    match sum {
        Some(s) => {
            let c = s / used as f64;
            let deg2 = (180.0 / std::f64::consts::PI).powi(2);
            CrlbSummary {
                scans,
                std_deg: Some(
                    c.diagonal()
                        .iter()
                        .map(|v| v.max(0.0).sqrt().to_degrees())
                        .collect(),
                ),
                covariance_deg2: Some(
                    (0..c.nrows())
                        .map(|i| (0..c.ncols()).map(|j| c[(i, j)] * deg2).collect())
                        .collect(),
                ),
                runs_used: used,
                note: (used < runs)
                    .then(|| format!("not observable in {} of {runs} runs", runs - used)),
            }
        }
        None => CrlbSummary {
            scans,
            std_deg: None,
            covariance_deg2: None,
            runs_used: 0,
            note: Some("the biases are not observable from these data".into()),
        },
    }
}

/// Per-sensor statistics of the successful outcomes; also the mean NEES and its count.
fn summarise(
    outs: &[&Outcome],
    ids: &[&str],
    truth_rad: &DVector<f64>,
    crlb_std_deg: Option<&[f64]>,
    with_covariance: bool,
) -> (Vec<SensorStats>, Option<f64>, usize) {
    let kept: Vec<&Kept> = outs.iter().filter_map(|o| o.result.as_ref().ok()).collect();
    let errors: Vec<&DVector<f64>> = kept.iter().map(|k| &k.error_rad).collect();
    let mut stats = error_stats(&errors, ids, truth_rad);
    for (i, s) in stats.iter_mut().enumerate() {
        s.crlb_std_deg = crlb_std_deg.map(|c| c[i]);
        s.efficiency = match (s.std_deg, s.crlb_std_deg) {
            (Some(sd), Some(c)) if c > 0.0 => Some(sd / c),
            _ => None,
        };
        if with_covariance && !kept.is_empty() {
            let ratios: Vec<f64> = kept
                .iter()
                .filter(|k| k.var_rad2[i] > 0.0)
                .map(|k| k.error_rad[i].powi(2) / k.var_rad2[i])
                .collect();
            s.nees = mean(&ratios);
            let sum: f64 = kept.iter().map(|k| k.var_rad2[i].max(0.0).sqrt()).sum();
            s.mean_reported_std_deg = Some((sum / kept.len() as f64).to_degrees());
        }
    }
    let nees: Vec<f64> = kept.iter().filter_map(|k| k.nees).collect();
    (stats, mean(&nees), nees.len())
}

/// Mean, std (M − 1), RMSE of error vectors (radians) per sensor, in degrees.
fn error_stats(
    errors: &[&DVector<f64>],
    ids: &[&str],
    truth_rad: &DVector<f64>,
) -> Vec<SensorStats> {
    let m = errors.len();
    ids.iter()
        .enumerate()
        .map(|(i, id)| {
            let (mut sum, mut sum2) = (0.0, 0.0);
            for e in errors {
                sum += e[i];
                sum2 += e[i] * e[i];
            }
            let mean = (m > 0).then(|| sum / m as f64);
            let std = (m > 1).then(|| {
                let mu = sum / m as f64;
                let ss: f64 = errors.iter().map(|e| (e[i] - mu).powi(2)).sum();
                (ss / (m - 1) as f64).sqrt()
            });
            SensorStats {
                id: (*id).to_owned(),
                true_bias_deg: truth_rad[i].to_degrees(),
                mean_estimate_deg: mean.map(|e| (e + truth_rad[i]).to_degrees()),
                mean_error_deg: mean.map(f64::to_degrees),
                std_deg: std.map(f64::to_degrees),
                rmse_deg: (m > 0).then(|| (sum2 / m as f64).sqrt().to_degrees()),
                crlb_std_deg: None,
                efficiency: None,
                nees: None,
                mean_reported_std_deg: None,
            }
        })
        .collect()
}

fn iteration_curve(
    kept: &[&Kept],
    ids: &[&str],
    truth_rad: &DVector<f64>,
) -> Vec<IterationCurvePoint> {
    let len = kept
        .iter()
        .map(|k| k.history_err_rad.len())
        .max()
        .unwrap_or(0);
    (0..len)
        .map(|j| {
            let errors: Vec<&DVector<f64>> = kept
                .iter()
                .filter_map(|k| k.history_err_rad.get(j).or(k.history_err_rad.last()))
                .collect();
            IterationCurvePoint {
                iteration: j,
                active_runs: kept.iter().filter(|k| k.history_err_rad.len() > j).count(),
                sensors: error_stats(&errors, ids, truth_rad),
            }
        })
        .collect()
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Median of sorted values.
fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    (n > 0).then(|| {
        if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        }
    })
}

fn iteration_stats(mut it: Vec<usize>) -> IterationStats {
    it.sort_unstable();
    let f: Vec<f64> = it.iter().map(|&i| i as f64).collect();
    IterationStats {
        mean: mean(&f),
        median: median(&f),
        min: it.first().copied(),
        max: it.last().copied(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Point, azimuth};
    use std::collections::HashMap;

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
            assert!(
                (rmse * rmse - sd * sd * (runs - 1) as f64 / runs as f64 - me * me).abs() < 1e-9
            );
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
            (ml.sensors[0].efficiency.unwrap() - ml.sensors[0].std_deg.unwrap() / c[0]).abs()
                < 1e-12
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
            assert!(
                (st.mean_error_deg.unwrap() + sensor.bias_rad.unwrap().to_degrees()).abs() < 1e-12
            );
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
}

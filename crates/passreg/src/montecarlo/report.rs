//! The report of a Monte Carlo experiment: serde types in degrees, the JSON of
//! `passreg montecarlo --format json` (plus the command's `settings`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::estimator::Method;
use crate::warning::{Warning, WarningCode};

/// The result of [`super::run_monte_carlo`] (or of [`super::reduce()`]). Degrees throughout.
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
    /// The estimates of every run, when [`super::MonteCarloConfig::keep_runs`] is set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_estimates: Option<Vec<RunEstimates>>,
    /// Wall and CPU times; the only part of the report that changes between identical runs.
    pub timings: Timings,
}

impl MonteCarloReport {
    /// When no run of any method gave an estimate: the first failure's message (the
    /// experiment then has no result to report).
    pub fn every_estimate_failed(&self) -> Option<String> {
        self.methods.values().all(|m| m.estimates == 0).then(|| {
            self.methods
                .values()
                .find_map(|m| m.failure_reasons.first())
                .map(|f| f.message.clone())
                .unwrap_or_default()
        })
    }

    /// The warnings of the experiment, per method in the order of `methods`: its failed
    /// runs (with the first reason) and its estimates that did not converge.
    pub fn warnings(&self, methods: &[Method]) -> Vec<Warning> {
        let mut out = Vec::new();
        for m in methods {
            let Some(r) = self.methods.get(m.name()) else {
                continue;
            };
            if r.failures > 0 {
                out.push(Warning::new(
                    WarningCode::RunsFailed,
                    format!(
                        "{}: {} of {} runs failed ({})",
                        m.name(),
                        r.failures,
                        self.runs,
                        r.failure_reasons
                            .first()
                            .map(|f| f.message.as_str())
                            .unwrap_or("")
                    ),
                ));
            }
            if r.converged < r.estimates {
                out.push(Warning::new(
                    WarningCode::NotConverged,
                    format!(
                        "{}: {} of {} estimates did not converge",
                        m.name(),
                        r.estimates - r.converged,
                        r.estimates
                    ),
                ));
            }
        }
        out
    }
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

/// The estimates of one run (with [`super::MonteCarloConfig::keep_runs`]).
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
    /// Wall time of the whole experiment ([`super::run_monte_carlo`]; [`super::reduce()`]
    /// alone gives the time of the reduction: a sweep sets its own).
    pub total_s: f64,
    /// Worker threads of the rayon pool (of the reduction, for [`super::reduce()`] alone).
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

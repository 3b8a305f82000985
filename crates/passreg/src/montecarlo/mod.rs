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
//! It is three steps, each public, so that a sweep can spread the runs over workers and
//! reduce them elsewhere (see below):
//!
//! 1. **simulate** run `r` (0-based) with [`run_rng`](crate::simulation::run_rng)`(seed, r)`
//!    and **estimate**: every estimator on the **same** measurements, on all scans and on
//!    the first `k` scans of the curve, kept as a [`RunResult`] (radians; a failed estimate
//!    keeps its [`crate::Error`]): [`run_range`]`(scenario, estimators, config, runs)` for
//!    any range of runs, in parallel with rayon (the current pool: wrap the call in
//!    `ThreadPool::install` to choose the threads);
//! 2. **reduce** the runs `0..runs`, **in run order**, into the [`MonteCarloReport`]:
//!    [`reduce()`]`(scenario, config, &results)`.
//!
//! The report, apart from [`MonteCarloReport::timings`], is therefore identical on 1 or
//! many threads, and whichever way the runs were split into ranges.
//!
//! * `progress`, when given, is called once per finished run with the number of runs
//!   finished so far (from worker threads; each value `1..=runs` once, not necessarily in
//!   order): drive a progress bar with `inc(1)` or `set_position`.
//! * An estimator error in a run is counted in [`MethodReport::failures`] (grouped by its
//!   message in [`MethodReport::failure_reasons`]), never fatal.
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
//!
//! # A sweep over workers
//!
//! Each worker runs a range of runs (with the same scenario, estimators and config) and
//! sends its [`RunResult`]s back (serde: JSON, MessagePack, …); one place reduces them all:
//!
//! ```
//! use passreg::montecarlo::{MonteCarloConfig, reduce, run_monte_carlo, run_range};
//! use passreg::scenario::Scenario;
//! use passreg::settings::{EstimatorSettings, build_estimators};
//! use passreg::Method;
//!
//! let scenario = Scenario::paper();
//! let estimators = build_estimators(&[Method::Ml], &EstimatorSettings::for_scenario(&scenario))?;
//! let config = MonteCarloConfig { runs: 6, seed: 7, scan_step: None, ..Default::default() };
//! let mut results = Vec::new();
//! for chunk in [0..4, 4..6] {
//!     // On a worker: run the chunk, serialise its results.
//!     let wire = serde_json::to_string(&run_range(&scenario, &estimators, &config, chunk)?)?;
//!     // Back home: collect them.
//!     results.extend(serde_json::from_str::<Vec<passreg::montecarlo::RunResult>>(&wire)?);
//! }
//! let mut swept = reduce(&scenario, &config, &results)?;
//! let mut one_shot = run_monte_carlo(&scenario, &estimators, &config, None)?;
//! swept.timings = Default::default();
//! one_shot.timings = Default::default();
//! assert_eq!(swept, one_shot);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
mod reduce;
mod report;
mod run;
mod stats;
mod wire;

use std::time::Instant;

use crate::error::Result;
use crate::estimator::Estimator;
use crate::scenario::Scenario;

pub use config::MonteCarloConfig;
pub use reduce::reduce;
pub use report::{
    CrlbSummary, FailureCount, IterationCurvePoint, IterationStats, MethodReport, MethodTiming,
    MonteCarloReport, RunEstimate, RunEstimates, ScanCurvePoint, SensorStats, SensorTruth, Timings,
};
pub use run::{Fit, MethodRun, Outcome, RunResult, run_range, run_range_with_progress};

/// Runs the experiment: `config.runs` simulations of `scenario`, each estimated by every
/// estimator in `estimators` (their methods must differ), reduced into the report:
/// [`run_range`] over `0..config.runs`, then [`reduce()`]. See the module docs.
pub fn run_monte_carlo(
    scenario: &Scenario,
    estimators: &[Box<dyn Estimator>],
    config: &MonteCarloConfig,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<MonteCarloReport> {
    config::check_runs(config)?;
    let started = Instant::now();
    let runs = 0..config.runs as u64;
    let results = run_range_with_progress(scenario, estimators, config, runs, progress)?;
    let mut report = reduce(scenario, config, &results)?;
    report.timings.total_s = started.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests;

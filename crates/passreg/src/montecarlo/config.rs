//! The settings of a Monte Carlo experiment and the checks shared by its entry points.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::estimator::Estimator;

/// Settings of a Monte Carlo experiment (serde-serialisable, for sending to the workers of
/// a sweep along with the scenario and the estimator settings).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloConfig {
    /// Number of runs, ≥ 1.
    pub runs: usize,
    /// Seed; run `r` uses ChaCha8 stream `r` of this seed ([`crate::simulation::run_rng`]).
    pub seed: u64,
    /// Step of the curve over the number of scans used: `k = step, 2·step, …, N`.
    /// `None` (or `Some(0)`): no scan curve (the fastest).
    pub scan_step: Option<usize>,
    /// Record the curve over iterations ([`super::MethodReport::iteration_curve`]).
    pub iteration_curve: bool,
    /// Keep every run's estimates in [`super::MonteCarloReport::run_estimates`].
    pub keep_runs: bool,
    /// The motion model whose bound the report carries (the one the ML estimator uses,
    /// math.md §11); default none, the per-scan bound.
    #[serde(default)]
    pub motion: crate::motion::MotionConfig,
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
            motion: crate::motion::MotionConfig::default(),
        }
    }
}

/// The scan counts of the curve: `step, 2·step, …` below `n`, then `n`.
pub(crate) fn scan_curve_points(n: usize, step: Option<usize>) -> Vec<usize> {
    match step {
        Some(s) if s > 0 && n > 0 => {
            let mut v: Vec<usize> = (1..).map(|j| j * s).take_while(|&k| k < n).collect();
            v.push(n);
            v
        }
        _ => Vec::new(),
    }
}

/// `config.runs ≥ 1`.
pub(super) fn check_runs(config: &MonteCarloConfig) -> Result<()> {
    if config.runs == 0 {
        return Err(Error::InvalidParameter {
            name: "runs".into(),
            message: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// At least one estimator, no method twice.
pub(super) fn check_estimators(estimators: &[Box<dyn Estimator>]) -> Result<()> {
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
    Ok(())
}

/// A range of runs lies within `0..config.runs` (the runs a report of `config` reduces).
pub(super) fn check_range(config: &MonteCarloConfig, runs: &Range<u64>) -> Result<()> {
    if runs.start > runs.end || runs.end > config.runs as u64 {
        return Err(Error::InvalidParameter {
            name: "runs".into(),
            message: format!(
                "the range {}..{} is not within the experiment's runs 0..{}",
                runs.start, runs.end, config.runs
            ),
        });
    }
    Ok(())
}

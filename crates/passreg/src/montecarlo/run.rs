//! One Monte Carlo run: simulate, then estimate with every estimator (on all scans and on
//! the first `k` scans of the curve), then keep what the reduction needs, in radians.
//!
//! A [`RunResult`] is self-contained and serde-serialisable, so that runs computed on
//! other workers (or machines) can be collected and reduced elsewhere ([`super::reduce()`]).

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::config::{MonteCarloConfig, check_estimators, check_range, scan_curve_points};
use super::wire;
use crate::angle::wrap_pi;
use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method};
use crate::measurements::Measurements;
use crate::scenario::Scenario;
use crate::sensor::Sensor;
use crate::simulation::{run_rng, simulate_measurements};
use crate::trajectory::Trajectory;

/// Everything one run contributes to the report (radians; seconds for the timings).
///
/// Serialisable with serde in any format (no skipped or untagged fields). All numbers are
/// finite except the condition number of a not-observable error, which is written as a
/// tagged value so that formats without infinities (JSON) keep it. For JSON, parse with
/// `serde_json` (whose `float_roundtrip` feature passreg enables): every `f64` then reads
/// back bit for bit, and a reduction of deserialised runs equals one of the originals.
#[derive(Debug, Serialize, Deserialize)]
pub struct RunResult {
    /// Run index `r`: the data came from [`run_rng`]`(seed, r)`.
    pub run: u64,
    /// The experiment's seed.
    pub seed: u64,
    /// The scan counts `k` of the curve (every `scan_step` scans up to the maximum), the same in every run.
    pub scan_curve: Vec<usize>,
    /// One entry per estimator, in the estimators' order.
    pub methods: Vec<MethodRun>,
    /// The run's own Cramér–Rao bound (radians², row by row), first over all scans, then
    /// for every `k` of the curve; `None` inside where the run's data do not determine the
    /// biases. Only when a sensor may miss detections (otherwise every run has the same
    /// bound, computed once by the reduction): `None` outside.
    pub bounds: Option<Vec<Option<Vec<Vec<f64>>>>>,
    /// Time spent simulating, seconds.
    pub simulate_s: f64,
    /// Time spent on the run's bounds, seconds.
    pub crlb_s: f64,
}

/// One estimator's outcomes in one run.
#[derive(Debug, Serialize, Deserialize)]
pub struct MethodRun {
    /// The estimator's method.
    pub method: Method,
    /// On all scans.
    pub full: Outcome,
    /// On the first `k` scans, for every `k` of [`RunResult::scan_curve`].
    pub scan_curve: Vec<Outcome>,
}

/// What one estimate gave: its errors, or the estimator's error.
#[derive(Debug, Serialize, Deserialize)]
pub struct Outcome {
    /// The estimate's errors and figures, or the [`Error`] the estimator returned (a failed
    /// estimate is counted in the report, never fatal).
    #[serde(with = "wire::fit_or_error")]
    pub result: std::result::Result<Fit, Error>,
    /// Time of the estimate, seconds.
    pub seconds: f64,
}

/// What the Monte Carlo keeps of a successful estimate, radians, in sensor order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// `e = wrap(β̂ − β)`.
    pub error_rad: Vec<f64>,
    /// β̂.
    pub estimate_rad: Vec<f64>,
    /// The diagonal of the estimator's covariance `P`.
    pub var_rad2: Vec<f64>,
    /// `eᵀ P⁻¹ e`, when `P` is positive definite (and the value finite).
    pub nees: Option<f64>,
    /// Whether the estimate met its stopping rule.
    pub converged: bool,
    /// Iterations.
    pub iterations: usize,
    /// Units (target, scan) used.
    pub units_used: usize,
    /// Units substituted (modified MLR).
    pub substituted: usize,
    /// Units skipped.
    pub skipped: usize,
    /// `wrap(β̂_j − β)` after each iteration `j` (`Estimate::history_rad`); empty unless
    /// the iteration curve is on, and for the scan-curve estimates.
    pub history_error_rad: Vec<Vec<f64>>,
}

/// Runs `runs` (a range of run indices within `0..config.runs`) of the experiment: every
/// estimator on every run's simulated data. In parallel on the current rayon pool; the
/// results come back in run order, each the same whichever thread or process computed it.
/// The [`super::reduce()`] of the runs `0..config.runs`, gathered from any number of calls,
/// is the report of [`super::run_monte_carlo`].
pub fn run_range(
    scenario: &Scenario,
    estimators: &[Box<dyn Estimator>],
    config: &MonteCarloConfig,
    runs: Range<u64>,
) -> Result<Vec<RunResult>> {
    run_range_with_progress(scenario, estimators, config, runs, None)
}

/// [`run_range`], calling `progress` once per finished run with the number of runs of the
/// range finished so far (from worker threads; each value once, not necessarily in order).
pub fn run_range_with_progress(
    scenario: &Scenario,
    estimators: &[Box<dyn Estimator>],
    config: &MonteCarloConfig,
    runs: Range<u64>,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<Vec<RunResult>> {
    check_estimators(estimators)?;
    check_range(config, &runs)?;
    let setup = Setup::new(scenario, config);
    let done = AtomicUsize::new(0);
    Ok(runs
        .into_par_iter()
        .map(|r| {
            let result = setup.run(estimators, r);
            let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = progress {
                p(finished);
            }
            result
        })
        .collect())
}

/// What every run of an experiment shares.
struct Setup<'a> {
    scenario: &'a Scenario,
    seed: u64,
    truth: Trajectory,
    truth_rad: DVector<f64>,
    /// The scan counts of the curve.
    ks: Vec<usize>,
    /// Whether each run needs its own bound (some detection probability below 1).
    per_run_bound: bool,
    history: bool,
    /// The motion model of the bound.
    motion: crate::motion::MotionConfig,
}

impl<'a> Setup<'a> {
    fn new(scenario: &'a Scenario, config: &MonteCarloConfig) -> Self {
        Setup {
            scenario,
            seed: config.seed,
            truth: scenario.truth(),
            truth_rad: DVector::from_vec(scenario.true_biases_rad()),
            // No curve over scans for an asynchronous scenario (it has none).
            ks: if scenario.clocks.is_some() {
                Vec::new()
            } else {
                scan_curve_points(scenario.max_scans(), config.scan_step)
            },
            per_run_bound: needs_per_run_bound(scenario),
            history: config.iteration_curve,
            motion: config.motion.clone(),
        }
    }

    /// Run `r`: simulate, estimate, and (with missed detections) bound.
    fn run(&self, estimators: &[Box<dyn Estimator>], r: u64) -> RunResult {
        let sensors = &self.scenario.sensors;
        let t0 = Instant::now();
        let m = simulate_measurements(self.scenario, &mut run_rng(self.seed, r));
        let simulate_s = t0.elapsed().as_secs_f64();
        let mut methods: Vec<MethodRun> = estimators
            .iter()
            .map(|e| MethodRun {
                method: e.method(),
                full: evaluate(e.as_ref(), sensors, &m, &self.truth_rad, self.history),
                scan_curve: Vec::with_capacity(self.ks.len()),
            })
            .collect();
        let mut crlb_s = 0.0;
        let mut bounds = self
            .per_run_bound
            .then(|| Vec::with_capacity(self.ks.len() + 1));
        let mut bound_of = |mk: &Measurements, truth: &Trajectory, bounds: &mut Option<Vec<_>>| {
            if let Some(b) = bounds.as_mut() {
                let t = Instant::now();
                b.push(
                    bound(sensors, truth, mk, &self.motion)
                        .ok()
                        .map(|c| rows(&c)),
                );
                crlb_s += t.elapsed().as_secs_f64();
            }
        };
        if self.scenario.clocks.is_some() {
            let (mb, truth) = asynchronous_bound_data(self.scenario, self.seed, r);
            bound_of(&mb, &truth, &mut bounds);
        } else {
            bound_of(&m, &self.truth, &mut bounds);
        }
        // One shortened data set at a time.
        for &k in &self.ks {
            let mk = m.first_scans(k);
            for (e, run) in estimators.iter().zip(&mut methods) {
                let o = evaluate(e.as_ref(), sensors, &mk, &self.truth_rad, false);
                run.scan_curve.push(o);
            }
            bound_of(&mk, &self.truth, &mut bounds);
        }
        RunResult {
            run: r,
            seed: self.seed,
            scan_curve: self.ks.clone(),
            methods,
            bounds,
            simulate_s,
            crlb_s,
        }
    }
}

/// True when the bound depends on the run: some sensor may miss a detection, or the
/// scenario is asynchronous (its report times jitter).
pub(super) fn needs_per_run_bound(scenario: &Scenario) -> bool {
    scenario.detection_probability.iter().any(|&p| p < 1.0) || scenario.clocks.is_some()
}

/// The Cramér–Rao bound (radians²) of the (unit, sensor) pairs of `m` at the true
/// positions ([`crate::bound::bound`]: math.md §7, or with a motion model §11).
pub(super) fn bound(
    sensors: &[Sensor],
    truth: &Trajectory,
    m: &Measurements,
    motion: &crate::motion::MotionConfig,
) -> Result<DMatrix<f64>> {
    let options = crate::bound::BoundOptions {
        measured: Some(m),
        motion: Some(motion),
        time: m.time_axis(),
        bias_prior_std_rad: None,
    };
    crate::bound::bound(sensors, truth, &options).map(|b| b.crlb.covariance_rad2)
}

/// The data of one run of an asynchronous scenario for its bound: the same report times
/// with the clock offsets left out (the rows stamped with their true times, which is what
/// the bound's units need) and the truth at those times, on the measurements' own epoch.
fn asynchronous_bound_data(scenario: &Scenario, seed: u64, r: u64) -> (Measurements, Trajectory) {
    let mut s = scenario.clone();
    if let Some(c) = s.clocks.as_mut() {
        for clock in c.iter_mut() {
            clock.clock_offset_s = 0.0;
        }
    }
    let (m, mut truth) = crate::simulation::simulate_asynchronous(
        &s,
        &mut run_rng(seed, r),
        crate::simulation::SimulationOptions::default(),
    );
    // The truth is on the scenario's start time; the measurements on their earliest time.
    let shift = m
        .time_axis()
        .map_or(0, |a| scenario.start_time.0 - a.epoch.0);
    for p in &mut truth.points {
        p.scan += shift;
    }
    (m, truth)
}

/// A matrix as rows.
fn rows(c: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..c.nrows())
        .map(|i| (0..c.ncols()).map(|j| c[(i, j)]).collect())
        .collect()
}

/// Runs one estimator on one data set and keeps its errors (or its error).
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
    Outcome {
        result: r.map(|e| fit(&e, truth_rad, history)),
        seconds,
    }
}

/// `wrap(β̂ − β)` per sensor.
fn error_of(estimate: &DVector<f64>, truth_rad: &DVector<f64>) -> DVector<f64> {
    estimate.zip_map(truth_rad, |b, t| wrap_pi(b - t))
}

fn fit(e: &Estimate, truth_rad: &DVector<f64>, history: bool) -> Fit {
    let error_rad = error_of(&e.bias_rad, truth_rad);
    let nees = e
        .covariance_rad2
        .clone()
        .cholesky()
        .map(|c| error_rad.dot(&c.solve(&error_rad)))
        .filter(|v| v.is_finite());
    Fit {
        estimate_rad: e.bias_rad.as_slice().to_vec(),
        var_rad2: e.covariance_rad2.diagonal().as_slice().to_vec(),
        nees,
        converged: e.converged(),
        iterations: e.iterations,
        units_used: e.units_used,
        substituted: e.substituted_units().len(),
        skipped: e.skipped_units().len(),
        history_error_rad: if history {
            e.history_rad
                .iter()
                .map(|h| error_of(h, truth_rad).as_slice().to_vec())
                .collect()
        } else {
            Vec::new()
        },
        error_rad: error_rad.as_slice().to_vec(),
    }
}

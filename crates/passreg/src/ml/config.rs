//! The settings of exact ML, checked once by [`Config::check`].

use super::MlEstimator;
use crate::config::{Config, invalid};
use crate::error::Result;
use crate::information::MIN_RECIPROCAL_CONDITION;
use crate::motion::MotionConfig;

/// Configuration of the exact ML estimator. Build a validated [`MlEstimator`] with
/// [`Config::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct MlConfig {
    /// Largest number of Levenberg–Marquardt trial steps (default 100).
    pub max_iterations: usize,
    /// Converged when an accepted step lowers the cost by at most this fraction (default 0:
    /// off). Near the optimum the cost changes by `Δβᵀ J_β Δβ`, which falls below the
    /// rounding of the summed cost (about 1e-13 of it) while the bias step is still about
    /// 1e-8 rad; the step test converges further.
    pub cost_tolerance: f64,
    /// Converged when the (nearly undamped) step from the current point, or an accepted
    /// step, changes no bias by more than this, radians (default 1e-11, 5.7e-10°). Near the
    /// optimum the iteration converges quadratically, so the step from a point is an
    /// estimate of that point's error; the final step is then not taken.
    pub step_tolerance_rad: f64,
    /// Number of units from which the work is spread over rayon's thread pool
    /// (default 16384). The result does not depend on it.
    pub parallel_threshold_units: usize,
    /// Initial Marquardt damping `λ₀`, relative to the diagonal (default 1e-3).
    pub initial_damping: f64,
    /// The reduced information counts as singular when its reciprocal condition number
    /// (after scaling to unit diagonal) is at or below this (default 1e-12).
    pub min_reciprocal_condition: f64,
    /// Damp the position blocks (Marquardt on every block) from the first step, instead of
    /// starting in the fast mode that damps only the biases (default false). Both reach the
    /// same optimum; the estimator switches to this mode by itself after a rejected step.
    pub damp_positions: bool,
    /// The target motion model and its options (math.md §11; default: none, a free
    /// position per unit).
    pub motion: MotionConfig,
    /// Where the iteration starts, radians, one per sensor (default `None`: from a bias-free
    /// start, see the module docs). The units start at their bearings corrected by it.
    pub initial_bias_rad: Option<Vec<f64>>,
    /// The standard deviation of a Gaussian prior `N(0, s²)` on every bias, radians
    /// (`--bias-prior-std-deg`; math.md §15): the estimate is then a MAP one. A sensor's
    /// own prior ([`crate::sensor::Sensor::bias_prior_std_rad`]) overrides it (default
    /// `None`: no prior but the sensors' own).
    pub bias_prior_std_rad: Option<f64>,
}

/// The iteration limit of exact ML unless given.
pub const DEFAULT_MAX_ITERATIONS: usize = 100;

impl Default for MlConfig {
    fn default() -> Self {
        MlConfig {
            max_iterations: DEFAULT_MAX_ITERATIONS,
            cost_tolerance: 0.0,
            step_tolerance_rad: 1e-11,
            parallel_threshold_units: 16384,
            initial_damping: 1e-3,
            min_reciprocal_condition: MIN_RECIPROCAL_CONDITION,
            damp_positions: false,
            motion: MotionConfig::default(),
            initial_bias_rad: None,
            bias_prior_std_rad: None,
        }
    }
}

impl Config for MlConfig {
    type Checked = MlEstimator;

    /// Checks every value (`max_iterations ≥ 1`, tolerances finite and ≥ 0,
    /// `initial_damping` finite and > 0, `min_reciprocal_condition` in [0, 1)) and returns
    /// the estimator. Errors name the field.
    fn check(&self) -> Result<MlEstimator> {
        if self.max_iterations == 0 {
            return Err(invalid("max_iterations", "must be at least 1"));
        }
        if !(self.cost_tolerance.is_finite() && self.cost_tolerance >= 0.0) {
            return Err(invalid("cost_tolerance", "must be a finite number ≥ 0"));
        }
        if !(self.step_tolerance_rad.is_finite() && self.step_tolerance_rad >= 0.0) {
            return Err(invalid("step_tolerance_rad", "must be a finite number ≥ 0"));
        }
        if !(self.initial_damping.is_finite() && self.initial_damping > 0.0) {
            return Err(invalid("initial_damping", "must be a finite number > 0"));
        }
        if let Some(b) = &self.initial_bias_rad
            && !b.iter().all(|v| v.is_finite())
        {
            return Err(invalid("initial_bias_rad", "must be finite"));
        }
        if !(self.min_reciprocal_condition >= 0.0 && self.min_reciprocal_condition < 1.0) {
            return Err(invalid("min_reciprocal_condition", "must be in [0, 1)"));
        }
        if let Some(p) = self.bias_prior_std_rad
            && !(p.is_finite() && p > 0.0)
        {
            return Err(invalid("bias_prior_std_rad", "must be a finite number > 0"));
        }
        self.motion.check()?;
        Ok(MlEstimator::with_config(self.clone()))
    }
}

impl MlConfig {
    /// Sets [`MlConfig::max_iterations`].
    pub fn max_iterations(mut self, v: usize) -> Self {
        self.max_iterations = v;
        self
    }
    /// Sets [`MlConfig::cost_tolerance`].
    pub fn cost_tolerance(mut self, v: f64) -> Self {
        self.cost_tolerance = v;
        self
    }
    /// Sets [`MlConfig::step_tolerance_rad`].
    pub fn step_tolerance_rad(mut self, v: f64) -> Self {
        self.step_tolerance_rad = v;
        self
    }
    /// Sets [`MlConfig::motion`].
    pub fn motion(mut self, v: MotionConfig) -> Self {
        self.motion = v;
        self
    }
    /// Sets [`MlConfig::bias_prior_std_rad`].
    pub fn bias_prior_std_rad(mut self, v: Option<f64>) -> Self {
        self.bias_prior_std_rad = v;
        self
    }
    /// Sets [`MlConfig::parallel_threshold_units`].
    pub fn parallel_threshold_units(mut self, v: usize) -> Self {
        self.parallel_threshold_units = v;
        self
    }
}

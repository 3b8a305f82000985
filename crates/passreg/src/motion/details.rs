//! What an estimate with a motion model reports beyond the biases.

use nalgebra::DMatrix;

use super::Motion;
#[cfg(doc)]
use super::MotionConfig;
#[cfg(doc)]
use crate::measurements::Measurements;

/// The smoothed state of one target at one of its times.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackPoint {
    /// The unit (target, time) in the input.
    pub unit: usize,
    /// Seconds on the measurements' time axis ([`Measurements::unit_time_s`]).
    pub time_s: f64,
    /// `(x, vx, y, vy)`.
    pub state: [f64; 4],
    /// Standard deviations of `(x, vx, y, vy)` (the biases' and offsets' uncertainty
    /// included).
    pub std: [f64; 4],
}

/// What an estimate with a motion model reports beyond the biases.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionDetails {
    /// The model of the targets that are not known.
    pub motion: Motion,
    /// Clock offsets per sensor, seconds (`Some(0)` for the reference; `None` when not
    /// estimated).
    pub time_offset_s: Vec<Option<f64>>,
    /// Their standard deviations (`Some(0)` for the reference).
    pub time_offset_std_s: Vec<Option<f64>>,
    /// The covariance of every global unknown (biases in radians, then offsets in
    /// seconds, in sensor order without the reference).
    pub covariance_global: DMatrix<f64>,
    /// Unknowns of the targets (4 per CV target, 4 per NCV time beyond the prior's
    /// equations: 4 per NCV target).
    pub target_parameters: usize,
    /// Targets used, and targets left out with too little data (fewer than two times or
    /// five rows).
    pub targets_used: usize,
    /// See [`MotionDetails::targets_used`].
    pub targets_dropped: usize,
    /// The smoothed tracks, when asked for ([`MotionConfig::tracks`]).
    pub tracks: Vec<TrackPoint>,
    /// Per measurement row (in the order of the measurements): its residual at the
    /// estimate, `wrap(z − β_i − h_i(p(t − δ_i)))`, radians; `NaN` for rows of targets left
    /// out (`ml/motion/residuals.rs`).
    pub residual_rad: Vec<f64>,
    /// Per NCV target used: the first unit of each of its states (units closer in time
    /// than the merge window share a state, `ml/motion/ncv.rs`); empty for the other targets.
    pub ncv_states: Vec<Vec<usize>>,
}

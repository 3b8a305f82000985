//! Exact ML with a motion model (math.md §11): the options ([`MotionConfig`]), the known
//! tracks ([`KnownTracks`], math.md §11 "Known tracks"), and what a motion estimate reports
//! beyond the biases ([`MotionDetails`], [`TrackPoint`]).
//!
//! The estimate itself is in `motion_estimate.rs`: it builds the track blocks
//! (`motion_build.rs`, with `track.rs`, `track_ncv.rs`, `track_known.rs`), starts them
//! (`motion_start.rs`), runs the same Levenberg–Marquardt solver as the per-unit model, and
//! assembles the result (`motion_result.rs`, with `motion_tracks.rs` and
//! `motion_residuals.rs`). The information at the truth for the bound is in
//! `motion_information.rs`.

use nalgebra::DMatrix;

use crate::config::invalid;
use crate::error::Result;
#[cfg(doc)]
use crate::measurements::Measurements;
use crate::time::Timestamp;

/// The target motion model of exact ML.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// A free position per unit (target, scan): math.md §6.
    #[default]
    None,
    /// Constant velocity: four unknowns per target.
    Cv,
    /// Near-constant velocity: a state per time with a white-noise-acceleration prior.
    Ncv,
}

impl Motion {
    /// The name on the command line and in JSON (`none`, `cv`, `ncv`).
    pub fn name(self) -> &'static str {
        match self {
            Motion::None => "none",
            Motion::Cv => "cv",
            Motion::Ncv => "ncv",
        }
    }
}

impl std::str::FromStr for Motion {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" => Ok(Motion::None),
            "cv" => Ok(Motion::Cv),
            "ncv" => Ok(Motion::Ncv),
            other => Err(format!(
                "unknown motion model \"{other}\" (expected none, cv or ncv)"
            )),
        }
    }
}

/// When a point of a known track was taken.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum TimeKey {
    /// A scan number (times `scan · scan_period_s`).
    Scan(i64),
    /// A time stamp.
    Time(Timestamp),
}

/// One point of a known track.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KnownPoint {
    /// The target label, as in the measurements.
    pub target: String,
    /// When (on the reference clock).
    pub at: TimeKey,
    /// Known position.
    pub x: f64,
    /// Known position.
    pub y: f64,
    /// Standard deviations of the known position in x and y (`std_x`, `std_y`), when it is
    /// uncertain; `None`: exact.
    #[serde(default)]
    pub std: Option<(f64, f64)>,
}

/// Targets whose positions are known (math.md §11, "Known tracks").
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KnownTracks {
    /// The points, in any order.
    pub points: Vec<KnownPoint>,
}

/// The motion options of exact ML (default: none, today's estimator).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MotionConfig {
    /// The motion model of the targets that are not known.
    pub motion: Motion,
    /// NCV spectral density `q` of the white acceleration, length²/time³ (default 1).
    pub process_noise: f64,
    /// Seconds per scan when the measurements have scans (default 1).
    pub scan_period_s: f64,
    /// Also estimate each sensor's clock offset (CV and known tracks only).
    pub estimate_time_offsets: bool,
    /// The sensor whose clock is the reference (default the first).
    pub time_reference: Option<String>,
    /// Known tracks.
    pub known_tracks: Option<KnownTracks>,
    /// Also report the smoothed tracks with their standard deviations.
    pub tracks: bool,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            motion: Motion::None,
            process_noise: 1.0,
            scan_period_s: 1.0,
            estimate_time_offsets: false,
            time_reference: None,
            known_tracks: None,
            tracks: false,
        }
    }
}

impl MotionConfig {
    /// True when the estimate goes through the track blocks (a motion model or known
    /// tracks).
    pub fn is_active(&self) -> bool {
        self.motion != Motion::None || self.known_tracks.is_some()
    }

    /// Checks every value; errors name the field (`process_noise`, `scan_period_s`,
    /// `estimate_time_offsets`, `known_tracks`).
    pub fn check(&self) -> Result<()> {
        if !(self.process_noise.is_finite() && self.process_noise > 0.0) {
            return Err(invalid("process_noise", "must be a finite number > 0"));
        }
        if !(self.scan_period_s.is_finite() && self.scan_period_s > 0.0) {
            return Err(invalid("scan_period_s", "must be a finite number > 0"));
        }
        if self.estimate_time_offsets && self.motion == Motion::Ncv {
            return Err(invalid(
                "estimate_time_offsets",
                "is implemented with motion cv (and known tracks) only: with ncv a row \
                 taken at t − δ falls between the states, whose times and prior would move \
                 with δ",
            ));
        }
        if self.estimate_time_offsets && self.motion == Motion::None && self.known_tracks.is_none()
        {
            return Err(invalid(
                "estimate_time_offsets",
                "needs a motion model (cv) or known tracks to tie the clocks together",
            ));
        }
        Ok(())
    }
}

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
    /// out (`motion_residuals.rs`).
    pub residual_rad: Vec<f64>,
    /// Per NCV target used: the first unit of each of its states (units closer in time
    /// than the merge window share a state, `track_ncv.rs`); empty for the other targets.
    pub ncv_states: Vec<Vec<usize>>,
}

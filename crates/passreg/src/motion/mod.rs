//! The motion domain (math.md §11): the target motion models ([`Motion`]) and their options
//! ([`MotionConfig`]), the known tracks ([`KnownTracks`], math.md §11 "Known tracks"), and what
//! an estimate with a motion model reports beyond the biases ([`MotionDetails`],
//! [`TrackPoint`]).
//!
//! These are the types of the problem, not of an estimator: the readers (`io`), the bound and
//! the estimators all use them, and this module imports none of those. The estimate with a
//! motion model is exact ML's (`ml/motion/estimate.rs`).

mod details;
mod known;

pub use details::{GlobalCovariance, MotionDetails, ScoreTest, TrackPoint, residual_dof};
pub use known::{KnownPoint, KnownTracks, TimeKey};

use crate::config::invalid;
use crate::error::Result;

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
    /// Also compute every row's leverage ([`MotionDetails::leverage`]; the noise estimate
    /// and the robust gate read them). NCV computes them always, for its σ-scale test
    /// (math.md §11, "Leverages"); measured, they cost CV about 30 % of an estimate, NCV 20 %.
    #[serde(skip)]
    pub leverages: bool,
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
            leverages: false,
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

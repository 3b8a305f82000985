//! The motion options of `estimate`, `crlb` and `montecarlo` (math.md §11) as given, and
//! their resolution into the library's [`MotionConfig`] with a notice for each option
//! given that does not apply.

use crate::motion::{Motion, MotionConfig};

use super::notice::{Notice, NoticeKind, RequestError};
use super::option::OptionId;

/// The motion options as given (`None` / `false`: not given).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionOptions {
    /// The target motion model of exact ML (default: none).
    pub motion: Option<Motion>,
    /// The NCV white-acceleration spectral density q, length²/time³ (required with NCV).
    pub process_noise: Option<f64>,
    /// Seconds per scan, for scans with a motion model (default 1).
    pub scan_period: Option<f64>,
    /// Also estimate each sensor's clock offset.
    pub estimate_time_offsets: bool,
    /// The sensor whose clock is the reference (default: the first sensor).
    pub time_reference: Option<String>,
}

impl MotionOptions {
    /// The motion options, in the order of `--help`.
    pub const OPTIONS: [OptionId; 5] = [
        OptionId::Motion,
        OptionId::ProcessNoise,
        OptionId::ScanPeriod,
        OptionId::EstimateTimeOffsets,
        OptionId::TimeReference,
    ];

    /// The motion model asked for (none when not given).
    pub fn model(&self) -> Motion {
        self.motion.unwrap_or_default()
    }

    /// Whether the motion option `id` was given.
    pub fn given(&self, id: OptionId) -> bool {
        match id {
            OptionId::Motion => self.motion.is_some(),
            OptionId::ProcessNoise => self.process_noise.is_some(),
            OptionId::ScanPeriod => self.scan_period.is_some(),
            OptionId::EstimateTimeOffsets => self.estimate_time_offsets,
            OptionId::TimeReference => self.time_reference.is_some(),
            _ => false,
        }
    }

    /// What the options refuse whatever the data: NCV without its process noise.
    pub fn check(&self) -> Result<(), RequestError> {
        if self.model() == Motion::Ncv && self.process_noise.is_none() {
            return Err(RequestError::NcvNeedsProcessNoise);
        }
        Ok(())
    }

    /// The motion configuration (without known tracks and tracks, the caller's to set) and
    /// the notices for the options given that do not apply. `timed`: whether the data have
    /// times rather than scans; `known`: whether known tracks are given (they use the
    /// options as a motion model does).
    pub fn resolve(
        &self,
        timed: bool,
        known: bool,
    ) -> Result<(MotionConfig, Vec<Notice>), RequestError> {
        self.check()?;
        let motion = self.model();
        let defaults = MotionConfig::default();
        let mut notices = Vec::new();
        let process_noise = match (motion, self.process_noise) {
            (Motion::Ncv, Some(q)) => q,
            (_, Some(_)) => {
                notices.push(Notice::new(
                    OptionId::ProcessNoise,
                    NoticeKind::NotForMotion(motion),
                ));
                defaults.process_noise
            }
            (_, None) => defaults.process_noise,
        };
        let active = motion != Motion::None || known;
        if self.scan_period.is_some() {
            if !active {
                notices.push(Notice::new(OptionId::ScanPeriod, NoticeKind::NeedsMotion));
            } else if timed {
                notices.push(Notice::new(OptionId::ScanPeriod, NoticeKind::NeedsScans));
            }
        }
        if self.time_reference.is_some() && !self.estimate_time_offsets {
            notices.push(Notice::new(
                OptionId::TimeReference,
                NoticeKind::Needs(OptionId::EstimateTimeOffsets),
            ));
        }
        let config = MotionConfig {
            motion,
            process_noise,
            scan_period_s: self.scan_period.unwrap_or(defaults.scan_period_s),
            estimate_time_offsets: self.estimate_time_offsets,
            time_reference: self
                .time_reference
                .clone()
                .filter(|_| self.estimate_time_offsets),
            known_tracks: None,
            tracks: false,
            leverages: false,
        };
        Ok((config, notices))
    }
}

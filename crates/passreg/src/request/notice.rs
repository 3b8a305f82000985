//! What the command policy says about a request: notices for options given that do not
//! apply (the option is ignored, the command goes on: [`Notice`]) and errors for options
//! that cannot go together ([`RequestError`]). Both are keyed by an [`OptionId`] and render
//! their message for a front end's [`Spelling`].

use crate::error::Error;
use crate::estimator::Method;
use crate::motion::Motion;
use crate::warning::{Warning, WarningCode};

use super::option::{OptionId, Spelling};

/// Why an option given does not apply (its value is ignored).
#[derive(Clone, Debug, PartialEq)]
pub enum NoticeKind {
    /// The method does not use the option.
    NotForMethod(Method),
    /// The method does not use the sensor file's columns of the option (the bias prior's
    /// `bias_prior_std_deg`, `bias_prior_mean_deg`).
    ColumnsNotForMethod(Method),
    /// None of the methods of a Monte Carlo experiment uses the option.
    LeftOutByMethods,
    /// `process_noise` with a motion model other than NCV.
    NotForMotion(Motion),
    /// `scan_period` without a motion model or known tracks.
    NeedsMotion,
    /// `scan_period` for data with times.
    NeedsScans,
    /// `time_tolerance` with a motion model or known tracks.
    NotWithMotion,
    /// `time_tolerance` for data with scans.
    NeedsTimes,
    /// The option needs another one (`time_reference` needs `estimate_time_offsets`).
    Needs(OptionId),
    /// A motion model in a Monte Carlo experiment with the MLRs, which have none.
    MlOnly(Motion),
    /// `time_format` for a scenario with scans (the scenario's name).
    NeedsContinuousTime(String),
    /// The option does not apply with another one (`plot`'s `--method` with `--estimate`).
    NotWith(OptionId),
}

/// An option given that does not apply, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    /// The option.
    pub option: OptionId,
    /// Why it does not apply.
    pub kind: NoticeKind,
}

impl Notice {
    /// The notice of `option` for `kind`.
    pub fn new(option: OptionId, kind: NoticeKind) -> Self {
        Notice { option, kind }
    }

    /// The stable code of the notice: every notice is an option that does not apply.
    pub fn code(&self) -> WarningCode {
        WarningCode::OptionNotApplicable
    }

    /// The notice as a [`Warning`] (its code and its message as `s` spells it).
    pub fn warning(&self, s: Spelling) -> Warning {
        Warning::new(self.code(), self.message(s))
    }

    /// The message, naming the options as `s` spells them: the command line's
    /// `--epsilon-deg does not apply to --method ml (exact ML); ignored` is Python's
    /// `epsilon_deg does not apply to method "ml" (exact ML); ignored`.
    pub fn message(&self, s: Spelling) -> String {
        let opt = s.option(self.option);
        let motion = |m: &str| s.with_value(OptionId::Motion, m);
        match &self.kind {
            NoticeKind::NotForMethod(m) => format!(
                "{opt} does not apply to {} ({}); ignored",
                s.with_value(OptionId::Method, m.name()),
                m.label()
            ),
            NoticeKind::ColumnsNotForMethod(m) => format!(
                "the sensor file's columns bias_prior_std_deg, bias_prior_mean_deg do not apply \
                 to {} ({}); ignored",
                s.with_value(OptionId::Method, m.name()),
                m.label()
            ),
            NoticeKind::LeftOutByMethods => {
                let names: Vec<&str> = self
                    .option
                    .used_by()
                    .unwrap_or_default()
                    .iter()
                    .map(|m| m.name())
                    .collect();
                format!(
                    "{opt} applies to {} only, which {} leaves out; ignored",
                    names.join(" and "),
                    s.option(OptionId::Methods)
                )
            }
            NoticeKind::NotForMotion(m) => format!(
                "{opt} applies to {} only (not {}); ignored",
                motion("ncv"),
                motion(m.name())
            ),
            NoticeKind::NeedsMotion => format!(
                "{opt} applies with a motion model ({} or ncv) or known tracks; ignored",
                motion("cv")
            ),
            NoticeKind::NeedsScans => {
                format!("{opt} applies to a scan column; the data have times; ignored")
            }
            NoticeKind::NotWithMotion => format!(
                "{opt} applies without a motion model (with one every row keeps its own time); \
                 ignored"
            ),
            NoticeKind::NeedsTimes => {
                format!("{opt} applies to a time column; the measurements have scans; ignored")
            }
            NoticeKind::Needs(other) => {
                format!("{opt} applies with {}; ignored", s.option(*other))
            }
            NoticeKind::MlOnly(m) => format!(
                "{} applies to {} only; {} estimate with a free position per scan",
                s.with_value(self.option, m.name()),
                motion_methods(true).join(" and "),
                motion_methods(false).join(" and ")
            ),
            NoticeKind::NeedsContinuousTime(scenario) => format!(
                "{opt} applies to scenarios in continuous time; scenario {scenario} has scans; \
                 ignored"
            ),
            NoticeKind::NotWith(other) => format!(
                "{opt} does not apply with {} (the report's biases are used); ignored",
                s.option(*other)
            ),
        }
    }
}

/// The names of the registered methods that estimate with a motion model (`motion`) or
/// of those that do not.
fn motion_methods(motion: bool) -> Vec<&'static str> {
    Method::all()
        .filter(|m| m.capabilities().motion == motion)
        .map(Method::name)
        .collect()
}

/// The warnings of `notices`, their messages as `s` spells them.
pub fn warnings(notices: &[Notice], s: Spelling) -> Vec<Warning> {
    notices.iter().map(|n| n.warning(s)).collect()
}

/// An analysis's warning with the option that helps, as `s` spells it: when `suggest` (the
/// noise estimate was not asked for) the χ² warning
/// names the noise estimate (`--estimate-sigma`, Python's `estimate_sigma`); every other
/// warning as it is.
pub fn spelled(w: &Warning, s: Spelling, suggest: bool) -> Warning {
    match w.code() {
        WarningCode::Chi2High if suggest => Warning::new(
            w.code(),
            format!(
                "{} ({} estimates each sensor's noise from the residuals)",
                w.message(),
                s.option(OptionId::EstimateSigma)
            ),
        ),
        _ => w.clone(),
    }
}

/// A request the command refuses: options that cannot go together (the command line's
/// usage errors, exit status 2; Python's `InputError`), or an error of the library.
#[derive(Debug)]
pub enum RequestError {
    /// A motion model or known tracks (`option`: [`OptionId::Motion`] with the model, or
    /// [`OptionId::KnownTracks`]) with a method other than exact ML.
    MlOnly {
        /// `Motion` or `KnownTracks`.
        option: OptionId,
        /// The motion model (for `Motion`).
        motion: Motion,
        /// The method asked for.
        method: Method,
    },
    /// An option that does not apply with a motion model or known tracks
    /// ([`OptionId::Positions`], [`OptionId::EstimateSigma`]).
    NotWithMotion(OptionId),
    /// The tracks asked for without a motion model or known tracks.
    TracksNeedMotion,
    /// NCV without its process noise.
    NcvNeedsProcessNoise,
    /// Clock offsets of a bound without a motion model.
    OffsetsNeedMotion,
    /// No Monte Carlo run.
    RunsZero,
    /// A trajectory and measurements of which one has times and the other scans.
    AxesDiffer {
        /// The trajectory's name.
        trajectory: String,
        /// Whether it has times.
        trajectory_timed: bool,
        /// The measurements' name.
        measurements: String,
    },
    /// Every estimate of every Monte Carlo run failed (the first reason).
    EveryEstimateFailed(String),
    /// An error of the library (a value refused, a file that cannot be read, …).
    Library(Error),
}

impl From<Error> for RequestError {
    fn from(e: Error) -> Self {
        RequestError::Library(e)
    }
}

impl RequestError {
    /// Whether the input is at fault (all but some library errors).
    pub fn is_input_error(&self) -> bool {
        match self {
            RequestError::Library(e) => e.is_input_error(),
            _ => true,
        }
    }

    /// The option the error is about, when it is about one.
    pub fn option(&self) -> Option<OptionId> {
        match self {
            RequestError::MlOnly { option, .. } | RequestError::NotWithMotion(option) => {
                Some(*option)
            }
            RequestError::TracksNeedMotion => Some(OptionId::Tracks),
            RequestError::NcvNeedsProcessNoise => Some(OptionId::ProcessNoise),
            RequestError::OffsetsNeedMotion => Some(OptionId::EstimateTimeOffsets),
            RequestError::RunsZero => Some(OptionId::Runs),
            RequestError::Library(Error::InvalidParameter { name, .. }) => OptionId::of_field(name),
            _ => None,
        }
    }

    /// The message, naming the options as `s` spells them (a library parameter error names
    /// the option that sets the field: `invalid parameter --epsilon-deg: …`).
    pub fn message(&self, s: Spelling) -> String {
        let method = |m: &str| s.with_value(OptionId::Method, m);
        let motion = |m: &str| s.with_value(OptionId::Motion, m);
        match self {
            RequestError::MlOnly {
                option,
                motion: m,
                method: given,
            } => format!(
                "{} is implemented for {} only (exact ML over the tracks), not {}",
                if *option == OptionId::Motion {
                    motion(m.name())
                } else {
                    s.option(*option)
                },
                motion_methods(true)
                    .iter()
                    .map(|m| method(m))
                    .collect::<Vec<_>>()
                    .join(" or "),
                method(given.name())
            ),
            RequestError::NotWithMotion(option) => format!(
                "{} does not apply with a motion model or known tracks ({})",
                s.option(*option),
                if *option == OptionId::Positions {
                    format!(
                        "the positions are the tracks: use {}",
                        s.option(OptionId::Tracks)
                    )
                } else {
                    "it is defined for the per-unit model only".into()
                }
            ),
            RequestError::TracksNeedMotion => format!(
                "{} needs a motion model ({} or ncv) or known tracks: without one there are no \
                 tracks ({} {} the per-unit positions)",
                s.option(OptionId::Tracks),
                motion("cv"),
                s.option(OptionId::Positions),
                s.output_verb()
            ),
            RequestError::NcvNeedsProcessNoise => format!(
                "{} needs {} Q: the spectral density of the targets' white acceleration, \
                 length²/time³ in the units of the files (e.g. 1 for a target in km that may \
                 change its speed by about 1 km/s in a second)",
                motion("ncv"),
                s.option(OptionId::ProcessNoise)
            ),
            RequestError::OffsetsNeedMotion => format!(
                "{} needs a motion model ({}) to tie the clocks together",
                s.option(OptionId::EstimateTimeOffsets),
                motion("cv")
            ),
            RequestError::RunsZero => format!("{} must be at least 1", s.option(OptionId::Runs)),
            RequestError::AxesDiffer {
                trajectory,
                trajectory_timed,
                measurements,
            } => {
                let has = |timed: bool| if timed { "times" } else { "scans" };
                format!(
                    "{trajectory} has {} but {measurements} has {}: both must have scans or \
                     both times",
                    has(*trajectory_timed),
                    has(!*trajectory_timed)
                )
            }
            RequestError::EveryEstimateFailed(why) => {
                format!("every estimate of every run failed: {why}")
            }
            RequestError::Library(e) => describe(e, s),
        }
    }
}

/// The message of a library error, a parameter error naming the option that sets the
/// field as `s` spells it (`invalid parameter --epsilon-deg: …`, `invalid parameter
/// epsilon_deg: …`).
pub fn describe(e: &Error, s: Spelling) -> String {
    match e {
        Error::InvalidParameter { name, message } => {
            format!("invalid parameter {}: {message}", s.field(name))
        }
        other => other.to_string(),
    }
}

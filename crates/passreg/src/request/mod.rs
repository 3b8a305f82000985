//! The command policy, written once for every front end (the command line, Python): which
//! option applies to which method or motion model, the errors for options that cannot go
//! together, and the notices for options given that do not apply (they are ignored).
//!
//! A front end only parses its arguments into a typed request (`Option<T>` for an option
//! that may be given; `true` for a flag given), resolves it here into the library's
//! settings and a list of [`Notice`]s, runs it, and prints. Notices and errors are keyed by
//! an [`OptionId`] and render their message for the front end's [`Spelling`]: the command
//! line's `--epsilon-deg does not apply to --method ml (exact ML); ignored` is Python's
//! `epsilon_deg does not apply to method "ml" (exact ML); ignored`.
//!
//! - [`estimate`]: the estimator options and the `estimate` request, in its steps;
//! - [`motion`]: the motion options (math.md §11);
//! - [`conventions`]: the convention options (math.md §14) and the warnings for data that
//!   look like another convention;
//! - [`crlb`], [`map`], [`montecarlo`], [`simulate`]: those commands' checks and warnings.

pub mod conventions;
pub mod crlb;
pub mod estimate;
pub mod map;
pub mod montecarlo;
pub mod motion;
pub mod notice;
pub mod option;
pub mod simulate;

#[cfg(test)]
mod tests;

pub use conventions::ConventionOptions;
pub use estimate::{EstimateRequest, EstimatorOptions, Outcome, ResolvedEstimate};
pub use montecarlo::{Experiment, MonteCarloRequest};
pub use motion::MotionOptions;
pub use notice::{Notice, NoticeKind, RequestError, describe, spelled};
pub use option::{OptionId, Spelling};

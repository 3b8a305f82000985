//! The motion options of the command line (`--motion`, `--process-noise`, `--scan-period`,
//! `--estimate-time-offsets`, `--time-reference`) turned into the library's
//! [`MotionConfig`], with a warning for each option given that does not apply.

use clap::ArgMatches;
use passreg::motion::{Motion, MotionConfig};

use crate::cli::MotionArgs;
use crate::commands::estimate::given;
use crate::output::UsageError;

/// The motion configuration of `args`, and the warnings for options that do not apply.
/// `timed`: whether the data have times (a `time` column) rather than scans; `known`:
/// whether known tracks are given (they use the options as a motion model does).
pub fn motion_config(
    args: &MotionArgs,
    matches: Option<&ArgMatches>,
    timed: bool,
    known: bool,
) -> anyhow::Result<(MotionConfig, Vec<String>)> {
    let motion: Motion = args.motion.into();
    let mut warnings = Vec::new();
    let defaults = MotionConfig::default();
    let process_noise = match (motion, args.process_noise) {
        (Motion::Ncv, Some(q)) => q,
        (Motion::Ncv, None) => {
            return Err(UsageError(
                "--motion ncv needs --process-noise Q: the spectral density of the targets' \
                 white acceleration, length²/time³ in the units of the files (e.g. 1 for a \
                 target in km that may change its speed by about 1 km/s in a second)"
                    .into(),
            )
            .into());
        }
        (_, Some(_)) => {
            warnings.push(format!(
                "--process-noise applies to --motion ncv only (not --motion {}); ignored",
                motion.name()
            ));
            defaults.process_noise
        }
        (_, None) => defaults.process_noise,
    };
    let active = motion != Motion::None || known;
    if given(matches, "scan_period") {
        if !active {
            warnings.push(
                "--scan-period applies with a motion model (--motion cv or ncv) or known \
                 tracks; ignored"
                    .into(),
            );
        } else if timed {
            warnings.push(
                "--scan-period applies to a scan column; the data have times; ignored".into(),
            );
        }
    }
    if args.time_reference.is_some() && !args.estimate_time_offsets {
        warnings.push("--time-reference applies with --estimate-time-offsets; ignored".into());
    }
    Ok((
        MotionConfig {
            motion,
            process_noise,
            scan_period_s: args.scan_period.unwrap_or(defaults.scan_period_s),
            estimate_time_offsets: args.estimate_time_offsets,
            time_reference: args
                .time_reference
                .clone()
                .filter(|_| args.estimate_time_offsets),
            known_tracks: None,
            tracks: false,
        },
        warnings,
    ))
}

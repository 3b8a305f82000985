//! `passreg estimate`: reads a sensor and a measurement file, estimates the biases with the
//! sensors that have usable data ([`passreg::settings::estimate_covered`]), analyses the
//! estimate ([`passreg::diagnostics::analyse`]) and reports it (interface.md, "JSON of
//! estimate", "Diagnostics"), with the registered measurements and the positions on
//! request. Every warning is printed on standard error (unless `--quiet`) and is in the
//! report's `diagnostics.warnings`.

mod text;

use std::time::Instant;

use clap::ArgMatches;
use passreg::Method;
use passreg::angle::deg_to_rad;
use passreg::coverage::CoveredEstimate;
use passreg::diagnostics::{Analysis, DiagnosticsOptions, analyse};
use passreg::io::ReadOptions;
use passreg::mlr::MlrConfig;
use passreg::motion::Motion;
use passreg::report::tables::{
    position_rows, registered_rows, track_rows, write_positions, write_registered, write_tracks,
};
use passreg::report::{EstimateReport, EstimateTimings};
use passreg::settings::{EstimatorSettings, estimate_covered};
use passreg::{Measurements, Sensor};

use crate::cli::{EstimateArgs, Format};
use crate::output::{
    EXIT_WARNING, Ui, UsageError, at_most_one_dash, input_name, is_dash, read_input, write_atomic,
    write_stderr, write_stdout,
};

/// Whether the option `id` was given on the command line (not its default).
pub fn given(matches: Option<&ArgMatches>, id: &str) -> bool {
    matches
        .and_then(|m| m.value_source(id))
        .is_some_and(|s| s == clap::parser::ValueSource::CommandLine)
}

/// The warnings for options given that `method` does not use.
pub fn inapplicable(method: Method, matches: Option<&ArgMatches>) -> Vec<String> {
    let mut out = Vec::new();
    let mut check = |id: &str, flag: &str, used_by: &[Method]| {
        if given(matches, id) && !used_by.contains(&method) {
            out.push(format!(
                "{flag} does not apply to --method {} ({}); ignored",
                method.name(),
                method.label()
            ));
        }
    };
    check("epsilon_deg", "--epsilon-deg", &[Method::Mlr, Method::Mmlr]);
    check("primary", "--primary", &[Method::Mlr, Method::Mmlr]);
    check("min_crossing_deg", "--min-crossing-deg", &[Method::Mmlr]);
    for (id, flag) in [
        ("process_noise", "--process-noise"),
        ("scan_period", "--scan-period"),
        ("estimate_time_offsets", "--estimate-time-offsets"),
        ("time_reference", "--time-reference"),
    ] {
        check(id, flag, &[Method::Ml]);
    }
    out
}

/// The estimator settings of the arguments (`sensors` resolves the `--primary` ids;
/// `motion` is the motion configuration of the motion options).
fn settings(
    args: &EstimateArgs,
    sensors: &[Sensor],
    motion: passreg::motion::MotionConfig,
) -> anyhow::Result<EstimatorSettings> {
    let primary = match &args.primary {
        Some(ids) => MlrConfig::default().primary_ids(sensors, ids)?.primary,
        None => None,
    };
    Ok(EstimatorSettings {
        epsilon_rad: deg_to_rad(args.epsilon_deg),
        max_iterations: args.max_iterations,
        min_crossing_rad: deg_to_rad(args.min_crossing_deg),
        primary,
        robust: args.robust,
        motion,
    })
}

/// Reads the sensor and measurement files (either may be `-`).
pub fn read_inputs(
    sensors: &std::path::Path,
    measurements: &std::path::Path,
) -> anyhow::Result<(Vec<Sensor>, Measurements)> {
    at_most_one_dash(
        "input",
        [
            ("--sensors", Some(sensors)),
            ("--measurements", Some(measurements)),
        ],
    )?;
    read_inputs_with(sensors, measurements, &ReadOptions::default())
}

/// [`read_inputs`] with the grouping options of timestamped rows.
pub fn read_inputs_with(
    sensors: &std::path::Path,
    measurements: &std::path::Path,
    options: &ReadOptions,
) -> anyhow::Result<(Vec<Sensor>, Measurements)> {
    let s = passreg::io::parse_sensors(&read_input(sensors)?, &input_name(sensors))?;
    let m = passreg::io::parse_measurements_with(
        &read_input(measurements)?,
        &input_name(measurements),
        &s,
        options,
    )?;
    Ok((s, m))
}

/// Writes a table to its file, or to standard output for `-`.
fn write_table(
    path: &std::path::Path,
    write: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>,
    ui: &Ui,
) -> anyhow::Result<()> {
    let mut bytes = Vec::new();
    write(&mut bytes)?;
    if is_dash(path) {
        write_stdout(&bytes)
    } else {
        write_atomic(path, &bytes)?;
        ui.info(&format!("wrote {}", path.display()));
        Ok(())
    }
}

/// The estimate and its analysis, with the warnings of the command line added.
pub struct Outcome {
    /// The estimate over all sensors.
    pub covered: CoveredEstimate,
    /// Its analysis.
    pub analysis: Analysis,
    /// The settings used.
    pub settings: EstimatorSettings,
    /// Seconds reading and estimating.
    pub timings: EstimateTimings,
}

/// Estimates and analyses: what `estimate` and `plot` share. `warnings` (those of the
/// command line) come first in the analysis's warnings.
#[allow(clippy::too_many_arguments)]
pub fn estimate_and_analyse(
    method: Method,
    settings: EstimatorSettings,
    strict: bool,
    estimate_sigma: bool,
    sensors: &[Sensor],
    measurements: &Measurements,
    read_s: f64,
    warnings: Vec<String>,
) -> anyhow::Result<Outcome> {
    let t = Instant::now();
    let covered = estimate_covered(method, &settings, sensors, measurements, strict)?;
    let solve_s = t.elapsed().as_secs_f64();
    let options = DiagnosticsOptions {
        estimate_sigma,
        ..Default::default()
    };
    let mut analysis = analyse(sensors, measurements, &covered.estimate, &options);
    analysis.diagnostics.warnings.splice(0..0, warnings);
    Ok(Outcome {
        covered,
        analysis,
        settings,
        timings: EstimateTimings { read_s, solve_s },
    })
}

/// Runs the command; returns the exit status.
pub fn run(args: EstimateArgs, ui: &Ui, matches: Option<&ArgMatches>) -> anyhow::Result<i32> {
    at_most_one_dash(
        "output",
        [
            ("--output", args.report.output.as_deref()),
            ("--registered", args.registered.as_deref()),
            ("--positions", args.positions.as_deref()),
            ("--tracks", args.tracks.as_deref()),
        ],
    )?;
    at_most_one_dash(
        "input",
        [
            ("--sensors", Some(args.sensors.as_path())),
            ("--measurements", Some(args.measurements.as_path())),
            ("--known-tracks", args.known_tracks.as_deref()),
        ],
    )?;
    let method: Method = args.method.into();
    let motion_model: Motion = args.motion.motion.into();
    let known = args.known_tracks.is_some();
    let active = motion_model != Motion::None || known;
    if active && method != Method::Ml {
        return Err(UsageError(format!(
            "{} is implemented for --method ml only (exact ML over the tracks), not --method {}",
            if motion_model != Motion::None {
                format!("--motion {}", motion_model.name())
            } else {
                "--known-tracks".to_string()
            },
            method.name()
        ))
        .into());
    }
    if active {
        for (flag, on) in [
            ("--positions", args.positions.is_some()),
            ("--estimate-sigma", args.estimate_sigma),
        ] {
            if on {
                let why = if flag == "--positions" {
                    "the positions are the tracks: use --tracks"
                } else {
                    "the noise estimate is implemented for the per-unit model only"
                };
                return Err(UsageError(format!(
                    "{flag} does not apply with a motion model or known tracks ({why})"
                ))
                .into());
            }
        }
    } else if args.tracks.is_some() {
        return Err(UsageError(
            "--tracks needs a motion model (--motion cv or ncv) or known tracks: without one \
             there are no tracks (--positions writes the per-unit positions)"
                .into(),
        )
        .into());
    }
    let mut warnings = inapplicable(method, matches);
    // Units of rows within a tolerance: only without a motion model (a motion model keeps
    // every row at its own time).
    let tolerance = match args.time_tolerance {
        Some(_) if active => {
            warnings.push(
                "--time-tolerance applies without a motion model (with one every row keeps its \
                 own time); ignored"
                    .into(),
            );
            None
        }
        t => t,
    };
    let read_options = ReadOptions {
        time_tolerance_s: tolerance,
    };
    read_options.check()?;
    let t0 = Instant::now();
    let (sensors, measurements) =
        read_inputs_with(&args.sensors, &args.measurements, &read_options)?;
    let timed = measurements.time_axis().is_some();
    if tolerance.is_some() && !timed {
        warnings.push(
            "--time-tolerance applies to a time column; the measurements have scans; ignored"
                .into(),
        );
    }
    let (mut motion, motion_warnings) =
        crate::motion::motion_config(&args.motion, matches, timed, known)?;
    if method == Method::Ml {
        warnings.extend(motion_warnings);
    }
    if let Some(p) = &args.known_tracks {
        motion.known_tracks = Some(passreg::io::parse_known_tracks(
            &read_input(p)?,
            &input_name(p),
        )?);
    }
    motion.tracks = args.tracks.is_some();
    // Check the settings before the work (bad flags are errors that name the flag).
    let settings = settings(&args, &sensors, motion)?;
    passreg::settings::build_estimator(method, &settings)?;
    let read_s = t0.elapsed().as_secs_f64();
    ui.info(&format!(
        "read {} sensors, {} measurements in {} units ({read_s:.3} s)",
        sensors.len(),
        measurements.len(),
        measurements.n_units()
    ));
    let t = Instant::now();
    let out = estimate_and_analyse(
        method,
        settings,
        args.strict,
        args.estimate_sigma,
        &sensors,
        &measurements,
        read_s,
        warnings,
    )?;
    ui.info(&format!(
        "estimated in {:.3} s, diagnostics in {:.3} s",
        out.timings.solve_s,
        t.elapsed().as_secs_f64() - out.timings.solve_s
    ));
    let est = &out.covered.estimate;
    let mut report = EstimateReport::with_analysis(
        est,
        &sensors,
        &measurements,
        out.timings.clone(),
        &out.analysis,
        Some(&out.settings),
    );
    if let Some(s) = report.settings.as_mut()
        && timed
    {
        s.time_tolerance_s = tolerance;
    }
    if let Some(p) = &args.registered {
        let rows = registered_rows(&sensors, &measurements, est, &out.analysis);
        write_table(p, |b| write_registered(b, &rows), ui)?;
    }
    if let Some(p) = &args.positions {
        let rows = position_rows(&sensors, &measurements, est, &out.analysis);
        write_table(p, |b| write_positions(b, &rows), ui)?;
    }
    if let Some(p) = &args.tracks {
        let rows = track_rows(&measurements, est);
        write_table(p, |b| write_tracks(b, &rows), ui)?;
    }
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => text::render(&report),
    };
    // A table on standard output sends the text report to standard error.
    let table_on_stdout = [&args.registered, &args.positions, &args.tracks]
        .iter()
        .any(|p| p.as_deref().is_some_and(is_dash));
    match &args.report.output {
        Some(p) if !is_dash(p) => write_atomic(p, body.as_bytes())?,
        _ if table_on_stdout => write_stderr(body.as_bytes()),
        _ => write_stdout(body.as_bytes())?,
    }
    let warnings = &report.diagnostics.warnings;
    for w in warnings {
        ui.warn(w);
    }
    Ok(
        if args.fail_on_warning && (!report.converged || !warnings.is_empty()) {
            EXIT_WARNING
        } else {
            0
        },
    )
}

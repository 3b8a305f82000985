//! `passreg estimate`: reads a sensor and a measurement file, estimates the biases with the
//! sensors that have usable data ([`passreg::coverage::estimate_covered`]), analyses the
//! estimate ([`passreg::diagnostics::analyse`]) and reports it (interface.md, "JSON of
//! estimate", "Diagnostics"), with the registered measurements and the positions on
//! request. Every warning is printed on standard error (unless `--quiet`) and is in the
//! report's `diagnostics.warnings`.

mod text;

use std::time::Instant;

use clap::ArgMatches;
use passreg::Method;
use passreg::angle::deg_to_rad;
use passreg::coverage::{CoveredEstimate, estimate_covered};
use passreg::diagnostics::{Analysis, DiagnosticsOptions, analyse};
use passreg::mlr::MlrConfig;
use passreg::report::tables::{position_rows, registered_rows, write_positions, write_registered};
use passreg::report::{EstimateReport, EstimateTimings};
use passreg::settings::EstimatorSettings;
use passreg::{Measurements, Sensor};

use crate::cli::{EstimateArgs, Format};
use crate::output::{
    EXIT_WARNING, Ui, at_most_one_dash, input_name, is_dash, read_input, write_atomic,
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
    out
}

/// The estimator settings of the arguments (`sensors` resolves the `--primary` ids).
fn settings(args: &EstimateArgs, sensors: &[Sensor]) -> anyhow::Result<EstimatorSettings> {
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
    let s = passreg::io::parse_sensors(&read_input(sensors)?, &input_name(sensors))?;
    let m =
        passreg::io::parse_measurements(&read_input(measurements)?, &input_name(measurements), &s)?;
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
        ],
    )?;
    let t0 = Instant::now();
    let (sensors, measurements) = read_inputs(&args.sensors, &args.measurements)?;
    // Check the settings before the work (bad flags are errors that name the flag).
    let method: Method = args.method.into();
    let settings = settings(&args, &sensors)?;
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
        inapplicable(method, matches),
    )?;
    ui.info(&format!(
        "estimated in {:.3} s, diagnostics in {:.3} s",
        out.timings.solve_s,
        t.elapsed().as_secs_f64() - out.timings.solve_s
    ));
    let est = &out.covered.estimate;
    let report = EstimateReport::with_analysis(
        est,
        &sensors,
        &measurements,
        out.timings.clone(),
        &out.analysis,
        Some(&out.settings),
    );
    if let Some(p) = &args.registered {
        let rows = registered_rows(&sensors, &measurements, est, &out.analysis);
        write_table(p, |b| write_registered(b, &rows), ui)?;
    }
    if let Some(p) = &args.positions {
        let rows = position_rows(&sensors, &measurements, est, &out.analysis);
        write_table(p, |b| write_positions(b, &rows), ui)?;
    }
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => text::render(&report),
    };
    // A table on standard output sends the text report to standard error.
    let table_on_stdout = [&args.registered, &args.positions]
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

//! `passreg estimate`: reads a sensor and a measurement file, estimates the biases with the
//! sensors that have usable data ([`passreg::settings::estimate_covered`]), analyses the
//! estimate ([`passreg::diagnostics::analyse`]) and reports it (interface.md, "JSON of
//! estimate", "Diagnostics"), with the registered measurements and the positions on
//! request. The arguments are the library's request ([`passreg::request::EstimateRequest`]:
//! what applies, what is refused, the notices for options ignored). Every warning is
//! printed on standard error (unless `--quiet`) and is in the report's
//! `diagnostics.warnings`.

mod text;

use std::time::Instant;

use clap::ArgMatches;
use passreg::convention::columns::TableKind;
use passreg::io::ReadOptions;
use passreg::report::tables::{
    position_rows, track_rows, write_positions, write_registered, write_tracks,
};
use passreg::request::conventions::{ReadContext, unused_columns_message};
use passreg::{Measurements, Sensor};

use crate::cli::{EstimateArgs, Format};
use crate::output::{
    EXIT_WARNING, Ui, at_most_one_dash, input_name, is_dash, read_input, write_atomic,
    write_stderr, write_stdout,
};
use crate::request::{SPELLING, estimate_request, refused};

/// The beacons of `--beacons FILE` (`-` reads standard input) for the field of
/// `sensors`, when given.
pub fn read_beacons(
    path: Option<&std::path::Path>,
    sensors: &[passreg::sensor::Sensor],
) -> anyhow::Result<Option<Vec<passreg::beacon::Beacon>>> {
    match path {
        Some(p) => Ok(Some(passreg::io::parse_beacons(
            &read_input(p)?,
            &input_name(p),
            sensors,
        )?)),
        None => Ok(None),
    }
}

/// The known tracks of `--known-tracks FILE` (`-` reads standard input) for the field of
/// `sensors` (`lat`, `lon` with geodetic sensors), when given.
pub fn read_known_tracks(
    path: Option<&std::path::Path>,
    sensors: &[passreg::sensor::Sensor],
) -> anyhow::Result<Option<passreg::motion::KnownTracks>> {
    match path {
        Some(p) => Ok(Some(passreg::io::parse_known_tracks_in(
            &read_input(p)?,
            &input_name(p),
            sensors,
        )?)),
        None => Ok(None),
    }
}

/// Reads the sensor and measurement files (either may be `-`) with the reading options
/// (the grouping of timestamped rows, the conventions) and the platforms of moving sensors
/// (`--platforms`, math.md §19), and what the readers noted; with `--verbose` names the
/// columns not used.
pub fn read_inputs_with(
    sensors: &std::path::Path,
    measurements: &std::path::Path,
    platforms: Option<&std::path::Path>,
    options: &ReadOptions,
    ui: &Ui,
) -> anyhow::Result<(Vec<Sensor>, Measurements, ReadContext)> {
    let bytes = read_input(sensors)?;
    let name = input_name(sensors);
    let field = passreg::io::parse_sensor_field(&bytes, &name)?;
    let sensor_columns = passreg::io::sensor_file_columns(&bytes, &name)?;
    let platforms = read_platforms(platforms, &field, options)?;
    let (m_bytes, m_name) = crate::commands::import::measurement_input(measurements)?;
    let (s, m, notes) =
        passreg::io::parse_field(&m_bytes, &m_name, &field, options, platforms.as_ref())?;
    for (kind, unused) in [
        (TableKind::Sensors, &sensor_columns),
        (TableKind::Measurements, &notes.unused_columns),
    ] {
        if let Some(message) = unused_columns_message(kind, unused) {
            ui.info(&message);
        }
    }
    Ok((
        s,
        m,
        ReadContext {
            notes,
            sensor_columns,
        },
    ))
}

/// The platforms of `--platforms FILE` (`-` reads standard input) for the sensor field
/// `field`, their headings in the unit of the reading options, when given.
pub fn read_platforms(
    path: Option<&std::path::Path>,
    field: &passreg::io::SensorField,
    options: &ReadOptions,
) -> anyhow::Result<Option<passreg::io::Platforms>> {
    match path {
        Some(p) => Ok(Some(passreg::io::parse_platforms(
            &read_input(p)?,
            &input_name(p),
            field,
            &options.conventions,
        )?)),
        None => Ok(None),
    }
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

/// Runs the command; returns the exit status.
pub fn run(args: EstimateArgs, ui: &Ui, matches: &ArgMatches) -> anyhow::Result<i32> {
    at_most_one_dash(
        "output",
        [
            ("--output", args.report.output.as_deref()),
            ("--registered", args.registered.as_deref()),
            ("--biases-out", args.biases_out.as_deref()),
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
            ("--beacons", args.beacons.as_deref()),
            ("--platforms", args.platforms.as_deref()),
        ],
    )?;
    if let Some(f) = args.registered_format {
        crate::commands::import::registered_source(f.0, &args.measurements)?;
    }
    let request = estimate_request(&args, matches);
    let plan = request.plan().map_err(refused)?;
    let t0 = Instant::now();
    let (sensors, measurements, read) = read_inputs_with(
        &args.sensors,
        &args.measurements,
        args.platforms.as_deref(),
        &plan.read_options,
        ui,
    )?;
    let known = read_known_tracks(args.known_tracks.as_deref(), &sensors)?;
    // Check the settings before the work (bad flags are errors that name the flag).
    let resolved = plan
        .resolve(&sensors, &measurements, known)
        .map_err(refused)?
        .noting(read)
        .with_beacons(read_beacons(args.beacons.as_deref(), &sensors)?)?;
    let read_s = t0.elapsed().as_secs_f64();
    ui.info(&format!(
        "read {} sensors, {} measurements in {} units ({read_s:.3} s)",
        sensors.len(),
        measurements.len(),
        measurements.n_units()
    ));
    let t = Instant::now();
    let out = resolved.run(&sensors, &measurements, read_s)?;
    ui.info(&format!(
        "estimated in {:.3} s, diagnostics in {:.3} s",
        out.timings.solve_s,
        t.elapsed().as_secs_f64() - out.timings.solve_s
    ));
    let est = &out.covered.estimate;
    let report = out.report(&sensors, &measurements, SPELLING);
    if let Some(p) = &args.registered {
        match args.registered_format {
            Some(f) => {
                let bias: std::collections::HashMap<&str, f64> = report
                    .sensors
                    .iter()
                    .filter_map(|s| Some((s.id.as_str(), s.bias_deg?)))
                    .collect();
                let text = crate::commands::import::registered_in_format(
                    f.0,
                    &args.measurements,
                    &|id| bias.get(id).copied(),
                    ui,
                )?;
                write_table(p, |b| std::io::Write::write_all(b, text.as_bytes()), ui)?;
            }
            None => {
                let rows = out.registered_rows(&sensors, &measurements);
                write_table(p, |b| write_registered(b, &rows), ui)?;
            }
        }
    }
    if let Some(p) = &args.biases_out {
        let format = args
            .measurements
            .to_str()
            .and_then(passreg::io::formats::prefixed)
            .map(|(f, _)| f);
        let rows: Vec<(&str, Option<f64>, Option<f64>)> = report
            .sensors
            .iter()
            .map(|s| (s.id.as_str(), s.bias_deg, s.std_deg))
            .collect();
        let table = passreg::io::formats::write::biases(&rows, format);
        write_table(p, |b| std::io::Write::write_all(b, table.as_bytes()), ui)?;
    }
    if let Some(p) = &args.positions {
        let rows = position_rows(
            &sensors,
            out.measurements(&measurements),
            est,
            &out.analysis,
        );
        write_table(p, |b| write_positions(b, &rows), ui)?;
    }
    if let Some(p) = &args.tracks {
        let rows = track_rows(&sensors, out.measurements(&measurements), est);
        write_table(p, |b| write_tracks(b, &rows), ui)?;
    }
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => text::render(&report),
    };
    // A table on standard output sends the text report to standard error.
    let table_on_stdout = [
        &args.registered,
        &args.biases_out,
        &args.positions,
        &args.tracks,
    ]
    .iter()
    .any(|p| p.as_deref().is_some_and(is_dash));
    match &args.report.output {
        Some(p) if !is_dash(p) => write_atomic(p, body.as_bytes())?,
        _ if table_on_stdout => write_stderr(body.as_bytes()),
        _ => write_stdout(body.as_bytes())?,
    }
    let warnings = &report.diagnostics.warnings;
    for w in warnings {
        ui.warn(w.message());
    }
    Ok(
        if args.fail_on_warning && (!report.converged || !warnings.is_empty()) {
            EXIT_WARNING
        } else {
            0
        },
    )
}

//! `passreg crlb`: the Cramér–Rao lower bound of the biases for a true trajectory
//! (interface.md, "JSON of crlb"), with the scaled condition number of the bias information
//! and a warning (exit 0) when the geometry barely determines the biases.

use std::fmt::Write as _;

use passreg::report::CrlbReport;

use crate::cli::{CrlbArgs, Format};
use crate::output::{EXIT_WARNING, Ui, at_most_one_dash, emit, input_name, read_input};

/// Runs the command; returns the exit status.
pub fn run(args: CrlbArgs, ui: &Ui) -> anyhow::Result<i32> {
    at_most_one_dash(
        "input",
        [
            ("--sensors", Some(args.sensors.as_path())),
            ("--trajectory", Some(args.trajectory.as_path())),
            ("--measurements", args.measurements.as_deref()),
        ],
    )?;
    let sensors =
        passreg::io::parse_sensors(&read_input(&args.sensors)?, &input_name(&args.sensors))?;
    let truth = passreg::io::parse_trajectory(
        &read_input(&args.trajectory)?,
        &input_name(&args.trajectory),
    )?;
    let measured = match &args.measurements {
        Some(p) => Some(passreg::io::parse_measurements(
            &read_input(p)?,
            &input_name(p),
            &sensors,
        )?),
        None => None,
    };
    let bound = passreg::crlb::crlb(&sensors, &truth, measured.as_ref())?;
    let report = CrlbReport::new(&bound, &sensors);
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => {
            let mut out = String::new();
            let _ = writeln!(
                out,
                "Cramér–Rao lower bound of the biases over {} units; condition number {}",
                report.units,
                report
                    .condition_number
                    .map_or_else(|| "-".into(), |c| format!("{c:.3}"))
            );
            let _ = writeln!(out, "{:<12} {:>14}", "sensor", "crlb_std_deg");
            for s in &report.sensors {
                let _ = writeln!(out, "{:<12} {:>14.4}", s.id, s.crlb_std_deg);
            }
            for w in &report.warnings {
                let _ = writeln!(out, "warning: {w}");
            }
            out
        }
    };
    emit(&body, args.report.output.as_deref())?;
    for w in &report.warnings {
        ui.warn(w);
    }
    Ok(if args.fail_on_warning && !report.warnings.is_empty() {
        EXIT_WARNING
    } else {
        0
    })
}

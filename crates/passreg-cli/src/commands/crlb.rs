//! `passreg crlb`: the Cramér–Rao lower bound of the biases for a true trajectory
//! (interface.md, "JSON of crlb").

use std::fmt::Write as _;

use passreg::report::CrlbReport;

use crate::cli::{CrlbArgs, Format};
use crate::output::emit;

/// Runs the command.
pub fn run(args: CrlbArgs) -> anyhow::Result<()> {
    let sensors = passreg::io::read_sensors(&args.sensors)?;
    let truth = passreg::io::read_trajectory(&args.trajectory)?;
    let measured = match &args.measurements {
        Some(p) => Some(passreg::io::read_measurements(p, &sensors)?),
        None => None,
    };
    let bound = passreg::crlb::crlb(&sensors, &truth, measured.as_ref())?;
    if bound.dropped_at_sensor > 0 {
        eprintln!(
            "passreg: warning: {} (scan, sensor) pair(s) left out: the true position is at the \
             sensor, where its bearing is undefined",
            bound.dropped_at_sensor
        );
    }
    let report = CrlbReport::new(&bound, &sensors);
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => {
            let mut out = String::new();
            let _ = writeln!(
                out,
                "Cramér–Rao lower bound of the biases over {} scans",
                report.units
            );
            let _ = writeln!(out, "{:<12} {:>14}", "sensor", "crlb_std_deg");
            for s in &report.sensors {
                let _ = writeln!(out, "{:<12} {:>14.4}", s.id, s.crlb_std_deg);
            }
            out
        }
    };
    emit(&body, args.report.output.as_deref())
}

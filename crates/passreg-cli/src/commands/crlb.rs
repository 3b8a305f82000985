//! `passreg crlb`: the Cramér–Rao lower bound of the biases for a true trajectory
//! (interface.md, "JSON of crlb").

use std::fmt::Write as _;

use serde::Serialize;

use crate::cli::{CrlbArgs, Format};
use crate::output::emit;

/// One sensor's line of the report.
#[derive(Debug, Serialize)]
struct SensorReport {
    id: String,
    crlb_std_deg: f64,
}

/// The JSON report of interface.md.
#[derive(Debug, Serialize)]
struct Report {
    sensors: Vec<SensorReport>,
    covariance_deg2: Vec<Vec<f64>>,
    units: usize,
}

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
    let n = sensors.len();
    let report = Report {
        sensors: sensors
            .iter()
            .zip(bound.std_rad.iter())
            .map(|(s, v)| SensorReport {
                id: s.id.clone(),
                crlb_std_deg: v.to_degrees(),
            })
            .collect(),
        covariance_deg2: (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| bound.covariance_rad2[(i, j)].to_degrees().to_degrees())
                    .collect()
            })
            .collect(),
        units: bound.units,
    };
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

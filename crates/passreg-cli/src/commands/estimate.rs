//! `passreg estimate`: reads a sensor and a measurement file, runs one estimator through the
//! [`passreg::Estimator`] trait and reports the biases (interface.md, "JSON of estimate").

use std::fmt::Write as _;
use std::time::Instant;

use passreg::angle::deg_to_rad;
use passreg::mlr::MlrConfig;
use passreg::report::{EstimateReport, EstimateTimings};
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::{Estimator, Sensor};

use crate::cli::{EstimateArgs, Format};
use crate::output::emit;

/// The estimator for `args.method`, configured from the arguments through the library's
/// factory (`sensors` resolves the `--primary` ids of MLR).
fn estimator(args: &EstimateArgs, sensors: &[Sensor]) -> anyhow::Result<Box<dyn Estimator>> {
    let primary = match &args.primary {
        Some(ids) => MlrConfig::default().primary_ids(sensors, ids)?.primary,
        None => None,
    };
    let settings = EstimatorSettings {
        epsilon_rad: deg_to_rad(args.epsilon_deg),
        max_iterations: args.max_iterations,
        min_crossing_rad: deg_to_rad(args.min_crossing_deg),
        primary,
        ..EstimatorSettings::default()
    };
    Ok(build_estimator(args.method, &settings)?)
}

fn text(r: &EstimateReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "method {} ({}), {}, {} iterations",
        r.method.name(),
        r.method.label(),
        if r.converged {
            "converged"
        } else {
            "NOT converged"
        },
        r.iterations
    );
    let _ = writeln!(
        out,
        "{} scans, {} measurements used",
        r.scans_used, r.measurements_used
    );
    let truth = r.sensors.iter().any(|s| s.true_bias_deg.is_some());
    let _ = write!(out, "{:<12} {:>12} {:>10}", "sensor", "bias_deg", "std_deg");
    if truth {
        let _ = write!(out, " {:>14} {:>10}", "true_bias_deg", "error_deg");
    }
    out.push('\n');
    for s in &r.sensors {
        let _ = write!(out, "{:<12} {:>12.4} {:>10.4}", s.id, s.bias_deg, s.std_deg);
        if truth {
            match (s.true_bias_deg, s.error_deg) {
                (Some(t), Some(e)) => {
                    let _ = write!(out, " {t:>14.4} {e:>10.4}");
                }
                _ => {
                    let _ = write!(out, " {:>14} {:>10}", "-", "-");
                }
            }
        }
        out.push('\n');
    }
    for (name, list) in [
        ("substituted scans", &r.substituted_scans),
        ("skipped scans", &r.skipped_scans),
    ] {
        if let Some(serde_json::Value::Array(v)) = list {
            let items: Vec<String> = v
                .iter()
                .map(|x| match x {
                    serde_json::Value::Object(o) => {
                        format!("{}:{}", o["target"].as_str().unwrap_or(""), o["scan"])
                    }
                    other => other.to_string(),
                })
                .collect();
            let _ = writeln!(
                out,
                "{name} ({}): {}",
                items.len(),
                if items.is_empty() {
                    "none".to_string()
                } else {
                    items.join(" ")
                }
            );
        }
    }
    let _ = writeln!(
        out,
        "timings: read {:.6} s, solve {:.6} s",
        r.timings.read_s, r.timings.solve_s
    );
    out
}

/// Runs the command.
pub fn run(args: EstimateArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let sensors = passreg::io::read_sensors(&args.sensors)?;
    let est = estimator(&args, &sensors)?;
    let measurements = passreg::io::read_measurements(&args.measurements, &sensors)?;
    let read_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let result = est.estimate(&sensors, &measurements)?;
    let solve_s = t1.elapsed().as_secs_f64();
    if !result.converged() {
        eprintln!(
            "passreg: warning: {} did not converge after {} iterations; the estimate is printed as it stands",
            result.method.label(),
            result.iterations
        );
    }
    let report = EstimateReport::new(
        &result,
        &sensors,
        &measurements,
        EstimateTimings { read_s, solve_s },
    );
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => text(&report),
    };
    emit(&body, args.report.output.as_deref())
}

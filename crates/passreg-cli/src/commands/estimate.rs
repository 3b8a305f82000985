//! `passreg estimate`: reads a sensor and a measurement file, runs one estimator through the
//! [`passreg::Estimator`] trait and reports the biases (interface.md, "JSON of estimate").

use std::fmt::Write as _;
use std::time::Instant;

use passreg::angle::deg_to_rad;
use passreg::mlr::MlrConfig;
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::{Estimate, Estimator, Measurements, Method, Sensor};
use serde::Serialize;

use crate::cli::{EstimateArgs, Format};
use crate::output::emit;

/// One sensor's line of the report.
#[derive(Debug, Serialize)]
struct SensorReport {
    id: String,
    bias_deg: f64,
    std_deg: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    true_bias_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error_deg: Option<f64>,
}

/// Wall times of the command's phases, seconds.
#[derive(Debug, Serialize)]
struct Timings {
    read_s: f64,
    solve_s: f64,
}

/// The JSON report of interface.md.
#[derive(Debug, Serialize)]
struct Report {
    method: Method,
    converged: bool,
    iterations: usize,
    scans_used: usize,
    measurements_used: usize,
    sensors: Vec<SensorReport>,
    covariance_deg2: Vec<Vec<f64>>,
    timings: Timings,
    #[serde(skip_serializing_if = "Option::is_none")]
    substituted_scans: Option<serde_json::Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    skipped_scans: Option<serde_json::Value>,
}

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
    };
    Ok(build_estimator(args.method, &settings)?)
}

/// Units as a JSON list: scan numbers, or `{"target", "scan"}` objects when the
/// measurements name their targets.
fn unit_list(m: &Measurements, units: &[usize]) -> serde_json::Value {
    let keys = m.unit_keys();
    units
        .iter()
        .map(|&u| {
            let key = keys[u];
            if m.has_named_targets() {
                serde_json::json!({"target": m.target_label(key), "scan": key.scan})
            } else {
                serde_json::json!(key.scan)
            }
        })
        .collect()
}

fn build_report(
    est: &Estimate,
    sensors: &[Sensor],
    m: &Measurements,
    read_s: f64,
    solve_s: f64,
) -> Report {
    let std = est.std_rad();
    let with_lists = matches!(est.method, Method::Mlr | Method::Mmlr);
    Report {
        method: est.method,
        converged: est.converged,
        iterations: est.iterations,
        scans_used: est.units_used,
        measurements_used: est.measurements_used,
        sensors: sensors
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let bias_deg = est.bias_rad[i].to_degrees();
                SensorReport {
                    id: s.id.clone(),
                    bias_deg,
                    std_deg: std[i].to_degrees(),
                    true_bias_deg: s.bias_rad.map(f64::to_degrees),
                    error_deg: s.bias_rad.map(|b| bias_deg - b.to_degrees()),
                }
            })
            .collect(),
        covariance_deg2: (0..sensors.len())
            .map(|i| {
                (0..sensors.len())
                    .map(|j| est.covariance_rad2[(i, j)].to_degrees().to_degrees())
                    .collect()
            })
            .collect(),
        timings: Timings { read_s, solve_s },
        substituted_scans: with_lists.then(|| unit_list(m, &est.substituted_units)),
        skipped_scans: with_lists.then(|| unit_list(m, &est.skipped_units)),
    }
}

fn text(r: &Report) -> String {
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
    if !result.converged {
        eprintln!(
            "passreg: warning: {} did not converge after {} iterations; the estimate is printed as it stands",
            result.method.label(),
            result.iterations
        );
    }
    let report = build_report(&result, &sensors, &measurements, read_s, solve_s);
    let body = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&report)? + "\n",
        Format::Text => text(&report),
    };
    emit(&body, args.report.output.as_deref())
}

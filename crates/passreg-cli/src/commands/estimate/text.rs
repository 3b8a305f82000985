//! The text report of `estimate`: the biases, then the diagnostics, with long lists cut
//! to their first few entries (the JSON report has them all).

use std::fmt::Write as _;

use passreg::diagnostics::Diagnostics;
use passreg::report::EstimateReport;

/// Entries of a list shown in text before it is summarised.
pub const LIST_HEAD: usize = 10;

/// `items` joined by spaces, the first [`LIST_HEAD`] of them and a count beyond.
fn summarised(items: &[String]) -> String {
    if items.is_empty() {
        return "none".into();
    }
    let mut s = items[..items.len().min(LIST_HEAD)].join(" ");
    if items.len() > LIST_HEAD {
        let _ = write!(
            s,
            " … ({} in all; full list with --format json)",
            items.len()
        );
    }
    s
}

fn number(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{x:.decimals$}"))
}

fn unit_label(target: Option<&str>, at: &passreg::UnitAt) -> String {
    match target {
        Some(t) => format!("{t}:{at}"),
        None => at.to_string(),
    }
}

/// The text report.
pub fn render(r: &EstimateReport) -> String {
    let mut out = String::new();
    write_head(&mut out, r);
    write_sensors(&mut out, r);
    write_beacons(&mut out, r);
    write_scan_lists(&mut out, r);
    write_fit(&mut out, &r.diagnostics);
    write_findings(&mut out, &r.diagnostics);
    let _ = writeln!(
        out,
        "timings: read {:.6} s, solve {:.6} s",
        r.timings.read_s, r.timings.solve_s
    );
    out
}

/// The beacons (math.md §18): per beacon its bearings and their χ², and per sensor the
/// mean residual at the estimate and the bias std that its bearings alone give.
fn write_beacons(out: &mut String, r: &EstimateReport) {
    for b in &r.beacons {
        let p = b
            .chi2_p_value
            .map_or(String::new(), |p| format!(", p-value {p:.3}"));
        let _ = writeln!(
            out,
            "beacon {}: {} bearings, χ² {:.2} for {:.1} degrees of freedom{p}",
            b.id, b.rows, b.chi2, b.dof
        );
        for s in &b.sensors {
            let _ = writeln!(
                out,
                "  {:<10} {:>5} bearings, mean residual {:>9.4}°, bias std from them {:.4}°",
                s.sensor, s.rows, s.mean_residual_deg, s.bias_std_deg
            );
        }
    }
}

/// The first two lines: method, convergence, settings; units and measurements used.
fn write_head(out: &mut String, r: &EstimateReport) {
    let d = &r.diagnostics;
    let mut head = format!(
        "method {} ({}), {}, {} iterations",
        r.method.name(),
        r.method.label(),
        if r.converged {
            "converged".to_string()
        } else {
            format!("NOT converged ({})", d.termination)
        },
        r.iterations
    );
    if let Some(s) = &r.settings
        && let Some(e) = s.epsilon_deg
    {
        let _ = write!(head, ", epsilon {e} deg");
    }
    if let Some(m) = r.settings.as_ref().and_then(|s| s.motion.as_ref()) {
        let _ = write!(head, ", motion {}", m.model.name());
        if let Some(q) = m.process_noise {
            let _ = write!(head, " (process noise {q})");
        }
        if let Some(k) = m.known_targets {
            let _ = write!(head, ", {k} known track(s)");
        }
    }
    let _ = writeln!(out, "{head}");
    let _ = writeln!(
        out,
        "{} units, {} measurements used",
        r.units_used, r.measurements_used
    );
}

/// The table of sensors: bias, std, and the optional columns.
fn write_sensors(out: &mut String, r: &EstimateReport) {
    let truth = r.sensors.iter().any(|s| s.true_bias_deg.is_some());
    let sigma = r.sensors.iter().any(|s| s.sigma_deg_estimated.is_some());
    let offsets = r.sensors.iter().any(|s| s.time_offset_s.is_some());
    let declination = r.sensors.iter().any(|s| s.declination_deg.is_some());
    let ranges = r.sensors.iter().any(|s| s.declination_min_deg.is_some());
    let _ = write!(out, "{:<12} {:>12} {:>10}", "sensor", "bias_deg", "std_deg");
    if declination {
        let _ = write!(out, " {:>15}", "declination_deg");
    }
    if ranges {
        let _ = write!(out, " {:>19}", "declination_min/max");
    }
    if offsets {
        let _ = write!(out, " {:>14} {:>17}", "time_offset_s", "time_offset_std_s");
    }
    if truth {
        let _ = write!(out, " {:>14} {:>10}", "true_bias_deg", "error_deg");
    }
    if sigma {
        let _ = write!(out, " {:>20}", "sigma_deg_estimated");
    }
    out.push('\n');
    for s in &r.sensors {
        let _ = write!(
            out,
            "{:<12} {:>12} {:>10}",
            s.id,
            number(s.bias_deg, 4),
            number(s.std_deg, 4)
        );
        if declination {
            let _ = write!(out, " {:>15}", number(s.declination_deg, 4));
        }
        if ranges {
            let range = match (s.declination_min_deg, s.declination_max_deg) {
                (Some(a), Some(b)) => format!("{a:.4}/{b:.4}"),
                _ => "-".into(),
            };
            let _ = write!(out, " {range:>19}");
        }
        if offsets {
            let _ = write!(
                out,
                " {:>14} {:>17}",
                number(s.time_offset_s, 6),
                number(s.time_offset_std_s, 6)
            );
        }
        if truth {
            let _ = write!(
                out,
                " {:>14} {:>10}",
                number(s.true_bias_deg, 4),
                number(s.error_deg.flatten(), 4)
            );
        }
        if sigma {
            let _ = write!(out, " {:>20}", number(s.sigma_deg_estimated.flatten(), 4));
        }
        out.push('\n');
    }
}

/// The sensors without data, the substituted and the skipped units.
fn write_scan_lists(out: &mut String, r: &EstimateReport) {
    if !r.sensors_without_data.is_empty() {
        let _ = writeln!(
            out,
            "not estimated (no usable data): {}",
            r.sensors_without_data.join(", ")
        );
    }
    for (name, list) in [
        ("substituted units", &r.substituted_scans),
        ("skipped units", &r.skipped_scans),
    ] {
        if let Some(serde_json::Value::Array(v)) = list {
            let items: Vec<String> = v
                .iter()
                .map(|x| match x {
                    serde_json::Value::Object(o) => {
                        format!(
                            "{}:{}",
                            o["target"].as_str().unwrap_or(""),
                            o.get("time").unwrap_or(&o["scan"])
                        )
                    }
                    other => other.to_string(),
                })
                .collect();
            let _ = writeln!(out, "{name} ({}): {}", items.len(), summarised(&items));
        }
    }
}

/// The fit (cost, dof, p-value, condition number) and the residuals per sensor.
fn write_fit(out: &mut String, d: &Diagnostics) {
    let _ = writeln!(
        out,
        "fit: cost {:.2} for {} degrees of freedom, chi2 p-value {}; condition number {}",
        d.cost,
        d.dof,
        d.chi2_p_value.map_or_else(
            || "-".into(),
            |p| if p >= 1e-3 {
                format!("{p:.3}")
            } else {
                format!("{p:.1e}")
            }
        ),
        d.condition_number
            .map_or_else(|| "-".into(), |c| format!("{c:.3}")),
    );
    // With the noise estimate: each sensor's degrees of freedom and the normalised rms a
    // correct sigma_deg gives, √(dof / measurements), so that normalized_rms reads against
    // it as sigma_deg_estimated reads against sigma_deg.
    let noise = d.per_sensor.iter().any(|s| s.residual_dof.is_some());
    let _ = write!(
        out,
        "{:<12} {:>12} {:>14} {:>14}",
        "residuals", "measurements", "rms_deg", "normalized_rms"
    );
    if noise {
        let _ = write!(out, " {:>13} {:>12}", "expected_nrms", "residual_dof");
    }
    out.push('\n');
    for s in &d.per_sensor {
        let _ = write!(
            out,
            "{:<12} {:>12} {:>14} {:>14}",
            s.id,
            s.measurements_used,
            number(s.residual_rms_deg, 4),
            number(s.normalized_rms, 3)
        );
        if noise {
            let expected = s
                .residual_dof
                .filter(|_| s.measurements_used > 0)
                .map(|f| (f.max(0.0) / s.measurements_used as f64).sqrt());
            let _ = write!(
                out,
                " {:>13} {:>12}",
                number(expected, 3),
                number(s.residual_dof, 2)
            );
        }
        out.push('\n');
    }
    if noise {
        out.push_str(NOISE_LEGEND);
    }
}

/// The legend of the residuals table with the noise estimate.
const NOISE_LEGEND: &str = "legend: normalized_rms = rms_deg / sigma_deg of the sensor file; the \
fit absorbs part of the noise, so with a correct sigma_deg it is about expected_nrms = \
√(residual_dof / measurements), not 1; sigma_deg_estimated = rms_deg · √(measurements / \
residual_dof), degrees: sigma_deg_estimated / sigma_deg = normalized_rms / expected_nrms\n";

/// `n` and the noun, plural unless `n` is 1 (`1 measurement`, `0 units`).
fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Outliers, what was dropped, units next to a sensor, warnings.
fn write_findings(out: &mut String, d: &Diagnostics) {
    let outliers: Vec<String> = d
        .outliers
        .iter()
        .map(|o| {
            format!(
                "{}/{} {:+.2}σ",
                unit_label(o.target.as_deref(), &o.at),
                o.sensor,
                o.normalized_residual
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "suspected outliers (|r/σ| > {:.2}, {}): {}",
        d.outlier_threshold,
        outliers.len(),
        summarised(&outliers)
    );
    // A robust estimate may leave out single bearings of units it used: no unit, but
    // measurements dropped.
    if d.dropped.units == 0 && d.dropped.measurements == 0 {
        let _ = writeln!(out, "dropped: none");
    } else {
        let parts: Vec<String> = d
            .dropped
            .details
            .iter()
            .map(|g| {
                let m = counted(g.measurements, "measurement");
                if g.units == 0 {
                    format!("{} ({m})", g.reason)
                } else {
                    format!("{} {} ({m})", g.units, g.reason)
                }
            })
            .collect();
        let _ = writeln!(
            out,
            "dropped: {}, {}: {}",
            counted(d.dropped.units, "unit"),
            counted(d.dropped.measurements, "measurement"),
            parts.join("; ")
        );
    }
    if !d.near_sensor.is_empty() {
        let near: Vec<String> = d
            .near_sensor
            .iter()
            .map(|n| format!("{}@{}", unit_label(n.target.as_deref(), &n.at), n.sensor))
            .collect();
        let _ = writeln!(
            out,
            "units next to a sensor ({}): {}",
            near.len(),
            summarised(&near)
        );
    }
    if d.warnings.is_empty() {
        let _ = writeln!(out, "warnings: none");
    } else {
        let _ = writeln!(out, "warnings ({}):", d.warnings.len());
        for w in &d.warnings {
            let _ = writeln!(out, "  - {w}");
        }
    }
}

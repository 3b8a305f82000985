//! `passreg plot`: figures of the user's own data (PNG and SVG, the style of `reproduce`):
//!
//! - `scene`: the sensors, each unit's position fitted to its raw bearings (before
//!   registration, β = 0) and to its registered bearings (after, β̂), the registered
//!   positions joined per target;
//! - `residuals`: per sensor, the residual of every measurement used over the scans, with
//!   the ±3σ band of the sensor file and the suspected outliers marked;
//! - `residual_histogram`: the normalised residuals against the normal law they follow at
//!   the fit, `N(0, dof / measurements used)`.
//!
//! The biases come from `--estimate EST.json` (a report of `passreg estimate --format
//! json`) or, without it, from an estimate made first.

use std::path::Path;

use anyhow::Context;
use nalgebra::{DMatrix, DVector};
use passreg::diagnostics::{Analysis, DiagnosticsOptions, analyse, chi_square_p_value};
use passreg::fit::refit_positions;
use passreg::report::ReportedBiases;
use passreg::request::{EstimateRequest, Notice, NoticeKind, OptionId, spelled};
use passreg::{Estimate, Measurements, Method, MethodDetails, Sensor, Termination};

use super::estimate::read_inputs_with;
use crate::cli::{Format, PlotArgs};
use crate::output::{Ui, UsageError, emit, input_name, read_input};
use crate::plots::histogram::{HistogramFigure, bin, plot_histogram};
use crate::plots::panels::{Panel, PanelFigure, Reference, plot_panels};
use crate::plots::scene::{SceneFigure, SensorMark, plot_scene};
use crate::plots::{FigureFiles, Marker, Series, Xy, palette};
use crate::request::{SPELLING, convention_options, given, refused};

/// The estimate of a JSON report ([`ReportedBiases`]): its biases (and covariance, when
/// given) for `sensors`, the positions re-fitted at those biases.
fn load_estimate(
    path: &Path,
    sensors: &[Sensor],
    measurements: &Measurements,
) -> anyhow::Result<Estimate> {
    let name = input_name(path);
    let bad = |what: String| UsageError(format!("{name}: {what}"));
    let report: ReportedBiases = serde_json::from_slice(&read_input(path)?).map_err(|e| {
        bad(format!(
            "not a JSON estimate report (expected passreg estimate --format json): {e}"
        ))
    })?;
    let n = sensors.len();
    let mut bias = DVector::from_element(n, f64::NAN);
    let mut index = Vec::with_capacity(report.sensors.len());
    for e in &report.sensors {
        let i = sensors
            .iter()
            .position(|s| s.id == e.id)
            .ok_or_else(|| bad(format!("sensor \"{}\" is not in the sensor file", e.id)))?;
        if let Some(d) = e.bias_deg {
            bias[i] = d.to_radians();
        }
        index.push(i);
    }
    if let Some(s) = sensors.iter().enumerate().find(|(i, _)| !index.contains(i)) {
        return Err(bad(format!(
            "has no entry for sensor \"{}\" of the sensor file",
            s.1.id
        ))
        .into());
    }
    let mut covariance = DMatrix::from_element(n, n, f64::NAN);
    for (a, row) in report.covariance_deg2.iter().flatten().enumerate() {
        for (b, x) in row.iter().enumerate() {
            if let (Some(&i), Some(&j), Some(x)) = (index.get(a), index.get(b), x) {
                covariance[(i, j)] = x.to_radians().to_radians();
            }
        }
    }
    let method = report.method.unwrap_or(Method::Ml);
    let beta: Vec<f64> = bias.iter().copied().collect();
    let positions: Vec<_> = refit_positions(sensors, measurements, &beta, None, None)
        .into_iter()
        .map(|f| f.map(|f| f.position))
        .collect();
    let used = (0..measurements.n_units())
        .filter(|&u| {
            let unit = measurements.unit(u);
            positions[u].is_some()
                && unit.len() >= 3
                && unit.sensors.iter().all(|&i| beta[i as usize].is_finite())
        })
        .collect::<Vec<_>>();
    Ok(Estimate {
        method,
        bias_rad: bias,
        covariance_rad2: covariance,
        termination: if report.converged == Some(false) {
            Termination::MaxIterations
        } else {
            Termination::Converged
        },
        iterations: report.iterations.unwrap_or(0),
        units_used: used.len(),
        measurements_used: used.iter().map(|&u| measurements.unit(u).len()).sum(),
        positions,
        history_rad: vec![],
        cost: None,
        details: if !method.capabilities().primary_pair {
            MethodDetails::Ml(Default::default())
        } else {
            MethodDetails::Mlr(Default::default())
        },
        warnings: Vec::new(),
    })
}

/// Positions of every unit per target in unit order, a `NaN` point between targets (a
/// break in a line).
fn per_target(measurements: &Measurements, at: impl Fn(usize) -> Option<Xy>) -> Vec<Xy> {
    let keys = measurements.unit_keys();
    let mut out = Vec::new();
    for u in 0..measurements.n_units() {
        if u > 0 && keys[u].target != keys[u - 1].target {
            out.push((f64::NAN, f64::NAN));
        }
        if let Some(p) = at(u) {
            out.push(p);
        }
    }
    out
}

fn scene(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
    stem: &Path,
) -> anyhow::Result<FigureFiles> {
    let raw = refit_positions(sensors, measurements, &vec![0.0; sensors.len()], None, None);
    let xy = |p: passreg::Point| (p.x, p.y);
    let before: Vec<Xy> = raw.iter().flatten().map(|f| xy(f.position)).collect();
    let after_at = |u: usize| analysis.units[u].fit.map(|f| xy(f.position));
    let after: Vec<Xy> = (0..measurements.n_units()).filter_map(after_at).collect();
    let fig = SceneFigure {
        title: format!(
            "Sensors and positions before and after registration ({})",
            estimate.method.label()
        ),
        sensors: sensors
            .iter()
            .map(|s| SensorMark {
                label: s.id.clone(),
                position: xy(s.position),
            })
            .collect(),
        baselines: vec![],
        series: vec![
            Series::markers(
                "before registration (raw bearings)",
                before,
                palette::ORANGE,
                Marker::Cross,
            ),
            Series::line(
                "registered track",
                per_target(measurements, after_at),
                palette::SKY,
                false,
            ),
            Series::markers(
                "after registration (bearings minus the estimated biases)",
                after,
                palette::BLUE,
                Marker::Dot,
            ),
        ],
        annotations: vec![],
        length_unit: None,
    };
    plot_scene(&fig, stem)
}

fn residuals(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
    stem: &Path,
) -> anyhow::Result<FigureFiles> {
    let threshold = analysis.diagnostics.outlier_threshold;
    let offsets = measurements.offsets();
    let timed = measurements.time_axis().is_some();
    let mut points: Vec<(Vec<Xy>, Vec<Xy>)> = vec![(Vec::new(), Vec::new()); sensors.len()];
    for (u, d) in analysis.units.iter().enumerate() {
        if !d.used {
            continue;
        }
        let unit = measurements.unit(u);
        for (k, &i) in unit.sensors.iter().enumerate() {
            let r = analysis.residual_rad[offsets[u] + k];
            if !r.is_finite() {
                continue;
            }
            // Timestamped data: seconds since the file's earliest time.
            let x = if timed {
                measurements.unit_time_s(u, 1.0)
            } else {
                unit.key.scan as f64
            };
            let p = (x, r.to_degrees());
            let s = &sensors[i as usize];
            let left_out = analysis.weight[offsets[u] + k] == 0.0;
            if left_out || (r / s.sigma_rad).abs() > threshold {
                points[i as usize].1.push(p);
            } else {
                points[i as usize].0.push(p);
            }
        }
    }
    let panels = sensors
        .iter()
        .zip(points)
        .enumerate()
        .filter(|(i, _)| estimate.bias_rad[*i].is_finite())
        .map(|(_, (s, (inliers, outliers)))| {
            let band = 3.0 * s.sigma_rad.to_degrees();
            Panel {
                title: format!(
                    "sensor {} (σ = {}°)",
                    s.id,
                    passreg::io::degrees_exact(s.sigma_rad)
                ),
                series: vec![
                    Series::markers("residual", inliers, palette::BLUE, Marker::Dot),
                    Series::markers(
                        format!("suspected outlier (|r/σ| > {threshold:.1})"),
                        outliers,
                        palette::RED,
                        Marker::Cross,
                    ),
                ],
                references: vec![
                    Reference {
                        label: "±3σ".into(),
                        y: band,
                        color: palette::GREY,
                    },
                    Reference {
                        label: "±3σ".into(),
                        y: -band,
                        color: palette::GREY,
                    },
                ],
                y_range: None,
                log_y: false,
            }
        })
        .collect();
    let fig = PanelFigure {
        title: "Residuals after registration".into(),
        x_label: if measurements.time_axis().is_some() {
            "time since the first row (s)".into()
        } else {
            "scan".into()
        },
        y_label: "residual (deg)".into(),
        panels,
    };
    plot_panels(&fig, stem)
}

fn histogram(
    sensors: &[Sensor],
    measurements: &Measurements,
    analysis: &Analysis,
    stem: &Path,
) -> anyhow::Result<FigureFiles> {
    let leverage = analysis.leverage.as_deref().unwrap_or(&[]);
    let offsets = measurements.offsets();
    let mut z = Vec::new();
    for (u, d) in analysis.units.iter().enumerate() {
        if d.used {
            let unit = measurements.unit(u);
            for (k, &i) in unit.sensors.iter().enumerate() {
                if analysis.weight[offsets[u] + k] > 0.0 {
                    z.push(analysis.residual_rad[offsets[u] + k] / sensors[i as usize].sigma_rad);
                }
            }
        }
    }
    let half = (analysis.diagnostics.outlier_threshold + 1.0)
        .ceil()
        .max(5.0);
    let width = 0.25;
    let (bins, outside) = bin(&z, -half, half, width);
    // The expected counts: a used measurement's r/σ is N(0, 1 − h) with h its leverage, so
    // the histogram follows the mixture of those normals (the spreads grouped in 200
    // classes, which keeps the curve's cost independent of the data size).
    let mut classes = vec![0.0f64; 201];
    for &h in leverage {
        if h.is_finite() {
            let s = (1.0 - h).max(0.0).sqrt();
            classes[(s * 200.0).round() as usize] += 1.0;
        }
    }
    // Φ(x) = 1 − ½ P(χ²₁ > x²) = 1 − ½ Q(½, x²/2) for x ≥ 0.
    let phi = |x: f64| {
        let tail = 0.5 * chi_square_p_value(x * x, 1.0).unwrap_or(f64::NAN);
        if x >= 0.0 { 1.0 - tail } else { tail }
    };
    let curve: Vec<Xy> = bins
        .iter()
        .map(|&(x0, x1, _)| {
            let expected: f64 = classes
                .iter()
                .enumerate()
                .filter(|(c, w)| **w > 0.0 && *c > 0)
                .map(|(c, w)| {
                    let s = c as f64 / 200.0;
                    w * (phi(x1 / s) - phi(x0 / s))
                })
                .sum();
            (0.5 * (x0 + x1), expected)
        })
        .collect();
    let fig = HistogramFigure {
        title: "Normalised residuals r/σ".into(),
        x_label: "normalised residual r/σ".into(),
        y_label: "measurements".into(),
        bins,
        bar_label: format!("{} measurements used", z.len()),
        bar_color: palette::SKY,
        curves: vec![Series::line_markers(
            "expected count per bin (each r/σ normal with variance 1 − leverage)",
            curve,
            palette::BLACK,
            Marker::Dot,
        )],
        note: (outside > 0).then(|| format!("{outside} beyond ±{half}")),
    };
    plot_histogram(&fig, stem)
}

/// Runs the command; returns the exit status.
pub fn run(args: PlotArgs, ui: &Ui, matches: &clap::ArgMatches) -> anyhow::Result<i32> {
    crate::output::at_most_one_dash(
        "input",
        [
            ("--sensors", Some(args.sensors.as_path())),
            ("--measurements", Some(args.measurements.as_path())),
        ],
    )?;
    let request = EstimateRequest {
        estimate_sigma: true,
        conventions: convention_options(&args.conventions),
        ..EstimateRequest::new(args.method.into())
    };
    let plan = request.plan().map_err(refused)?;
    let (sensors, measurements, read) =
        read_inputs_with(&args.sensors, &args.measurements, &plan.read_options, ui)?;
    if args.estimate.is_some() && given(matches, "method") {
        let notice = Notice::new(OptionId::Method, NoticeKind::NotWith(OptionId::Estimate));
        ui.warn(&notice.message(SPELLING));
    }
    let (estimate, analysis) = match &args.estimate {
        Some(p) => {
            let est = load_estimate(p, &sensors, &measurements)?;
            let options = DiagnosticsOptions {
                estimate_sigma: true,
                ..Default::default()
            };
            let mut a = analyse(&sensors, &measurements, &est, &options);
            a.diagnostics.warnings = a
                .diagnostics
                .warnings
                .iter()
                .map(|w| spelled(w, SPELLING))
                .collect();
            (est, a)
        }
        None => {
            let out = plan
                .resolve(&sensors, &measurements, None)
                .map_err(refused)?
                .noting(read)
                .run(&sensors, &measurements, 0.0)?;
            let warnings = out.warnings(SPELLING);
            let mut analysis = out.analysis;
            analysis.diagnostics.warnings = warnings;
            (out.covered.estimate, analysis)
        }
    };
    let dir = &args.output_dir;
    std::fs::create_dir_all(dir)
        .map_err(|e| UsageError(format!("{}: cannot create directory: {e}", dir.display())))?;
    let files = [
        scene(
            &sensors,
            &measurements,
            &estimate,
            &analysis,
            &dir.join("scene"),
        )
        .context("drawing the scene")?,
        residuals(
            &sensors,
            &measurements,
            &estimate,
            &analysis,
            &dir.join("residuals"),
        )
        .context("drawing the residuals")?,
        histogram(
            &sensors,
            &measurements,
            &analysis,
            &dir.join("residual_histogram"),
        )
        .context("drawing the histogram")?,
    ];
    let warnings = &analysis.diagnostics.warnings;
    for w in warnings {
        ui.warn(w.message());
    }
    let written: Vec<String> = files
        .iter()
        .flat_map(|f| [f.png.display().to_string(), f.svg.display().to_string()])
        .collect();
    let out = match args.report.format {
        Format::Text => written.iter().map(|f| format!("wrote {f}\n")).collect(),
        Format::Json => {
            let v = serde_json::json!({
                "output_dir": dir.display().to_string(),
                "files": written,
                "warnings": passreg::warning::messages(warnings),
                "warning_codes": passreg::warning::codes(warnings),
            });
            serde_json::to_string_pretty(&v)? + "\n"
        }
    };
    emit(&out, args.report.output.as_deref())?;
    Ok(0)
}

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
use passreg::report::tables::{TrackRow, track_rows};
use passreg::request::{EstimateRequest, EstimatorOptions, Notice, NoticeKind, OptionId};
use passreg::{Estimate, Measurements, Method, MethodDetails, Sensor, Termination};

use super::estimate::read_inputs_with;
use crate::cli::{Format, PlotArgs};
use crate::output::{Ui, UsageError, emit, input_name, read_input};
use crate::plots::histogram::{HistogramFigure, bin, plot_histogram};
use crate::plots::panels::{Panel, PanelFigure, Reference, plot_panels};
use crate::plots::scene::{SceneFigure, SensorMark, plot_scene};
use crate::plots::{FigureFiles, Marker, Rgb, Series, Xy, palette};
use crate::request::motion_options;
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

/// The colour of target `k` in the scene (the palette's colours that are not the
/// scene's own: orange for the raw positions, grey and black for marks).
fn target_color(k: usize) -> Rgb {
    const COLORS: [Rgb; 5] = [
        palette::BLUE,
        palette::GREEN,
        palette::PURPLE,
        palette::RED,
        palette::SKY,
    ];
    COLORS[k % COLORS.len()]
}

/// A target's name in a legend (`""` is the single unnamed target).
fn target_name(t: &str) -> String {
    if t.is_empty() {
        String::new()
    } else {
        format!(" {t}")
    }
}

/// The series of a motion estimate's tracks, per target in its colour: the track and the
/// edges of its 1σ band (the position's standard deviation across the direction of motion).
fn track_series(tracks: &[TrackRow], targets: &[String]) -> Vec<Series> {
    let mut out = Vec::new();
    for (k, t) in targets.iter().enumerate() {
        let rows: Vec<&TrackRow> = tracks.iter().filter(|r| &r.target == t).collect();
        if rows.is_empty() {
            continue;
        }
        let line: Vec<Xy> = rows.iter().map(|r| (r.x, r.y)).collect();
        let mut band = Vec::with_capacity(2 * rows.len() + 1);
        for side in [1.0, -1.0] {
            for r in &rows {
                let v = r.vx.hypot(r.vy);
                // The unit normal to the velocity (x's axis when the target stands still).
                let (nx, ny) = if v > 0.0 {
                    (-r.vy / v, r.vx / v)
                } else {
                    (1.0, 0.0)
                };
                let s = (nx * nx * r.std_x * r.std_x + ny * ny * r.std_y * r.std_y).sqrt();
                band.push((r.x + side * s * nx, r.y + side * s * ny));
            }
            band.push((f64::NAN, f64::NAN));
        }
        let name = target_name(t);
        out.push(Series::line(
            format!("track{name} (motion model)"),
            line,
            target_color(k),
            false,
        ));
        out.push(Series::line(
            format!("track{name}: 1σ band"),
            band,
            target_color(k),
            true,
        ));
    }
    out
}

/// The error of a figure with nothing to draw (`why`), with the remedy: timestamped rows
/// form units of one time each, which a tolerance or a motion model (of the estimate made
/// here, so without `--estimate`, `from_report`) ties together.
fn nothing_to_draw(figure: &str, why: &str, from_report: bool) -> anyhow::Error {
    let remedy = if from_report {
        "plot without --estimate, with --motion or --time-tolerance for the estimate it makes"
    } else {
        "give --time-tolerance, or a motion model with --motion"
    };
    UsageError(format!(
        "{figure} would be empty: {why} (timestamped rows form units of one time each: \
         {remedy})"
    ))
    .into()
}

/// What the scene draws besides the sensors and the positions of the units.
struct SceneExtras<'a> {
    /// Whether the biases come from `--estimate`.
    from_report: bool,
    /// A motion estimate's smoothed tracks.
    tracks: &'a [TrackRow],
    /// Known tracks' points (the targets of `--known-tracks`).
    known: Vec<(String, Xy)>,
    /// The beacons' places (`--beacons`).
    beacons: Vec<Xy>,
}

fn scene(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
    extras: &SceneExtras<'_>,
    stem: &Path,
) -> anyhow::Result<FigureFiles> {
    let raw = refit_positions(sensors, measurements, &vec![0.0; sensors.len()], None, None);
    let xy = |p: passreg::Point| (p.x, p.y);
    let before: Vec<Xy> = raw.iter().flatten().map(|f| xy(f.position)).collect();
    let after_at = |u: usize| analysis.units[u].fit.map(|f| xy(f.position));
    let keys = measurements.unit_keys();
    let targets = measurements.targets();
    let mut series = vec![Series::markers(
        "before registration (raw bearings)",
        before,
        palette::ORANGE,
        Marker::Cross,
    )];
    // Per target, in its colour: the registered positions joined, then its track.
    for (k, t) in targets.iter().enumerate() {
        let of_target = |u: &usize| measurements.target_label(keys[*u]) == t;
        let after: Vec<Xy> = (0..measurements.n_units())
            .filter(of_target)
            .filter_map(after_at)
            .collect();
        if after.is_empty() {
            continue;
        }
        let name = target_name(t);
        series.push(Series::line(
            format!("registered track{name}"),
            after.clone(),
            target_color(k),
            false,
        ));
        series.push(Series::markers(
            format!("after registration{name} (bearings minus the estimated biases)"),
            after,
            target_color(k),
            Marker::Dot,
        ));
    }
    series.extend(track_series(extras.tracks, targets));
    series.extend(platform_series(sensors, measurements));
    if !extras.known.is_empty() {
        series.push(Series::markers(
            "known track (--known-tracks)",
            extras.known.iter().map(|(_, p)| *p).collect(),
            palette::BLACK,
            Marker::Triangle,
        ));
    }
    if !extras.beacons.is_empty() {
        series.push(Series::markers(
            "beacon (--beacons)",
            extras.beacons.clone(),
            palette::BLACK,
            Marker::SolidTriangle,
        ));
    }
    let drawn: usize = series[1..].iter().map(|s| s.points.len()).sum();
    // A series without a point would only be a legend entry.
    series.retain(|s| !s.points.is_empty());
    if drawn == 0 {
        return Err(nothing_to_draw(
            "the scene",
            "no unit has a registered position",
            extras.from_report,
        ));
    }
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
        series,
        annotations: vec![],
        length_unit: None,
    };
    plot_scene(&fig, stem)
}

/// Each moving sensor's stations (math.md §19) joined in time order: where it measured
/// from (dashed, grey).
fn platform_series(sensors: &[Sensor], measurements: &Measurements) -> Vec<Series> {
    let n = sensors.len();
    let table = measurements.station_table(sensors);
    let mut per: Vec<Vec<(i64, u32)>> = vec![Vec::new(); n];
    for u in measurements.units() {
        for (&i, &st) in u.sensors.iter().zip(u.stations) {
            if st as usize >= n {
                per[i as usize].push((u.key.scan, st));
            }
        }
    }
    per.iter_mut()
        .enumerate()
        .filter(|(_, p)| !p.is_empty())
        .map(|(i, p)| {
            p.sort_unstable();
            p.dedup_by_key(|q| q.1);
            let points = p
                .iter()
                .map(|&(_, st)| {
                    let x = table.get(st as usize).position;
                    (x.x, x.y)
                })
                .collect();
            Series::line(
                format!("{} (moving): where it measured from", sensors[i].id),
                points,
                palette::GREY,
                true,
            )
        })
        .collect()
}

fn residuals(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
    from_report: bool,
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
    if points.iter().all(|(i, o)| i.is_empty() && o.is_empty()) {
        return Err(nothing_to_draw(
            "the residuals",
            "no measurement has a residual",
            from_report,
        ));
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
    if z.is_empty() {
        return Err(UsageError("the histogram would be empty: no measurement used".into()).into());
    }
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
    // Without leverages (a motion model): every r/σ with the fit's mean variance,
    // dof / measurements used.
    let d = &analysis.diagnostics;
    if leverage.is_empty() && !z.is_empty() {
        let s = (d.dof.max(0) as f64 / z.len() as f64).sqrt().min(1.0);
        classes[(s * 200.0).round() as usize] += z.len() as f64;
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
            if leverage.is_empty() {
                "expected count per bin (each r/σ normal with variance dof / measurements)"
            } else {
                "expected count per bin (each r/σ normal with variance 1 − leverage)"
            },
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
            ("--known-tracks", args.known_tracks.as_deref()),
            ("--beacons", args.beacons.as_deref()),
            ("--platforms", args.platforms.as_deref()),
            ("--estimate", args.estimate.as_deref()),
        ],
    )?;
    let motion = motion_options(&args.motion);
    let moving = motion.motion.is_some() || args.known_tracks.is_some();
    let request = EstimateRequest {
        options: EstimatorOptions {
            primary: args.primary.clone(),
            robust: args.robust,
            motion,
            bias_prior_std_deg: args.bias_prior_std_deg,
            ..Default::default()
        },
        time_tolerance: args.time_tolerance,
        known_tracks: args.known_tracks.is_some(),
        beacons: args.beacons.is_some(),
        platforms: args.platforms.is_some(),
        tracks: moving,
        // The histogram's expected counts need the leverages, which a motion model has not.
        estimate_sigma: !moving,
        conventions: convention_options(&args.conventions),
        ..EstimateRequest::new(args.method.into())
    };
    let plan = request.plan().map_err(refused)?;
    let (sensors, measurements, read) = read_inputs_with(
        &args.sensors,
        &args.measurements,
        args.platforms.as_deref(),
        &plan.read_options,
        ui,
    )?;
    let known = super::estimate::read_known_tracks(args.known_tracks.as_deref(), &sensors)?;
    let beacons = super::estimate::read_beacons(args.beacons.as_deref(), &sensors)?;
    if args.estimate.is_some() {
        // The options of the estimate made here do not apply to a given one.
        for (id, option) in [
            ("method", OptionId::Method),
            ("primary", OptionId::Primary),
            ("motion", OptionId::Motion),
            ("time_tolerance", OptionId::TimeTolerance),
            ("known_tracks", OptionId::KnownTracks),
            ("beacons", OptionId::Beacons),
            ("robust", OptionId::Robust),
            ("bias_prior_std_deg", OptionId::BiasPriorStdDeg),
        ] {
            if given(matches, id) {
                let notice = Notice::new(option, NoticeKind::NotWith(OptionId::Estimate));
                ui.warn(&notice.message(SPELLING));
            }
        }
    }
    let known_points: Vec<(String, Xy)> = known
        .iter()
        .flat_map(|k| k.points.iter().map(|p| (p.target.clone(), (p.x, p.y))))
        .collect();
    let beacon_places: Vec<Xy> = beacons
        .iter()
        .flatten()
        .map(|b| (b.position.x, b.position.y))
        .collect();
    let mut measurements = measurements;
    let (estimate, analysis) = match &args.estimate {
        Some(p) => {
            let est = load_estimate(p, &sensors, &measurements)?;
            let options = DiagnosticsOptions {
                estimate_sigma: true,
                ..Default::default()
            };
            // The noise is estimated here: the χ² warning names no option.
            let a = analyse(&sensors, &measurements, &est, &options);
            (est, a)
        }
        None => {
            let out = plan
                .resolve(&sensors, &measurements, known)
                .map_err(refused)?
                .noting(read)
                .with_beacons(beacons)?
                .run(&sensors, &measurements, 0.0)?;
            let warnings = out.warnings(SPELLING);
            // With beacons the figures are of the other measurements (the estimate's units).
            if let Some(b) = &out.beacons {
                if b.priors.others.is_empty() {
                    return Err(UsageError(
                        "the figures would be empty: every bearing is of a beacon (the figures \
                         draw the other targets; `passreg estimate --beacons` reports the \
                         beacons' fit)"
                            .into(),
                    )
                    .into());
                }
                measurements = b.priors.others.clone();
            }
            let mut analysis = out.analysis;
            analysis.diagnostics.warnings = warnings;
            (out.covered.estimate, analysis)
        }
    };
    let tracks = track_rows(&sensors, &measurements, &estimate);
    let extras = SceneExtras {
        from_report: args.estimate.is_some(),
        tracks: &tracks,
        known: if args.estimate.is_some() {
            Vec::new()
        } else {
            known_points
        },
        beacons: if args.estimate.is_some() {
            Vec::new()
        } else {
            beacon_places
        },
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
            &extras,
            &dir.join("scene"),
        )
        .context("drawing the scene")?,
        residuals(
            &sensors,
            &measurements,
            &estimate,
            &analysis,
            args.estimate.is_some(),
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

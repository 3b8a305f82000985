//! `passreg map`: the layers of [`passreg::map`] over a grid (math.md §16), each as a heat
//! map (PNG and SVG) and a CSV grid, and `map.json`, the summary
//! ([`passreg::request::map::MapSummary`]) with the files written.
//!
//! CSV columns: `x,y` (and `lat,lon` for geodetic sensors), then the layer's values; an
//! empty cell where the layer has no value (a point on a sensor, biases not determined).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use passreg::map::Grid;
use passreg::request::map::{MapOutcome, MapRequest, MapSummary, map_report};
use passreg::{Sensor, Trajectory};

use crate::cli::{Format, MapArgs};
use crate::output::{Ui, UsageError, at_most_one_dash, emit, input_name, read_input, write_atomic};
use crate::plots::FigureFiles;
use crate::plots::heatmap::{HeatmapFigure, Panel, Scale, plot_heatmap};
use crate::plots::scene::SensorMark;
use crate::request::{SPELLING, refused};

/// Runs the command; returns the exit status.
pub fn run(args: MapArgs, ui: &Ui) -> anyhow::Result<i32> {
    at_most_one_dash(
        "input",
        [
            ("--sensors", Some(args.sensors.as_path())),
            ("--trajectory", args.trajectory.as_deref()),
        ],
    )?;
    let sensors =
        passreg::io::parse_sensors(&read_input(&args.sensors)?, &input_name(&args.sensors))?;
    let truth = match &args.trajectory {
        Some(p) => {
            Some(passreg::io::parse_trajectory_in(&read_input(p)?, &input_name(p), &sensors)?.0)
        }
        None => None,
    };
    let request = MapRequest {
        area: args.area.clone(),
        grid: Some(args.grid),
        sigma_deg: args.sigma_deg,
        bias_prior_std_deg: args.bias_prior_std_deg,
        min_crossing_deg: Some(args.min_crossing_deg),
        primary: args.primary.clone(),
    };
    // A spinner on a terminal: a large grid takes seconds (0.4 s for the placement layer
    // of 200 × 200 points over 100 scans, docs/performance.md; the cost grows as N²).
    let spinner = if ui.progress() {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message(format!(
            "map: {} × {} points{}",
            args.grid,
            args.grid,
            if truth.is_some() {
                ", with the calibration and placement layers"
            } else {
                ""
            }
        ));
        b.enable_steady_tick(std::time::Duration::from_millis(100));
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let out = map_report(&sensors, truth.as_ref(), &request);
    spinner.finish_and_clear();
    let out = out.map_err(refused)?;
    let summary = out.summary(SPELLING);

    let dir = &args.output_dir;
    std::fs::create_dir_all(dir)
        .map_err(|e| UsageError(format!("{}: cannot create directory: {e}", dir.display())))?;
    let mut summary = summary;
    let files = write_layers(&out, &summary, &sensors, truth.as_ref(), dir)?;
    let map_json = dir.join("map.json");
    summary.files = files
        .iter()
        .chain([&map_json])
        .map(|f| f.display().to_string())
        .collect();
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    write_atomic(&map_json, json.as_bytes())?;
    let t = &summary.timings;
    ui.info(&format!(
        "timings: crossing {:.3} s, position {:.3} s{}{}",
        t.crossing_s,
        t.position_s,
        t.calibration_s
            .map_or(String::new(), |s| format!(", calibration {s:.3} s")),
        t.placement_s
            .map_or(String::new(), |s| format!(", placement {s:.3} s"))
    ));
    let body = match args.report.format {
        Format::Json => json,
        Format::Text => text(&summary),
    };
    emit(&body, args.report.output.as_deref())?;
    for w in &summary.warnings {
        ui.warn(w.message());
    }
    Ok(0)
}

/// The text summary.
fn text(s: &MapSummary) -> String {
    let mut out = String::new();
    let a = &s.area;
    let _ = writeln!(
        out,
        "Map of {} sensors over x {} to {}, y {} to {} ({} × {} points)",
        s.sensors.len(),
        num(a.x_min),
        num(a.x_max),
        num(a.y_min),
        num(a.y_max),
        s.grid,
        s.grid
    );
    let [p, q] = &s.settings.primary;
    let g = s.settings.min_crossing_deg;
    let _ = writeln!(
        out,
        "crossing     {p}–{q} cross below {g}° on {:.1} % of the area; no pair reaches {g}° on {:.1} %",
        100.0 * s.crossing.blind_spot_fraction,
        100.0 * s.crossing.no_pair_fraction
    );
    let _ = write!(
        out,
        "position     1σ semi-major axis with the biases known: median {}, smallest {}",
        num(s.position.known_median),
        num(s.position.known_min)
    );
    if let (Some(m), Some(sp)) = (s.position.with_prior_median, s.settings.bias_prior_std_deg) {
        let _ = write!(
            out,
            "; with a prior of {sp}° on each bias: median {}",
            num(m)
        );
    }
    out.push('\n');
    if let Some(c) = &s.calibration {
        let _ = writeln!(
            out,
            "calibration  one more unit adds most at ({}, {}): λ_min of the bias information {} → {} deg⁻²",
            num(c.best.x),
            num(c.best.y),
            num(c.base_min_eigenvalue_per_deg2),
            num(c.base_min_eigenvalue_per_deg2 + c.max_gain_per_deg2)
        );
    }
    if let (Some(b), Some(p)) = (&s.best_placement, &s.placement) {
        let at = match (b.lat, b.lon) {
            (Some(lat), Some(lon)) => format!(" (lat {lat:.5}, lon {lon:.5})"),
            _ => String::new(),
        };
        let without = p
            .without_deg
            .map_or("not determined".to_string(), |w| format!("{w:.4}°"));
        let _ = writeln!(
            out,
            "placement    best point ({}, {}){at}: worst bias √CRLB {:.4}° (without it: {without}; σ {}°)",
            num(b.x),
            num(b.y),
            b.worst_bias_crlb_std_deg,
            s.settings.sigma_deg.map_or("-".into(), num)
        );
    }
    for f in &s.files {
        let _ = writeln!(out, "wrote {f}");
    }
    out
}

/// A figure: four significant digits, a true minus sign.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    let s = if a >= 1000.0 || a == 0.0 {
        format!("{v:.0}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 12) as usize;
        format!("{v:.decimals$}")
    };
    s.replace('-', "−")
}

/// The CSV of a grid's layer columns `names` with `values` (one slice per column).
fn grid_csv(grid: &Grid, sensors: &[Sensor], names: &[&str], values: &[&[f64]]) -> String {
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    let mut out = String::from("x,y");
    if frame.is_some() {
        out.push_str(",lat,lon");
    }
    for n in names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for k in 0..grid.len() {
        let p = grid.point(k);
        let _ = write!(out, "{},{}", p.x, p.y);
        if let Some(f) = &frame {
            let (lat, lon) = f.to_geodetic(&p);
            let _ = write!(out, ",{lat},{lon}");
        }
        for v in values {
            out.push(',');
            if v[k].is_finite() {
                let _ = write!(out, "{}", v[k]);
            }
        }
        out.push('\n');
    }
    out
}

/// The figure's frame: its extent, sensors, trajectory and axes.
fn figure(
    title: &str,
    grid: &Grid,
    sensors: &[Sensor],
    truth: Option<&Trajectory>,
    panels: Vec<Panel>,
) -> HeatmapFigure {
    let a = grid.area;
    let geodetic = sensors.iter().any(|s| s.geodetic.is_some());
    let unit = if geodetic { " (km)" } else { "" };
    HeatmapFigure {
        title: title.into(),
        extent: (a.x_min, a.x_max, a.y_min, a.y_max),
        panels,
        sensors: sensors
            .iter()
            .map(|s| SensorMark {
                label: s.id.clone(),
                position: (s.position.x, s.position.y),
            })
            .collect(),
        trajectory: truth
            .map(|t| {
                t.points
                    .iter()
                    .map(|p| (p.position.x, p.position.y))
                    .collect()
            })
            .unwrap_or_default(),
        axes: if geodetic {
            (
                format!("east of the centre{unit}"),
                format!("north of the centre{unit}"),
            )
        } else {
            ("x, east".into(), "y, north".into())
        },
    }
}

fn panel(title: &str, values: Vec<f64>, n: usize, log: bool, label: &str) -> Panel {
    Panel {
        title: title.into(),
        scale: Scale::spanning(&values, log),
        values,
        n,
        label: label.into(),
        outline: None,
        outline_label: None,
        mark: None,
    }
}

/// Writes every layer's CSV and figure into `dir`; returns the files written.
fn write_layers(
    out: &MapOutcome,
    s: &MapSummary,
    sensors: &[Sensor],
    truth: Option<&Trajectory>,
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let grid = &out.grid;
    let n = grid.n;
    let mut files = Vec::new();
    let mut push = |f: FigureFiles, csv: PathBuf| {
        files.extend([f.png, f.svg, csv]);
    };
    let [p, q] = &s.settings.primary;
    let g = s.settings.min_crossing_deg;

    // Crossing.
    let c = &out.crossing;
    let band: Vec<f64> = (0..grid.len())
        .map(|k| if c.in_blind_spot(k) { 1.0 } else { 0.0 })
        .collect();
    let csv = dir.join("crossing.csv");
    write_atomic(
        &csv,
        grid_csv(
            grid,
            sensors,
            &["widest_crossing_deg", "primary_crossing_deg", "blind_spot"],
            &[&c.widest_deg, &c.primary_deg, &band],
        )
        .as_bytes(),
    )?;
    let mut pan = panel(
        "widest crossing of any pair's bearing lines",
        c.widest_deg.clone(),
        n,
        false,
        "crossing angle (degrees)",
    );
    pan.scale = Scale::Linear {
        min: 0.0,
        max: 90.0,
    };
    pan.outline = Some((0..grid.len()).map(|k| c.in_blind_spot(k)).collect());
    pan.outline_label = Some(format!(
        "outlined: {p}–{q} cross below {g}° (its blind spot)"
    ));
    let fig = figure(
        "Crossing of the bearing lines",
        grid,
        sensors,
        truth,
        vec![pan],
    );
    push(plot_heatmap(&fig, &dir.join("crossing"))?, csv);

    // Position.
    let pos = &out.position;
    let csv = dir.join("position.csv");
    let mut names = vec!["semi_major_known"];
    let mut cols: Vec<&[f64]> = vec![&pos.known];
    if let Some(w) = &pos.with_prior {
        names.push("semi_major_with_prior");
        cols.push(w);
    }
    write_atomic(&csv, grid_csv(grid, sensors, &names, &cols).as_bytes())?;
    let unit = if sensors.iter().any(|s| s.geodetic.is_some()) {
        " (km)"
    } else {
        ""
    };
    let label = format!("1σ semi-major axis{unit}, log scale");
    let mut panels = vec![panel("biases known", pos.known.clone(), n, true, &label)];
    if let (Some(w), Some(sp)) = (&pos.with_prior, s.settings.bias_prior_std_deg) {
        panels.push(panel(
            &format!("each bias uncertain at {sp}°"),
            w.clone(),
            n,
            true,
            &label,
        ));
    } else if let Some(w) = &pos.with_prior {
        panels.push(panel(
            "biases uncertain at their priors",
            w.clone(),
            n,
            true,
            &label,
        ));
    }
    let fig = figure(
        "Position error of a target seen once by every sensor",
        grid,
        sensors,
        truth,
        panels,
    );
    push(plot_heatmap(&fig, &dir.join("position"))?, csv);

    // Calibration and placement.
    let per_deg2 = (std::f64::consts::PI / 180.0).powi(2);
    if let (Some(cal), Some(cs)) = (&out.calibration, &s.calibration) {
        let gain: Vec<f64> = cal.gain_per_rad2.iter().map(|v| v * per_deg2).collect();
        let relative: Vec<f64> = cal
            .gain_per_rad2
            .iter()
            .map(|v| v / cal.base_min_eigenvalue_per_rad2)
            .collect();
        let csv = dir.join("calibration.csv");
        write_atomic(
            &csv,
            grid_csv(
                grid,
                sensors,
                &["gain_per_deg2", "relative_gain"],
                &[&gain, &relative],
            )
            .as_bytes(),
        )?;
        let mut pan = panel(
            "gain of λ_min of the bias information",
            gain,
            n,
            true,
            "added to λ_min (deg⁻²), log scale, three decades",
        );
        // Three decades below the best: the lines where a unit adds (almost) nothing to the
        // weakest combination would otherwise take the whole scale.
        if let Scale::Log { min, max } = pan.scale {
            pan.scale = Scale::Log {
                min: min.max(max * 1e-3),
                max,
            };
        }
        pan.mark = Some(((cs.best.x, cs.best.y), "best".into()));
        let fig = figure(
            "Where one more unit of unknown position helps the biases most",
            grid,
            sensors,
            truth,
            vec![pan],
        );
        push(plot_heatmap(&fig, &dir.join("calibration"))?, csv);
    }
    if let Some(pl) = &out.placement {
        let worst: Vec<f64> = pl.worst_std_rad.iter().map(|v| v.to_degrees()).collect();
        let csv = dir.join("placement.csv");
        write_atomic(
            &csv,
            grid_csv(grid, sensors, &["worst_bias_crlb_std_deg"], &[&worst]).as_bytes(),
        )?;
        let mut pan = panel(
            &format!(
                "worst √CRLB of the biases with a sensor of σ {}° there",
                s.settings.sigma_deg.map_or("-".into(), num)
            ),
            worst,
            n,
            true,
            "worst bias √CRLB (degrees), log scale",
        );
        if let Some(b) = &s.best_placement {
            pan.mark = Some((
                (b.x, b.y),
                format!("best: {:.3}°", b.worst_bias_crlb_std_deg),
            ));
        }
        let fig = figure(
            "Where one more sensor registers the others best",
            grid,
            sensors,
            truth,
            vec![pan],
        );
        push(plot_heatmap(&fig, &dir.join("placement"))?, csv);
    }
    Ok(files)
}

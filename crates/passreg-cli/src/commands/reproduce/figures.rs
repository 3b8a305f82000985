//! The five figures of the reproduction, from the numbers of [`Reproduction`].

use std::path::Path;

use crate::plots::panels::{Panel, PanelFigure, Reference, plot_panels};
use crate::plots::scene::{Baseline, SceneFigure, SensorMark, plot_scene};
use crate::plots::{FigureFiles, Marker, Rgb, Series, Xy, palette};

use passreg::montecarlo::{MethodReport, MonteCarloReport, SensorStats};

use super::experiment::Reproduction;

/// The curves over the number of scans start here: with fewer scans the biases are barely
/// determined (√CRLB of tens of degrees) and would flatten everything else.
pub const MIN_CURVE_SCANS: usize = 10;

/// Colour and marker of a method in every figure.
fn style(method: &str) -> (Rgb, Marker) {
    match method {
        "ml" => (palette::GREEN, Marker::Dot),
        "mlr" => (palette::RED, Marker::Cross),
        "mmlr" => (palette::BLUE, Marker::Circle),
        _ => (palette::PURPLE, Marker::Triangle),
    }
}

fn sensor_marks(rep: &Reproduction) -> Vec<SensorMark> {
    rep.report
        .sensors
        .iter()
        .map(|s| SensorMark {
            label: s.id.clone(),
            position: (s.x, s.y),
        })
        .collect()
}

fn truth(rep: &Reproduction) -> Series {
    Series::line(
        "true trajectory",
        rep.example_run
            .truth_km
            .iter()
            .map(|p| (p[0], p[1]))
            .collect(),
        palette::BLACK,
        false,
    )
}

/// Scan numbers every 10 scans along the true trajectory.
fn scan_annotations(rep: &Reproduction) -> Vec<(Xy, String)> {
    let ex = &rep.example_run;
    ex.scans
        .iter()
        .zip(&ex.truth_km)
        .filter(|(k, _)| **k == 1 || **k % 10 == 0)
        .map(|(k, p)| ((p[0], p[1]), format!("k={k}")))
        .collect()
}

/// The baselines of the primary sensor (index 0) with every other sensor.
fn baselines(rep: &Reproduction) -> Vec<Baseline> {
    let colors = [
        palette::ORANGE,
        palette::SKY,
        palette::PURPLE,
        palette::GREY,
    ];
    (1..rep.report.sensors.len())
        .map(|j| Baseline {
            a: 0,
            b: j,
            color: colors[(j - 1) % colors.len()],
        })
        .take(2)
        .collect()
}

/// Fig. 1: the true trajectory and the triangulated biased bearings of the primary pair.
pub fn fig1(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let ex = &rep.example_run;
    let pair = format!("{}–{}", ex.primary[0], ex.primary[1]);
    let mut usable = Vec::new();
    let mut blind = Vec::new();
    for (k, p) in ex.scans.iter().zip(&ex.unregistered_km) {
        let Some(p) = p else { continue };
        if ex.blind_spot_scans.contains(k) {
            blind.push((p[0], p[1]));
        } else {
            usable.push((p[0], p[1]));
        }
    }
    let fig = SceneFigure {
        title: format!(
            "True trajectory and unregistered {pair} plots (run {}, biases not corrected)",
            ex.run
        ),
        sensors: sensor_marks(rep),
        baselines: baselines(rep),
        series: vec![
            truth(rep),
            Series::markers(format!("{pair} plots"), usable, palette::RED, Marker::Cross),
            Series::markers(
                format!("{pair} plots in the blind spot"),
                blind,
                palette::PURPLE,
                Marker::Circle,
            ),
        ],
        annotations: scan_annotations(rep),
        length_unit: Some("km".into()),
    };
    plot_scene(&fig, &dir.join("fig1_unregistered"))
}

/// Fig. 3: the true trajectory and the registered trajectories of MLR and modified MLR.
pub fn fig3(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let ex = &rep.example_run;
    let mut series = vec![truth(rep)];
    for track in &ex.registered_km {
        let (color, marker) = style(&track.method);
        let label = method_label(rep, &track.method);
        series.push(Series::markers(
            format!("{label} registered"),
            track
                .positions_km
                .iter()
                .flatten()
                .map(|p| (p[0], p[1]))
                .collect(),
            color,
            marker,
        ));
    }
    // Where the modified MLR took its reference point from a substitute pair.
    for track in ex
        .registered_km
        .iter()
        .filter(|t| !t.substituted_scans.is_empty())
    {
        let label = method_label(rep, &track.method);
        let points = ex
            .scans
            .iter()
            .zip(&track.positions_km)
            .filter(|(k, _)| track.substituted_scans.contains(k))
            .filter_map(|(_, p)| p.map(|p| (p[0], p[1])))
            .collect();
        series.push(Series::markers(
            format!("{label}: blind-spot scans (substitute pair)"),
            points,
            palette::SKY,
            Marker::Dot,
        ));
    }
    let fig = SceneFigure {
        title: format!(
            "Registered trajectories of MLR and modified MLR (run {})",
            ex.run
        ),
        sensors: sensor_marks(rep),
        baselines: baselines(rep).into_iter().take(1).collect(),
        series,
        annotations: scan_annotations(rep),
        length_unit: Some("km".into()),
    };
    plot_scene(&fig, &dir.join("fig3_registered"))
}

/// The label of a method by name.
fn method_label(rep: &Reproduction, name: &str) -> String {
    rep.report
        .methods
        .get(name)
        .map_or(name.to_string(), |m| m.label.clone())
}

/// `(number of scans, f(stats of sensor i))` from `MIN_CURVE_SCANS` scans on; missing
/// statistics break the line.
fn scan_curve(m: &MethodReport, i: usize, f: impl Fn(&SensorStats) -> Option<f64>) -> Vec<Xy> {
    m.scan_curve
        .iter()
        .filter(|p| p.scans >= MIN_CURVE_SCANS)
        .map(|p| {
            (
                p.scans as f64,
                p.sensors.get(i).and_then(&f).unwrap_or(f64::NAN),
            )
        })
        .collect()
}

/// √CRLB of sensor `i` over the number of scans, as a dashed black line.
/// One curve per method of `report`: statistic `f` of sensor `i` over the number of scans.
fn scan_series(
    report: &MonteCarloReport,
    i: usize,
    f: impl Fn(&SensorStats) -> Option<f64> + Copy,
) -> Vec<Series> {
    report
        .methods
        .iter()
        .map(|(name, m)| {
            let (color, marker) = style(name);
            Series::line_markers(m.label.clone(), scan_curve(m, i, f), color, marker)
        })
        .collect()
}

fn crlb_curve(r: &MonteCarloReport, i: usize) -> Series {
    Series::line(
        "√CRLB",
        r.crlb_scan_curve
            .iter()
            .filter(|c| c.scans >= MIN_CURVE_SCANS)
            .map(|c| {
                let v = c.std_deg.as_ref().and_then(|v| v.get(i).copied());
                (c.scans as f64, v.unwrap_or(f64::NAN))
            })
            .collect(),
        palette::BLACK,
        true,
    )
}

fn sensor_title(rep: &Reproduction, i: usize) -> String {
    let s = &rep.report.sensors[i];
    format!(
        "sensor {} (β = {}°, σ = {}°)",
        s.id,
        fmt_deg(s.bias_deg),
        fmt_deg(s.sigma_deg)
    )
}

fn fmt_deg(v: f64) -> String {
    format!("{v}").replace('-', "−")
}

/// The methods in report order (`ml`, `mlr`, `mmlr`).
fn methods(rep: &Reproduction) -> impl Iterator<Item = (&String, &MethodReport)> {
    rep.report.methods.iter()
}

fn n_sensors(rep: &Reproduction) -> usize {
    rep.report.sensors.len()
}

/// Fig. 4a: mean bias error over the number of scans.
pub fn fig4a(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..n_sensors(rep))
        .map(|i| Panel {
            title: sensor_title(rep, i),
            series: scan_series(&rep.report, i, |s| s.mean_error_deg),
            references: vec![Reference {
                label: "zero error".into(),
                y: 0.0,
                color: palette::GREY,
            }],
            y_range: None,
            log_y: false,
        })
        .collect();
    let fig = PanelFigure {
        title: format!(
            "Mean bias error over the number of scans used ({} runs)",
            rep.report.runs
        ),
        x_label: "number of scans used".into(),
        y_label: "mean bias error (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig4a_mean_error"))
}

/// Fig. 4b: standard deviation of the bias error over the number of scans, against √CRLB.
pub fn fig4b(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..n_sensors(rep))
        .map(|i| {
            let mut series = scan_series(&rep.report, i, |s| s.std_deg);
            series.push(crlb_curve(&rep.report, i));
            Panel {
                title: sensor_title(rep, i),
                series,
                references: vec![],
                y_range: None,
                log_y: true,
            }
        })
        .collect();
    let fig = PanelFigure {
        title: format!(
            "Standard deviation of the bias error over the number of scans used ({} runs)",
            rep.report.runs
        ),
        x_label: "number of scans used".into(),
        y_label: "std of the bias error (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig4b_std_error"))
}

/// Fig. 5: mean bias estimate over the iterations, with the true bias.
pub fn fig5(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..n_sensors(rep))
        .map(|i| Panel {
            title: sensor_title(rep, i),
            series: methods(rep)
                .map(|(name, m)| {
                    let (color, marker) = style(name);
                    Series::line_markers(
                        m.label.clone(),
                        m.iteration_curve
                            .iter()
                            .map(|p| {
                                let b = p.sensors.get(i).and_then(|s| s.mean_estimate_deg);
                                (p.iteration as f64, b.unwrap_or(f64::NAN))
                            })
                            .collect(),
                        color,
                        marker,
                    )
                })
                .collect(),
            references: vec![Reference {
                label: "true bias".into(),
                y: rep.report.sensors[i].bias_deg,
                color: palette::GREY,
            }],
            y_range: None,
            log_y: false,
        })
        .collect();
    let fig = PanelFigure {
        title: format!(
            "Convergence: mean bias estimate over the iterations ({} runs)",
            rep.report.runs
        ),
        x_label: "iteration".into(),
        y_label: "mean bias estimate (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig5_convergence"))
}

/// Fig. 6: the blind-spot case, RMSE of the bias over the number of scans used against
/// √CRLB (RMSE, not std: plain MLR is biased there).
pub fn fig6(rep: &Reproduction, h: &MonteCarloReport, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..h.sensors.len())
        .map(|i| {
            let mut series = scan_series(h, i, |s| s.rmse_deg);
            series.push(crlb_curve(h, i));
            Panel {
                title: sensor_title(rep, i),
                series,
                references: vec![],
                y_range: None,
                log_y: true,
            }
        })
        .collect();
    let fig = PanelFigure {
        title: format!(
            "Blind-spot case ({}: the target slides along the A–B baseline, {} runs)",
            h.scenario, h.runs
        ),
        x_label: "number of scans used".into(),
        y_label: "RMSE of the bias (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig6_blind_spot_case"))
}

/// Writes all figures into `dir`: the five of the paper, and the blind-spot case when it
/// was run.
pub fn write_all(rep: &Reproduction, dir: &Path) -> anyhow::Result<Vec<FigureFiles>> {
    let mut out = vec![
        fig1(rep, dir)?,
        fig3(rep, dir)?,
        fig4a(rep, dir)?,
        fig4b(rep, dir)?,
        fig5(rep, dir)?,
    ];
    if let Some(h) = &rep.hard_case {
        out.push(fig6(rep, h, dir)?);
    }
    Ok(out)
}

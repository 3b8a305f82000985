//! The five figures of the reproduction, from the numbers of [`Reproduction`].

use std::path::Path;

use crate::plots::panels::{Panel, PanelFigure, Reference, plot_panels};
use crate::plots::scene::{Baseline, SceneFigure, SensorMark, plot_scene};
use crate::plots::{FigureFiles, Marker, Rgb, Series, Xy, palette};

use super::experiment::{MethodSummary, Reproduction};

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
    rep.sensors
        .iter()
        .map(|s| SensorMark {
            label: s.id.clone(),
            position: (s.x_km, s.y_km),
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
    (1..rep.sensors.len())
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
    };
    plot_scene(&fig, &dir.join("fig1_unregistered"))
}

/// Fig. 3: the true trajectory and the registered trajectories of MLR and modified MLR.
pub fn fig3(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let ex = &rep.example_run;
    let mut series = vec![truth(rep)];
    for track in &ex.registered_km {
        let (color, marker) = style(&track.method);
        let label = rep
            .methods
            .iter()
            .find(|m| m.method == track.method)
            .map_or(track.method.clone(), |m| m.label.clone());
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
        let label = rep
            .methods
            .iter()
            .find(|m| m.method == track.method)
            .map_or(track.method.clone(), |m| m.label.clone());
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
    };
    plot_scene(&fig, &dir.join("fig3_registered"))
}

fn curve(xs: &[usize], ys: &[Option<f64>]) -> Vec<Xy> {
    xs.iter()
        .zip(ys)
        .map(|(&x, y)| (x as f64, y.unwrap_or(f64::NAN)))
        .collect()
}

fn sensor_title(rep: &Reproduction, i: usize) -> String {
    let s = &rep.sensors[i];
    format!(
        "sensor {} (β = {}°, σ = {}°)",
        s.id,
        fmt_deg(s.bias_deg),
        fmt_deg(s.sigma_deg)
    )
}

fn fmt_deg(v: f64) -> String {
    let s = format!("{v}");
    s.replace('-', "−")
}

/// Methods in figure order: ML first (the bound's companion), then MLR, modified MLR.
fn methods(rep: &Reproduction) -> impl Iterator<Item = &MethodSummary> {
    rep.methods.iter()
}

/// Fig. 4a: mean bias error over the number of scans.
pub fn fig4a(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..rep.sensors.len())
        .map(|i| Panel {
            title: sensor_title(rep, i),
            series: methods(rep)
                .map(|m| {
                    let (color, marker) = style(&m.method);
                    Series::line_markers(
                        m.label.clone(),
                        curve(&m.by_scans.scans, &m.by_scans.sensors[i].mean_error_deg),
                        color,
                        marker,
                    )
                })
                .collect(),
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
            rep.runs
        ),
        x_label: "number of scans used".into(),
        y_label: "mean bias error (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig4a_mean_error"))
}

/// Fig. 4b: standard deviation of the bias error over the number of scans, against √CRLB.
pub fn fig4b(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..rep.sensors.len())
        .map(|i| {
            let mut series: Vec<Series> = methods(rep)
                .map(|m| {
                    let (color, marker) = style(&m.method);
                    Series::line_markers(
                        m.label.clone(),
                        curve(&m.by_scans.scans, &m.by_scans.sensors[i].std_deg),
                        color,
                        marker,
                    )
                })
                .collect();
            series.push(Series::line(
                "√CRLB",
                curve(&rep.crlb.scans, &rep.crlb.sensors[i].by_scans),
                palette::BLACK,
                true,
            ));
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
            rep.runs
        ),
        x_label: "number of scans used".into(),
        y_label: "std of the bias error (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig4b_std_error"))
}

/// Fig. 5: mean bias estimate over the iterations, with the true bias.
pub fn fig5(rep: &Reproduction, dir: &Path) -> anyhow::Result<FigureFiles> {
    let panels = (0..rep.sensors.len())
        .map(|i| Panel {
            title: sensor_title(rep, i),
            series: methods(rep)
                .map(|m| {
                    let (color, marker) = style(&m.method);
                    Series::line_markers(
                        m.label.clone(),
                        m.convergence
                            .iterations
                            .iter()
                            .zip(&m.convergence.sensors[i].mean_bias_deg)
                            .map(|(&j, &b)| (j as f64, b))
                            .collect(),
                        color,
                        marker,
                    )
                })
                .collect(),
            references: vec![Reference {
                label: "true bias".into(),
                y: rep.sensors[i].bias_deg,
                color: palette::GREY,
            }],
            y_range: None,
            log_y: false,
        })
        .collect();
    let fig = PanelFigure {
        title: format!(
            "Convergence: mean bias estimate over the iterations ({} runs)",
            rep.runs
        ),
        x_label: "iteration".into(),
        y_label: "mean bias estimate (deg)".into(),
        panels,
    };
    plot_panels(&fig, &dir.join("fig5_convergence"))
}

/// Writes all five figures into `dir`.
pub fn write_all(rep: &Reproduction, dir: &Path) -> anyhow::Result<Vec<FigureFiles>> {
    Ok(vec![
        fig1(rep, dir)?,
        fig3(rep, dir)?,
        fig4a(rep, dir)?,
        fig4b(rep, dir)?,
        fig5(rep, dir)?,
    ])
}

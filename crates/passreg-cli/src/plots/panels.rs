//! Rows of panels (one per sensor) of curves against a common x axis, with horizontal
//! reference lines: the paper's Fig. 4 (mean and standard deviation of the bias errors
//! over the number of scans) and the convergence of the bias estimates over the iterations.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Bounds, Draw, FONT, Figure, FigureFiles, LegendEntry, Rgb, Series, draw_series, rgb, text,
    titled_with_legend,
};

/// A horizontal reference line (a true value, zero, …), dashed.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Legend text (entries with the same text in several panels appear once).
    pub label: String,
    /// Height in y-axis units.
    pub y: f64,
    /// Colour.
    pub color: Rgb,
}

/// One panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Caption above the panel (e.g. "sensor A (σ = 0.5°)").
    pub title: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Horizontal reference lines across the whole x range.
    pub references: Vec<Reference>,
    /// Fixed y range; `None` frames the curves and references. Curves are clipped to it.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (non-positive values are left out).
    pub log_y: bool,
}

/// A row of panels sharing the x axis, the axis labels and one legend.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelFigure {
    /// Title above the figure.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The panels, left to right.
    pub panels: Vec<Panel>,
}

/// Width of one panel and height of the image, pixels.
pub const PANEL_SIZE: (u32, u32) = (560, 660);

/// Draws `fig` into `<stem>.png` and `<stem>.svg`.
pub fn plot_panels(fig: &PanelFigure, stem: &Path) -> anyhow::Result<FigureFiles> {
    let n = fig.panels.len().max(1) as u32;
    super::render(fig, stem, (PANEL_SIZE.0 * n, PANEL_SIZE.1))
}

impl PanelFigure {
    /// The legend: every distinct series label, then every distinct reference label.
    fn legend(&self) -> Vec<LegendEntry> {
        let mut out: Vec<LegendEntry> = Vec::new();
        for p in &self.panels {
            for s in &p.series {
                if !out.iter().any(|e| e.label == s.label) {
                    out.push(LegendEntry::from(s));
                }
            }
        }
        for p in &self.panels {
            for r in &p.references {
                if !out.iter().any(|e| e.label == r.label) {
                    out.push(LegendEntry {
                        label: r.label.clone(),
                        color: r.color,
                        draw: Draw::Line { dashed: true },
                    });
                }
            }
        }
        out
    }

    /// The common x range of every panel.
    fn x_range(&self) -> (f64, f64) {
        let b = Bounds::of(
            self.panels
                .iter()
                .flat_map(|p| p.series.iter())
                .flat_map(|s| s.points.iter()),
        );
        match b {
            Some(b) if b.x1 > b.x0 => (b.x0, b.x1),
            Some(b) => (b.x0 - 1.0, b.x0 + 1.0),
            None => (0.0, 1.0),
        }
    }
}

impl Panel {
    /// The y range: fixed, or the curves and references padded by 8 % (on a logarithmic
    /// axis: the positive values, padded by 15 % of the decades spanned).
    fn y_range(&self) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(self.references.iter().map(|r| r.y))
            .filter(|y| y.is_finite() && (!self.log_y || *y > 0.0));
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        if self.log_y {
            if !lo.is_finite() {
                return (0.1, 1.0);
            }
            let (l, h) = (lo.log10(), hi.log10());
            let pad = ((h - l) * 0.08).max(0.05);
            return (10f64.powf(l - pad), 10f64.powf(h + pad));
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.08).max(1e-3_f64.max(hi.abs().max(lo.abs()) * 0.05));
        (lo - pad, hi + pad)
    }
}

/// Tick values of a logarithmic axis from `lo` to `hi`: 1, 2, 5 × 10ⁿ, or every
/// integer multiple of 10ⁿ when that gives fewer than three ticks.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        let mut out = Vec::new();
        for e in (lo.log10().floor() as i32)..=(hi.log10().ceil() as i32) {
            for m in mantissas {
                // Divide for negative exponents: 3 / 10 is 0.3, 3 · 0.1 is not.
                let v = if e < 0 {
                    m / 10f64.powi(-e)
                } else {
                    m * 10f64.powi(e)
                };
                if v >= lo && v <= hi {
                    out.push(v);
                }
            }
        }
        out
    };
    let t = ticks(&[1.0, 2.0, 5.0]);
    if t.len() >= 3 {
        t
    } else {
        ticks(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// The mesh, the references and the curves of one panel, on a linear or logarithmic y axis.
fn fill_panel<DB, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    fig: &PanelFigure,
    panel: &Panel,
    bounds: &Bounds,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let Bounds { x0, x1, y0, y1 } = *bounds;
    let y_span = if panel.log_y { y1 } else { y1 - y0 };
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .label_style((FONT, text::TICKS))
        .axis_desc_style((FONT, text::AXIS))
        .x_label_formatter(&|v| super::tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| {
            if panel.log_y {
                // Drawn below at 1-2-5 steps.
                String::new()
            } else {
                super::tick_label(*v, y_span)
            }
        })
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(6)
        .y_labels(if panel.log_y { 0 } else { 8 })
        .draw()?;
    if panel.log_y {
        // plotters labels only the decades of a log axis: label 1-2-5 steps instead.
        let font = (FONT, text::TICKS)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for v in log_ticks(y0, y1) {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0, v), (x1, v)],
                RGBColor(215, 215, 215),
            )))?;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x0, v))
                    + PathElement::new(vec![(0, 0), (-6, 0)], BLACK)
                    + Text::new(super::tick_label(v, v * 8.0), (-9, 0), font.clone()),
            ))?;
        }
    }
    for r in &panel.references {
        if r.y >= y0 && r.y <= y1 {
            chart.draw_series(DashedLineSeries::new(
                [(x0, r.y), (x1, r.y)],
                12,
                8,
                rgb(r.color).stroke_width(2),
            ))?;
        }
    }
    for s in &panel.series {
        draw_series(chart, s, bounds, panel.log_y)?;
    }
    Ok(())
}

impl Figure for PanelFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let body = titled_with_legend(root, &self.title, &self.legend())?;

        let (x0, x1) = self.x_range();
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            let (y0, y1) = panel.y_range();
            let bounds = Bounds { x0, x1, y0, y1 };
            let mut builder = ChartBuilder::on(area);
            builder
                .margin_top(10)
                .margin_bottom(10)
                .margin_left(10)
                .margin_right(30)
                .caption(&panel.title, (FONT, text::CAPTION))
                .x_label_area_size(58)
                .y_label_area_size(82);
            if panel.log_y {
                let mut chart = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
                fill_panel(&mut chart, self, panel, &bounds)?;
            } else {
                let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
                fill_panel(&mut chart, self, panel, &bounds)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Marker, palette, tests::assert_valid};
    use super::*;

    fn synthetic() -> PanelFigure {
        let panels = ["A", "B", "C"]
            .iter()
            .enumerate()
            .map(|(i, id)| {
                let scale = 0.2 * (i + 1) as f64;
                let curve = |c: f64| -> Vec<(f64, f64)> {
                    (1..=10)
                        .map(|k| (10.0 * k as f64, c * scale / (k as f64).sqrt()))
                        .collect()
                };
                Panel {
                    title: format!("sensor {id}"),
                    series: vec![
                        Series::line_markers("MLR", curve(2.0), palette::RED, Marker::Circle),
                        Series::line_markers(
                            "modified MLR",
                            curve(1.2),
                            palette::BLUE,
                            Marker::Triangle,
                        ),
                        Series::line("√CRLB", curve(1.0), palette::BLACK, true),
                    ],
                    references: vec![Reference {
                        label: "zero".into(),
                        y: 0.0,
                        color: palette::GREY,
                    }],
                    y_range: None,
                    log_y: i == 2,
                }
            })
            .collect();
        PanelFigure {
            title: "Synthetic panels".into(),
            x_label: "number of scans".into(),
            y_label: "error (deg)".into(),
            panels,
        }
    }

    #[test]
    fn panels_render_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let fig = synthetic();
        let files = plot_panels(&fig, &dir.path().join("panels")).unwrap();
        assert_valid(&files, "Synthetic panels");
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        for needle in [
            "sensor A",
            "sensor C",
            "modified MLR",
            "√CRLB",
            "error (deg)",
        ] {
            assert!(svg.contains(needle), "{needle} missing");
        }
        // The shared legend shows each label once.
        assert_eq!(fig.legend().len(), 4);
    }

    #[test]
    fn log_ticks_are_one_two_five() {
        assert_eq!(log_ticks(0.15, 12.0), vec![0.2, 0.5, 1.0, 2.0, 5.0, 10.0]);
        assert_eq!(log_ticks(0.25, 0.45), vec![0.3, 0.4]);
        assert!(log_ticks(0.0, 1.0).is_empty());
    }

    #[test]
    fn fixed_y_range_is_kept() {
        let mut fig = synthetic();
        fig.panels[0].y_range = Some((-1.0, 1.0));
        assert_eq!(fig.panels[0].y_range(), (-1.0, 1.0));
        let (lo, hi) = fig.panels[1].y_range();
        assert!(lo < 0.0 && hi > 0.8);
    }
}

//! Heat maps of a value over a grid of the plane (`passreg map`): one or more panels side by
//! side, each with its colour bar, the sensors drawn, and optional overlays (a trajectory,
//! the outline of a band of cells, a marked point).
//!
//! Cells are drawn as rectangles, their colours quantised to [`LEVELS`] steps of the
//! viridis scale (perceptually uniform, readable in grey and by colour-blind readers) and
//! merged along each row, so that an SVG of a smooth 200 × 200 grid stays small. A cell
//! without a value (NaN) is drawn light grey and named in the colour bar.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::scene::SensorMark;
use super::{FONT, Figure, FigureFiles, Xy, text};

/// Colour steps of the scale.
pub const LEVELS: usize = 64;

/// The colour of a cell without a value.
const NO_VALUE: RGBColor = RGBColor(225, 225, 225);

/// How values map to colours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// Linear between the bounds.
    Linear {
        /// Value of the lowest colour.
        min: f64,
        /// Value of the highest colour.
        max: f64,
    },
    /// Logarithmic between the (positive) bounds.
    Log {
        /// Value of the lowest colour.
        min: f64,
        /// Value of the highest colour.
        max: f64,
    },
}

impl Scale {
    /// A scale spanning the finite values of `values` (positive ones for `log`); a scale of
    /// one value spans it ± 1 (× 10 for log).
    pub fn spanning(values: &[f64], log: bool) -> Scale {
        let ok = |v: &&f64| v.is_finite() && (!log || **v > 0.0);
        let (mut min, mut max) = values
            .iter()
            .filter(ok)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if !min.is_finite() {
            (min, max) = (1.0, 10.0);
        }
        if log {
            if max <= min {
                (min, max) = (min / 10.0, max * 10.0);
            }
            Scale::Log { min, max }
        } else {
            if max <= min {
                (min, max) = (min - 1.0, max + 1.0);
            }
            Scale::Linear { min, max }
        }
    }

    /// The position of `v` on the scale, in [0, 1] (clamped), or `None` without a value.
    pub fn fraction(&self, v: f64) -> Option<f64> {
        let f = match *self {
            Scale::Linear { min, max } => (v - min) / (max - min),
            Scale::Log { min, max } => (v.ln() - min.ln()) / (max.ln() - min.ln()),
        };
        f.is_finite().then(|| f.clamp(0.0, 1.0))
    }

    /// Tick values of the colour bar: about six, at round numbers (decades and their 2 and
    /// 5 for a log scale over a few decades; a linear step for a log scale of less than one).
    fn ticks(&self) -> Vec<f64> {
        match *self {
            Scale::Linear { min, max } => {
                let step = nice_step((max - min) / 6.0);
                let first = (min / step).ceil() as i64;
                let last = (max / step).floor() as i64;
                (first..=last).map(|k| k as f64 * step).collect()
            }
            Scale::Log { min, max } if max < 10.0 * min => {
                // Less than a decade: round numbers at a linear step.
                Scale::Linear { min, max }.ticks()
            }
            Scale::Log { min, max } => {
                let (lo, hi) = (min.log10().floor() as i32, max.log10().ceil() as i32);
                let mults: &[f64] = if hi - lo <= 2 {
                    &[1.0, 2.0, 5.0]
                } else {
                    &[1.0]
                };
                let mut t = Vec::new();
                for e in lo..=hi {
                    for m in mults {
                        let v = m * 10f64.powi(e);
                        if v >= min * (1.0 - 1e-9) && v <= max * (1.0 + 1e-9) {
                            t.push(v);
                        }
                    }
                }
                t
            }
        }
    }
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p)
}

/// The viridis colour of fraction `f`, quantised to [`LEVELS`] steps.
fn colour(f: f64) -> RGBColor {
    let q = ((f * LEVELS as f64).floor() as usize).min(LEVELS - 1);
    ViridisRGB::get_color((q as f64 + 0.5) / LEVELS as f64)
}

/// A tick label: a compact number with a true minus sign.
fn value_label(v: f64) -> String {
    let a = v.abs();
    let s = if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    s.replace('-', "−")
}

/// One panel: a value per cell of an `n × n` grid over `extent`.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// Row-major values, `values[iy * n + ix]` from the lowest y; NaN: no value.
    pub values: Vec<f64>,
    /// Cells per axis.
    pub n: usize,
    /// The colour scale.
    pub scale: Scale,
    /// The colour bar's label (what the value is, with its unit).
    pub label: String,
    /// Cells whose outline is drawn (the band's border), when given.
    pub outline: Option<Vec<bool>>,
    /// What the outline stands for (its legend), when given.
    pub outline_label: Option<String>,
    /// A marked point and its label.
    pub mark: Option<(Xy, String)>,
}

/// A figure of one or more [`Panel`]s over one area.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatmapFigure {
    /// The figure's title.
    pub title: String,
    /// `(x_min, x_max, y_min, y_max)` of the grid, in the axes' unit.
    pub extent: (f64, f64, f64, f64),
    /// The panels, left to right.
    pub panels: Vec<Panel>,
    /// The sensors.
    pub sensors: Vec<SensorMark>,
    /// A polyline drawn over every panel (the trajectory), when not empty.
    pub trajectory: Vec<Xy>,
    /// The axes' names, with their unit: `("x, east (km)", "y, north (km)")`.
    pub axes: (String, String),
}

/// The size of one panel, pixels.
const PANEL: (u32, u32) = (1000, 940);

/// Draws `fig` into `<stem>.png` and `<stem>.svg`.
pub fn plot_heatmap(fig: &HeatmapFigure, stem: &Path) -> anyhow::Result<FigureFiles> {
    let k = fig.panels.len().max(1) as u32;
    super::render(fig, stem, (PANEL.0 * k, PANEL.1 + 50))
}

const BAR: u32 = 150;

impl HeatmapFigure {
    /// The rectangles of panel `p`: `(x0, y0, x1, y1, colour)`, runs of equal colour along
    /// each row merged.
    fn cells(&self, p: &Panel) -> Vec<(f64, f64, f64, f64, RGBColor)> {
        let (x0, x1, y0, y1) = self.extent;
        let (dx, dy) = ((x1 - x0) / p.n as f64, (y1 - y0) / p.n as f64);
        let mut out = Vec::new();
        for iy in 0..p.n {
            let row = &p.values[iy * p.n..(iy + 1) * p.n];
            let mut start = 0;
            while start < p.n {
                let c = cell_colour(&p.scale, row[start]);
                let mut end = start + 1;
                while end < p.n && cell_colour(&p.scale, row[end]) == c {
                    end += 1;
                }
                let ya = y0 + iy as f64 * dy;
                out.push((x0 + start as f64 * dx, ya, x0 + end as f64 * dx, ya + dy, c));
                start = end;
            }
        }
        out
    }

    /// The segments of the border of the outlined cells of panel `p`.
    fn outline(&self, p: &Panel) -> Vec<[Xy; 2]> {
        let Some(mask) = &p.outline else {
            return Vec::new();
        };
        let (x0, x1, y0, y1) = self.extent;
        let n = p.n;
        let (dx, dy) = ((x1 - x0) / n as f64, (y1 - y0) / n as f64);
        let inside = |ix: i64, iy: i64| {
            ix >= 0
                && iy >= 0
                && (ix as usize) < n
                && (iy as usize) < n
                && mask[iy as usize * n + ix as usize]
        };
        let mut seg = Vec::new();
        for iy in 0..n as i64 {
            for ix in 0..n as i64 {
                if !inside(ix, iy) {
                    continue;
                }
                let (xa, ya) = (x0 + ix as f64 * dx, y0 + iy as f64 * dy);
                let (xb, yb) = (xa + dx, ya + dy);
                if !inside(ix - 1, iy) {
                    seg.push([(xa, ya), (xa, yb)]);
                }
                if !inside(ix + 1, iy) {
                    seg.push([(xb, ya), (xb, yb)]);
                }
                if !inside(ix, iy - 1) {
                    seg.push([(xa, ya), (xb, ya)]);
                }
                if !inside(ix, iy + 1) {
                    seg.push([(xa, yb), (xb, yb)]);
                }
            }
        }
        seg
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &Panel,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let area = area.titled(&p.title, (FONT, text::CAPTION))?;
        let (w, _) = area.dim_in_pixel();
        let (map_area, bar_area) = area.split_horizontally(w - BAR);
        let (x0, x1, y0, y1) = self.extent;
        // Equal scale on both axes: shrink the plot area to the extent's aspect.
        let (mw, mh) = map_area.dim_in_pixel();
        let (lx, ly) = (90u32, 70u32);
        let (pw, ph) = ((mw - lx - 20) as f64, (mh - ly - 20) as f64);
        let aspect = (x1 - x0) / (y1 - y0);
        let (uw, uh) = if pw / ph > aspect {
            (ph * aspect, ph)
        } else {
            (pw, pw / aspect)
        };
        let pad_x = ((pw - uw) / 2.0) as u32;
        let pad_y = ((ph - uh) / 2.0) as u32;
        let mut chart = ChartBuilder::on(&map_area)
            .margin_left(10 + pad_x)
            .margin_right(10 + pad_x)
            .margin_top(10 + pad_y)
            .margin_bottom(10 + pad_y)
            .x_label_area_size(ly)
            .y_label_area_size(lx)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.axes.0.as_str())
            .y_desc(self.axes.1.as_str())
            .label_style((FONT, text::TICKS))
            .axis_desc_style((FONT, text::AXIS))
            .x_label_formatter(&|v| super::tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| super::tick_label(*v, y1 - y0))
            .draw()?;
        chart.draw_series(
            self.cells(p)
                .into_iter()
                .map(|(a, b, c, d, col)| Rectangle::new([(a, b), (c, d)], col.filled())),
        )?;
        if !self.trajectory.is_empty() {
            chart.draw_series(std::iter::once(PathElement::new(
                self.trajectory.clone(),
                WHITE.stroke_width(4),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                self.trajectory.clone(),
                BLACK.stroke_width(2),
            )))?;
        }
        let outline = self.outline(p);
        chart.draw_series(
            outline
                .iter()
                .map(|s| PathElement::new(s.to_vec(), RGBColor(213, 94, 0).stroke_width(3))),
        )?;
        let label_font = (FONT, text::LABEL)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Bottom));
        for s in &self.sensors {
            chart.draw_series(std::iter::once(
                EmptyElement::at(s.position)
                    + TriangleMarker::new((0, 0), 11, WHITE.filled())
                    + TriangleMarker::new((0, 0), 8, BLACK.filled())
                    + Text::new(s.label.clone(), (10, -6), label_font.clone()),
            ))?;
        }
        if let Some((at, label)) = &p.mark {
            chart.draw_series(std::iter::once(
                EmptyElement::at(*at)
                    + Circle::new((0, 0), 12, WHITE.stroke_width(5))
                    + Circle::new((0, 0), 12, RGBColor(213, 94, 0).stroke_width(3))
                    + Text::new(label.clone(), (16, 10), label_font.clone()),
            ))?;
        }
        if let Some(l) = &p.outline_label {
            let font = (FONT, text::LEGEND)
                .into_font()
                .color(&RGBColor(213, 94, 0))
                .pos(Pos::new(HPos::Left, VPos::Top));
            map_area.draw(&Text::new(l.clone(), (lx as i32 + 20, 14), font))?;
        }
        self.draw_bar(&bar_area, p)
    }

    fn draw_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &Panel,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (_, h) = area.dim_in_pixel();
        let (top, bottom) = (40i32, h as i32 - 130);
        let (left, width) = (10i32, 28i32);
        let steps = 256;
        for k in 0..steps {
            let f0 = k as f64 / steps as f64;
            let ya = bottom - ((bottom - top) as f64 * (k + 1) as f64 / steps as f64) as i32;
            let yb = bottom - ((bottom - top) as f64 * f0) as i32;
            area.draw(&Rectangle::new(
                [(left, ya), (left + width, yb)],
                colour(f0).filled(),
            ))?;
        }
        area.draw(&Rectangle::new(
            [(left, top), (left + width, bottom)],
            BLACK.stroke_width(1),
        ))?;
        let font = (FONT, text::TICKS)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for v in p.scale.ticks() {
            if let Some(f) = p.scale.fraction(v) {
                let y = bottom - ((bottom - top) as f64 * f) as i32;
                area.draw(&PathElement::new(
                    vec![(left + width, y), (left + width + 6, y)],
                    BLACK.stroke_width(1),
                ))?;
                area.draw(&Text::new(
                    value_label(v),
                    (left + width + 9, y),
                    font.clone(),
                ))?;
            }
        }
        // The label, and the swatch of cells without a value.
        let lab = (FONT, text::NOTE)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Top));
        let mut y = bottom + 14;
        for line in wrap(&p.label, 18) {
            area.draw(&Text::new(line, (left, y), lab.clone()))?;
            y += 18;
        }
        if p.values.iter().any(|v| v.is_nan()) {
            y += 6;
            area.draw(&Rectangle::new(
                [(left, y), (left + 18, y + 14)],
                NO_VALUE.filled(),
            ))?;
            area.draw(&Text::new("no value", (left + 24, y), lab))?;
        }
        Ok(())
    }
}

/// The cell colour of value `v`.
fn cell_colour(scale: &Scale, v: f64) -> RGBColor {
    scale.fraction(v).map_or(NO_VALUE, colour)
}

/// `s` broken into lines of at most about `width` characters, at spaces.
fn wrap(s: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

impl Figure for HeatmapFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let root = root
            .margin(10, 0, 0, 0)
            .titled(&self.title, (FONT, text::TITLE))?;
        let k = self.panels.len().max(1);
        let areas = root.split_evenly((1, k));
        for (area, p) in areas.iter().zip(&self.panels) {
            self.draw_panel(area, p)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::assert_valid;
    use super::*;

    fn figure() -> HeatmapFigure {
        let n = 40;
        let values: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64, (k / n) as f64);
                if k == 5 { f64::NAN } else { 1.0 + x * y }
            })
            .collect();
        let outline: Vec<bool> = (0..n * n).map(|k| k % n == k / n).collect();
        HeatmapFigure {
            title: "Synthetic map".into(),
            extent: (-100.0, 300.0, -200.0, 200.0),
            panels: vec![Panel {
                title: "x·y".into(),
                scale: Scale::spanning(&values, true),
                values,
                n,
                label: "value (unit)".into(),
                outline: Some(outline),
                outline_label: Some("the diagonal".into()),
                mark: Some(((100.0, 0.0), "best".into())),
            }],
            sensors: vec![SensorMark {
                label: "A".into(),
                position: (0.0, 0.0),
            }],
            trajectory: vec![(0.0, 100.0), (200.0, 150.0)],
            axes: ("x, east (km)".into(), "y, north (km)".into()),
        }
    }

    #[test]
    fn heatmap_renders_png_and_svg_with_merged_cells() {
        let dir = tempfile::tempdir().unwrap();
        let fig = figure();
        let files = plot_heatmap(&fig, &dir.path().join("map")).unwrap();
        assert_valid(&files, "Synthetic map");
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert!(svg.contains("no value"));
        assert!(svg.contains("the diagonal"));
        // Runs of one colour are merged: fewer rectangles than cells.
        assert!(fig.cells(&fig.panels[0]).len() < 40 * 40);
        // The outline of the diagonal: no two of its cells share a side.
        assert_eq!(fig.outline(&fig.panels[0]).len(), 4 * 40);
    }

    #[test]
    fn scales_map_values_to_fractions() {
        let lin = Scale::spanning(&[0.0, 90.0, f64::NAN], false);
        assert_eq!(
            lin,
            Scale::Linear {
                min: 0.0,
                max: 90.0
            }
        );
        assert_eq!(lin.fraction(45.0), Some(0.5));
        assert_eq!(lin.fraction(f64::NAN), None);
        let log = Scale::spanning(&[0.01, 10.0, -1.0], true);
        assert!((log.fraction(0.1).unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(log.ticks(), vec![0.01, 0.1, 1.0, 10.0]);
        assert_eq!(lin.ticks(), vec![0.0, 20.0, 40.0, 60.0, 80.0]);
        let narrow = Scale::Log {
            min: 0.139,
            max: 0.26,
        };
        let t = narrow.ticks();
        assert!(
            t.len() >= 3 && t.iter().all(|v| (0.139..=0.26 + 1e-9).contains(v)),
            "{t:?}"
        );
        assert_eq!(value_label(-0.25), "−0.25");
        assert_eq!(value_label(2e-5), "2e−5");
    }
}

//! Figures of the reproduction, drawn with plotters into PNG and SVG.
//!
//! Every function here takes plain data (series of `(x, y)` points in the units of the axes,
//! labels, colours) and knows nothing of estimators, so that it can be tested on synthetic
//! data. Text is drawn with the bundled DejaVu Sans font (`assets/DejaVuSans.ttf`, Bitstream
//! Vera licence in `assets/DejaVuSans-LICENSE.txt`) registered with plotters' `ab_glyph`
//! backend: no system font or fontconfig is needed.
//!
//! Two kinds of figure:
//! - [`scene::plot_scene`]: the plane (km, equal scale on both axes) with sensors, their
//!   baselines, a true trajectory and sets of estimated positions (the paper's Figs. 1 and 3);
//! - [`panels::plot_panels`]: one panel per sensor of curves against a common x axis, with
//!   horizontal reference lines (the paper's Fig. 4 and the convergence figure).
//!
//! Legends are drawn in a strip of their own above the data, so they never cover it.

pub mod heatmap;
pub mod histogram;
pub mod panels;
pub mod scene;

use std::path::{Path, PathBuf};
use std::sync::Once;

use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// The bundled font (DejaVu Sans, Bitstream Vera licence).
static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family name under which the bundled font is registered.
pub const FONT: &str = "sans-serif";

static REGISTER: Once = Once::new();

/// Registers the bundled font with plotters (once per process).
fn register_font() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file checked by the tests; a failure here would
        // be a build defect, and text drawing would then report FontUnavailable.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_TTF);
    });
}

/// A point in the units of the axes (km on position axes, degrees on angle axes).
pub type Xy = (f64, f64);

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Colours of the figures (colour-blind friendly, after Okabe & Ito).
pub mod palette {
    use super::Rgb;
    /// Black: truth.
    pub const BLACK: Rgb = (0, 0, 0);
    /// Grey: references.
    pub const GREY: Rgb = (110, 110, 110);
    /// Orange.
    pub const ORANGE: Rgb = (230, 159, 0);
    /// Sky blue.
    pub const SKY: Rgb = (86, 180, 233);
    /// Bluish green.
    pub const GREEN: Rgb = (0, 158, 115);
    /// Blue.
    pub const BLUE: Rgb = (0, 114, 178);
    /// Vermillion.
    pub const RED: Rgb = (213, 94, 0);
    /// Reddish purple.
    pub const PURPLE: Rgb = (204, 121, 167);
}

/// Marker shapes of point series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// An ×.
    Cross,
    /// An open circle.
    Circle,
    /// A filled circle.
    Dot,
    /// An open triangle.
    Triangle,
    /// A filled triangle.
    SolidTriangle,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Draw {
    /// A polyline through the points (non-finite points break it).
    Line {
        /// Dashed instead of solid.
        dashed: bool,
    },
    /// A polyline with a marker at every point.
    LineMarkers(Marker),
    /// A marker at every point, no line.
    Markers(Marker),
}

/// One labelled series of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points in axis units.
    pub points: Vec<Xy>,
    /// Colour.
    pub color: Rgb,
    /// Line, markers or both.
    pub draw: Draw,
}

impl Series {
    /// A solid or dashed line.
    pub fn line(label: impl Into<String>, points: Vec<Xy>, color: Rgb, dashed: bool) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            draw: Draw::Line { dashed },
        }
    }

    /// Markers only.
    pub fn markers(label: impl Into<String>, points: Vec<Xy>, color: Rgb, marker: Marker) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            draw: Draw::Markers(marker),
        }
    }

    /// A line with markers.
    pub fn line_markers(
        label: impl Into<String>,
        points: Vec<Xy>,
        color: Rgb,
        marker: Marker,
    ) -> Self {
        Series {
            label: label.into(),
            points,
            color,
            draw: Draw::LineMarkers(marker),
        }
    }
}

/// The files a figure was written to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FigureFiles {
    /// The PNG file.
    pub png: PathBuf,
    /// The SVG file.
    pub svg: PathBuf,
}

/// Sizes of text, in pixels.
pub(crate) mod text {
    pub const TITLE: u32 = 30;
    pub const CAPTION: u32 = 24;
    pub const AXIS: u32 = 21;
    pub const TICKS: u32 = 17;
    pub const LEGEND: u32 = 20;
    pub const LABEL: u32 = 26;
    pub const NOTE: u32 = 15;
}

/// Something that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Draws the figure onto `root` (already filled white).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Renders `fig` to `<stem>.png` and `<stem>.svg` (each written to a temporary file in
/// the same directory and renamed, so a failure leaves no partial figure behind).
pub(crate) fn render<F: Figure>(
    fig: &F,
    stem: &Path,
    size: (u32, u32),
) -> anyhow::Result<FigureFiles> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");

    let mut svg_text = String::new();
    {
        let root = SVGBackend::with_string(&mut svg_text, size).into_drawing_area();
        root.fill(&WHITE)
            .and_then(|_| fig.draw(&root))
            .and_then(|_| root.present())
            .map_err(|e| anyhow::anyhow!("drawing {}: {e}", svg.display()))?;
    }
    crate::output::write_atomic(&svg, svg_text.as_bytes())?;

    let tmp = crate::output::temporary_sibling(&png)?;
    {
        let root = BitMapBackend::new(tmp.path(), size).into_drawing_area();
        root.fill(&WHITE)
            .and_then(|_| fig.draw(&root))
            .and_then(|_| root.present())
            .map_err(|e| anyhow::anyhow!("drawing {}: {e}", png.display()))?;
    }
    tmp.persist(&png)
        .map_err(|e| e.error)
        .with_context(|| format!("{}: cannot write", png.display()))?;
    Ok(FigureFiles { png, svg })
}

/// A tick label for `v` on an axis spanning `span`: as many decimals as the tick step
/// needs (about eight ticks per axis), and a true minus sign.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span.abs() / 8.0).max(f64::MIN_POSITIVE);
    let mut decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
    // More decimals for ticks like 0.25 on a 0.1-ish step, or 0.02 on a log axis.
    while decimals < 6 {
        let scale = 10f64.powi(decimals as i32);
        if ((v * scale).round() - v * scale).abs() <= 1e-6 * (v.abs() * scale).max(1.0) {
            break;
        }
        decimals += 1;
    }
    let s = format!("{v:.decimals$}");
    // "-0" and "-0.00" are zero.
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return s.trim_start_matches('-').to_string();
    }
    s.replace('-', "−")
}

pub(crate) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// An axis-aligned rectangle in axis units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bounds {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Bounds {
    /// The smallest rectangle holding every finite point, or `None` if there is none.
    pub fn of<'a>(points: impl IntoIterator<Item = &'a Xy>) -> Option<Bounds> {
        let mut b: Option<Bounds> = None;
        for &(x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            b = Some(match b {
                None => Bounds {
                    x0: x,
                    x1: x,
                    y0: y,
                    y1: y,
                },
                Some(b) => Bounds {
                    x0: b.x0.min(x),
                    x1: b.x1.max(x),
                    y0: b.y0.min(y),
                    y1: b.y1.max(y),
                },
            });
        }
        b
    }

    pub fn contains(&self, (x, y): Xy) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// Grows each side by `frac` of the span (a span of zero grows by `min_pad`).
    pub fn padded(&self, frac: f64, min_pad: f64) -> Bounds {
        let px = ((self.x1 - self.x0) * frac).max(min_pad);
        let py = ((self.y1 - self.y0) * frac).max(min_pad);
        Bounds {
            x0: self.x0 - px,
            x1: self.x1 + px,
            y0: self.y0 - py,
            y1: self.y1 + py,
        }
    }
}

/// Liang–Barsky: the parameter interval `[t0, t1]` of `p + t·d` inside `b`, starting from
/// `[t0, t1]`, or `None` when the line misses the rectangle.
pub(crate) fn clip_parameters(p: Xy, d: Xy, b: &Bounds, t0: f64, t1: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (t0, t1);
    for (pk, qk) in [
        (-d.0, p.0 - b.x0),
        (d.0, b.x1 - p.0),
        (-d.1, p.1 - b.y0),
        (d.1, b.y1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The part of the whole line through `a` and `b` that lies inside `bounds`.
pub(crate) fn clip_line(a: Xy, b: Xy, bounds: &Bounds) -> Option<(Xy, Xy)> {
    let d = (b.0 - a.0, b.1 - a.1);
    if d == (0.0, 0.0) {
        return None;
    }
    let (t0, t1) = clip_parameters(a, d, bounds, f64::NEG_INFINITY, f64::INFINITY)?;
    Some((
        (a.0 + t0 * d.0, a.1 + t0 * d.1),
        (a.0 + t1 * d.0, a.1 + t1 * d.1),
    ))
}

/// Splits a polyline into the runs that lie inside `bounds` (segments are cut at the
/// border; non-finite points break the line).
pub(crate) fn clip_polyline(points: &[Xy], bounds: &Bounds) -> Vec<Vec<Xy>> {
    let mut runs: Vec<Vec<Xy>> = Vec::new();
    let mut current: Vec<Xy> = Vec::new();
    let finite = |p: &Xy| p.0.is_finite() && p.1.is_finite();
    let flush = |current: &mut Vec<Xy>, runs: &mut Vec<Vec<Xy>>| {
        if current.len() >= 2 {
            runs.push(std::mem::take(current));
        } else {
            current.clear();
        }
    };
    if points.len() == 1 && finite(&points[0]) && bounds.contains(points[0]) {
        return vec![vec![points[0]]];
    }
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if !(finite(&p) && finite(&q)) {
            flush(&mut current, &mut runs);
            continue;
        }
        let d = (q.0 - p.0, q.1 - p.1);
        match clip_parameters(p, d, bounds, 0.0, 1.0) {
            None => flush(&mut current, &mut runs),
            Some((t0, t1)) => {
                let start = (p.0 + t0 * d.0, p.1 + t0 * d.1);
                let end = (p.0 + t1 * d.0, p.1 + t1 * d.1);
                if t0 > 0.0 || current.is_empty() {
                    flush(&mut current, &mut runs);
                    current.push(start);
                }
                current.push(end);
                if t1 < 1.0 {
                    flush(&mut current, &mut runs);
                }
            }
        }
    }
    flush(&mut current, &mut runs);
    runs
}

/// One entry of a legend.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub color: Rgb,
    pub draw: Draw,
}

impl From<&Series> for LegendEntry {
    fn from(s: &Series) -> Self {
        LegendEntry {
            label: s.label.clone(),
            color: s.color,
            draw: s.draw,
        }
    }
}

const SWATCH: i32 = 44;
const GAP: i32 = 34;
const ROW: i32 = 30;

/// The entries laid out in rows no wider than `width` pixels: `(row, x)` per entry.
fn legend_layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: i32,
) -> Vec<(i32, i32, i32)> {
    let font = TextStyle::from((FONT, text::LEGEND).into_font());
    let mut out = Vec::with_capacity(entries.len());
    let (mut row, mut x) = (0, 0);
    for e in entries {
        let w = area
            .estimate_text_size(&e.label, &font)
            .map(|(w, _)| w as i32)
            .unwrap_or(10 * e.label.chars().count() as i32);
        let item = SWATCH + 8 + w;
        if x > 0 && x + item > width {
            row += 1;
            x = 0;
        }
        out.push((row, x, item));
        x += item + GAP;
    }
    out
}

/// The figure's frame: `title` on top of `root`, then the legend strip of `entries`;
/// returns the area left for the plot (the layout of the panel and histogram figures).
pub(crate) fn titled_with_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let root = root
        .margin(10, 0, 0, 0)
        .titled(title, (FONT, text::TITLE))?;
    let (w, _) = root.dim_in_pixel();
    let lh = legend_height(&root, entries, w as i32 - 20);
    let (legend_area, body) = root.split_vertically(lh);
    draw_legend(&legend_area, entries)?;
    Ok(body)
}

/// Height in pixels of the legend strip for `entries` in `width` pixels.
pub(crate) fn legend_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: i32,
) -> u32 {
    let rows = legend_layout(area, entries, width)
        .last()
        .map_or(0, |&(r, _, _)| r + 1);
    (rows * ROW + 12) as u32
}

/// Draws a legend, centred row by row, in `area`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let width = w as i32 - 20;
    let layout = legend_layout(area, entries, width);
    let rows = layout.last().map_or(0, |&(r, _, _)| r + 1);
    let font =
        (FONT, text::LEGEND)
            .into_font()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ));
    for r in 0..rows {
        let items: Vec<(usize, &(i32, i32, i32))> = layout
            .iter()
            .enumerate()
            .filter(|(_, l)| l.0 == r)
            .collect();
        let row_w = items.last().map_or(0, |(_, l)| l.1 + l.2);
        let left = (w as i32 - row_w) / 2;
        let y = 6 + r * ROW + ROW / 2;
        for (i, &(_, x, _)) in items {
            let e = &entries[i];
            let x = left + x;
            let color = rgb(e.color);
            match e.draw {
                Draw::Line { dashed: false } => {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + SWATCH, y)],
                        color.stroke_width(3),
                    ))?;
                }
                Draw::Line { dashed: true } => {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 16, y)],
                        color.stroke_width(3),
                    ))?;
                    area.draw(&PathElement::new(
                        vec![(x + 26, y), (x + SWATCH, y)],
                        color.stroke_width(3),
                    ))?;
                }
                Draw::LineMarkers(m) => {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + SWATCH, y)],
                        color.stroke_width(2),
                    ))?;
                    draw_marker_px(area, (x + SWATCH / 2, y), m, e.color)?;
                }
                Draw::Markers(m) => {
                    draw_marker_px(area, (x + SWATCH / 2, y), m, e.color)?;
                }
            }
            area.draw(&Text::new(
                e.label.clone(),
                (x + SWATCH + 8, y),
                font.clone(),
            ))?;
        }
    }
    Ok(())
}

/// Marker size in pixels.
pub(crate) const MARKER: i32 = 5;

fn draw_marker_px<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: (i32, i32),
    m: Marker,
    c: Rgb,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let color = rgb(c);
    match m {
        Marker::Cross => area.draw(&Cross::new(p, MARKER, color.stroke_width(2))),
        Marker::Circle => area.draw(&Circle::new(p, MARKER, color.stroke_width(2))),
        Marker::Dot => area.draw(&Circle::new(p, MARKER, color.filled())),
        Marker::Triangle => area.draw(&TriangleMarker::new(p, MARKER + 1, color.stroke_width(2))),
        Marker::SolidTriangle => area.draw(&TriangleMarker::new(p, MARKER + 3, color.filled())),
    }
}

/// Draws `series` into a 2-D f64 chart (linear or logarithmic axes), clipped to `bounds`.
pub(crate) fn draw_series<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    s: &Series,
    bounds: &Bounds,
    log_y: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let color = rgb(s.color);
    let line = |chart: &mut ChartContext<'_, DB, _>, dashed: bool, width: u32| {
        let runs = if log_y {
            // Clip in the plotted (logarithmic) space, so that cut segments stay straight.
            let ln = |p: &Xy| (p.0, if p.1 > 0.0 { p.1.ln() } else { f64::NAN });
            let pts: Vec<Xy> = s.points.iter().map(ln).collect();
            let b = Bounds {
                y0: bounds.y0.ln(),
                y1: bounds.y1.ln(),
                ..*bounds
            };
            clip_polyline(&pts, &b)
                .into_iter()
                .map(|r| r.into_iter().map(|(x, y)| (x, y.exp())).collect())
                .collect()
        } else {
            clip_polyline(&s.points, bounds)
        };
        for run in runs {
            if dashed {
                chart.draw_series(DashedLineSeries::new(run, 12, 7, color.stroke_width(width)))?;
            } else {
                chart.draw_series(LineSeries::new(run, color.stroke_width(width)))?;
            }
        }
        Ok(())
    };
    let markers = |chart: &mut ChartContext<'_, DB, _>, m: Marker| {
        let inside = s.points.iter().copied().filter(|p| bounds.contains(*p));
        match m {
            Marker::Cross => {
                chart.draw_series(inside.map(|p| Cross::new(p, MARKER, color.stroke_width(2))))?;
            }
            Marker::Circle => {
                chart.draw_series(inside.map(|p| Circle::new(p, MARKER, color.stroke_width(2))))?;
            }
            Marker::Dot => {
                chart.draw_series(inside.map(|p| Circle::new(p, MARKER - 1, color.filled())))?;
            }
            Marker::Triangle => {
                chart.draw_series(
                    inside.map(|p| TriangleMarker::new(p, MARKER + 1, color.stroke_width(2))),
                )?;
            }
            Marker::SolidTriangle => {
                chart.draw_series(
                    inside.map(|p| TriangleMarker::new(p, MARKER + 3, color.filled())),
                )?;
            }
        }
        Ok(())
    };
    match s.draw {
        Draw::Line { dashed } => line(chart, dashed, 3),
        Draw::LineMarkers(m) => {
            line(chart, false, 2)?;
            markers(chart, m)
        }
        Draw::Markers(m) => markers(chart, m),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Checks that `files` are a PNG (signature, non-trivial size) and an SVG document.
    pub fn assert_valid(files: &FigureFiles, title: &str) {
        let png = std::fs::read(&files.png).unwrap();
        assert!(png.len() > 5000, "{} too small", files.png.display());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains(title), "title missing from SVG");
    }

    #[test]
    fn clip_line_spans_the_box() {
        let b = Bounds {
            x0: 0.0,
            x1: 10.0,
            y0: 0.0,
            y1: 10.0,
        };
        let (p, q) = clip_line((4.0, 4.0), (5.0, 5.0), &b).unwrap();
        assert!((p.0 - 0.0).abs() < 1e-12 && (p.1 - 0.0).abs() < 1e-12);
        assert!((q.0 - 10.0).abs() < 1e-12 && (q.1 - 10.0).abs() < 1e-12);
        assert!(clip_line((20.0, 0.0), (20.0, 1.0), &b).is_none());
        let (p, q) = clip_line((5.0, -3.0), (5.0, -2.0), &b).unwrap();
        assert_eq!((p.0, q.0), (5.0, 5.0));
        assert_eq!((p.1.min(q.1), p.1.max(q.1)), (0.0, 10.0));
    }

    #[test]
    fn clip_polyline_cuts_and_breaks() {
        let b = Bounds {
            x0: 0.0,
            x1: 10.0,
            y0: 0.0,
            y1: 10.0,
        };
        // In, out, back in: two runs, cut at x = 10.
        let pts = [(1.0, 1.0), (5.0, 1.0), (15.0, 1.0), (5.0, 2.0), (2.0, 2.0)];
        let runs = clip_polyline(&pts, &b);
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(1.0, 1.0), (5.0, 1.0), (10.0, 1.0)]);
        assert_eq!(runs[1][0], (10.0, 1.5));
        assert_eq!(*runs[1].last().unwrap(), (2.0, 2.0));
        // A NaN breaks the line.
        let pts = [
            (1.0, 1.0),
            (2.0, 2.0),
            (f64::NAN, 0.0),
            (3.0, 3.0),
            (4.0, 4.0),
        ];
        assert_eq!(clip_polyline(&pts, &b).len(), 2);
    }

    #[test]
    fn tick_labels_use_the_step() {
        assert_eq!(tick_label(-200.0, 600.0), "−200");
        assert_eq!(tick_label(0.25, 1.0), "0.25");
        assert_eq!(tick_label(-1e-17, 1.0), "0.0");
        assert_eq!(tick_label(0.1, 0.4), "0.10");
        assert_eq!(tick_label(40.0, 90.0), "40");
        assert_eq!(tick_label(0.002, 50.0), "0.002");
        assert_eq!(tick_label(20.0, 50.0), "20");
    }

    #[test]
    fn bundled_font_parses() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT_TTF).is_ok());
    }
}

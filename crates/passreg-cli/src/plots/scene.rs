//! The plane: sensors, baselines, a true trajectory and estimated positions (km, equal
//! scale on both axes). The paper's Fig. 1 (unregistered plots) and Fig. 3 (registered
//! trajectories).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Bounds, Draw, FONT, Figure, FigureFiles, LegendEntry, Rgb, Series, Xy, clip_line, draw_legend,
    draw_series, legend_height, rgb, text,
};

/// A sensor drawn as a filled triangle with its label.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorMark {
    /// Label written beside the marker (`A`, `B`, …).
    pub label: String,
    /// Position, km.
    pub position: Xy,
}

/// A baseline: the whole line through two sensors, clipped to the view.
#[derive(Clone, Debug, PartialEq)]
pub struct Baseline {
    /// Index of the first sensor in [`SceneFigure::sensors`].
    pub a: usize,
    /// Index of the second sensor.
    pub b: usize,
    /// Colour of the (dashed) line.
    pub color: Rgb,
}

/// Everything a scene figure shows.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFigure {
    /// Title above the figure.
    pub title: String,
    /// Sensors, labelled.
    pub sensors: Vec<SensorMark>,
    /// Baselines, legend text "A–B baseline" from the sensor labels.
    pub baselines: Vec<Baseline>,
    /// Series in km. The view is framed on the sensors and on every series drawn as a line
    /// (the truth); markers outside the view are left out and counted in their legend entry.
    pub series: Vec<Series>,
    /// Small text labels at points (e.g. scan numbers along the trajectory).
    pub annotations: Vec<(Xy, String)>,
    /// The length unit written on the axes (`Some("km")`), or none when the files do not
    /// say.
    pub length_unit: Option<String>,
}

/// Image size in pixels (PNG and SVG).
pub const SIZE: (u32, u32) = (1100, 1050);

const MARGIN: u32 = 18;
const X_LABELS: u32 = 62;
const Y_LABELS: u32 = 86;

/// Draws `fig` into `<stem>.png` and `<stem>.svg`.
pub fn plot_scene(fig: &SceneFigure, stem: &Path) -> anyhow::Result<FigureFiles> {
    super::render(fig, stem, SIZE)
}

impl SceneFigure {
    /// The view: sensors and line series, widened to the markers that lie near them
    /// (within 35 % of the span; far outliers are left out), padded, widened to equal scale
    /// on a plot area of `pw × ph` pixels.
    fn view(&self, pw: f64, ph: f64) -> Bounds {
        let framing: Vec<Xy> = self
            .sensors
            .iter()
            .map(|s| s.position)
            .chain(
                self.series
                    .iter()
                    .filter(|s| matches!(s.draw, Draw::Line { .. }))
                    .flat_map(|s| s.points.iter().copied()),
            )
            .collect();
        let base = Bounds::of(&framing).unwrap_or(Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        });
        let reach = base.padded(0.35, 1.0);
        let near: Vec<Xy> = self
            .series
            .iter()
            .filter(|s| !matches!(s.draw, Draw::Line { .. }))
            .flat_map(|s| s.points.iter().copied())
            .filter(|p| reach.contains(*p))
            .chain(framing.iter().copied())
            .collect();
        let b = Bounds::of(&near).unwrap_or(base).padded(0.04, 1.0);
        // Equal scale: km per pixel the same on both axes.
        let (cx, cy) = ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0);
        let scale = ((b.x1 - b.x0) / pw).max((b.y1 - b.y0) / ph);
        let (hx, hy) = (scale * pw / 2.0, scale * ph / 2.0);
        Bounds {
            x0: cx - hx,
            x1: cx + hx,
            y0: cy - hy,
            y1: cy + hy,
        }
    }

    fn axis_label(&self, name: &str) -> String {
        match &self.length_unit {
            Some(u) => format!("{name} ({u})"),
            None => name.to_string(),
        }
    }

    fn legend(&self, view: &Bounds) -> Vec<LegendEntry> {
        let mut out: Vec<LegendEntry> = Vec::new();
        for s in &self.series {
            let mut e = LegendEntry::from(s);
            if !matches!(s.draw, Draw::Line { .. }) {
                let outside = s
                    .points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite() && !view.contains(**p))
                    .count();
                if outside > 0 {
                    e.label = format!("{} ({outside} outside view)", s.label);
                }
            }
            out.push(e);
        }
        for bl in &self.baselines {
            if let (Some(a), Some(b)) = (self.sensors.get(bl.a), self.sensors.get(bl.b)) {
                out.push(LegendEntry {
                    label: format!("{}–{} baseline", a.label, b.label),
                    color: bl.color,
                    draw: Draw::Line { dashed: true },
                });
            }
        }
        out.push(LegendEntry {
            label: "sensor".into(),
            color: super::palette::BLACK,
            draw: Draw::Markers(super::Marker::SolidTriangle),
        });
        out
    }
}

impl Figure for SceneFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let root = root
            .margin(10, 0, 0, 0)
            .titled(&self.title, (FONT, text::TITLE))?;
        let (w, _) = root.dim_in_pixel();
        // The legend needs the view (for its counts) and the view the legend's height:
        // the counts do not change the number of rows by more than one, so lay out twice.
        let provisional = self.legend(&Bounds {
            x0: f64::NEG_INFINITY,
            x1: f64::INFINITY,
            y0: f64::NEG_INFINITY,
            y1: f64::INFINITY,
        });
        let mut lh = legend_height(&root, &provisional, w as i32 - 20);
        let mut view;
        let mut entries;
        loop {
            let (_, h) = root.dim_in_pixel();
            let pw = (w - 2 * MARGIN - Y_LABELS) as f64;
            let ph = (h - lh - 2 * MARGIN - X_LABELS) as f64;
            view = self.view(pw, ph);
            entries = self.legend(&view);
            let need = legend_height(&root, &entries, w as i32 - 20);
            if need <= lh {
                break;
            }
            lh = need;
        }
        let (legend_area, plot_area) = root.split_vertically(lh);
        draw_legend(&legend_area, &entries)?;

        let mut chart = ChartBuilder::on(&plot_area)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(view.x0..view.x1, view.y0..view.y1)?;
        chart
            .configure_mesh()
            .x_desc(self.axis_label("x, east"))
            .y_desc(self.axis_label("y, north"))
            .label_style((FONT, text::TICKS))
            .axis_desc_style((FONT, text::AXIS))
            .x_label_formatter(&|v| super::tick_label(*v, view.x1 - view.x0))
            .y_label_formatter(&|v| super::tick_label(*v, view.y1 - view.y0))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()?;

        for bl in &self.baselines {
            if let (Some(a), Some(b)) = (self.sensors.get(bl.a), self.sensors.get(bl.b))
                && let Some((p, q)) = clip_line(a.position, b.position, &view)
            {
                chart.draw_series(DashedLineSeries::new(
                    [p, q],
                    12,
                    8,
                    rgb(bl.color).stroke_width(2),
                ))?;
            }
        }
        // Lines first, markers on top.
        for s in self
            .series
            .iter()
            .filter(|s| matches!(s.draw, Draw::Line { .. }))
        {
            draw_series(&mut chart, s, &view, false)?;
        }
        for s in self
            .series
            .iter()
            .filter(|s| !matches!(s.draw, Draw::Line { .. }))
        {
            draw_series(&mut chart, s, &view, false)?;
        }
        let note = (FONT, text::NOTE)
            .into_font()
            .color(&RGBColor(70, 70, 70))
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (p, label) in &self.annotations {
            if view.contains(*p) {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(*p)
                        + Circle::new((0, 0), 2, RGBColor(70, 70, 70).filled())
                        + Text::new(label.clone(), (7, 0), note.clone()),
                ))?;
            }
        }
        let label_font = (FONT, text::LABEL)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Bottom));
        for s in &self.sensors {
            if view.contains(s.position) {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(s.position)
                        + TriangleMarker::new((0, 0), 9, BLACK.filled())
                        + Text::new(s.label.clone(), (9, -6), label_font.clone()),
                ))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Marker, palette, tests::assert_valid};
    use super::*;

    fn synthetic() -> SceneFigure {
        let truth: Vec<Xy> = (1..=100)
            .map(|k| {
                let k = k as f64;
                (130.0 + 150.0 * (0.06 * k).sin(), 30.0 - 5.0 * k)
            })
            .collect();
        let plots: Vec<Xy> = truth
            .iter()
            .enumerate()
            .map(|(i, p)| (p.0 + (i as f64).sin() * 8.0, p.1 + 5.0))
            .chain([(2000.0, 0.0)])
            .collect();
        SceneFigure {
            title: "Synthetic scene".into(),
            sensors: vec![
                SensorMark {
                    label: "A".into(),
                    position: (300.0, -200.0),
                },
                SensorMark {
                    label: "B".into(),
                    position: (80.0, 75.0),
                },
                SensorMark {
                    label: "C".into(),
                    position: (0.0, -200.0),
                },
            ],
            baselines: vec![
                Baseline {
                    a: 0,
                    b: 1,
                    color: palette::ORANGE,
                },
                Baseline {
                    a: 0,
                    b: 2,
                    color: palette::PURPLE,
                },
            ],
            series: vec![
                Series::line("true trajectory", truth.clone(), palette::BLACK, false),
                Series::markers("plots", plots, palette::RED, Marker::Cross),
            ],
            annotations: vec![(truth[0], "k = 1".into()), (truth[49], "k = 50".into())],
            length_unit: Some("km".into()),
        }
    }

    #[test]
    fn scene_renders_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let fig = synthetic();
        let files = plot_scene(&fig, &dir.path().join("scene")).unwrap();
        assert_valid(&files, "Synthetic scene");
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert!(svg.contains("A–B baseline"));
        assert!(svg.contains("plots (1 outside view)"));
        assert!(svg.contains("y, north (km)"));
    }

    #[test]
    fn view_has_equal_scale_and_frames_the_sensors() {
        let fig = synthetic();
        let v = fig.view(800.0, 600.0);
        assert!(((v.x1 - v.x0) / 800.0 - (v.y1 - v.y0) / 600.0).abs() < 1e-9);
        for s in &fig.sensors {
            assert!(v.contains(s.position));
        }
        assert!(!v.contains((2000.0, 0.0)));
    }
}

//! A histogram with an optional reference curve (the normalised residuals of `passreg plot`
//! against the normal law they should follow), in the style of the other figures.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Bounds, FONT, Figure, FigureFiles, LegendEntry, Rgb, Series, draw_series, rgb, text,
    titled_with_legend,
};

/// Everything a histogram figure shows.
#[derive(Clone, Debug, PartialEq)]
pub struct HistogramFigure {
    /// Title above the figure.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Bins `(left edge, right edge, count)`, left to right.
    pub bins: Vec<(f64, f64, f64)>,
    /// Legend text of the bars.
    pub bar_label: String,
    /// Colour of the bars.
    pub bar_color: Rgb,
    /// Curves drawn over the bars (e.g. the expected counts).
    pub curves: Vec<Series>,
    /// A line of text in the top left corner of the plot (e.g. counts outside the bins).
    pub note: Option<String>,
}

/// Image size in pixels (PNG and SVG).
pub const SIZE: (u32, u32) = (1100, 760);

/// Equal bins of width `width` covering `[lo, hi]` with the counts of `values`; values
/// outside (or not finite) are not counted and returned as the second element.
pub fn bin(values: &[f64], lo: f64, hi: f64, width: f64) -> (Vec<(f64, f64, f64)>, usize) {
    let n = (((hi - lo) / width).round() as usize).max(1);
    let mut bins: Vec<(f64, f64, f64)> = (0..n)
        .map(|k| (lo + k as f64 * width, lo + (k + 1) as f64 * width, 0.0))
        .collect();
    let mut outside = 0;
    for &v in values {
        let k = ((v - lo) / width).floor();
        if v.is_finite() && k >= 0.0 && (k as usize) < n {
            bins[k as usize].2 += 1.0;
        } else {
            outside += 1;
        }
    }
    (bins, outside)
}

/// Draws `fig` into `<stem>.png` and `<stem>.svg`.
pub fn plot_histogram(fig: &HistogramFigure, stem: &Path) -> anyhow::Result<FigureFiles> {
    super::render(fig, stem, SIZE)
}

impl HistogramFigure {
    fn bounds(&self) -> Bounds {
        let x0 = self.bins.first().map_or(0.0, |b| b.0);
        let x1 = self.bins.last().map_or(1.0, |b| b.1);
        let top = self
            .bins
            .iter()
            .map(|b| b.2)
            .chain(
                self.curves
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            )
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        Bounds {
            x0,
            x1: if x1 > x0 { x1 } else { x0 + 1.0 },
            y0: 0.0,
            y1: if top > 0.0 { top * 1.08 } else { 1.0 },
        }
    }

    fn legend(&self) -> Vec<LegendEntry> {
        let mut out = vec![LegendEntry {
            label: self.bar_label.clone(),
            color: self.bar_color,
            draw: super::Draw::Markers(super::Marker::Dot),
        }];
        out.extend(self.curves.iter().map(LegendEntry::from));
        out
    }
}

impl Figure for HistogramFigure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let body = titled_with_legend(root, &self.title, &self.legend())?;
        let b = self.bounds();
        let mut chart = ChartBuilder::on(&body)
            .margin(16)
            .margin_right(36)
            .x_label_area_size(62)
            .y_label_area_size(86)
            .build_cartesian_2d(b.x0..b.x1, b.y0..b.y1)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style((FONT, text::TICKS))
            .axis_desc_style((FONT, text::AXIS))
            .x_label_formatter(&|v| super::tick_label(*v, b.x1 - b.x0))
            .y_label_formatter(&|v| super::tick_label(*v, b.y1 - b.y0))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()?;
        let fill = rgb(self.bar_color).mix(0.75).filled();
        let edge = rgb(self.bar_color).stroke_width(1);
        for &(x0, x1, c) in &self.bins {
            if c > 0.0 {
                chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, c)], fill)))?;
                chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, c)], edge)))?;
            }
        }
        for s in &self.curves {
            draw_series(&mut chart, s, &b, false)?;
        }
        if let Some(note) = &self.note {
            let font = (FONT, text::NOTE).into_font().color(&BLACK);
            chart.draw_series(std::iter::once(Text::new(
                note.clone(),
                (b.x0 + 0.02 * (b.x1 - b.x0), b.y1 * 0.97),
                font,
            )))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{palette, tests::assert_valid};
    use super::*;

    #[test]
    fn bins_count_inside_and_outside() {
        let (bins, outside) = bin(&[-0.9, -0.1, 0.0, 0.2, 0.99, 5.0, f64::NAN], -1.0, 1.0, 0.5);
        assert_eq!(bins.len(), 4);
        assert_eq!(
            bins.iter().map(|b| b.2).collect::<Vec<_>>(),
            vec![1.0, 1.0, 2.0, 1.0]
        );
        assert_eq!(outside, 2);
    }

    #[test]
    fn histogram_renders_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let values: Vec<f64> = (0..500).map(|k| ((k as f64) * 0.37).sin() * 2.0).collect();
        let (bins, _) = bin(&values, -3.0, 3.0, 0.25);
        let fig = HistogramFigure {
            title: "Synthetic histogram".into(),
            x_label: "value".into(),
            y_label: "count".into(),
            bins,
            bar_label: "values".into(),
            bar_color: palette::SKY,
            curves: vec![Series::line(
                "reference",
                (0..=60).map(|k| (-3.0 + 0.1 * k as f64, 30.0)).collect(),
                palette::BLACK,
                false,
            )],
            note: Some("2 outside".into()),
        };
        let files = plot_histogram(&fig, &dir.path().join("hist")).unwrap();
        assert_valid(&files, "Synthetic histogram");
    }
}

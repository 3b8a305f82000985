//! Maps of a sensor field before any data (math.md §16): over a grid of points of the
//! field's plane, what a target, a calibration unit or one more sensor at each point would
//! give.
//!
//! Four layers, each a value per grid point ([`Grid`], cell centres, row-major from the
//! lowest `y`):
//!
//! * [`crossing`]: the widest crossing angle of any pair's lines of position at the point
//!   (`γ = asin |H_a × H_b| / (|H_a| |H_b|)`, `H` the bearing Jacobians: for planar sensors
//!   `γ = asin |sin(θ_b − θ_a)|`), and the primary pair's own, whose band below `γ_min` is
//!   the modified MLR's blind spot;
//! * [`position`]: the semi-major axis of the 1σ error ellipse of a target at the point seen
//!   once by every sensor, `√λ_max((Σ_i H_iᵀ H_i / (σ_i² + s_i²))⁻¹)`, with the biases known
//!   (`s_i = 0`) and with a Gaussian prior of std `s_i` on each;
//! * [`calibration`]: what one more unit of unknown position at the point, seen by every
//!   sensor, adds to the smallest eigenvalue of a trajectory's bias information;
//! * [`placement`]: the worst √CRLB of the existing sensors' biases over a trajectory if one
//!   more sensor (its bias unknown too) stood at the point.
//!
//! Every layer is a bound of [`crate::bound`] (or its information) evaluated at many points:
//! a value here equals the direct bound of the same sensors and units (the tests check it
//! to 1e-9). A point where a layer is undefined (on a sensor, biases not determined) is NaN.

mod calibration;
mod crossing;
mod placement;
mod position;

#[cfg(test)]
mod tests;

pub use calibration::{CalibrationLayer, calibration};
pub use crossing::{CrossingLayer, crossing};
pub use placement::{Placement, PlacementLayer, placement};
pub use position::{PositionLayer, position};

use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::sensor::Sensor;

/// A rectangle of the field's plane (the sensors' length unit; km east and north of the
/// field's centre for geodetic sensors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    /// Smallest x.
    pub x_min: f64,
    /// Largest x.
    pub x_max: f64,
    /// Smallest y.
    pub y_min: f64,
    /// Largest y.
    pub y_max: f64,
}

/// The margin of the default area around the points it frames, as a fraction of their span.
pub const DEFAULT_MARGIN: f64 = 0.25;

/// The default number of grid points along each axis.
pub const DEFAULT_GRID: usize = 120;

/// The largest number of grid points along an axis.
pub const MAX_GRID: usize = 2000;

impl Area {
    /// A checked area: finite bounds with `x_min < x_max` and `y_min < y_max`.
    pub fn new(x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Result<Self> {
        let all_finite = [x_min, x_max, y_min, y_max].iter().all(|v| v.is_finite());
        if !all_finite || x_min >= x_max || y_min >= y_max {
            return Err(crate::config::invalid(
                "area",
                format!(
                    "must be xmin,xmax,ymin,ymax with xmin < xmax and ymin < ymax (got {x_min},{x_max},{y_min},{y_max})"
                ),
            ));
        }
        Ok(Area {
            x_min,
            x_max,
            y_min,
            y_max,
        })
    }

    /// The square that frames `points` (at least one) with a margin of
    /// [`DEFAULT_MARGIN`] of their larger span on every side (a span of zero counts as 1).
    pub fn around(points: impl IntoIterator<Item = Point>) -> Option<Self> {
        let mut it = points
            .into_iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite());
        let first = it.next()?;
        let (mut lo, mut hi) = (first, first);
        for p in it {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        let span = (hi.x - lo.x).max(hi.y - lo.y);
        let span = if span > 0.0 { span } else { 1.0 };
        let half = 0.5 * span * (1.0 + 2.0 * DEFAULT_MARGIN);
        let c = (lo + hi) * 0.5;
        Some(Area {
            x_min: c.x - half,
            x_max: c.x + half,
            y_min: c.y - half,
            y_max: c.y + half,
        })
    }
}

/// `n × n` points at the centres of the cells of an [`Area`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// The area.
    pub area: Area,
    /// Points along each axis.
    pub n: usize,
}

impl Grid {
    /// A checked grid: `2 ≤ n ≤ MAX_GRID`.
    pub fn new(area: Area, n: usize) -> Result<Self> {
        if !(2..=MAX_GRID).contains(&n) {
            return Err(crate::config::invalid(
                "grid",
                format!("must be between 2 and {MAX_GRID} (got {n})"),
            ));
        }
        Ok(Grid { area, n })
    }

    /// The cell sizes `(dx, dy)`.
    pub fn cell(&self) -> (f64, f64) {
        let a = &self.area;
        (
            (a.x_max - a.x_min) / self.n as f64,
            (a.y_max - a.y_min) / self.n as f64,
        )
    }

    /// The x of column `ix` (a cell centre).
    pub fn x(&self, ix: usize) -> f64 {
        self.area.x_min + (ix as f64 + 0.5) * self.cell().0
    }

    /// The y of row `iy` (a cell centre).
    pub fn y(&self, iy: usize) -> f64 {
        self.area.y_min + (iy as f64 + 0.5) * self.cell().1
    }

    /// The point of the value at index `k = iy · n + ix`.
    pub fn point(&self, k: usize) -> Point {
        Point::new(self.x(k % self.n), self.y(k / self.n))
    }

    /// Number of points, `n²`.
    pub fn len(&self) -> usize {
        self.n * self.n
    }

    /// Never true (a grid has at least 4 points); for symmetry with [`Grid::len`].
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Evaluates `f` at every point, rows in parallel (rayon); `f` gets the row's scratch
    /// `S` (made once per row by `scratch`). The values are the same on any number of
    /// threads.
    pub(crate) fn evaluate<S, F>(&self, scratch: impl Fn() -> S + Sync, f: F) -> Vec<f64>
    where
        F: Fn(&mut S, Point) -> f64 + Sync,
    {
        use rayon::prelude::*;
        let n = self.n;
        let mut out = vec![f64::NAN; n * n];
        out.par_chunks_mut(n).enumerate().for_each(|(iy, row)| {
            let mut s = scratch();
            let y = self.y(iy);
            for (ix, v) in row.iter_mut().enumerate() {
                *v = f(&mut s, Point::new(self.x(ix), y));
            }
        });
        out
    }
}

/// The sensors of `sensors` that have a defined bearing of a target at `x`: all but those
/// at `x` itself (the rule of [`crate::bound`]).
pub(crate) fn reporting(sensors: &[Sensor], x: &Point, out: &mut Vec<u32>) {
    out.clear();
    out.extend(
        sensors
            .iter()
            .enumerate()
            .filter(|(_, s)| !crate::geometry::at_position(&s.position, x))
            .map(|(i, _)| i as u32),
    );
}

/// Checks the sensors of a map: at least two, each valid.
pub fn check_sensors(sensors: &[Sensor]) -> Result<()> {
    crate::sensor::validate_sensors(sensors, "sensors")?;
    if sensors.len() < 2 {
        return Err(Error::NotObservable {
            reason: format!("{} sensor(s): a map needs at least two", sensors.len()),
            condition_number: None,
        });
    }
    Ok(())
}

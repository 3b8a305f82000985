//! The crossing layer: how well the lines of position cross at each point.

use super::{Grid, check_sensors};
use crate::error::Result;
use crate::geometry::Point;
use crate::sensor::Sensor;

/// The crossing angles of a grid, degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossingLayer {
    /// At each point the widest crossing angle over every pair of sensors, in [0°, 90°].
    pub widest_deg: Vec<f64>,
    /// At each point the primary pair's crossing angle, in [0°, 90°].
    pub primary_deg: Vec<f64>,
    /// The primary pair (sensor indices).
    pub primary: (usize, usize),
    /// The smallest crossing angle `γ_min` (degrees) of the modified MLR: the primary pair's
    /// blind-spot band is where `primary_deg < min_crossing_deg`.
    pub min_crossing_deg: f64,
}

impl CrossingLayer {
    /// Whether point `k` lies in the primary pair's blind-spot band.
    pub fn in_blind_spot(&self, k: usize) -> bool {
        self.primary_deg[k] < self.min_crossing_deg
    }
}

/// The crossing angle (radians, in [0, π/2]) of the lines of position of sensors `a` and
/// `b` at `x`: the angle between their bearing Jacobians, `asin(|H_a × H_b| / (|H_a| |H_b|))`
/// (for planar sensors `asin |sin(θ_b − θ_a)|`, [`crate::geometry::crossing_angle`]). NaN
/// when `x` is on either sensor.
pub fn crossing_at(a: &Sensor, b: &Sensor, x: &Point) -> f64 {
    let ha = a.bearing_jacobian(x);
    let hb = b.bearing_jacobian(x);
    let cross = ha[0] * hb[1] - ha[1] * hb[0];
    let norms = ha.norm() * hb.norm();
    if !(norms.is_finite() && norms > 0.0) {
        return f64::NAN;
    }
    (cross.abs() / norms).min(1.0).asin()
}

/// The crossing layer of `sensors` over `grid`, with the primary pair `primary` and
/// `γ_min = min_crossing_deg`.
pub fn crossing(
    sensors: &[Sensor],
    grid: &Grid,
    primary: (usize, usize),
    min_crossing_deg: f64,
) -> Result<CrossingLayer> {
    check_sensors(sensors)?;
    let n = sensors.len();
    let widest_deg = grid.evaluate(
        || (),
        |_, x| {
            let mut widest = f64::NAN;
            for a in 0..n {
                for b in a + 1..n {
                    let g = crossing_at(&sensors[a], &sensors[b], &x);
                    if g.is_finite() && (widest.is_nan() || g > widest) {
                        widest = g;
                    }
                }
            }
            widest.to_degrees()
        },
    );
    let (pa, pb) = primary;
    let primary_deg = grid.evaluate(
        || (),
        |_, x| crossing_at(&sensors[pa], &sensors[pb], &x).to_degrees(),
    );
    Ok(CrossingLayer {
        widest_deg,
        primary_deg,
        primary,
        min_crossing_deg,
    })
}

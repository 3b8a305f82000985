//! The sensors in flat arrays (positions and weights), as the hot loops read them.

use nalgebra::Vector2;

use crate::measurement_model::PlanarAzimuth;
use crate::sensor::Sensor;

/// Sensor positions and weights in flat arrays, for the hot loops.
#[derive(Clone, Debug)]
pub(crate) struct SensorTable {
    /// Sensor x coordinates.
    pub x: Vec<f64>,
    /// Sensor y coordinates.
    pub y: Vec<f64>,
    /// Weights `1/σ_i²` (radians⁻²).
    pub w: Vec<f64>,
}

impl SensorTable {
    /// The table of `sensors`.
    pub fn new(sensors: &[Sensor]) -> Self {
        SensorTable {
            x: sensors.iter().map(|s| s.position.x).collect(),
            y: sensors.iter().map(|s| s.position.y).collect(),
            w: sensors
                .iter()
                .map(|s| 1.0 / (s.sigma_rad * s.sigma_rad))
                .collect(),
        }
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// `p_i = w_i H_iᵀ = w_i (Δy, −Δx)ᵀ / r²` of sensor `i` for a target at `x` (the planar
    /// azimuth's Jacobian, [`PlanarAzimuth::offset_jacobian`]).
    #[inline(always)]
    pub fn weighted_jacobian(&self, i: usize, x: &Vector2<f64>) -> Vector2<f64> {
        let (hx, hy) = PlanarAzimuth::offset_jacobian::<false>(x.x - self.x[i], x.y - self.y[i]);
        Vector2::new(self.w[i] * hx, self.w[i] * hy)
    }
}

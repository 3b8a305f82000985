//! The sensors in flat arrays (positions and weights), as the hot loops read them.

use nalgebra::Vector2;

use crate::geodesy::EnuRow;
use crate::measurement_model::{
    AzimuthRow, Evaluation, GeodeticAzimuth, GeodeticRow, MeasurementModel, PlanarAzimuth,
};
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
    /// The sensors' east-north-up rows of a geodetic field (math.md §13).
    pub geo: Option<Vec<EnuRow>>,
}

impl SensorTable {
    /// The table of every station (math.md §19): row `st` is station `st`.
    pub fn of_stations(stations: crate::measurements::StationTable<'_>) -> Self {
        SensorTable {
            x: stations.iter().map(|s| s.position.x).collect(),
            y: stations.iter().map(|s| s.position.y).collect(),
            w: stations
                .iter()
                .map(|s| 1.0 / (s.sigma_rad * s.sigma_rad))
                .collect(),
            geo: stations.iter().any(|s| s.geodetic.is_some()).then(|| {
                stations
                    .iter()
                    .map(|s| match s.geodetic {
                        Some(g) => g.row,
                        None => EnuRow::planar(s.position),
                    })
                    .collect()
            }),
        }
    }

    /// The table of `sensors`.
    pub fn new(sensors: &[Sensor]) -> Self {
        SensorTable {
            x: sensors.iter().map(|s| s.position.x).collect(),
            y: sensors.iter().map(|s| s.position.y).collect(),
            w: sensors
                .iter()
                .map(|s| 1.0 / (s.sigma_rad * s.sigma_rad))
                .collect(),
            geo: sensors.iter().any(|s| s.geodetic.is_some()).then(|| {
                sensors
                    .iter()
                    .map(|s| match &s.geodetic {
                        Some(g) => g.row,
                        None => EnuRow::planar(s.position),
                    })
                    .collect()
            }),
        }
    }

    /// `H_i` of sensor `i` for a target at `x`: the planar azimuth's
    /// ([`PlanarAzimuth::offset_jacobian`]) or, in a geodetic field, the geodetic one.
    #[inline(always)]
    pub fn jacobian(&self, i: usize, x: &Vector2<f64>) -> (f64, f64) {
        self.jacobian_at(i, x.x, x.y)
    }

    /// `H` of row `i` at `(x, y)` ([`SensorTable::jacobian`] without the point type).
    #[inline(always)]
    pub fn jacobian_at(&self, i: usize, x: f64, y: f64) -> (f64, f64) {
        match &self.geo {
            None => PlanarAzimuth::offset_jacobian::<false>(x - self.x[i], y - self.y[i]),
            Some(rows) => rows[i].jacobian(x, y),
        }
    }

    /// The residual `wrap(z − β − h_i(x, y))` and `H_i` of a measurement `trig = (sin z,
    /// cos z)` of row `i` at the bias `rot = (cos β, sin β)`: the planar azimuth's
    /// ([`PlanarAzimuth::evaluate`]) or, in a geodetic field, the geodetic one
    /// ([`GeodeticAzimuth::evaluate`], math.md §13). The branch is the same for every
    /// row of an estimate, so it costs the kernels nothing measurable (docs/performance.md,
    /// "Motion models").
    #[inline(always)]
    pub fn evaluate<const F: bool>(
        &self,
        i: usize,
        trig: (f64, f64),
        rot: (f64, f64),
        x: f64,
        y: f64,
    ) -> Evaluation {
        match &self.geo {
            None => {
                let row = AzimuthRow {
                    x: self.x[i],
                    y: self.y[i],
                    w: self.w[i],
                    cb: rot.0,
                    sb: rot.1,
                };
                PlanarAzimuth::evaluate::<F>(&row, trig, x, y)
            }
            Some(rows) => {
                let row = GeodeticRow {
                    enu: rows[i],
                    w: self.w[i],
                    cb: rot.0,
                    sb: rot.1,
                };
                GeodeticAzimuth::evaluate::<F>(&row, trig, x, y)
            }
        }
    }

    /// The model's azimuth `h_i(x, y)` of a target at `(x, y)` from row `i`: the planar
    /// `atan2(Δx, Δy)` or the geodetic one (math.md §13).
    #[inline(always)]
    pub fn azimuth(&self, i: usize, x: f64, y: f64) -> f64 {
        match &self.geo {
            None => (x - self.x[i]).atan2(y - self.y[i]),
            Some(rows) => rows[i].azimuth(x, y),
        }
    }

    /// The frame's unit direction at row `i`'s position of the azimuth `(sin α, cos α)`:
    /// `(sin α, cos α)` itself on a plane, `J⁻¹ (sin α, cos α)` normalised in a geodetic
    /// field (math.md §13).
    #[inline(always)]
    pub fn direction(&self, i: usize, s: f64, c: f64) -> Vector2<f64> {
        match &self.geo {
            None => Vector2::new(s, c),
            Some(rows) => rows[i].direction(s, c),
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
        let (hx, hy) = self.jacobian(i, x);
        Vector2::new(self.w[i] * hx, self.w[i] * hy)
    }
}

//! A test-only second measurement model that proves the seam of [`MeasurementModel`]: the
//! planar azimuth measured in a frame whose north is turned clockwise by `α`,
//! `h(x) = atan2(Δx', Δy')` with `(Δx', Δy') = R(α) (Δx, Δy)`,
//! `R(α) = [[cos α, −sin α], [sin α, cos α]]`, so that `h = θ − α`. Its arithmetic is its
//! own (the offset turned into the frame, the Jacobian turned back, `H = H' R`), so an
//! estimate with it on azimuths turned by `−α` equals the planar one only if the kernels
//! reach the measurement through the trait alone.

use super::Point;
use super::azimuth::PlanarAzimuth;
use super::series::residual;
use super::{Evaluation, MeasurementModel};
use crate::sensor::Sensor;

/// The azimuth in a frame turned clockwise by `alpha_rad` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RotatedAzimuth {
    /// `α`, radians.
    pub alpha_rad: f64,
}

/// A sensor of [`RotatedAzimuth`]: position, weight, `(cos β, sin β)` and `(cos α, sin α)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RotatedRow {
    x: f64,
    y: f64,
    w: f64,
    cb: f64,
    sb: f64,
    ca: f64,
    sa: f64,
}

impl RotatedRow {
    /// `R(α) (dx, dy)`: the offset in the turned frame.
    fn in_frame(&self, dx: f64, dy: f64) -> (f64, f64) {
        (self.ca * dx - self.sa * dy, self.sa * dx + self.ca * dy)
    }

    /// `vᵀ R(α)` as a row: a gradient in the frame back in world coordinates (also
    /// `R(α)ᵀ v` for a direction).
    fn out_of_frame(&self, vx: f64, vy: f64) -> (f64, f64) {
        (self.ca * vx + self.sa * vy, -self.sa * vx + self.ca * vy)
    }
}

impl MeasurementModel for RotatedAzimuth {
    type Row = RotatedRow;
    type Obs = (f64, f64);

    fn row(&self, sensor: &Sensor) -> RotatedRow {
        let (sa, ca) = self.alpha_rad.sin_cos();
        RotatedRow {
            x: sensor.position.x,
            y: sensor.position.y,
            w: 1.0 / (sensor.sigma_rad * sensor.sigma_rad),
            cb: 1.0,
            sb: 0.0,
            ca,
            sa,
        }
    }

    fn observe(&self, z: f64) -> (f64, f64) {
        z.sin_cos()
    }

    fn set_bias(row: &mut RotatedRow, bias: f64) {
        (row.sb, row.cb) = bias.sin_cos();
    }

    fn weight(row: &RotatedRow) -> f64 {
        row.w
    }

    fn origin(row: &RotatedRow) -> Point {
        Point::new(row.x, row.y)
    }

    fn evaluate<const F: bool>(row: &RotatedRow, obs: (f64, f64), x: f64, y: f64) -> Evaluation {
        let (dx, dy) = row.in_frame(x - row.x, y - row.y);
        let r = residual::<F>(obs.0, obs.1, (row.cb, row.sb), dx, dy);
        let (gx, gy) = PlanarAzimuth::offset_jacobian::<F>(dx, dy);
        let (hx, hy) = row.out_of_frame(gx, gy);
        Evaluation { r, hx, hy }
    }

    fn jacobian(row: &RotatedRow, x: f64, y: f64) -> (f64, f64) {
        let e = Self::evaluate::<false>(row, (0.0, 1.0), x, y);
        (e.hx, e.hy)
    }

    fn curvature<const F: bool>(hx: f64, hy: f64) -> (f64, f64) {
        // h = θ − α: the Hessian of the world azimuth, in the world Jacobian.
        (2.0 * hx * hy, hy * hy - hx * hx)
    }

    fn direction(row: &RotatedRow, obs: (f64, f64), corrected: bool) -> Point {
        let (sz, cz) = obs;
        let u = if corrected {
            PlanarAzimuth::turned(sz, cz, row.cb, row.sb)
        } else {
            Point::new(sz, cz)
        };
        let (ux, uy) = row.out_of_frame(u.x, u.y);
        Point::new(ux, uy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angle::wrap_pi;

    /// The residual is `wrap(z − β − (θ − α))`, the Jacobian and curvature are the
    /// derivatives of `h` by central differences, and the direction is the world unit
    /// vector of `z − β + α`.
    #[test]
    fn rotated_model_matches_differences() {
        let model = RotatedAzimuth { alpha_rad: 0.7 };
        let mut row = model.row(&Sensor::from_degrees("A", -4.0, 6.0, 0.3, None));
        RotatedAzimuth::set_bias(&mut row, -0.2);
        let h = |x: f64, y: f64| (x + 4.0).atan2(y - 6.0) - 0.7;
        let z = 0.4;
        let obs = model.observe(z);
        let d = 1e-6;
        for (x, y) in [(10.0, 4.0), (-7.0, 1.5), (2.5, -9.0)] {
            let e = RotatedAzimuth::evaluate::<false>(&row, obs, x, y);
            assert!((e.r - wrap_pi(z + 0.2 - h(x, y))).abs() < 1e-12);
            let fx = (h(x + d, y) - h(x - d, y)) / (2.0 * d);
            let fy = (h(x, y + d) - h(x, y - d)) / (2.0 * d);
            assert!((e.hx - fx).abs() < 1e-8 && (e.hy - fy).abs() < 1e-8);
            assert_eq!(RotatedAzimuth::jacobian(&row, x, y), (e.hx, e.hy));
            let (q11, q12) = RotatedAzimuth::curvature::<false>(e.hx, e.hy);
            let jx = |x: f64| RotatedAzimuth::jacobian(&row, x, y);
            let jy = |y: f64| RotatedAzimuth::jacobian(&row, x, y);
            assert!((q11 - (jx(x + d).0 - jx(x - d).0) / (2.0 * d)).abs() < 1e-7);
            assert!((q12 - (jx(x + d).1 - jx(x - d).1) / (2.0 * d)).abs() < 1e-7);
            assert!((q11 + (jy(y + d).1 - jy(y - d).1) / (2.0 * d)).abs() < 1e-7);
        }
        let u = RotatedAzimuth::direction(&row, obs, true);
        assert!((u - crate::geometry::unit(z + 0.2 + 0.7)).norm() < 1e-15);
    }
}

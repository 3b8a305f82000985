//! Bearing geometry: azimuths, unit vectors, the bearing Jacobian, triangulation of two
//! bearing lines and the blind-spot test (math.md §1–3).
//!
//! Azimuths are radians, clockwise from north: `θ = atan2(Δx, Δy)`, with unit vector
//! `u(θ) = (sin θ, cos θ)` and derivative `u'(θ) = (cos θ, −sin θ)`.

use nalgebra::{Matrix2, RowVector2, Vector2};

/// A point or displacement in the plane, in the user's length unit (the paper uses km).
pub type Point = Vector2<f64>;

/// Azimuth in radians of `target` seen from `sensor`: `θ = atan2(Δx, Δy)`, clockwise from north.
#[inline]
pub fn azimuth(sensor: &Point, target: &Point) -> f64 {
    let d = target - sensor;
    d.x.atan2(d.y)
}

/// Unit vector along azimuth `theta_rad`: `u(θ) = (sin θ, cos θ)`.
#[inline]
pub(crate) fn unit(theta_rad: f64) -> Point {
    let (s, c) = theta_rad.sin_cos();
    Point::new(s, c)
}

/// Derivative of [`unit()`]: `u'(θ) = (cos θ, −sin θ)`, the unit normal to the bearing line
/// (`u'` is `u` turned 90° clockwise).
#[cfg(test)] // the tests' form of the normal; the code takes it from the measurement model
#[inline]
pub(crate) fn unit_derivative(theta_rad: f64) -> Point {
    let (s, c) = theta_rad.sin_cos();
    Point::new(c, -s)
}

/// The 2-D cross product `a.x·b.y − a.y·b.x`.
#[inline]
pub(crate) fn cross(a: &Point, b: &Point) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Bearing Jacobian `H = ∂h/∂x = (Δy, −Δx) / r²` (radians per length unit) of the azimuth
/// from `sensor` to `target`; equal to `u'(θ)ᵀ / r`.
#[inline]
pub fn bearing_jacobian(sensor: &Point, target: &Point) -> RowVector2<f64> {
    let (hx, hy) = offset_jacobian(target.x - sensor.x, target.y - sensor.y);
    RowVector2::new(hx, hy)
}

/// The bearing Jacobian `(Δy, −Δx) / r²` from the offset `(Δx, Δy)` of the target from the
/// sensor, `r² = Δx² + Δy²`: the planar azimuth model's
/// ([`PlanarAzimuth::offset_jacobian`](crate::measurement_model::PlanarAzimuth::offset_jacobian),
/// without fused multiply–add).
#[inline(always)]
pub(crate) fn offset_jacobian(dx: f64, dy: f64) -> (f64, f64) {
    crate::measurement_model::PlanarAzimuth::offset_jacobian::<false>(dx, dy)
}

/// Whether `target` is at `sensor`'s own position to rounding, `|target − sensor| ≤
/// 1e-9 · (1 + |sensor|)`: there the bearing is undefined, and every part of passreg (the
/// bound, the simulation, the maps, the estimates' checks) leaves that pair out.
#[inline]
pub(crate) fn at_position(sensor: &Point, target: &Point) -> bool {
    (target - sensor).norm() <= 1e-9 * (1.0 + sensor.norm())
}

/// Folds the difference of two azimuths to the crossing angle of their lines in [0, π/2]:
/// `γ = asin |sin(θ_b − θ_a)|`.
#[inline]
pub fn crossing_angle(theta_a_rad: f64, theta_b_rad: f64) -> f64 {
    (theta_b_rad - theta_a_rad).sin().abs().min(1.0).asin()
}

/// The intersection of two bearing lines `s_a + r_a u(θ_a) = s_b + r_b u(θ_b)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangulation {
    /// The intersection point `T`.
    pub point: Point,
    /// Signed range along the first line: `T = s_a + r_a u(θ_a)`. Negative when the
    /// lines meet behind sensor a.
    pub range_a: f64,
    /// Signed range along the second line: `T = s_b + r_b u(θ_b)`.
    pub range_b: f64,
    /// `sin(θ_a − θ_b)`, the determinant of the 2×2 system; its magnitude is the
    /// conditioning of the triangulation.
    pub sin_crossing: f64,
}

impl Triangulation {
    /// The crossing angle `γ = asin |sin(θ_a − θ_b)|` in radians, in [0, π/2].
    #[inline]
    pub fn crossing_angle_rad(&self) -> f64 {
        self.sin_crossing.abs().min(1.0).asin()
    }
}

/// Smallest `|sin(θ_a − θ_b)|` for which two bearing lines are treated as intersecting;
/// below it the 2×2 system is singular for all practical purposes.
pub(crate) const SINGULAR_SIN: f64 = 1e-12;

/// Triangulates the bearing lines from `sensor_a` along `theta_a_rad` and from `sensor_b`
/// along `theta_b_rad`.
///
/// With `d = s_b − s_a` and `D = u(θ_a) × u(θ_b) = sin(θ_a − θ_b)`, the signed ranges are
/// `r_a = (d × u(θ_b)) / D` and `r_b = (d × u(θ_a)) / D`. Returns `None` when the system is
/// singular (`|D| < SINGULAR_SIN`: parallel lines) or the sensors coincide.
pub fn triangulate(
    sensor_a: &Point,
    theta_a_rad: f64,
    sensor_b: &Point,
    theta_b_rad: f64,
) -> Option<Triangulation> {
    triangulate_units(sensor_a, &unit(theta_a_rad), sensor_b, &unit(theta_b_rad))
}

/// [`triangulate`] with the bearings given by their unit vectors `ua = u(θ_a)`,
/// `ub = u(θ_b)` (for callers that already hold the sines and cosines).
pub(crate) fn triangulate_units(
    sensor_a: &Point,
    ua: &Point,
    sensor_b: &Point,
    ub: &Point,
) -> Option<Triangulation> {
    let det = cross(ua, ub);
    let d = sensor_b - sensor_a;
    if det.abs() < SINGULAR_SIN || !det.is_finite() || d.norm_squared() == 0.0 {
        return None;
    }
    let range_a = cross(&d, ub) / det;
    let range_b = cross(&d, ua) / det;
    Some(Triangulation {
        point: sensor_a + ua * range_a,
        range_a,
        range_b,
        sin_crossing: det,
    })
}

/// Why a pair of bearing lines cannot give a reference point at a scan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlindSpot {
    /// The 2×2 system is singular: the bearing lines are parallel.
    Singular,
    /// The lines meet behind one of the sensors (`r_a ≤ 0` or `r_b ≤ 0`): the paper's
    /// "imaginary range".
    BehindSensor,
    /// The lines cross at less than `γ_min`.
    Shallow,
}

/// Classifies a pair of bearing lines: `Ok` with the triangulation when the pair is usable,
/// otherwise the kind of blind spot (math.md §3). The blind spot is the band around the
/// whole line through the two sensors, not only the segment between them.
pub fn classify_pair(
    sensor_a: &Point,
    theta_a_rad: f64,
    sensor_b: &Point,
    theta_b_rad: f64,
    min_crossing_rad: f64,
) -> Result<Triangulation, BlindSpot> {
    let t = triangulate(sensor_a, theta_a_rad, sensor_b, theta_b_rad).ok_or(BlindSpot::Singular)?;
    if t.range_a <= 0.0 || t.range_b <= 0.0 {
        return Err(BlindSpot::BehindSensor);
    }
    if t.crossing_angle_rad() < min_crossing_rad {
        return Err(BlindSpot::Shallow);
    }
    Ok(t)
}

/// Jacobian `G = ∂T/∂(θ_a, θ_b)` of the triangulated point (length unit per radian).
///
/// `T` satisfies `u'(θ_a)·(T − s_a) = 0` and `u'(θ_b)·(T − s_b) = 0`. Differentiating, with
/// `u'' = −u`, gives `N ∂T/∂θ_a = (r_a, 0)ᵀ` and `N ∂T/∂θ_b = (0, r_b)ᵀ` where
/// `N = [u'(θ_a)ᵀ; u'(θ_b)ᵀ]`, so `G = N⁻¹ diag(r_a, r_b)`.
#[cfg(test)] // the angle form, checked against finite differences; the code uses the normals
pub(crate) fn triangulation_jacobian(
    t: &Triangulation,
    theta_a_rad: f64,
    theta_b_rad: f64,
) -> Matrix2<f64> {
    triangulation_jacobian_normals(
        t,
        &unit_derivative(theta_a_rad),
        &unit_derivative(theta_b_rad),
    )
}

/// [`triangulation_jacobian`] with the bearings given by their normals
/// `na = u'(θ_a)`, `nb = u'(θ_b)`.
pub(crate) fn triangulation_jacobian_normals(
    t: &Triangulation,
    na: &Point,
    nb: &Point,
) -> Matrix2<f64> {
    let n = Matrix2::new(na.x, na.y, nb.x, nb.y);
    // det N = na × nb = sin(θ_a − θ_b) as well; invert by hand (2×2).
    let det = n.m11 * n.m22 - n.m12 * n.m21;
    let n_inv = Matrix2::new(n.m22, -n.m12, -n.m21, n.m11) / det;
    n_inv * Matrix2::new(t.range_a, 0.0, 0.0, t.range_b)
}

/// Covariance of the triangulated point, `P_T = G diag(σ_a², σ_b²) Gᵀ`, for bearing noise
/// standard deviations `sigma_a_rad`, `sigma_b_rad` (math.md §3).
#[cfg(test)] // the angle form, checked against finite differences; the code uses the normals
pub(crate) fn triangulation_covariance(
    t: &Triangulation,
    theta_a_rad: f64,
    theta_b_rad: f64,
    sigma_a_rad: f64,
    sigma_b_rad: f64,
) -> Matrix2<f64> {
    triangulation_covariance_normals(
        t,
        &unit_derivative(theta_a_rad),
        &unit_derivative(theta_b_rad),
        sigma_a_rad,
        sigma_b_rad,
    )
}

/// [`triangulation_covariance`] with the bearings given by their normals
/// `na = u'(θ_a)`, `nb = u'(θ_b)`.
pub(crate) fn triangulation_covariance_normals(
    t: &Triangulation,
    na: &Point,
    nb: &Point,
    sigma_a_rad: f64,
    sigma_b_rad: f64,
) -> Matrix2<f64> {
    let g = triangulation_jacobian_normals(t, na, nb);
    let s = Matrix2::new(
        sigma_a_rad * sigma_a_rad,
        0.0,
        0.0,
        sigma_b_rad * sigma_b_rad,
    );
    let p = g * s * g.transpose();
    // Symmetrise exactly.
    (p + p.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angle::deg_to_rad;
    use approx::assert_abs_diff_eq;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn azimuth_is_clockwise_from_north() {
        let o = p(0.0, 0.0);
        assert_abs_diff_eq!(azimuth(&o, &p(0.0, 1.0)), 0.0);
        assert_abs_diff_eq!(azimuth(&o, &p(1.0, 0.0)), deg_to_rad(90.0));
        assert_abs_diff_eq!(azimuth(&o, &p(0.0, -1.0)), deg_to_rad(180.0));
        assert_abs_diff_eq!(azimuth(&o, &p(-1.0, 0.0)), deg_to_rad(-90.0));
        assert_abs_diff_eq!(azimuth(&o, &p(1.0, 1.0)), deg_to_rad(45.0), epsilon = 1e-15);
        // The unit vector points back at the target.
        let t = p(3.0, -4.0);
        assert_abs_diff_eq!(unit(azimuth(&o, &t)) * 5.0, t, epsilon = 1e-12);
    }

    #[test]
    fn unit_derivative_matches_finite_difference() {
        for &th in &[0.0, 0.4, 2.0, -2.9] {
            let h = 1e-6;
            let fd = (unit(th + h) - unit(th - h)) / (2.0 * h);
            assert_abs_diff_eq!(unit_derivative(th), fd, epsilon = 1e-9);
            assert_abs_diff_eq!(unit_derivative(th).dot(&unit(th)), 0.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn bearing_jacobian_matches_finite_difference() {
        let s = p(300.0, -200.0);
        for t in [p(130.0, 25.0), p(-50.0, -300.0), p(301.0, 500.0)] {
            let h = 1e-5;
            let jx = (azimuth(&s, &(t + p(h, 0.0))) - azimuth(&s, &(t - p(h, 0.0)))) / (2.0 * h);
            let jy = (azimuth(&s, &(t + p(0.0, h))) - azimuth(&s, &(t - p(0.0, h)))) / (2.0 * h);
            let jac = bearing_jacobian(&s, &t);
            assert_abs_diff_eq!(jac[0], jx, epsilon = 1e-9);
            assert_abs_diff_eq!(jac[1], jy, epsilon = 1e-9);
            // Right inverse (math.md §1): H·H^{-R} = 1 for H^{-R} = r u'(θ) = (Δy, −Δx).
            let hr = unit_derivative(azimuth(&s, &t)) * (t - s).norm();
            assert_abs_diff_eq!((jac * hr)[0], 1.0, epsilon = 1e-12);
            assert_abs_diff_eq!(hr, p(t.y - s.y, s.x - t.x), epsilon = 1e-9);
        }
    }

    #[test]
    fn triangulates_hand_worked_case() {
        // Sensor a at the origin looks north-east (45°), sensor b at (10, 0) looks
        // north-west (−45°): the lines meet at (5, 5), ranges 5√2 each, crossing 90°.
        let a = p(0.0, 0.0);
        let b = p(10.0, 0.0);
        let t = triangulate(&a, deg_to_rad(45.0), &b, deg_to_rad(-45.0)).unwrap();
        assert_abs_diff_eq!(t.point, p(5.0, 5.0), epsilon = 1e-12);
        assert_abs_diff_eq!(t.range_a, 50f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(t.range_b, 50f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(t.crossing_angle_rad(), deg_to_rad(90.0), epsilon = 1e-12);
        // Swapping the sensors gives the same point.
        let u = triangulate(&b, deg_to_rad(-45.0), &a, deg_to_rad(45.0)).unwrap();
        assert_abs_diff_eq!(u.point, t.point, epsilon = 1e-12);
    }

    #[test]
    fn triangulation_recovers_true_point() {
        let a = p(300.0, -200.0);
        let b = p(80.0, 75.0);
        let x = p(130.0 + 150.0 * (0.06f64 * 20.0).sin(), 30.0 - 100.0);
        let t = triangulate(&a, azimuth(&a, &x), &b, azimuth(&b, &x)).unwrap();
        assert_abs_diff_eq!(t.point, x, epsilon = 1e-9);
        assert_abs_diff_eq!(t.range_a, (x - a).norm(), epsilon = 1e-9);
        assert_abs_diff_eq!(t.range_b, (x - b).norm(), epsilon = 1e-9);
    }

    #[test]
    fn lines_meeting_behind_a_sensor_have_negative_range() {
        // a at origin looks north, b at (10, 0) looks south-west: the lines meet at (0, -10).
        let a = p(0.0, 0.0);
        let b = p(10.0, 0.0);
        let t = triangulate(&a, 0.0, &b, deg_to_rad(-135.0)).unwrap();
        assert_abs_diff_eq!(t.point, p(0.0, -10.0), epsilon = 1e-12);
        assert!(t.range_a < 0.0 && t.range_b > 0.0);
        assert_eq!(
            classify_pair(&a, 0.0, &b, deg_to_rad(-135.0), deg_to_rad(10.0)),
            Err(BlindSpot::BehindSensor)
        );
    }

    #[test]
    fn blind_spot_classification() {
        let a = p(0.0, 0.0);
        let b = p(10.0, 0.0);
        // Parallel lines.
        assert_eq!(
            classify_pair(&a, 0.3, &b, 0.3, 0.1),
            Err(BlindSpot::Singular)
        );
        // A target far out along the baseline beyond b: crossing angle small.
        let x = p(100.0, 3.0);
        let (ta, tb) = (azimuth(&a, &x), azimuth(&b, &x));
        assert!(crossing_angle(ta, tb) < deg_to_rad(10.0));
        assert_eq!(
            classify_pair(&a, ta, &b, tb, deg_to_rad(10.0)),
            Err(BlindSpot::Shallow)
        );
        assert!(classify_pair(&a, ta, &b, tb, deg_to_rad(0.1)).is_ok());
        // Coincident sensors.
        assert!(triangulate(&a, 0.1, &a, 0.5).is_none());
    }

    #[test]
    fn crossing_angle_folds_to_quarter_turn() {
        assert_abs_diff_eq!(
            crossing_angle(0.0, deg_to_rad(170.0)),
            deg_to_rad(10.0),
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(
            crossing_angle(0.0, deg_to_rad(-100.0)),
            deg_to_rad(80.0),
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(
            crossing_angle(deg_to_rad(350.0), deg_to_rad(20.0)),
            deg_to_rad(30.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn triangulation_jacobian_matches_finite_difference() {
        let a = p(300.0, -200.0);
        let b = p(0.0, -200.0);
        let x = p(120.0, -20.0);
        let (ta, tb) = (azimuth(&a, &x), azimuth(&b, &x));
        let t = triangulate(&a, ta, &b, tb).unwrap();
        let g = triangulation_jacobian(&t, ta, tb);
        let h = 1e-7;
        let da = (triangulate(&a, ta + h, &b, tb).unwrap().point
            - triangulate(&a, ta - h, &b, tb).unwrap().point)
            / (2.0 * h);
        let db = (triangulate(&a, ta, &b, tb + h).unwrap().point
            - triangulate(&a, ta, &b, tb - h).unwrap().point)
            / (2.0 * h);
        assert_abs_diff_eq!(g.column(0).into_owned(), da, epsilon = 1e-4);
        assert_abs_diff_eq!(g.column(1).into_owned(), db, epsilon = 1e-4);
        let pt = triangulation_covariance(&t, ta, tb, 0.01, 0.02);
        assert_eq!(pt, pt.transpose());
        assert!(pt.determinant() > 0.0 && pt.m11 > 0.0);
    }
}

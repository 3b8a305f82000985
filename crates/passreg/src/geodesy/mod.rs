//! Positions on the Earth (math.md §13): the WGS-84 ellipsoid, the local frame of a field
//! and the azimuth of a target in a sensor's east-north-up frame.
//!
//! A field given by latitude and longitude is solved in one local frame: the plane tangent
//! to the ellipsoid at the field's centre `C`, with `x` east and `y` north, in kilometres.
//! A point `(x, y)` of the frame stands for the point of the ellipsoid that projects onto
//! it along the centre's normal `U₀`:
//!
//! ```text
//! T(x, y) = C + x E₀ + y N₀ + u(x, y) U₀,   (T_X² + T_Y²)/a² + T_Z²/b² = 1
//! ```
//!
//! (`u` is the root of a quadratic, one square root). The measurement of a sensor at `S`
//! (latitude `φ_s`, longitude `λ_s`) is the azimuth of `T − S` in its own east-north-up
//! frame, clockwise from true north: `h = atan2(E_s·(T − S), N_s·(T − S))`. Both
//! components are affine in `(x, y, u)`, so a sensor is eight numbers ([`EnuRow`]).
//! The sensor's height does not enter: it moves `S` along `U_s`, orthogonal to `E_s` and
//! `N_s`.
//!
//! That is the azimuth of the normal section through the target; the geodesic's differs from
//! it by `δ = p₂ e n − p₃ e (e² + n²)` to 1e-8 rad within [`EnuRow::series_range_km`]
//! (math.md §13), and the row's [`EnuRow::azimuth`] is `atan2(e, n) − δ`.

use nalgebra::{Vector2, Vector3};

/// A point of the local frame, km east and north of the field's centre.
pub type Local = Vector2<f64>;

type V3 = Vector3<f64>;

/// WGS-84 semi-major axis, km.
pub const WGS84_A_KM: f64 = 6378.137;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// The square of the first eccentricity, `e² = f (2 − f)`.
const E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// The square of the second eccentricity, `e'² = e²/(1 − e²)`.
const EP2: f64 = E2 / (1.0 - E2);

/// The series of `δ = ENU − geodesic azimuth` at a sensor of latitude `lat_deg`:
/// `(p₂, p₃, R)` with `δ = p₂ e n − p₃ e (e² + n²)`, `p₂ = η² (1 + η²/2)/(6 N²)`,
/// `p₃ = e'² sin φ cos φ/(24 N³)` (`η² = e'² cos² φ`, `N` the prime vertical radius), and the
/// range `R` (km) within which it is Karney's to 1.1e-8 rad (test
/// `geodesic_series_error_against_karney`):
/// `R = 460 km (1.05/(cos² φ + 0.05))^(1/3.5)`, at most 1000 km (fitted to the error's
/// growth, about as `s^3.5` and `cos² φ`; math.md §13).
fn geodesic_series(lat_deg: f64) -> ([f64; 2], f64) {
    let (sp, cp) = lat_deg.to_radians().sin_cos();
    let n = WGS84_A_KM / (1.0 - E2 * sp * sp).sqrt();
    let eta2 = EP2 * cp * cp;
    let p2 = eta2 * (1.0 + 0.5 * eta2) / (6.0 * n * n);
    let p3 = EP2 * sp * cp / (24.0 * n * n * n);
    let range = (460.0 * (1.05 / (cp * cp + 0.05)).powf(1.0 / 3.5)).min(1000.0);
    ([p2, p3], range)
}

/// A position on the WGS-84 ellipsoid as a file gives it: degrees, and the height in metres
/// when given (it does not enter the azimuth, see the [module](self) docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoPoint {
    /// Geodetic latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Height above the ellipsoid, metres (`alt_m`), when given.
    pub alt_m: Option<f64>,
}

impl GeoPoint {
    /// A point at latitude `lat_deg`, longitude `lon_deg`, without height.
    pub fn new(lat_deg: f64, lon_deg: f64) -> Self {
        GeoPoint {
            lat_deg,
            lon_deg,
            alt_m: None,
        }
    }
}

/// Earth-centred, earth-fixed coordinates (km) of a point on the ellipsoid:
/// `N = a/√(1 − e² sin²φ)`, `(N cos φ cos λ, N cos φ sin λ, N (1 − e²) sin φ)`.
pub(crate) fn ecef(lat_deg: f64, lon_deg: f64) -> V3 {
    let (sp, cp) = lat_deg.to_radians().sin_cos();
    let (sl, cl) = lon_deg.to_radians().sin_cos();
    let n = WGS84_A_KM / (1.0 - E2 * sp * sp).sqrt();
    V3::new(n * cp * cl, n * cp * sl, n * (1.0 - E2) * sp)
}

/// The east, north and up unit vectors at latitude `lat_deg`, longitude `lon_deg`.
pub(crate) fn enu_basis(lat_deg: f64, lon_deg: f64) -> [V3; 3] {
    let (sp, cp) = lat_deg.to_radians().sin_cos();
    let (sl, cl) = lon_deg.to_radians().sin_cos();
    [
        V3::new(-sl, cl, 0.0),
        V3::new(-sp * cl, -sp * sl, cp),
        V3::new(cp * cl, cp * sl, sp),
    ]
}

/// `diag(1/a², 1/a², 1/b²) v`: the ellipsoid's quadratic form.
fn q(v: &V3) -> V3 {
    let b = WGS84_A_KM * (1.0 - WGS84_F);
    V3::new(
        v.x / (WGS84_A_KM * WGS84_A_KM),
        v.y / (WGS84_A_KM * WGS84_A_KM),
        v.z / (b * b),
    )
}

/// The constants of `u(x, y)`, the height of the ellipsoid over the frame's plane along
/// `U₀`: the root near 0 of `A u² + 2 B u + c = 0` with `B = b₀ + b_x x + b_y y` and
/// `c = c₀ + 2 (c_x x + c_y y) + q_xx x² + 2 q_xy x y + q_yy y²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    a: f64,
    b0: f64,
    bx: f64,
    by: f64,
    c0: f64,
    cx: f64,
    cy: f64,
    qxx: f64,
    qxy: f64,
    qyy: f64,
}

impl Surface {
    /// `(u, ∂u/∂x, ∂u/∂y)` at `(x, y)`: `u = −c/(B + √(B² − A c))`, and by implicit
    /// differentiation `∂u/∂x = −(u b_x + c_x + q_xx x + q_xy y)/(A u + B)` (and in `y`).
    /// `A u + B = √(B² − A c)`, so both quotients come from one division (the second
    /// division was dropped with the series of issue 18; its share of the speed-up was not
    /// measured apart).
    #[inline(always)]
    pub fn height(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let b = self.b0 + self.bx * x + self.by * y;
        let gx = self.cx + self.qxx * x + self.qxy * y;
        let gy = self.cy + self.qxy * x + self.qyy * y;
        let c = self.c0 + x * (self.cx + gx) + y * (self.cy + gy);
        let root = (b * b - self.a * c).sqrt();
        let t = 1.0 / (root * (b + root));
        let u = -c * root * t;
        let d = -(b + root) * t;
        (u, d * (u * self.bx + gx), d * (u * self.by + gy))
    }
}

/// The local frame of a field: the plane tangent to the ellipsoid at its centre (see the
/// [module](self) docs), km east (`x`) and north (`y`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The centre's latitude, degrees.
    pub lat_deg: f64,
    /// The centre's longitude, degrees.
    pub lon_deg: f64,
    c: V3,
    e0: V3,
    n0: V3,
    u0: V3,
    surface: Surface,
}

impl Frame {
    /// The frame tangent at `lat_deg`, `lon_deg`.
    pub fn about(lat_deg: f64, lon_deg: f64) -> Self {
        let c = ecef(lat_deg, lon_deg);
        let [e0, n0, u0] = enu_basis(lat_deg, lon_deg);
        let surface = Surface {
            a: u0.dot(&q(&u0)),
            b0: u0.dot(&q(&c)),
            bx: u0.dot(&q(&e0)),
            by: u0.dot(&q(&n0)),
            c0: c.dot(&q(&c)) - 1.0,
            cx: c.dot(&q(&e0)),
            cy: c.dot(&q(&n0)),
            qxx: e0.dot(&q(&e0)),
            qxy: e0.dot(&q(&n0)),
            qyy: n0.dot(&q(&n0)),
        };
        Frame {
            lat_deg,
            lon_deg,
            c,
            e0,
            n0,
            u0,
            surface,
        }
    }

    /// The frame of a field of points: tangent at the mean latitude and the mean longitude
    /// (longitudes taken within 180° of the first point's).
    pub fn of_points(points: &[GeoPoint]) -> Option<Self> {
        let first = points.first()?;
        let n = points.len() as f64;
        let lat = points.iter().map(|p| p.lat_deg).sum::<f64>() / n;
        let lon = points
            .iter()
            .map(|p| {
                first.lon_deg
                    + crate::angle::wrap_pi((p.lon_deg - first.lon_deg).to_radians()).to_degrees()
            })
            .sum::<f64>()
            / n;
        Some(Frame::about(lat, lon))
    }

    /// The ellipsoid's height over the frame's plane (see [`Surface`]).
    #[cfg(test)]
    pub(crate) fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The point of the ellipsoid that `p` stands for, ECEF km.
    pub(crate) fn ecef_of(&self, p: &Local) -> V3 {
        let (u, _, _) = self.surface.height(p.x, p.y);
        self.c + p.x * self.e0 + p.y * self.n0 + u * self.u0
    }

    /// The frame's point of `g` (its height dropped: the point of the ellipsoid below it).
    pub fn to_local(&self, g: &GeoPoint) -> Local {
        let d = ecef(g.lat_deg, g.lon_deg) - self.c;
        Local::new(d.dot(&self.e0), d.dot(&self.n0))
    }

    /// Latitude and longitude (degrees) of the point `p` of the frame stands for.
    pub fn to_geodetic(&self, p: &Local) -> (f64, f64) {
        let t = self.ecef_of(p);
        let r = t.x.hypot(t.y);
        // Fixed-point iteration on φ for a point on the ellipsoid (height ≈ 0): converges
        // by a factor e² per step.
        let mut phi = t.z.atan2(r * (1.0 - E2));
        for _ in 0..8 {
            let s = phi.sin();
            let n = WGS84_A_KM / (1.0 - E2 * s * s).sqrt();
            let h = r / phi.cos() - n;
            phi = t.z.atan2(r * (1.0 - E2 * n / (n + h)));
        }
        (phi.to_degrees(), t.y.atan2(t.x).to_degrees())
    }

    /// The map of a displacement of the frame at `p` into the east and north of the
    /// point of the ellipsoid there (km per km, row-major): `M = [E_p, N_p]ᵀ ∂T/∂(x, y)`,
    /// `∂T/∂x = E₀ + ∂u/∂x U₀`. A covariance `C` of the frame is `M C Mᵀ` east/north.
    pub fn east_north_map(&self, p: &Local) -> [f64; 4] {
        let (_, ux, uy) = self.surface.height(p.x, p.y);
        let tx = self.e0 + ux * self.u0;
        let ty = self.n0 + uy * self.u0;
        let (lat, lon) = self.to_geodetic(p);
        let [e, n, _] = enu_basis(lat, lon);
        [e.dot(&tx), e.dot(&ty), n.dot(&tx), n.dot(&ty)]
    }

    /// The east-north-up row of a sensor at `g` (see [`EnuRow`]).
    pub fn enu_row(&self, g: &GeoPoint) -> EnuRow {
        let s = ecef(g.lat_deg, g.lon_deg);
        let [es, ns, _] = enu_basis(g.lat_deg, g.lon_deg);
        let d = self.c - s;
        let mut row = EnuRow {
            e: [
                es.dot(&d),
                es.dot(&self.e0),
                es.dot(&self.n0),
                es.dot(&self.u0),
            ],
            n: [
                ns.dot(&d),
                ns.dot(&self.e0),
                ns.dot(&self.n0),
                ns.dot(&self.u0),
            ],
            surface: self.surface,
            local: self.to_local(g),
            inverse: [1.0, 0.0, 0.0, 1.0],
            series: [0.0, 0.0],
            series_range_km: f64::INFINITY,
        };
        (row.series, row.series_range_km) = geodesic_series(g.lat_deg);
        // The Jacobian of the ENU components at the sensor, inverted: the frame's
        // direction of an azimuth at the sensor.
        let (_, j) = row.components(row.local.x, row.local.y);
        let det = j[0] * j[3] - j[1] * j[2];
        row.inverse = [j[3] / det, -j[1] / det, -j[2] / det, j[0] / det];
        row
    }
}

/// One sensor of a geodetic field: the east and north components of `T(x, y) − S` in its
/// frame, `E_s·(T − S) = e₀ + e₁ x + e₂ y + e₃ u(x, y)` (and `n` alike), the frame's
/// [`Surface`], the sensor's point of the frame, the inverse of the components'
/// Jacobian there (row-major) and the series of the geodesic azimuth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnuRow {
    /// `E_s·(C − S)`, `E_s·E₀`, `E_s·N₀`, `E_s·U₀`.
    pub e: [f64; 4],
    /// `N_s·(C − S)`, `N_s·E₀`, `N_s·N₀`, `N_s·U₀`.
    pub n: [f64; 4],
    /// The frame's surface.
    pub surface: Surface,
    /// The sensor's point of the frame.
    pub local: Local,
    /// `J⁻¹` at the sensor, `J = ∂(east, north)/∂(x, y)`, row-major.
    pub inverse: [f64; 4],
    /// `(p₂, p₃)` of the geodesic's difference from the ENU azimuth,
    /// `δ = p₂ e n − p₃ e (e² + n²)` (rad/km², rad/km³; zero for a planar sensor).
    pub series: [f64; 2],
    /// The range (km, in `(e, n)`) within which `atan2(e, n) − δ` is Karney's geodesic
    /// azimuth to 1.1e-8 rad (math.md §13); infinite for a planar sensor.
    pub series_range_km: f64,
}

impl EnuRow {
    /// The row of a planar sensor at `s`: `(east, north) = (x − s_x, y − s_y)`, a flat
    /// surface (`u = 0`).
    pub fn planar(s: Local) -> Self {
        EnuRow {
            e: [-s.x, 1.0, 0.0, 0.0],
            n: [-s.y, 0.0, 1.0, 0.0],
            surface: Surface {
                a: 0.0,
                b0: 1.0,
                bx: 0.0,
                by: 0.0,
                c0: 0.0,
                cx: 0.0,
                cy: 0.0,
                qxx: 0.0,
                qxy: 0.0,
                qyy: 0.0,
            },
            local: s,
            inverse: [1.0, 0.0, 0.0, 1.0],
            series: [0.0, 0.0],
            series_range_km: f64::INFINITY,
        }
    }

    /// `(east, north)` of `T(x, y) − S` in the sensor's frame and their Jacobian
    /// `[∂e/∂x, ∂e/∂y, ∂n/∂x, ∂n/∂y]`.
    #[inline(always)]
    pub fn components(&self, x: f64, y: f64) -> ((f64, f64), [f64; 4]) {
        let (u, ux, uy) = self.surface.height(x, y);
        let (e, n) = (&self.e, &self.n);
        let east = e[0] + e[1] * x + e[2] * y + e[3] * u;
        let north = n[0] + n[1] * x + n[2] * y + n[3] * u;
        (
            (east, north),
            [
                e[1] + e[3] * ux,
                e[2] + e[3] * uy,
                n[1] + n[3] * ux,
                n[2] + n[3] * uy,
            ],
        )
    }

    /// The ENU azimuth `atan2(east, north)` (radians, clockwise from true north) of the
    /// point `(x, y)` of the frame, seen from the sensor: the normal section's.
    pub fn enu_azimuth(&self, x: f64, y: f64) -> f64 {
        let ((e, n), _) = self.components(x, y);
        e.atan2(n)
    }

    /// `δ = p₂ e n − p₃ e (e² + n²)`, the ENU azimuth less the geodesic one, and the pair
    /// that turns the ENU azimuth's gradient into the geodesic one's: `(e + ∂δ/∂n ρ,
    /// n − ∂δ/∂e ρ)` with `ρ = e² + n²`, so that `H = (n' ∇e − e' ∇n)/ρ`.
    #[inline(always)]
    pub fn series_at(&self, e: f64, n: f64) -> (f64, f64, f64) {
        let [p2, p3] = self.series;
        let rho = e * e + n * n;
        let delta = e * (p2 * n - p3 * rho);
        let de = p2 * n - p3 * (rho + 2.0 * e * e);
        let dn = e * (p2 - 2.0 * p3 * n);
        (delta, e + dn * rho, n - de * rho)
    }

    /// The geodesic azimuth (radians, clockwise from true north) of the point `(x, y)` of
    /// the frame, seen from the sensor: `atan2(e, n) − δ`, Karney's to
    /// 1.1e-8 rad (math.md §13) within [`EnuRow::series_range_km`].
    pub fn azimuth(&self, x: f64, y: f64) -> f64 {
        let ((e, n), _) = self.components(x, y);
        e.atan2(n) - self.series_at(e, n).0
    }

    /// Whether the point `(x, y)` lies beyond [`EnuRow::series_range_km`] from the sensor.
    pub fn beyond_series(&self, x: f64, y: f64) -> bool {
        let ((e, n), _) = self.components(x, y);
        e * e + n * n > self.series_range_km * self.series_range_km
    }

    /// The gradient of [`EnuRow::azimuth`] at `(x, y)`: `H = (n' ∇e − e' ∇n)/(e² + n²)`
    /// with `(e', n')` of [`EnuRow::series_at`].
    #[inline(always)]
    pub fn jacobian(&self, x: f64, y: f64) -> (f64, f64) {
        let ((e, n), j) = self.components(x, y);
        let (_, e1, n1) = self.series_at(e, n);
        let inv = 1.0 / (e * e + n * n);
        ((n1 * j[0] - e1 * j[2]) * inv, (n1 * j[1] - e1 * j[3]) * inv)
    }

    /// The frame's unit direction of the azimuth `(sin α, cos α)` at the sensor.
    #[inline(always)]
    pub fn direction(&self, s: f64, c: f64) -> Local {
        let m = &self.inverse;
        let d = Local::new(m[0] * s + m[1] * c, m[2] * s + m[3] * c);
        d / d.norm()
    }
}

#[cfg(test)]
mod tests;

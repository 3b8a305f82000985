//! Angle conventions: degrees at the edges, radians inside.
//!
//! Every azimuth in passreg is measured **clockwise from north** (+y), so that
//! `θ = atan2(Δx, Δy)`. Files, flags and reports use degrees; every computation
//! uses radians. Residuals are always wrapped to (−π, π] with [`wrap_pi`].

use std::f64::consts::{PI, TAU};

/// Converts degrees to radians.
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// Converts radians to degrees.
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Wraps an angle in radians to the half-open interval (−π, π].
///
/// `wrap_pi(a) = a − 2π·⌈(a − π) / 2π⌉`, computed so that values already in range are
/// returned unchanged (bit for bit) and the result never equals −π.
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut w = a - TAU * ((a + PI) / TAU).floor();
    // `w` is now in [−π, π) up to rounding; move the lower end to +π.
    if w <= -PI {
        w += TAU;
    } else if w > PI {
        w -= TAU;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn wrap_keeps_values_in_range() {
        for &a in &[0.0, 1.0, -1.0, PI, -PI + 1e-12, 3.0] {
            assert_eq!(wrap_pi(a), a);
        }
    }

    #[test]
    fn wrap_maps_minus_pi_to_pi() {
        assert_eq!(wrap_pi(-PI), PI);
        assert_abs_diff_eq!(wrap_pi(3.0 * PI), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_pi(-3.0 * PI), PI, epsilon = 1e-12);
    }

    #[test]
    fn wrap_reduces_large_angles() {
        for k in -5..=5 {
            let a = 0.3 + f64::from(k) * TAU;
            assert_abs_diff_eq!(wrap_pi(a), 0.3, epsilon = 1e-12);
        }
        assert_abs_diff_eq!(
            wrap_pi(deg_to_rad(359.0)),
            deg_to_rad(-1.0),
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(
            wrap_pi(deg_to_rad(-181.0)),
            deg_to_rad(179.0),
            epsilon = 1e-12
        );
    }

    #[test]
    fn degree_round_trip() {
        assert_abs_diff_eq!(rad_to_deg(deg_to_rad(-7.25)), -7.25, epsilon = 1e-12);
        assert_abs_diff_eq!(deg_to_rad(180.0), PI, epsilon = 1e-15);
    }
}

//! The position layer: the error ellipse of a target at each point.
//!
//! A target at `x` seen once by every sensor `i` (bearing Jacobian `H_i`, noise `σ_i`) whose
//! bias is known, or has a Gaussian prior of std `s_i`, is located with the covariance
//!
//! ```text
//! P(x) = ( Σ_i H_iᵀ H_i / (σ_i² + s_i²) )⁻¹
//! ```
//!
//! (`s_i = 0`: biases known). With the prior it is the position block of the inverse of
//! the joint information of `(x, β)`, `[[U, C], [Cᵀ, W + P₀⁻¹]]`: by the Schur complement
//! `U⁻¹ + U⁻¹ C (J_β + P₀⁻¹)⁻¹ Cᵀ U⁻¹`, which is what `estimate --positions` reports for
//! that one unit under the same prior ((`diagnostics::uncertainty::position_covariance`)), and
//! by Woodbury the formula above. A sensor without a prior (`s_i = ∞`) gives nothing.

use super::{Grid, check_sensors, reporting};
use crate::error::Result;
use crate::geometry::Point;
use crate::sensor::Sensor;

/// Semi-major axes of 1σ error ellipses, in the sensors' length unit.
#[derive(Clone, Debug, PartialEq)]
pub struct PositionLayer {
    /// With the biases known.
    pub known: Vec<f64>,
    /// With each bias uncertain at its prior (present when some sensor has one).
    pub with_prior: Option<Vec<f64>>,
}

/// The semi-major axis `√λ_max(P)` of the 1σ ellipse of a target at `x` (module docs) with
/// the prior variances `prior_var[i] = s_i²` (radians², `f64::INFINITY` for none; empty:
/// biases known). NaN when `P` is singular (every line of position parallel, fewer than two
/// sensors off the point).
pub fn semi_major_axis(sensors: &[Sensor], prior_var: &[f64], x: &Point, idx: &[u32]) -> f64 {
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for &i in idx {
        let s = &sensors[i as usize];
        let h = s.bearing_jacobian(x);
        let var = s.sigma_rad * s.sigma_rad + prior_var.get(i as usize).copied().unwrap_or(0.0);
        let w = 1.0 / var;
        a += w * h[0] * h[0];
        b += w * h[0] * h[1];
        c += w * h[1] * h[1];
    }
    // The larger eigenvalue of the inverse is 1 / the smaller eigenvalue of [[a, b], [b, c]],
    // `det / λ_max` (the accurate form: `λ_max = tr/2 + √((a − c)²/4 + b²)`).
    let det = a * c - b * b;
    if !(det.is_finite() && det > 1e-13 * (a + c) * (a + c)) {
        return f64::NAN;
    }
    let largest = 0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let smallest = det / largest;
    (1.0 / smallest).sqrt()
}

/// The position layer of `sensors` over `grid`. `default_prior_std_rad` is the prior std of
/// every sensor without its own ([`Sensor::bias_prior_rad`]).
pub fn position(
    sensors: &[Sensor],
    grid: &Grid,
    default_prior_std_rad: Option<f64>,
) -> Result<PositionLayer> {
    check_sensors(sensors)?;
    let layer = |prior_var: &[f64]| {
        grid.evaluate(
            || Vec::with_capacity(sensors.len()),
            |idx, x| {
                reporting(sensors, &x, idx);
                semi_major_axis(sensors, prior_var, &x, idx)
            },
        )
    };
    let known = layer(&[]);
    let priors: Vec<Option<(f64, f64)>> = sensors
        .iter()
        .map(|s| s.bias_prior_rad(default_prior_std_rad))
        .collect();
    let with_prior = priors.iter().any(Option::is_some).then(|| {
        let var: Vec<f64> = priors
            .iter()
            .map(|p| p.map_or(f64::INFINITY, |(_, s)| s * s))
            .collect();
        layer(&var)
    });
    Ok(PositionLayer { known, with_prior })
}

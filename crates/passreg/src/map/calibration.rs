//! The calibration layer: where one more unit of unknown position helps the biases most.
//!
//! With `J₀` the bias information of a trajectory (every sensor sees every point, math.md
//! §7, plus a prior's `P⁻¹` when there is one, §15) and `J_x` that of one unit at `x` seen by
//! every sensor, the layer is
//!
//! ```text
//! g(x) = λ_min(J₀ + J_x) − λ_min(J₀)      (radians⁻²)
//! ```
//!
//! the gain in the information of the least determined combination of biases. A beacon
//! (a known position) adds `W = diag(1/σ_i²)` wherever it stands, so it needs no map.

use nalgebra::DMatrix;

use super::{Grid, check_sensors, reporting};
use crate::bound::prior_information;
use crate::error::Result;
use crate::information::bias_information;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// The calibration layer.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationLayer {
    /// `g(x)` at each point, radians⁻² (module docs).
    pub gain_per_rad2: Vec<f64>,
    /// `λ_min(J₀)`, radians⁻²: the trajectory's own (0 when it does not determine the
    /// biases).
    pub base_min_eigenvalue_per_rad2: f64,
}

/// The bias information of `truth` for `sensors` (every sensor sees every point, a sensor
/// at a point left out of it), with the prior's `P⁻¹` added.
pub(crate) fn trajectory_information(
    sensors: &[Sensor],
    truth: &Trajectory,
    default_prior_std_rad: Option<f64>,
) -> DMatrix<f64> {
    let mut idx = Vec::new();
    let units: Vec<(crate::geometry::Point, Vec<u32>)> = truth
        .points
        .iter()
        .map(|p| {
            reporting(sensors, &p.position, &mut idx);
            (p.position, idx.clone())
        })
        .collect();
    let mut info = bias_information(sensors, units.iter().map(|(x, s)| (*x, s.as_slice())));
    if let Some(w) = prior_information(sensors, default_prior_std_rad) {
        for (i, w) in w.iter().enumerate() {
            info[(i, i)] += w;
        }
    }
    info
}

/// The smallest eigenvalue of a symmetric matrix.
fn min_eigenvalue(m: &DMatrix<f64>) -> f64 {
    m.clone().symmetric_eigenvalues().min()
}

/// The calibration layer of `sensors` for the trajectory `truth` over `grid` (module docs);
/// `default_prior_std_rad` as in [`crate::bound::BoundOptions::bias_prior_std_rad`].
pub fn calibration(
    sensors: &[Sensor],
    truth: &Trajectory,
    grid: &Grid,
    default_prior_std_rad: Option<f64>,
) -> Result<CalibrationLayer> {
    check_sensors(sensors)?;
    let base = trajectory_information(sensors, truth, default_prior_std_rad);
    let base_min = min_eigenvalue(&base).max(0.0);
    let gain_per_rad2 = grid.evaluate(
        || Vec::with_capacity(sensors.len()),
        |idx, x| {
            reporting(sensors, &x, idx);
            let unit = bias_information(sensors, std::iter::once((x, idx.as_slice())));
            min_eigenvalue(&(&base + unit)).max(0.0) - base_min
        },
    );
    Ok(CalibrationLayer {
        gain_per_rad2,
        base_min_eigenvalue_per_rad2: base_min,
    })
}

//! What a converged exact-ML estimate already holds for the diagnostics (math.md §10.1):
//! at ML's optimum `(x̂(1..K), β̂)` the gradient of the joint cost in every unit's position
//! vanishes, so each `x̂_k` is the unit's position re-fitted at `β̂`, and the solver's
//! reduced information `V − Σ_k C_kᵀ U_k⁻¹ C_k` at those positions is `J_β` there, whose
//! inverse is the estimate's covariance and whose scaled condition number the estimate
//! carries. The analysis takes them instead of re-fitting every unit and forming `J_β`
//! again; `tests.rs` compares it with the re-fit on random geometries.
//!
//! The MLRs' estimates have neither: their positions are their reference points, not the
//! exact-ML positions at their biases, and their covariance is not `J_β⁻¹`. They are
//! re-fitted ([`crate::fit`]), as are exact-ML estimates that did not converge, those with
//! measurements left out by a robust estimate, and units the estimate gave no position.

use nalgebra::DMatrix;

use crate::angle::wrap_pi;
use crate::estimator::{Estimate, MethodDetails};
use crate::fit::{UnitFit, fit_unit};
use crate::geometry::Point;
use crate::measurements::{Measurements, StationTable, Unit};

/// The estimator's own `J_β` at its positions, as the analysis needs it.
pub(super) struct OwnInformation {
    /// The scaled condition number of `J_β` over the estimated sensors.
    pub condition: f64,
    /// `J_β⁻¹` (radians²; `NaN` rows and columns for sensors not estimated).
    pub inverse_rad2: DMatrix<f64>,
}

/// The estimator's own information when `estimate` is a converged exact-ML estimate
/// without a motion model whose every measurement took part (`all_kept`), else `None`.
pub(super) fn own_information(estimate: &Estimate, all_kept: bool) -> Option<OwnInformation> {
    let MethodDetails::Ml(d) = &estimate.details else {
        return None;
    };
    // A scaled condition number is at least 1: an estimate made by hand with default
    // details (0) carries no information of its own.
    let usable = all_kept
        && d.motion.is_none()
        && d.downweighted.is_empty()
        && estimate.termination.is_converged()
        && d.condition_number >= 1.0
        && d.condition_number.is_finite();
    usable.then(|| OwnInformation {
        condition: d.condition_number,
        // Its own curvature's, also where the covariance counts rivals.
        inverse_rad2: d
            .curvature_rad2
            .clone()
            .unwrap_or_else(|| estimate.covariance_rad2.clone()),
    })
}

/// Relative length of the Gauss–Newton correction (over the range of the nearest
/// reporting sensor) beyond which a unit's own position is not taken as converged, and the
/// unit is re-fitted from it instead ([`fit_unit`]). At a converged estimate the correction
/// is of the order of the bias tolerance (1e-11 rad).
pub(super) const MAX_CORRECTION: f64 = 1e-6;

/// Relative length of a Gauss–Newton step (over the range of the nearest reporting sensor)
/// that ends the steps: the bearings then move by about 1e-12 rad or less.
pub(super) const SETTLED: f64 = 1e-12;

/// Most Gauss–Newton steps (one at a converged estimate, as a rule).
pub(super) const MAX_PASSES: usize = 8;

/// Per unit (in unit order), the analysis's position of the unit and whether its residuals
/// were written into `residual_rad` (in the order of the measurements):
///
/// * a unit of two or more bearings with a position of the estimate: that position `x̂`
///   corrected by Gauss–Newton steps at the biases `bias_rad`, `x ← x + U⁻¹ b`
///   (`U = Σ w H Hᵀ`, `b = Σ w r H` at `x`), until a step is at most [`SETTLED`] of the
///   range: the minimiser of the unit's cost to rounding (at a converged estimate `x̂` is
///   off it by about the solver's tolerance, and one step does); the residuals of the last
///   step are `r − H·δ`, exact to `(|δ|/ρ)²`, the cost their weighted sum of squares;
/// * a unit whose steps go beyond [`MAX_CORRECTION`], are not finite or do not settle in
///   [`MAX_PASSES`]: re-fitted from its position ([`fit_unit`]);
/// * a unit without a position: re-fitted from its triangulation, as [`crate::fit`] does.
///
/// `stations` is the station table ([`Measurements::station_table`], math.md §19).
pub(super) fn fits_at_estimate(
    stations: StationTable<'_>,
    measurements: &Measurements,
    bias_rad: &[f64],
    estimate: &Estimate,
    residual_rad: &mut [f64],
) -> (Vec<Option<UnitFit>>, Vec<bool>) {
    let offsets = measurements.offsets();
    let mut settled = vec![false; measurements.n_units()];
    let fits = (0..measurements.n_units())
        .map(|u| {
            let unit = measurements.unit(u);
            let start = estimate.positions[u];
            if let Some(x) = start
                && unit.len() >= 2
                && let Some(fit) = settle(
                    stations,
                    &unit,
                    bias_rad,
                    x,
                    &mut residual_rad[offsets[u]..offsets[u + 1]],
                )
            {
                settled[u] = true;
                return Some(fit);
            }
            fit_unit(stations, &unit, bias_rad, start, None)
        })
        .collect();
    (fits, settled)
}

/// Gauss–Newton steps of `unit` from `x` (see [`fits_at_estimate`]) until one is at most
/// [`SETTLED`] of the range (at most [`MAX_PASSES`]), its residuals written into
/// `residual_rad`; `None` when a step is beyond [`MAX_CORRECTION`], anything is not
/// finite, or it has not settled. `stations`: the station table.
fn settle(
    stations: StationTable<'_>,
    unit: &Unit<'_>,
    bias_rad: &[f64],
    mut x: Point,
    residual_rad: &mut [f64],
) -> Option<UnitFit> {
    for pass in 1..=MAX_PASSES {
        let (mut u, mut b) = ([0.0; 3], Point::zeros());
        let mut nearest = f64::INFINITY;
        let each = unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations);
        for (((&i, &z), &st), r) in each.zip(&mut *residual_rad) {
            let s = stations.get(st as usize);
            let d = x - s.position;
            let rho2 = d.norm_squared();
            nearest = nearest.min(rho2);
            let j = s.bearing_jacobian(&x);
            let h = Point::new(j[0], j[1]);
            let w = 1.0 / (s.sigma_rad * s.sigma_rad);
            *r = wrap_pi(z - bias_rad[i as usize] - s.azimuth_to(&x));
            u[0] += w * h.x * h.x;
            u[1] += w * h.x * h.y;
            u[2] += w * h.y * h.y;
            b += w * *r * h;
        }
        let det = u[0] * u[2] - u[1] * u[1];
        let step = Point::new(u[2] * b.x - u[1] * b.y, u[0] * b.y - u[1] * b.x) / det;
        let len = step.norm();
        let range = nearest.sqrt();
        if !(det > 0.0 && len.is_finite() && len <= MAX_CORRECTION * range) {
            break;
        }
        if len <= SETTLED * range {
            // The last step: residuals to first order, exact to (|δ|/ρ)².
            let mut cost = 0.0;
            for (&st, r) in unit.stations.iter().zip(residual_rad.iter_mut()) {
                let s = stations.get(st as usize);
                let j = s.bearing_jacobian(&x);
                *r -= j[0] * step.x + j[1] * step.y;
                cost += *r * *r / s.sigma_rad.powi(2);
            }
            return Some(UnitFit {
                position: x + step,
                cost,
                iterations: pass,
                converged: true,
            });
        }
        x += step;
    }
    residual_rad.fill(f64::NAN);
    None
}

/// The length of the Gauss–Newton step of `unit` from `x` over the range of its nearest
/// sensor (`NaN` beyond [`MAX_CORRECTION`]): how far `x` is from the unit's minimum.
#[cfg(test)]
pub(super) fn relative_step(
    sensors: &[crate::sensor::Sensor],
    unit: &Unit<'_>,
    bias_rad: &[f64],
    x: Point,
    residual_rad: &mut [f64],
) -> f64 {
    let near = (unit.stations.iter())
        .map(|&i| (x - sensors[i as usize].position).norm())
        .fold(f64::INFINITY, f64::min);
    settle(StationTable::of(sensors), unit, bias_rad, x, residual_rad)
        .map_or(f64::NAN, |f| (f.position - x).norm() / near)
}

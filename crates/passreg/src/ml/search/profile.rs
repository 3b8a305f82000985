//! The cost profile along the least determined combination of biases (math.md §9, "Global
//! start"): whether a searched estimate whose biases are poorly determined may have a rival
//! the search did not reach.
//!
//! With `v` the eigenvector of the biases' covariance of largest eigenvalue `λ`, scaled to
//! a largest component of 1, and `σ_t = |v̂|_∞ √λ` the standard deviation of the step `t`
//! along it, the concentrated cost `c(t) = min_x cost(β̂ + t v, x)` (every unit's position
//! re-fitted at those biases, `crate::fit`, plus the prior's term) rises as `(t/σ_t)²` where
//! the Gaussian approximation holds: 25 χ² units at `5 σ_t`. The profile is read at
//! `±t` for `t = 5 σ_t · 2^k` and at the search's own steps (10–160°), up to 180°, outwards
//! on each side. A point there whose cost is within [`AMBIGUITY_CHI2`] of the estimate's
//! (the cost is nearly flat along `v`: the curvature understates how far the answer may be,
//! and [`widened`] widens the covariance), or that lies lower than a point nearer the
//! estimate by more than [`FALL_CHI2`] (the cost falls again: another basin, whose own
//! minimum may lie off the line, and which the estimator iterates from), is a [`Dip`].
//! Elsewhere a large condition number only says the biases are known unevenly well, which
//! their standard deviations already say.

use super::AMBIGUITY_CHI2;
use crate::estimator::Estimate;
use crate::measurements::Measurements;
use crate::ml::globals::BiasPrior;
use crate::sensor::Sensor;

/// Where the profile comes back within [`AMBIGUITY_CHI2`] of the estimate's cost, or falls
/// again outwards.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Dip {
    /// The step along `v`, degrees of its largest component.
    pub step_deg: f64,
    /// `c(t) − c(0)`, χ² units.
    pub rise: f64,
    /// The lowest `c(t) − c(0)` of the points where the profile falls again outwards (by
    /// more than [`FALL_CHI2`] below a point nearer the estimate), and the biases there
    /// (radians): another basin, not only a flat valley. `None` where it only stays flat.
    pub fall: Option<(f64, Vec<f64>)>,
}

/// How far (χ² units) the profile must fall below its highest point nearer the estimate
/// to count as another basin (rounding and the re-fits' tolerance are far below).
const FALL_CHI2: f64 = 1.0;

/// The smallest multiple of `σ_t` read.
const MIN_SIGMAS: f64 = 5.0;

/// The search's steps along `v` (degrees), read too.
const STEPS_DEG: [f64; 5] = [10.0, 20.0, 40.0, 80.0, 160.0];

/// The concentrated cost at `beta`: every unit's re-fitted cost (from `e`'s positions, its
/// bearings left out excluded) and the prior's term.
fn cost_at(
    sensors: &[Sensor],
    m: &Measurements,
    e: &Estimate,
    beta: &[f64],
    prior: Option<&BiasPrior>,
) -> f64 {
    let keep = (!e.downweighted().is_empty()).then(|| {
        let offsets = m.offsets();
        let mut keep = vec![true; m.len()];
        for d in e.downweighted() {
            if let Some(k) = m.unit(d.unit).sensors.iter().position(|&i| i == d.sensor) {
                keep[offsets[d.unit] + k] = d.weight > 0.0;
            }
        }
        keep
    });
    let fits = crate::fit::refit_positions(sensors, m, beta, Some(&e.positions), keep.as_deref());
    let units: f64 = fits.iter().flatten().map(|f| f.cost).sum();
    units + prior.map_or(0.0, |p| p.cost(beta))
}

/// The lowest point of the profile of `e` beyond `5 σ_t` (module docs) that is within
/// [`AMBIGUITY_CHI2`] of the estimate's cost or below a point nearer the estimate; `None`
/// when the profile rises outwards past it on both sides (or the covariance has no
/// direction).
pub(super) fn dip(
    sensors: &[Sensor],
    m: &Measurements,
    e: &Estimate,
    prior: Option<&BiasPrior>,
) -> Option<Dip> {
    let eig = e.covariance_rad2.clone().symmetric_eigen();
    let k = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(k);
    let scale = v.amax();
    let sigma_t = scale * eig.eigenvalues[k].max(0.0).sqrt();
    if !(scale > 0.0 && sigma_t.is_finite() && sigma_t > 0.0) {
        return None;
    }
    let beta0: Vec<f64> = e.bias_rad.iter().copied().collect();
    let c0 = cost_at(sensors, m, e, &beta0, prior);
    let mut steps: Vec<f64> = (0..)
        .map(|j| MIN_SIGMAS * sigma_t * f64::powi(2.0, j))
        .take_while(|t| *t <= std::f64::consts::PI)
        .chain(STEPS_DEG.iter().map(|d| d.to_radians()))
        .filter(|t| *t >= MIN_SIGMAS * sigma_t)
        .collect();
    steps.sort_by(f64::total_cmp);
    let mut found: Option<Dip> = None;
    let mut fall: Option<(f64, Vec<f64>)> = None;
    for sign in [1.0, -1.0] {
        // This side's profile, outwards.
        let mut previous = f64::NEG_INFINITY;
        for &t in &steps {
            let beta: Vec<f64> = beta0
                .iter()
                .zip(v.iter())
                .map(|(b, vi)| b + sign * t * vi / scale)
                .collect();
            let rise = cost_at(sensors, m, e, &beta, prior) - c0;
            // Within reach of the minimum, or falling again outwards: another basin.
            let falls = rise < previous - FALL_CHI2;
            if falls && fall.as_ref().is_none_or(|(f, _)| rise < *f) {
                fall = Some((rise, beta.clone()));
            }
            if (rise < AMBIGUITY_CHI2 || falls) && found.as_ref().is_none_or(|d| rise < d.rise) {
                found = Some(Dip {
                    step_deg: sign * t.to_degrees(),
                    rise,
                    fall: None,
                });
            }
            previous = previous.max(rise);
        }
    }
    let mut dip = found?;
    dip.fall = fall;
    Some(dip)
}

/// The covariance of an estimate that did not converge, or of one whose geometry
/// determines its biases poorly (a profile that comes back, [`dip`]), widened to what its
/// profile says (math.md §9, "Several solutions"): the curvature at such a point says little
/// about how far the answer may be. Along two directions `u` — `v` of the module docs, and
/// the common rotation of every bias (the weakest combination of bearing-only
/// registration: far targets turn with the biases), each scaled to a largest component
/// of 1 — the farthest step `t` read (at `±3 σ_u · 2^k` and the search's steps, up to
/// 180°) whose cost is within [`AMBIGUITY_CHI2`] of the estimate's, or below it, is taken
/// as a 3-σ bound: where that is beyond the covariance's own `3 σ_u`, the variance along
/// `u` becomes `(t |u| / 3)²` (a rank-one widening; the rest unchanged). `None` when no
/// direction widens it.
pub(super) fn widened(
    sensors: &[Sensor],
    m: &Measurements,
    e: &Estimate,
    prior: Option<&BiasPrior>,
) -> Option<nalgebra::DMatrix<f64>> {
    let n = e.bias_rad.len();
    let eig = e.covariance_rad2.clone().symmetric_eigen();
    let v = eig.eigenvectors.column(eig.eigenvalues.imax()).into_owned();
    let beta0: Vec<f64> = e.bias_rad.iter().copied().collect();
    let c0 = cost_at(sensors, m, e, &beta0, prior);
    let mut cov = e.covariance_rad2.clone();
    let mut widened = false;
    for u in [v, nalgebra::DVector::from_element(n, 1.0)] {
        let scale = u.amax();
        if scale.is_nan() || scale <= 0.0 {
            continue;
        }
        let u = u / scale;
        let unit = u.normalize();
        let var = (unit.transpose() * &cov * &unit)[(0, 0)];
        // The standard deviation of the step `t` along `u`.
        let sigma_t = var.max(0.0).sqrt() / u.norm();
        if !(sigma_t.is_finite() && sigma_t > 0.0) {
            continue;
        }
        let mut steps: Vec<f64> = (1..)
            .map(|j| 3.0 * sigma_t * f64::powi(2.0, j))
            .take_while(|t| *t <= std::f64::consts::PI)
            .chain(STEPS_DEG.iter().map(|d| d.to_radians()))
            .filter(|t| *t > 3.0 * sigma_t)
            .collect();
        steps.sort_by(f64::total_cmp);
        let mut far: f64 = 0.0;
        for sign in [1.0, -1.0] {
            for &t in &steps {
                let beta: Vec<f64> = beta0
                    .iter()
                    .zip(u.iter())
                    .map(|(b, ui)| b + sign * t * ui)
                    .collect();
                if cost_at(sensors, m, e, &beta, prior) - c0 < AMBIGUITY_CHI2 {
                    far = far.max(t);
                }
            }
        }
        let target = (far * u.norm() / 3.0).powi(2);
        if target > var {
            cov += &unit * unit.transpose() * (target - var);
            widened = true;
        }
    }
    widened.then_some(cov)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Estimator;
    use crate::scenario::Scenario;
    use rand::SeedableRng;

    /// On the paper's scenario (well determined) the profile rises outwards on both sides:
    /// no dip. With a prior far from the data's answer the cost read includes the prior's
    /// term, which falls along the way: a dip. (The sweep's cases, flat valleys and curved
    /// ones, are in `tests/global_start.rs`.)
    #[test]
    fn a_well_determined_estimate_has_no_dip() {
        let s = Scenario::paper();
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
        let m = crate::simulation::simulate_trajectory(
            &s.sensors,
            &s.truth(),
            1.0,
            &mut rng,
            |_, _, _| true,
        )
        .unwrap();
        let e = crate::ml::MlEstimator::new()
            .estimate(&s.sensors, &m)
            .unwrap();
        assert_eq!(dip(&s.sensors, &m, &e, None), None);
        // A prior that pulls the biases far from the data's answer makes the profile
        // come back: the prior's term is part of the cost read.
        let far = BiasPrior {
            mean: vec![0.6, 0.6, 0.6],
            weight: vec![1e4, 1e4, 1e4],
        };
        assert!(dip(&s.sensors, &m, &e, Some(&far)).is_some());
    }
}

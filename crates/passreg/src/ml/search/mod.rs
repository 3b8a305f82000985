//! The global search of exact ML (math.md §9, "Global start"): when the iteration from the
//! usual start is doubtful (not converged, an implausible fit, weakly determined biases),
//! the candidates of the grid search (`grid.rs`) and of the least determined direction
//! are iterated and the lowest cost wins; a distinct rival of nearly the same cost is a
//! warning. Slow convergences are restarted from their biases with fresh positions, and
//! on large data the search runs on a sample of the units.

mod grid;
mod profile;

use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, MethodDetails};
use crate::measurements::Measurements;
use crate::ml::globals::BiasPrior;
use crate::ml::per_unit::position::UnitPositions;
use crate::ml::{MlEstimator, finish};
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

impl MlEstimator {
    /// The global search after a doubtful `first` (see the module docs); the estimate is
    /// returned wrapped.
    pub(in crate::ml) fn global_search(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        first: Result<Estimate>,
    ) -> Result<Estimate> {
        let n_units = measurements.n_units();
        // Only weakly determined: converged to a plausible fit.
        let only_weak = first.as_ref().is_ok_and(|e| e.converged() && plausible(e));
        if n_units > WEAK_SEARCH_MAX_UNITS || (only_weak && n_units >= SAMPLED_FROM_UNITS) {
            let sample = if n_units > WEAK_SEARCH_MAX_UNITS {
                WEAK_SEARCH_MAX_UNITS
            } else {
                WEAK_SAMPLE_UNITS
            };
            return Ok(finish(self.search_on_sample(
                sensors,
                measurements,
                first,
                sample,
            )?));
        }
        // The global search: candidates from the grid over two sensors' biases and, at a
        // weakly determined estimate, starts along its least determined direction.
        let blocks = UnitPositions::new(sensors, measurements, false);
        let offsets = measurements.offsets();
        let units: Vec<u32> = (0..measurements.n_units())
            .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
            .map(|u| u as u32)
            .collect();
        let fallback = match &first {
            Ok(e) => e.bias_rad.as_slice().to_vec(),
            Err(_) => vec![0.0; sensors.len()],
        };
        let inside = self.prior_window(sensors);
        let mut starts = blocks.bias_candidates(&units, &fallback);
        if let Ok(e) = &first {
            starts.extend(along_weakest_direction(e));
        }
        starts.retain(|s| inside(s));
        let mut found: Vec<Estimate> = first.iter().cloned().collect();
        for start in starts {
            if let Ok(e) = self.iterate(sensors, measurements, Some(&start))
                && inside(e.bias_rad.as_slice())
            {
                found.push(e);
            }
        }
        let mut best = lowest(&found, first.is_ok());
        // A better solution that is itself weakly determined: its own least determined
        // direction is searched as well (once).
        if let Some(b) = best
            && b != 0
            && weakly_determined(&found[b])
        {
            let more = along_weakest_direction(&found[b]);
            for start in more.into_iter().filter(|s| inside(s)) {
                if let Ok(e) = self.iterate(sensors, measurements, Some(&start))
                    && inside(e.bias_rad.as_slice())
                {
                    found.push(e);
                }
            }
            best = lowest(&found, first.is_ok());
        }
        let Some(best) = best else {
            return first.map(finish);
        };
        // The winner, when it came slowly, is restarted as the first was.
        let best = found.swap_remove(best);
        let mut best = self.restarted(sensors, measurements, best);
        let rivals: Vec<&Estimate> = found
            .iter()
            .filter(|e| e.converged() && distinct(e, &best))
            .collect();
        // The covariance says how far the answer may be, rivals included (converged or not:
        // a point that did not converge says even less).
        let wide = with_rivals(&best, &rivals);
        if wide != best.covariance_rad2 {
            let curvature = std::mem::replace(&mut best.covariance_rad2, wide);
            if let MethodDetails::Ml(d) = &mut best.details {
                d.curvature_rad2.get_or_insert(curvature);
            }
        }
        if let Some(rival) = rivals
            .iter()
            .map(|e| e.cost.unwrap_or(f64::INFINITY))
            .fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.min(c))))
            && best.converged()
            && rival - best.cost.unwrap_or(0.0) < AMBIGUITY_CHI2
        {
            best.warnings.push(Warning::new(
                WarningCode::SeveralSolutions,
                format!(
                    "several solutions explain the data nearly equally well (another set of biases \
                 fits with a cost only {:.1} higher, χ² units): the geometry barely \
                 determines the biases",
                    rival - best.cost.unwrap_or(0.0)
                ),
            ));
        } else {
            self.judge_geometry(sensors, measurements, &mut best);
        }
        if let MethodDetails::Ml(d) = &mut best.details {
            d.global_search = true;
        }
        Ok(finish(best))
    }

    /// How poorly the geometry determines the biases of a searched, converged estimate `e`
    /// without a rival (math.md §9), read beyond a scaled condition number of
    /// [`POORLY_DETERMINED`]: beyond [`POORLY_DETERMINED_ALWAYS`] a warning whatever the
    /// profile; below it the cost profile along the least determined combination of biases
    /// (`profile.rs`). Where that profile comes back within [`AMBIGUITY_CHI2`] of the
    /// minimum or falls again, the covariance is widened to the profiles' extent
    /// (`profile::widened`; the curvature is kept as
    /// [`crate::estimator::MlDetails::curvature_rad2`]); where it falls again into another
    /// basin that may hold a rival ([`Self::other_basin_competes`]) the estimate carries the
    /// warning.
    pub(in crate::ml) fn judge_geometry(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        e: &mut Estimate,
    ) {
        let MethodDetails::Ml(d) = &e.details else {
            return;
        };
        let condition = d.condition_number;
        if !(e.converged() && condition.is_finite() && condition > POORLY_DETERMINED) {
            return;
        }
        let prior = BiasPrior::of(sensors, self.config.bias_prior_std_rad);
        let why = if condition > POORLY_DETERMINED_ALWAYS {
            Some(format!(
                "beyond {POORLY_DETERMINED_ALWAYS:.0}, the cost along the least determined \
                 combination of biases can be flat enough for the search to miss another \
                 solution"
            ))
        } else {
            let Some(dip) = profile::dip(sensors, measurements, e, prior.as_ref()) else {
                return;
            };
            // Another basin, iterated from where the profile found it, is a warning unless
            // it ends at this answer or at a solution clearly worse; a flat valley only
            // widens the standard deviations.
            match &dip.fall {
                Some((fall, start))
                    if self.other_basin_competes(sensors, measurements, e, start) =>
                {
                    Some(format!(
                        "the search found no other solution, but along the least determined \
                         combination of biases the cost falls again outwards, to {fall:.1} χ² \
                         units above the minimum (its lowest point {:.1} χ² units above it, \
                         {:+.1}° away in its largest component), and the iteration from there \
                         does not settle it: another solution may exist",
                        dip.rise, dip.step_deg
                    ))
                }
                _ => None,
            }
        };
        // The standard deviations as wide as the profiles along the least determined
        // combination and the common rotation say.
        if let Some(wide) = profile::widened(sensors, measurements, e, prior.as_ref()) {
            let curvature = std::mem::replace(&mut e.covariance_rad2, wide);
            if let MethodDetails::Ml(d) = &mut e.details {
                d.curvature_rad2.get_or_insert(curvature);
            }
        }
        if let Some(why) = why {
            e.warnings.push(Warning::new(
                WarningCode::PoorlyDetermined,
                format!(
                    "the geometry determines the biases poorly (scaled condition number \
                     {condition:.0}): {why}; more targets, or sensors spread wider, would \
                     settle it"
                ),
            ));
        }
    }

    /// Whether the basin the cost profile of `e` falls into at the biases `start` may hold
    /// a rival: the iteration from `start` fails, does not converge, or ends at a distinct
    /// solution whose cost is within [`AMBIGUITY_CHI2`] of `e`'s or below it. (Ending at
    /// `e` again, or at a solution worse by more than that, says the basin holds none.)
    fn other_basin_competes(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        e: &Estimate,
        start: &[f64],
    ) -> bool {
        let Ok(other) = self.iterate(sensors, measurements, Some(start)) else {
            return true;
        };
        let (c0, c) = (e.cost.unwrap_or(0.0), other.cost.unwrap_or(f64::INFINITY));
        !other.converged() || (distinct(&other, e) && c - c0 < AMBIGUITY_CHI2)
    }

    /// The global search on large data: made on `sample` units spread over
    /// the data (a low-discrepancy choice, free of aliasing with periodic tracks), whose
    /// answer starts the iteration on all of them; the lower cost of that and `first` (the
    /// iteration from the usual start) is kept, and when the sample's answer is in the basin
    /// of `first` already, `first` is. The cost stays a few plain estimates instead of one
    /// per candidate.
    fn search_on_sample(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        first: Result<Estimate>,
        sample: usize,
    ) -> Result<Estimate> {
        let n = measurements.n_units();
        let mut pick: Vec<u32> = (0..sample)
            .map(|j| {
                let f = (j as f64 * 0.618_033_988_749_894_9).fract();
                ((f * n as f64) as usize).min(n - 1) as u32
            })
            .collect();
        pick.sort_unstable();
        pick.dedup();
        let sample = measurements.subset(&pick);
        let in_basin_of_first = |s: &Estimate| {
            // Within three of the sample's standard deviations of a converged `first`.
            first.as_ref().is_ok_and(|f| {
                f.converged()
                    && (0..s.bias_rad.len()).all(|i| {
                        crate::angle::wrap_pi(s.bias_rad[i] - f.bias_rad[i]).abs()
                            < 3.0 * s.std_rad()[i]
                    })
            })
        };
        let inside = self.prior_window(sensors);
        let from_sample = match self.estimate(sensors, &sample) {
            Ok(s) if !in_basin_of_first(&s) && inside(s.bias_rad.as_slice()) => {
                let start: Vec<f64> = s.bias_rad.iter().copied().collect();
                self.iterate(sensors, measurements, Some(&start))
                    .ok()
                    .filter(|e| inside(e.bias_rad.as_slice()))
            }
            _ => None,
        };
        let mut found: Vec<Estimate> = Vec::new();
        let first_ok = first.is_ok();
        let first_err = first.as_ref().err().map(ToString::to_string);
        found.extend(first);
        found.extend(from_sample);
        let Some(best) = lowest(&found, first_ok) else {
            return Err(Error::NotObservable {
                reason: first_err.unwrap_or_else(|| "no start converged".into()),
                condition_number: None,
            });
        };
        let mut best = found.swap_remove(best);
        if let MethodDetails::Ml(d) = &mut best.details {
            d.global_search = true;
        }
        Ok(best)
    }

    /// Whether biases lie within the search window of the prior (math.md §15): `μ_i ± 4
    /// s_i` for every sensor with one; always, without a prior.
    fn prior_window(&self, sensors: &[Sensor]) -> impl Fn(&[f64]) -> bool + use<> {
        let prior = BiasPrior::of(sensors, self.config.bias_prior_std_rad);
        move |beta: &[f64]| prior.as_ref().is_none_or(|p| p.within_window(beta))
    }

    /// `e`, started again from its biases with fresh positions while its last iteration
    /// was slow (more than [`RESTART_AFTER_ITERATIONS`] iterations; data of up to
    /// [`WEAK_SEARCH_MAX_UNITS`] units) and the restart lowers the cost, at most
    /// [`RESTARTS`] times (the iterations of every run are counted).
    pub(in crate::ml) fn restarted(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        mut e: Estimate,
    ) -> Estimate {
        let mut last_run = e.iterations;
        for _ in 0..RESTARTS {
            if !e.converged()
                || last_run <= RESTART_AFTER_ITERATIONS
                || e.units_used > WEAK_SEARCH_MAX_UNITS
            {
                break;
            }
            let beta: Vec<f64> = e.bias_rad.iter().copied().collect();
            match self.iterate(sensors, measurements, Some(&beta)) {
                Ok(again)
                    if again.converged()
                        && again.cost.unwrap_or(f64::INFINITY)
                            < e.cost.unwrap_or(f64::INFINITY) - 1e-6 =>
                {
                    last_run = again.iterations;
                    e = Estimate {
                        iterations: e.iterations + again.iterations,
                        ..again
                    };
                }
                _ => break,
            }
        }
        e
    }

    /// [`Self::iterate`], and when it converged only slowly (more than
    /// [`RESTART_AFTER_ITERATIONS`] iterations), which can drag units into worse minima of
    /// their own, on data of up to [`WEAK_SEARCH_MAX_UNITS`] units (beyond, a unit's pull on
    /// the biases is small and a second solve costly), once more from the biases reached with every unit's position
    /// triangulated afresh; the lower cost is kept (the iterations of both are counted).
    pub(in crate::ml) fn iterate_restarted(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
    ) -> Result<Estimate> {
        let first = self.iterate(sensors, measurements, initial)?;
        Ok(self.restarted(sensors, measurements, first))
    }
}

/// The index of the estimate of lowest cost among those that converged (else among all);
/// with `first_ok`, the first (the iteration from the usual start) unless another is lower
/// by more than rounding.
fn lowest(found: &[Estimate], first_ok: bool) -> Option<usize> {
    let cost = |e: &Estimate| e.cost.unwrap_or(f64::INFINITY);
    let best = (0..found.len()).min_by(|&i, &j| {
        let (a, b) = (&found[i], &found[j]);
        b.converged().cmp(&a.converged()).then(
            cost(a)
                .partial_cmp(&cost(b))
                .unwrap_or(std::cmp::Ordering::Equal),
        )
    })?;
    if best != 0
        && first_ok
        && found[0].converged() == found[best].converged()
        && cost(&found[0]) <= cost(&found[best]) * (1.0 + 1e-9) + 1e-6
    {
        return Some(0);
    }
    Some(best)
}

/// Whether two estimates are different solutions: some bias differs by more than
/// [`DISTINCT_MIN_DEG`] and a tenth of the larger of their standard deviations.
fn distinct(a: &Estimate, b: &Estimate) -> bool {
    let (sa, sb) = (a.std_rad(), b.std_rad());
    (0..a.bias_rad.len()).any(|i| {
        let apart = crate::angle::wrap_pi(a.bias_rad[i] - b.bias_rad[i]).abs();
        apart > DISTINCT_MIN_DEG.to_radians().max(0.1 * sa[i].max(sb[i]))
    })
}

/// [`profile::widened`]: the covariance of an estimate that did not converge, as wide as
/// the cost profile along its least determined combination of biases says.
pub(in crate::ml) fn widened_covariance(
    sensors: &[Sensor],
    m: &Measurements,
    e: &Estimate,
    prior: Option<&BiasPrior>,
) -> Option<nalgebra::DMatrix<f64>> {
    profile::widened(sensors, m, e, prior)
}

/// The covariance of `best` about its biases when the data admit the `rivals` as well
/// (math.md §9, "Several solutions"): each solution `k` within [`AMBIGUITY_CHI2`] of the
/// best's cost is a mode of the likelihood of weight `w_k ∝ exp(−Δc_k/2)` (the best's
/// `Δc = 0`), so the mean square error about `β̂` is
/// `Σ_k w_k (C_k + d_k d_kᵀ)`, `d_k = wrap(β_k − β̂)`, with `C_k` each mode's own covariance.
/// The best alone gives `C`: its own curvature, blind to the others.
fn with_rivals(best: &Estimate, rivals: &[&Estimate]) -> nalgebra::DMatrix<f64> {
    let c0 = best.cost.unwrap_or(0.0);
    let modes: Vec<&Estimate> = std::iter::once(best)
        .chain(
            rivals
                .iter()
                .copied()
                .filter(|e| e.cost.unwrap_or(f64::INFINITY) - c0 < AMBIGUITY_CHI2),
        )
        .collect();
    let weights: Vec<f64> = modes
        .iter()
        .map(|e| (-(e.cost.unwrap_or(c0) - c0) / 2.0).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    let n = best.bias_rad.len();
    let mut c = nalgebra::DMatrix::zeros(n, n);
    for (e, w) in modes.iter().zip(&weights) {
        let d = nalgebra::DVector::from_fn(n, |i, _| {
            crate::angle::wrap_pi(e.bias_rad[i] - best.bias_rad[i])
        });
        c += (&e.covariance_rad2 + &d * d.transpose()) * (w / total);
    }
    c
}

/// How far apart two estimates must be to be distinct rivals (see `distinct`).
pub const DISTINCT_MIN_DEG: f64 = 0.05;

/// Whether the biases of `e` are weakly determined: the scaled condition number of their
/// information exceeds [`WEAK_CONDITION`]. Such geometries (nearly collinear sensors, short
/// tracks) can have several optima of similar cost, which the global search looks for.
pub(in crate::ml) fn weakly_determined(e: &Estimate) -> bool {
    match &e.details {
        MethodDetails::Ml(d) => d.condition_number.is_nan() || d.condition_number > WEAK_CONDITION,
        MethodDetails::Mlr(_) => false,
    }
}

/// Starts `β̂ ± t v` along the least determined direction `v` of `e` (the eigenvector of
/// its covariance with the largest eigenvalue, scaled to a largest component of 1), for
/// `t` in [`WEAK_DIRECTION_STEPS_DEG`].
fn along_weakest_direction(e: &Estimate) -> Vec<Vec<f64>> {
    let eig = e.covariance_rad2.clone().symmetric_eigen();
    let k = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(k);
    let scale = v.amax();
    if scale.is_nan() || scale <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for t in WEAK_DIRECTION_STEPS_DEG {
        for sign in [1.0, -1.0] {
            let d = sign * t.to_radians() / scale;
            out.push(
                e.bias_rad
                    .iter()
                    .zip(v.iter())
                    .map(|(b, vi)| b + d * vi)
                    .collect(),
            );
        }
    }
    out
}

/// Scaled condition number of the bias information above which the estimator also runs
/// the global search (the paper's scenario: 4.5; on random geometries of 3–6 sensors about
/// a third exceed it).
pub const WEAK_CONDITION: f64 = 15.0;

/// A converged iteration (of up to [`WEAK_SEARCH_MAX_UNITS`] units) that took more than this many iterations is started again from
/// its biases with fresh positions (see [`MlEstimator::estimate`][Estimator::estimate]).
pub const RESTART_AFTER_ITERATIONS: usize = 15;

/// Scaled condition number beyond which a searched estimate without a rival has its cost
/// profile read along the least determined combination of biases (`profile.rs`), known
/// ten times less well than the best there: its cost can be flat enough for the search to
/// miss another minimum. The paper's scenario is at 4.5, `baseline_linger` at 11.8.
pub const POORLY_DETERMINED: f64 = 100.0;

/// Scaled condition number beyond which a searched estimate without a rival is a warning
/// whatever its cost profile (math.md §9): the profile along a straight line can miss a
/// rival in a curved valley (seed 13's case 1455 of the ±180° sweep: the search's answer,
/// at condition 315, has a profile rising to 318 and 7673 at ±40° while a rival lies about
/// 35° away along all three biases; re-estimated without its bearings at a sensor it is at
/// 4.5e4); 27 of 10,000 right answers of that sweep lie beyond 1e4.
pub const POORLY_DETERMINED_ALWAYS: f64 = 3.0e4;

/// Most restarts of one slow iteration (see `restarted`).
pub const RESTARTS: usize = 3;

/// Largest number of units for which weakly determined biases start the global search
/// (above it only a fit that did not converge or is implausible does): the search iterates
/// from up to nine more starts, which on large data sets costs more than it can find.
pub const WEAK_SEARCH_MAX_UNITS: usize = 20_000;

/// Number of units from which the global search of a converged, plausible but weakly
/// determined estimate runs on a sample of [`WEAK_SAMPLE_UNITS`] units (as beyond
/// [`WEAK_SEARCH_MAX_UNITS`] on a larger one): the full search iterates on all the data
/// from up to seventeen starts, which on the close-pass track of 10⁴ scans (condition
/// 16–20, just above [`WEAK_CONDITION`]) cost 2.4 s against 0.13 s for the estimate. (A
/// cost profile along the least determined direction instead cost 4.3 s there: it re-fits
/// every unit at each of its 23 points.)
pub const SAMPLED_FROM_UNITS: usize = 2_000;

/// Units of the sample of a weakly determined estimate's search on data of
/// [`SAMPLED_FROM_UNITS`] to [`WEAK_SEARCH_MAX_UNITS`] units.
pub const WEAK_SAMPLE_UNITS: usize = 1_000;

/// Distances along the least determined direction (degrees) of the global search's extra
/// starts at a weakly determined estimate.
pub const WEAK_DIRECTION_STEPS_DEG: [f64; 4] = [10.0, 20.0, 40.0, 80.0];

/// Another solution whose cost is within this many χ² units of the best makes the estimate
/// ambiguous (a warning): the data prefer the best by a likelihood ratio below e^{4.5}.
pub const AMBIGUITY_CHI2: f64 = 9.0;

/// Whether the cost of `e` is plausible for its degrees of freedom
/// (`measurements used − 2 · units used − n`): its χ² p-value is at least
/// [`GLOBAL_SEARCH_P_VALUE`] (or there is no degree of freedom to judge by).
pub(in crate::ml) fn plausible(e: &Estimate) -> bool {
    let dof = e.measurements_used as f64 - 2.0 * e.units_used as f64 - e.bias_rad.len() as f64;
    match e.cost {
        Some(cost) if dof > 0.0 => crate::stats::chi_square_sf(cost, dof) >= GLOBAL_SEARCH_P_VALUE,
        _ => true,
    }
}

/// χ² p-value of a fit below which the estimator searches for a better optimum
/// (see [`MlEstimator::estimate`](Estimator::estimate)): a fit that unlikely is a false
/// minimum, or the noise in the sensor file is wrong (then the search finds nothing better
/// and costs a few milliseconds).
pub const GLOBAL_SEARCH_P_VALUE: f64 = 1e-3;

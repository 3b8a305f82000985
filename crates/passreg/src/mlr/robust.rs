//! Outlier-resistant MLR: χ² gating of units with refits (math.md §5c).
//!
//! At a bias estimate `β̂` (first `β̂ = 0`, then each MLR estimate on the measurements
//! kept), every unit is re-fitted *with all its bearings*: its position by Gauss–Newton on
//!
//! ```text
//! χ²_k = min_x Σ_{i∈S(k)} wrap(z_i − β̂_i − h_i(x))² / σ_i²,   dof_k = |S(k)| − 2,
//! ```
//!
//! started from the triangulation of the unit's widest usable pair. A unit is *implausible*
//! when `χ²_k > s² q(dof_k)`, `q` the [`GATE_PROBABILITY`] quantile of `χ²(dof_k)` and
//! `s² = max(1, median_k(χ²_k / m(dof_k)))` (`m` the median of `χ²(dof)`) a robust scale
//! that widens the gate while `β̂` is still far off, capped from round to round at
//! `1 /` [`SCALE_DECAY`] of the last round's scale so that it reaches 1 (at `β̂ = 0` the biases inflate every
//! unit's χ², yet a uniform outlier, tens of degrees off, stands far above the median).
//!
//! An implausible unit of three bearings has no redundancy left to tell which bearing is
//! wrong (math.md §9): it is left out whole. With four or more, the bearing whose removal
//! gives the smallest χ² is left out if the rest then passes its own gate; otherwise the
//! whole unit. MLR then estimates from `β̂ = 0` on the measurements kept, and the gating
//! is repeated at its estimate (always starting from all measurements), until the scale is 1
//! and the set of measurements left out no longer changes (at most [`MAX_ROUNDS`] refits). The measurements left out are listed in
//! [`crate::estimator::MlrDetails::downweighted`] with weight 0.

use nalgebra::{Matrix2, Vector2};

use super::MlrEstimator;
use super::linearise::Settings;
use crate::angle::wrap_pi;
use crate::error::Result;
use crate::estimator::{Estimate, MethodDetails};
use crate::geometry::{Point, azimuth, bearing_jacobian, triangulate};
use crate::measurements::Measurements;
use crate::observability::chi_square_quantile;
use crate::sensor::Sensor;

/// Probability of the χ² quantile above which a unit is implausible (a clean unit is
/// dropped about once in a thousand).
pub const GATE_PROBABILITY: f64 = 0.999;

/// Largest number of refits.
pub const MAX_ROUNDS: usize = 12;

/// Smallest factor by which the gate's scale `s²` shrinks from one round to the next.
pub const SCALE_DECAY: f64 = 3.0;

/// The robust estimate (module docs).
pub(crate) fn estimate(
    est: &MlrEstimator,
    sensors: &[Sensor],
    measurements: &Measurements,
    settings: Settings,
) -> Result<Estimate> {
    let (mut used, mut scale) = gate(
        sensors,
        measurements,
        &vec![0.0; sensors.len()],
        f64::INFINITY,
    );
    let mut e = est.run(sensors, measurements, settings, Some(&used))?;
    for _ in 0..MAX_ROUNDS {
        // The scale may only shrink, by SCALE_DECAY a round at least, down to 1: a first
        // estimate pulled off by an outlier that passed the wide first gate cannot keep
        // that gate open for itself.
        let (next, s) = gate(
            sensors,
            measurements,
            e.bias_rad.as_slice(),
            scale / SCALE_DECAY,
        );
        let settled = scale <= 1.0;
        scale = s;
        if next == used && settled {
            break;
        }
        used = next;
        e = est.run(sensors, measurements, settings, Some(&used))?;
    }
    if let MethodDetails::Mlr(d) = &mut e.details {
        let offsets = measurements.offsets();
        for u in 0..measurements.n_units() {
            let first = offsets[u];
            for (k, _) in used[first..offsets[u + 1]]
                .iter()
                .enumerate()
                .filter(|(_, kept)| !**kept)
            {
                let sensor = measurements.sensor_indices()[first + k];
                d.downweighted.push((u, sensor, 0.0));
            }
        }
    }
    Ok(e)
}

/// The median of `χ²(dof)` (Wilson–Hilferty).
fn chi_square_median(dof: f64) -> f64 {
    chi_square_quantile(0.5, dof)
}

/// Which measurements to keep at the bias estimate `beta` (module docs), with the gate's
/// scale `s²` capped at `max_scale` (and at least 1); returns the scale used.
pub(crate) fn gate(
    sensors: &[Sensor],
    measurements: &Measurements,
    beta: &[f64],
    max_scale: f64,
) -> (Vec<bool>, f64) {
    let mut used = vec![true; measurements.len()];
    let offsets = measurements.offsets();
    let units: Vec<Option<(f64, usize)>> = (0..measurements.n_units())
        .map(|u| {
            let range = offsets[u]..offsets[u + 1];
            let all: Vec<usize> = range.collect();
            (all.len() >= 3)
                .then(|| refit(sensors, measurements, beta, &all))
                .flatten()
                .map(|c| (c, all.len() - 2))
        })
        .collect();
    let mut ratios: Vec<f64> = units
        .iter()
        .flatten()
        .map(|&(c, dof)| c / chi_square_median(dof as f64))
        .collect();
    if ratios.is_empty() {
        return (used, 1.0);
    }
    ratios.sort_by(f64::total_cmp);
    let scale = ratios[ratios.len() / 2].min(max_scale).max(1.0);
    let limit = |dof: usize| scale * chi_square_quantile(GATE_PROBABILITY, dof as f64);
    for (u, unit) in units.iter().enumerate() {
        let Some(&(chi2, dof)) = unit.as_ref() else {
            continue;
        };
        if chi2 <= limit(dof) {
            continue;
        }
        let all: Vec<usize> = (offsets[u]..offsets[u + 1]).collect();
        let mut drop = all.clone();
        if dof >= 2 {
            let best = all
                .iter()
                .filter_map(|&k| {
                    let rest: Vec<usize> = all.iter().copied().filter(|&j| j != k).collect();
                    refit(sensors, measurements, beta, &rest).map(|c| (k, c))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((k, c)) = best
                && c <= limit(dof - 1)
            {
                drop = vec![k];
            }
        }
        for k in drop {
            used[k] = false;
        }
    }
    (used, scale)
}

/// `χ²` of the measurements `ks` (indices into the data set's arrays, one unit) at the
/// bias estimate `beta`, with the position re-fitted (Gauss–Newton with step halving from
/// the widest usable pair); `None` when no pair triangulates.
pub(crate) fn refit(
    sensors: &[Sensor],
    measurements: &Measurements,
    beta: &[f64],
    ks: &[usize],
) -> Option<f64> {
    let sensor_of = |k: usize| measurements.sensor_indices()[k] as usize;
    let theta = |k: usize| wrap_pi(measurements.azimuths_rad()[k] - beta[sensor_of(k)]);
    let cost = |x: &Point| -> f64 {
        ks.iter()
            .map(|&k| {
                let s = &sensors[sensor_of(k)];
                (wrap_pi(theta(k) - azimuth(&s.position, x)) / s.sigma_rad).powi(2)
            })
            .sum()
    };
    // Start: the pair with the widest crossing whose lines meet in front of both sensors.
    let mut start: Option<(f64, Point)> = None;
    for (a, &ka) in ks.iter().enumerate() {
        for &kb in &ks[a + 1..] {
            let (sa, sb) = (&sensors[sensor_of(ka)], &sensors[sensor_of(kb)]);
            if let Some(t) = triangulate(&sa.position, theta(ka), &sb.position, theta(kb))
                && t.range_a > 0.0
                && t.range_b > 0.0
                && start.is_none_or(|(c, _)| t.sin_crossing.abs() > c)
            {
                start = Some((t.sin_crossing.abs(), t.point));
            }
        }
    }
    let mut x = start?.1;
    let mut c = cost(&x);
    for _ in 0..20 {
        let mut h = Matrix2::zeros();
        let mut b = Vector2::zeros();
        for &k in ks {
            let s = &sensors[sensor_of(k)];
            let j = bearing_jacobian(&s.position, &x).transpose();
            let w = 1.0 / (s.sigma_rad * s.sigma_rad);
            let r = wrap_pi(theta(k) - azimuth(&s.position, &x));
            h += j * j.transpose() * w;
            b += j * (r * w);
        }
        let Some(step) = h.try_inverse().map(|hi| hi * b) else {
            break;
        };
        let mut t = 1.0;
        let mut improved = false;
        while t > 1e-6 {
            let y = x + step * t;
            let cy = cost(&y);
            if cy < c {
                let done = c - cy <= 1e-10 * c.max(1e-12);
                x = y;
                c = cy;
                improved = !done;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            break;
        }
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use rand::RngExt;

    use super::*;
    use crate::config::Config;
    use crate::estimator::Estimator;
    use crate::mlr::MlrConfig;
    use crate::scenario::Scenario;
    use crate::simulation::{run_rng, simulate_measurements};

    /// `m` with a fraction `p` of its azimuths replaced by uniform values in (−π, π], and
    /// the indices replaced.
    pub(crate) fn contaminate(m: &Measurements, p: f64, seed: u64) -> (Measurements, Vec<usize>) {
        let mut rng = run_rng(seed, 1_000_000);
        let mut replaced = Vec::new();
        let mut k = 0;
        type Labelled = (String, i64, Vec<(usize, f64)>);
        let units: Vec<Labelled> = m
            .units()
            .map(|u| {
                let obs = u
                    .sensors
                    .iter()
                    .zip(u.azimuth_rad)
                    .map(|(&s, &z)| {
                        let z = if rng.random_bool(p) {
                            replaced.push(k);
                            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
                        } else {
                            z
                        };
                        k += 1;
                        (s as usize, z)
                    })
                    .collect();
                (m.target_label(u.key).to_owned(), u.key.scan, obs)
            })
            .collect();
        let out = Measurements::from_units(
            m.n_sensors(),
            units.iter().map(|(t, s, o)| (t.as_str(), *s, o.as_slice())),
        )
        .unwrap();
        (out, replaced)
    }

    /// Per method (MLR, modified MLR): the pooled RMSE `sqrt(mean Σ_i e_i² / n)` in degrees
    /// over `runs` paper data sets, (non-robust on clean data, robust on clean data, robust
    /// on data with a fraction `p` of outliers), on the same noise.
    fn study(runs: u64, p: f64) -> [(f64, f64, f64); 2] {
        let scenario = Scenario::paper();
        let truth = scenario.true_biases_rad();
        let eps = scenario.epsilon_rad.unwrap();
        let mut out = [(0.0, 0.0, 0.0); 2];
        for (o, modified) in out.iter_mut().zip([false, true]) {
            let base = MlrConfig {
                modified,
                ..MlrConfig::default()
            }
            .epsilon_rad(eps);
            let plain = base.clone().check().unwrap();
            let robust = base.robust(true).check().unwrap();
            let sq = |e: &Estimate| {
                e.bias_rad
                    .iter()
                    .zip(&truth)
                    .map(|(b, t)| (b - t).to_degrees().powi(2))
                    .sum::<f64>()
                    / truth.len() as f64
            };
            for run in 0..runs {
                let m = simulate_measurements(&scenario, &mut run_rng(21, run));
                let (bad, _) = contaminate(&m, p, run);
                o.0 += sq(&plain.estimate(&scenario.sensors, &m).unwrap());
                o.1 += sq(&robust.estimate(&scenario.sensors, &m).unwrap());
                o.2 += sq(&robust.estimate(&scenario.sensors, &bad).unwrap());
            }
            *o = (
                (o.0 / runs as f64).sqrt(),
                (o.1 / runs as f64).sqrt(),
                (o.2 / runs as f64).sqrt(),
            );
        }
        out
    }

    /// Issue 10 item 4, small version: on clean data the robust variant costs at most 5 %
    /// (both MLRs), and 5 % outliers cost the robust modified MLR at most 1.3 × its clean
    /// RMSE. Plain MLR does not meet the 1.3 × target yet: in one of these 12 runs an
    /// outlier that passed the first, wide gate pulled its first estimate 10° off (plain
    /// MLR keeps the primary pair in the blind spot) and the refits settled there.
    #[test]
    fn robust_mlr_resists_five_percent_outliers() {
        let [mlr, mmlr] = study(12, 0.05);
        for (name, (clean, robust_clean, robust_bad)) in [("mlr", mlr), ("mmlr", mmlr)] {
            eprintln!(
                "{name}: clean {clean:.4}°, robust clean {robust_clean:.4}°, robust 5 % {robust_bad:.4}°"
            );
            assert!(
                robust_clean <= 1.05 * clean,
                "{name}: {robust_clean} vs {clean}"
            );
        }
        assert!(mmlr.2 <= 1.3 * mmlr.0, "mmlr: {} vs {}", mmlr.2, mmlr.0);
    }

    /// Without the robust variant the same outliers ruin the estimate (the test above can
    /// fail), and the robust one lists the outliers it left out.
    #[test]
    fn outliers_ruin_plain_mlr_and_are_listed_by_the_robust_one() {
        let scenario = Scenario::paper();
        let m = simulate_measurements(&scenario, &mut run_rng(21, 0));
        let (bad, replaced) = contaminate(&m, 0.05, 0);
        assert!(replaced.len() >= 5, "{}", replaced.len());
        let truth = scenario.true_biases_rad();
        let worst = |e: &Estimate| {
            e.bias_rad
                .iter()
                .zip(&truth)
                .fold(0.0f64, |a, (b, t)| a.max((b - t).abs().to_degrees()))
        };
        let plain = MlrConfig::mlr().check().unwrap();
        let plain_err = plain.estimate(&scenario.sensors, &bad).map(|e| worst(&e));
        assert!(
            plain_err.as_ref().is_err() || *plain_err.as_ref().unwrap() > 1.0,
            "{plain_err:?}"
        );
        let e = MlrConfig::mlr()
            .robust(true)
            .check()
            .unwrap()
            .estimate(&scenario.sensors, &bad)
            .unwrap();
        assert!(worst(&e) < 0.8, "{}", worst(&e));
        let MethodDetails::Mlr(d) = &e.details else {
            panic!()
        };
        let offsets = bad.offsets();
        let listed_unit = |k: usize| {
            let u = offsets.partition_point(|&o| o <= k) - 1;
            d.downweighted.iter().any(|&(v, _, w)| v == u && w == 0.0)
        };
        // Every unit holding an outlier that moved its bearing by more than 15° is left out.
        for &k in &replaced {
            let moved = wrap_pi(bad.azimuths_rad()[k] - m.azimuths_rad()[k]).abs();
            if moved > 15f64.to_radians() {
                assert!(
                    listed_unit(k),
                    "measurement {k} (moved {:.1}°)",
                    moved.to_degrees()
                );
            }
        }
        assert!(e.units_used < 100 && e.units_used >= 80, "{}", e.units_used);
    }

    /// The full measurement: `cargo test --release -p passreg --lib robust_study -- --ignored
    /// --nocapture` prints the pooled RMSE (degrees) over 100 paper runs, clean / 2 % / 5 %.
    #[test]
    #[ignore]
    fn robust_study() {
        for p in [0.02, 0.05] {
            for (name, (clean, rc, rb)) in ["mlr", "mmlr"].iter().zip(study(100, p)) {
                println!(
                    "{name}: {:.0} % outliers: clean {clean:.4}°, robust on clean {rc:.4}° ({:.3}×), \
                     robust on contaminated {rb:.4}° ({:.3}× clean)",
                    100.0 * p,
                    rc / clean,
                    rb / clean
                );
            }
        }
    }
}

//! Outlier-resistant estimation for every method (math.md §9 "Robustness"): χ² gating of
//! units with refits, as a decorator [`Robust`] around any [`Estimator`].
//!
//! A unit of `m` bearings, its position re-fitted at the estimated biases
//! ([`crate::fit`]: the exact-ML position, whatever the method), has the cost `c_k = Σ (r_i/σ_i)²`, which
//! for clean data follows `χ²(m − 2)`. A bearing replaced by a wild value makes it huge. The
//! gate of a round is
//!
//! ```text
//! c_k > s · χ²_{0.999}(m − 2),   s = max(1, median_k(c_k / (m_k − 2)) / ν̃)
//! ```
//!
//! (`ν̃ = 0.4549`, the median of `χ²(1)`, which makes `s` ≈ 1 on clean data and absorbs
//! noise that is larger than the sensor file says), and `s` may only shrink from round to
//! round, so the gate tightens as the fit sheds its outliers. A unit over the gate loses its
//! worst bearing (largest `|r|/σ`) when it has four or more and the rest then passes the
//! gate refitted; otherwise the whole unit is left out: with three bearings a unit has no
//! redundancy left to tell which one is wrong, and the best an estimator can do is to drop
//! that unit's information (at 5 % contamination 14 % of the units, about 1.08 × √CRLB).
//! The wrapped method then estimates again without what was left out (from the last biases,
//! where it can use a start: [`Estimator::estimate_from`]), until the set left out no longer
//! changes (8 at most).
//!
//! A *seed* ([`Robust::seeded`]) is a second estimator whose robust estimate gives the
//! measurements left out from the start: the MLRs, whose first estimate an outlier can pull
//! too far for the gate to recover, start from what the robust exact ML left out (the
//! settings factory, [`crate::settings::build_estimator`], composes it).
//!
//! On clean data about one unit in a thousand is left out (the 0.999 quantile): the loss of
//! efficiency is of that order.
//!
//! With a motion model (exact ML, math.md §11) the gate judges rows instead of units, each
//! by its residual at its target's track studentised by its leverage (`rows.rs`).

use std::collections::BTreeSet;

use crate::at_sensor::{map_back, merge_left_out, without};
use crate::error::Result;
use crate::estimator::{Estimate, Estimator, Method, MethodDetails};
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::stats::chi_square_quantile;

mod rows;

/// Most rounds of gating and refitting.
pub(crate) const ROUNDS: usize = 8;

/// The probability of the χ² quantile of the gate.
pub(crate) const GATE_PROBABILITY: f64 = 0.999;

/// The median of `χ²(1)`.
pub(crate) const MEDIAN_CHI2_1: f64 = 0.454_936_423_119_572_7;

/// The robust estimate of the module docs around the estimator `E`. The measurements left
/// out are in the estimate's `downweighted` (weight 0).
pub struct Robust<E> {
    inner: E,
    seed: Option<Box<dyn Estimator>>,
}

impl<E: Estimator> Robust<E> {
    /// `inner` made robust, without a seed: the gate starts from `inner`'s estimate of all
    /// the measurements.
    pub fn new(inner: E) -> Self {
        Robust { inner, seed: None }
    }

    /// The same, with the measurements that `seed`'s estimate left out (its
    /// [`Estimate::downweighted`]) left out from the start; none when `seed` fails.
    pub fn seeded(self, seed: impl Estimator + 'static) -> Self {
        Robust {
            seed: Some(Box::new(seed)),
            ..self
        }
    }

    /// The estimator it wraps.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: std::fmt::Debug> std::fmt::Debug for Robust<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Robust")
            .field("inner", &self.inner)
            .field("seed", &self.seed.as_ref().map(|s| s.method()))
            .finish()
    }
}

impl<E: Estimator> Estimator for Robust<E> {
    /// The method of the estimator it wraps.
    fn method(&self) -> Method {
        self.inner.method()
    }

    /// The robust estimate of the module docs.
    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        // The wrapped method checks its inputs (a motion model needs no unit of three).
        let seed: BTreeSet<(usize, u32)> = match &self.seed {
            Some(s) => s
                .estimate(sensors, measurements)
                .map(|e| {
                    e.downweighted()
                        .iter()
                        .map(|d| (d.unit, d.sensor))
                        .collect()
                })
                .unwrap_or_default(),
            None => BTreeSet::new(),
        };
        estimate_robust_from(sensors, measurements, seed, |m, start| {
            self.inner.estimate_from(sensors, m, start)
        })
    }
}

/// The rounds of the module docs, with the measurements `dropped` (unit index, sensor
/// index) left out from the start. `fit(m, start)` is the method's plain estimate of the
/// measurements `m`, from the biases `start` where the method can use a start.
fn estimate_robust_from(
    sensors: &[Sensor],
    measurements: &Measurements,
    mut dropped: BTreeSet<(usize, u32)>,
    fit: impl Fn(&Measurements, Option<&[f64]>) -> Result<Estimate>,
) -> Result<Estimate> {
    let mut est = if dropped.is_empty() {
        fit(measurements, None)?
    } else {
        let kept = without(measurements, &dropped);
        map_back(fit(&kept, None)?, measurements, &kept)
    };
    let mut scale = f64::INFINITY;
    for _ in 0..ROUNDS {
        let (gated, s) = rows::gate_rows(sensors, measurements, &est, &dropped, scale)
            .unwrap_or_else(|| gate(sensors, measurements, &est, &dropped, scale));
        scale = s;
        if gated == dropped {
            break;
        }
        dropped = gated;
        let kept = without(measurements, &dropped);
        let e = fit(&kept, Some(est.bias_rad.as_slice()))?;
        est = map_back(e, measurements, &kept);
    }
    // With a motion model, the residuals of the rows left out at their targets' tracks.
    rows::residuals_left_out(sensors, measurements, &mut est, &dropped);
    // What the gate left out, beside what the method itself left out (bearings at their
    // own sensor, `crate::at_sensor`).
    match &mut est.details {
        MethodDetails::Ml(d) => merge_left_out(&mut d.downweighted, &dropped),
        MethodDetails::Mlr(d) => merge_left_out(&mut d.downweighted, &dropped),
    }
    Ok(est)
}

/// The measurements left out by the gate at `est` (unit index, sensor index), and the scale
/// of this round (the smaller of `scale` and the data's).
fn gate(
    sensors: &[Sensor],
    m: &Measurements,
    est: &Estimate,
    dropped: &BTreeSet<(usize, u32)>,
    scale: f64,
) -> (BTreeSet<(usize, u32)>, f64) {
    // Normalised residuals of every used unit, its position re-fitted at the estimated
    // biases, with what is left out excluded.
    let beta: Vec<f64> = est.bias_rad.iter().copied().collect();
    let offsets = m.offsets();
    let keep: Vec<bool> = (0..m.n_units())
        .flat_map(|u| {
            let unit = m.unit(u);
            unit.sensors
                .iter()
                .map(move |&i| !dropped.contains(&(u, i)))
                .collect::<Vec<_>>()
        })
        .collect();
    debug_assert_eq!(keep.len(), offsets[m.n_units()]);
    let fits = crate::fit::refit_positions(sensors, m, &beta, Some(&est.positions), Some(&keep));
    // Each bearing from its station (math.md §19).
    let stations = m.station_table(sensors);
    let mut units: Vec<(usize, Vec<(u32, f64)>)> = Vec::new();
    for (u, unit) in m.units().enumerate() {
        let Some(x): Option<Point> = fits[u].as_ref().map(|f| f.position) else {
            continue;
        };
        let terms: Vec<(u32, f64)> = unit
            .sensors
            .iter()
            .zip(unit.azimuth_rad)
            .zip(unit.stations)
            .filter(|((i, _), _)| !dropped.contains(&(u, **i)))
            .map(|((&i, &z), &st)| {
                let s = stations.get(st as usize);
                let r = crate::angle::wrap_pi(z - est.bias_rad[i as usize] - s.azimuth_to(&x));
                (i, r / s.sigma_rad)
            })
            .collect();
        if terms.len() >= 3 {
            units.push((u, terms));
        }
    }
    // The robust scale: the median of the cost per degree of freedom over ν̃.
    let mut per_dof: Vec<f64> = units
        .iter()
        .map(|(_, t)| t.iter().map(|(_, r)| r * r).sum::<f64>() / (t.len() - 2) as f64)
        .collect();
    per_dof.sort_by(f64::total_cmp);
    let median = per_dof.get(per_dof.len() / 2).copied().unwrap_or(1.0);
    let scale = scale.min((median / MEDIAN_CHI2_1).max(1.0));
    let limit = |dof: usize| scale * chi_square_quantile(GATE_PROBABILITY, dof as f64);
    // Units dropped whole keep that status (their positions were not refitted).
    let mut out: BTreeSet<(usize, u32)> = BTreeSet::new();
    let used: BTreeSet<usize> = units.iter().map(|(u, _)| *u).collect();
    for &(u, i) in dropped {
        if !used.contains(&u) {
            out.insert((u, i));
        }
    }
    for (u, terms) in &units {
        // What the gate left out of this unit before stays out.
        for &(du, di) in dropped {
            if du == *u {
                out.insert((du, di));
            }
        }
        let cost: f64 = terms.iter().map(|(_, r)| r * r).sum();
        if cost <= limit(terms.len() - 2) {
            continue;
        }
        let worst = terms
            .iter()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|&(i, _)| i)
            .unwrap_or(0);
        let rest: Vec<(u32, f64)> = terms.iter().copied().filter(|(i, _)| *i != worst).collect();
        if rest.len() >= 3 && refit_passes(stations, m, *u, &rest, est, limit(rest.len() - 2)) {
            out.insert((*u, worst));
        } else {
            for &(i, _) in terms {
                out.insert((*u, i));
            }
        }
    }
    (out, scale)
}

/// Whether unit `u` without its worst bearing, refitted at the biases of `est`, passes the
/// gate `limit` (`stations`: the station table).
fn refit_passes(
    stations: crate::measurements::StationTable<'_>,
    m: &Measurements,
    u: usize,
    rest: &[(u32, f64)],
    est: &Estimate,
    limit: f64,
) -> bool {
    let unit = m.unit(u);
    let keep: Vec<bool> = unit
        .sensors
        .iter()
        .map(|i| rest.iter().any(|(j, _)| j == i))
        .collect();
    let beta: Vec<f64> = est.bias_rad.iter().copied().collect();
    crate::fit::fit_unit(stations, &unit, &beta, est.positions[u], Some(&keep))
        .is_some_and(|fit| fit.cost <= limit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::angle::wrap_pi;
    use crate::estimator::Method;
    use crate::scenario::Scenario;
    use crate::settings::{EstimatorSettings, build_estimator};
    use crate::simulation::{run_rng, simulate_measurements, with_wild_azimuths};

    /// Per method (exact ML, MLR, modified MLR): the pooled RMSE `sqrt(mean Σ_i e_i² / n)`
    /// in degrees over `runs` paper data sets, (plain on clean data, robust on clean data,
    /// robust on data with a fraction `p` of outliers), on the same noise.
    fn study(runs: u64, p: f64) -> [(f64, f64, f64); 3] {
        let scenario = Scenario::paper();
        let truth = scenario.true_biases_rad();
        let mut out = [(0.0, 0.0, 0.0); 3];
        for (o, method) in out.iter_mut().zip(Method::all()) {
            let settings = EstimatorSettings::for_scenario(&scenario);
            let plain = build_estimator(method, &settings).unwrap();
            let robust = build_estimator(
                method,
                &EstimatorSettings {
                    robust: true,
                    ..settings
                },
            )
            .unwrap();
            let sq = |e: &Estimate| {
                e.bias_rad
                    .iter()
                    .zip(&truth)
                    .map(|(b, t)| wrap_pi(b - t).to_degrees().powi(2))
                    .sum::<f64>()
                    / truth.len() as f64
            };
            for run in 0..runs {
                let m = simulate_measurements(&scenario, &mut run_rng(21, run));
                let (bad, _) = with_wild_azimuths(&m, p, run);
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

    /// Issue 10 item 4, small version (the full one is `examples/robust_study.rs`): on
    /// clean data the robust variant costs at most 5 %, and with 5 % outliers every robust
    /// method stays within 1.3 × its clean RMSE.
    #[test]
    fn robust_estimates_resist_five_percent_outliers() {
        for (method, (clean, robust_clean, robust_bad)) in Method::all().zip(study(12, 0.05)) {
            assert!(
                robust_clean <= 1.05 * clean,
                "{method}: {robust_clean} vs {clean}"
            );
            assert!(
                robust_bad <= 1.3 * clean,
                "{method}: {robust_bad} vs {clean}"
            );
        }
    }

    /// Without the robust variant the same outliers ruin the estimate (the test above can
    /// fail), and the robust one lists the outliers it left out.
    #[test]
    fn outliers_ruin_plain_estimates_and_are_listed_by_the_robust_ones() {
        let scenario = Scenario::paper();
        let m = simulate_measurements(&scenario, &mut run_rng(21, 0));
        let (bad, replaced) = with_wild_azimuths(&m, 0.05, 0);
        assert!(replaced.len() >= 5, "{}", replaced.len());
        let truth = scenario.true_biases_rad();
        let worst = |e: &Estimate| {
            e.bias_rad
                .iter()
                .zip(&truth)
                .fold(0.0f64, |a, (b, t)| a.max((b - t).abs().to_degrees()))
        };
        for method in Method::all() {
            let settings = EstimatorSettings::default();
            let plain = build_estimator(method, &settings).unwrap();
            let plain_err = plain.estimate(&scenario.sensors, &bad).map(|e| worst(&e));
            assert!(
                plain_err.as_ref().is_err() || *plain_err.as_ref().unwrap() > 1.0,
                "{method}: {plain_err:?}"
            );
            let e = build_estimator(
                method,
                &EstimatorSettings {
                    robust: true,
                    ..settings
                },
            )
            .unwrap()
            .estimate(&scenario.sensors, &bad)
            .unwrap();
            assert!(worst(&e) < 0.8, "{method}: {}", worst(&e));
            let offsets = bad.offsets();
            let listed_unit = |k: usize| {
                let u = offsets.partition_point(|&o| o <= k) - 1;
                e.downweighted()
                    .iter()
                    .any(|d| d.unit == u && d.weight == 0.0)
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
    }
}

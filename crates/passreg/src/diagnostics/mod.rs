//! Diagnostics of an estimate, for every method (math.md §10): how well the biases and
//! the re-fitted positions explain the measurements, how well the geometry determines the
//! biases, what was left out and why, and every warning a user should see.
//!
//! [`analyse`] evaluates, at the estimate's biases `β̂`:
//!
//! * each unit's position re-fitted to its bearings ([`crate::fit`]: the exact-ML position for
//!   `β̂`, so that the cost below means the same for exact ML and the MLRs);
//! * the cost `Σ (r/σ)²` over the measurements the estimator used, its degrees of freedom
//!   `dof = measurements used − 2 × units used − n` (`n` the sensors estimated) and the χ²
//!   p-value `P(χ²_dof > cost)` ([`chi_square_p_value`]); a p-value below
//!   0.001 is a warning;
//! * the scaled condition number of the bias information `J_β` at those positions
//!   (`κ` of math.md §10.2, the information scaled to unit diagonal); beyond 1e8 a warning;
//! * per sensor the residual RMS, plain and normalised, and with
//!   [`DiagnosticsOptions::estimate_sigma`] its noise estimated from the residuals with
//!   the degrees of freedom counted (math.md §10.4);
//! * suspected outliers: normalised residuals `|r/σ|` above the threshold
//!   `max(4, Φ⁻¹(1 − 0.01 / (2n)))` for `n` measurements used (4.2 for 300, 5.7 for a
//!   million: correct data flag a measurement with probability below 0.01);
//! * the units and measurements the estimator left out, grouped by reason;
//! * units whose position is within 0.001 of the sensor spread of a
//!   sensor that reports them (a warning: the bearing of a target at a sensor is undefined);
//! * the warnings, in words: these are what a front end prints, and nothing else.
//!
//! An estimate with a motion model (math.md §11) is analysed at its own tracks instead
//! (`motion.rs`): the residuals are the estimator's, at each row's position on its
//! target's track; `dof` = measurements − target parameters − sensors − offsets.

mod at_estimate;
mod findings;
mod motion;
pub(crate) mod uncertainty;

pub use crate::stats::chi_square_p_value;
pub use findings::{
    Diagnostics, DropReason, Dropped, DroppedGroup, NearSensor, Outlier, SensorResiduals,
    UnitDiagnosis,
};

use nalgebra::DMatrix;

use crate::angle::wrap_pi;
use crate::coverage::sensor_names;
use crate::estimator::{Estimate, MethodDetails};
use crate::fit::refit_positions;

use crate::measurements::Measurements;
use crate::observability::normal_quantile;
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

/// p-value of the χ² test below which the fit is a warning: the residuals are larger than
/// the σ's of the sensor file explain (a correct model gives such a p-value in one data
/// set in a thousand).
pub(crate) const P_VALUE_WARNING: f64 = 1e-3;

/// Scaled condition number of the bias information beyond which an estimate is a warning
/// ("the geometry barely determines the biases"): the library's
/// [`crate::information::ILL_CONDITIONED`]. The error threshold, at which the biases count
/// as not observable, is `1 / information::MIN_RECIPROCAL_CONDITION` = 1e12. Measured
/// (`passreg crlb … --format json`, at the true positions): the paper's scenario 4.5,
/// `four_sensors` 2.4, the blind-spot case `baseline_linger` 11.8, the paper's first 10
/// scans 6.5e4 and first 5 scans 1.2e5; three collinear sensors 50 km apart and a target
/// crossing 2000 km away (issue 10's case 6) 1.6e10–3.2e10. At 1e8 the worst-determined
/// combination of biases is known 1e4 times less well than the best.
pub(crate) const CONDITION_WARNING: f64 = crate::information::ILL_CONDITIONED;

/// A bias standard deviation (degrees) beyond which an estimate is a warning ("the data
/// barely determine the biases"): the paper's scenario has 0.16–0.26°; three collinear
/// sensors and a target 2000 km away (issue 10's case 6) about 100°.
pub(crate) const LARGE_STD_DEG: f64 = 10.0;

/// Smallest threshold of the normalised residual `|r/σ|` of a suspected outlier.
pub(crate) const OUTLIER_MIN_THRESHOLD: f64 = 4.0;

/// Probability that a data set of correct measurements shows at least one suspected
/// outlier (by the union bound over its measurements): see [`outlier_threshold`].
pub(crate) const OUTLIER_FALSE_ALARM: f64 = 0.01;

/// A unit used by the estimate is flagged, with a warning, when its re-fitted position is
/// closer to a sensor that reports it than this fraction of the largest distance between
/// two sensors (350 m in the paper's scenario, whose sensors are up to 350 km apart): the
/// bearing of a target at its own sensor is undefined, and such a measurement is more
/// likely the sensor's own platform, an echo or a wrong position than a target.
pub(crate) const NEAR_SENSOR_FRACTION: f64 = 1e-3;

/// The threshold of the normalised residual for `n` measurements used:
/// `max(4, Φ⁻¹(1 − 0.01 / (2n)))`, so that correct data of Gaussian noise flag a
/// measurement with probability below [`OUTLIER_FALSE_ALARM`] whatever their number (4.2
/// for 300 measurements, 5.7 for a million; residuals at the fit are smaller than the noise,
/// which makes false alarms rarer still).
pub(crate) fn outlier_threshold(n: usize) -> f64 {
    if n == 0 {
        return OUTLIER_MIN_THRESHOLD;
    }
    let q = normal_quantile(1.0 - OUTLIER_FALSE_ALARM / (2.0 * n as f64));
    q.max(OUTLIER_MIN_THRESHOLD)
}

/// What [`analyse`] computes beyond the defaults.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DiagnosticsOptions {
    /// Estimate each sensor's noise from the residuals (math.md §10.4).
    pub estimate_sigma: bool,
    /// Per measurement (in the order of the measurements), the weight a robust estimate
    /// gave it; reported with the outliers, and a weight of 0 leaves the measurement out of
    /// the cost and the fit. (A robust MLR's `MlrDetails::downweighted` is read as well.)
    pub weights: Option<Vec<f64>>,
}

/// Everything [`analyse`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The report's diagnostics.
    pub diagnostics: Diagnostics,
    /// Per unit, in unit order.
    pub units: Vec<UnitDiagnosis>,
    /// Per measurement (in the order of the measurements): `wrap(z − β̂ − h(x̂))` at the
    /// re-fitted position, radians; `NaN` where the unit has no fit or the sensor no bias.
    pub residual_rad: Vec<f64>,
    /// Per sensor with [`DiagnosticsOptions::estimate_sigma`]: the noise estimated from
    /// the residuals, radians (`None` for a sensor without residual degrees of freedom).
    pub sigma_rad_estimated: Option<Vec<Option<f64>>>,
    /// `J_β⁻¹` at the re-fitted positions (radians²; `NaN` rows and columns for sensors
    /// without a bias, and everywhere when `J_β` cannot be inverted).
    pub information_inverse_rad2: DMatrix<f64>,
    /// With [`DiagnosticsOptions::estimate_sigma`]: per measurement (in the order of the
    /// measurements) its leverage `h_j` (math.md §10.4; `NaN` for measurements not used).
    /// A used measurement's normalised residual `r/σ` has variance `1 − h_j`.
    pub leverage: Option<Vec<f64>>,
    /// Per measurement: the weight a robust estimate gave it (1 otherwise; 0 for a
    /// measurement it left out, which takes no part in the cost and the fit).
    pub weight: Vec<f64>,
}

/// The warning of a fit the χ² test rejects (`p` below 1e-3, `P_VALUE_WARNING`), if it does.
pub fn chi2_high_warning(cost: f64, dof: i64, p: Option<f64>) -> Option<Warning> {
    let p = p.filter(|&p| p < P_VALUE_WARNING)?;
    let p = if p > 0.0 {
        format!("p = {p:.1e}")
    } else {
        "p < 1e-300".into()
    };
    Some(Warning::new(
        WarningCode::Chi2High,
        format!(
            "the residuals are larger than the noise in the sensor file explains (χ² = {cost:.1} \
             for {dof} degrees of freedom, {p}): outliers, a wrong sigma_deg, or a moving \
             sensor"
        ),
    ))
}

/// The analysis of `estimate`, an estimate of the biases of `sensors` from
/// `measurements` (module docs). Sensors whose bias is `NaN` (see
/// [`crate::coverage::CoveredEstimate`]) count as not estimated: they are named in a
/// warning and have no residuals.
pub fn analyse(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    options: &DiagnosticsOptions,
) -> Analysis {
    analyse_with(sensors, measurements, estimate, options, true)
}

/// [`analyse`]; with `reuse` false every estimate is re-fitted and its `J_β` formed anew,
/// as for the MLRs (the reference the tests compare the exact-ML shortcut with).
fn analyse_with(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    options: &DiagnosticsOptions,
    reuse: bool,
) -> Analysis {
    if let MethodDetails::Ml(d) = &estimate.details
        && let Some(md) = d.motion.as_deref()
    {
        return motion::analyse_motion(sensors, measurements, estimate, d, md, options);
    }
    let pass = Pass::new(sensors, measurements, estimate, options);
    // A converged exact-ML estimate's own positions and information (`at_estimate.rs`).
    let own = if reuse && options.weights.is_none() {
        at_estimate::own_information(estimate, pass.all_kept)
    } else {
        None
    };
    let mut residual_rad = vec![f64::NAN; measurements.len()];
    let (fits, settled) = if own.is_some() {
        at_estimate::fits_at_estimate(
            pass.stations,
            measurements,
            &pass.beta,
            estimate,
            &mut residual_rad,
        )
    } else {
        (pass.fits(), Vec::new())
    };
    let units = pass.unit_diagnoses(fits);
    pass.residuals(&units, &settled, &mut residual_rad);
    let sums = pass.sums(&units, &residual_rad);
    let n_estimated = pass.estimated.iter().filter(|&&e| e).count();
    let dof = sums.measurements_used as i64 - 2 * sums.units_used as i64 - n_estimated as i64;
    let chi2_p_value = chi_square_p_value(sums.cost, dof as f64);
    let (condition, information_inverse_rad2) = match own {
        Some(own) => (own.condition, own.inverse_rad2),
        None => pass.information_inverse(&units),
    };
    let (residual_dof, leverage) = if options.estimate_sigma {
        pass.leverages(&units, &information_inverse_rad2)
    } else {
        (None, None)
    };
    let sigma_rad_estimated = options.estimate_sigma.then(|| {
        (0..sensors.len())
            .map(|i| {
                let dof = residual_dof.as_ref()?[i];
                (pass.estimated[i] && dof > 0.0).then(|| (sums.sum_r2[i] / dof).sqrt())
            })
            .collect()
    });
    let per_sensor = pass.per_sensor(&sums, residual_dof.as_deref());
    let threshold = outlier_threshold(sums.measurements_used);
    let outliers = pass.outliers(&units, &residual_rad, threshold);
    let dropped = pass.dropped(&units);
    let (near, near_sensor) = pass.near_sensor(&units);
    let warnings = pass.warnings(&Findings {
        cost: sums.cost,
        dof,
        chi2_p_value,
        condition,
        near,
        near_sensor: &near_sensor,
    });
    Analysis {
        diagnostics: Diagnostics {
            termination: estimate.termination,
            cost: sums.cost,
            dof,
            chi2_p_value,
            condition_number: condition.is_finite().then_some(condition),
            per_sensor,
            outliers,
            outlier_threshold: threshold,
            dropped,
            near_sensor,
            warnings,
        },
        units,
        residual_rad,
        sigma_rad_estimated,
        information_inverse_rad2,
        leverage,
        weight: pass.weight,
    }
}

/// The inputs of one [`analyse`] and what every step reads of them: the biases, which
/// sensors have one, and the weight of every measurement (which ones take part).
struct Pass<'a> {
    sensors: &'a [Sensor],
    /// The station table ([`Measurements::station_table`]): where each measurement was
    /// taken from (math.md §19; the sensors when none moved).
    stations: crate::measurements::StationTable<'a>,
    measurements: &'a Measurements,
    estimate: &'a Estimate,
    offsets: &'a [usize],
    /// `β̂` per sensor, radians (`NaN` for a sensor not estimated).
    beta: Vec<f64>,
    /// Per sensor: whether its bias is estimated.
    estimated: Vec<bool>,
    /// Per measurement: the weight a robust estimate gave it (1 otherwise); weight 0 is a
    /// measurement the estimate left out.
    weight: Vec<f64>,
    /// Whether the estimate was robust (weights given or down-weighted measurements).
    robust: bool,
    /// Per measurement: whether it takes part (weight above 0).
    keep: Vec<bool>,
    all_kept: bool,
    /// Per unit, the sensors of its measurements that take part (empty when all do).
    kept_sensors: Vec<Vec<u32>>,
    /// Per unit, their stations, in parallel (empty when all take part).
    kept_stations: Vec<Vec<u32>>,
}

/// The sums over the used measurements of [`analyse`].
struct Sums {
    cost: f64,
    units_used: usize,
    measurements_used: usize,
    /// Per sensor: measurements used.
    count: Vec<usize>,
    /// Per sensor: `Σ r²` (radians²) over its used measurements with a finite residual.
    sum_r2: Vec<f64>,
}

/// What the warnings of [`analyse`] are about, beyond its inputs.
struct Findings<'a> {
    cost: f64,
    dof: i64,
    chi2_p_value: Option<f64>,
    condition: f64,
    near: f64,
    near_sensor: &'a [NearSensor],
}

impl<'a> Pass<'a> {
    fn new(
        sensors: &'a [Sensor],
        measurements: &'a Measurements,
        estimate: &'a Estimate,
        options: &DiagnosticsOptions,
    ) -> Self {
        let beta: Vec<f64> = estimate.bias_rad.iter().copied().collect();
        let estimated: Vec<bool> = beta.iter().map(|b| b.is_finite()).collect();
        let offsets = measurements.offsets();
        let mut weight = match &options.weights {
            Some(w) if w.len() == measurements.len() => w.clone(),
            _ => vec![1.0; measurements.len()],
        };
        let mut robust = options.weights.is_some();
        for &crate::estimator::Downweighted {
            unit: u,
            sensor,
            weight: w,
        } in estimate.downweighted()
        {
            if let Some(k) = measurements
                .unit(u)
                .sensors
                .iter()
                .position(|&i| i == sensor)
            {
                weight[offsets[u] + k] = w;
                robust = true;
            }
        }
        let keep: Vec<bool> = weight.iter().map(|&w| w > 0.0).collect();
        let all_kept = keep.iter().all(|&k| k);
        let kept_of = |of: fn(&crate::measurements::Unit<'a>) -> &'a [u32]| -> Vec<Vec<u32>> {
            if all_kept {
                return Vec::new();
            }
            (0..measurements.n_units())
                .map(|u| {
                    let unit = measurements.unit(u);
                    (of(&unit).iter().zip(&keep[offsets[u]..offsets[u + 1]]))
                        .filter(|(_, k)| **k)
                        .map(|(&i, _)| i)
                        .collect()
                })
                .collect()
        };
        let kept_sensors = kept_of(|u| u.sensors);
        let kept_stations = kept_of(|u| u.stations);
        Pass {
            sensors,
            stations: measurements.station_table(sensors),
            measurements,
            estimate,
            offsets,
            beta,
            estimated,
            weight,
            robust,
            keep,
            all_kept,
            kept_sensors,
            kept_stations,
        }
    }

    /// The stations of unit `u`'s measurements that take part, parallel to
    /// [`Self::sensors_of`].
    fn stations_of(&self, u: usize) -> &[u32] {
        if self.all_kept {
            self.measurements.unit(u).stations
        } else {
            &self.kept_stations[u]
        }
    }

    /// The sensors of unit `u`'s measurements that take part.
    fn sensors_of(&self, u: usize) -> &[u32] {
        if self.all_kept {
            self.measurements.unit(u).sensors
        } else {
            &self.kept_sensors[u]
        }
    }

    /// Every unit's position re-fitted at `β̂` to the measurements that take part; units
    /// left out whole are fitted with all their bearings, to show their residuals.
    fn fits(&self) -> Vec<Option<crate::fit::UnitFit>> {
        let (sensors, measurements, offsets, keep) =
            (self.sensors, self.measurements, self.offsets, &self.keep);
        let mut fits = refit_positions(
            sensors,
            measurements,
            &self.beta,
            Some(&self.estimate.positions),
            (!self.all_kept).then_some(keep.as_slice()),
        );
        if !self.all_kept {
            for (u, fit) in fits.iter_mut().enumerate() {
                if fit.is_none() && !keep[offsets[u]..offsets[u + 1]].iter().any(|&k| k) {
                    *fit = crate::fit::fit_unit(
                        self.stations,
                        &measurements.unit(u),
                        &self.beta,
                        None,
                        None,
                    );
                }
            }
        }
        fits
    }

    /// Per unit: its fit, whether the estimator used it, and why not.
    fn unit_diagnoses(&self, fits: Vec<Option<crate::fit::UnitFit>>) -> Vec<UnitDiagnosis> {
        let (measurements, estimate, offsets) = (self.measurements, self.estimate, self.offsets);
        let (keep, estimated) = (&self.keep, &self.estimated);
        let skipped: std::collections::HashSet<usize> = match &estimate.details {
            MethodDetails::Mlr(d) => d.skipped_units.iter().copied().collect(),
            MethodDetails::Ml(_) => Default::default(),
        };
        let is_mlr = matches!(estimate.details, MethodDetails::Mlr(_));
        (0..measurements.n_units())
            .map(|u| {
                let unit = measurements.unit(u);
                let kept = &keep[offsets[u]..offsets[u + 1]];
                let taking_part = kept.iter().filter(|&&k| k).count();
                let used = estimate.positions.get(u).is_some_and(|p| p.is_some())
                    && taking_part >= 3
                    && unit.sensors.iter().all(|&i| estimated[i as usize]);
                let dropped = (!used).then(|| {
                    if unit
                        .sensors
                        .iter()
                        .filter(|&&i| estimated[i as usize])
                        .count()
                        < 3
                    {
                        DropReason::FewerThanThree
                    } else if taking_part < 3 {
                        DropReason::Downweighted
                    } else if is_mlr || skipped.contains(&u) {
                        DropReason::NoReferencePair
                    } else {
                        DropReason::NoIntersection
                    }
                });
                UnitDiagnosis {
                    fit: fits[u],
                    used,
                    dropped,
                }
            })
            .collect()
    }

    /// Per measurement: its residual at the re-fitted position (the estimate's where the
    /// unit has no fit), radians.
    /// Those of the units `settled` at the estimate's own positions are in place already.
    fn residuals(&self, units: &[UnitDiagnosis], settled: &[bool], residual_rad: &mut [f64]) {
        let (stations, measurements, offsets) = (self.stations, self.measurements, self.offsets);
        for (u, d) in units.iter().enumerate() {
            if settled.get(u) == Some(&true) {
                continue;
            }
            let unit = measurements.unit(u);
            let x = d.fit.map(|f| f.position).or(self.estimate.positions[u]);
            if let Some(x) = x {
                for (k, (&i, &z)) in unit.sensors.iter().zip(unit.azimuth_rad).enumerate() {
                    let s = stations.get(unit.stations[k] as usize);
                    residual_rad[offsets[u] + k] =
                        wrap_pi(z - self.beta[i as usize] - s.azimuth_to(&x));
                }
            }
        }
    }

    /// Cost, counts, per-sensor sums over the used measurements.
    fn sums(&self, units: &[UnitDiagnosis], residual_rad: &[f64]) -> Sums {
        let (sensors, measurements, offsets) = (self.sensors, self.measurements, self.offsets);
        let n = sensors.len();
        let mut cost = 0.0;
        let (mut units_used, mut measurements_used) = (0usize, 0usize);
        let mut count = vec![0usize; n];
        let mut sum_r2 = vec![0.0; n];
        for (u, d) in units.iter().enumerate() {
            if !d.used {
                continue;
            }
            units_used += 1;
            let unit = measurements.unit(u);
            for (k, &i) in unit.sensors.iter().enumerate() {
                if !self.keep[offsets[u] + k] {
                    continue;
                }
                measurements_used += 1;
                let r = residual_rad[offsets[u] + k];
                let i = i as usize;
                let w = 1.0 / sensors[i].sigma_rad.powi(2);
                if r.is_finite() {
                    cost += w * r * r;
                    sum_r2[i] += r * r;
                }
                count[i] += 1;
            }
        }
        Sums {
            cost,
            units_used,
            measurements_used,
            count,
            sum_r2,
        }
    }

    /// The scaled condition number of `J_β` at the re-fitted positions of the used units,
    /// over the estimated sensors, and its inverse (`NaN` where not estimated or singular).
    fn information_inverse(&self, units: &[UnitDiagnosis]) -> (f64, DMatrix<f64>) {
        let n = self.sensors.len();
        let info = crate::information::bias_information_at(
            self.stations,
            n,
            units
                .iter()
                .enumerate()
                .filter(|(_, d)| d.used)
                .filter_map(|(u, d)| {
                    d.fit
                        .map(|f| (f.position, self.sensors_of(u), self.stations_of(u)))
                }),
        );
        let kept: Vec<usize> = (0..n).filter(|&i| self.estimated[i]).collect();
        let sub = DMatrix::from_fn(kept.len(), kept.len(), |a, b| info[(kept[a], kept[b])]);
        let condition = if kept.is_empty() {
            f64::NAN
        } else {
            crate::information::scaled_condition_number(&sub)
        };
        let mut information_inverse_rad2 = DMatrix::from_element(n, n, f64::NAN);
        if condition.is_finite()
            && let Some(inv) = scaled_inverse(&sub)
        {
            for (a, &i) in kept.iter().enumerate() {
                for (b, &j) in kept.iter().enumerate() {
                    information_inverse_rad2[(i, j)] = inv[(a, b)];
                }
            }
        }
        (condition, information_inverse_rad2)
    }

    /// The residual degrees of freedom of each sensor and each used measurement's leverage
    /// (both `None` when `J_β⁻¹` is `NaN` throughout).
    #[allow(clippy::type_complexity)]
    fn leverages(
        &self,
        units: &[UnitDiagnosis],
        information_inverse_rad2: &DMatrix<f64>,
    ) -> (Option<Vec<f64>>, Option<Vec<f64>>) {
        if !information_inverse_rad2.iter().any(|v| v.is_finite()) {
            return (None, None);
        }
        let (measurements, offsets) = (self.measurements, self.offsets);
        let mut dof_i = vec![0.0; self.sensors.len()];
        let mut all = vec![f64::NAN; measurements.len()];
        let mut lev = Vec::new();
        for (u, d) in units.iter().enumerate() {
            let (true, Some(fit)) = (d.used, d.fit) else {
                continue;
            };
            let unit = measurements.unit(u);
            uncertainty::leverages(
                self.stations,
                self.sensors_of(u),
                self.stations_of(u),
                &fit.position,
                information_inverse_rad2,
                &mut lev,
            );
            let kept = (0..unit.len()).filter(|&k| self.keep[offsets[u] + k]);
            for (k, h) in kept.zip(&lev) {
                dof_i[unit.sensors[k] as usize] += 1.0 - h;
                all[offsets[u] + k] = *h;
            }
        }
        (Some(dof_i), Some(all))
    }

    /// Per sensor: the residual statistics.
    fn per_sensor(&self, sums: &Sums, residual_dof: Option<&[f64]>) -> Vec<SensorResiduals> {
        self.sensors
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let rms =
                    (sums.count[i] > 0).then(|| (sums.sum_r2[i] / sums.count[i] as f64).sqrt());
                SensorResiduals {
                    id: s.id.clone(),
                    measurements_used: sums.count[i],
                    residual_rms_deg: rms.map(f64::to_degrees),
                    normalized_rms: rms.map(|r| r / s.sigma_rad),
                    residual_dof: residual_dof.map(|d| d[i]),
                }
            })
            .collect()
    }

    /// Unit `u`'s target label, when the measurements name their targets.
    fn target_of(&self, u: usize) -> Option<String> {
        let m = self.measurements;
        m.has_named_targets()
            .then(|| m.target_label(m.unit_keys()[u]).to_owned())
    }

    /// Suspected outliers, largest normalised residual first: beyond `threshold` in a used
    /// unit, or down-weighted by a robust estimate.
    fn outliers(
        &self,
        units: &[UnitDiagnosis],
        residual_rad: &[f64],
        threshold: f64,
    ) -> Vec<Outlier> {
        let (measurements, offsets) = (self.measurements, self.offsets);
        let mut outliers = Vec::new();
        for (u, d) in units.iter().enumerate() {
            let unit = measurements.unit(u);
            for (k, &i) in unit.sensors.iter().enumerate() {
                let j = offsets[u] + k;
                let r = residual_rad[j];
                let s = &self.sensors[i as usize];
                let z = r / s.sigma_rad;
                let listed = (d.used && self.keep[j] && z.abs() > threshold)
                    || (self.robust && self.weight[j] < 1.0 && z.is_finite());
                if listed {
                    outliers.push(Outlier {
                        target: self.target_of(u),
                        at: measurements.unit_at(u),
                        sensor: s.id.clone(),
                        residual_deg: r.to_degrees(),
                        normalized_residual: z,
                        weight: self.robust.then_some(self.weight[j]),
                    });
                }
            }
        }
        outliers.sort_by(|a, b| {
            b.normalized_residual
                .abs()
                .total_cmp(&a.normalized_residual.abs())
        });
        outliers
    }

    /// What was left out, grouped by reason.
    fn dropped(&self, units: &[UnitDiagnosis]) -> Dropped {
        let mut groups: std::collections::BTreeMap<DropReason, (usize, usize)> = Default::default();
        for (u, d) in units.iter().enumerate() {
            if let Some(r) = d.dropped {
                let g = groups.entry(r).or_default();
                g.0 += 1;
                g.1 += self.measurements.unit(u).len();
            } else if d.used {
                // Measurements a robust estimate left out of a unit it used.
                let out = self.keep[self.offsets[u]..self.offsets[u + 1]]
                    .iter()
                    .filter(|&&k| !k)
                    .count();
                if out > 0 {
                    groups.entry(DropReason::Downweighted).or_default().1 += out;
                }
            }
        }
        let details: Vec<DroppedGroup> = groups
            .iter()
            .map(|(r, &(units, measurements))| DroppedGroup {
                reason: r.text().into(),
                units,
                measurements,
            })
            .collect();
        Dropped {
            units: details.iter().map(|g| g.units).sum(),
            measurements: details.iter().map(|g| g.measurements).sum(),
            reasons: details.iter().map(|g| g.reason.clone()).collect(),
            details,
        }
    }

    /// The distance below which a unit is next to a sensor ([`NEAR_SENSOR_FRACTION`] of
    /// the sensors' spread), and the used units next to a sensor that reports them.
    fn near_sensor(&self, units: &[UnitDiagnosis]) -> (f64, Vec<NearSensor>) {
        let stations = self.stations;
        let near = NEAR_SENSOR_FRACTION * crate::at_sensor::station_spread(stations);
        let mut near_sensor = Vec::new();
        for (u, d) in units.iter().enumerate() {
            let (true, Some(fit)) = (d.used, d.fit) else {
                continue;
            };
            for &i in self.stations_of(u) {
                let s = stations.get(i as usize);
                let distance = (fit.position - s.position).norm();
                if distance < near || crate::geometry::at_position(&s.position, &fit.position) {
                    let cov = uncertainty::position_covariance(
                        stations,
                        self.sensors_of(u),
                        self.stations_of(u),
                        &fit.position,
                        &self.estimate.covariance_rad2,
                    );
                    near_sensor.push(NearSensor {
                        target: self.target_of(u),
                        at: self.measurements.unit_at(u),
                        sensor: s.sensor.id.clone(),
                        distance,
                        position_std: cov.map(|c| c.symmetric_eigenvalues().max().max(0.0).sqrt()),
                    });
                }
            }
        }
        (near, near_sensor)
    }

    /// The warnings: the estimator's own first, then those of the analysis.
    fn warnings(&self, f: &Findings<'_>) -> Vec<Warning> {
        let (sensors, estimate) = (self.sensors, self.estimate);
        let (cost, dof, condition, near) = (f.cost, f.dof, f.condition, f.near);
        let mut warnings = estimate.warnings.clone();
        if !estimate.termination.is_converged() {
            warnings.push(Warning::new(
                WarningCode::NotConverged,
                format!(
                    "{} did not converge after {} iterations ({}); the estimate is printed as it \
                     stands",
                    estimate.method.label(),
                    estimate.iterations,
                    estimate.termination
                ),
            ));
        }
        let without: Vec<usize> = (0..sensors.len()).filter(|&i| !self.estimated[i]).collect();
        if !without.is_empty() {
            warnings.push(Warning::new(
                WarningCode::SensorWithoutData,
                format!(
                    "sensor(s) {} have no usable measurement (none in a scan seen by three or more \
             sensors): left out, their biases are not estimated",
                    sensor_names(sensors, &without)
                ),
            ));
        }
        warnings.extend(chi2_high_warning(cost, dof, f.chi2_p_value));
        if condition.is_nan() || condition > CONDITION_WARNING {
            warnings.push(Warning::new(
                WarningCode::PoorGeometry,
                format!(
                    "the geometry barely determines the biases: condition number {} of the bias \
             information (a warning beyond {CONDITION_WARNING:.0e}); the standard deviations \
             and the biases may be far off",
                    if condition.is_finite() {
                        format!("{condition:.2e}")
                    } else {
                        "infinite".into()
                    }
                ),
            ));
        }
        warnings.extend(large_std_warning(sensors, estimate, &self.estimated));
        if let Some(first) = f.near_sensor.first() {
            let units_near = {
                let mut k: Vec<(Option<&String>, &crate::measurements::UnitAt)> = f
                    .near_sensor
                    .iter()
                    .map(|m| (m.target.as_ref(), &m.at))
                    .collect();
                k.dedup();
                k.len()
            };
            warnings.push(Warning::new(WarningCode::NearSensor, format!(
                "{units_near} unit(s) lie within {near:.4} of a sensor that reports them ({} of the \
             largest distance between sensors; first: {}{} {}, {:.4} from {}): the bearing of \
             a target at its own sensor is undefined; is it the sensor's own platform?",
                NEAR_SENSOR_FRACTION,
                first
                    .target
                    .as_ref()
                    .map(|t| format!("target {t} "))
                    .unwrap_or_default(),
                first.at.key(),
                first.at,
                first.distance,
                first.sensor
            )));
        }
        warnings
    }
}

/// The warning for a bias standard deviation beyond [`LARGE_STD_DEG`] among the sensors
/// `estimated`: a std of tens of degrees is no answer, whatever the condition number (which
/// is scale-free: it does not see that every bias is poorly known).
fn large_std_warning(
    sensors: &[Sensor],
    estimate: &Estimate,
    estimated: &[bool],
) -> Option<Warning> {
    let std = estimate.std_rad();
    let (i, worst) = (0..sensors.len())
        .filter(|&i| estimated[i] && std[i].is_finite())
        .map(|i| (i, std[i].to_degrees()))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    (worst > LARGE_STD_DEG).then(|| {
        Warning::new(
            WarningCode::LargeStd,
            format!(
                "the data barely determine the biases: the standard deviation of sensor {}'s \
             bias is {worst:.1}° (a warning beyond {LARGE_STD_DEG}°); the estimate says little \
             about the biases",
                sensors[i].id
            ),
        )
    })
}

/// `J⁻¹` through the scaled matrix `D^{-1/2} J D^{-1/2}` (Cholesky), or `None` when it is
/// not positive definite.
fn scaled_inverse(info: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = info.nrows();
    let d: Vec<f64> = (0..n).map(|i| 1.0 / info[(i, i)].sqrt()).collect();
    let scaled = DMatrix::from_fn(n, n, |i, j| info[(i, j)] * d[i] * d[j]);
    let inv = scaled.cholesky()?.inverse();
    Some(DMatrix::from_fn(n, n, |i, j| {
        0.5 * (inv[(i, j)] + inv[(j, i)]) * d[i] * d[j]
    }))
}

#[cfg(test)]
mod tests;

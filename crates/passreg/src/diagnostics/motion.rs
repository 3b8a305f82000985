//! The diagnostics of an estimate with a motion model (math.md §10 at the tracks of §11):
//! the residuals are the estimator's own, each row against its target's position at the
//! row's true time ([`MotionDetails::residual_rad`]); the cost is the estimator's (for NCV
//! the posterior cost `Φ` with the prior's terms); `dof` = measurements used − target
//! parameters − sensors estimated − clock offsets estimated; the condition number is that
//! of the information of every global unknown (biases and offsets). A unit is used when its
//! target is; units of targets left out are listed as dropped. The noise estimate
//! ([`DiagnosticsOptions::estimate_sigma`]) is math.md §10.4's with the rows' leverages at
//! the tracks ([`MotionDetails::leverage`], math.md §11 "Leverages"):
//! `σ̂_i² = Σ_{j∈i} r_j² / ν_i`, `ν_i = Σ_{j∈i} (1 − h_j)`.

use nalgebra::DMatrix;

use super::{
    Analysis, CONDITION_WARNING, Diagnostics, DiagnosticsOptions, DropReason, Dropped,
    DroppedGroup, NEAR_SENSOR_FRACTION, NearSensor, Outlier, P_VALUE_WARNING, SensorResiduals,
    UnitDiagnosis, chi_square_p_value, outlier_threshold,
};
use crate::estimator::{Estimate, MlDetails};
use crate::measurements::Measurements;
use crate::motion::MotionDetails;
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

/// The analysis of `estimate`, made with a motion model (module docs).
pub(super) fn analyse_motion(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    ml: &MlDetails,
    md: &MotionDetails,
    options: &DiagnosticsOptions,
) -> Analysis {
    let n = sensors.len();
    let offsets = measurements.offsets();
    let residual_rad = if md.residual_rad.len() == measurements.len() {
        md.residual_rad.clone()
    } else {
        vec![f64::NAN; measurements.len()]
    };
    // The rows a robust estimate left out (weight 0): no residual, no part in the sums.
    let mut weight = vec![1.0; measurements.len()];
    for d in estimate.downweighted() {
        if let Some(k) = measurements
            .unit(d.unit)
            .sensors
            .iter()
            .position(|&i| i == d.sensor)
        {
            weight[offsets[d.unit] + k] = d.weight;
        }
    }
    let units: Vec<UnitDiagnosis> = (0..measurements.n_units())
        .map(|u| {
            let used = estimate.positions.get(u).is_some_and(|p| p.is_some());
            let rows = offsets[u]..offsets[u + 1];
            let reason = if rows.clone().all(|j| weight[j] == 0.0) {
                DropReason::Downweighted
            } else {
                DropReason::TargetLeftOut
            };
            UnitDiagnosis {
                fit: None,
                used,
                dropped: (!used).then_some(reason),
            }
        })
        .collect();
    // A sensor left out for want of data (`NaN` bias, crate::coverage) has no residuals and
    // takes no part in the degrees of freedom.
    let estimated: Vec<bool> = estimate.bias_rad.iter().map(|b| b.is_finite()).collect();
    let n_estimated = estimated.iter().filter(|&&e| e).count();
    let mut count = vec![0usize; n];
    let mut sum_r2 = vec![0.0; n];
    let mut measurements_used = 0usize;
    for (u, d) in units.iter().enumerate() {
        if !d.used {
            continue;
        }
        for (k, &i) in measurements.unit(u).sensors.iter().enumerate() {
            let j = offsets[u] + k;
            if weight[j] == 0.0 || !estimated[i as usize] {
                continue;
            }
            let r = residual_rad[j];
            if r.is_finite() {
                sum_r2[i as usize] += r * r;
            }
            count[i as usize] += 1;
            measurements_used += 1;
        }
    }
    let cost = estimate.cost.unwrap_or(f64::NAN);
    let n_offsets = md
        .time_offset_s
        .iter()
        .filter(|o| o.is_some())
        .count()
        .saturating_sub(1);
    let dof = measurements_used as i64
        - md.target_parameters as i64
        - n_estimated as i64
        - n_offsets as i64;
    let chi2_p_value = chi_square_p_value(cost, dof as f64);
    let condition = ml.condition_number;

    // The noise estimate: each sensor's share of the residual degrees of freedom.
    let leverage = (options.estimate_sigma && md.leverage.len() == measurements.len())
        .then(|| md.leverage.clone());
    let residual_dof: Option<Vec<f64>> = leverage
        .as_ref()
        .map(|h| crate::motion::residual_dof(h, measurements.sensor_indices(), n));
    let sigma_rad_estimated = residual_dof.as_ref().map(|nu| {
        (0..n)
            .map(|i| (nu[i] > 0.0).then(|| (sum_r2[i] / nu[i]).sqrt()))
            .collect()
    });
    let per_sensor = sensors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let rms = (count[i] > 0).then(|| (sum_r2[i] / count[i] as f64).sqrt());
            SensorResiduals {
                id: s.id.clone(),
                measurements_used: count[i],
                residual_rms_deg: rms.map(f64::to_degrees),
                normalized_rms: rms.map(|r| r / s.sigma_rad),
                residual_dof: residual_dof.as_ref().map(|nu| nu[i]),
            }
        })
        .collect();

    let threshold = outlier_threshold(measurements_used);
    let outliers = outliers(
        sensors,
        measurements,
        &units,
        &residual_rad,
        &weight,
        threshold,
    );
    let dropped = dropped(measurements, &units, &weight);
    let (near, near_sensor) = near_sensor(sensors, measurements, estimate);
    let warnings = warnings(
        sensors,
        estimate,
        md,
        &Fit {
            cost,
            dof,
            chi2_p_value,
            condition,
        },
        near,
        &near_sensor,
    );

    Analysis {
        diagnostics: Diagnostics {
            termination: estimate.termination,
            cost,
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
        information_inverse_rad2: if estimate.covariance_rad2.nrows() == n {
            estimate.covariance_rad2.clone()
        } else {
            DMatrix::from_element(n, n, f64::NAN)
        },
        leverage,
        weight,
    }
}

/// Unit `u`'s target label, when the measurements name their targets.
fn target_of(measurements: &Measurements, u: usize) -> Option<String> {
    measurements.has_named_targets().then(|| {
        measurements
            .target_label(measurements.unit_keys()[u])
            .to_owned()
    })
}

/// The used measurements whose normalised residual is beyond `threshold`, and those a
/// robust estimate left out (`weight` 0, with their residual at the track), largest first.
fn outliers(
    sensors: &[Sensor],
    measurements: &Measurements,
    units: &[UnitDiagnosis],
    residual_rad: &[f64],
    weight: &[f64],
    threshold: f64,
) -> Vec<Outlier> {
    let offsets = measurements.offsets();
    let robust = weight.iter().any(|&w| w < 1.0);
    let mut outliers = Vec::new();
    for (u, d) in units.iter().enumerate() {
        for (k, &i) in measurements.unit(u).sensors.iter().enumerate() {
            let j = offsets[u] + k;
            let r = residual_rad[j];
            let s = &sensors[i as usize];
            let z = r / s.sigma_rad;
            let listed = (d.used && weight[j] > 0.0 && z.abs() > threshold)
                || (weight[j] < 1.0 && z.is_finite());
            if listed {
                outliers.push(Outlier {
                    target: target_of(measurements, u),
                    at: measurements.unit_at(u),
                    sensor: s.id.clone(),
                    residual_deg: r.to_degrees(),
                    normalized_residual: z,
                    weight: robust.then_some(weight[j]),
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

/// The units of the targets left out, and the rows a robust estimate left out (weight
/// 0), grouped by reason.
fn dropped(measurements: &Measurements, units: &[UnitDiagnosis], weight: &[f64]) -> Dropped {
    let offsets = measurements.offsets();
    let mut groups: std::collections::BTreeMap<DropReason, (usize, usize)> = Default::default();
    for (u, d) in units.iter().enumerate() {
        if let Some(r) = d.dropped {
            let g = groups.entry(r).or_default();
            g.0 += 1;
            g.1 += measurements.unit(u).len();
        } else {
            let out = (offsets[u]..offsets[u + 1])
                .filter(|&j| weight[j] == 0.0)
                .count();
            if out > 0 {
                groups.entry(DropReason::Downweighted).or_default().1 += out;
            }
        }
    }
    let details: Vec<DroppedGroup> = groups
        .into_iter()
        .map(|(r, (units, measurements))| DroppedGroup {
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

/// The distance below which a track position is next to a sensor, and the track positions
/// next to a sensor that reports them.
fn near_sensor(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
) -> (f64, Vec<NearSensor>) {
    // Track positions next to a sensor that reports them.
    let spread = sensors
        .iter()
        .flat_map(|a| {
            sensors
                .iter()
                .map(move |b| (a.position - b.position).norm())
        })
        .fold(0.0f64, f64::max);
    let near = NEAR_SENSOR_FRACTION * spread;
    let mut near_sensor = Vec::new();
    for (u, p) in estimate.positions.iter().enumerate() {
        let Some(p) = p else { continue };
        for &i in measurements.unit(u).sensors {
            let s = &sensors[i as usize];
            let distance = (p - s.position).norm();
            if distance < near {
                near_sensor.push(NearSensor {
                    target: target_of(measurements, u),
                    at: measurements.unit_at(u),
                    sensor: s.id.clone(),
                    distance,
                    position_std: None,
                });
            }
        }
    }

    (near, near_sensor)
}

/// The fit's figures the warnings speak of.
struct Fit {
    cost: f64,
    dof: i64,
    chi2_p_value: Option<f64>,
    condition: f64,
}

/// The warnings: the estimator's own first, then those of the analysis.
fn warnings(
    sensors: &[Sensor],
    estimate: &Estimate,
    md: &MotionDetails,
    fit: &Fit,
    near: f64,
    near_sensor: &[NearSensor],
) -> Vec<Warning> {
    let Fit {
        cost,
        dof,
        chi2_p_value,
        condition,
    } = *fit;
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
    if let Some(p) = chi2_p_value
        && p < P_VALUE_WARNING
    {
        let p = if p > 0.0 {
            format!("p = {p:.1e}")
        } else {
            "p < 1e-300".into()
        };
        warnings.push(Warning::new(
            WarningCode::Chi2High,
            format!(
                "the residuals are larger than the noise in the sensor file and the motion model \
             explain (χ² = {cost:.1} for {dof} degrees of freedom, {p}): outliers, a wrong \
             sigma_deg, a manoeuvring target (motion {}; with ncv a larger process noise), or \
             clock offsets",
                md.motion.name()
            ),
        ));
    }
    if !condition.is_finite() || condition > CONDITION_WARNING {
        warnings.push(Warning::new(
            WarningCode::PoorGeometry,
            format!(
                "the geometry barely determines the biases (and offsets): condition number {} of \
             their information (a warning beyond {CONDITION_WARNING:.0e}); the standard \
             deviations and the biases may be far off",
                if condition.is_finite() {
                    format!("{condition:.2e}")
                } else {
                    "infinite".into()
                }
            ),
        ));
    }
    let estimated: Vec<bool> = estimate.bias_rad.iter().map(|b| b.is_finite()).collect();
    warnings.extend(super::large_std_warning(sensors, estimate, &estimated));
    warnings.extend(score_warnings(sensors, md));
    if let Some(first) = near_sensor.first() {
        warnings.push(Warning::new(
            WarningCode::NearSensor,
            format!(
                "{} track position(s) lie within {near:.4} of a sensor that reports them (first: \
             {}{} {}, {:.4} from {}): the bearing of a target at its own sensor is undefined",
                near_sensor.len(),
                first
                    .target
                    .as_ref()
                    .map(|t| format!("target {t} "))
                    .unwrap_or_default(),
                first.at.key(),
                first.at,
                first.distance,
                first.sensor
            ),
        ));
    }
    warnings
}

/// The p-value below which a score test (math.md §11, "Score tests") is a warning.
pub(crate) const SCORE_P_WARNING: f64 = 1e-3;

/// The warnings of the significant score tests of `md`: a clock offset (with its size and
/// the flag that estimates it), a σ scale (with its factor).
fn score_warnings(sensors: &[Sensor], md: &MotionDetails) -> Vec<Warning> {
    let reference = sensors[md.time_reference].id.as_str();
    let mut out = Vec::new();
    for (s, t) in sensors.iter().zip(&md.clock_offset_tests) {
        let Some(t) = t.filter(|t| t.p_value < SCORE_P_WARNING) else {
            continue;
        };
        let how = match md.motion {
            crate::motion::Motion::Ncv => {
                "ncv's tracks absorb part of an offset, so it may be larger; estimate it with \
                 --estimate-time-offsets, or correct the sensor's time stamps"
            }
            _ => "estimate it with --estimate-time-offsets, or correct the sensor's time stamps",
        };
        out.push(Warning::new(
            WarningCode::ClockOffset,
            format!(
                "the clock of sensor {} seems offset from {reference}'s by about {:+.2} s (± {:.2} s; \
                 score test p = {:.1e}): {how}",
                s.id, t.size, t.std, t.p_value
            ),
        ));
    }
    for (s, t) in sensors.iter().zip(&md.sigma_scale_tests) {
        let Some(t) = t.filter(|t| t.p_value < SCORE_P_WARNING) else {
            continue;
        };
        out.push(Warning::new(
            WarningCode::SigmaScale,
            format!(
                "the residuals of sensor {} are {} than its sigma_deg explains (score test of a \
                 σ scale p = {:.1e}): about {:.2} × its σ",
                s.id,
                if t.size > 0.0 { "larger" } else { "smaller" },
                t.p_value,
                // `size` is the log of the σ scale (score.rs).
                t.size.exp()
            ),
        ));
    }
    out
}

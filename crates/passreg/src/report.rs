//! Results in the form of the interface contract (docs/spec/interface.md): the JSON of
//! `estimate` and of `crlb`, in **degrees**, and the rows of `estimate --registered` and
//! `--positions` ([`tables`]). The command line and the Python package both serialise
//! these types, so that they give the same keys and values for the same data. How a report
//! is rendered as text is the front end's business.
//!
//! Numbers a user gave in degrees are reported as given (`true_bias_deg` 3, not
//! 3.0000000000000004: [`degrees_exact`]); `bias_deg` and `error_deg` are wrapped to
//! (−180°, 180°] ([`wrap_deg`]). A sensor without usable data (see [`crate::settings::estimate_covered`]) has
//! `bias_deg`, `std_deg` and its row and column of `covariance_deg2` `null`.

pub mod beacons;
pub mod tables;

use nalgebra::DMatrix;
use serde::{Deserialize, Deserializer, Serialize};

use crate::bound::{Bound, Crlb, MotionCrlb};
use crate::diagnostics::{Analysis, CONDITION_WARNING, Diagnostics, DiagnosticsOptions, analyse};
use crate::estimator::{Estimate, Method, MethodDetails};
use crate::io::degrees_exact;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::settings::EstimatorSettings;
use crate::warning::{Warning, WarningCode};

/// A field that may be absent or `null`: absent is `None`, `null` is `Some(None)` (serde
/// reads both as `None` otherwise).
fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Option<f64>>, D::Error> {
    Option::<f64>::deserialize(d).map(Some)
}

/// Wraps an angle in degrees to (−180°, 180°]; values in range are returned unchanged.
pub fn wrap_deg(d: f64) -> f64 {
    if (d > -180.0 && d <= 180.0) || !d.is_finite() {
        return d;
    }
    let mut w = d - 360.0 * ((d + 180.0) / 360.0).floor();
    if w <= -180.0 {
        w += 360.0;
    } else if w > 180.0 {
        w -= 360.0;
    }
    w
}

/// One sensor's line of an [`EstimateReport`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorEstimate {
    /// Sensor id.
    pub id: String,
    /// Estimated bias β̂, degrees, wrapped to (−180°, 180°]; `null` for a sensor without
    /// usable data.
    pub bias_deg: Option<f64>,
    /// Its standard deviation from the estimator's covariance, degrees (`null` likewise).
    pub std_deg: Option<f64>,
    /// The true bias from the sensor file, when it has one, as written there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_bias_deg: Option<f64>,
    /// `bias_deg − true_bias_deg` wrapped to (−180°, 180°], when the truth is known
    /// (`null` when the bias is not estimated).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub error_deg: Option<Option<f64>>,
    /// With the noise estimate: σ estimated from the residuals, degrees (`null` when the
    /// sensor has no residual degrees of freedom).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "present"
    )]
    pub sigma_deg_estimated: Option<Option<f64>>,
    /// With clock offsets estimated (math.md §11): the sensor's offset `δ_i`, seconds (0
    /// for the reference sensor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset_s: Option<f64>,
    /// Its standard deviation, seconds (0 for the reference).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset_std_s: Option<f64>,
    /// With a magnetic north (`--north magnetic`): the declination added to the sensor's
    /// azimuths, degrees east, the mean over its measurements (math.md §14.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub declination_deg: Option<f64>,
    /// The smallest declination applied, when they vary by more than 0.01°.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub declination_min_deg: Option<f64>,
    /// The largest, likewise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub declination_max_deg: Option<f64>,
}

/// Wall times of a command's phases, seconds (the only numbers that change between
/// identical runs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EstimateTimings {
    /// Reading the input files.
    pub read_s: f64,
    /// The estimation alone.
    pub solve_s: f64,
}

/// The settings an estimate used, those that apply to its method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportSettings {
    /// MLR / modified MLR: the stopping threshold ε, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epsilon_deg: Option<f64>,
    /// The iteration limit.
    pub max_iterations: usize,
    /// Modified MLR: γ_min, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_crossing_deg: Option<f64>,
    /// MLR / modified MLR: the primary pair (sensor ids).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub primary: Option<[String; 2]>,
    /// Whether the estimate was robust (`--robust`; stated only when it was).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub robust: bool,
    /// The motion settings of exact ML with a motion model or known tracks (math.md §11);
    /// absent without.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSettings>,
    /// The grouping tolerance of timestamped rows into units, seconds (`--time-tolerance`),
    /// when one was used; set by the front end that read the file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_tolerance_s: Option<f64>,
    /// Exact ML: the std of the prior on every bias, degrees (`--bias-prior-std-deg`), when
    /// given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_prior_std_deg: Option<f64>,
    /// Exact ML with a bias prior (math.md §15): the prior of each sensor that has one
    /// (from the flag or the sensor file's columns); absent without a prior.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_prior: Option<Vec<SensorPrior>>,
}

/// The bias prior of one sensor (an entry of `settings.bias_prior`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorPrior {
    /// The sensor's id.
    pub sensor: String,
    /// The prior's mean, degrees.
    pub mean_deg: f64,
    /// The prior's standard deviation, degrees.
    pub std_deg: f64,
}

/// The prior of each sensor that has one (math.md §15), with the flag's `default_std_rad`.
fn sensor_priors(sensors: &[Sensor], default_std_rad: Option<f64>) -> Option<Vec<SensorPrior>> {
    let p: Vec<SensorPrior> = sensors
        .iter()
        .filter_map(|s| {
            s.bias_prior_rad(default_std_rad)
                .map(|(m, sd)| SensorPrior {
                    sensor: s.id.clone(),
                    mean_deg: degrees_exact(m) + 0.0,
                    std_deg: degrees_exact(sd),
                })
        })
        .collect();
    (!p.is_empty()).then_some(p)
}

/// The motion settings of an estimate (the `settings.motion` object).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionSettings {
    /// `none`, `cv` or `ncv` (`none` with known tracks alone).
    pub model: crate::motion::Motion,
    /// NCV: the process noise `q`, length²/time³.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub process_noise: Option<f64>,
    /// Seconds per scan, for measurements with scans.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scan_period_s: Option<f64>,
    /// Whether clock offsets were estimated.
    pub estimate_time_offsets: bool,
    /// With offsets: the id of the reference sensor (its offset is 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_reference: Option<String>,
    /// With known tracks: how many targets are known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub known_targets: Option<usize>,
}

impl MotionSettings {
    /// The motion settings of `settings` for `measurements` (`None` without a motion model
    /// or known tracks); `estimated[i]` tells whether sensor `i` took part (the default
    /// reference of the clock offsets is the first that did).
    pub fn new(
        settings: &crate::motion::MotionConfig,
        sensors: &[Sensor],
        estimated: &[bool],
        measurements: &Measurements,
    ) -> Option<Self> {
        let mut s = Self::for_config(settings, measurements.time_axis().is_some())?;
        if settings.estimate_time_offsets && s.time_reference.is_none() {
            s.time_reference = sensors
                .iter()
                .zip(estimated)
                .find(|(_, e)| **e)
                .map(|(s, _)| s.id.clone());
        }
        Some(s)
    }

    /// The motion settings of `settings` for data with times (`timed`) or scans, the
    /// reference sensor named only when `settings` names it (`None` without a motion model
    /// or known tracks).
    pub fn for_config(settings: &crate::motion::MotionConfig, timed: bool) -> Option<Self> {
        settings.is_active().then(|| MotionSettings {
            model: settings.motion,
            process_noise: (settings.motion == crate::motion::Motion::Ncv)
                .then_some(settings.process_noise),
            scan_period_s: (!timed).then_some(settings.scan_period_s),
            estimate_time_offsets: settings.estimate_time_offsets,
            time_reference: settings
                .time_reference
                .clone()
                .filter(|_| settings.estimate_time_offsets),
            known_targets: settings.known_tracks.as_ref().map(|k| {
                let mut t: Vec<&str> = k.points.iter().map(|p| p.target.as_str()).collect();
                t.sort_unstable();
                t.dedup();
                t.len()
            }),
        })
    }
}

impl ReportSettings {
    /// The settings of `method` with `settings`; `estimated[i]` tells whether sensor `i`
    /// took part (the default primary pair is the first two that did).
    pub fn new(
        method: Method,
        settings: &EstimatorSettings,
        sensors: &[Sensor],
        estimated: &[bool],
    ) -> Self {
        let c = method.capabilities();
        let primary = c.primary_pair.then(|| {
            let (a, b) = settings.primary.unwrap_or_else(|| {
                let mut it = (0..sensors.len()).filter(|&i| estimated[i]);
                (it.next().unwrap_or(0), it.next().unwrap_or(1))
            });
            let id = |i: usize| sensors.get(i).map_or_else(String::new, |s| s.id.clone());
            [id(a), id(b)]
        });
        ReportSettings {
            epsilon_deg: c
                .stopping_threshold
                .then(|| degrees_exact(settings.epsilon_rad)),
            max_iterations: settings
                .max_iterations
                .unwrap_or(method.description().default_max_iterations),
            min_crossing_deg: c
                .min_crossing
                .then(|| degrees_exact(settings.min_crossing_rad)),
            primary,
            robust: settings.robust,
            motion: None,
            time_tolerance_s: None,
            bias_prior_std_deg: settings
                .bias_prior_std_rad
                .filter(|_| c.bias_prior)
                .map(degrees_exact),
            bias_prior: c
                .bias_prior
                .then(|| sensor_priors(sensors, settings.bias_prior_std_rad))
                .flatten(),
        }
    }
}

/// The settings block of the `montecarlo` JSON (the command line's and Python's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloSettings {
    /// The methods, in the order run.
    pub methods: Vec<Method>,
    /// The MLRs' ε used, degrees.
    pub epsilon_deg: f64,
    /// γ_min as given (or the default), degrees.
    pub min_crossing_deg: f64,
    /// Scans between the points of the accuracy curves (0: none).
    pub scan_step: usize,
    /// Whether every method was robust (stated only when it was).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub robust: bool,
    /// The motion settings of exact ML and of the bound (absent without a motion model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSettings>,
}

impl MonteCarloSettings {
    /// The block for `methods` run with `settings`, γ_min as given.
    pub fn new(
        methods: &[Method],
        settings: &EstimatorSettings,
        min_crossing_deg: f64,
        scan_step: usize,
    ) -> Self {
        MonteCarloSettings {
            methods: methods.to_vec(),
            epsilon_deg: settings.epsilon_rad.to_degrees(),
            min_crossing_deg,
            scan_step,
            robust: settings.robust,
            motion: MotionSettings::for_config(&settings.motion, false),
        }
    }

    /// The block as [`MonteCarloSettings::new`], for a scenario whose data have times
    /// (`timed`: no seconds per scan to state) or scans.
    pub fn with_time(mut self, settings: &EstimatorSettings, timed: bool) -> Self {
        self.motion = MotionSettings::for_config(&settings.motion, timed);
        self
    }
}

/// The JSON report of `estimate` (interface.md, "JSON of estimate" and "Diagnostics").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimateReport {
    /// The method.
    pub method: Method,
    /// Whether the stopping rule was met.
    pub converged: bool,
    /// Iterations performed.
    pub iterations: usize,
    /// Units (target, scan) used (named `scans_used` in the contract).
    pub scans_used: usize,
    /// The same number under its proper name.
    pub units_used: usize,
    /// Measurements used.
    pub measurements_used: usize,
    /// Every sensor, in the order of the sensor file.
    pub sensors: Vec<SensorEstimate>,
    /// The estimator's covariance of β̂, degrees² (`null` rows and columns for sensors
    /// without usable data).
    pub covariance_deg2: Vec<Vec<Option<f64>>>,
    /// Timings.
    pub timings: EstimateTimings,
    /// MLR / modified MLR: the substituted units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substituted_scans: Option<serde_json::Value>,
    /// MLR / modified MLR: the skipped units.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped_scans: Option<serde_json::Value>,
    /// The settings used, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settings: Option<ReportSettings>,
    /// The sensors without usable data (ids), when there are any.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors_without_data: Vec<String>,
    /// The beacons (math.md §18), when `--beacons` was given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beacons: Vec<beacons::BeaconReport>,
    /// The diagnostics (interface.md, "Diagnostics").
    pub diagnostics: Diagnostics,
}

impl EstimateReport {
    /// The report of `est`, an estimate of the biases of `sensors` from `measurements`,
    /// with the diagnostics of [`analyse`] at their default options and no settings.
    pub fn new(
        est: &Estimate,
        sensors: &[Sensor],
        measurements: &Measurements,
        timings: EstimateTimings,
    ) -> Self {
        let analysis = analyse(sensors, measurements, est, &DiagnosticsOptions::default());
        Self::with_analysis(est, sensors, measurements, timings, &analysis, None)
    }

    /// The report of `est` with a given `analysis` of it (e.g. with the noise estimate)
    /// and the `settings` it was made with.
    pub fn with_analysis(
        est: &Estimate,
        sensors: &[Sensor],
        measurements: &Measurements,
        timings: EstimateTimings,
        analysis: &Analysis,
        settings: Option<&EstimatorSettings>,
    ) -> Self {
        let std = est.std_rad();
        let lists = matches!(est.details, MethodDetails::Mlr(_));
        let estimated: Vec<bool> = est.bias_rad.iter().map(|b| b.is_finite()).collect();
        let finite = |v: f64| v.is_finite().then_some(v);
        let motion = match &est.details {
            MethodDetails::Ml(d) => d.motion.as_deref(),
            MethodDetails::Mlr(_) => None,
        };
        EstimateReport {
            method: est.method,
            converged: est.converged(),
            iterations: est.iterations,
            scans_used: est.units_used,
            units_used: est.units_used,
            measurements_used: est.measurements_used,
            sensors: sensors
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let bias_deg = finite(wrap_deg(est.bias_rad[i].to_degrees()));
                    let true_bias_deg = s.bias_rad.map(degrees_exact);
                    SensorEstimate {
                        id: s.id.clone(),
                        bias_deg,
                        std_deg: bias_deg.and(finite(std[i].to_degrees())),
                        true_bias_deg,
                        error_deg: true_bias_deg.map(|t| bias_deg.map(|b| wrap_deg(b - t))),
                        sigma_deg_estimated: analysis
                            .sigma_rad_estimated
                            .as_ref()
                            .map(|v| v[i].map(f64::to_degrees)),
                        time_offset_s: motion.and_then(|m| m.time_offset_s[i]),
                        time_offset_std_s: motion.and_then(|m| m.time_offset_std_s[i]),
                        declination_deg: None,
                        declination_min_deg: None,
                        declination_max_deg: None,
                    }
                })
                .collect(),
            covariance_deg2: matrix_deg2(&est.covariance_rad2)
                .into_iter()
                .map(|row| row.into_iter().map(finite).collect())
                .collect(),
            timings,
            substituted_scans: lists.then(|| unit_list(measurements, est.substituted_units())),
            skipped_scans: lists.then(|| unit_list(measurements, est.skipped_units())),
            settings: settings.map(|s| {
                let mut r = ReportSettings::new(est.method, s, sensors, &estimated);
                if est.method.capabilities().motion {
                    r.motion = MotionSettings::new(&s.motion, sensors, &estimated, measurements);
                }
                r
            }),
            sensors_without_data: (0..sensors.len())
                .filter(|&i| !estimated[i])
                .map(|i| sensors[i].id.clone())
                .collect(),
            beacons: Vec::new(),
            diagnostics: analysis.diagnostics.clone(),
        }
    }
}

/// The biases of an estimate report as another command reads them back (`passreg plot
/// --estimate`): every report of `estimate`, of this version or an earlier one, has them;
/// of the other fields only those used are read, and they may be absent (a report cut
/// down by hand still gives its biases).
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct ReportedBiases {
    /// The method (absent: exact ML).
    #[serde(default)]
    pub method: Option<Method>,
    /// Whether the stopping rule was met (absent: yes).
    #[serde(default)]
    pub converged: Option<bool>,
    /// Iterations performed (absent: 0).
    #[serde(default)]
    pub iterations: Option<usize>,
    /// Every sensor's bias (`null` for a sensor without usable data).
    pub sensors: Vec<SensorEstimate>,
    /// The covariance of the biases, degrees², in the order of `sensors` (absent: unknown).
    #[serde(default)]
    pub covariance_deg2: Option<Vec<Vec<Option<f64>>>>,
}

/// One sensor's line of a [`CrlbReport`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorBound {
    /// Sensor id.
    pub id: String,
    /// `√CRLB_ii`, degrees.
    pub crlb_std_deg: f64,
    /// With a motion model and clock offsets (math.md §11): the bound on the sensor's
    /// clock offset, seconds (0 for the reference sensor).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset_crlb_std_s: Option<f64>,
}

/// The JSON report of `crlb` (interface.md, "JSON of crlb").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrlbReport {
    /// Every sensor, in the order of the sensor file.
    pub sensors: Vec<SensorBound>,
    /// The bound, degrees².
    pub covariance_deg2: Vec<Vec<f64>>,
    /// Units that carry information (seen by three or more sensors).
    pub units: usize,
    /// Scaled condition number of the bias information `J_β` (that of
    /// `D^{-1/2} J_β D^{-1/2}`, `D = diag J_β`), from the inverse of the bound; absent when
    /// it cannot be formed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub condition_number: Option<f64>,
    /// (unit, sensor) pairs left out because the true position is at the sensor.
    pub dropped_at_sensor: usize,
    /// Every warning. In the JSON the messages are `warnings` and their codes
    /// `warning_codes`, in the same order.
    #[serde(flatten, with = "crate::warning::messages_and_codes")]
    pub warnings: Vec<Warning>,
    /// With a bias prior (math.md §15): the prior of each sensor that has one; the bound is
    /// then the Bayesian `(J + P⁻¹)⁻¹`. Absent without.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_prior: Option<Vec<SensorPrior>>,
}

impl CrlbReport {
    /// Records the bias prior of `sensors` with the flag's `default_std_rad` (see
    /// [`CrlbReport::bias_prior`]).
    pub fn with_prior(mut self, sensors: &[Sensor], default_std_rad: Option<f64>) -> Self {
        self.bias_prior = sensor_priors(sensors, default_std_rad);
        self
    }

    /// The report of `bound` for `sensors`.
    pub fn new(bound: &Crlb, sensors: &[Sensor]) -> Self {
        let condition = bound
            .covariance_rad2
            .clone()
            .try_inverse()
            .map(|j| {
                let j = (&j + j.transpose()) * 0.5;
                crate::information::scaled_condition_number(&j)
            })
            .filter(|c| c.is_finite());
        let mut warnings = Vec::new();
        if bound.dropped_at_sensor > 0 {
            warnings.push(Warning::new(
                WarningCode::TruthAtSensor,
                format!(
                    "{} (scan, sensor) pair(s) left out: the true position is at the sensor, where \
                 its bearing is undefined",
                    bound.dropped_at_sensor
                ),
            ));
        }
        if let Some(c) = condition
            && c > CONDITION_WARNING
        {
            warnings.push(Warning::new(WarningCode::PoorGeometry, format!(
                "the geometry barely determines the biases: condition number {c:.2e} of the bias \
                 information (a warning beyond {CONDITION_WARNING:.0e}); the bound is that of a \
                 poor geometry"
            )));
        }
        CrlbReport {
            sensors: sensors
                .iter()
                .zip(bound.std_rad.iter())
                .map(|(s, v)| SensorBound {
                    id: s.id.clone(),
                    crlb_std_deg: v.to_degrees(),
                    time_offset_crlb_std_s: None,
                })
                .collect(),
            covariance_deg2: matrix_deg2(&bound.covariance_rad2),
            units: bound.units,
            condition_number: condition,
            dropped_at_sensor: bound.dropped_at_sensor,
            warnings,
            bias_prior: None,
        }
    }
}

impl CrlbReport {
    /// The report of [`crate::bound::bound`]'s result: [`CrlbReport::new`], or with a
    /// motion model [`CrlbReport::motion`].
    pub fn of(bound: &Bound, sensors: &[Sensor]) -> Self {
        match &bound.motion {
            None => CrlbReport::new(&bound.crlb, sensors),
            Some(m) => CrlbReport::motion(&bound.crlb, m, sensors),
        }
    }

    /// The report of a bound with a motion model (math.md §11, "The bound"): the biases'
    /// bound, each sensor's clock-offset bound when offsets are estimated, and the scaled
    /// condition number of the information of every global unknown (biases and offsets).
    pub fn motion(crlb: &Crlb, bound: &MotionCrlb, sensors: &[Sensor]) -> Self {
        let mut r = CrlbReport::new(crlb, sensors);
        for (s, o) in r.sensors.iter_mut().zip(&bound.time_offset_std_s) {
            s.time_offset_crlb_std_s = *o;
        }
        let c = bound.condition_number;
        r.condition_number = c.is_finite().then_some(c);
        r.warnings.retain(|w| w.code() != WarningCode::PoorGeometry);
        if !c.is_finite() || c > CONDITION_WARNING {
            r.warnings.push(Warning::new(
                WarningCode::PoorGeometry,
                format!(
                    "the geometry barely determines the biases (and offsets): condition number \
                 {c:.2e} of their information (a warning beyond {CONDITION_WARNING:.0e}); the \
                 bound is that of a poor geometry"
                ),
            ));
        }
        r
    }
}

/// A covariance in radians² as rows in degrees².
pub fn matrix_deg2(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| {
            (0..m.ncols())
                .map(|j| m[(i, j)].to_degrees().to_degrees())
                .collect()
        })
        .collect()
}

/// Units as a JSON list: scan numbers, or `{"target", "scan"}` objects when the
/// measurements name their targets (times, and `{"target", "time"}`, for timestamped
/// data).
pub(crate) fn unit_list(m: &Measurements, units: &[usize]) -> serde_json::Value {
    let keys = m.unit_keys();
    units
        .iter()
        .map(|&u| {
            let key = keys[u];
            let at = m.unit_at(u);
            let value = match &at {
                crate::measurements::UnitAt::Scan(k) => serde_json::json!(k),
                crate::measurements::UnitAt::Time(t) => serde_json::json!(t),
            };
            if m.has_named_targets() {
                serde_json::json!({"target": m.target_label(key), at.key(): value})
            } else {
                value
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Degree values print as a person typed them (the conversion to radians is
    /// many-to-one: −120 and −119.99999999999999 give the same radians).
    #[test]
    fn degrees_as_given() {
        for d in [
            -120.0, 3.0, 0.0107, -4.0, 7.0, 179.5, 0.5, 1e-3, 10.0, 33.3, -179.99999,
        ] {
            assert_eq!(degrees_exact(f64::to_radians(d)), d);
        }
    }

    #[test]
    fn wrap_deg_keeps_values_in_range_and_wraps_the_rest() {
        for d in [0.0, -4.0, 7.25, 180.0, -179.999, 3.0000000000000004] {
            assert_eq!(wrap_deg(d), d);
        }
        assert_eq!(wrap_deg(-180.0), 180.0);
        assert_eq!(wrap_deg(540.0), 180.0);
        assert!((wrap_deg(804.0) - 84.0).abs() < 1e-12);
        assert!((wrap_deg(1165.0) - 85.0).abs() < 1e-12);
        assert!((wrap_deg(-190.0) - 170.0).abs() < 1e-12);
        assert!(wrap_deg(f64::NAN).is_nan());
    }

    #[test]
    fn reports_read_back_as_they_were_written() {
        let scenario = crate::scenario::Scenario::paper();
        let sim = crate::simulation::simulate(&scenario, &mut crate::simulation::run_rng(1, 0));
        let settings = EstimatorSettings::for_scenario(&scenario);
        for method in Method::all() {
            let est = crate::settings::build_estimator(method, &settings)
                .unwrap()
                .estimate(&sim.sensors, &sim.measurements)
                .unwrap();
            let options = DiagnosticsOptions {
                estimate_sigma: true,
                ..Default::default()
            };
            let analysis = analyse(&sim.sensors, &sim.measurements, &est, &options);
            let report = EstimateReport::with_analysis(
                &est,
                &sim.sensors,
                &sim.measurements,
                EstimateTimings::default(),
                &analysis,
                Some(&settings),
            );
            let text = serde_json::to_string(&report).unwrap();
            let back: EstimateReport = serde_json::from_str(&text).unwrap();
            assert_eq!(back, report, "{method}");
            let biases: ReportedBiases = serde_json::from_str(&text).unwrap();
            assert_eq!(biases.method, Some(method));
            assert_eq!(biases.sensors, report.sensors);
        }
        // `null` and absent stay apart.
        let s: SensorEstimate = serde_json::from_str(
            r#"{"id": "A", "bias_deg": null, "std_deg": null, "error_deg": null}"#,
        )
        .unwrap();
        assert_eq!(s.error_deg, Some(None));
        assert_eq!(s.sigma_deg_estimated, None);
        // A report cut down by hand still gives its biases.
        let cut: ReportedBiases =
            serde_json::from_str(r#"{"sensors": [{"id": "X", "bias_deg": 1}]}"#).unwrap();
        assert_eq!(cut.sensors[0].bias_deg, Some(1.0));
        assert_eq!(
            (cut.method, cut.converged, cut.covariance_deg2),
            (None, None, None)
        );
        let options = crate::bound::BoundOptions {
            measured: None,
            motion: None,
            time: None,
            bias_prior_std_rad: None,
        };
        let bound = crate::bound::bound(&sim.sensors, &sim.truth, &options).unwrap();
        let crlb = CrlbReport::of(&bound, &sim.sensors);
        let back: CrlbReport =
            serde_json::from_str(&serde_json::to_string(&crlb).unwrap()).unwrap();
        assert_eq!(back, crlb);
    }
}

//! Results in the form of the interface contract (docs/spec/interface.md): the JSON of
//! `estimate` and of `crlb`, in **degrees**. The command line and the Python package both
//! serialise these types, so that they give the same keys and values for the same data.
//! How a report is rendered as text is the front end's business.

use nalgebra::DMatrix;
use serde::Serialize;

use crate::crlb::Crlb;
use crate::estimator::{Estimate, Method, MethodDetails};
use crate::measurements::Measurements;
use crate::sensor::Sensor;

/// One sensor's line of an [`EstimateReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorEstimate {
    /// Sensor id.
    pub id: String,
    /// Estimated bias β̂, degrees.
    pub bias_deg: f64,
    /// Its standard deviation from the estimator's covariance, degrees.
    pub std_deg: f64,
    /// The true bias from the sensor file, when it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub true_bias_deg: Option<f64>,
    /// `bias_deg − true_bias_deg`, when the truth is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error_deg: Option<f64>,
}

/// Wall times of a command's phases, seconds (the only numbers that change between
/// identical runs).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EstimateTimings {
    /// Reading the input files.
    pub read_s: f64,
    /// The estimation alone.
    pub solve_s: f64,
}

/// The JSON report of `estimate` (interface.md, "JSON of estimate").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EstimateReport {
    /// The method.
    pub method: Method,
    /// Whether the stopping rule was met.
    pub converged: bool,
    /// Iterations performed.
    pub iterations: usize,
    /// Units (target, scan) used (named `scans_used` in the contract).
    pub scans_used: usize,
    /// Measurements used.
    pub measurements_used: usize,
    /// Every sensor, in the order of the sensor file.
    pub sensors: Vec<SensorEstimate>,
    /// The estimator's covariance of β̂, degrees².
    pub covariance_deg2: Vec<Vec<f64>>,
    /// Timings.
    pub timings: EstimateTimings,
    /// MLR / modified MLR: the substituted units (see [`unit_list`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substituted_scans: Option<serde_json::Value>,
    /// MLR / modified MLR: the skipped units (see [`unit_list`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped_scans: Option<serde_json::Value>,
}

impl EstimateReport {
    /// The report of `est`, an estimate of the biases of `sensors` from `measurements`.
    pub fn new(
        est: &Estimate,
        sensors: &[Sensor],
        measurements: &Measurements,
        timings: EstimateTimings,
    ) -> Self {
        let std = est.std_rad();
        let lists = matches!(est.details, MethodDetails::Mlr(_));
        EstimateReport {
            method: est.method,
            converged: est.converged(),
            iterations: est.iterations,
            scans_used: est.units_used,
            measurements_used: est.measurements_used,
            sensors: sensors
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let bias_deg = est.bias_rad[i].to_degrees();
                    SensorEstimate {
                        id: s.id.clone(),
                        bias_deg,
                        std_deg: std[i].to_degrees(),
                        true_bias_deg: s.bias_rad.map(f64::to_degrees),
                        error_deg: s.bias_rad.map(|b| bias_deg - b.to_degrees()),
                    }
                })
                .collect(),
            covariance_deg2: matrix_deg2(&est.covariance_rad2),
            timings,
            substituted_scans: lists.then(|| unit_list(measurements, est.substituted_units())),
            skipped_scans: lists.then(|| unit_list(measurements, est.skipped_units())),
        }
    }
}

/// One sensor's line of a [`CrlbReport`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorBound {
    /// Sensor id.
    pub id: String,
    /// `√CRLB_ii`, degrees.
    pub crlb_std_deg: f64,
}

/// The JSON report of `crlb` (interface.md, "JSON of crlb").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrlbReport {
    /// Every sensor, in the order of the sensor file.
    pub sensors: Vec<SensorBound>,
    /// The bound, degrees².
    pub covariance_deg2: Vec<Vec<f64>>,
    /// Units that carry information (seen by three or more sensors).
    pub units: usize,
}

impl CrlbReport {
    /// The report of `bound` for `sensors`.
    pub fn new(bound: &Crlb, sensors: &[Sensor]) -> Self {
        CrlbReport {
            sensors: sensors
                .iter()
                .zip(bound.std_rad.iter())
                .map(|(s, v)| SensorBound {
                    id: s.id.clone(),
                    crlb_std_deg: v.to_degrees(),
                })
                .collect(),
            covariance_deg2: matrix_deg2(&bound.covariance_rad2),
            units: bound.units,
        }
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
/// measurements name their targets.
pub fn unit_list(m: &Measurements, units: &[usize]) -> serde_json::Value {
    let keys = m.unit_keys();
    units
        .iter()
        .map(|&u| {
            let key = keys[u];
            if m.has_named_targets() {
                serde_json::json!({"target": m.target_label(key), "scan": key.scan})
            } else {
                serde_json::json!(key.scan)
            }
        })
        .collect()
}

//! What the diagnostics find, as the report's JSON types (interface.md, "Diagnostics"):
//! the reasons units are left out, per-sensor residuals, suspected outliers, units next
//! to a sensor and the `diagnostics` object itself.

use serde::{Deserialize, Serialize};

use crate::estimator::Termination;
use crate::fit::UnitFit;
use crate::measurements::UnitAt;
use crate::warning::Warning;

/// Why a unit took no part in the estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum DropReason {
    /// Fewer than three bearings: no information on the biases.
    FewerThanThree,
    /// MLR / modified MLR: no usable reference pair.
    NoReferencePair,
    /// Exact ML: no pair of its bearing lines meets in front of both sensors (no start).
    NoIntersection,
    /// The estimate left it out (measurements of weight 0: the robust gate, or bearings at
    /// their own sensor, `crate::at_sensor`; a unit with fewer than three bearings left).
    Downweighted,
    /// With a motion model: its target was left out (too little data for the model,
    /// bearings that do not determine the track, or only rows of sensors without data,
    /// `crate::coverage`), or its time is outside a known track.
    TargetLeftOut,
}

impl DropReason {
    /// The reason in words (plural: "units …").
    pub fn text(self) -> &'static str {
        match self {
            DropReason::FewerThanThree => "units with fewer than three bearings",
            DropReason::NoReferencePair => "units skipped: no usable reference pair",
            DropReason::NoIntersection => {
                "units without a pair of bearing lines that meet in front of both sensors"
            }
            DropReason::Downweighted => {
                "units and measurements left out by the estimate (the robust gate, or bearings \
                 at their own sensor)"
            }
            DropReason::TargetLeftOut => {
                "units left out by the motion model: a target with too little data for it or \
                 seen only by sensors without data, or times outside a known track"
            }
        }
    }

    /// The reason for one row of such a unit (for `--registered`'s `note`).
    pub fn note(self) -> &'static str {
        match self {
            DropReason::FewerThanThree => "unit with fewer than three bearings",
            DropReason::NoReferencePair => "unit skipped: no usable reference pair",
            DropReason::NoIntersection => "unit whose bearing lines do not meet",
            DropReason::Downweighted => {
                "left out by the estimate (robust gate, or at its own sensor)"
            }
            DropReason::TargetLeftOut => {
                "left out by the motion model: too little data, or outside a known track"
            }
        }
    }
}

/// One unit of the analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDiagnosis {
    /// Its position re-fitted at `β̂` (units of two bearings too: the intersection of their
    /// corrected lines); `None` when it cannot be fitted.
    pub fit: Option<UnitFit>,
    /// Whether the estimator used it.
    pub used: bool,
    /// Why not, when it did not.
    pub dropped: Option<DropReason>,
}

/// Per-sensor residual statistics over the measurements used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorResiduals {
    /// Sensor id.
    pub id: String,
    /// Measurements of this sensor the estimate used.
    pub measurements_used: usize,
    /// `√(mean r²)`, degrees (`null` without measurements).
    pub residual_rms_deg: Option<f64>,
    /// `√(mean (r/σ)²)` (`null` without measurements); below 1 for correct σ, since the
    /// fit absorbs part of the noise (on average `√(dof / measurements used)`).
    pub normalized_rms: Option<f64>,
    /// With the noise estimate: the degrees of freedom of the sensor's residuals,
    /// `Σ (1 − h_j)` over its measurements (math.md §10.4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_dof: Option<f64>,
}

/// A suspected outlier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outlier {
    /// The target, when the measurements name targets.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    /// The unit's scan, or time for timestamped data.
    #[serde(flatten)]
    pub at: UnitAt,
    /// The sensor id.
    pub sensor: String,
    /// `wrap(z − β̂ − h(x̂))`, degrees.
    pub residual_deg: f64,
    /// `residual / σ`.
    pub normalized_residual: f64,
    /// The weight a robust estimate gave the measurement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
}

/// Units left out for one reason.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DroppedGroup {
    /// The reason ([`DropReason::text`]).
    pub reason: String,
    /// Units.
    pub units: usize,
    /// Their measurements.
    pub measurements: usize,
}

/// What the estimate left out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Dropped {
    /// Units left out.
    pub units: usize,
    /// Their measurements.
    pub measurements: usize,
    /// The reasons, one per group.
    pub reasons: Vec<String>,
    /// Units and measurements per reason.
    pub details: Vec<DroppedGroup>,
}

/// A unit next to a sensor that reports it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearSensor {
    /// The target, when the measurements name targets.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    /// The unit's scan, or time for timestamped data.
    #[serde(flatten)]
    pub at: UnitAt,
    /// The sensor id.
    pub sensor: String,
    /// Distance of the re-fitted position from the sensor (length unit of the files).
    pub distance: f64,
    /// Largest standard deviation of the position (absent when its covariance is
    /// undefined, as at the sensor itself).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_std: Option<f64>,
}

/// The `diagnostics` object of the estimate report (interface.md, "Diagnostics").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Why the iteration stopped.
    pub termination: Termination,
    /// `Σ (r/σ)²` over the measurements used, at `β̂` and the re-fitted positions.
    pub cost: f64,
    /// `measurements used − 2 × units used − sensors estimated`.
    pub dof: i64,
    /// `P(χ²_dof > cost)`; absent when `dof ≤ 0`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chi2_p_value: Option<f64>,
    /// Scaled condition number of `J_β` at the re-fitted positions (absent when not
    /// finite).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub condition_number: Option<f64>,
    /// Per sensor, in sensor order.
    pub per_sensor: Vec<SensorResiduals>,
    /// Suspected outliers, largest `|normalized_residual|` first.
    pub outliers: Vec<Outlier>,
    /// The threshold of `|normalized_residual|` used (`max(4, Φ⁻¹(1 − 0.01 / (2n)))`
    /// for `n` measurements used).
    pub outlier_threshold: f64,
    /// What was left out.
    pub dropped: Dropped,
    /// Units next to a reporting sensor (within 0.001 of the sensor spread).
    pub near_sensor: Vec<NearSensor>,
    /// Every warning: the estimator's first, then those of the analysis. In the JSON the
    /// messages are `warnings` and their codes `warning_codes`, in the same order.
    #[serde(flatten, with = "crate::warning::messages_and_codes")]
    pub warnings: Vec<Warning>,
}

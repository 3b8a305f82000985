//! The common face of every bias estimator: one small trait and one result type.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::measurements::{Measurements, check_observability_preconditions};
use crate::sensor::{Sensor, validate_sensors};
use crate::warning::Warning;

/// The estimation methods passreg implements.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Exact maximum likelihood over all positions and biases (math.md §6).
    Ml,
    /// Okello–Ristic maximum likelihood registration (math.md §4).
    Mlr,
    /// The paper's modified MLR with blind-spot substitution (math.md §5).
    Mmlr,
}

impl Method {
    /// All methods, in report order.
    pub const ALL: [Method; 3] = [Method::Ml, Method::Mlr, Method::Mmlr];

    /// The short name used on the command line and in JSON (`ml`, `mlr`, `mmlr`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Ml => "ml",
            Method::Mlr => "mlr",
            Method::Mmlr => "mmlr",
        }
    }

    /// A human-readable label for tables and legends.
    pub fn label(self) -> &'static str {
        match self {
            Method::Ml => "exact ML",
            Method::Mlr => "MLR",
            Method::Mmlr => "modified MLR",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ml" => Ok(Method::Ml),
            "mlr" => Ok(Method::Mlr),
            "mmlr" => Ok(Method::Mmlr),
            other => Err(format!(
                "unknown method \"{other}\" (expected ml, mlr or mmlr)"
            )),
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why an iterative estimator stopped.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Termination {
    /// The stopping rule was met: the estimate is a stationary point of the method.
    Converged,
    /// The iteration limit was reached before the stopping rule was met.
    MaxIterations,
    /// No acceptable step could be found (ML: the damping grew beyond its limit without
    /// lowering the cost), before the stopping rule was met.
    Stalled,
}

impl Termination {
    /// True for [`Termination::Converged`].
    pub fn is_converged(self) -> bool {
        self == Termination::Converged
    }

    /// The name used in JSON and reports (`converged`, `max_iterations`, `stalled`).
    pub fn name(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::MaxIterations => "max_iterations",
            Termination::Stalled => "stalled",
        }
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A measurement that a robust estimate down-weighted or left out (math.md §5c).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Downweighted {
    /// Index of its unit in the measurements.
    pub unit: usize,
    /// Index of its sensor in the sensor list.
    pub sensor: u32,
    /// Its weight in the estimate, in `[0, 1)`; 0: left out.
    pub weight: f64,
}

impl Downweighted {
    /// The measurement of `sensor` in `unit`, left out (weight 0).
    pub fn left_out(unit: usize, sensor: u32) -> Self {
        Downweighted {
            unit,
            sensor,
            weight: 0.0,
        }
    }
}

/// What only MLR and the modified MLR report.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MlrDetails {
    /// Indices of units whose reference point came from a substitute pair (modified MLR).
    pub substituted_units: Vec<usize>,
    /// Indices of units skipped because no usable pair existed.
    pub skipped_units: Vec<usize>,
    /// With `robust`: the measurements the estimate down-weighted or left out (math.md
    /// §5c). Empty otherwise.
    pub downweighted: Vec<Downweighted>,
}

/// What only exact ML reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MlDetails {
    /// Whether the estimate took two stages (reliable units first; see [`crate::ml`]).
    pub two_stages: bool,
    /// With a motion model: the clock offsets, the tracks and the rest (math.md §11).
    pub motion: Option<Box<crate::motion::MotionDetails>>,
    /// Whether the global search ran: the iteration from the usual start did not converge,
    /// ended in an implausible fit, or at weakly determined biases (see [`crate::ml`]).
    pub global_search: bool,
    /// The scaled condition number of the reduced information at the estimate
    /// (the information scaled to unit diagonal, math.md §10.2).
    pub condition_number: f64,
    /// The measurements a robust estimate left out (see [`crate::robust`]), weight 0,
    /// sorted by unit and sensor.
    pub downweighted: Vec<Downweighted>,
}

/// The per-method part of an [`Estimate`].
#[derive(Clone, Debug, PartialEq)]
pub enum MethodDetails {
    /// Exact maximum likelihood.
    Ml(MlDetails),
    /// MLR or the modified MLR.
    Mlr(MlrDetails),
}

/// The result of a bias estimation.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// Which method produced it.
    pub method: Method,
    /// Estimated biases β̂, **radians**, one per sensor in sensor-list order. The
    /// registered azimuth is `z − β̂`.
    pub bias_rad: DVector<f64>,
    /// The estimator's own covariance of β̂, **radians²** (for ML the inverse of the
    /// Schur-reduced information at the estimate; for MLR `F⁻¹`).
    pub covariance_rad2: DMatrix<f64>,
    /// Why the iteration stopped.
    pub termination: Termination,
    /// Number of iterations performed.
    pub iterations: usize,
    /// Number of units (target, scan) that contributed.
    pub units_used: usize,
    /// Number of measurements that contributed.
    pub measurements_used: usize,
    /// Estimated position of every unit of the input, in unit order; `None` for units that
    /// were skipped or carry no information.
    pub positions: Vec<Option<Point>>,
    /// β̂ (radians) before the first iteration and after each iteration: `history_rad[0]`
    /// is the start, the last entry equals `bias_rad`.
    pub history_rad: Vec<DVector<f64>>,
    /// Value of the objective at the estimate, when the method has one (ML: the weighted
    /// sum of squared residuals, dimensionless).
    pub cost: Option<f64>,
    /// What only this method reports.
    pub details: MethodDetails,
    /// What the estimator found that a user must know to trust the estimate (the
    /// diagnostics report them with their own), e.g. that several optima explain the data
    /// nearly equally well ([`crate::warning::WarningCode::SeveralSolutions`]).
    pub warnings: Vec<Warning>,
}

impl Estimate {
    /// Standard deviations of β̂ in **radians**: the square roots of the covariance diagonal.
    pub fn std_rad(&self) -> DVector<f64> {
        self.covariance_rad2.diagonal().map(|v| v.max(0.0).sqrt())
    }

    /// Whether the stopping rule was met ([`Termination::Converged`]).
    pub fn converged(&self) -> bool {
        self.termination.is_converged()
    }

    /// The units whose reference point came from a substitute pair (modified MLR; empty
    /// for the other methods).
    pub fn substituted_units(&self) -> &[usize] {
        match &self.details {
            MethodDetails::Mlr(d) => &d.substituted_units,
            MethodDetails::Ml(_) => &[],
        }
    }

    /// The measurements a robust estimate down-weighted or left out (weight 0); empty
    /// without `robust`.
    pub fn downweighted(&self) -> &[Downweighted] {
        match &self.details {
            MethodDetails::Mlr(d) => &d.downweighted,
            MethodDetails::Ml(d) => &d.downweighted,
        }
    }

    /// The units skipped for want of a usable reference pair (MLR, modified MLR; empty for
    /// exact ML).
    pub fn skipped_units(&self) -> &[usize] {
        match &self.details {
            MethodDetails::Mlr(d) => &d.skipped_units,
            MethodDetails::Ml(_) => &[],
        }
    }
}

/// A bias estimator. Configuration lives in the implementing type (validated when it is
/// built); `estimate` only reads the data.
pub trait Estimator: Send + Sync {
    /// Which method this is.
    fn method(&self) -> Method;

    /// Estimates the biases of `sensors` from `measurements` (whose sensor indices refer to
    /// `sensors`). Fails with [`crate::Error::NotObservable`] when the data cannot
    /// determine the biases; never returns a non-finite number.
    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate>;

    /// [`Estimator::estimate`] starting from the biases `start_rad` (radians, one per
    /// sensor; `None`: the method's own start). Methods that cannot use a start (the MLRs
    /// start from `β = 0`) ignore it, which is the default; exact ML starts its iteration
    /// there (the robust estimate of [`crate::robust`] re-estimates from its last biases).
    fn estimate_from(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        start_rad: Option<&[f64]>,
    ) -> Result<Estimate> {
        let _ = start_rad;
        self.estimate(sensors, measurements)
    }
}

/// The check every estimator makes of its input before any work: the measurements refer to
/// exactly the sensors given, the sensors are valid (unique ids,
/// finite positions, σ > 0), and the data could determine biases at all
/// (three or more sensors, a unit seen by three).
pub fn check_inputs(sensors: &[Sensor], measurements: &Measurements) -> Result<()> {
    if measurements.n_sensors() != sensors.len() {
        return Err(Error::InvalidParameter {
            name: "sensors".into(),
            message: format!(
                "the measurements refer to {} sensors but {} were given",
                measurements.n_sensors(),
                sensors.len()
            ),
        });
    }
    validate_sensors(sensors, "sensors")?;
    check_observability_preconditions(measurements)
}

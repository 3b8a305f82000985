//! The common face of every bias estimator: one small trait and one result type.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::measurements::{Measurements, check_observability_preconditions};
use crate::sensor::{Sensor, validate_sensors};
use crate::warning::Warning;

/// What a method is, as data: its names, where the maths is, and what it can do (the
/// [`Capabilities`] the command policy, the reports and the factory read instead of asking
/// which method it is). Each estimator states its own (`ml/description.rs`,
/// `mlr/description.rs`); the built-in ones are registered once, with their factory, in
/// the registry ([`Method::all`]).
#[derive(Debug)]
pub struct MethodDescription {
    /// The stable short name, used on the command line, in JSON and in Python (`ml`).
    pub name: &'static str,
    /// A human-readable label for tables, legends and messages (`exact ML`).
    pub label: &'static str,
    /// One line on what the method does (the command line's `--help`).
    pub summary: &'static str,
    /// The section of docs/spec/math.md that defines it (`§6`).
    pub math_section: &'static str,
    /// Its iteration limit when none is given.
    pub default_max_iterations: usize,
    /// What it can do.
    pub capabilities: Capabilities,
}

/// What a method can do and which options apply to it: a `false` option is ignored with a
/// notice when given for the method (see `request::option`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// Starts its iteration from given biases ([`Estimator::estimate_from`]); otherwise
    /// the start is ignored (the MLRs start from `β = 0`).
    pub uses_start: bool,
    /// Minimises an objective: [`Estimate::cost`] is given.
    pub has_cost: bool,
    /// Stops when `‖β̂_new − β̂‖ < ε` (the option `epsilon_deg`).
    pub stopping_threshold: bool,
    /// Takes the reference point of a unit from a pair of sensors (the option `primary`):
    /// the estimate lists the units substituted and skipped ([`MlrDetails`]).
    pub primary_pair: bool,
    /// Replaces a pair that crosses in the blind spot (the option `min_crossing_deg`).
    pub min_crossing: bool,
    /// Estimates with a target motion model or known tracks (math.md §11; the options
    /// `motion`, `process_noise`, `scan_period`, `estimate_time_offsets`,
    /// `time_reference`, `known_tracks`, `tracks`).
    pub motion: bool,
    /// Has an outlier-resistant form (the option `robust`, math.md §5c).
    pub robust: bool,
    /// Takes a Gaussian prior on the biases (the option `bias_prior_std_deg` and the sensor
    /// file's prior columns, math.md §15).
    pub bias_prior: bool,
}

/// An estimation method: a handle to its [`MethodDescription`], from which every property
/// comes (`name`, `label`, capabilities). The built-in ones are [`Method::Ml`],
/// [`Method::Mlr`] and [`Method::Mmlr`] (each defined beside its estimator); every
/// registered one is in [`Method::all`], in report order. Two methods are equal when
/// their names are; they order by name. Serialised as its name (`"ml"`).
#[derive(Clone, Copy)]
pub struct Method(&'static MethodDescription);

impl Method {
    /// The method of `description` (to be found by name it must also be registered).
    pub(crate) const fn new(description: &'static MethodDescription) -> Self {
        Method(description)
    }

    /// Its description.
    pub fn description(self) -> &'static MethodDescription {
        self.0
    }

    /// What it can do.
    pub fn capabilities(self) -> &'static Capabilities {
        &self.0.capabilities
    }

    /// The short name used on the command line and in JSON (`ml`, `mlr`, `mmlr`).
    pub fn name(self) -> &'static str {
        self.0.name
    }

    /// A human-readable label for tables and legends.
    pub fn label(self) -> &'static str {
        self.0.label
    }
}

impl PartialEq for Method {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Method {}

impl std::hash::Hash for Method {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.name().hash(state);
    }
}

impl PartialOrd for Method {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Method {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.name().cmp(other.name())
    }
}

impl std::fmt::Debug for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Method").field(&self.name()).finish()
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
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
    /// The measurements the estimate down-weighted or left out: with `robust`, those of
    /// the gate (math.md §5c); and bearings whose unit the estimate put at their own
    /// sensor ([`crate::at_sensor`], math.md §17). Usually empty otherwise.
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
    /// The measurements the estimate left out, weight 0, sorted by unit and sensor: those
    /// of a robust estimate's gate ([`crate::robust`]) and bearings whose unit it put at
    /// their own sensor ([`crate::at_sensor`]).
    pub downweighted: Vec<Downweighted>,
    /// When the estimate's covariance was widened beyond its own curvature (rivals the
    /// global search found within reach, or the cost profile of a point that did not
    /// converge; math.md §9, "Several solutions"): the curvature's, `J_β⁻¹` at the
    /// estimate (radians²). `None`: the covariance is it.
    pub curvature_rad2: Option<nalgebra::DMatrix<f64>>,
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

    /// The measurements the estimate down-weighted or left out (weight 0): a robust
    /// estimate's gate, and bearings at their own sensor ([`crate::at_sensor`]).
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

    /// The description of its method: what it can do ([`Capabilities`]).
    fn description(&self) -> &'static MethodDescription {
        self.method().description()
    }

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

//! The common face of every bias estimator: one small trait and one result type.

use nalgebra::{DMatrix, DVector};

use crate::error::Result;
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::sensor::Sensor;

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
    /// Whether the stopping rule was met before the iteration limit.
    pub converged: bool,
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
    /// Indices of units whose reference point came from a substitute pair (modified MLR).
    pub substituted_units: Vec<usize>,
    /// Indices of units skipped because no usable pair existed (MLR, modified MLR).
    pub skipped_units: Vec<usize>,
    /// Value of the objective at the estimate, when the method has one (ML: the weighted
    /// sum of squared residuals, dimensionless).
    pub cost: Option<f64>,
}

impl Estimate {
    /// Standard deviations of β̂ in **radians**: the square roots of the covariance diagonal.
    pub fn std_rad(&self) -> DVector<f64> {
        self.covariance_rad2.diagonal().map(|v| v.max(0.0).sqrt())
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
}

//! MLR (Okello–Ristic, math.md §4) and the modified MLR with blind-spot substitution
//! (math.md §5, the paper's contribution).
//!
//! # The iteration
//!
//! Start from `β̂ = 0`. At every unit k (one target at one scan):
//!
//! 1. corrected bearings `θ_i = z_i − β̂_i`;
//! 2. a reference point `T`, triangulated from the primary pair (a, b) — plain MLR uses it
//!    even in the blind spot; the modified MLR replaces b by the partner c of a with the
//!    widest crossing angle when (a, b) is in the blind spot (see [`MlrConfig::modified`]);
//! 3. per reporting sensor the pseudo-range `r_i = |T − s_i|`, the measured position
//!    `x_i = s_i + r_i u(θ_i)`, its covariance `R_xi = J_i diag(σ_r,i², σ_i²) J_iᵀ` with
//!    `J_i = [u(θ_i), r_i u'(θ_i)]`, `σ_r,i² = u(θ_i)ᵀ P_T u(θ_i)`, and
//!    `Ω_i = H_i^{-R} = r_i u'(θ_i)`;
//! 4. the inner maximisation `x̂ = (Σ R_xi⁻¹)⁻¹ Σ R_xi⁻¹ x_i` (paper Eq. 5);
//! 5. `F += Ωᵀ Ψ⁻¹ Ω`, `g += Ωᵀ Ψ⁻¹ X̄_0` with `X̄_0 = X_0 + Ω β̂` (`X_0` the stacked
//!    measured positions `x_i`, so that `X̄_0 ≈ 1 ⊗ x + Ω β`) and
//!    `Ψ⁻¹ = blockdiag(R_xi⁻¹) − [R_xi⁻¹ (Σ_l R_xl⁻¹)⁻¹ R_xj⁻¹]_ij`, which annihilates
//!    `1 ⊗ x` so that the unknown position drops out (paper Eqs. 8–11).
//!
//! Then `β̂_new = F⁻¹ g`, until `‖β̂_new − β̂‖ ≤ ε` (Eq. 12) or the iteration limit.
//!
//! # Example
//!
//! ```
//! use passreg::mlr::MlrConfig;
//! use passreg::{Config, Estimator, Measurements, Point, Sensor, geometry::azimuth};
//!
//! let sensors = vec![
//!     Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
//!     Sensor::from_degrees("B", 80.0, 75.0, 1.0, Some(7.0)),
//!     Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
//! ];
//! // Noise-free biased bearings of the paper's trajectory.
//! let units: Vec<(i64, Vec<(usize, f64)>)> = (1..=100)
//!     .map(|k| {
//!         let x = Point::new(130.0 + 150.0 * (0.06 * k as f64).sin(), 30.0 - 5.0 * k as f64);
//!         let z = sensors.iter().enumerate();
//!         (k, z.map(|(i, s)| (i, azimuth(&s.position, &x) + s.bias_rad.unwrap())).collect())
//!     })
//!     .collect();
//! let m = Measurements::from_units(3, units.iter().map(|(k, o)| ("", *k, o.as_slice()))).unwrap();
//!
//! let mmlr = MlrConfig::modified().epsilon_rad(1e-12).max_iterations(500).check()?;
//! let est = mmlr.estimate(&sensors, &m)?;
//! assert!(est.converged());
//! assert!((est.bias_rad[1].to_degrees() - 7.0).abs() < 1e-6);
//! assert!(!est.substituted_units().is_empty()); // the A–B blind spot around k = 30–36
//! # Ok::<(), passreg::Error>(())
//! ```
//!
//! # Choices this implementation makes
//!
//! * Units with fewer than three measurements carry no information on the biases and are
//!   not used (with two sensors, `x_a = x_b = T` and the unit would only pull `β̂_new`
//!   towards `β̂`, making `F⁻¹` over-confident).
//! * Plain MLR skips a unit when a primary sensor did not report or the primary pair is
//!   exactly parallel. The modified MLR, when a reports but b does not, treats the unit like
//!   a blind spot (a with its best partner); when a itself did not report, it takes the
//!   usable pair of the unit with the widest crossing angle, and counts the unit as
//!   substituted.
//! * A unit whose reference point falls exactly on a sensor (zero pseudo-range) is skipped.
//! * After the last iteration one more pass at the returned `β̂` gives the positions
//!   (Eq. 5), the covariance and the lists of substituted and skipped units, so that all of
//!   them describe the estimate that is returned.
//! * The covariance is not `F⁻¹` (which counts the pseudo-ranges as information: NEES
//!   4.6 × n over 1000 paper runs) but the sandwich `A⁻¹ B A⁻ᵀ` of the estimating equation
//!   `F(β)β − g(β) = 0` (`covariance.rs`, math.md §5a): NEES 1.01 × n (MLR) and 1.02 × n
//!   (modified MLR) over the same runs.
//! * Observability is judged by the library's observability check at the final
//!   positions (exact `J_β` and the motion test of static targets), not by `F`: `F` counts
//!   the pseudo-ranges as information and is of full rank even from a single unit.

pub(crate) mod conditioning;
mod covariance;
mod description;
mod linearise;
mod reference;
#[cfg(test)]
mod tests;

use nalgebra::{DMatrix, DVector};

use crate::angle::rad_to_deg;
use crate::config::{Config, invalid};
use crate::error::{Error, Result};
use crate::estimator::{
    Estimate, Estimator, Method, MethodDetails, MlrDetails, Termination, check_inputs,
};
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::observability;
use crate::sensor::Sensor;
use covariance::Sandwich;
use linearise::{Settings, UnitData, UnitStatus, UnitWork, accumulate, linearise_unit};

/// Default stopping threshold ε for real data, degrees.
pub const DEFAULT_EPSILON_DEG: f64 = 1e-3;
/// Default iteration limit.
pub const DEFAULT_MAX_ITERATIONS: usize = 100;
/// Default smallest crossing angle γ_min of a usable pair, degrees.
pub const DEFAULT_MIN_CROSSING_DEG: f64 = 10.0;
/// Largest condition number of `F` accepted before the biases are declared not observable.
pub(crate) const MAX_CONDITION_NUMBER: f64 = 1e12;

/// Which of the two MLRs: they differ in the reference point of a unit (math.md §4–5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MlrVariant {
    /// MLR (Okello and Ristic): the reference point of every unit is the triangulation of
    /// the primary pair; units without both primary bearings are skipped.
    #[default]
    Plain,
    /// The modified MLR (Qi, Jing and Hu): a unit whose primary pair crosses in the blind
    /// spot (or lacks a bearing) takes the usable pair with the widest crossing angle.
    Modified,
}

impl MlrVariant {
    /// Both variants.
    pub const ALL: [MlrVariant; 2] = [MlrVariant::Plain, MlrVariant::Modified];

    /// The [`Method`] of this variant (`Mlr`, `Mmlr`).
    pub fn method(self) -> Method {
        match self {
            MlrVariant::Plain => Method::Mlr,
            MlrVariant::Modified => Method::Mmlr,
        }
    }
}

/// The settings of MLR and the modified MLR, validated by [`Config::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct MlrConfig {
    /// The primary pair (a, b) as sensor indices; `None` means the first two sensors.
    pub primary: Option<(usize, usize)>,
    /// Stopping threshold ε on `‖β̂_new − β̂‖`, radians (> 0).
    pub epsilon_rad: f64,
    /// Iteration limit (≥ 1); reaching it gives [`Termination::MaxIterations`].
    pub max_iterations: usize,
    /// Smallest crossing angle γ_min of a usable pair, radians, in [0, π/2) (used by the
    /// modified MLR's blind-spot test).
    pub min_crossing_rad: f64,
    /// MLR or the modified MLR (blind-spot substitution, math.md §5).
    pub variant: MlrVariant,
}

impl Default for MlrConfig {
    /// Plain MLR, first two sensors as primary pair, ε = 1e-3°, 100 iterations, γ_min = 10°.
    fn default() -> Self {
        MlrConfig {
            primary: None,
            epsilon_rad: DEFAULT_EPSILON_DEG.to_radians(),
            max_iterations: DEFAULT_MAX_ITERATIONS,
            min_crossing_rad: DEFAULT_MIN_CROSSING_DEG.to_radians(),
            variant: MlrVariant::Plain,
        }
    }
}

impl MlrConfig {
    /// Plain MLR with the default settings.
    pub fn mlr() -> Self {
        Self::default()
    }

    /// The modified MLR with the default settings.
    pub fn modified() -> Self {
        MlrConfig {
            variant: MlrVariant::Modified,
            ..Self::default()
        }
    }

    /// The configuration of `method` (`Mlr` or `Mmlr`); `None` for other methods.
    pub fn for_method(method: Method) -> Option<Self> {
        MlrVariant::ALL
            .into_iter()
            .find(|v| v.method() == method)
            .map(|variant| MlrConfig {
                variant,
                ..Self::default()
            })
    }

    /// Sets the primary pair (sensor indices).
    pub fn primary(mut self, a: usize, b: usize) -> Self {
        self.primary = Some((a, b));
        self
    }

    /// Sets the stopping threshold ε, radians.
    pub fn epsilon_rad(mut self, epsilon_rad: f64) -> Self {
        self.epsilon_rad = epsilon_rad;
        self
    }

    /// Sets the iteration limit.
    pub fn max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }

    /// Sets the smallest crossing angle γ_min, radians.
    pub fn min_crossing_rad(mut self, min_crossing_rad: f64) -> Self {
        self.min_crossing_rad = min_crossing_rad;
        self
    }

    /// Sets the primary pair from two sensor ids. Unknown or repeated ids are an
    /// [`Error::InvalidParameter`] named `primary`.
    pub fn primary_ids(self, sensors: &[Sensor], ids: &[impl AsRef<str>]) -> Result<Self> {
        if ids.len() != 2 {
            return Err(invalid(
                "primary",
                format!("expected two sensor ids (e.g. A,B), got {}", ids.len()),
            ));
        }
        let index = |id: &str| {
            sensors
                .iter()
                .position(|s| s.id == id.trim())
                .ok_or_else(|| {
                    let known: Vec<&str> = sensors.iter().map(|s| s.id.as_str()).collect();
                    invalid(
                        "primary",
                        format!(
                            "unknown sensor id \"{id}\" (the sensors are {})",
                            known.join(", ")
                        ),
                    )
                })
        };
        let a = index(ids[0].as_ref())?;
        let b = index(ids[1].as_ref())?;
        if a == b {
            return Err(invalid(
                "primary",
                "the two sensors of the primary pair must differ",
            ));
        }
        Ok(self.primary(a, b))
    }
}

impl Config for MlrConfig {
    type Checked = MlrEstimator;

    /// Validates the settings once and builds the estimator. Errors are
    /// [`Error::InvalidParameter`] named by the field (`epsilon_rad`, `max_iterations`,
    /// `min_crossing_rad`, `primary`).
    fn check(&self) -> Result<MlrEstimator> {
        if !(self.epsilon_rad.is_finite() && self.epsilon_rad > 0.0) {
            return Err(invalid(
                "epsilon_rad",
                format!(
                    "must be a finite number > 0 (got {}°)",
                    rad_to_deg(self.epsilon_rad)
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(invalid("max_iterations", "must be at least 1"));
        }
        if !(self.min_crossing_rad.is_finite()
            && self.min_crossing_rad >= 0.0
            && self.min_crossing_rad < std::f64::consts::FRAC_PI_2)
        {
            return Err(invalid(
                "min_crossing_rad",
                format!(
                    "must be in [0, 90) degrees (got {})",
                    rad_to_deg(self.min_crossing_rad)
                ),
            ));
        }
        if let Some((a, b)) = self.primary
            && a == b
        {
            return Err(invalid(
                "primary",
                "the two sensors of the primary pair must differ",
            ));
        }
        Ok(MlrEstimator {
            config: self.clone(),
        })
    }
}

/// MLR or the modified MLR, with a validated configuration (build it with
/// [`Config::check`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MlrEstimator {
    config: MlrConfig,
}

/// What one pass over all units produced (besides `F` and `g`, kept in [`Workspace`]).
struct Pass {
    units_used: usize,
    measurements_used: usize,
}

/// Per-unit records of the final pass.
struct Record<'a> {
    positions: &'a mut Vec<Option<Point>>,
    substituted: &'a mut Vec<usize>,
    skipped: &'a mut Vec<usize>,
    /// The sandwich covariance's sums ([`covariance`]).
    sandwich: &'a mut Sandwich,
    /// Used units whose reference pair is in the blind spot ([`conditioning`]).
    blind_spots: &'a mut usize,
}

/// Everything an estimate reuses from pass to pass: nothing is allocated per unit or per
/// iteration.
struct Workspace {
    /// The current unit's linearisation.
    unit: UnitWork,
    /// `F = Σ_k Ω_kᵀ Ψ_k⁻¹ Ω_k` of the last pass.
    f: DMatrix<f64>,
    /// `g = Σ_k Ω_kᵀ Ψ_k⁻¹ X̄_0,k` of the last pass.
    g: DVector<f64>,
}

impl Workspace {
    fn new(n: usize) -> Self {
        Workspace {
            unit: UnitWork::with_capacity(n),
            f: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
        }
    }

    /// Solves `F β = g` in place (Cholesky; `g` becomes the solution), keeping the
    /// buffers. [`Error::NotObservable`] when `F` is not positive definite.
    fn solve_in_place(&mut self) -> Result<()> {
        let f = std::mem::replace(&mut self.f, DMatrix::zeros(0, 0));
        let chol = f.cholesky().ok_or_else(|| Error::NotObservable {
            reason: "the MLR information matrix F is not positive definite".into(),
            condition_number: None,
        })?;
        chol.solve_mut(&mut self.g);
        self.f = chol.unpack();
        Ok(())
    }
}

impl MlrEstimator {
    /// The validated configuration.
    pub fn config(&self) -> &MlrConfig {
        &self.config
    }

    fn settings(&self, n_sensors: usize) -> Result<Settings> {
        let primary = self.config.primary.unwrap_or((0, 1));
        if primary.0 >= n_sensors || primary.1 >= n_sensors {
            return Err(invalid(
                "primary",
                format!(
                    "sensor index {} out of range: there are {n_sensors} sensors",
                    primary.0.max(primary.1)
                ),
            ));
        }
        Ok(Settings {
            primary,
            variant: self.config.variant,
            min_sin_crossing: self.config.min_crossing_rad.sin(),
        })
    }

    /// One pass over all units at `beta` (math.md §4 steps 1–5), on the measurements
    /// `used` (`None`: all): `F` and `g` into `ws`. `sensors` is the station table.
    fn pass(
        &self,
        sensors: crate::measurements::StationTable<'_>,
        measurements: &Measurements,
        beta: &DVector<f64>,
        (settings, used): (Settings, Option<&[bool]>),
        ws: &mut Workspace,
        mut record: Option<Record<'_>>,
    ) -> Pass {
        ws.f.fill(0.0);
        ws.g.fill(0.0);
        let mut pass = Pass {
            units_used: 0,
            measurements_used: 0,
        };
        for u in 0..measurements.n_units() {
            let unit_u = UnitData::of(measurements, u, used);
            let status = linearise_unit(sensors, unit_u, beta, settings, &mut ws.unit);
            let position = match status {
                UnitStatus::Used { .. } => accumulate(&mut ws.unit, beta, &mut ws.f, &mut ws.g),
                _ => None,
            };
            if position.is_some() {
                pass.units_used += 1;
                pass.measurements_used += ws.unit.slots.len();
            }
            if let Some(rec) = record.as_mut() {
                if let Some(x) = position {
                    rec.sandwich.add_unit(sensors, &ws.unit, &x);
                    if let Some(r) = &ws.unit.reference
                        && !reference::usable(&r.triangulation, settings.min_sin_crossing)
                    {
                        *rec.blind_spots += 1;
                    }
                }
                rec.positions.push(position);
                match (status, position) {
                    (UnitStatus::Used { substituted: true }, Some(_)) => rec.substituted.push(u),
                    (UnitStatus::Skipped, _) | (UnitStatus::Used { .. }, None) => {
                        rec.skipped.push(u)
                    }
                    _ => {}
                }
            }
        }
        pass
    }
}

/// [`Error::NotObservable`] naming the sensors without information (an empty or non-finite
/// diagonal entry of `F`).
fn check_silent(f: &DMatrix<f64>, sensors: &[Sensor]) -> Result<()> {
    let silent: Vec<&str> = (0..f.nrows())
        .filter(|&i| f[(i, i)].is_nan() || f[(i, i)] <= 0.0)
        .map(|i| sensors[i].id.as_str())
        .collect();
    if silent.is_empty() {
        return Ok(());
    }
    Err(Error::NotObservable {
        reason: format!(
            "sensor(s) {} have no measurement in a usable scan (one seen by three or \
             more sensors with a usable reference pair)",
            silent.join(", ")
        ),
        condition_number: Some(f64::INFINITY),
    })
}

/// Checks that `F` is well conditioned and returns its condition number (ratio of the
/// extreme eigenvalues); [`Error::NotObservable`] otherwise, naming sensors without
/// information. Run once, on the final `F` (the iterations only need its Cholesky factor).
fn check_information(f: &DMatrix<f64>, sensors: &[Sensor]) -> Result<f64> {
    check_silent(f, sensors)?;
    let eig = f.clone().symmetric_eigen().eigenvalues;
    let max = eig.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = eig.iter().cloned().fold(f64::INFINITY, f64::min);
    let cond = if min > 0.0 { max / min } else { f64::INFINITY };
    if !(cond.is_finite() && cond <= MAX_CONDITION_NUMBER) {
        return Err(Error::NotObservable {
            reason: "the MLR information matrix F is singular or ill-conditioned".into(),
            condition_number: Some(cond),
        });
    }
    Ok(cond)
}

impl Estimator for MlrEstimator {
    fn method(&self) -> Method {
        self.config.variant.method()
    }

    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        // A geodetic field: the planar MLR in its local frame, on azimuths turned by the
        // meridian convergence at each sensor (math.md §13).
        if let Some((planar, gamma)) = crate::sensor::planar_view(sensors) {
            return self.estimate(&planar, &measurements.planar_view(&gamma));
        }
        check_inputs(sensors, measurements)?;
        let settings = self.settings(sensors.len())?;
        // No information from units at their own sensor (math.md §17), judged at the
        // positions re-fitted at the estimate (the diagnostics' positions).
        crate::at_sensor::leave_out_at_sensors(sensors, measurements, true, |m, _| {
            self.run(sensors, m, settings, None)
        })
    }
}

impl MlrEstimator {
    /// The MLR iteration from `β̂ = 0` and the final pass, on the measurements `used`
    /// (`None`: all).
    fn run(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        settings: Settings,
        used: Option<&[bool]>,
    ) -> Result<Estimate> {
        let n = sensors.len();
        // Each bearing's line from its station (math.md §19).
        let stations = measurements.station_table(sensors);

        let mut ws = Workspace::new(n);
        let mut beta = DVector::zeros(n);
        let mut history = Vec::with_capacity(self.config.max_iterations.min(64) + 1);
        history.push(beta.clone());
        let mut converged = false;
        let mut iterations = 0;
        while iterations < self.config.max_iterations {
            self.pass(
                stations,
                measurements,
                &beta,
                (settings, used),
                &mut ws,
                None,
            );
            check_silent(&ws.f, sensors)?;
            ws.solve_in_place()?;
            let next = &ws.g;
            if !next.iter().all(|v| v.is_finite()) {
                return Err(Error::NotObservable {
                    reason: "the MLR iteration diverged (non-finite bias)".into(),
                    condition_number: None,
                });
            }
            iterations += 1;
            let step = (next - &beta).norm();
            beta.copy_from(next);
            history.push(beta.clone());
            if step <= self.config.epsilon_rad {
                converged = true;
                break;
            }
        }

        let mut positions = Vec::with_capacity(measurements.n_units());
        let mut substituted = Vec::new();
        let mut skipped = Vec::new();
        let mut sandwich = Sandwich::new(n);
        let mut blind_spots = 0;
        let last = self.pass(
            stations,
            measurements,
            &beta,
            (settings, used),
            &mut ws,
            Some(Record {
                positions: &mut positions,
                substituted: &mut substituted,
                skipped: &mut skipped,
                sandwich: &mut sandwich,
                blind_spots: &mut blind_spots,
            }),
        );
        // MLR's F counts the pseudo-ranges as information (full rank even from one unit):
        // observability is judged on the exact J_β at the final positions.
        let condition_number = observability::check_observable(sensors, measurements, &positions)?;
        conditioning::check_condition_number(condition_number)?;
        conditioning::check_blind_spots(blind_spots, last.units_used, condition_number)?;
        let cond = check_information(&ws.f, sensors)?;
        let covariance = sandwich.covariance().ok_or_else(|| Error::NotObservable {
            reason: "the derivative of the MLR estimating equation is singular".into(),
            condition_number: Some(cond),
        })?;
        Ok(Estimate {
            method: self.method(),
            bias_rad: beta,
            covariance_rad2: covariance,
            termination: if converged {
                Termination::Converged
            } else {
                Termination::MaxIterations
            },
            iterations,
            units_used: last.units_used,
            measurements_used: last.measurements_used,
            positions,
            history_rad: history,
            cost: None,
            warnings: Vec::new(),
            details: MethodDetails::Mlr(MlrDetails {
                substituted_units: substituted,
                skipped_units: skipped,
                downweighted: Vec::new(),
            }),
        })
    }
}

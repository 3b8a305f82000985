//! Exact maximum likelihood over all positions and biases: Levenberg–Marquardt with the
//! per-unit Schur complement (math.md §6).
//!
//! The estimator minimises
//!
//! ```text
//! J(x(1..K), β) = Σ_k Σ_{i ∈ S(k)} wrap(z_i(k) − β_i − h_i(x(k)))² / σ_i²
//! ```
//!
//! jointly over the position `x(k)` of every unit (target, scan) and the `n` biases. Each
//! Levenberg–Marquardt step solves the damped normal equations `(A + λ D) δ = g`
//! (`A = JᵀWJ`, `D = diag(A)`, `g = JᵀW r`) through their arrow structure: each unit's
//! 2×2 block is eliminated ([`schur`](self) step), the `n×n` reduced system is solved by
//! Cholesky for `Δβ`, and `Δx(k) = U_k⁻¹ (g_x(k) − C_k Δβ)` is back-substituted. No matrix
//! larger than `n×n` is formed; one step costs `O(K·n + n³)`.
//!
//! * **Start.** β = 0; each unit starts at the intersection of the pair of its bearing lines
//!   with the widest crossing angle that meet in front of both sensors. A unit without such
//!   a pair starts at the start of the nearest unit of the same target (previous scan first,
//!   else the next); a target without any such pair has its units dropped. Units with fewer
//!   than three measurements carry no information about β (a unit of two is fitted
//!   exactly by the intersection of its bearing lines, whatever β, and adds information of
//!   rank `2 − 2 = 0`), so they are left out of the iteration; the position reported for a
//!   unit of two is the intersection of its bearing lines corrected by β̂ (when they meet in
//!   front of both sensors). Leaving them out also keeps their positions, which run off to
//!   infinity where the two lines become parallel, from stalling the iteration.
//! * **Two stages when starts are unreliable.** A start is reliable when its relative
//!   sensitivity to a bearing error, `κ = √(r_a² + r_b²) / (|sin γ| · min(r_a, r_b))`, is at
//!   most `START_MAX_SENSITIVITY`. Where a track passes near one sensor on the line
//!   towards the others, every pair is nearly anti-parallel with one short range: the
//!   β = 0 intersection then lands hundreds of metres off or next to the sensor, where the
//!   bearing Jacobian (`1/r`) is huge, and those few units drag the first steps into a
//!   false minimum (a bias of tens of degrees with the units parked on a sensor). When the
//!   unreliable starts hold more than `UNRELIABLE_MAX_SHARE` of the start information
//!   (`Σ w_a/r_a² + w_b/r_b²` of the chosen pairs, which is what makes a unit near a sensor
//!   dominate), the estimator first solves the reliable units alone (to a
//!   bias step of `STAGE1_STEP_TOLERANCE_RAD`), then starts the other units from their
//!   bearings corrected by that bias estimate, keeps the first-stage positions of the
//!   reliable ones, and iterates on all to the configured tolerances (iterations and
//!   history of both stages are reported together). If the first stage
//!   fails or does not converge, the estimator starts from β = 0 as usual.
//! * **The iteration** (two damping modes, Newton blocks near the optimum, Nielsen's
//!   damping rule, the stopping rule and the [`Termination`](crate::Termination) reasons) is the solver's, over
//!   any kind of nuisance block: see `solver.rs` (`NEWTON_MAX_STEP_RAD`).
//!   ([`MlConfig::damp_positions`] starts in the mode that damps every block.)
//! * **Covariance.** The inverse of the undamped Schur-reduced information
//!   `Σ_k (W_k − W_k A_k (A_kᵀ W_k A_k)⁻¹ A_kᵀ W_k)` at the estimate; when it is singular or
//!   ill-conditioned the estimator returns [`Error::NotObservable`] (also checked at the
//!   start, before iterating).
//! * **Speed and determinism.** Per-unit state lives in flat arrays allocated once per
//!   estimate; residuals and the position blocks are evaluated once per trial step and
//!   reused. Units are processed in fixed chunks of `CHUNK_UNITS`; above
//!   [`MlConfig::parallel_threshold_units`] the chunks run on rayon's pool. Chunk results
//!   are summed in chunk order, so the numbers do not depend on the number of threads.
//!   The per-measurement kernels are compiled twice, with and without fused multiply–add
//!   (`mul_add`); the fused ones run where the CPU has the instruction (detected once per
//!   estimate), which makes them about 15 % faster and changes results in the last bits only.

//!
//! # Layout
//!
//! | file | what |
//! |---|---|
//! | `config.rs` | [`MlConfig`], checked by [`Config::check`](crate::Config::check) |
//! | `evaluate.rs` | passes over chunks of blocks, sequential or parallel, and the FMA dispatch |
//! | `solver.rs` | the Levenberg–Marquardt state machine on the reduced bias system |
//! | `globals.rs` | the global unknowns as blocks (`GlobalBlock`): azimuth biases, clock offsets; their tolerances, scales, `V`, prior |
//! | `fma.rs` | the run-time detection of fused multiply–add (the residual and `mul_add` are [`crate::measurement_model`]'s) |
//! | `per_unit/` | the per-unit position blocks (`position.rs`: the block and its kernels, fixed-size for 3–5 measurements), their starts and the two-stage decision (`start.rs`), variable projection of units near a sensor (`projection.rs`) |
//! | `search/` | the global search: when it runs, its candidates, the choice, restarts, large data (`mod.rs`); the grid over two sensors' biases that gives the candidates (`grid.rs`) |
//! | `motion/` | the estimate with a motion model (its track blocks are in `nuisance/`): the estimate (`estimate.rs`, `start.rs`), its result (`result.rs`, `tracks.rs`, `residuals.rs`) |

mod config;
mod description;
mod evaluate;
mod fma;
mod globals;
mod motion;
mod per_unit;
mod search;
mod solver;

pub use config::{DEFAULT_MAX_ITERATIONS, MlConfig};
pub(crate) use per_unit::start::{STAGE1_STEP_TOLERANCE_RAD, START_MAX_SENSITIVITY};

use nalgebra::{DVector, Vector2};

use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method, MethodDetails, MlDetails, check_inputs};
use crate::geometry::Point;
use crate::information::{MIN_RECIPROCAL_CONDITION, covariance_from_information};
use crate::measurement_model::{GeodeticAzimuth, MeasurementModel, PlanarAzimuth};
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};
use evaluate::Evaluator;
use globals::{AzimuthBiases, BiasPrior, Globals};
use per_unit::position::{UnitPositions, UnitState};
use per_unit::start::{Start, fill_missing_starts, needs_two_stages};
use search::{WEAK_SEARCH_MAX_UNITS, plausible, weakly_determined};

/// The exact maximum-likelihood estimator (method `ml`). See the [module](self) docs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MlEstimator {
    config: MlConfig,
}

impl MlEstimator {
    /// The estimator with [`MlConfig::default`].
    pub fn new() -> Self {
        Self::default()
    }

    /// The estimator of a configuration that [`Config::check`](crate::Config::check) has
    /// accepted.
    pub(crate) fn with_config(config: MlConfig) -> Self {
        MlEstimator { config }
    }

    /// Its configuration.
    pub fn config(&self) -> &MlConfig {
        &self.config
    }

    /// The first of two stages, when the units with unreliable starts weigh (see the module
    /// docs): estimates the biases from the reliable units alone and, when that converges,
    /// keeps their positions and starts the others from their bearings corrected by it.
    /// Returns the first stage's estimate (its biases are the start of the second).
    #[allow(clippy::too_many_arguments)]
    fn first_stage<M: MeasurementModel>(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        blocks: &UnitPositions<'_, M>,
        candidates: &[u32],
        starts: &mut [Option<Start>],
        initial: Option<&[f64]>,
        parallel: bool,
    ) -> Option<Estimate> {
        let reliable = |s: &Option<Start>| s.is_some_and(|s| s.kappa <= START_MAX_SENSITIVITY);
        let chosen: Vec<usize> = (0..candidates.len())
            .filter(|&j| reliable(&starts[j]))
            .collect();
        if chosen.is_empty() {
            return None;
        }
        let cfg = &self.config;
        let first = MlEstimator::with_config(MlConfig {
            step_tolerance_rad: cfg.step_tolerance_rad.max(STAGE1_STEP_TOLERANCE_RAD),
            ..cfg.clone()
        });
        let chosen_units: Vec<u32> = chosen.iter().map(|&j| candidates[j]).collect();
        let e1 = first
            .iterate_with(
                blocks.model,
                sensors,
                &measurements.subset(&chosen_units),
                initial,
                None,
            )
            .ok()
            .filter(|e| e.converged())?;
        // Reliable units go on from their first-stage positions (unit `sj` of the subset is
        // candidate `chosen[sj]`), the others start from their bearings corrected by the
        // first-stage biases.
        let mut kept = vec![false; candidates.len()];
        for (sj, &j) in chosen.iter().enumerate() {
            if let Some(x) = e1.positions[sj] {
                kept[j] = true;
                starts[j] = Some(Start {
                    x,
                    kappa: 0.0,
                    weight: 0.0,
                });
            }
        }
        let others: Vec<usize> = (0..candidates.len()).filter(|&j| !kept[j]).collect();
        let other_units: Vec<u32> = others.iter().map(|&j| candidates[j]).collect();
        let mut other_starts = vec![None; others.len()];
        blocks.starts(
            &other_units,
            &mut other_starts,
            Some(e1.bias_rad.as_slice()),
            parallel,
        );
        for (&j, s) in others.iter().zip(other_starts) {
            starts[j] = s;
        }
        Some(e1)
    }
}

impl Estimator for MlEstimator {
    fn method(&self) -> Method {
        Method::Ml
    }

    /// The iteration from the configured start ([`MlConfig::initial_bias_rad`], else the
    /// bias-free start; restarted once when it converged slowly), and, when that does not
    /// converge, its fit is implausible (χ² p-value below 0.001) or its
    /// biases are weakly determined (scaled condition number above 15), the global search (`search.rs`):
    /// the estimate of lowest cost among those that converged (else of lowest cost) is
    /// returned, its biases wrapped to (−π, π]. (Robust estimation wraps it:
    /// [`crate::robust::Robust`].)
    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        if self.config.motion.is_active() {
            return motion::estimate::estimate(&self.config, sensors, measurements);
        }
        check_inputs(sensors, measurements)?;
        let mut e = self.estimate_settled(sensors, measurements)?;
        // A point that is no minimum: its standard deviations as wide as its profile says.
        if !e.converged() {
            let prior = crate::ml::globals::BiasPrior::of(sensors, self.config.bias_prior_std_rad);
            widen_unconverged(sensors, measurements, &mut e, prior.as_ref());
        }
        Ok(e)
    }

    /// The estimate of [`MlEstimator::estimate`] with the iteration started at `start_rad`
    /// instead of [`MlConfig::initial_bias_rad`] (when given).
    fn estimate_from(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        start_rad: Option<&[f64]>,
    ) -> Result<Estimate> {
        let Some(start) = start_rad else {
            return self.estimate(sensors, measurements);
        };
        let cfg = MlConfig {
            initial_bias_rad: Some(start.to_vec()),
            ..self.config.clone()
        };
        crate::config::Config::check(&cfg)?.estimate(sensors, measurements)
    }
}

impl MlEstimator {
    /// The estimate of `m` (the measurements of `previous` without a few bearings) from
    /// the biases of `previous`: the iteration from them, which keeps the global search's
    /// answer (and its flag); the full estimate from them when that does not converge or
    /// fails.
    fn estimate_again(
        &self,
        sensors: &[Sensor],
        m: &Measurements,
        previous: &Estimate,
    ) -> Result<Estimate> {
        let start: Vec<f64> = previous.bias_rad.iter().copied().collect();
        if let Ok(mut e) = self.iterate_restarted(sensors, m, Some(&start))
            && e.converged()
        {
            let mut searched = false;
            if let (MethodDetails::Ml(d), MethodDetails::Ml(p)) =
                (&mut e.details, &previous.details)
            {
                d.global_search = p.global_search;
                searched = p.global_search;
            }
            // The searched answer, its bearings at a sensor left out: as poorly determined
            // as the search would judge it now (math.md §9).
            if searched {
                self.judge_geometry(sensors, m, &mut e);
            }
            return Ok(finish(e));
        }
        MlEstimator::with_config(MlConfig {
            initial_bias_rad: Some(start),
            ..self.config.clone()
        })
        .estimate_plain(sensors, m)
    }

    /// The iteration on `m` (the measurements `full` of `previous` without a few bearings)
    /// from the biases of `previous`, every unit that kept all its bearings started at its
    /// position there (the others at their triangulation), restarted when slow as any
    /// iteration: the rounds of math.md §17 of large data judged after them
    /// ([`Self::estimate_settled`]). (From fresh triangulations the first round took 23
    /// iterations on the close-pass track of 10⁶ scans, from the positions before 14.
    /// Elsewhere the rounds start afresh, [`Self::estimate_again`]: on three collinear
    /// sensors and a far target, positions kept from a collapsed fit (a unit at infinity)
    /// led a round after the search to an answer 22 σ off with a standard deviation of
    /// 4°.)
    fn iterate_again(
        &self,
        sensors: &[Sensor],
        full: &Measurements,
        m: &Measurements,
        previous: &Estimate,
    ) -> Result<Estimate> {
        let start: Vec<f64> = previous.bias_rad.iter().copied().collect();
        let warm: Vec<Option<Point>> = m
            .unit_keys()
            .iter()
            .enumerate()
            .map(|(j, key)| {
                let u = full.find_unit(m.target_label(*key), key.scan)?;
                let whole = m.unit(j).sensors.len() == full.unit(u).sensors.len();
                if whole {
                    previous.positions.get(u).copied().flatten()
                } else {
                    None
                }
            })
            .collect();
        let e = self.iterate_warm(sensors, m, Some(&start), Some(&warm))?;
        Ok(self.restarted(sensors, m, e))
    }

    /// [`MlEstimator::estimate`] without a motion model, before the check for units at
    /// their own sensor: the iteration from the configured start and, when needed, the
    /// global search.
    fn estimate_plain(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        let initial = self.config.initial_bias_rad.as_deref();
        let first = self.iterate_restarted(sensors, measurements, initial);
        self.searched_if_needed(sensors, measurements, first)
    }

    /// `first` (the iteration from the configured start) as returned, or the global search
    /// from it when it needs one ([`Self::needs_search`]).
    fn searched_if_needed(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        first: Result<Estimate>,
    ) -> Result<Estimate> {
        if !Self::needs_search(&first) {
            return first.map(finish);
        }
        self.global_search(sensors, measurements, first)
    }

    /// The estimate with no information from units at their own sensor (math.md §17): the
    /// iteration from the configured start and, when needed ([`Self::needs_search`]), the
    /// global search, then rounds of leaving out bearings whose unit is at its own sensor
    /// and iterating again ([`Self::estimate_again`]). On data of more than
    /// [`WEAK_SEARCH_MAX_UNITS`] units (where the search runs on a sample, and costs a few
    /// solves), a converged iteration whose only fault is an implausible fit, with units at
    /// a sensor, is judged after its rounds instead (warm, [`Self::iterate_again`]): the
    /// cost of units that sit in a sensor's cusp is no evidence of a false minimum (on the
    /// close-pass track of 10⁶ scans it made a correct fit implausible, χ² 1006409 on
    /// 999997 degrees of freedom, and a needless search cost three solves). On smaller
    /// data, and for other faults, the search is judged before the rounds: a first
    /// iteration in a false minimum puts units on sensors that the right one does not, and
    /// its rounds would leave their bearings out for good (judged after the rounds, 3 of
    /// 300 random geometries of seed 13 kept right biases with 5 % of their units left
    /// out).
    fn estimate_settled(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
    ) -> Result<Estimate> {
        let initial = self.config.initial_bias_rad.as_deref();
        let first = self.iterate_restarted(sensors, measurements, initial);
        let only_implausible = first
            .as_ref()
            .is_ok_and(|e| e.units_used > WEAK_SEARCH_MAX_UNITS && e.converged() && !plausible(e));
        if only_implausible && let Ok(raw) = &first {
            let settled = crate::at_sensor::leave_out_at_sensors(
                sensors,
                measurements,
                false,
                |m, previous| match previous {
                    None => Ok(raw.clone()),
                    Some(p) => self.iterate_again(sensors, measurements, m, p),
                },
            );
            if settled
                .as_ref()
                .is_ok_and(|e| !e.downweighted().is_empty() && !Self::doubtful(e))
            {
                return settled.map(finish);
            }
        }
        let first = std::cell::RefCell::new(Some(first));
        crate::at_sensor::leave_out_at_sensors(sensors, measurements, false, |m, previous| {
            match previous {
                None => {
                    let first = first
                        .borrow_mut()
                        .take()
                        .unwrap_or_else(|| self.iterate_restarted(sensors, m, initial));
                    self.searched_if_needed(sensors, m, first)
                }
                Some(e) => self.estimate_again(sensors, m, e),
            }
        })
    }

    /// Whether the iteration's estimate `first` needs the global search: it failed (other
    /// than on invalid input), did not converge, has an implausible fit, or weakly
    /// determined biases (on data of up to [`WEAK_SEARCH_MAX_UNITS`] units).
    fn needs_search(first: &Result<Estimate>) -> bool {
        match first {
            Ok(e) => Self::doubtful(e),
            Err(e) => !matches!(e, Error::InvalidParameter { .. } | Error::Input { .. }),
        }
    }

    /// Whether the estimate `e` did not converge, has an implausible fit, or weakly
    /// determined biases (on data of up to [`WEAK_SEARCH_MAX_UNITS`] units).
    fn doubtful(e: &Estimate) -> bool {
        !e.converged()
            || !plausible(e)
            || (weakly_determined(e) && e.units_used <= WEAK_SEARCH_MAX_UNITS)
    }
}

/// An exact-ML estimate that did not converge with its covariance widened to what the cost
/// profile around it says (math.md §9, "Several solutions"; `search/profile.rs`): its
/// curvature at a point that is no minimum says little about how far the answer may be.
/// Unchanged where the profile confirms it. (The MLRs keep their covariances: the paper's
/// estimators as they are, and the profile's re-fits would cost the blind-spot experiment
/// of `reproduce`, where plain MLR does not converge, about 180 ms per estimate.)
fn widen_unconverged(
    sensors: &[Sensor],
    measurements: &Measurements,
    e: &mut Estimate,
    prior: Option<&crate::ml::globals::BiasPrior>,
) {
    if let Some(c) = search::widened_covariance(sensors, measurements, e, prior) {
        let curvature = std::mem::replace(&mut e.covariance_rad2, c);
        if let MethodDetails::Ml(d) = &mut e.details {
            d.curvature_rad2.get_or_insert(curvature);
        }
    }
}

/// The starts of the `candidates` (units) that `warm` gives a position (one optional
/// position per unit): there, as reliable ones.
fn start_warm(starts: &mut [Option<Start>], candidates: &[u32], warm: &[Option<Point>]) {
    for (s, &u) in starts.iter_mut().zip(candidates) {
        if let Some(Some(x)) = warm.get(u as usize) {
            *s = Some(Start {
                x: *x,
                kappa: 0.0,
                weight: 0.0,
            });
        }
    }
}

/// The estimate as returned: biases wrapped to (−π, π].
fn finish(mut e: Estimate) -> Estimate {
    e.bias_rad.apply(|b| *b = crate::angle::wrap_pi(*b));
    e
}

/// Number of units whose estimated position lies more than [`UNRESOLVED_SPREADS`] times
/// the extent of the sensor field (the largest distance between two sensors) from its
/// centre: their bearing lines are parallel to within about a thousandth of a radian, the
/// position is not resolved, and the cost has flat directions in which the iteration can
/// stop at different points.
fn unresolved_units(sensors: &[Sensor], positions: &[Option<Point>]) -> usize {
    let n = sensors.len() as f64;
    let centre = sensors.iter().fold(Point::zeros(), |c, s| c + s.position) / n;
    let spread = sensors
        .iter()
        .flat_map(|a| {
            sensors
                .iter()
                .map(move |b| (a.position - b.position).norm())
        })
        .fold(0.0, f64::max);
    positions
        .iter()
        .flatten()
        .filter(|x| {
            let d = (*x - centre).norm();
            d.is_nan() || d > UNRESOLVED_SPREADS * spread
        })
        .count()
}

/// See `unresolved_units`.
pub(crate) const UNRESOLVED_SPREADS: f64 = 1000.0;

/// Most rounds of moving units next to a sensor to a better minimum and iterating again
/// (see `UnitPositions::polish`).
const POLISH_ROUNDS: usize = 3;

impl MlEstimator {
    /// The iteration from `initial` (radians; `None`: the bias-free start), with the first
    /// stage of the module docs when unreliable starts weigh.
    fn iterate(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
    ) -> Result<Estimate> {
        self.iterate_warm(sensors, measurements, initial, None)
    }

    /// [`Self::iterate`] with the units of `warm` (one optional position per unit of
    /// `measurements`) started where it says instead of at their triangulation, and no
    /// first stage: the iteration again after a few bearings were left out, from where
    /// the estimate before ended.
    fn iterate_warm(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
        warm: Option<&[Option<Point>]>,
    ) -> Result<Estimate> {
        if sensors.iter().any(|s| s.geodetic.is_some()) {
            return self.iterate_geodetic(sensors, measurements, initial, warm);
        }
        self.iterate_with(PlanarAzimuth, sensors, measurements, initial, warm)
    }

    /// [`Self::iterate`] on a geodetic field (math.md §13): the iteration with the geodesic
    /// azimuth's series ([`GeodeticAzimuth`], Karney's to 1.1e-8 rad within each sensor's
    /// `series_range_km`, 680 km at 62°N); when a measurement lies beyond that range, once
    /// more from its biases on the measurements corrected by the difference
    /// `δ = series − geodesic` at the positions found (Karney's azimuth, `geographiclib-rs`,
    /// for those measurements only), so that the residuals at the optimum are the geodesic
    /// ones. `δ` varies over a unit's uncertainty by far less than its size, so treating
    /// it as a constant leaves the geodesic optimum. (With the series the paper scenario at
    /// 62°N, every line within range, costs 1.8–2.5 × the planar estimate instead of 10 ×:
    /// one iteration instead of two and no Karney inverse; `ml/paper_62n` of
    /// `benches/ml.rs`, docs/performance.md.)
    fn iterate_geodetic(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
        warm: Option<&[Option<Point>]>,
    ) -> Result<Estimate> {
        let first = self.iterate_with(GeodeticAzimuth, sensors, measurements, initial, warm)?;
        if !first.converged() {
            return Ok(first);
        }
        // Per station: a moving sensor's lines start where it measured (math.md §19).
        let stations = measurements.station_table(sensors);
        let beyond = |u: usize, i: usize| match (stations.get(i).geodetic, first.positions[u]) {
            (Some(g), Some(x)) => g.row.beyond_series(x.x, x.y).then_some((g, x)),
            _ => None,
        };
        let any_beyond = measurements.units().enumerate().any(|(u, unit)| {
            unit.stations
                .iter()
                .any(|&i| beyond(u, i as usize).is_some())
        });
        if !any_beyond {
            return Ok(first);
        }
        let corrected = measurements.mapped_at_stations(|u, i, z| match beyond(u, i) {
            Some((g, x)) => {
                z + crate::angle::wrap_pi(g.row.azimuth(x.x, x.y) - g.geodesic_azimuth(&x))
            }
            None => z,
        });
        let beta = first.bias_rad.as_slice().to_vec();
        let second = self.iterate_with(GeodeticAzimuth, sensors, &corrected, Some(&beta), None)?;
        Ok(if second.converged() { second } else { first })
    }

    /// [`Self::iterate`] with the measurement model `model`.
    fn iterate_with<M: MeasurementModel>(
        &self,
        model: M,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
        warm: Option<&[Option<Point>]>,
    ) -> Result<Estimate> {
        let n = sensors.len();
        let cfg = &self.config;

        // Units with at least three measurements; see the module docs for those with two.
        let offsets = measurements.offsets();
        let candidates: Vec<u32> = (0..measurements.n_units())
            .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
            .map(|u| u as u32)
            .collect();
        let parallel = candidates.len() >= cfg.parallel_threshold_units;
        let blocks = UnitPositions::with_model(model, sensors, measurements, parallel);
        if let Some(b) = initial
            && b.len() != n
        {
            return Err(crate::config::invalid(
                "initial_bias_rad",
                format!("has {} values for {n} sensors", b.len()),
            ));
        }
        let mut starts = vec![None; candidates.len()];
        blocks.starts(&candidates, &mut starts, initial, parallel);
        if let Some(warm) = warm {
            start_warm(&mut starts, &candidates, warm);
        }
        // Units whose start is too sensitive to the (unknown) biases would lead the first
        // steps astray: when they weigh, a first stage on the reliable units alone gives
        // the biases every unit then starts from (see the module docs).
        let stage1 = if warm.is_none() && needs_two_stages(&starts) {
            self.first_stage(
                sensors,
                measurements,
                &blocks,
                &candidates,
                &mut starts,
                initial,
                parallel,
            )
        } else {
            None
        };
        let mut starts: Vec<Option<Point>> = starts.into_iter().map(|s| s.map(|s| s.x)).collect();
        fill_missing_starts(measurements, &candidates, &mut starts);
        let mut cur: Vec<UnitState> = candidates
            .iter()
            .zip(&starts)
            .filter_map(|(&unit, s)| {
                s.map(|x| UnitState {
                    unit,
                    x,
                    anchor: x,
                    ..Default::default()
                })
            })
            .collect();
        drop((starts, candidates));
        blocks.assign_offsets(&mut cur);
        let units_used = cur.len();
        let measurements_used = cur.iter().map(|st| blocks.unit_range(st.unit).len()).sum();

        let beta0 = match &stage1 {
            Some(e1) => e1.bias_rad.as_slice().to_vec(),
            None => initial.map_or_else(|| vec![0.0; n], <[f64]>::to_vec),
        };
        let rows = blocks.rows_at(&beta0);
        let two_stages = stage1.is_some();
        // The first stage's iterations count as part of this estimate.
        let (history, iterations) = match stage1 {
            Some(e1) => (e1.history_rad, e1.iterations),
            None => (Vec::new(), 0),
        };
        let mut ev = Evaluator::new(&blocks, &cur, n, units_used >= cfg.parallel_threshold_units);
        let mut biases = AzimuthBiases::new(sensors, cfg.step_tolerance_rad);
        biases.prior = BiasPrior::of(sensors, cfg.bias_prior_std_rad);
        biases.moved.clone_from(&blocks.moved);
        let globals = Globals::new(vec![&biases]);
        let settings = solver::Settings {
            max_iterations: cfg.max_iterations,
            cost_tolerance: cfg.cost_tolerance,
            initial_damping: cfg.initial_damping,
            fast: !cfg.damp_positions,
        };
        let solver = solver::Solver::new(
            &mut ev, &globals, cur, beta0, rows, settings, history, iterations,
        )
        .ok_or_else(|| Error::NotObservable {
            reason: "the start positions give a non-finite cost".into(),
            condition_number: None,
        })?;
        // Observability at the start, before any work.
        covariance_from_information(&solver.information(), sensors, cfg.min_reciprocal_condition)?;
        let mut sol = solver.run();
        // Units next to a sensor have several minima: move those that sit in a clearly worse
        // one than another pair of their bearing lines leads to, and iterate again. Where no
        // start was unreliable (one stage), the units started near their own minima.
        let polish_rounds = POLISH_ROUNDS;
        for _ in 0..polish_rounds {
            if !sol.termination.is_converged() {
                break;
            }
            let rows = blocks.rows_at(&sol.beta);
            let mut states = sol.states;
            if blocks.polish(&mut states, &rows) == 0 {
                sol.states = states;
                break;
            }
            let max_iterations = cfg.max_iterations.saturating_sub(sol.iterations).max(1);
            let again = solver::Solver::new(
                &mut ev,
                &globals,
                states,
                sol.beta,
                rows,
                solver::Settings {
                    max_iterations,
                    ..settings
                },
                sol.history,
                sol.iterations,
            )
            .ok_or_else(|| Error::NotObservable {
                reason: "the polished positions give a non-finite cost".into(),
                condition_number: None,
            })?;
            sol = again.run();
        }

        let info = sol.information;
        let (covariance_rad2, condition_number) = crate::information::covariance_with_condition(
            &info,
            sensors,
            cfg.min_reciprocal_condition,
        )?;
        let mut positions = vec![None; measurements.n_units()];
        for st in &sol.states {
            positions[st.unit as usize] = Some(st.x);
        }
        // Units of two measurements: the intersection of their bearing lines at β̂.
        let mut dirs = vec![Vector2::zeros(); 2];
        let rot = blocks.rows_at(&sol.beta);
        for (u, slot) in positions.iter_mut().enumerate() {
            if offsets[u + 1] - offsets[u] == 2 {
                *slot = blocks.start_of_corrected(u as u32, &rot, &mut dirs);
            }
        }
        // The rest of the observability check, on the information just formed: it is
        // `J_β` at these positions (units of two add nothing to it).
        if cfg.min_reciprocal_condition < MIN_RECIPROCAL_CONDITION {
            covariance_from_information(&info, sensors, MIN_RECIPROCAL_CONDITION)?;
        }
        crate::observability::check_determined(
            sensors,
            measurements,
            &positions,
            &info,
            &covariance_rad2,
        )?;
        let mut warnings = Vec::new();
        let unresolved = unresolved_units(sensors, &positions);
        if unresolved > 0 {
            warnings.push(Warning::new(WarningCode::UnresolvedUnits, format!(
                "{unresolved} unit(s) have no resolved position (their bearing lines are nearly \
                 parallel: the estimate puts them more than {UNRESOLVED_SPREADS:.0} times the \
                 extent of the sensor field away); the fit may have other optima"
            )));
        }
        Ok(Estimate {
            method: Method::Ml,
            bias_rad: DVector::from_vec(sol.beta),
            covariance_rad2,
            termination: sol.termination,
            iterations: sol.iterations,
            units_used,
            measurements_used,
            positions,
            history_rad: sol.history,
            cost: Some(sol.cost),
            warnings,
            details: MethodDetails::Ml(MlDetails {
                two_stages,
                global_search: false,
                condition_number,
                motion: None,
                downweighted: Vec::new(),
                curvature_rad2: None,
            }),
        })
    }
}

#[cfg(test)]
mod tests;

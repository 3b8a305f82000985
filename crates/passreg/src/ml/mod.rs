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
//!   most [`START_MAX_SENSITIVITY`]. Where a track passes near one sensor on the line
//!   towards the others, every pair is nearly anti-parallel with one short range: the
//!   β = 0 intersection then lands hundreds of metres off or next to the sensor, where the
//!   bearing Jacobian (`1/r`) is huge, and those few units drag the first steps into a
//!   false minimum (a bias of tens of degrees with the units parked on a sensor). When the
//!   unreliable starts hold more than [`UNRELIABLE_MAX_SHARE`] of the start information
//!   (`Σ w_a/r_a² + w_b/r_b²` of the chosen pairs, which is what makes a unit near a sensor
//!   dominate), the estimator first solves the reliable units alone (to a
//!   bias step of [`STAGE1_STEP_TOLERANCE_RAD`]), then starts the other units from their
//!   bearings corrected by that bias estimate, keeps the first-stage positions of the
//!   reliable ones, and iterates on all to the configured tolerances (iterations and
//!   history of both stages are reported together). If the first stage
//!   fails or does not converge, the estimator starts from β = 0 as usual.
//! * **The iteration** (two damping modes, Newton blocks near the optimum, Nielsen's
//!   damping rule, the stopping rule and the [`Termination`](crate::Termination) reasons) is the solver's, over
//!   any kind of nuisance block: see `solver.rs` ([`NEWTON_MAX_STEP_RAD`]).
//!   ([`MlConfig::damp_positions`] starts in the mode that damps every block.)
//! * **Covariance.** The inverse of the undamped Schur-reduced information
//!   `Σ_k (W_k − W_k A_k (A_kᵀ W_k A_k)⁻¹ A_kᵀ W_k)` at the estimate; when it is singular or
//!   ill-conditioned the estimator returns [`Error::NotObservable`] (also checked at the
//!   start, before iterating).
//! * **Speed and determinism.** Per-unit state lives in flat arrays allocated once per
//!   estimate; residuals and the position blocks are evaluated once per trial step and
//!   reused. Units are processed in fixed chunks of [`CHUNK_UNITS`]; above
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
//! | `block.rs` | the `NuisanceBlocks` trait: what the solver needs of a kind of nuisance unknown |
//! | `unit_position.rs` | the per-unit position block and its kernels (fixed-size for 3–5 measurements, one code) |
//! | `start.rs` | start positions and the two-stage decision |
//! | `evaluate.rs` | passes over chunks of blocks, sequential or parallel, and the FMA dispatch |
//! | `solver.rs` | the Levenberg–Marquardt state machine on the reduced bias system |
//! | `residual.rs`, `fma.rs` | the residual without `atan2`, fused multiply–add |

mod block;
mod config;
mod evaluate;
mod fma;
mod global;
mod projection;
mod residual;
mod solver;
mod start;
mod unit_position;

pub use config::MlConfig;
pub use solver::NEWTON_MAX_STEP_RAD;
pub use start::{STAGE1_STEP_TOLERANCE_RAD, START_MAX_SENSITIVITY, UNRELIABLE_MAX_SHARE};
pub use unit_position::CHUNK_UNITS;

use nalgebra::{DVector, Vector2};

use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method, MethodDetails, MlDetails, check_inputs};
use crate::geometry::Point;
use crate::information::{MIN_RECIPROCAL_CONDITION, covariance_from_information};
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use evaluate::Evaluator;
use start::{Start, fill_missing_starts, needs_two_stages};
use unit_position::{UnitPositions, UnitState};

/// The exact maximum-likelihood estimator (method `ml`). See the [module](self) docs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MlEstimator {
    config: MlConfig,
}

impl MlEstimator {
    /// The global search on large data: made on [`WEAK_SEARCH_MAX_UNITS`] units spread over
    /// the data (a low-discrepancy choice, free of aliasing with periodic tracks), whose
    /// answer starts the iteration on all of them; the lower cost of that and `first` (the
    /// iteration from the usual start) is kept, and when the sample's answer is in the basin
    /// of `first` already, `first` is. The cost stays a few plain estimates instead of one
    /// per candidate.
    fn search_on_sample(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        first: Result<Estimate>,
    ) -> Result<Estimate> {
        let n = measurements.n_units();
        let mut pick: Vec<u32> = (0..WEAK_SEARCH_MAX_UNITS)
            .map(|j| {
                let f = (j as f64 * 0.618_033_988_749_894_9).fract();
                ((f * n as f64) as usize).min(n - 1) as u32
            })
            .collect();
        pick.sort_unstable();
        pick.dedup();
        let sample = measurements.subset(&pick);
        let in_basin_of_first = |s: &Estimate| {
            // Within three of the sample's standard deviations of a converged `first`.
            first.as_ref().is_ok_and(|f| {
                f.converged()
                    && (0..s.bias_rad.len()).all(|i| {
                        crate::angle::wrap_pi(s.bias_rad[i] - f.bias_rad[i]).abs()
                            < 3.0 * s.std_rad()[i]
                    })
            })
        };
        let from_sample = match self.estimate(sensors, &sample) {
            Ok(s) if !in_basin_of_first(&s) => {
                let start: Vec<f64> = s.bias_rad.iter().copied().collect();
                self.iterate(sensors, measurements, Some(&start)).ok()
            }
            _ => None,
        };
        let mut found: Vec<Estimate> = Vec::new();
        let first_ok = first.is_ok();
        let first_err = first.as_ref().err().map(ToString::to_string);
        found.extend(first);
        found.extend(from_sample);
        let Some(best) = lowest(&found, first_ok) else {
            return Err(Error::NotObservable {
                reason: first_err.unwrap_or_else(|| "no start converged".into()),
                condition_number: None,
            });
        };
        let mut best = found.swap_remove(best);
        if let MethodDetails::Ml(d) = &mut best.details {
            d.global_search = true;
        }
        Ok(best)
    }

    /// [`Self::iterate`], and when it converged only slowly (more than
    /// [`RESTART_AFTER_ITERATIONS`] iterations), which can drag units into worse minima of
    /// their own, on data of up to [`WEAK_SEARCH_MAX_UNITS`] units (beyond, a unit's pull on
    /// the biases is small and a second solve costly), once more from the biases reached with every unit's position
    /// triangulated afresh; the lower cost is kept (the iterations of both are counted).
    fn iterate_restarted(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
    ) -> Result<Estimate> {
        let first = self.iterate(sensors, measurements, initial)?;
        if !first.converged()
            || first.iterations <= RESTART_AFTER_ITERATIONS
            || first.units_used > WEAK_SEARCH_MAX_UNITS
        {
            return Ok(first);
        }
        let beta: Vec<f64> = first.bias_rad.iter().copied().collect();
        match self.iterate(sensors, measurements, Some(&beta)) {
            Ok(again)
                if again.converged()
                    && again.cost.unwrap_or(f64::INFINITY)
                        < first.cost.unwrap_or(f64::INFINITY) - 1e-6 =>
            {
                let iterations = first.iterations + again.iterations;
                Ok(Estimate {
                    iterations,
                    ..again
                })
            }
            _ => Ok(first),
        }
    }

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
    fn first_stage(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        blocks: &UnitPositions<'_>,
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
            .iterate(sensors, &measurements.subset(&chosen_units), initial)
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
    /// bias-free start), and, when that does not converge or its fit is implausible (χ²
    /// p-value below [`GLOBAL_SEARCH_P_VALUE`]), the iteration from each candidate of the
    /// global search (`global.rs`): the estimate of lowest cost among those that converged
    /// (else of lowest cost) is returned, its biases wrapped to (−π, π].
    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        check_inputs(sensors, measurements)?;
        if self.config.robust {
            let plain = |m: &Measurements, start: Option<&[f64]>| {
                let cfg = MlConfig {
                    robust: false,
                    initial_bias_rad: start
                        .map(<[f64]>::to_vec)
                        .or_else(|| self.config.initial_bias_rad.clone()),
                    ..self.config.clone()
                };
                crate::config::Config::check(&cfg)?.estimate(sensors, m)
            };
            return crate::robust::estimate_robust(sensors, measurements, plain);
        }
        let initial = self.config.initial_bias_rad.as_deref();
        let first = self.iterate_restarted(sensors, measurements, initial);
        let needs_search = match &first {
            Ok(e) => {
                !e.converged()
                    || !plausible(e)
                    || (weakly_determined(e) && e.units_used <= WEAK_SEARCH_MAX_UNITS)
            }
            Err(e) => !matches!(e, Error::InvalidParameter { .. } | Error::Input { .. }),
        };
        if !needs_search {
            return first.map(finish);
        }
        if measurements.n_units() > WEAK_SEARCH_MAX_UNITS {
            return Ok(finish(self.search_on_sample(
                sensors,
                measurements,
                first,
            )?));
        }
        // The global search: candidates from the grid over two sensors' biases and, at a
        // weakly determined estimate, starts along its least determined direction.
        let blocks = UnitPositions::new(sensors, measurements, false);
        let offsets = measurements.offsets();
        let units: Vec<u32> = (0..measurements.n_units())
            .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
            .map(|u| u as u32)
            .collect();
        let fallback = match &first {
            Ok(e) => e.bias_rad.as_slice().to_vec(),
            Err(_) => vec![0.0; sensors.len()],
        };
        let mut starts = blocks.bias_candidates(&units, &fallback);
        if let Ok(e) = &first {
            starts.extend(along_weakest_direction(e));
        }
        let mut found: Vec<Estimate> = first.iter().cloned().collect();
        for start in starts {
            if let Ok(e) = self.iterate(sensors, measurements, Some(&start)) {
                found.push(e);
            }
        }
        let mut best = lowest(&found, first.is_ok());
        // A better solution that is itself weakly determined: its own least determined
        // direction is searched as well (once).
        if let Some(b) = best
            && b != 0
            && weakly_determined(&found[b])
        {
            let more = along_weakest_direction(&found[b]);
            for start in more {
                if let Ok(e) = self.iterate(sensors, measurements, Some(&start)) {
                    found.push(e);
                }
            }
            best = lowest(&found, first.is_ok());
        }
        let Some(best) = best else {
            return first.map(finish);
        };
        // The winner, when it came slowly from a candidate, is restarted as the first was.
        if best != 0 || first.is_err() {
            let start: Vec<f64> = found[best].bias_rad.iter().copied().collect();
            if found[best].converged()
                && found[best].iterations > RESTART_AFTER_ITERATIONS
                && found[best].units_used <= WEAK_SEARCH_MAX_UNITS
                && let Ok(again) = self.iterate(sensors, measurements, Some(&start))
                && again.converged()
                && again.cost.unwrap_or(f64::INFINITY)
                    < found[best].cost.unwrap_or(f64::INFINITY) - 1e-6
            {
                found[best] = Estimate {
                    iterations: found[best].iterations + again.iterations,
                    ..again
                };
            }
        }
        let mut best = found.swap_remove(best);
        if let Some(rival) = found
            .iter()
            .filter(|e| e.converged() && distinct(e, &best))
            .map(|e| e.cost.unwrap_or(f64::INFINITY))
            .fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.min(c))))
            && best.converged()
            && rival - best.cost.unwrap_or(0.0) < AMBIGUITY_CHI2
        {
            best.warnings.push(format!(
                "several solutions explain the data nearly equally well (another set of biases \
                 fits with a cost only {:.1} higher, χ² units): the geometry barely \
                 determines the biases",
                rival - best.cost.unwrap_or(0.0)
            ));
        }
        if let MethodDetails::Ml(d) = &mut best.details {
            d.global_search = true;
        }
        Ok(finish(best))
    }
}

/// The index of the estimate of lowest cost among those that converged (else among all);
/// with `first_ok`, the first (the iteration from the usual start) unless another is lower
/// by more than rounding.
fn lowest(found: &[Estimate], first_ok: bool) -> Option<usize> {
    let cost = |e: &Estimate| e.cost.unwrap_or(f64::INFINITY);
    let best = (0..found.len()).min_by(|&i, &j| {
        let (a, b) = (&found[i], &found[j]);
        b.converged().cmp(&a.converged()).then(
            cost(a)
                .partial_cmp(&cost(b))
                .unwrap_or(std::cmp::Ordering::Equal),
        )
    })?;
    if best != 0
        && first_ok
        && found[0].converged() == found[best].converged()
        && cost(&found[0]) <= cost(&found[best]) * (1.0 + 1e-9) + 1e-6
    {
        return Some(0);
    }
    Some(best)
}

/// The estimate as returned: biases wrapped to (−π, π].
fn finish(mut e: Estimate) -> Estimate {
    e.bias_rad.apply(|b| *b = crate::angle::wrap_pi(*b));
    e
}

/// Whether two estimates are different solutions: some bias differs by more than
/// [`DISTINCT_MIN_DEG`] and a tenth of the larger of their standard deviations.
fn distinct(a: &Estimate, b: &Estimate) -> bool {
    let (sa, sb) = (a.std_rad(), b.std_rad());
    (0..a.bias_rad.len()).any(|i| {
        let apart = crate::angle::wrap_pi(a.bias_rad[i] - b.bias_rad[i]).abs();
        apart > DISTINCT_MIN_DEG.to_radians().max(0.1 * sa[i].max(sb[i]))
    })
}

/// How far apart two estimates must be to be distinct rivals (see `distinct`).
pub const DISTINCT_MIN_DEG: f64 = 0.05;

/// Whether the biases of `e` are weakly determined: the scaled condition number of their
/// information exceeds [`WEAK_CONDITION`]. Such geometries (nearly collinear sensors, short
/// tracks) can have several optima of similar cost, which the global search looks for.
fn weakly_determined(e: &Estimate) -> bool {
    match &e.details {
        MethodDetails::Ml(d) => d.condition_number.is_nan() || d.condition_number > WEAK_CONDITION,
        MethodDetails::Mlr(_) => false,
    }
}

/// Starts `β̂ ± t v` along the least determined direction `v` of `e` (the eigenvector of
/// its covariance with the largest eigenvalue, scaled to a largest component of 1), for
/// `t` in [`WEAK_DIRECTION_STEPS_DEG`].
fn along_weakest_direction(e: &Estimate) -> Vec<Vec<f64>> {
    let eig = e.covariance_rad2.clone().symmetric_eigen();
    let k = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(k);
    let scale = v.amax();
    if scale.is_nan() || scale <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for t in WEAK_DIRECTION_STEPS_DEG {
        for sign in [1.0, -1.0] {
            let d = sign * t.to_radians() / scale;
            out.push(
                e.bias_rad
                    .iter()
                    .zip(v.iter())
                    .map(|(b, vi)| b + d * vi)
                    .collect(),
            );
        }
    }
    out
}

/// Scaled condition number of the bias information above which the estimator also runs
/// the global search (the paper's scenario: 4.5; on random geometries of 3–6 sensors about
/// a third exceed it).
pub const WEAK_CONDITION: f64 = 15.0;

/// A converged iteration (of up to [`WEAK_SEARCH_MAX_UNITS`] units) that took more than this many iterations is started again from
/// its biases with fresh positions (see [`MlEstimator::estimate`][Estimator::estimate]).
pub const RESTART_AFTER_ITERATIONS: usize = 15;

/// Largest number of units for which weakly determined biases start the global search
/// (above it only a fit that did not converge or is implausible does): the search iterates
/// from up to nine more starts, which on large data sets costs more than it can find.
pub const WEAK_SEARCH_MAX_UNITS: usize = 20_000;

/// Distances along the least determined direction (degrees) of the global search's extra
/// starts at a weakly determined estimate.
pub const WEAK_DIRECTION_STEPS_DEG: [f64; 3] = [10.0, 20.0, 40.0];

/// Another solution whose cost is within this many χ² units of the best makes the estimate
/// ambiguous (a warning): the data prefer the best by a likelihood ratio below e^{4.5}.
pub const AMBIGUITY_CHI2: f64 = 9.0;

/// Whether the cost of `e` is plausible for its degrees of freedom
/// (`measurements used − 2 · units used − n`): its χ² p-value is at least
/// [`GLOBAL_SEARCH_P_VALUE`] (or there is no degree of freedom to judge by).
fn plausible(e: &Estimate) -> bool {
    let dof = e.measurements_used as f64 - 2.0 * e.units_used as f64 - e.bias_rad.len() as f64;
    match e.cost {
        Some(cost) if dof > 0.0 => crate::stats::chi_square_sf(cost, dof) >= GLOBAL_SEARCH_P_VALUE,
        _ => true,
    }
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
pub const UNRESOLVED_SPREADS: f64 = 1000.0;

/// Most rounds of moving units next to a sensor to a better minimum and iterating again
/// (see `UnitPositions::polish`).
const POLISH_ROUNDS: usize = 3;

/// χ² p-value of a fit below which the estimator searches for a better optimum
/// (see [`MlEstimator::estimate`](Estimator::estimate)): a fit that unlikely is a false
/// minimum, or the noise in the sensor file is wrong (then the search finds nothing better
/// and costs a few milliseconds).
pub const GLOBAL_SEARCH_P_VALUE: f64 = 1e-3;

impl MlEstimator {
    /// The iteration from `initial` (radians; `None`: the bias-free start), with the first
    /// stage of the module docs when unreliable starts weigh.
    fn iterate(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        initial: Option<&[f64]>,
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
        let blocks = UnitPositions::new(sensors, measurements, parallel);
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
        // Units whose start is too sensitive to the (unknown) biases would lead the first
        // steps astray: when they weigh, a first stage on the reliable units alone gives
        // the biases every unit then starts from (see the module docs).
        let stage1 = if needs_two_stages(&starts) {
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
        let settings = solver::Settings {
            max_iterations: cfg.max_iterations,
            step_tolerance_rad: cfg.step_tolerance_rad,
            cost_tolerance: cfg.cost_tolerance,
            initial_damping: cfg.initial_damping,
            fast: !cfg.damp_positions,
        };
        let solver = solver::Solver::new(&mut ev, cur, beta0, rows, settings, history, iterations)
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
            warnings.push(format!(
                "{unresolved} unit(s) have no resolved position (their bearing lines are nearly \
                 parallel: the estimate puts them more than {UNRESOLVED_SPREADS:.0} times the \
                 extent of the sensor field away); the fit may have other optima"
            ));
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
                downweighted: Vec::new(),
            }),
        })
    }
}

#[cfg(test)]
mod tests;

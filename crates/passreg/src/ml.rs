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
//!   false minimum (a bias of tens of degrees with the units parked on a sensor). When some
//!   starts are unreliable, the estimator first solves the reliable units alone (to a
//!   bias step of [`STAGE1_STEP_TOLERANCE_RAD`]), then starts the other units from their
//!   bearings corrected by that bias estimate, keeps the first-stage positions of the
//!   reliable ones, and iterates on all to the configured tolerances (iterations and
//!   history of both stages are reported together). If the first stage
//!   fails or does not converge, the estimator starts from β = 0 as usual.
//! * **Two modes.** The estimator starts in a *fast mode* that damps only the bias block
//!   (`D = diag` of the reduced matrix, positions undamped): then the reduced system of the
//!   next step can be formed by the same pass that evaluates a trial point, and one pass
//!   over the data per iteration suffices. After the first rejected step it switches for
//!   good to Marquardt damping of every block (`D = diag(A)`, positions included), which
//!   needs a second pass per iteration but controls units whose linearised position step
//!   overshoots. ([`MlConfig::damp_positions`] starts in the second mode.)
//! * **Newton blocks near the optimum.** The residuals are linear in β, so the exact
//!   Hessian of `J` differs from its Gauss–Newton approximation only in each unit's 2×2
//!   position block: `U − Q` with `Q = Σ w_i r_i ∇²θ_i`. Gauss–Newton converges linearly
//!   (at a rate of a few percent with residuals of a degree); once a bias step is below
//!   [`NEWTON_MAX_STEP_RAD`], the fast mode steps with the Newton blocks (where safely
//!   positive definite) and converges quadratically (paper scenario: 9 iterations down to
//!   6). The covariance is always formed from the Gauss–Newton (Fisher) information.
//! * **Damping.** Nielsen's rule: a step is accepted when it lowers the cost (or, near
//!   the optimum, when both the predicted and the actual change are below the rounding of
//!   the summed cost, about 1e-13 of it); then `λ ← λ · max(1/3, 1 − (2ρ − 1)³)` with the
//!   gain ratio `ρ` = actual / predicted reduction; a rejected step multiplies `λ` by `ν`
//!   (2, doubling on each rejection).
//! * **Stopping.** Converged when the step computed from the current point with
//!   `λ ≤ 10⁻²` (essentially undamped) has `max_i |Δβ_i| ≤ step_tolerance_rad`: that step
//!   estimates the current point's error, the point is the estimate and the step is not
//!   taken (in the fast mode this costs no pass over the data). Also converged after an
//!   accepted step taken with `λ ≤ 10⁻²` whose `max_i |Δβ_i| ≤ step_tolerance_rad` or
//!   whose relative cost decrease `(J_old − J_new)/J_old ≤ cost_tolerance` (off by
//!   default), and after a rejected step whose bias step is already below
//!   `step_tolerance_rad`.
//! * **Covariance.** The inverse of the undamped Schur-reduced information
//!   `Σ_k (W_k − W_k A_k (A_kᵀ W_k A_k)⁻¹ A_kᵀ W_k)` at the estimate; when it is singular or
//!   ill-conditioned the estimator returns [`Error::NotObservable`] (also checked at the
//!   start, before iterating).
//! * **Speed and determinism.** Per-unit state lives in flat arrays allocated once per
//!   estimate; residuals and the position blocks are evaluated once per trial step and
//!   reused. Units are processed in fixed chunks of [`CHUNK_UNITS`]; above
//!   [`MlConfig::parallel_threshold_units`] the chunks run on rayon's pool. Chunk results
//!   are summed in chunk order, so the numbers do not depend on the number of threads.

mod schur;

pub(crate) use schur::{
    SensorTable, inverse_psd, position_information, reduce_unit, symmetrize_upper,
};

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Vector2};
use rayon::prelude::*;

use crate::crlb::covariance_from_information;
use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method};
use crate::geometry::{Point, SINGULAR_SIN, cross};
use crate::measurements::{Measurements, check_observability_preconditions};
use crate::sensor::{Sensor, validate_sensors};

/// Units per chunk of work. Chunk boundaries depend only on this constant, never on the
/// number of threads, which keeps parallel sums bit-identical to sequential ones.
pub const CHUNK_UNITS: usize = 1024;

/// Largest relative sensitivity `κ = √(r_a² + r_b²) / (|sin γ| · min(r_a, r_b))` of a
/// unit's start (the intersection of its widest pair of bearing lines, ranges `r_a`, `r_b`,
/// crossing angle `γ`) for it to count as reliable: a bias error `δ` moves that start by
/// about `κ δ` times its range to the nearer sensor, so at 20 biases of 3° can move it by
/// its range. The paper's scenario (blind spot included) has `κ ≤ 9.6`; the units that
/// derailed the single-stage iteration near a sensor had `κ` of 80–815.
const START_MAX_SENSITIVITY: f64 = 20.0;

/// Bias step tolerance of the first stage (see the module docs): its estimate only
/// needs to be close enough for the second stage to converge in a few steps.
const STAGE1_STEP_TOLERANCE_RAD: f64 = 1e-6;

/// Largest damping `λ` at which an accepted step may end the iteration.
const CONVERGENCE_MAX_DAMPING: f64 = 1e-2;

/// Relative rounding of the summed cost: changes below this fraction are noise.
const COST_ROUNDING: f64 = 1e-13;

/// Damping beyond which the iteration gives up (the cost cannot be lowered).
const MAX_DAMPING: f64 = 1e16;

/// Configuration of the exact ML estimator. Build a validated [`MlEstimator`] with
/// [`MlConfig::build`].
#[derive(Clone, Debug, PartialEq)]
pub struct MlConfig {
    /// Largest number of Levenberg–Marquardt trial steps (default 100).
    pub max_iterations: usize,
    /// Converged when an accepted step lowers the cost by at most this fraction (default 0:
    /// off). Near the optimum the cost changes by `Δβᵀ J_β Δβ`, which falls below the
    /// rounding of the summed cost (about 1e-13 of it) while the bias step is still about
    /// 1e-8 rad; the step test converges further.
    pub cost_tolerance: f64,
    /// Converged when the (nearly undamped) step from the current point, or an accepted
    /// step, changes no bias by more than this, radians (default 1e-11, 5.7e-10°). Near the
    /// optimum the iteration converges quadratically, so the step from a point is an
    /// estimate of that point's error; the final step is then not taken.
    pub step_tolerance_rad: f64,
    /// Number of units from which the work is spread over rayon's thread pool
    /// (default 16384). The result does not depend on it.
    pub parallel_threshold_units: usize,
    /// Initial Marquardt damping `λ₀`, relative to the diagonal (default 1e-3).
    pub initial_damping: f64,
    /// The reduced information counts as singular when its reciprocal condition number
    /// (after scaling to unit diagonal) is at or below this (default 1e-12).
    pub min_reciprocal_condition: f64,
    /// Damp the position blocks (Marquardt on every block) from the first step, instead of
    /// starting in the fast mode that damps only the biases (default false). Both reach the
    /// same optimum; the estimator switches to this mode by itself after a rejected step.
    pub damp_positions: bool,
}

impl Default for MlConfig {
    fn default() -> Self {
        MlConfig {
            max_iterations: 100,
            cost_tolerance: 0.0,
            step_tolerance_rad: 1e-11,
            parallel_threshold_units: 16384,
            initial_damping: 1e-3,
            min_reciprocal_condition: crate::crlb::MIN_RECIPROCAL_CONDITION,
            damp_positions: false,
        }
    }
}

impl MlConfig {
    /// Checks every value: `max_iterations ≥ 1`, tolerances finite and ≥ 0,
    /// `initial_damping` finite and > 0, `min_reciprocal_condition` in [0, 1).
    pub fn check(&self) -> Result<()> {
        let bad = |name: &str, message: &str| {
            Err(Error::InvalidParameter {
                name: name.into(),
                message: message.into(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if !(self.cost_tolerance.is_finite() && self.cost_tolerance >= 0.0) {
            return bad("cost_tolerance", "must be a finite number ≥ 0");
        }
        if !(self.step_tolerance_rad.is_finite() && self.step_tolerance_rad >= 0.0) {
            return bad("step_tolerance_rad", "must be a finite number ≥ 0");
        }
        if !(self.initial_damping.is_finite() && self.initial_damping > 0.0) {
            return bad("initial_damping", "must be a finite number > 0");
        }
        if !(self.min_reciprocal_condition >= 0.0 && self.min_reciprocal_condition < 1.0) {
            return bad("min_reciprocal_condition", "must be in [0, 1)");
        }
        Ok(())
    }

    /// Validates the configuration and returns the estimator.
    pub fn build(self) -> Result<MlEstimator> {
        self.check()?;
        Ok(MlEstimator { config: self })
    }

    /// Sets [`MlConfig::max_iterations`].
    pub fn max_iterations(mut self, v: usize) -> Self {
        self.max_iterations = v;
        self
    }
    /// Sets [`MlConfig::cost_tolerance`].
    pub fn cost_tolerance(mut self, v: f64) -> Self {
        self.cost_tolerance = v;
        self
    }
    /// Sets [`MlConfig::step_tolerance_rad`].
    pub fn step_tolerance_rad(mut self, v: f64) -> Self {
        self.step_tolerance_rad = v;
        self
    }
    /// Sets [`MlConfig::parallel_threshold_units`].
    pub fn parallel_threshold_units(mut self, v: usize) -> Self {
        self.parallel_threshold_units = v;
        self
    }
}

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

    /// Its configuration.
    pub fn config(&self) -> &MlConfig {
        &self.config
    }
}

/// The state of one retained unit.
#[derive(Clone, Copy, Debug, Default)]
struct UnitState {
    /// Index of the unit in the input [`Measurements`].
    unit: u32,
    /// Position estimate.
    x: Vector2<f64>,
    /// The undamped position block at `x` that the next step uses: the Gauss–Newton
    /// `U = Σ w H_iᵀ H_i`, or the Newton block `U − Q` ([`UnitSums::newton`]).
    u: schur::Sym2,
    /// `g_x = Σ w H_iᵀ r_i` at `x` and the current β.
    g: Vector2<f64>,
}

/// What one chunk of units adds to the global sums.
struct Partial {
    cost: f64,
    pred: f64,
    s: Vec<f64>,
    rhs: Vec<f64>,
    gb: Vec<f64>,
    scratch: Vec<(Vector2<f64>, Vector2<f64>)>,
    wr: Vec<f64>,
}

impl Partial {
    fn new(n: usize) -> Self {
        Partial {
            cost: 0.0,
            pred: 0.0,
            s: vec![0.0; n * n],
            rhs: vec![0.0; n],
            gb: vec![0.0; n],
            scratch: vec![(Vector2::zeros(), Vector2::zeros()); n],
            wr: vec![0.0; n],
        }
    }
    fn clear(&mut self) {
        self.cost = 0.0;
        self.pred = 0.0;
        self.s.fill(0.0);
        self.rhs.fill(0.0);
        self.gb.fill(0.0);
    }
}

/// The sums of one unit: cost `Σ w_i r_i²`, position information `U = Σ w_i H_iᵀ H_i`
/// (upper triangle `[u11, u12, u22]`), gradient `g_x = Σ w_i r_i H_iᵀ` and the curvature
/// term `Q = Σ w_i r_i ∇²θ_i` (see [`UnitSums::newton`]) as `[q11, q12]` (`q22 = −q11`).
#[derive(Default)]
struct UnitSums {
    cost: f64,
    u: [f64; 3],
    g: Vector2<f64>,
    q: [f64; 2],
}

impl UnitSums {
    /// Adds the measurement of the sensor of `row` (its azimuth's sine and cosine `sz`, `cz`)
    /// at position `x`; returns `w·r` and `w·Hᵀ`, with `H = (Δy, −Δx)/r²`.
    #[inline(always)]
    fn add(&mut self, row: &Row, sz: f64, cz: f64, x: &Point) -> (f64, Vector2<f64>) {
        let dx = x.x - row.x;
        let dy = x.y - row.y;
        let r = residual(sz, cz, (row.cb, row.sb), dx, dy);
        let inv_r2 = 1.0 / (dx * dx + dy * dy);
        let (hx, hy) = (dy * inv_r2, -dx * inv_r2);
        let w = row.w;
        let wr = w * r;
        self.cost += wr * r;
        self.u[0] += w * hx * hx;
        self.u[1] += w * hx * hy;
        self.u[2] += w * hy * hy;
        self.g.x += wr * hx;
        self.g.y += wr * hy;
        // ∇²θ = [[2 hx hy, hy² − hx²], [hy² − hx², −2 hx hy]] (θ = atan2(Δx, Δy)).
        self.q[0] += wr * (2.0 * hx * hy);
        self.q[1] += wr * (hy * hy - hx * hx);
        (wr, Vector2::new(w * hx, w * hy))
    }

    /// The position block of the exact Hessian (halved) of the unit's cost,
    /// `Σ w_i (H_iᵀ H_i − r_i ∇²θ_i) = U − Q`, when it is safely positive definite
    /// (determinant above `10⁻³` of `det U`), else the Gauss–Newton `U`. The residuals are
    /// linear in β, so this is the only block in which Newton's method differs from
    /// Gauss–Newton: with it the iteration converges quadratically instead of at the
    /// linear rate `‖Q‖/‖U‖` (a few percent with residuals of a degree).
    #[inline(always)]
    fn newton(&self) -> schur::Sym2 {
        let [a, b, c] = self.u;
        let [qa, qb] = self.q;
        let (an, bn, cn) = (a - qa, b - qb, c + qa);
        let det = an * cn - bn * bn;
        if an > 0.0 && det > NEWTON_MIN_DETERMINANT * (a * c - b * b) {
            [an, bn, cn]
        } else {
            self.u
        }
    }

    /// The block the next step uses: [`UnitSums::newton`] or the Gauss–Newton `U`.
    #[inline(always)]
    fn block(&self, newton: bool) -> schur::Sym2 {
        if newton { self.newton() } else { self.u }
    }
}

/// Smallest `det(U − Q) / det(U)` for which a unit's step uses the Newton block (see
/// [`UnitSums::newton`]): a unit seen along nearly parallel lines (the blind spot) has a
/// weak direction that `Q` could shrink to nothing, and its Newton step would overshoot.
const NEWTON_MIN_DETERMINANT: f64 = 0.25;

/// Largest bias step (radians, 0.17°) after which the next evaluation stores Newton blocks.
/// Far from the optimum the Newton Hessian of the joint problem can be indefinite (the
/// reduced information is a small difference of large terms, and `Q` carries the whole
/// bias error); on the paper's scenario, Newton blocks after the first Gauss–Newton step
/// (bias errors of about 1°) were rejected, while from steps below 0.2–0.5° they converged
/// quadratically (9 iterations down to 6). Newton blocks are used in the fast mode only: a
/// rejected step returns to Gauss–Newton for the rest of the estimate.
const NEWTON_MAX_STEP_RAD: f64 = 3e-3;

/// One sensor in the hot loop: position, weight `1/σ²` and `(cos β, sin β)` of the bias
/// at which the residuals are evaluated.
#[derive(Clone, Copy, Debug)]
struct Row {
    x: f64,
    y: f64,
    w: f64,
    cb: f64,
    sb: f64,
}

impl Row {
    /// The rows at β = 0.
    fn table(t: &SensorTable) -> Vec<Row> {
        (0..t.len())
            .map(|i| Row {
                x: t.x[i],
                y: t.y[i],
                w: t.w[i],
                cb: 1.0,
                sb: 0.0,
            })
            .collect()
    }
}

/// A unit's start position and its relative sensitivity `κ` (see
/// [`START_MAX_SENSITIVITY`]).
type Start = (Point, f64);

/// Borrowed data of one estimate.
struct Problem<'a> {
    table: SensorTable,
    offsets: &'a [usize],
    sensors: &'a [u32],
    /// `(sin z, cos z)` of every measurement, computed once per estimate.
    trig: Vec<(f64, f64)>,
    parallel: bool,
    /// Whether evaluations store the Newton block (see [`UnitSums::newton`]) rather than
    /// the Gauss–Newton one in [`UnitState::u`].
    newton: bool,
}

/// Sums of one pass over all units, in chunk order.
struct Totals {
    cost: f64,
    pred: f64,
}

impl<'a> Problem<'a> {
    fn new(sensors: &[Sensor], m: &'a Measurements, parallel: bool) -> Self {
        let azimuths = m.azimuths_rad();
        let mut trig = vec![(0.0, 0.0); azimuths.len()];
        let fill = |(t, z): (&mut [(f64, f64)], &[f64])| {
            for (t, z) in t.iter_mut().zip(z) {
                *t = z.sin_cos();
            }
        };
        let chunk = 1 << 14;
        if parallel {
            trig.par_chunks_mut(chunk)
                .zip(azimuths.par_chunks(chunk))
                .for_each(fill);
        } else {
            trig.chunks_mut(chunk)
                .zip(azimuths.chunks(chunk))
                .for_each(fill);
        }
        Problem {
            table: SensorTable::new(sensors),
            offsets: m.offsets(),
            sensors: m.sensor_indices(),
            trig,
            parallel,
            newton: false,
        }
    }

    fn unit_range(&self, unit: u32) -> std::ops::Range<usize> {
        let u = unit as usize;
        self.offsets[u]..self.offsets[u + 1]
    }

    /// Residuals of the unit at `st.x` and the biases whose `(cos β_i, sin β_i)` are `rot`
    /// (see [`residual`]): stores `U` and `g_x` in `st`, writes
    /// `w_i r_i` of its measurements (in unit order) to `wr` and returns the unit's cost
    /// `Σ w_i r_i²`.
    #[inline]
    fn evaluate_unit(
        &self,
        st: &mut UnitState,
        rows: &[Row],
        wr_out: &mut [f64],
        pw_out: &mut [(Vector2<f64>, Vector2<f64>)],
    ) -> f64 {
        let mut acc = UnitSums::default();
        let x = st.x;
        let range = self.unit_range(st.unit);
        let sens = &self.sensors[range.clone()];
        let trig = &self.trig[range];
        for (((&si, &(sz, cz)), slot), pw) in sens
            .iter()
            .zip(trig)
            .zip(wr_out.iter_mut())
            .zip(pw_out.iter_mut())
        {
            let (wr, wh) = acc.add(&rows[si as usize], sz, cz, &x);
            *slot = wr;
            pw.0 = wh;
        }
        st.u = acc.block(self.newton);
        st.g = acc.g;
        acc.cost
    }

    /// Evaluates the unit at `st.x` and the biases of `rot`, adds its `w_i r_i` to the
    /// partial's `gb` and its cost to the partial's `cost`; with `reduce`, also adds its
    /// undamped Schur contribution at the new point to the partial's `s` and `rhs` (so that
    /// an accepted trial needs no separate pass to form the next reduced system).
    #[inline]
    fn settle_unit(&self, st: &mut UnitState, rows: &[Row], p: &mut Partial, reduce: bool) {
        let range = self.unit_range(st.unit);
        match range.len() {
            3 => return self.settle_fixed::<3>(st, rows, p, reduce),
            4 => return self.settle_fixed::<4>(st, rows, p, reduce),
            5 => return self.settle_fixed::<5>(st, rows, p, reduce),
            _ => {}
        }
        self.settle_dynamic(st, rows, p, reduce)
    }

    /// [`Self::settle_unit`] for any number of measurements, through the partial's scratch
    /// buffers.
    #[inline]
    fn settle_dynamic(&self, st: &mut UnitState, rows: &[Row], p: &mut Partial, reduce: bool) {
        p.cost += self.evaluate_unit(st, rows, &mut p.wr, &mut p.scratch);
        let sens = &self.sensors[self.unit_range(st.unit)];
        for (k, &si) in sens.iter().enumerate() {
            p.gb[si as usize] += p.wr[k];
        }
        if reduce {
            let u_inv = inverse_psd(st.u);
            schur::reduce_unit_with(
                sens,
                &u_inv,
                &st.g,
                &mut p.s,
                &mut p.rhs,
                &mut p.scratch,
                self.table.len(),
            );
        }
    }

    /// [`Self::settle_unit`] for a unit of exactly `M` measurements, with its per-measurement
    /// values in stack arrays: the same operations in the same order (bit-identical
    /// results), without the dynamic scratch buffers and most bounds checks.
    #[inline(always)]
    fn settle_fixed<const M: usize>(
        &self,
        st: &mut UnitState,
        rows: &[Row],
        p: &mut Partial,
        reduce: bool,
    ) {
        let range = self.unit_range(st.unit);
        let (Ok(sens), Ok(trig)) = (
            <&[u32; M]>::try_from(&self.sensors[range.clone()]),
            <&[(f64, f64); M]>::try_from(&self.trig[range]),
        ) else {
            unreachable!("settle_fixed called with a unit of another size")
        };
        let mut acc = UnitSums::default();
        let mut wrs = [0.0; M];
        let mut pw = [Vector2::<f64>::zeros(); M];
        let x = st.x;
        for k in 0..M {
            let (sz, cz) = trig[k];
            let (wr, wh) = acc.add(&rows[sens[k] as usize], sz, cz, &x);
            wrs[k] = wr;
            pw[k] = wh;
        }
        st.u = acc.block(self.newton);
        st.g = acc.g;
        p.cost += acc.cost;
        for k in 0..M {
            p.gb[sens[k] as usize] += wrs[k];
        }
        if reduce {
            let u_inv = inverse_psd(st.u);
            let n = self.table.len();
            let mut t = [Vector2::<f64>::zeros(); M];
            for k in 0..M {
                t[k] = u_inv * pw[k];
            }
            for a in 0..M {
                let ia = sens[a] as usize;
                let row = &mut p.s[ia * n..ia * n + n];
                for b in a..M {
                    row[sens[b] as usize] -= t[a].dot(&pw[b]);
                }
                p.rhs[ia] -= t[a].dot(&st.g);
            }
        }
    }

    /// Runs `f` on every chunk of `cur` with its partial, sequentially or on rayon's pool.
    fn run<F>(&self, parts: &mut [Partial], cur: &[UnitState], f: F)
    where
        F: Fn(&[UnitState], &mut Partial) + Sync + Send,
    {
        let go = |(p, c): (&mut Partial, &[UnitState])| {
            p.clear();
            f(c, p)
        };
        if self.parallel {
            parts
                .par_iter_mut()
                .zip(cur.par_chunks(CHUNK_UNITS))
                .for_each(go);
        } else {
            parts.iter_mut().zip(cur.chunks(CHUNK_UNITS)).for_each(go);
        }
    }

    /// Like [`Self::run`], with a chunk of `out` to write.
    fn run_mut<F>(&self, parts: &mut [Partial], cur: &[UnitState], out: &mut [UnitState], f: F)
    where
        F: Fn(&[UnitState], &mut [UnitState], &mut Partial) + Sync + Send,
    {
        let go = |((p, c), o): ((&mut Partial, &[UnitState]), &mut [UnitState])| {
            p.clear();
            f(c, o, p)
        };
        if self.parallel {
            parts
                .par_iter_mut()
                .zip(cur.par_chunks(CHUNK_UNITS))
                .zip(out.par_chunks_mut(CHUNK_UNITS))
                .for_each(go);
        } else {
            parts
                .iter_mut()
                .zip(cur.chunks(CHUNK_UNITS))
                .zip(out.chunks_mut(CHUNK_UNITS))
                .for_each(go);
        }
    }

    /// Evaluates every unit in place at its `x` and `beta`.
    fn evaluate_all(
        &self,
        parts: &mut [Partial],
        states: &mut [UnitState],
        rows: &[Row],
        reduce: bool,
    ) {
        let go = |(p, c): (&mut Partial, &mut [UnitState])| {
            p.clear();
            for st in c.iter_mut() {
                self.settle_unit(st, rows, p, reduce);
            }
        };
        if self.parallel {
            parts
                .par_iter_mut()
                .zip(states.par_chunks_mut(CHUNK_UNITS))
                .for_each(go);
        } else {
            parts
                .iter_mut()
                .zip(states.chunks_mut(CHUNK_UNITS))
                .for_each(go);
        }
    }

    /// The Schur-reduced system at `cur` with damping `lambda` (without the diagonal `V`
    /// and `g_β` terms): upper triangle into each partial's `s`, right-hand side into `rhs`.
    fn reduce_all(&self, parts: &mut [Partial], cur: &[UnitState], lambda: f64) {
        self.run(parts, cur, |chunk, p| {
            for st in chunk {
                let [a, b, c] = st.u;
                let u_inv = inverse_psd([a * (1.0 + lambda), b, c * (1.0 + lambda)]);
                let r = self.unit_range(st.unit);
                reduce_unit(
                    &self.table,
                    &st.x,
                    &self.sensors[r],
                    &u_inv,
                    Some(&st.g),
                    &mut p.s,
                    &mut p.rhs,
                    &mut p.scratch,
                );
            }
        });
    }

    /// The Gauss–Newton reduced information at `cur` (undamped, without `V`; upper
    /// triangle into each partial's `s`), whatever block the iteration used.
    fn information_all(&self, parts: &mut [Partial], cur: &[UnitState]) {
        self.run(parts, cur, |chunk, p| {
            for st in chunk {
                let sens = &self.sensors[self.unit_range(st.unit)];
                let u_inv = inverse_psd(position_information(&self.table, &st.x, sens));
                reduce_unit(
                    &self.table,
                    &st.x,
                    sens,
                    &u_inv,
                    None,
                    &mut p.s,
                    &mut p.rhs,
                    &mut p.scratch,
                );
            }
        });
    }

    /// Back-substitutes `Δx(k)` for the bias step `dbeta`, evaluates every unit at
    /// `x + Δx` and `beta_trial` into `out`, and sums the predicted reduction of the
    /// position part `Δxᵀ g_x + λ Δxᵀ diag(U) Δx`.
    #[allow(clippy::too_many_arguments)]
    fn trial_all(
        &self,
        parts: &mut [Partial],
        cur: &[UnitState],
        out: &mut [UnitState],
        dbeta: &[f64],
        rows_trial: &[Row],
        lambda: f64,
        reduce: bool,
    ) {
        self.run_mut(parts, cur, out, |chunk, o, p| {
            for (st, nx) in chunk.iter().zip(o.iter_mut()) {
                let [a, b, c] = st.u;
                let (ad, cd) = (a * (1.0 + lambda), c * (1.0 + lambda));
                let u_inv = inverse_psd([ad, b, cd]);
                let mut rhs = st.g;
                for k in self.unit_range(st.unit) {
                    let i = self.sensors[k] as usize;
                    rhs -= self.table.weighted_jacobian(i, &st.x) * dbeta[i];
                }
                let dx = u_inv * rhs;
                p.pred += dx.dot(&st.g) + lambda * (a * dx.x * dx.x + c * dx.y * dx.y);
                nx.unit = st.unit;
                nx.x = st.x + dx;
                self.settle_unit(nx, rows_trial, p, reduce);
            }
        });
    }

    /// Start positions of the given units (`None` when no pair of bearing lines meets in
    /// front of both sensors).
    /// With `beta`, the bearings are corrected by it (`z − β_i`). Each start comes with
    /// its relative sensitivity `κ` (see [`START_MAX_SENSITIVITY`]).
    fn starts(&self, units: &[u32], out: &mut [Option<Start>], n: usize, beta: Option<&[f64]>) {
        let go = |(o, us): (&mut [Option<Start>], &[u32])| {
            let mut dirs = vec![Vector2::zeros(); n];
            for (slot, &unit) in o.iter_mut().zip(us) {
                *slot = self.best_intersection(unit, beta, &mut dirs);
            }
        };
        if self.parallel {
            out.par_chunks_mut(CHUNK_UNITS)
                .zip(units.par_chunks(CHUNK_UNITS))
                .for_each(go);
        } else {
            out.chunks_mut(CHUNK_UNITS)
                .zip(units.chunks(CHUNK_UNITS))
                .for_each(go);
        }
    }

    /// The intersection of the unit's pair of bearing lines (at β = 0) with the largest
    /// `|sin γ|` among the pairs that meet in front of both sensors (math.md §3, as in
    /// [`crate::geometry::triangulate`], with the unit vectors computed once per bearing).
    #[cfg(test)]
    fn start_of(&self, unit: u32, dirs: &mut [Vector2<f64>]) -> Option<Point> {
        self.best_intersection(unit, None, dirs).map(|(p, _)| p)
    }

    /// [`Self::start_of`] with the bearings corrected by `beta` (`z − β_i`).
    fn start_of_corrected(
        &self,
        unit: u32,
        beta: &[f64],
        dirs: &mut [Vector2<f64>],
    ) -> Option<Point> {
        self.best_intersection(unit, Some(beta), dirs)
            .map(|(p, _)| p)
    }

    fn best_intersection(
        &self,
        unit: u32,
        beta: Option<&[f64]>,
        dirs: &mut [Vector2<f64>],
    ) -> Option<(Point, f64)> {
        let r = self.unit_range(unit);
        let sens = &self.sensors[r.clone()];
        // u(z − β) from the stored sin z, cos z (angle subtraction), without new sines.
        for ((d, &(sz, cz)), &i) in dirs.iter_mut().zip(&self.trig[r]).zip(sens) {
            *d = match beta {
                None => Vector2::new(sz, cz),
                Some(b) => {
                    let (sb, cb) = b[i as usize].sin_cos();
                    Vector2::new(sz * cb - cz * sb, cz * cb + sz * sb)
                }
            };
        }
        let t = &self.table;
        let mut best: Option<(f64, Point, (f64, f64))> = None;
        for a in 0..sens.len() {
            let ia = sens[a] as usize;
            let sa = Point::new(t.x[ia], t.y[ia]);
            for b in a + 1..sens.len() {
                let ib = sens[b] as usize;
                let det = cross(&dirs[a], &dirs[b]);
                if det.abs() < SINGULAR_SIN || best.is_some_and(|(q, _, _)| q >= det.abs()) {
                    continue;
                }
                let d = Point::new(t.x[ib], t.y[ib]) - sa;
                let ra = cross(&d, &dirs[b]) / det;
                let rb = cross(&d, &dirs[a]) / det;
                if ra > 0.0 && rb > 0.0 && ra.is_finite() && rb.is_finite() {
                    best = Some((det.abs(), sa + dirs[a] * ra, (ra, rb)));
                }
            }
        }
        // κ of the chosen pair only (no `hypot`: the ranges are finite and moderate).
        best.map(|(q, p, (ra, rb))| (p, (ra * ra + rb * rb).sqrt() / (q * ra.min(rb))))
    }
}

/// Sums the partials in chunk order: `s`/`rhs` (when `with_system`) and `gb` into the
/// given buffers (overwritten), cost and predicted reduction returned.
fn reduce_parts(
    parts: &[Partial],
    s: &mut [f64],
    rhs: &mut [f64],
    gb: &mut [f64],
    with_system: bool,
) -> Totals {
    let mut t = Totals {
        cost: 0.0,
        pred: 0.0,
    };
    if with_system {
        s.fill(0.0);
        rhs.fill(0.0);
    }
    gb.fill(0.0);
    for p in parts {
        t.cost += p.cost;
        t.pred += p.pred;
        if with_system {
            for (a, b) in s.iter_mut().zip(&p.s) {
                *a += b;
            }
            for (a, b) in rhs.iter_mut().zip(&p.rhs) {
                *a += b;
            }
        }
        for (a, b) in gb.iter_mut().zip(&p.gb) {
            *a += b;
        }
    }
    t
}

impl Estimator for MlEstimator {
    fn method(&self) -> Method {
        Method::Ml
    }

    fn estimate(&self, sensors: &[Sensor], measurements: &Measurements) -> Result<Estimate> {
        let n = sensors.len();
        if measurements.n_sensors() != n {
            return Err(Error::InvalidParameter {
                name: "measurements".into(),
                message: format!(
                    "refer to {} sensors but {} were given",
                    measurements.n_sensors(),
                    n
                ),
            });
        }
        validate_sensors(sensors, "sensors")?;
        check_observability_preconditions(measurements)?;
        let cfg = &self.config;

        // Units with at least three measurements; see the module docs for those with two.
        let offsets = measurements.offsets();
        let candidates: Vec<u32> = (0..measurements.n_units())
            .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
            .map(|u| u as u32)
            .collect();
        let mut prob = Problem::new(
            sensors,
            measurements,
            candidates.len() >= cfg.parallel_threshold_units,
        );
        let mut starts = vec![None; candidates.len()];
        prob.starts(&candidates, &mut starts, n, None);
        // Units whose start is too sensitive to the (unknown) biases would lead the first
        // steps astray (see the module docs): first estimate the biases from the reliable
        // units alone, then start every unit from its bearings corrected by that estimate.
        let reliable =
            |s: &Option<(Point, f64)>| s.is_some_and(|(_, k)| k <= START_MAX_SENSITIVITY);
        let mut beta0 = vec![0.0; n];
        let mut stage1: Option<Estimate> = None;
        if starts.iter().any(|s| s.is_some() && !reliable(s)) {
            let chosen: Vec<usize> = (0..candidates.len())
                .filter(|&j| reliable(&starts[j]))
                .collect();
            let first = MlEstimator {
                config: MlConfig {
                    step_tolerance_rad: cfg.step_tolerance_rad.max(STAGE1_STEP_TOLERANCE_RAD),
                    ..cfg.clone()
                },
            };
            if let Some((sub, e1)) =
                sub_measurements(measurements, chosen.iter().map(|&j| candidates[j]))
                    .filter(|m| m.n_units() == chosen.len() && !chosen.is_empty())
                    .and_then(|m| first.estimate(sensors, &m).ok().map(|e| (m, e)))
                    .filter(|(_, e)| e.converged)
            {
                beta0.copy_from_slice(e1.bias_rad.as_slice());
                // Reliable units go on from their first-stage positions, the others start
                // from their bearings corrected by the first-stage biases.
                let mut kept = vec![None; candidates.len()];
                let keys = measurements.unit_keys();
                for (sj, &j) in chosen.iter().enumerate() {
                    let (a, b) = (keys[candidates[j] as usize], sub.unit_keys()[sj]);
                    if a.scan == b.scan && measurements.target_label(a) == sub.target_label(b) {
                        kept[j] = e1.positions[sj];
                    }
                }
                prob.starts(&candidates, &mut starts, n, Some(&beta0));
                for (s, k) in starts.iter_mut().zip(kept) {
                    if let Some(x) = k {
                        *s = Some((x, 0.0));
                    }
                }
                stage1 = Some(e1);
            }
        }
        let mut starts: Vec<Option<Point>> =
            starts.into_iter().map(|s| s.map(|(p, _)| p)).collect();
        fill_missing_starts(measurements, &candidates, &mut starts);

        let mut cur: Vec<UnitState> = candidates
            .iter()
            .zip(&starts)
            .filter_map(|(&unit, s)| {
                s.map(|x| UnitState {
                    unit,
                    x,
                    ..Default::default()
                })
            })
            .collect();
        drop(starts);
        drop(candidates);
        prob.parallel = cur.len() >= cfg.parallel_threshold_units;
        let mut trial = cur.clone();
        let n_chunks = cur.len().div_ceil(CHUNK_UNITS);
        let mut parts: Vec<Partial> = (0..n_chunks).map(|_| Partial::new(n)).collect();

        // V = diag(Σ_k w_i) over the retained units; constant.
        let mut v = vec![0.0; n];
        let mut measurements_used = 0usize;
        for st in &cur {
            for k in prob.unit_range(st.unit) {
                v[prob.sensors[k] as usize] += prob.table.w[prob.sensors[k] as usize];
                measurements_used += 1;
            }
        }

        // `s_cur`/`rhs_cur`: the undamped reduced system (upper triangle, without `V` and
        // `g_β`) at the current point, formed by the evaluation pass itself while the fast
        // mode lasts (see the module docs).
        let mut s_cur = vec![0.0; n * n];
        let mut rhs_cur = vec![0.0; n];
        let mut s_trial = vec![0.0; n * n];
        let mut rhs_trial = vec![0.0; n];
        let mut gb = vec![0.0; n];
        let mut gb_trial = vec![0.0; n];
        let mut gb_scratch = vec![0.0; n];
        let mut beta = beta0;
        let mut beta_trial = vec![0.0; n];
        let mut dbeta = DVector::<f64>::zeros(n);
        let mut system = DMatrix::<f64>::zeros(n, n);
        let mut diag = vec![0.0; n];

        let mut rows = Row::table(&prob.table);
        for (r, b) in rows.iter_mut().zip(&beta) {
            (r.sb, r.cb) = b.sin_cos();
        }
        let mut rows_trial = rows.clone();
        let mut fast = !cfg.damp_positions;
        // Newton blocks once the bias steps are small (see `NEWTON_MAX_STEP_RAD`), until a
        // step is rejected; `cur_newton`: whether `cur` holds Newton blocks.
        let mut use_newton = true;
        let mut cur_newton = false;
        prob.evaluate_all(&mut parts, &mut cur, &rows, true);
        let mut cost = reduce_parts(&parts, &mut s_cur, &mut rhs_cur, &mut gb, true).cost;
        if !cost.is_finite() {
            return Err(Error::NotObservable {
                reason: "the start positions give a non-finite cost".into(),
                condition_number: None,
            });
        }

        // The information `V − Σ Cᵀ U⁻¹ C` from an undamped reduced system.
        let information = |s_upper: &[f64]| {
            let mut m = DMatrix::from_fn(n, n, |i, j| s_upper[i.min(j) * n + i.max(j)]);
            for i in 0..n {
                m[(i, i)] += v[i];
            }
            m
        };
        // Observability at the start, before any work.
        covariance_from_information(&information(&s_cur), sensors, cfg.min_reciprocal_condition)?;

        // The first stage's iterations count as part of this estimate.
        let (mut history, mut iterations) = match stage1 {
            Some(e1) => (e1.history_rad, e1.iterations),
            None => (vec![DVector::from_column_slice(&beta)], 0),
        };
        let max_iterations = iterations + cfg.max_iterations;
        let mut lambda = cfg.initial_damping;
        let mut nu = 2.0;
        let mut converged = false;
        while iterations < max_iterations && !converged {
            iterations += 1;
            // The damped reduced system (A + λD) restricted to β.
            if fast {
                // Damping on the biases only: D = diag of the reduced matrix.
                for i in 0..n {
                    for j in 0..n {
                        system[(i, j)] = s_cur[i.min(j) * n + i.max(j)];
                    }
                    system[(i, i)] += v[i];
                    diag[i] = system[(i, i)];
                    system[(i, i)] *= 1.0 + lambda;
                    dbeta[i] = rhs_cur[i] + gb[i];
                }
            } else {
                // Marquardt damping of every block: D = diag(A).
                prob.reduce_all(&mut parts, &cur, lambda);
                reduce_parts(&parts, &mut s_trial, &mut rhs_trial, &mut gb_scratch, true);
                for i in 0..n {
                    for j in 0..n {
                        system[(i, j)] = s_trial[i.min(j) * n + i.max(j)];
                    }
                    diag[i] = v[i];
                    system[(i, i)] += v[i] * (1.0 + lambda);
                    dbeta[i] = rhs_trial[i] + gb[i];
                }
            }
            let solved = match Cholesky::<f64, Dyn>::new(std::mem::replace(
                &mut system,
                DMatrix::zeros(0, 0),
            )) {
                Some(ch) => {
                    ch.solve_mut(&mut dbeta);
                    system = ch.unpack();
                    true
                }
                None => {
                    system = DMatrix::zeros(n, n);
                    false
                }
            };
            if !solved || !dbeta.iter().all(|d| d.is_finite()) {
                fast = false;
                lambda *= nu;
                nu *= 2.0;
                history.push(DVector::from_column_slice(&beta));
                if lambda > MAX_DAMPING {
                    break;
                }
                continue;
            }
            // The step from the current point estimates its error: when it is within the
            // tolerance (and nearly undamped) the current point is the estimate, and the
            // step is not taken.
            if lambda <= CONVERGENCE_MAX_DAMPING && dbeta.amax() <= cfg.step_tolerance_rad {
                iterations -= 1;
                converged = true;
                break;
            }
            for i in 0..n {
                beta_trial[i] = beta[i] + dbeta[i];
                let (s, c) = beta_trial[i].sin_cos();
                rows_trial[i].sb = s;
                rows_trial[i].cb = c;
            }
            prob.newton = use_newton && fast && dbeta.amax() <= NEWTON_MAX_STEP_RAD;
            let lambda_x = if fast { 0.0 } else { lambda };
            prob.trial_all(
                &mut parts,
                &cur,
                &mut trial,
                dbeta.as_slice(),
                &rows_trial,
                lambda_x,
                fast,
            );
            let totals = reduce_parts(&parts, &mut s_trial, &mut rhs_trial, &mut gb_trial, fast);
            let mut pred = totals.pred;
            for i in 0..n {
                pred += dbeta[i] * gb[i] + lambda * diag[i] * dbeta[i] * dbeta[i];
            }
            let cost_trial = totals.cost;
            // Near the optimum a Gauss–Newton step changes the cost by less than the cost's
            // own rounding: such a step is accepted when the cost stays within rounding.
            let floor = COST_ROUNDING * cost;
            let within_rounding = pred <= 10.0 * floor && cost_trial <= cost + floor;
            if cost_trial.is_finite() && (cost_trial < cost || within_rounding) {
                let gain = cost - cost_trial;
                let rho = if pred > 0.0 && gain > 0.0 {
                    gain / pred
                } else {
                    1.0
                };
                let step = dbeta.amax();
                let lambda_used = lambda;
                std::mem::swap(&mut cur, &mut trial);
                std::mem::swap(&mut beta, &mut beta_trial);
                std::mem::swap(&mut rows, &mut rows_trial);
                std::mem::swap(&mut gb, &mut gb_trial);
                if fast {
                    std::mem::swap(&mut s_cur, &mut s_trial);
                    std::mem::swap(&mut rhs_cur, &mut rhs_trial);
                }
                cur_newton = prob.newton;
                let old = cost;
                cost = cost_trial;
                lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                lambda = lambda.max(1e-15);
                nu = 2.0;
                if lambda_used <= CONVERGENCE_MAX_DAMPING
                    && (step <= cfg.step_tolerance_rad
                        || (gain > 0.0 && gain <= cfg.cost_tolerance * old))
                {
                    converged = true;
                }
            } else {
                if dbeta.amax() <= cfg.step_tolerance_rad {
                    converged = true;
                }
                // A rejected step: from now on damp the positions too.
                // Gauss–Newton blocks from now on, too.
                fast = false;
                use_newton = false;
                prob.newton = false;
                if cur_newton {
                    prob.evaluate_all(&mut parts, &mut cur, &rows, false);
                    cur_newton = false;
                }
                lambda *= nu;
                nu *= 2.0;
                if lambda > MAX_DAMPING {
                    history.push(DVector::from_column_slice(&beta));
                    break;
                }
            }
            history.push(DVector::from_column_slice(&beta));
        }

        // The covariance from the Fisher (Gauss–Newton) information at the estimate, which
        // the last evaluation has formed if it used Gauss–Newton blocks in the fast mode.
        if cur_newton || !fast {
            prob.information_all(&mut parts, &cur);
            reduce_parts(&parts, &mut s_cur, &mut rhs_cur, &mut gb_scratch, true);
        }
        let info = information(&s_cur);
        let covariance_rad2 =
            covariance_from_information(&info, sensors, cfg.min_reciprocal_condition)?;
        let mut positions = vec![None; measurements.n_units()];
        for st in &cur {
            positions[st.unit as usize] = Some(st.x);
        }
        // Units of two measurements: the intersection of their bearing lines at β̂.
        let mut dirs = vec![Vector2::zeros(); 2];
        for (u, slot) in positions.iter_mut().enumerate() {
            if offsets[u + 1] - offsets[u] == 2 {
                *slot = prob.start_of_corrected(u as u32, &beta, &mut dirs);
            }
        }
        // The rest of the observability check, on the information just formed: it is
        // `J_β` at these positions (units of two add nothing to it).
        if cfg.min_reciprocal_condition < crate::crlb::MIN_RECIPROCAL_CONDITION {
            covariance_from_information(&info, sensors, crate::crlb::MIN_RECIPROCAL_CONDITION)?;
        }
        crate::observability::check_determined(
            sensors,
            measurements,
            &positions,
            &info,
            &covariance_rad2,
        )?;
        Ok(Estimate {
            method: Method::Ml,
            bias_rad: DVector::from_column_slice(&beta),
            covariance_rad2,
            converged,
            iterations,
            units_used: cur.len(),
            measurements_used,
            positions,
            history_rad: history,
            substituted_units: Vec::new(),
            skipped_units: Vec::new(),
            cost: Some(cost),
        })
    }
}

/// Largest `|tan r|` for which [`residual`] uses its series instead of `atan2`.
const SERIES_LIMIT: f64 = 0.1;

/// The residual `wrap(z − β − θ)` with `θ = atan2(Δx, Δy)`, in (−π, π], from
/// `(sin z, cos z)`, `(cos β, sin β)` and `(Δx, Δy)` without evaluating `θ`:
///
/// ```text
/// z' = z − β:  sin z' = sin z cos β − cos z sin β,   cos z' = cos z cos β + sin z sin β
/// ρ sin(z' − θ) = sin z' Δy − cos z' Δx,   ρ cos(z' − θ) = cos z' Δy + sin z' Δx
/// r = atan2(ρ sin(z' − θ), ρ cos(z' − θ))
/// ```
///
/// The angle comes out wrapped. When `|tan r| ≤ 0.1` (nearly always: residuals are a few σ)
/// `atan` is its Taylor series to `t¹⁷` (truncation below 1e-19 relative), otherwise libm's
/// `atan2`.
#[inline(always)]
fn residual(sz: f64, cz: f64, rot: (f64, f64), dx: f64, dy: f64) -> f64 {
    let (cb, sb) = rot;
    let szp = sz * cb - cz * sb;
    let czp = cz * cb + sz * sb;
    let num = szp * dy - czp * dx;
    let den = czp * dy + szp * dx;
    if den > 0.0 && num.abs() <= SERIES_LIMIT * den {
        let t = num / den;
        let t2 = t * t;
        // atan t = t Σ_k (−1)^k t^{2k} / (2k + 1), k = 0..8.
        let p = 1.0 / 17.0;
        let p = -1.0 / 15.0 + t2 * p;
        let p = 1.0 / 13.0 + t2 * p;
        let p = -1.0 / 11.0 + t2 * p;
        let p = 1.0 / 9.0 + t2 * p;
        let p = -1.0 / 7.0 + t2 * p;
        let p = 1.0 / 5.0 + t2 * p;
        let p = -1.0 / 3.0 + t2 * p;
        let p = 1.0 + t2 * p;
        t * p
    } else {
        let r = num.atan2(den);
        if r <= -std::f64::consts::PI {
            std::f64::consts::PI
        } else {
            r
        }
    }
}

/// The measurements of the given units only (`None` if they cannot be rebuilt).
fn sub_measurements(m: &Measurements, units: impl Iterator<Item = u32>) -> Option<Measurements> {
    let obs: Vec<(u32, Vec<(usize, f64)>)> = units
        .map(|u| {
            let unit = m.unit(u as usize);
            let o = unit
                .sensors
                .iter()
                .zip(unit.azimuth_rad)
                .map(|(&i, &z)| (i as usize, z))
                .collect();
            (u, o)
        })
        .collect();
    Measurements::from_units(
        m.n_sensors(),
        obs.iter().map(|(u, o)| {
            let key = m.unit_keys()[*u as usize];
            (m.target_label(key), key.scan, o.as_slice())
        }),
    )
    .ok()
}

/// Gives every unit without a start the start of the nearest unit of the same target that
/// has one: the previous one in scan order, else the next one.
#[allow(clippy::needless_range_loop)]
fn fill_missing_starts(m: &Measurements, units: &[u32], starts: &mut [Option<Point>]) {
    let keys = m.unit_keys();
    let target = |j: usize| keys[units[j] as usize].target;
    let mut last: Option<(u32, Point)> = None;
    for j in 0..units.len() {
        match starts[j] {
            Some(p) => last = Some((target(j), p)),
            None => {
                if let Some((t, p)) = last
                    && t == target(j)
                {
                    starts[j] = Some(p);
                }
            }
        }
    }
    let mut next: Option<(u32, Point)> = None;
    for j in (0..units.len()).rev() {
        match starts[j] {
            Some(p) => next = Some((target(j), p)),
            None => {
                if let Some((t, p)) = next
                    && t == target(j)
                {
                    starts[j] = Some(p);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;

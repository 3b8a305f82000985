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
//!   6, and to 5 with the stopping rule below). The covariance is always formed from the
//!   Gauss–Newton (Fisher) information: by the trial predicted to be the last, else by one
//!   more pass.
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
//!   The per-measurement kernels are compiled twice, with and without fused multiply–add
//!   (`mul_add`); the fused ones run where the CPU has the instruction (detected once per
//!   estimate), which makes them about 15 % faster and changes results in the last bits only.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Vector2};
use rayon::prelude::*;

use crate::config::{Config, invalid};
use crate::error::{Error, Result};
use crate::estimator::{
    Estimate, Estimator, Method, MethodDetails, MlDetails, Termination, check_inputs,
};
use crate::geometry::{Point, SINGULAR_SIN, cross};
use crate::information::{
    self as schur, MIN_RECIPROCAL_CONDITION, SensorTable, covariance_from_information, inverse_psd,
    position_information, reduce_unit,
};
use crate::measurements::Measurements;
use crate::sensor::Sensor;

/// Units per chunk of work. Chunk boundaries depend only on this constant, never on the
/// number of threads, which keeps parallel sums bit-identical to sequential ones.
pub const CHUNK_UNITS: usize = 1024;

/// Largest relative sensitivity `κ = √(r_a² + r_b²) / (|sin γ| · min(r_a, r_b))` of a
/// unit's start (the intersection of its widest pair of bearing lines, ranges `r_a`, `r_b`,
/// crossing angle `γ`) for it to count as reliable: a bias error `δ` moves that start by
/// about `κ δ` times its range to the nearer sensor, so at 20 biases of 3° can move it by
/// its range. The paper's scenario (blind spot included) has `κ ≤ 9.6`; the units that
/// derailed the single-stage iteration near a sensor had `κ` of 80–815.
pub const START_MAX_SENSITIVITY: f64 = 20.0;

/// Largest share of the start information (the sum over units of `w_a/r_a² + w_b/r_b²` of
/// the pair that gives the start) that units with unreliable starts may hold before the
/// estimator takes two stages (see the module docs).
pub const UNRELIABLE_MAX_SHARE: f64 = 1e-3;

/// Bias step tolerance of the first stage (see the module docs): its estimate only
/// needs to be close enough for the second stage to converge in a few steps.
pub const STAGE1_STEP_TOLERANCE_RAD: f64 = 1e-6;

/// Largest damping `λ` at which an accepted step may end the iteration.
const CONVERGENCE_MAX_DAMPING: f64 = 1e-2;

/// Relative rounding of the summed cost: changes below this fraction are noise.
const COST_ROUNDING: f64 = 1e-13;

/// Damping beyond which the iteration gives up (the cost cannot be lowered).
const MAX_DAMPING: f64 = 1e16;

/// Configuration of the exact ML estimator. Build a validated [`MlEstimator`] with
/// [`Config::check`].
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
            min_reciprocal_condition: MIN_RECIPROCAL_CONDITION,
            damp_positions: false,
        }
    }
}

impl Config for MlConfig {
    type Checked = MlEstimator;

    /// Checks every value (`max_iterations ≥ 1`, tolerances finite and ≥ 0,
    /// `initial_damping` finite and > 0, `min_reciprocal_condition` in [0, 1)) and returns
    /// the estimator. Errors name the field.
    fn check(&self) -> Result<MlEstimator> {
        if self.max_iterations == 0 {
            return Err(invalid("max_iterations", "must be at least 1"));
        }
        if !(self.cost_tolerance.is_finite() && self.cost_tolerance >= 0.0) {
            return Err(invalid("cost_tolerance", "must be a finite number ≥ 0"));
        }
        if !(self.step_tolerance_rad.is_finite() && self.step_tolerance_rad >= 0.0) {
            return Err(invalid("step_tolerance_rad", "must be a finite number ≥ 0"));
        }
        if !(self.initial_damping.is_finite() && self.initial_damping > 0.0) {
            return Err(invalid("initial_damping", "must be a finite number > 0"));
        }
        if !(self.min_reciprocal_condition >= 0.0 && self.min_reciprocal_condition < 1.0) {
            return Err(invalid("min_reciprocal_condition", "must be in [0, 1)"));
        }
        Ok(MlEstimator {
            config: self.clone(),
        })
    }
}

impl MlConfig {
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
    /// Offset of the unit's `t_i` in its chunk's [`Partial::t`].
    t0: u32,
    /// Position estimate.
    x: Vector2<f64>,
    /// The undamped position block at `x` that the next step uses: the Gauss–Newton
    /// `U = Σ w H_iᵀ H_i`, or the Newton block `U − Q` ([`UnitSums::newton`]).
    u: schur::Sym2,
    /// `g_x = Σ w H_iᵀ r_i` at `x` and the current β.
    g: Vector2<f64>,
    /// `U⁻¹ g_x`, stored with the unit's `t_i` by a reducing evaluation.
    ug: Vector2<f64>,
}

/// What one chunk of units adds to the global sums.
struct Partial {
    cost: f64,
    pred: f64,
    /// `t_i = U⁻¹ p_i` (`p_i = w_i H_iᵀ`) of every measurement of the chunk's units, in
    /// unit order, from the last reducing evaluation: with [`UnitState::ug`] they give the
    /// undamped back-substitution `Δx = U⁻¹ g_x − Σ_i t_i Δβ_i` without recomputing the
    /// Jacobians. Not cleared between passes.
    t: Vec<(f64, f64)>,
    s: Vec<f64>,
    rhs: Vec<f64>,
    gb: Vec<f64>,
    /// The Gauss–Newton (Fisher) reduced information at the evaluated points, upper
    /// triangle, formed when [`Problem::fisher`] is set.
    fisher: Vec<f64>,
    scratch: Vec<(Vector2<f64>, Vector2<f64>)>,
    wr: Vec<f64>,
}

impl Partial {
    /// The partial of a chunk of `n_measurements` measurements, for `n` sensors.
    fn new(n: usize, n_measurements: usize) -> Self {
        Partial {
            cost: 0.0,
            pred: 0.0,
            t: vec![(0.0, 0.0); n_measurements],
            s: vec![0.0; n * n],
            fisher: vec![0.0; n * n],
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
        self.fisher.fill(0.0);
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
    /// With `F`, products are accumulated by fused multiply–add (see [`mul_add`]).
    #[inline(always)]
    fn add<const F: bool>(
        &mut self,
        row: &Row,
        sz: f64,
        cz: f64,
        x: &Point,
    ) -> (f64, Vector2<f64>) {
        let dx = x.x - row.x;
        let dy = x.y - row.y;
        let r = residual::<F>(sz, cz, (row.cb, row.sb), dx, dy);
        let inv_r2 = 1.0 / mul_add::<F>(dx, dx, dy * dy);
        let (hx, hy) = (dy * inv_r2, -dx * inv_r2);
        let w = row.w;
        let wr = w * r;
        let (whx, why) = (w * hx, w * hy);
        self.cost = mul_add::<F>(wr, r, self.cost);
        self.u[0] = mul_add::<F>(whx, hx, self.u[0]);
        self.u[1] = mul_add::<F>(whx, hy, self.u[1]);
        self.u[2] = mul_add::<F>(why, hy, self.u[2]);
        self.g.x = mul_add::<F>(wr, hx, self.g.x);
        self.g.y = mul_add::<F>(wr, hy, self.g.y);
        // ∇²θ = [[2 hx hy, hy² − hx²], [hy² − hx², −2 hx hy]] (θ = atan2(Δx, Δy)).
        self.q[0] = mul_add::<F>(wr, 2.0 * hx * hy, self.q[0]);
        self.q[1] = mul_add::<F>(wr, mul_add::<F>(hy, hy, -hx * hx), self.q[1]);
        (wr, Vector2::new(whx, why))
    }

    /// The position block of the exact Hessian (halved) of the unit's cost,
    /// `Σ w_i (H_iᵀ H_i − r_i ∇²θ_i) = U − Q`, when it is safely positive definite
    /// (determinant above [`NEWTON_MIN_DETERMINANT`] times `det U`), else the Gauss–Newton
    /// `U`. The residuals are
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
pub const NEWTON_MAX_STEP_RAD: f64 = 3e-3;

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

/// A unit's start: the intersection of its widest pair of bearing lines.
#[derive(Clone, Copy, Debug)]
struct Start {
    /// The start position.
    x: Point,
    /// Its relative sensitivity `κ` (see [`START_MAX_SENSITIVITY`]).
    kappa: f64,
    /// The pair's position information scale `w_a/r_a² + w_b/r_b²` (the trace of its `U`),
    /// which weighs the unit's pull on the first steps.
    weight: f64,
}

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
    /// Whether the kernels use fused multiply–add ([`cpu_has_fma`], see [`mul_add`]).
    fused: bool,
    /// Whether reducing evaluations also form the Fisher information ([`Partial::fisher`]):
    /// set for a trial predicted to be the last, so that the covariance needs no pass.
    fisher: bool,
}

/// Sums of one pass over all units, in chunk order.
struct Totals {
    cost: f64,
    pred: f64,
}

impl<'a> Problem<'a> {
    fn new(sensors: &[Sensor], m: &'a Measurements, parallel: bool) -> Self {
        let azimuths = m.azimuths_rad();
        let trig: Vec<(f64, f64)> = if parallel {
            let mut trig = Vec::new();
            azimuths
                .par_iter()
                .with_min_len(1 << 14)
                .map(|&z| crate::angle::sin_cos(z))
                .collect_into_vec(&mut trig);
            trig
        } else {
            azimuths.iter().map(|&z| crate::angle::sin_cos(z)).collect()
        };
        Problem {
            table: SensorTable::new(sensors),
            offsets: m.offsets(),
            sensors: m.sensor_indices(),
            trig,
            parallel,
            newton: false,
            fused: cpu_has_fma(),
            fisher: false,
        }
    }

    fn unit_range(&self, unit: u32) -> std::ops::Range<usize> {
        let u = unit as usize;
        self.offsets[u]..self.offsets[u + 1]
    }

    /// Residuals of the unit at `st.x` and the biases whose `(cos β_i, sin β_i)` are `rot`
    /// (see [`residual`]): stores the position block ([`UnitSums::block`]) and `g_x` in
    /// `st`, writes
    /// `w_i r_i` of its measurements (in unit order) to `wr` and returns the unit's cost
    /// `Σ w_i r_i²`.
    #[inline(always)]
    fn evaluate_unit<const F: bool>(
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
            let (wr, wh) = acc.add::<F>(&rows[si as usize], sz, cz, &x);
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
    #[inline(always)]
    fn settle_unit<const F: bool>(
        &self,
        st: &mut UnitState,
        rows: &[Row],
        p: &mut Partial,
        reduce: bool,
    ) {
        let range = self.unit_range(st.unit);
        match range.len() {
            3 => return self.settle_fixed::<F, 3>(st, rows, p, reduce),
            4 => return self.settle_fixed::<F, 4>(st, rows, p, reduce),
            5 => return self.settle_fixed::<F, 5>(st, rows, p, reduce),
            _ => {}
        }
        self.settle_dynamic::<F>(st, rows, p, reduce)
    }

    /// [`Self::settle_unit`] for any number of measurements, through the partial's scratch
    /// buffers.
    #[inline(always)]
    fn settle_dynamic<const F: bool>(
        &self,
        st: &mut UnitState,
        rows: &[Row],
        p: &mut Partial,
        reduce: bool,
    ) {
        p.cost += self.evaluate_unit::<F>(st, rows, &mut p.wr, &mut p.scratch);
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
            st.ug = u_inv * st.g;
            let t0 = st.t0 as usize;
            for (t, sc) in p.t[t0..t0 + sens.len()].iter_mut().zip(&p.scratch) {
                *t = (sc.1.x, sc.1.y);
            }
            if self.fisher {
                let g_inv = inverse_psd(position_information(&self.table, &st.x, sens));
                reduce_unit(
                    &self.table,
                    &st.x,
                    sens,
                    &g_inv,
                    None,
                    &mut p.fisher,
                    &mut p.rhs,
                    &mut p.scratch,
                );
            }
        }
    }

    /// [`Self::settle_unit`] for a unit of exactly `M` measurements, with its per-measurement
    /// values in stack arrays: the same operations in the same order (bit-identical
    /// results), without the dynamic scratch buffers and most bounds checks.
    #[inline(always)]
    fn settle_fixed<const F: bool, const M: usize>(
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
        let (mut px, mut py) = ([0.0; M], [0.0; M]);
        let x = st.x;
        for k in 0..M {
            let (sz, cz) = trig[k];
            let (wr, wh) = acc.add::<F>(&rows[sens[k] as usize], sz, cz, &x);
            wrs[k] = wr;
            px[k] = wh.x;
            py[k] = wh.y;
        }
        st.u = acc.block(self.newton);
        st.g = acc.g;
        p.cost += acc.cost;
        let n = self.table.len();
        // A unit seen by every sensor (sensor k at place k): fixed indices, no scatter.
        let full = n == M && sens.iter().enumerate().all(|(k, &i)| i as usize == k);
        if full {
            let gb = &mut p.gb[..M];
            for k in 0..M {
                gb[k] += wrs[k];
            }
        } else {
            let gb = &mut p.gb[..n];
            for k in 0..M {
                gb[sens[k] as usize] += wrs[k];
            }
        }
        if reduce {
            let u_inv = inverse_psd(st.u);
            let (i11, i12, i22) = (u_inv.m11, u_inv.m12, u_inv.m22);
            let (mut tx, mut ty) = ([0.0; M], [0.0; M]);
            let t0 = st.t0 as usize;
            let Ok(t_out) = <&mut [(f64, f64); M]>::try_from(&mut p.t[t0..t0 + M]) else {
                unreachable!("the chunk's t buffer holds every measurement")
            };
            for k in 0..M {
                tx[k] = i11 * px[k] + i12 * py[k];
                ty[k] = i12 * px[k] + i22 * py[k];
                t_out[k] = (tx[k], ty[k]);
            }
            st.ug = u_inv * st.g;
            let (gx, gy) = (st.g.x, st.g.y);
            if full {
                let s = &mut p.s[..M * M];
                let rhs = &mut p.rhs[..M];
                for a in 0..M {
                    for b in a..M {
                        s[a * M + b] -= tx[a] * px[b] + ty[a] * py[b];
                    }
                    rhs[a] -= tx[a] * gx + ty[a] * gy;
                }
            } else {
                let s = &mut p.s[..n * n];
                let rhs = &mut p.rhs[..n];
                for a in 0..M {
                    let ia = sens[a] as usize;
                    for b in a..M {
                        s[ia * n + sens[b] as usize] -= tx[a] * px[b] + ty[a] * py[b];
                    }
                    rhs[ia] -= tx[a] * gx + ty[a] * gy;
                }
            }
            if self.fisher {
                // `−p_aᵀ U⁻¹ p_b` with the Gauss–Newton `U`, whatever block the step uses.
                let g_inv = inverse_psd(acc.u);
                let (j11, j12, j22) = (g_inv.m11, g_inv.m12, g_inv.m22);
                let f = &mut p.fisher[..n * n];
                for a in 0..M {
                    let (fx, fy) = (j11 * px[a] + j12 * py[a], j12 * px[a] + j22 * py[a]);
                    let ia = sens[a] as usize;
                    for b in a..M {
                        f[ia * n + sens[b] as usize] -= fx * px[b] + fy * py[b];
                    }
                }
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

    /// [`Self::settle_unit`] of every unit of a chunk, in place.
    #[inline(always)]
    fn evaluate_chunk<const F: bool>(
        &self,
        c: &mut [UnitState],
        rows: &[Row],
        p: &mut Partial,
        reduce: bool,
    ) {
        for st in c.iter_mut() {
            self.settle_unit::<F>(st, rows, p, reduce);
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
            if self.fused {
                evaluate_chunk_fused(self, c, rows, p, reduce)
            } else {
                self.evaluate_chunk::<false>(c, rows, p, reduce)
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
                match sens.len() {
                    3 => self.information_fixed::<3>(st, p),
                    4 => self.information_fixed::<4>(st, p),
                    5 => self.information_fixed::<5>(st, p),
                    _ => self.information_dynamic(st, p),
                }
            }
        });
    }

    /// One unit's term of [`Self::information_all`], any size.
    fn information_dynamic(&self, st: &UnitState, p: &mut Partial) {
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

    /// [`Self::information_dynamic`] for a unit of exactly `M` measurements, in stack
    /// arrays: `p_i = w_i H_iᵀ`, `U = Σ p_i H_i`, and `−p_aᵀ U⁻¹ p_b` into the upper
    /// triangle of the partial's `s`.
    #[inline(always)]
    fn information_fixed<const M: usize>(&self, st: &UnitState, p: &mut Partial) {
        let Ok(sens) = <&[u32; M]>::try_from(&self.sensors[self.unit_range(st.unit)]) else {
            unreachable!("information_fixed called with a unit of another size")
        };
        let t = &self.table;
        let (mut px, mut py) = ([0.0; M], [0.0; M]);
        let mut u = [0.0; 3];
        for k in 0..M {
            let i = sens[k] as usize;
            let dx = st.x.x - t.x[i];
            let dy = st.x.y - t.y[i];
            let inv_r2 = 1.0 / (dx * dx + dy * dy);
            let (hx, hy) = (dy * inv_r2, -dx * inv_r2);
            px[k] = t.w[i] * hx;
            py[k] = t.w[i] * hy;
            u[0] += px[k] * hx;
            u[1] += px[k] * hy;
            u[2] += py[k] * hy;
        }
        let u_inv = inverse_psd(u);
        let (i11, i12, i22) = (u_inv.m11, u_inv.m12, u_inv.m22);
        let n = t.len();
        let s = &mut p.s[..n * n];
        for a in 0..M {
            let (tx, ty) = (i11 * px[a] + i12 * py[a], i12 * px[a] + i22 * py[a]);
            let ia = sens[a] as usize;
            for b in a..M {
                s[ia * n + sens[b] as usize] -= tx * px[b] + ty * py[b];
            }
        }
    }

    /// Back-substitutes `Δx(k)` for the bias step `dbeta`, evaluates every unit at
    /// `x + Δx` and `beta_trial` into `out`, and sums the predicted reduction of the
    /// position part `Δxᵀ g_x + λ Δxᵀ diag(U) Δx`. With `stored` (undamped positions, `cur`
    /// evaluated by a reducing pass) the back-substitution uses the stored `t_i` and
    /// `U⁻¹ g_x` (see [`Partial::t`]); else it recomputes the Jacobians and the damped
    /// inverse. A reducing trial overwrites the stored values with those of `out`.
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
        stored: bool,
    ) {
        let args = TrialArgs {
            dbeta,
            rows_trial,
            lambda,
            reduce,
            stored,
        };
        self.run_mut(parts, cur, out, |chunk, o, p| {
            if self.fused {
                trial_chunk_fused(self, chunk, o, p, &args)
            } else {
                self.trial_chunk::<false>(chunk, o, p, &args)
            }
        });
    }

    /// [`Self::trial_all`] on one chunk.
    #[inline(always)]
    fn trial_chunk<const F: bool>(
        &self,
        chunk: &[UnitState],
        o: &mut [UnitState],
        p: &mut Partial,
        args: &TrialArgs<'_>,
    ) {
        let TrialArgs {
            dbeta,
            rows_trial,
            lambda,
            reduce,
            stored,
        } = *args;
        {
            for (st, nx) in chunk.iter().zip(o.iter_mut()) {
                let dx = if stored {
                    // Δx = U⁻¹ g_x − Σ_i t_i Δβ_i from the last reducing evaluation.
                    let t0 = st.t0 as usize;
                    let sens = &self.sensors[self.unit_range(st.unit)];
                    let mut dx = st.ug;
                    for (&(tx, ty), &i) in p.t[t0..t0 + sens.len()].iter().zip(sens) {
                        let d = dbeta[i as usize];
                        dx.x -= tx * d;
                        dx.y -= ty * d;
                    }
                    p.pred += dx.dot(&st.g);
                    dx
                } else {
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
                    dx
                };
                nx.unit = st.unit;
                nx.t0 = st.t0;
                nx.x = st.x + dx;
                self.settle_unit::<F>(nx, rows_trial, p, reduce);
            }
        }
    }

    /// Start positions of the given units (`None` when no pair of bearing lines meets in
    /// front of both sensors).
    /// With `beta`, the bearings are corrected by it (`z − β_i`). Each start comes with
    /// its relative sensitivity `κ` (see [`START_MAX_SENSITIVITY`]).
    fn starts(&self, units: &[u32], out: &mut [Option<Start>], n: usize, beta: Option<&[f64]>) {
        let rot: Option<Vec<(f64, f64)>> = beta.map(|b| b.iter().map(|v| v.sin_cos()).collect());
        let rot = rot.as_deref();
        let go = |(o, us): (&mut [Option<Start>], &[u32])| {
            let mut dirs = vec![Vector2::zeros(); n];
            for (slot, &unit) in o.iter_mut().zip(us) {
                *slot = self.best_intersection(unit, rot, &mut dirs);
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
        self.best_intersection(unit, None, dirs).map(|s| s.x)
    }

    /// [`Self::start_of`] with the bearings corrected by the biases whose `(sin β_i, cos β_i)`
    /// are `rot` (`z − β_i`).
    fn start_of_corrected(
        &self,
        unit: u32,
        rot: &[(f64, f64)],
        dirs: &mut [Vector2<f64>],
    ) -> Option<Point> {
        self.best_intersection(unit, Some(rot), dirs).map(|s| s.x)
    }

    /// [`Self::best_intersection`] for a unit of exactly `M` measurements, in stack arrays
    /// (the same arithmetic).
    #[inline(always)]
    fn best_intersection_fixed<const M: usize>(
        &self,
        sens: &[u32],
        trig: &[(f64, f64)],
        rot: Option<&[(f64, f64)]>,
    ) -> Option<Start> {
        let (Ok(sens), Ok(trig)) = (
            <&[u32; M]>::try_from(sens),
            <&[(f64, f64); M]>::try_from(trig),
        ) else {
            unreachable!("best_intersection_fixed called with a unit of another size")
        };
        let t = &self.table;
        let (mut ux, mut uy, mut sx, mut sy) = ([0.0; M], [0.0; M], [0.0; M], [0.0; M]);
        for k in 0..M {
            let i = sens[k] as usize;
            let (sz, cz) = trig[k];
            (ux[k], uy[k]) = match rot {
                None => (sz, cz),
                Some(r) => {
                    let (sb, cb) = r[i];
                    (sz * cb - cz * sb, cz * cb + sz * sb)
                }
            };
            (sx[k], sy[k]) = (t.x[i], t.y[i]);
        }
        let mut best: Option<(f64, usize, f64, f64)> = None;
        for a in 0..M {
            for b in a + 1..M {
                let det = ux[a] * uy[b] - uy[a] * ux[b];
                let q = det.abs();
                if q < SINGULAR_SIN || best.is_some_and(|(bq, ..)| bq >= q) {
                    continue;
                }
                let (ex, ey) = (sx[b] - sx[a], sy[b] - sy[a]);
                let ra = (ex * uy[b] - ey * ux[b]) / det;
                let rb = (ex * uy[a] - ey * ux[a]) / det;
                if ra > 0.0 && rb > 0.0 && ra.is_finite() && rb.is_finite() {
                    best = Some((q, a * M + b, ra, rb));
                }
            }
        }
        best.map(|(q, ab, ra, rb)| {
            let (a, b) = (ab / M, ab % M);
            Start {
                x: Point::new(sx[a] + ux[a] * ra, sy[a] + uy[a] * ra),
                kappa: (ra * ra + rb * rb).sqrt() / (q * ra.min(rb)),
                weight: t.w[sens[a] as usize] / (ra * ra) + t.w[sens[b] as usize] / (rb * rb),
            }
        })
    }

    fn best_intersection(
        &self,
        unit: u32,
        rot: Option<&[(f64, f64)]>,
        dirs: &mut [Vector2<f64>],
    ) -> Option<Start> {
        let r = self.unit_range(unit);
        let sens = &self.sensors[r.clone()];
        let trig = &self.trig[r.clone()];
        match r.len() {
            2 => return self.best_intersection_fixed::<2>(sens, trig, rot),
            3 => return self.best_intersection_fixed::<3>(sens, trig, rot),
            4 => return self.best_intersection_fixed::<4>(sens, trig, rot),
            5 => return self.best_intersection_fixed::<5>(sens, trig, rot),
            _ => {}
        }
        // u(z − β) from the stored sin z, cos z (angle subtraction), without new sines.
        for ((d, &(sz, cz)), &i) in dirs.iter_mut().zip(trig).zip(sens) {
            *d = match rot {
                None => Vector2::new(sz, cz),
                Some(rot) => {
                    let (sb, cb) = rot[i as usize];
                    Vector2::new(sz * cb - cz * sb, cz * cb + sz * sb)
                }
            };
        }
        let t = &self.table;
        // The widest pair so far: |sin γ|, intersection, ranges, sensors.
        struct Pair {
            q: f64,
            x: Point,
            ra: f64,
            rb: f64,
            ia: usize,
            ib: usize,
        }
        let mut best: Option<Pair> = None;
        for a in 0..sens.len() {
            let ia = sens[a] as usize;
            let sa = Point::new(t.x[ia], t.y[ia]);
            for b in a + 1..sens.len() {
                let ib = sens[b] as usize;
                let det = cross(&dirs[a], &dirs[b]);
                if det.abs() < SINGULAR_SIN || best.as_ref().is_some_and(|p| p.q >= det.abs()) {
                    continue;
                }
                let d = Point::new(t.x[ib], t.y[ib]) - sa;
                let ra = cross(&d, &dirs[b]) / det;
                let rb = cross(&d, &dirs[a]) / det;
                if ra > 0.0 && rb > 0.0 && ra.is_finite() && rb.is_finite() {
                    best = Some(Pair {
                        q: det.abs(),
                        x: sa + dirs[a] * ra,
                        ra,
                        rb,
                        ia,
                        ib,
                    });
                }
            }
        }
        // κ of the chosen pair only (no `hypot`: the ranges are finite and moderate).
        best.map(|p| Start {
            x: p.x,
            kappa: (p.ra * p.ra + p.rb * p.rb).sqrt() / (p.q * p.ra.min(p.rb)),
            weight: t.w[p.ia] / (p.ra * p.ra) + t.w[p.ib] / (p.rb * p.rb),
        })
    }
}

/// Whether the units with unreliable starts (`κ >` [`START_MAX_SENSITIVITY`]) hold more
/// than [`UNRELIABLE_MAX_SHARE`] of the start information, so that the estimator takes two
/// stages (see the module docs).
fn needs_two_stages(starts: &[Option<Start>]) -> bool {
    let (mut unreliable, mut total) = (0.0, 0.0);
    for s in starts.iter().flatten() {
        total += s.weight;
        if s.kappa > START_MAX_SENSITIVITY {
            unreliable += s.weight;
        }
    }
    unreliable > UNRELIABLE_MAX_SHARE * total
}

/// Sums the partials' Fisher information in chunk order into `out` (overwritten).
fn sum_fisher(parts: &[Partial], out: &mut [f64]) {
    out.fill(0.0);
    for p in parts {
        for (a, b) in out.iter_mut().zip(&p.fisher) {
            *a += b;
        }
    }
}

/// Factor on the step tolerance under which the predicted next step marks a trial as
/// probably the last (see `Problem::fisher`).
const FISHER_GUESS: f64 = 100.0;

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
        check_inputs(sensors, measurements)?;
        let n = sensors.len();
        let cfg = &self.config;

        // Units with at least three measurements; see the module docs for those with two.
        let offsets = measurements.offsets();
        let mut candidates: Vec<u32> = Vec::with_capacity(measurements.n_units());
        candidates.extend(
            (0..measurements.n_units())
                .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
                .map(|u| u as u32),
        );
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
        // Unreliable starts matter through their pull on the first steps: when they hold at
        // most `UNRELIABLE_MAX_SHARE` of the start information (e.g. two units of a million
        // in a narrow crossing, far from every sensor), one stage is enough.
        let reliable = |s: &Option<Start>| s.is_some_and(|s| s.kappa <= START_MAX_SENSITIVITY);
        let mut beta0 = vec![0.0; n];
        let mut stage1: Option<Estimate> = None;
        if needs_two_stages(&starts) {
            let chosen: Vec<usize> = (0..candidates.len())
                .filter(|&j| reliable(&starts[j]))
                .collect();
            let first = MlEstimator {
                config: MlConfig {
                    step_tolerance_rad: cfg.step_tolerance_rad.max(STAGE1_STEP_TOLERANCE_RAD),
                    ..cfg.clone()
                },
            };
            let chosen_units: Vec<u32> = chosen.iter().map(|&j| candidates[j]).collect();
            if let Some(e1) = Some(measurements.subset(&chosen_units))
                .filter(|_| !chosen.is_empty())
                .and_then(|m| first.estimate(sensors, &m).ok())
                .filter(|e| e.converged())
            {
                beta0.copy_from_slice(e1.bias_rad.as_slice());
                // Reliable units go on from their first-stage positions (unit `sj` of the
                // subset is candidate `chosen[sj]`), the others start from their bearings
                // corrected by the first-stage biases.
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
                prob.starts(&other_units, &mut other_starts, n, Some(&beta0));
                for (&j, s) in others.iter().zip(other_starts) {
                    starts[j] = s;
                }
                stage1 = Some(e1);
            }
        }
        let mut starts: Vec<Option<Point>> = starts.into_iter().map(|s| s.map(|s| s.x)).collect();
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
        // Offsets of the units' t_i in their chunk's buffer, and the buffers' sizes.
        let mut chunk_measurements = Vec::with_capacity(cur.len().div_ceil(CHUNK_UNITS));
        for chunk in cur.chunks_mut(CHUNK_UNITS) {
            let mut t0 = 0u32;
            for st in chunk {
                st.t0 = t0;
                t0 += prob.unit_range(st.unit).len() as u32;
            }
            chunk_measurements.push(t0 as usize);
        }
        drop(starts);
        drop(candidates);
        prob.parallel = cur.len() >= cfg.parallel_threshold_units;
        let mut trial = cur.clone();
        let n_chunks = cur.len().div_ceil(CHUNK_UNITS);
        debug_assert_eq!(n_chunks, chunk_measurements.len());
        let mut parts: Vec<Partial> = chunk_measurements
            .iter()
            .map(|&m| Partial::new(n, m))
            .collect();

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
        // `s_fisher`: the Fisher information at `cur` when `fisher_cur`; `last_step`: the
        // last accepted bias step.
        let mut s_fisher = vec![0.0; n * n];
        let mut fisher_cur = false;
        let mut last_step = f64::INFINITY;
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
        let two_stages = stage1.is_some();
        let (mut history, mut iterations) = match stage1 {
            Some(e1) => (e1.history_rad, e1.iterations),
            None => {
                let mut h = Vec::with_capacity(cfg.max_iterations.min(32) + 1);
                h.push(DVector::from_column_slice(&beta));
                (h, 0)
            }
        };
        let max_iterations = iterations + cfg.max_iterations;
        let mut lambda = cfg.initial_damping;
        let mut nu = 2.0;
        let mut converged = false;
        let mut stalled = false;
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
                    stalled = true;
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
            // With Newton's quadratic convergence the next step is about
            // `s_k (s_k / s_{k−1})²`: when that is near the tolerance this trial is likely the
            // last, and it forms the Fisher information as well (a wrong guess costs only
            // that extra work).
            let s_k = dbeta.amax();
            prob.fisher = prob.newton
                && s_k * (s_k / last_step).powi(2) <= FISHER_GUESS * cfg.step_tolerance_rad;
            let lambda_x = if fast { 0.0 } else { lambda };
            // In the fast mode `cur` was formed by a reducing pass (the start or an accepted
            // fast trial), which stored its t_i.
            prob.trial_all(
                &mut parts,
                &cur,
                &mut trial,
                dbeta.as_slice(),
                &rows_trial,
                lambda_x,
                fast,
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
                fisher_cur = prob.fisher;
                if fisher_cur {
                    sum_fisher(&parts, &mut s_fisher);
                }
                last_step = step;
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
                fisher_cur = false;
                prob.fisher = false;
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
                    stalled = true;
                    break;
                }
            }
            history.push(DVector::from_column_slice(&beta));
        }

        // The covariance from the Fisher (Gauss–Newton) information at the estimate: formed
        // by the last trial when it was predicted to be the last (`fisher_cur`), or by the
        // last evaluation if it used Gauss–Newton blocks in the fast mode, else by a pass.
        if fisher_cur {
            s_cur.copy_from_slice(&s_fisher);
        } else if cur_newton || !fast {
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
        let rot: Vec<(f64, f64)> = beta.iter().map(|b| b.sin_cos()).collect();
        for (u, slot) in positions.iter_mut().enumerate() {
            if offsets[u + 1] - offsets[u] == 2 {
                *slot = prob.start_of_corrected(u as u32, &rot, &mut dirs);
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
        Ok(Estimate {
            method: Method::Ml,
            bias_rad: DVector::from_column_slice(&beta),
            covariance_rad2,
            termination: if converged {
                Termination::Converged
            } else if stalled {
                Termination::Stalled
            } else {
                Termination::MaxIterations
            },
            iterations,
            units_used: cur.len(),
            measurements_used,
            positions,
            history_rad: history,
            cost: Some(cost),
            details: MethodDetails::Ml(MlDetails { two_stages }),
        })
    }
}

/// `a · b + c`: with `F`, fused (one rounding, `f64::mul_add`), else a product and a sum.
/// The kernels are compiled both ways; the fused ones run where the CPU has the
/// instruction ([`cpu_has_fma`]), so that `mul_add` is one instruction and never a call
/// to a software routine. The two give the same optimum (to far below 1e-9°) but differ
/// in the last bits: a machine with and one without FMA do not agree bit for bit, while
/// one machine always gives the same numbers, on any number of threads.
#[inline(always)]
fn mul_add<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

/// Whether this CPU executes fused multiply–add in hardware (checked at run time on
/// x86-64; always on AArch64, where it is part of the base architecture).
fn cpu_has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}

/// The arguments of [`Problem::trial_chunk`] beyond the chunk.
#[derive(Clone, Copy)]
struct TrialArgs<'a> {
    dbeta: &'a [f64],
    rows_trial: &'a [Row],
    lambda: f64,
    reduce: bool,
    stored: bool,
}

/// [`Problem::trial_chunk`] with fused multiply–add: on x86-64 compiled for the FMA
/// instruction (called only when [`Problem::fused`]), elsewhere (AArch64, where FMA is
/// part of the base architecture) the plain generic code.
#[allow(unsafe_code)]
fn trial_chunk_fused(
    prob: &Problem<'_>,
    chunk: &[UnitState],
    o: &mut [UnitState],
    p: &mut Partial,
    args: &TrialArgs<'_>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "fma")]
        fn go(
            prob: &Problem<'_>,
            chunk: &[UnitState],
            o: &mut [UnitState],
            p: &mut Partial,
            args: &TrialArgs<'_>,
        ) {
            prob.trial_chunk::<true>(chunk, o, p, args)
        }
        debug_assert!(prob.fused);
        // SAFETY: called only when `prob.fused`, which `cpu_has_fma` set after
        // `is_x86_feature_detected!("fma")` found the instruction on this CPU.
        unsafe { go(prob, chunk, o, p, args) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    prob.trial_chunk::<true>(chunk, o, p, args)
}

/// [`Problem::evaluate_chunk`] with fused multiply–add, as [`trial_chunk_fused`].
#[allow(unsafe_code)]
fn evaluate_chunk_fused(
    prob: &Problem<'_>,
    c: &mut [UnitState],
    rows: &[Row],
    p: &mut Partial,
    reduce: bool,
) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "fma")]
        fn go(
            prob: &Problem<'_>,
            c: &mut [UnitState],
            rows: &[Row],
            p: &mut Partial,
            reduce: bool,
        ) {
            prob.evaluate_chunk::<true>(c, rows, p, reduce)
        }
        debug_assert!(prob.fused);
        // SAFETY: as in `trial_chunk_fused`.
        unsafe { go(prob, c, rows, p, reduce) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    prob.evaluate_chunk::<true>(c, rows, p, reduce)
}

/// Largest `|tan r|` for which [`residual`] uses the series of `atan` directly.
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
/// `atan` is its Taylor series to `t¹⁷` (truncation below 1e-19 relative); up to
/// `|tan r| ≤ 1` (45°, the first iterations from β = 0 and large biases) it is
/// `atan c + atan((|t| − c)/(1 + |t| c))` with `c = k/8` the nearest eighth (the second term
/// by the same series, `|u| ≤ 1/16`); otherwise libm's `atan2`.
#[inline(always)]
fn residual<const F: bool>(sz: f64, cz: f64, rot: (f64, f64), dx: f64, dy: f64) -> f64 {
    let (cb, sb) = rot;
    let szp = mul_add::<F>(sz, cb, -cz * sb);
    let czp = mul_add::<F>(cz, cb, sz * sb);
    let num = mul_add::<F>(szp, dy, -czp * dx);
    let den = mul_add::<F>(czp, dy, szp * dx);
    if den > 0.0 && num.abs() <= SERIES_LIMIT * den {
        atan_series::<F>(num / den)
    } else if den > 0.0 && num.abs() <= den {
        let t = num / den;
        let a = t.abs();
        let k = (8.0 * a + 0.5) as usize;
        let c = 0.125 * k as f64;
        let u = (a - c) / mul_add::<F>(a, c, 1.0);
        (ATAN_EIGHTHS[k] + atan_series::<F>(u)).copysign(t)
    } else {
        let r = num.atan2(den);
        if r <= -std::f64::consts::PI {
            std::f64::consts::PI
        } else {
            r
        }
    }
}

/// `atan(k/8)`, `k = 0..=8` (libm's values of the exactly representable `k/8`).
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    std::f64::consts::FRAC_PI_4,
];

/// `atan t` for `|t| ≤ 0.1`: `t Σ_k (−1)^k t^{2k} / (2k + 1)`, `k = 0..8` (Horner; the
/// truncation is below 1e-19 relative).
#[inline(always)]
fn atan_series<const F: bool>(t: f64) -> f64 {
    let t2 = t * t;
    let p = 1.0 / 17.0;
    let p = mul_add::<F>(t2, p, -1.0 / 15.0);
    let p = mul_add::<F>(t2, p, 1.0 / 13.0);
    let p = mul_add::<F>(t2, p, -1.0 / 11.0);
    let p = mul_add::<F>(t2, p, 1.0 / 9.0);
    let p = mul_add::<F>(t2, p, -1.0 / 7.0);
    let p = mul_add::<F>(t2, p, 1.0 / 5.0);
    let p = mul_add::<F>(t2, p, -1.0 / 3.0);
    let p = mul_add::<F>(t2, p, 1.0);
    t * p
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

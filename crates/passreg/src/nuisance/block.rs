//! The nuisance blocks that the Levenberg–Marquardt solver eliminates (math.md §6).
//!
//! Exact ML estimates the biases `β` jointly with many small groups of *nuisance* unknowns
//! that each touch a few measurements: today the position of each unit (target, scan); with
//! a motion model, a target's track. The normal equations have an arrow structure: a block
//! per group and the shared `n×n` bias block. The solver ([`super::solver`]) only ever
//! sees the reduced `n×n` system; everything about a group's unknowns (their Jacobians,
//! how they are damped and eliminated, how they step) lives behind [`NuisanceBlocks`], so a
//! new kind of unknown is a new implementation of that trait and the solver is untouched.
//!
//! For one block with normal equations `[[U, C], [Cᵀ, V]] [Δx; Δβ] = [g_x; g_β]` the
//! contributions a block adds are (math.md §6, [`crate::information`])
//!
//! ```text
//! reduced matrix    −Cᵀ (U + λ D_U)⁻¹ C         (upper triangle, row-major n×n)
//! reduced rhs       −Cᵀ (U + λ D_U)⁻¹ g_x
//! g_β               Σ w_i r_i  per sensor       (the bias gradient)
//! cost              Σ w_i r_i²
//! ```
//!
//! and, given the bias step, the back-substitution `Δx = (U + λ D_U)⁻¹ (g_x − C Δβ)`. The
//! diagonal `V = diag(Σ w_i)` does not depend on the point; the bias block adds it
//! ([`super::globals`]). The measurements are evaluated through the blocks' measurement
//! model ([`crate::measurement_model`]), whose rows the solver passes in.

use crate::measurement_model::MeasurementModel;

/// What the kernels of block kind `B` hold per sensor: its measurement model's row
/// ([`MeasurementModel::Row`]; the planar azimuth's holds position, weight and the sine and
/// cosine of the bias).
pub(crate) type RowOf<B> = <<B as NuisanceBlocks>::Model as MeasurementModel>::Row;

/// The sums one chunk of blocks adds to the reduced system, summed over chunks in chunk
/// order (so the result does not depend on the number of threads).
pub(crate) struct Sums {
    /// Cost `Σ w r²`.
    pub cost: f64,
    /// Predicted reduction of the position part of a trial step.
    pub pred: f64,
    /// Reduced matrix (upper triangle, row-major `n×n`, without `V`).
    pub s: Vec<f64>,
    /// Reduced right-hand side (without `g_β`).
    pub rhs: Vec<f64>,
    /// The bias gradient `g_β = Σ w r` per sensor.
    pub gb: Vec<f64>,
    /// The Gauss–Newton (Fisher) reduced matrix, formed when [`Flags::fisher`] is set.
    pub fisher: Vec<f64>,
}

impl Sums {
    /// Zero sums for `n` sensors.
    pub fn new(n: usize) -> Self {
        Sums {
            cost: 0.0,
            pred: 0.0,
            s: vec![0.0; n * n],
            rhs: vec![0.0; n],
            gb: vec![0.0; n],
            fisher: vec![0.0; n * n],
        }
    }

    /// Sets every sum to zero.
    pub fn clear(&mut self) {
        self.cost = 0.0;
        self.pred = 0.0;
        self.s.fill(0.0);
        self.rhs.fill(0.0);
        self.gb.fill(0.0);
        self.fisher.fill(0.0);
    }
}

/// What an evaluation should store, set by the solver.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Flags {
    /// Store the block of the exact Hessian (Newton) instead of Gauss–Newton's, where it is
    /// safely positive definite (see `NEWTON_MAX_STEP_RAD`).
    pub newton: bool,
    /// A reducing evaluation also forms the Gauss–Newton reduced information into
    /// [`Sums::fisher`] (for the covariance, without another pass).
    pub fisher: bool,
    /// Variable projection: a block whose own unknowns are far from their optimum at the
    /// biases of the evaluation is solved for them first (math.md §9).
    pub project: bool,
}

/// The arguments of a trial step beyond the blocks (`R`: the model's rows).
#[derive(Clone, Copy)]
pub(crate) struct Trial<'a, R> {
    /// The step `Δβ` of every global unknown.
    pub dbeta: &'a [f64],
    /// The sensors at the trial globals `β + Δβ`.
    pub rows: &'a [R],
    /// Damping of the nuisance blocks (`0` in the fast mode).
    pub lambda: f64,
    /// Also form the undamped reduced system at the trial point.
    pub reduce: bool,
    /// The current point was formed by a reducing pass that stored what the undamped
    /// back-substitution needs (no Jacobians recomputed).
    pub stored: bool,
}

/// A kind of nuisance unknown: how its blocks are evaluated, eliminated and stepped.
///
/// Blocks are processed in chunks; each chunk has its own [`NuisanceBlocks::Work`] buffers
/// and [`Sums`]. `F` selects kernels with fused multiply–add (see [`super::fma`]).
pub(crate) trait NuisanceBlocks: Sync {
    /// The measurement model of the blocks' measurements.
    type Model: MeasurementModel;
    /// The unknowns of one block and what its last evaluation stored.
    type State: Clone + Send + Sync;
    /// Per-chunk buffers beyond the shared sums.
    type Work: Send;

    /// Blocks per chunk: chunk boundaries depend on this constant only.
    const CHUNK: usize;

    /// The buffers of a chunk holding `blocks`.
    fn work(&self, blocks: &[Self::State]) -> Self::Work;

    /// The sensors of the block's measurements (for `V` and the counts).
    fn sensors(&self, st: &Self::State) -> &[u32];

    /// Evaluates the block at its unknowns and the biases of `rows`: adds its cost and
    /// `g_β` to `sums`, stores its undamped block and `g_x`; with `reduce`, also adds its
    /// undamped reduced contribution (and the Fisher one when `flags.fisher`).
    fn settle<const F: bool>(
        &self,
        st: &mut Self::State,
        rows: &[RowOf<Self>],
        flags: Flags,
        reduce: bool,
        work: &mut Self::Work,
        sums: &mut Sums,
    );

    /// Back-substitutes the bias step of `trial` into `st`'s unknowns, writes the trial
    /// point to `out`, adds the position part of the predicted reduction to `sums.pred`,
    /// and settles `out` at the trial biases.
    fn trial<const F: bool>(
        &self,
        st: &Self::State,
        out: &mut Self::State,
        trial: &Trial<'_, RowOf<Self>>,
        flags: Flags,
        work: &mut Self::Work,
        sums: &mut Sums,
    );

    /// Adds the reduced system with Marquardt damping `λ` of the block (its diagonal
    /// scaled by `1 + λ`) at the stored evaluation.
    fn reduce_damped(&self, st: &Self::State, lambda: f64, work: &mut Self::Work, sums: &mut Sums);

    /// Adds the Gauss–Newton (Fisher) reduced information at the block's unknowns into
    /// `sums.s`, whatever block the iteration used.
    fn information(&self, st: &Self::State, work: &mut Self::Work, sums: &mut Sums);
}

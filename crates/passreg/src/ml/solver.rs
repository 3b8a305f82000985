//! The Levenberg–Marquardt iteration on the reduced bias system (math.md §6), over any
//! kind of nuisance block ([`NuisanceBlocks`]): a state machine whose
//! [`Solver::next_iter`] takes one trial step and says when and why to stop
//! ([`Termination`]).
//!
//! * **Two modes.** The iteration starts in a *fast mode* that damps only the bias block
//!   (`D = diag` of the reduced matrix, nuisance blocks undamped): the reduced system of
//!   the next step is then formed by the same pass that evaluates a trial point, and one
//!   pass over the data per iteration suffices. After the first rejected step it switches
//!   for good to Marquardt damping of every block (`D = diag(A)`), which needs a second pass
//!   per iteration but controls blocks whose linearised step overshoots.
//! * **Newton blocks near the optimum** (fast mode only): once a bias step is below
//!   [`NEWTON_MAX_STEP_RAD`], evaluations store each block's exact Hessian where it is safely
//!   positive definite, and the iteration converges quadratically. The covariance is always
//!   formed from the Gauss–Newton (Fisher) information: by the trial predicted to be the
//!   last (`s_k (s_k / s_{k−1})² ≤ FISHER_GUESS · tolerance`), else by one more pass.
//! * **Damping.** Nielsen's rule: a step is accepted when it lowers the cost (or, near the
//!   optimum, when both the predicted and the actual change are below the rounding of the
//!   summed cost, about 1e-13 of it); then `λ ← λ · max(1/3, 1 − (2ρ − 1)³)` with the gain
//!   ratio `ρ` = actual / predicted reduction; a rejected step multiplies `λ` by `ν` (2,
//!   doubling on each rejection). Beyond [`MAX_DAMPING`] the iteration has
//!   [`Termination::Stalled`].
//! * **Stopping.** Converged when the step computed from the current point with
//!   `λ ≤ 10⁻²` has every component within its global block's own tolerance
//!   ([`Globals::within_tolerance`]: radians for the biases, seconds for clock offsets; the
//!   step estimates the current point's error; it is not taken), after an accepted, nearly
//!   undamped step that small or with a relative cost decrease below `cost_tolerance`, and
//!   after a rejected step already within the tolerances. The heuristics that need one step
//!   size (Newton blocks, projection, the Fisher guess) use the step in radians of bearing,
//!   `max_k |Δ_k| · scale_k` ([`Globals::scaled_step`]), and the smallest tolerance in the
//!   same unit.
//! * **Globals.** The global unknowns are the blocks of [`Globals`]: they write their values
//!   into the rows the kernels read, give the point-independent part of the reduced matrix
//!   (the biases' `V`) and, when they have one, a quadratic prior added to the cost and the
//!   reduced system.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::evaluate::Evaluator;
use super::globals::Globals;
use crate::estimator::Termination;
use crate::nuisance::block::{Flags, NuisanceBlocks, RowOf, Trial};

/// Largest bias step (radians, 0.17°) after which the next evaluation stores Newton blocks.
/// Far from the optimum the Newton Hessian of the joint problem can be indefinite (the
/// reduced information is a small difference of large terms, and `Q` carries the whole
/// bias error); on the paper's scenario, Newton blocks after the first Gauss–Newton step
/// (bias errors of about 1°) were rejected, while from steps below 0.2–0.5° they converged
/// quadratically (9 iterations down to 6). Newton blocks are used in the fast mode only: a
/// rejected step returns to Gauss–Newton for the rest of the estimate.
pub const NEWTON_MAX_STEP_RAD: f64 = 3e-3;

/// Largest damping `λ` at which an accepted step may end the iteration.
const CONVERGENCE_MAX_DAMPING: f64 = 1e-2;

/// Relative rounding of the summed cost: changes below this fraction are noise.
const COST_ROUNDING: f64 = 1e-13;

/// Damping beyond which the iteration gives up (the cost cannot be lowered).
pub const MAX_DAMPING: f64 = 1e16;

/// Accepted steps in a row after which the mode that damps every block returns to the fast
/// mode.
const RETURN_AFTER: usize = 2;

/// Largest bias step (radians) with which trials project the blocks.
const PROJECT_MAX_STEP_RAD: f64 = 1e-2;

/// Factor on the step tolerance under which the predicted next step marks a trial as
/// probably the last (see the module docs).
const FISHER_GUESS: f64 = 100.0;

/// The settings of one solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Settings {
    /// Most trial steps (on top of the iterations already counted).
    pub max_iterations: usize,
    /// Converged when an accepted step lowers the cost by at most this fraction.
    pub cost_tolerance: f64,
    /// Initial damping `λ₀`.
    pub initial_damping: f64,
    /// Start in the fast mode (damp the biases only).
    pub fast: bool,
}

/// What a solve gives.
pub(crate) struct Solution<S> {
    /// β̂, radians.
    pub beta: Vec<f64>,
    /// The cost at β̂ and the blocks' unknowns.
    pub cost: f64,
    /// Why it stopped.
    pub termination: Termination,
    /// Iterations, those counted before the solve included.
    pub iterations: usize,
    /// β after each iteration, the start first.
    pub history: Vec<DVector<f64>>,
    /// The Gauss–Newton reduced information `V − Σ Cᵀ U⁻¹ C` at the solution.
    pub information: DMatrix<f64>,
    /// The blocks at the solution.
    pub states: Vec<S>,
}

/// The iteration's state.
pub(crate) struct Solver<'e, 'b, 'g, B: NuisanceBlocks> {
    ev: &'e mut Evaluator<'b, B>,
    globals: &'g Globals<'g, B::Model>,
    settings: Settings,
    n: usize,
    /// The globals' point-independent diagonal (the biases' `V = diag(Σ w_i)` over the
    /// blocks' measurements); constant.
    v: Vec<f64>,
    /// Whether a global block has a prior; then its half Hessian at the current and the
    /// trial point (row-major `n×n`), else empty.
    has_prior: bool,
    prior_h: Vec<f64>,
    prior_h_trial: Vec<f64>,
    cur: Vec<B::State>,
    trial: Vec<B::State>,
    beta: Vec<f64>,
    beta_trial: Vec<f64>,
    rows: Vec<RowOf<B>>,
    rows_trial: Vec<RowOf<B>>,
    /// The undamped reduced system (upper triangle, without `V` and `g_β`) at the current
    /// point, formed by the evaluation pass itself while the fast mode lasts.
    s_cur: Vec<f64>,
    rhs_cur: Vec<f64>,
    s_trial: Vec<f64>,
    rhs_trial: Vec<f64>,
    gb: Vec<f64>,
    gb_trial: Vec<f64>,
    gb_scratch: Vec<f64>,
    /// The Fisher information at `cur` when `fisher_cur`.
    s_fisher: Vec<f64>,
    dbeta: DVector<f64>,
    system: DMatrix<f64>,
    diag: Vec<f64>,
    fast: bool,
    use_newton: bool,
    /// Whether `cur` holds Newton blocks.
    cur_newton: bool,
    fisher_cur: bool,
    /// The last accepted bias step.
    last_step: f64,
    lambda: f64,
    nu: f64,
    cost: f64,
    /// Accepted steps since the last rejection.
    accepted_in_row: usize,
    iterations: usize,
    max_iterations: usize,
    history: Vec<DVector<f64>>,
}

impl<'e, 'b, 'g, B: NuisanceBlocks> Solver<'e, 'b, 'g, B> {
    /// Evaluates the blocks `states` at the globals `beta` (laid out as `globals`, whose
    /// values are written into `rows`) and returns the solver ready to iterate; `history`
    /// and `iterations` carry what an earlier stage did (empty and 0 otherwise). `None`
    /// when the start's cost is not finite.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ev: &'e mut Evaluator<'b, B>,
        globals: &'g Globals<'g, B::Model>,
        mut states: Vec<B::State>,
        beta: Vec<f64>,
        mut rows: Vec<RowOf<B>>,
        settings: Settings,
        mut history: Vec<DVector<f64>>,
        iterations: usize,
    ) -> Option<Self> {
        let n = beta.len();
        debug_assert_eq!(n, globals.dim());
        globals.apply(&beta, &mut rows);
        let blocks = ev.blocks();
        let mut counts = vec![0u32; rows.len()];
        for st in &states {
            for &i in blocks.sensors(st) {
                counts[i as usize] += 1;
            }
        }
        let v = globals.constant_diagonal(&counts, &rows);
        ev.flags = Default::default();
        ev.settle_all(&mut states, &rows, true);
        let (mut s_cur, mut rhs_cur, mut gb) = (vec![0.0; n * n], vec![0.0; n], vec![0.0; n]);
        let mut cost = ev.sum(&mut s_cur, &mut rhs_cur, &mut gb, true).cost;
        let has_prior = globals.has_prior(&beta);
        let mut prior_h = vec![0.0; if has_prior { n * n } else { 0 }];
        if has_prior {
            cost += globals.prior(&beta, &mut gb, &mut prior_h).unwrap_or(0.0);
        }
        if !cost.is_finite() {
            return None;
        }
        if history.is_empty() {
            history.reserve(settings.max_iterations.min(32) + 1);
            history.push(DVector::from_column_slice(&beta));
        }
        Some(Solver {
            trial: states.clone(),
            cur: states,
            n,
            v,
            has_prior,
            prior_h_trial: prior_h.clone(),
            prior_h,
            beta_trial: vec![0.0; n],
            rows_trial: rows.clone(),
            beta,
            rows,
            s_cur,
            rhs_cur,
            s_trial: vec![0.0; n * n],
            rhs_trial: vec![0.0; n],
            gb,
            gb_trial: vec![0.0; n],
            gb_scratch: vec![0.0; n],
            s_fisher: vec![0.0; n * n],
            dbeta: DVector::zeros(n),
            system: DMatrix::zeros(n, n),
            diag: vec![0.0; n],
            fast: settings.fast,
            use_newton: true,
            cur_newton: false,
            fisher_cur: false,
            last_step: f64::INFINITY,
            lambda: settings.initial_damping,
            nu: 2.0,
            cost,
            accepted_in_row: 0,
            max_iterations: iterations + settings.max_iterations,
            iterations,
            history,
            settings,
            globals,
            ev,
        })
    }

    /// `V + s` (the reduced information) from an undamped reduced system `s`, plus the
    /// priors' half Hessian.
    fn information_of(&self, s_upper: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        let mut m = DMatrix::from_fn(n, n, |i, j| s_upper[i.min(j) * n + i.max(j)]);
        for i in 0..n {
            m[(i, i)] += self.v[i];
        }
        if self.has_prior {
            m += DMatrix::from_row_slice(n, n, &self.prior_h);
        }
        m
    }

    /// Adds the priors at the trial point to its cost and gradient.
    fn add_prior_trial(&mut self, cost: &mut f64) {
        if self.has_prior {
            self.prior_h_trial.fill(0.0);
            *cost += self
                .globals
                .prior(
                    &self.beta_trial,
                    &mut self.gb_trial,
                    &mut self.prior_h_trial,
                )
                .unwrap_or(0.0);
        }
    }

    /// The priors' half Hessian added to `system` (no-op without a prior).
    fn add_prior_system(&mut self) {
        if self.has_prior {
            let n = self.n;
            for i in 0..n {
                for j in 0..n {
                    self.system[(i, j)] += self.prior_h[i * n + j];
                }
            }
        }
    }

    /// The reduced information at the current point (before any iteration: at the start).
    pub fn information(&self) -> DMatrix<f64> {
        self.information_of(&self.s_cur)
    }

    /// Iterates until a [`Termination`] and returns the solution.
    pub fn run(mut self) -> Solution<B::State> {
        let termination = loop {
            if self.iterations >= self.max_iterations {
                break Termination::MaxIterations;
            }
            if let Some(t) = self.next_iter() {
                break t;
            }
        };
        let information = self.fisher_information();
        Solution {
            beta: self.beta,
            cost: self.cost,
            termination,
            iterations: self.iterations,
            history: self.history,
            information,
            states: self.cur,
        }
    }

    /// One trial step; `Some` when the iteration ends.
    pub fn next_iter(&mut self) -> Option<Termination> {
        self.iterations += 1;
        self.form_system();
        if !self.solve_system() {
            self.fast = false;
            self.lambda *= self.nu;
            self.nu *= 2.0;
            self.history.push(DVector::from_column_slice(&self.beta));
            return (self.lambda > MAX_DAMPING).then_some(Termination::Stalled);
        }
        let step = self.globals.scaled_step(self.dbeta.as_slice());
        let tolerance = self.globals.scaled_tolerance();
        let within = self.globals.within_tolerance(self.dbeta.as_slice());
        // The step from the current point estimates its error: when it is within the
        // tolerance (and nearly undamped) the current point is the estimate, and the
        // step is not taken.
        if self.lambda <= CONVERGENCE_MAX_DAMPING && within {
            self.iterations -= 1;
            return Some(Termination::Converged);
        }
        for i in 0..self.n {
            self.beta_trial[i] = self.beta[i] + self.dbeta[i];
        }
        self.globals.apply(&self.beta_trial, &mut self.rows_trial);
        let newton = self.use_newton && self.fast && step <= NEWTON_MAX_STEP_RAD;
        self.ev.flags.newton = newton;
        self.ev.flags.project = step <= PROJECT_MAX_STEP_RAD;
        // With Newton's quadratic convergence the next step is about `s_k (s_k / s_{k−1})²`:
        // when that is near the tolerance this trial is likely the last, and it forms the
        // Fisher information as well (a wrong guess costs only that extra work).
        self.ev.flags.fisher =
            newton && step * (step / self.last_step).powi(2) <= FISHER_GUESS * tolerance;
        // In the fast mode `cur` was formed by a reducing pass (the start or an accepted
        // fast trial), which stored what the undamped back-substitution needs.
        let trial = Trial {
            dbeta: self.dbeta.as_slice(),
            rows: &self.rows_trial,
            lambda: if self.fast { 0.0 } else { self.lambda },
            reduce: self.fast,
            stored: self.fast,
        };
        self.ev.trial_all(&mut self.cur, &mut self.trial, &trial);
        let totals = self.ev.sum(
            &mut self.s_trial,
            &mut self.rhs_trial,
            &mut self.gb_trial,
            self.fast,
        );
        let mut pred = totals.pred;
        for i in 0..self.n {
            pred += self.dbeta[i] * self.gb[i]
                + self.lambda * self.diag[i] * self.dbeta[i] * self.dbeta[i];
        }
        let mut cost_trial = totals.cost;
        self.add_prior_trial(&mut cost_trial);
        // Near the optimum a Gauss–Newton step changes the cost by less than the cost's own
        // rounding: such a step is accepted when the cost stays within rounding.
        let floor = COST_ROUNDING * self.cost;
        let within_rounding = pred <= 10.0 * floor && cost_trial <= self.cost + floor;
        let accepted = cost_trial.is_finite() && (cost_trial < self.cost || within_rounding);
        let termination = if accepted {
            self.accept(cost_trial, pred, step, within)
        } else {
            self.reject(within)
        };
        self.history.push(DVector::from_column_slice(&self.beta));
        termination
    }

    /// The damped reduced system `(A + λD)` restricted to β, into `system` and `dbeta`.
    fn form_system(&mut self) {
        let n = self.n;
        let lambda = self.lambda;
        if self.fast {
            // Damping on the biases only: D = diag of the reduced matrix.
            for i in 0..n {
                for j in 0..n {
                    self.system[(i, j)] = self.s_cur[i.min(j) * n + i.max(j)];
                }
                self.system[(i, i)] += self.v[i];
                self.diag[i] = self.system[(i, i)];
                self.system[(i, i)] *= 1.0 + lambda;
                self.dbeta[i] = self.rhs_cur[i] + self.gb[i];
            }
            if self.has_prior {
                // Damped with the rest of the bias block's diagonal.
                for i in 0..n {
                    self.diag[i] += self.prior_h[i * n + i];
                    self.system[(i, i)] += lambda * self.prior_h[i * n + i];
                }
                self.add_prior_system();
            }
        } else {
            // Marquardt damping of every block: D = diag(A).
            self.ev.reduce_damped_all(&mut self.cur, lambda);
            self.ev.sum(
                &mut self.s_trial,
                &mut self.rhs_trial,
                &mut self.gb_scratch,
                true,
            );
            for i in 0..n {
                for j in 0..n {
                    self.system[(i, j)] = self.s_trial[i.min(j) * n + i.max(j)];
                }
                self.diag[i] = self.v[i];
                self.system[(i, i)] += self.v[i] * (1.0 + lambda);
                self.dbeta[i] = self.rhs_trial[i] + self.gb[i];
            }
            self.add_prior_system();
        }
    }

    /// Solves `system · Δβ = dbeta` in place by Cholesky; false when the system is not
    /// positive definite or the step is not finite.
    fn solve_system(&mut self) -> bool {
        let system = std::mem::replace(&mut self.system, DMatrix::zeros(0, 0));
        match Cholesky::<f64, Dyn>::new(system) {
            Some(ch) => {
                ch.solve_mut(&mut self.dbeta);
                self.system = ch.unpack();
                self.dbeta.iter().all(|d| d.is_finite())
            }
            None => {
                self.system = DMatrix::zeros(self.n, self.n);
                false
            }
        }
    }

    /// Takes the trial point; `Some(Converged)` when the step was small enough (`within`
    /// the tolerances).
    fn accept(
        &mut self,
        cost_trial: f64,
        pred: f64,
        step: f64,
        within: bool,
    ) -> Option<Termination> {
        let gain = self.cost - cost_trial;
        let rho = if pred > 0.0 && gain > 0.0 {
            gain / pred
        } else {
            1.0
        };
        let lambda_used = self.lambda;
        std::mem::swap(&mut self.cur, &mut self.trial);
        std::mem::swap(&mut self.beta, &mut self.beta_trial);
        std::mem::swap(&mut self.rows, &mut self.rows_trial);
        std::mem::swap(&mut self.gb, &mut self.gb_trial);
        std::mem::swap(&mut self.prior_h, &mut self.prior_h_trial);
        if self.fast {
            std::mem::swap(&mut self.s_cur, &mut self.s_trial);
            std::mem::swap(&mut self.rhs_cur, &mut self.rhs_trial);
        }
        self.fisher_cur = self.ev.flags.fisher;
        if self.fisher_cur {
            self.ev.sum_fisher(&mut self.s_fisher);
        }
        self.last_step = step;
        self.cur_newton = self.ev.flags.newton;
        let old = self.cost;
        self.cost = cost_trial;
        self.lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
        self.lambda = self.lambda.max(1e-15);
        self.nu = 2.0;
        self.accepted_in_row += 1;
        // Back to the fast mode once damping every block has made steady progress: the
        // overshooting that forced it (a few blocks far from their linear regime, as a unit
        // next to a sensor) is usually over after a few steps, and the fast mode's Newton
        // blocks then converge quadratically.
        if !self.fast
            && self.settings.fast
            && self.accepted_in_row >= RETURN_AFTER
            && self.lambda <= CONVERGENCE_MAX_DAMPING
        {
            self.fast = true;
            self.use_newton = true;
            self.ev.flags = Flags::default();
            self.ev.settle_all(&mut self.cur, &self.rows, true);
            self.ev
                .sum(&mut self.s_cur, &mut self.rhs_cur, &mut self.gb, true);
            if self.has_prior {
                self.prior_h.fill(0.0);
                self.globals
                    .prior(&self.beta, &mut self.gb, &mut self.prior_h);
            }
            self.cur_newton = false;
            self.fisher_cur = false;
        }
        (lambda_used <= CONVERGENCE_MAX_DAMPING
            && (within || (gain > 0.0 && gain <= self.settings.cost_tolerance * old)))
            .then_some(Termination::Converged)
    }

    /// Keeps the current point and damps more; from now on every block is damped and
    /// Gauss–Newton blocks are used. `Some` when the step was already `within` the
    /// tolerances (converged) or the damping has run out (stalled).
    fn reject(&mut self, within: bool) -> Option<Termination> {
        let converged = within;
        self.accepted_in_row = 0;
        self.fast = false;
        self.fisher_cur = false;
        self.use_newton = false;
        self.ev.flags = Default::default();
        if self.cur_newton {
            self.ev.settle_all(&mut self.cur, &self.rows, false);
            self.cur_newton = false;
        }
        self.lambda *= self.nu;
        self.nu *= 2.0;
        if self.lambda > MAX_DAMPING && !converged {
            return Some(Termination::Stalled);
        }
        converged.then_some(Termination::Converged)
    }

    /// The Gauss–Newton (Fisher) reduced information at the current point: formed by the
    /// last trial when it was predicted to be the last, or by the last evaluation if it used
    /// Gauss–Newton blocks in the fast mode, else by one more pass.
    fn fisher_information(&mut self) -> DMatrix<f64> {
        if self.fisher_cur {
            self.s_cur.copy_from_slice(&self.s_fisher);
        } else if self.cur_newton || !self.fast {
            self.ev.information_all(&mut self.cur);
            self.ev.sum(
                &mut self.s_cur,
                &mut self.rhs_cur,
                &mut self.gb_scratch,
                true,
            );
        }
        self.information_of(&self.s_cur)
    }
}

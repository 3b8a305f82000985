//! The near-constant-velocity track (math.md §11): a state `(x, vx, y, vy)` per time of the
//! target, the white-noise-acceleration prior between consecutive states, and the O(T)
//! elimination of the block-tridiagonal target system by a forward block-Cholesky
//! (information-filter) pass and a backward substitution.
//!
//! Per time `k` the forward pass forms
//!
//! ```text
//! U_kk = Σ w J_kᵀ J_k + Q_{k−1}⁻¹ + F_kᵀ Q_k⁻¹ F_k      B_k = U_{k,k−1} = −Q_{k−1}⁻¹ F_{k−1}
//! X_k = B_k L_{k−1}⁻ᵀ,   L_k L_kᵀ = U_kk − X_k X_kᵀ
//! y_k = L_k⁻¹ (g_k − X_k y_{k−1}),   Y_k = L_k⁻¹ (C_k − X_k Y_{k−1})   (4×n_g)
//! reduced matrix −= Y_kᵀ Y_k,   reduced rhs −= Y_kᵀ y_k
//! ```
//!
//! and stores `L_k`, `X_k`, `y_k` (not `Y_k`: the trial recomputes `Y Δβ = L⁻¹ (C Δβ)` by
//! the same recursion, which costs a few flops per time instead of `4·n_g` doubles of
//! memory). The trial's backward pass is `Δs_k = L_k⁻ᵀ (z_k − X_{k+1}ᵀ Δs_{k+1})` with
//! `z_k = y_k − (Y Δβ)_k`, and its predicted reduction `Δsᵀ g = Σ z_kᵀ y_k`.
//!
//! **Merged times.** The prior's information over a step `Δ` grows as `12/(qΔ³)`; next to
//! the bearings' information `I = w/ρ²` it makes the elimination lose `log10(12/(qΔ³I))`
//! digits (`U_kk − X_k X_kᵀ` is a difference of such terms). Rows closer in time than the
//! merge window `W = (12 / (q R I))^{1/3}` of the state's first unit (`I` its largest
//! bearing information, [`MERGE_RATIO`] `= R`) therefore share one state: a row at `t_k + τ` (`0 ≤ τ < W`) sees `p_k + τ v_k` (Jacobian
//! `[H_x, τ H_x, H_y, τ H_y]`). The process noise neglected over `τ`, `q τ³/3`, is
//! `12/(3R)` = 4e-8 of the variance of a single bearing's position, `1/I`: nothing.
//! Without close times (the paper: Δ = 1, q = 1) no state is merged. Near the optimum the
//! states whose rows are all at the state's time use the exact Hessian's position block
//! (Newton, where safely positive definite, as for a unit); merged states keep
//! Gauss–Newton's.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use crate::geometry::Point;
use crate::measurement_model::AzimuthRow;
use crate::nuisance::block::{Flags, Sums, Trial};
use crate::nuisance::mat4::{M4, V4, ZERO4, cholesky, dot, solve_lower, solve_lower_t};
use crate::nuisance::track::{
    NEWTON_MIN_DETERMINANT, NO_OFFSET, TargetTrack, TrackState, TrackWork, Tracks, bearing,
};

/// The largest ratio `R` of the prior's information over a step, `12/(qΔ³)`, to the
/// largest bearing information `w/ρ²` of a target: closer times share a state (see the
/// module docs). It keeps the elimination's cancellation to 8 digits of 16.
pub const MERGE_RATIO: f64 = 1e8;

/// The merge window `W = (12 / (q R I))^{1/3}` of a unit whose largest bearing
/// information is `i` (rad⁻²/length²).
pub(crate) fn merge_window(q: f64, i: f64) -> f64 {
    if i > 0.0 && i.is_finite() {
        (12.0 / (q * MERGE_RATIO * i)).cbrt()
    } else {
        0.0
    }
}

/// Groups units of the given (ascending) times into states: a state is a unit and every
/// later unit within that first unit's window `windows[k]` of it (not chained). Returns
/// the first unit of each state (offset by `first`) and the end, and the state times.
pub(crate) fn group_states(times: &[f64], first: usize, windows: &[f64]) -> (Vec<u32>, Vec<f64>) {
    let mut starts = Vec::new();
    let mut stimes = Vec::new();
    let mut k = 0;
    while k < times.len() {
        starts.push((first + k) as u32);
        stimes.push(times[k]);
        let (t0, w) = (times[k], windows.get(k).copied().unwrap_or(0.0));
        k += 1;
        while k < times.len() && times[k] - t0 < w {
            k += 1;
        }
    }
    starts.push((first + times.len()) as u32);
    (starts, stimes)
}

/// The factors and scratch of one target's elimination (sized for the largest NCV target
/// of a chunk; a chunk is one target).
pub(crate) struct NcvWork {
    /// `L_k`, the Cholesky factor of the eliminated diagonal block.
    l: Vec<M4>,
    /// `X_k = L_{k,k−1}`.
    x: Vec<M4>,
    /// `y_k`, then `z_k` during a trial.
    y: Vec<V4>,
    /// The undamped diagonal of `U_kk` of a damped factorisation.
    dg: Vec<V4>,
    /// `Y_{k−1}` and `Y_k`, one 4-vector per global unknown.
    y_prev: Vec<V4>,
    y_cur: Vec<V4>,
}

impl NcvWork {
    /// Buffers for `times` states and `ng` global unknowns.
    pub fn new(times: usize, ng: usize) -> Self {
        NcvWork {
            l: vec![ZERO4; times],
            x: vec![ZERO4; times],
            y: vec![[0.0; 4]; times],
            dg: Vec::new(),
            y_prev: vec![[0.0; 4]; if times > 0 { ng } else { 0 }],
            y_cur: vec![[0.0; 4]; if times > 0 { ng } else { 0 }],
        }
    }
}

/// The prior's per-axis 2×2 blocks for a time step `Δ`: `Q⁻¹`, `FᵀQ⁻¹F` and `Q⁻¹F`, each
/// `[m00, m01, m10, m11]`, written exactly (no cancellation).
#[inline(always)]
pub(crate) fn prior_blocks(q: f64, d: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (i1, i2, i3) = (1.0 / (q * d), 1.0 / (q * d * d), 1.0 / (q * d * d * d));
    (
        [12.0 * i3, -6.0 * i2, -6.0 * i2, 4.0 * i1],
        [12.0 * i3, 6.0 * i2, 6.0 * i2, 4.0 * i1],
        [12.0 * i3, 6.0 * i2, -6.0 * i2, -2.0 * i1],
    )
}

/// Adds a per-axis 2×2 block `m` (times `f`) to both axes of `u`.
#[inline(always)]
fn add_axes(u: &mut M4, m: &[f64; 4], f: f64) {
    for base in [0, 2] {
        u[base][base] += f * m[0];
        u[base][base + 1] += f * m[1];
        u[base + 1][base] += f * m[2];
        u[base + 1][base + 1] += f * m[3];
    }
}

/// `e = s' − F s` per axis for step `Δ`.
#[inline(always)]
fn innovation(s: &V4, s1: &V4, d: f64) -> V4 {
    [
        s1[0] - s[0] - d * s[1],
        s1[1] - s[1],
        s1[2] - s[2] - d * s[3],
        s1[3] - s[3],
    ]
}

/// `M e` per axis.
#[inline(always)]
fn axes_mul(m: &[f64; 4], e: &V4) -> V4 {
    [
        m[0] * e[0] + m[1] * e[1],
        m[2] * e[0] + m[3] * e[1],
        m[0] * e[2] + m[1] * e[3],
        m[2] * e[2] + m[3] * e[3],
    ]
}

/// What a forward pass does.
#[derive(Clone, Copy)]
struct Pass {
    /// Residuals and gradient (false: the information only).
    residuals: bool,
    /// Newton blocks where safe (states whose rows are all at the state's time).
    newton: bool,
    /// Marquardt damping of `U_kk`'s diagonal.
    lambda: f64,
    /// Keep `L`, `X`, `y` in the work buffers.
    store: bool,
}

impl Tracks<'_> {
    /// The forward elimination of NCV target `st` (see the module docs): adds
    /// `−Σ Y_kᵀ Y_k` into `s` and, with residuals, `−Σ Y_kᵀ y_k` into `rhs`, the cost
    /// (bearings and prior) and `g_β` into `cg`. False when a block is not positive
    /// definite.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn forward<const F: bool>(
        &self,
        st: &TrackState,
        q: f64,
        pass: Pass,
        work: &mut NcvWork,
        s: &mut [f64],
        mut rhs: Option<&mut [f64]>,
        mut cg: Option<(&mut f64, &mut [f64])>,
        mut y_all: Option<&mut Vec<V4>>,
    ) -> bool {
        let ng = self.ng;
        let tr: &TargetTrack = &self.targets[st.target as usize];
        let t_count = tr.n_states();
        let NcvWork {
            l: ls,
            x: xs,
            y: ys,
            dg,
            y_prev,
            y_cur,
        } = work;
        if pass.lambda > 0.0 && dg.len() < t_count {
            dg.resize(t_count, [0.0; 4]);
        }
        let mut l_prev = ZERO4;
        let mut yv_prev: V4 = [0.0; 4];
        let mut cost = 0.0;
        for k in 0..t_count {
            let sk = st.s[k];
            let tk = tr.state_time[k];
            // The rows of state k.
            let mut u = ZERO4;
            let mut g: V4 = [0.0; 4];
            let (mut q00, mut q01, mut all_at_state) = (0.0, 0.0, true);
            y_cur.iter_mut().for_each(|c| *c = [0.0; 4]);
            for unit in tr.state_units(k) {
                let tau = self.times[unit] - tk;
                let (px, py) = (sk[0] + tau * sk[1], sk[2] + tau * sk[3]);
                for row in self.rows_of(unit) {
                    let i = self.sensors[row] as usize;
                    let si = self.stations[row] as usize;
                    let w = self.table.w[si];
                    let (r, hx, hy) = if pass.residuals {
                        bearing::<F>(&self.table, si, self.trig[row], st.rot[i], px, py)
                    } else {
                        let (hx, hy) = self.table.jacobian_at(si, px, py);
                        (0.0, hx, hy)
                    };
                    let jac = [hx, tau * hx, hy, tau * hy];
                    for a in 0..4 {
                        let wa = w * jac[a];
                        for b in a..4 {
                            u[a][b] += wa * jac[b];
                        }
                        y_cur[i][a] += wa;
                    }
                    let da = self.offset_column(i, w, (hx, hy), (sk[1], sk[3]), &jac, y_cur, s);
                    if pass.residuals {
                        let wr = w * r;
                        cost += wr * r;
                        for a in 0..4 {
                            g[a] += wr * jac[a];
                        }
                        if let Some((_, gb)) = cg.as_mut() {
                            gb[i] += wr;
                            if da != 0.0 {
                                gb[self.n + self.offset_of[i] as usize] += wr * da;
                            }
                        }
                        if pass.newton {
                            all_at_state &= tau == 0.0;
                            q00 += wr * 2.0 * hx * hy;
                            q01 += wr * (hy * hy - hx * hx);
                        }
                    }
                }
            }
            if pass.newton && all_at_state {
                // The exact Hessian's position block U − Q (θ = atan2(Δx, Δy), q11 = −q00),
                // when it stays safely positive definite, as for a unit (per_unit/position.rs).
                let (a, b, c) = (u[0][0], u[0][2], u[2][2]);
                let (an, bn, cn) = (a - q00, b - q01, c + q00);
                if an > 0.0 && an * cn - bn * bn > NEWTON_MIN_DETERMINANT * (a * c - b * b) {
                    (u[0][0], u[0][2], u[2][2]) = (an, bn, cn);
                }
            }
            for a in 0..4 {
                for b in 0..a {
                    u[a][b] = u[b][a];
                }
            }
            // The prior on both sides.
            let mut bk = ZERO4;
            if k > 0 {
                let d = tk - tr.state_time[k - 1];
                let (qi, _, qif) = prior_blocks(q, d);
                add_axes(&mut u, &qi, 1.0);
                add_axes(&mut bk, &qif, -1.0);
                if pass.residuals {
                    let e = innovation(&st.s[k - 1], &sk, d);
                    let w = axes_mul(&qi, &e);
                    cost += dot(&e, &w);
                    for a in 0..4 {
                        g[a] -= w[a];
                    }
                }
            }
            if k + 1 < t_count {
                let d = tr.state_time[k + 1] - tk;
                let (qi, ftqf, _) = prior_blocks(q, d);
                add_axes(&mut u, &ftqf, 1.0);
                if pass.residuals {
                    let e = innovation(&sk, &st.s[k + 1], d);
                    let w = axes_mul(&qi, &e);
                    // Fᵀ w per axis: (w0, Δ w0 + w1).
                    g[0] += w[0];
                    g[1] += d * w[0] + w[1];
                    g[2] += w[2];
                    g[3] += d * w[2] + w[3];
                }
            }
            if pass.lambda > 0.0 {
                for a in 0..4 {
                    dg[k][a] = u[a][a];
                    u[a][a] *= 1.0 + pass.lambda;
                }
            }
            // X_k = B_k L_{k−1}⁻ᵀ (row by row), D = U − X Xᵀ.
            let mut x = ZERO4;
            if k > 0 {
                for r in 0..4 {
                    x[r] = solve_lower(&l_prev, &bk[r]);
                }
                for a in 0..4 {
                    for b in 0..=a {
                        u[a][b] -= dot(&x[a], &x[b]);
                    }
                }
            }
            let Some(lk) = cholesky(&u) else {
                return false;
            };
            let yv = if pass.residuals {
                let mut gt = g;
                if k > 0 {
                    for a in 0..4 {
                        gt[a] -= dot(&x[a], &yv_prev);
                    }
                }
                solve_lower(&lk, &gt)
            } else {
                [0.0; 4]
            };
            // Y_k = L_k⁻¹ (C_k − X_k Y_{k−1}).
            for a in 0..ng {
                let mut c = y_cur[a];
                if k > 0 {
                    let p = y_prev[a];
                    if p != [0.0; 4] {
                        for r in 0..4 {
                            c[r] -= dot(&x[r], &p);
                        }
                    }
                }
                y_cur[a] = if c == [0.0; 4] {
                    c
                } else {
                    solve_lower(&lk, &c)
                };
            }
            for a in 0..ng {
                let ya = y_cur[a];
                if ya == [0.0; 4] {
                    continue;
                }
                for b in a..ng {
                    s[a * ng + b] -= dot(&ya, &y_cur[b]);
                }
                if let Some(rhs) = rhs.as_mut() {
                    rhs[a] -= dot(&ya, &yv);
                }
            }
            if let Some(v) = y_all.as_mut() {
                v.extend_from_slice(y_cur);
            }
            if pass.store {
                ls[k] = lk;
                xs[k] = x;
                ys[k] = yv;
            }
            std::mem::swap(y_prev, y_cur);
            l_prev = lk;
            yv_prev = yv;
        }
        if let Some((c, _)) = cg {
            *c += cost;
        }
        true
    }

    /// A clock offset's column for a row of sensor `i` with weight `w`, Jacobian `h` and
    /// state velocity `v` (the score test's information, `ml/motion/score.rs`; the NCV
    /// estimate has none): `∂h/∂δ = −H·v` into `y` (with the row's state Jacobian `jac`)
    /// and the direct terms of `s`; returns `∂h/∂δ` (0 for a sensor without an offset).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn offset_column(
        &self,
        i: usize,
        w: f64,
        h: (f64, f64),
        v: (f64, f64),
        jac: &V4,
        y: &mut [V4],
        s: &mut [f64],
    ) -> f64 {
        let o = self.offset_of[i];
        if o == NO_OFFSET {
            return 0.0;
        }
        let (o, da) = (self.n + o as usize, -(h.0 * v.0 + h.1 * v.1));
        for a in 0..4 {
            y[o][a] += w * da * jac[a];
        }
        s[i * self.ng + o] += w * da;
        s[o * self.ng + o] += w * da * da;
        da
    }

    /// [`NuisanceBlocks::settle`](crate::nuisance::block::NuisanceBlocks::settle) of an NCV target.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn settle_ncv<const F: bool>(
        &self,
        st: &mut TrackState,
        q: f64,
        rows: &[AzimuthRow],
        flags: Flags,
        reduce: bool,
        work: &mut TrackWork,
        sums: &mut Sums,
    ) {
        for i in 0..self.n {
            st.rot[i] = (rows[i].cb, rows[i].sb);
        }
        if !reduce {
            sums.cost += self.cost_ncv::<F>(st, q, &mut sums.gb);
            return;
        }
        let newton = flags.newton && self.newton;
        let pass = Pass {
            residuals: true,
            newton,
            lambda: 0.0,
            store: true,
        };
        let Sums {
            cost,
            s,
            rhs,
            gb,
            fisher,
            ..
        } = sums;
        if !self.forward::<F>(
            st,
            q,
            pass,
            &mut work.ncv,
            s,
            Some(rhs),
            Some((cost, gb)),
            None,
        ) {
            *cost = f64::INFINITY;
            return;
        }
        if flags.fisher {
            if newton {
                let gn = Pass {
                    residuals: false,
                    newton: false,
                    lambda: 0.0,
                    store: false,
                };
                if !self.forward::<F>(st, q, gn, &mut work.ncv, fisher, None, None, None) {
                    *cost = f64::INFINITY;
                }
            } else {
                // The step's block is the Gauss–Newton one: its reduction is the Fisher
                // information (a chunk is one target, so `s` holds this target's alone).
                for (f, v) in fisher.iter_mut().zip(s.iter()) {
                    *f += v;
                }
            }
        }
    }

    /// The cost (bearings and prior) of an NCV target and its `g_β`, without elimination.
    #[inline(always)]
    fn cost_ncv<const F: bool>(&self, st: &TrackState, q: f64, gb: &mut [f64]) -> f64 {
        let tr = &self.targets[st.target as usize];
        let mut cost = 0.0;
        for k in 0..tr.n_states() {
            let sk = st.s[k];
            let tk = tr.state_time[k];
            for unit in tr.state_units(k) {
                let tau = self.times[unit] - tk;
                let (px, py) = (sk[0] + tau * sk[1], sk[2] + tau * sk[3]);
                for row in self.rows_of(unit) {
                    let i = self.sensors[row] as usize;
                    let si = self.stations[row] as usize;
                    let (r, _, _) =
                        bearing::<F>(&self.table, si, self.trig[row], st.rot[i], px, py);
                    let wr = self.table.w[si] * r;
                    cost += wr * r;
                    gb[i] += wr;
                }
            }
            if k > 0 {
                let d = tk - tr.state_time[k - 1];
                let (qi, _, _) = prior_blocks(q, d);
                let e = innovation(&st.s[k - 1], &sk, d);
                cost += dot(&e, &axes_mul(&qi, &e));
            }
        }
        cost
    }

    /// The NCV trial step: the states of `out` from `st` and the bias step (forward
    /// recursion of `C Δβ`, backward substitution); adds the predicted reduction. False
    /// when no factorisation is at hand.
    #[inline(always)]
    pub(crate) fn step_ncv(
        &self,
        st: &TrackState,
        _q: f64,
        trial: &Trial<'_, AzimuthRow>,
        out: &mut TrackState,
        work: &mut TrackWork,
        sums: &mut Sums,
    ) -> bool {
        let tr = &self.targets[st.target as usize];
        let t_count = tr.n_states();
        let w = &mut work.ncv;
        let mut u_prev: V4 = [0.0; 4];
        let mut pred = 0.0;
        for k in 0..t_count {
            let sk = st.s[k];
            let tk = tr.state_time[k];
            let mut c: V4 = [0.0; 4];
            for unit in tr.state_units(k) {
                let tau = self.times[unit] - tk;
                let (px, py) = (sk[0] + tau * sk[1], sk[2] + tau * sk[3]);
                for row in self.rows_of(unit) {
                    let i = self.sensors[row] as usize;
                    let si = self.stations[row] as usize;
                    let (hx, hy) = self.table.jacobian_at(si, px, py);
                    let wd = self.table.w[si] * trial.dbeta[i];
                    c[0] += wd * hx;
                    c[1] += wd * tau * hx;
                    c[2] += wd * hy;
                    c[3] += wd * tau * hy;
                }
            }
            if k > 0 {
                for a in 0..4 {
                    c[a] -= dot(&w.x[k][a], &u_prev);
                }
            }
            let u = solve_lower(&w.l[k], &c);
            let y = w.y[k];
            let z = [y[0] - u[0], y[1] - u[1], y[2] - u[2], y[3] - u[3]];
            pred += dot(&z, &y);
            w.y[k] = z;
            u_prev = u;
        }
        out.s.resize(t_count, [0.0; 4]);
        let mut ds_next: V4 = [0.0; 4];
        for k in (0..t_count).rev() {
            let mut b = w.y[k];
            if k + 1 < t_count {
                // b −= X_{k+1}ᵀ Δs_{k+1}.
                let x1 = &w.x[k + 1];
                for a in 0..4 {
                    b[a] -= x1[0][a] * ds_next[0]
                        + x1[1][a] * ds_next[1]
                        + x1[2][a] * ds_next[2]
                        + x1[3][a] * ds_next[3];
                }
            }
            let ds = solve_lower_t(&w.l[k], &b);
            if trial.lambda > 0.0 && !trial.stored {
                for a in 0..4 {
                    pred += trial.lambda * w.dg[k][a] * ds[a] * ds[a];
                }
            }
            let s = st.s[k];
            out.s[k] = [s[0] + ds[0], s[1] + ds[1], s[2] + ds[2], s[3] + ds[3]];
            ds_next = ds;
        }
        sums.pred += pred;
        true
    }

    /// The damped elimination of an NCV target at its stored point.
    pub(crate) fn reduce_damped_ncv(
        &self,
        st: &TrackState,
        q: f64,
        lambda: f64,
        work: &mut TrackWork,
        sums: &mut Sums,
    ) {
        let pass = Pass {
            residuals: true,
            newton: false,
            lambda,
            store: true,
        };
        let mut scratch = 0.0;
        let Sums { s, rhs, gb, .. } = sums;
        // g_β of this pass is not used (the solver sums it into scratch).
        if !self.forward::<false>(
            st,
            q,
            pass,
            &mut work.ncv,
            s,
            Some(rhs),
            Some((&mut scratch, gb)),
            None,
        ) {
            sums.cost = f64::INFINITY;
        }
    }

    /// The Gauss–Newton factors of an NCV target at `st`: `L_k`, `X_k` in `work` and every
    /// `Y_k` (4-vectors per global unknown, time-major) returned; `None` when not
    /// positive definite.
    pub(crate) fn factors_ncv(
        &self,
        st: &TrackState,
        q: f64,
        work: &mut TrackWork,
    ) -> Option<Vec<V4>> {
        let pass = Pass {
            residuals: false,
            newton: false,
            lambda: 0.0,
            store: true,
        };
        let mut s = vec![0.0; self.ng * self.ng];
        let mut y = Vec::with_capacity(self.targets[st.target as usize].n_states() * self.ng);
        self.forward::<false>(st, q, pass, &mut work.ncv, &mut s, None, None, Some(&mut y))
            .then_some(y)
    }

    /// `(L_k, X_k)` of the last stored factorisation.
    pub(crate) fn factor_at(work: &TrackWork, k: usize) -> (&M4, &M4) {
        (&work.ncv.l[k], &work.ncv.x[k])
    }

    /// The Gauss–Newton information of an NCV target (with the prior) into `s`.
    pub(crate) fn information_ncv(
        &self,
        st: &TrackState,
        q: f64,
        work: &mut TrackWork,
        s: &mut [f64],
    ) {
        let pass = Pass {
            residuals: false,
            newton: false,
            lambda: 0.0,
            store: false,
        };
        self.forward::<false>(st, q, pass, &mut work.ncv, s, None, None, None);
    }
}

/// The squared range of station `st` (a row of the table) from `(x, y)` (at least 1e-12),
/// in the frame (for a geodetic field the frame's distance, which weights and merge windows
/// need only roughly).
pub(crate) fn range2(tracks: &Tracks<'_>, st: usize, x: f64, y: f64) -> f64 {
    ((x - tracks.table.x[st]).powi(2) + (y - tracks.table.y[st]).powi(2)).max(1e-12)
}

/// Groups NCV target `j`'s units into states by the merge window of each state's first
/// unit, from its largest bearing information at the positions `pos(unit)` (see
/// `ncv.rs`).
pub(crate) fn merge_ncv_states(
    tracks: &mut Tracks<'_>,
    j: usize,
    q: f64,
    pos: &dyn Fn(usize) -> Point,
) {
    let units = tracks.targets[j].units.clone();
    let windows: Vec<f64> = units
        .clone()
        .map(|unit| {
            let p = pos(unit);
            let i_max = tracks
                .rows_of(unit)
                .map(|row| {
                    let si = tracks.stations[row] as usize;
                    tracks.table.w[si] / range2(tracks, si, p.x, p.y)
                })
                .fold(0.0, f64::max);
            merge_window(q, i_max)
        })
        .collect();
    let (first, times) = group_states(&tracks.times[units.clone()], units.start, &windows);
    let tr = &mut tracks.targets[j];
    tr.state_first = first;
    tr.state_time = times;
}

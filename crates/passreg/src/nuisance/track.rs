//! A target's track as a nuisance block (math.md §11): the four constant-velocity unknowns
//! of a target (`cv`), its states at its measurement times (`ncv`, in `ncv.rs`), or
//! nothing at all for a target whose positions are known. One block is one target.
//!
//! The global unknowns the solver steps are the biases and, with clock offsets, the
//! offsets of the sensors other than the reference: `(β_0 … β_{n−1}, δ_…)`. A row of sensor
//! `i` with offset index `o` depends on `δ_o` through `a = ∂h/∂δ = −H · v` (the target's
//! velocity at the row's true time). Besides its coupling `C` to the block's unknowns, a
//! row then adds the *direct* terms `w a` (at `β_i, δ_o`) and `w a²` (at `δ_o, δ_o`) to the
//! reduced matrix and `w r a` to the gradient of `δ_o`; the solver adds only the bias
//! diagonal `V` itself. The offsets at which a block was evaluated live in its state (the
//! solver's rows carry only the biases' sines and cosines), updated by every trial step.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use std::ops::Range;

use crate::information::SensorTable;
use crate::measurement_model::fma::mul_add;
use crate::measurement_model::{AzimuthRow, PlanarAzimuth};
use crate::nuisance::block::{Flags, NuisanceBlocks, Sums, Trial};
use crate::nuisance::mat4::{M4, V4, ZERO4, dot, inverse_spd, mul_vec};
use crate::nuisance::ncv::NcvWork;

/// No offset index: the sensor's clock is the reference (or offsets are not estimated).
pub(crate) const NO_OFFSET: u32 = u32::MAX;

/// Smallest `det(U − Q) / det(U)` (per 2×2 position block) for which a Newton block is used,
/// as for the per-unit position (`per_unit/position.rs`).
pub(crate) const NEWTON_MIN_DETERMINANT: f64 = 0.25;

/// How a target moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum TrackKind {
    /// Constant velocity: `(x0, vx, y0, vy)` at the reference time `t0`.
    Cv,
    /// Near-constant velocity with spectral density `q`: a state per time.
    Ncv {
        /// `q`, length²/time³.
        q: f64,
    },
    /// Positions known at every row's time ([`Tracks::known`]).
    Known,
    /// Positions known with an uncertainty ([`Tracks::known_std`]): a 2-D position per
    /// unit with the Gaussian prior `N(p_known, diag(std²))` (`known.rs`).
    KnownStd,
}

/// One target of the estimate.
#[derive(Clone, Debug)]
pub(crate) struct TargetTrack {
    /// How it moves.
    pub kind: TrackKind,
    /// Its units (one per distinct time), indices into the measurements.
    pub units: Range<usize>,
    /// CV reference time (the mean of its unit times), seconds.
    pub t0: f64,
    /// NCV: the first unit of each state, then the end of the units (`states + 1`
    /// entries); empty otherwise. A state holds the units within the merge window of its
    /// first unit (see `ncv.rs`).
    pub state_first: Vec<u32>,
    /// NCV: the time of each state (its first unit's), seconds.
    pub state_time: Vec<f64>,
}

impl TargetTrack {
    /// Number of NCV states.
    pub fn n_states(&self) -> usize {
        self.state_time.len()
    }

    /// The units of NCV state `k`.
    #[inline(always)]
    pub fn state_units(&self, k: usize) -> Range<usize> {
        self.state_first[k] as usize..self.state_first[k + 1] as usize
    }
}

/// The track blocks of one estimate: sensors, the measurements' units and rows, times.
///
/// A row's bias, clock offset and weight are its sensor's; its position is its station's
/// (math.md §19): `table` holds every station, indexed by [`Tracks::stations`], and the
/// measurement model (planar or geodetic, math.md §13) is the table's.
pub(crate) struct Tracks<'a> {
    /// Every station (the sensors first, then the moving sensors' other positions).
    pub table: SensorTable,
    /// Number of sensors (biases).
    pub n: usize,
    /// Number of global unknowns: `n` plus the number of estimated offsets.
    pub ng: usize,
    /// Offset index of every sensor ([`NO_OFFSET`] for none).
    pub offset_of: Vec<u32>,
    /// CSR offsets of the units.
    pub offsets: &'a [usize],
    /// Sensor of every row.
    pub sensors: &'a [u32],
    /// Station of every row (its row of `table`; the sensor when no sensor moves).
    pub stations: &'a [u32],
    /// `(sin z, cos z)` of every row.
    pub trig: Vec<(f64, f64)>,
    /// Time of every unit, seconds.
    pub times: Vec<f64>,
    /// For units of known targets: `(x, y, vx, vy)` of the known track at the unit's time
    /// (the velocity is the slope of the interpolated segment); empty arrays elsewhere.
    pub known: Vec<[f64; 4]>,
    /// For units of uncertain known targets: `(std_x, std_y)`; empty when there are none.
    pub known_std: Vec<[f64; 2]>,
    /// The targets (one block each).
    pub targets: Vec<TargetTrack>,
    /// Whether Newton blocks may be used (not with offsets, whose residuals are not linear).
    pub newton: bool,
}

/// The state of one target in the iteration.
#[derive(Clone, Debug, Default)]
pub(crate) struct TrackState {
    /// Index into [`Tracks::targets`].
    pub target: u32,
    /// CV: one state `(x0, vx, y0, vy)`; NCV: one per unit; known: none.
    pub s: Vec<V4>,
    /// The offsets (seconds) at which the block was evaluated, per offset index.
    pub delta: Vec<f64>,
    /// `(cos β, sin β)` per sensor of the last evaluation (for re-evaluating at the same
    /// point in the damped mode).
    pub rot: Vec<(f64, f64)>,
    /// CV: the block the step uses (Gauss–Newton `U` or Newton `U − Q`).
    pub u: M4,
    /// CV: `g_x`.
    pub g: V4,
    /// CV: `U⁻¹ g_x` of the last reducing evaluation.
    pub ug: V4,
    /// CV: the columns `C[:, a]` of every global unknown.
    pub c: Vec<V4>,
    /// CV: `U⁻¹ C[:, a]` of the last reducing evaluation.
    pub uc: Vec<V4>,
    /// Direct terms per offset index: `Σ w a` (with its own sensor's bias) and `Σ w a²`.
    pub dc: Vec<f64>,
    /// See [`TrackState::dc`].
    pub dd: Vec<f64>,
}

/// Per-chunk buffers (a chunk is one target).
pub(crate) struct TrackWork {
    /// The NCV elimination's factors and scratch.
    pub ncv: NcvWork,
}

/// One row evaluated at a position by the table's measurement model
/// ([`SensorTable::evaluate`]) at its station `station`: residual and bearing Jacobian
/// `(hx, hy)`; `rot` is `(cos β, sin β)` of the sensor's bias.
#[inline(always)]
pub(crate) fn bearing<const F: bool>(
    table: &SensorTable,
    station: usize,
    trig: (f64, f64),
    rot: (f64, f64),
    px: f64,
    py: f64,
) -> (f64, f64, f64) {
    let e = table.evaluate::<F>(station, trig, rot, px, py);
    (e.r, e.hx, e.hy)
}

/// Adds `w·x·xᵀ` to the upper triangle of `u`.
#[inline(always)]
fn add_outer(u: &mut M4, w: f64, x: &V4) {
    for a in 0..4 {
        let wa = w * x[a];
        for b in a..4 {
            u[a][b] += wa * x[b];
        }
    }
}

/// Fills the lower triangle of `u` from its upper one.
#[inline(always)]
fn symmetrize(u: &mut M4) {
    for a in 0..4 {
        for b in 0..a {
            u[a][b] = u[b][a];
        }
    }
}

impl<'a> Tracks<'a> {
    /// The rows of unit `k`.
    #[inline(always)]
    pub fn rows_of(&self, k: usize) -> Range<usize> {
        self.offsets[k]..self.offsets[k + 1]
    }

    /// The rows of target `j`.
    pub fn target_rows(&self, j: usize) -> Range<usize> {
        let u = &self.targets[j].units;
        self.offsets[u.start]..self.offsets[u.end]
    }

    /// The `n` sensors at β = 0 (the clock offsets are read from the blocks' states and
    /// the steps, not from rows).
    pub fn rows(&self) -> Vec<AzimuthRow> {
        (0..self.n)
            .map(|i| AzimuthRow {
                x: self.table.x[i],
                y: self.table.y[i],
                w: self.table.w[i],
                cb: 1.0,
                sb: 0.0,
            })
            .collect()
    }

    /// The offset of sensor `i` in `st` (0 for none) and its index.
    #[inline(always)]
    fn delta_of(&self, st: &TrackState, i: usize) -> (f64, u32) {
        let o = self.offset_of[i];
        if o == NO_OFFSET {
            (0.0, o)
        } else {
            (st.delta[o as usize], o)
        }
    }

    /// A fresh state of target `j` with unknowns `s` and offsets `delta`.
    pub fn state(&self, j: usize, s: Vec<V4>, delta: Vec<f64>) -> TrackState {
        let m = self.ng - self.n;
        TrackState {
            target: j as u32,
            s,
            delta,
            rot: vec![(1.0, 0.0); self.n],
            c: vec![[0.0; 4]; self.ng],
            uc: vec![[0.0; 4]; self.ng],
            dc: vec![0.0; m],
            dd: vec![0.0; m],
            ..Default::default()
        }
    }

    /// Adds the direct offset terms of `st` to the upper triangle of `s` (`dd` scaled by
    /// `1 + λ`).
    fn add_direct(&self, st: &TrackState, lambda: f64, s: &mut [f64]) {
        let (n, ng) = (self.n, self.ng);
        for i in 0..n {
            let o = self.offset_of[i];
            if o != NO_OFFSET {
                let o = o as usize;
                s[i * ng + n + o] += st.dc[o];
                s[(n + o) * ng + n + o] += st.dd[o] * (1.0 + lambda);
            }
        }
    }

    /// `−Cᵀ M C` and `−Cᵀ M g` (with `M = U⁻¹`) into the upper triangle of `s` and `rhs`;
    /// also stores `M g` and `M C` in `st` when `store`.
    fn reduce_cv(&self, st: &mut TrackState, m: &M4, s: &mut [f64], rhs: Option<&mut [f64]>) {
        let ng = self.ng;
        for a in 0..ng {
            st.uc[a] = mul_vec(m, &st.c[a]);
        }
        for a in 0..ng {
            if st.c[a] == [0.0; 4] {
                continue;
            }
            for b in a..ng {
                s[a * ng + b] -= dot(&st.c[a], &st.uc[b]);
            }
        }
        if let Some(rhs) = rhs {
            st.ug = mul_vec(m, &st.g);
            for a in 0..ng {
                rhs[a] -= dot(&st.uc[a], &st.g);
            }
        }
    }

    /// Evaluates a CV or known target at its unknowns and the biases `rot` (see
    /// [`NuisanceBlocks::settle`]).
    #[inline(always)]
    fn settle_cv<const F: bool>(
        &self,
        st: &mut TrackState,
        rows: &[AzimuthRow],
        flags: Flags,
        reduce: bool,
        sums: &mut Sums,
    ) {
        let n = self.n;
        let tr = &self.targets[st.target as usize];
        let known = tr.kind == TrackKind::Known;
        for i in 0..n {
            st.rot[i] = (rows[i].cb, rows[i].sb);
        }
        st.dc.fill(0.0);
        st.dd.fill(0.0);
        let s0 = if known { [0.0; 4] } else { st.s[0] };
        let mut u = ZERO4;
        let mut g = [0.0; 4];
        let mut q = [0.0f64; 6];
        for c in st.c.iter_mut() {
            *c = [0.0; 4];
        }
        let mut cost = 0.0;
        for k in tr.units.clone() {
            let t = self.times[k];
            for row in self.rows_of(k) {
                let i = self.sensors[row] as usize;
                let si = self.stations[row] as usize;
                let (del, o) = self.delta_of(st, i);
                let (px, py, vx, vy, tau) = if known {
                    let kn = self.known[k];
                    (kn[0] - del * kn[2], kn[1] - del * kn[3], kn[2], kn[3], 0.0)
                } else {
                    let tau = t - del - tr.t0;
                    (
                        mul_add::<F>(s0[1], tau, s0[0]),
                        mul_add::<F>(s0[3], tau, s0[2]),
                        s0[1],
                        s0[3],
                        tau,
                    )
                };
                let (r, hx, hy) = bearing::<F>(&self.table, si, self.trig[row], st.rot[i], px, py);
                let w = self.table.w[si];
                let wr = w * r;
                cost = mul_add::<F>(wr, r, cost);
                sums.gb[i] += wr;
                let jac = [hx, tau * hx, hy, tau * hy];
                if !known {
                    add_outer(&mut u, w, &jac);
                    for a in 0..4 {
                        g[a] = mul_add::<F>(wr, jac[a], g[a]);
                        st.c[i][a] = mul_add::<F>(w, jac[a], st.c[i][a]);
                    }
                    if flags.newton && self.newton {
                        let (c11, c12) = (wr * 2.0 * hx * hy, wr * (hy * hy - hx * hx));
                        q[0] += c11;
                        q[1] += c11 * tau;
                        q[2] += c11 * tau * tau;
                        q[3] += c12;
                        q[4] += c12 * tau;
                        q[5] += c12 * tau * tau;
                    }
                }
                if o != NO_OFFSET {
                    let o = o as usize;
                    let a = -(hx * vx + hy * vy);
                    sums.gb[n + o] += wr * a;
                    st.dc[o] += w * a;
                    st.dd[o] += w * a * a;
                    if !known {
                        for b in 0..4 {
                            st.c[n + o][b] += w * a * jac[b];
                        }
                    }
                }
            }
        }
        sums.cost += cost;
        if known {
            if reduce {
                self.add_direct(st, 0.0, &mut sums.s);
                if flags.fisher {
                    self.add_direct(st, 0.0, &mut sums.fisher);
                }
            }
            return;
        }
        symmetrize(&mut u);
        st.g = g;
        st.u = u;
        if flags.newton && self.newton {
            // U − Q with Q = Tᵀ ∇²θ T (T = [1, τ] per axis), q22 = −q11.
            let qm: M4 = [
                [q[0], q[1], q[3], q[4]],
                [q[1], q[2], q[4], q[5]],
                [q[3], q[4], -q[0], -q[1]],
                [q[4], q[5], -q[1], -q[2]],
            ];
            let mut un = u;
            for a in 0..4 {
                for b in 0..4 {
                    un[a][b] -= qm[a][b];
                }
            }
            if let (Some(_), Some(dn), Some(du)) = (inverse_spd(&un), det4(&un), det4(&u))
                && dn > NEWTON_MIN_DETERMINANT * NEWTON_MIN_DETERMINANT * du
            {
                st.u = un;
            }
        }
        if !reduce {
            return;
        }
        let Some(m) = inverse_spd(&st.u) else {
            sums.cost = f64::INFINITY;
            return;
        };
        self.reduce_cv(st, &m, &mut sums.s, Some(&mut sums.rhs));
        self.add_direct(st, 0.0, &mut sums.s);
        if flags.fisher {
            match inverse_spd(&u) {
                Some(mg) => {
                    let (uc, ug) = (st.uc.clone(), st.ug);
                    self.reduce_cv(st, &mg, &mut sums.fisher, None);
                    st.uc = uc;
                    st.ug = ug;
                    self.add_direct(st, 0.0, &mut sums.fisher);
                }
                None => sums.cost = f64::INFINITY,
            }
        }
    }

    /// The CV step for the bias step of `trial` and its predicted reduction.
    #[inline(always)]
    fn step_cv(&self, st: &TrackState, trial: &Trial<'_, AzimuthRow>) -> Option<(V4, f64)> {
        let ng = self.ng;
        if trial.stored {
            let mut ds = st.ug;
            for a in 0..ng {
                let d = trial.dbeta[a];
                for b in 0..4 {
                    ds[b] -= st.uc[a][b] * d;
                }
            }
            Some((ds, dot(&ds, &st.g)))
        } else {
            let lambda = trial.lambda;
            let mut ud = st.u;
            for a in 0..4 {
                ud[a][a] *= 1.0 + lambda;
            }
            let m = inverse_spd(&ud)?;
            let mut rhs = st.g;
            for a in 0..ng {
                let d = trial.dbeta[a];
                for b in 0..4 {
                    rhs[b] -= st.c[a][b] * d;
                }
            }
            let ds = mul_vec(&m, &rhs);
            let mut pred = dot(&ds, &st.g);
            for a in 0..4 {
                pred += lambda * st.u[a][a] * ds[a] * ds[a];
            }
            Some((ds, pred))
        }
    }

    /// The predicted reduction from damping the offsets' direct diagonal (the solver's
    /// damping covers the biases only in the fully damped mode).
    fn offset_damping_pred(&self, st: &TrackState, trial: &Trial<'_, AzimuthRow>) -> f64 {
        if trial.stored || trial.lambda == 0.0 {
            return 0.0;
        }
        let n = self.n;
        (0..st.dd.len())
            .map(|o| trial.lambda * st.dd[o] * trial.dbeta[n + o] * trial.dbeta[n + o])
            .sum()
    }

    /// The Gauss–Newton information of a CV or known target at `st` into `s`.
    fn information_cv(&self, st: &TrackState, s: &mut [f64]) {
        let mut st = st.clone();
        let rows: Vec<AzimuthRow> = (0..self.n)
            .map(|i| AzimuthRow {
                x: self.table.x[i],
                y: self.table.y[i],
                w: self.table.w[i],
                cb: st.rot[i].0,
                sb: st.rot[i].1,
            })
            .collect();
        let mut sums = Sums::new(self.ng);
        let flags = Flags::default();
        self.settle_cv::<false>(&mut st, &rows, flags, true, &mut sums);
        for (a, b) in s.iter_mut().zip(&sums.s) {
            *a += b;
        }
    }
}

/// The determinant of a 4×4 matrix (by its Cholesky factor when positive definite).
fn det4(a: &M4) -> Option<f64> {
    let l = crate::nuisance::mat4::cholesky(a)?;
    Some((l[0][0] * l[1][1] * l[2][2] * l[3][3]).powi(2))
}

impl NuisanceBlocks for Tracks<'_> {
    // The solver's rows carry the biases' (cos β, sin β) only: a track block reads the
    // geometry, planar or geodetic, from its station table (`SensorTable::evaluate`).
    type Model = PlanarAzimuth;
    type State = TrackState;
    type Work = TrackWork;
    const CHUNK: usize = 1;

    fn work(&self, blocks: &[TrackState]) -> TrackWork {
        let times = blocks
            .iter()
            .map(|st| self.targets[st.target as usize].n_states())
            .max()
            .unwrap_or(0);
        TrackWork {
            ncv: NcvWork::new(times, self.ng),
        }
    }

    #[inline(always)]
    fn sensors(&self, st: &TrackState) -> &[u32] {
        &self.sensors[self.target_rows(st.target as usize)]
    }

    #[inline(always)]
    fn settle<const F: bool>(
        &self,
        st: &mut TrackState,
        rows: &[AzimuthRow],
        flags: Flags,
        reduce: bool,
        work: &mut TrackWork,
        sums: &mut Sums,
    ) {
        match self.targets[st.target as usize].kind {
            TrackKind::Ncv { q } => self.settle_ncv::<F>(st, q, rows, flags, reduce, work, sums),
            TrackKind::KnownStd => self.settle_known_std::<F>(st, rows, flags, reduce, sums),
            _ => self.settle_cv::<F>(st, rows, flags, reduce, sums),
        }
    }

    #[inline(always)]
    fn trial<const F: bool>(
        &self,
        st: &TrackState,
        out: &mut TrackState,
        trial: &Trial<'_, AzimuthRow>,
        flags: Flags,
        work: &mut TrackWork,
        sums: &mut Sums,
    ) {
        let n = self.n;
        out.target = st.target;
        out.delta.clear();
        out.delta.extend(
            st.delta
                .iter()
                .enumerate()
                .map(|(o, d)| d + trial.dbeta[n + o]),
        );
        out.s.clear();
        match self.targets[st.target as usize].kind {
            TrackKind::Ncv { q } => {
                if !self.step_ncv(st, q, trial, out, work, sums) {
                    sums.cost = f64::INFINITY;
                    return;
                }
            }
            TrackKind::Cv => match self.step_cv(st, trial) {
                Some((ds, pred)) => {
                    let s0 = st.s[0];
                    out.s
                        .push([s0[0] + ds[0], s0[1] + ds[1], s0[2] + ds[2], s0[3] + ds[3]]);
                    sums.pred += pred;
                }
                None => {
                    out.s.push(st.s[0]);
                    sums.cost = f64::INFINITY;
                    return;
                }
            },
            TrackKind::Known => {}
            TrackKind::KnownStd => self.step_known_std(st, trial, out, sums),
        }
        sums.pred += self.offset_damping_pred(st, trial);
        self.settle::<F>(out, trial.rows, flags, trial.reduce, work, sums);
    }

    fn reduce_damped(&self, st: &TrackState, lambda: f64, work: &mut TrackWork, sums: &mut Sums) {
        match self.targets[st.target as usize].kind {
            TrackKind::Ncv { q } => self.reduce_damped_ncv(st, q, lambda, work, sums),
            TrackKind::Cv => {
                let mut ud = st.u;
                for a in 0..4 {
                    ud[a][a] *= 1.0 + lambda;
                }
                match inverse_spd(&ud) {
                    Some(m) => {
                        let mut tmp = st.clone();
                        self.reduce_cv(&mut tmp, &m, &mut sums.s, Some(&mut sums.rhs));
                    }
                    None => sums.cost = f64::INFINITY,
                }
                self.add_direct(st, lambda, &mut sums.s);
            }
            TrackKind::Known => self.add_direct(st, lambda, &mut sums.s),
            TrackKind::KnownStd => {
                self.reduce_known_std(st, lambda, Some(&mut sums.rhs), &mut sums.s)
            }
        }
    }

    fn information(&self, st: &TrackState, work: &mut TrackWork, sums: &mut Sums) {
        match self.targets[st.target as usize].kind {
            TrackKind::Ncv { q } => self.information_ncv(st, q, work, &mut sums.s),
            TrackKind::KnownStd => self.reduce_known_std(st, 0.0, None, &mut sums.s),
            _ => self.information_cv(st, &mut sums.s),
        }
    }
}

//! A known target whose positions are uncertain (math.md §11, "Known tracks"): per unit a
//! 2-D position `p_k` with the Gaussian prior `N(p_known, P⁻¹)`, `P = diag(1/std_x², 1/std_y²)`,
//! eliminated per unit as in §6:
//!
//! ```text
//! U_k = Σ w H_iᵀ H_i + P,   g_k = Σ w r_i H_iᵀ − P (p_k − p_known),   cost += (p_k − p_known)ᵀ P (p_k − p_known)
//! reduced matrix −= Σ_k C_kᵀ U_k⁻¹ C_k,   reduced rhs −= Σ_k C_kᵀ U_k⁻¹ g_k   (C_k: columns w H_iᵀ)
//! ```
//!
//! The block's state holds `p_k` as `(x, 0, y, 0)`; a trial recomputes each unit's block at
//! the current point (these targets are few and small), so nothing else is stored.

// Matrix kernels read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::measurement_model::AzimuthRow;
use crate::nuisance::block::{Flags, Sums, Trial};
use crate::nuisance::track::{TrackState, Tracks, bearing};

/// One unit's block at the state: `U` (upper triangle `[u00, u01, u11]`), `g`, cost.
struct UnitBlock {
    u: [f64; 3],
    g: [f64; 2],
    cost: f64,
}

impl Tracks<'_> {
    /// The block of unit `unit` (index `k` in the target) at `st`, with residuals when
    /// `residuals` (then `gb` gets `Σ w r` per sensor).
    fn known_unit<const F: bool>(
        &self,
        st: &TrackState,
        k: usize,
        unit: usize,
        residuals: bool,
        mut gb: Option<&mut [f64]>,
    ) -> UnitBlock {
        let (px, py) = (st.s[k][0], st.s[k][2]);
        let kn = self.known[unit];
        let [sx, sy] = self.known_std[unit];
        let (ax, ay) = (1.0 / (sx * sx), 1.0 / (sy * sy));
        let (ex, ey) = (px - kn[0], py - kn[1]);
        let mut b = UnitBlock {
            u: [ax, 0.0, ay],
            g: [-ax * ex, -ay * ey],
            cost: ax * ex * ex + ay * ey * ey,
        };
        for row in self.rows_of(unit) {
            let i = self.sensors[row] as usize;
            let si = self.stations[row] as usize;
            let w = self.table.w[si];
            let (r, hx, hy) = if residuals {
                bearing::<F>(&self.table, si, self.trig[row], st.rot[i], px, py)
            } else {
                let (hx, hy) = self.table.jacobian_at(si, px, py);
                (0.0, hx, hy)
            };
            b.u[0] += w * hx * hx;
            b.u[1] += w * hx * hy;
            b.u[2] += w * hy * hy;
            if residuals {
                let wr = w * r;
                b.cost += wr * r;
                b.g[0] += wr * hx;
                b.g[1] += wr * hy;
                if let Some(gb) = gb.as_mut() {
                    gb[i] += wr;
                }
            }
        }
        b
    }

    /// `U⁻¹` of a 2×2 block with its diagonal scaled by `1 + λ`.
    fn inverse2(u: &[f64; 3], lambda: f64) -> [f64; 3] {
        let (a, b, c) = (u[0] * (1.0 + lambda), u[1], u[2] * (1.0 + lambda));
        let det = a * c - b * b;
        [c / det, -b / det, a / det]
    }

    /// Adds `−Cᵀ U⁻¹ C` (and `−Cᵀ U⁻¹ g`) of unit `unit` at `st` into `s` (and `rhs`).
    #[allow(clippy::too_many_arguments)]
    fn reduce_known_unit(
        &self,
        st: &TrackState,
        k: usize,
        unit: usize,
        m: &[f64; 3],
        g: &[f64; 2],
        s: &mut [f64],
        mut rhs: Option<&mut [f64]>,
    ) {
        let ng = self.ng;
        let (px, py) = (st.s[k][0], st.s[k][2]);
        let rows = self.rows_of(unit);
        for ra in rows.clone() {
            let ia = self.sensors[ra] as usize;
            let sa = self.stations[ra] as usize;
            let (hx, hy) = self.table.jacobian_at(sa, px, py);
            let (cx, cy) = (self.table.w[sa] * hx, self.table.w[sa] * hy);
            let (tx, ty) = (m[0] * cx + m[1] * cy, m[1] * cx + m[2] * cy);
            for rb in rows.clone() {
                let ib = self.sensors[rb] as usize;
                if ib < ia {
                    continue;
                }
                let sb = self.stations[rb] as usize;
                let (hx, hy) = self.table.jacobian_at(sb, px, py);
                let (dx, dy) = (self.table.w[sb] * hx, self.table.w[sb] * hy);
                s[ia * ng + ib] -= tx * dx + ty * dy;
            }
            if let Some(rhs) = rhs.as_mut() {
                rhs[ia] -= tx * g[0] + ty * g[1];
            }
        }
    }

    /// [`NuisanceBlocks::settle`](crate::nuisance::block::NuisanceBlocks::settle) of an uncertain
    /// known target (Gauss–Newton blocks).
    pub(crate) fn settle_known_std<const F: bool>(
        &self,
        st: &mut TrackState,
        rows: &[AzimuthRow],
        flags: Flags,
        reduce: bool,
        sums: &mut Sums,
    ) {
        for i in 0..self.n {
            st.rot[i] = (rows[i].cb, rows[i].sb);
        }
        let tr = &self.targets[st.target as usize];
        for (k, unit) in tr.units.clone().enumerate() {
            let b = self.known_unit::<F>(st, k, unit, true, Some(&mut sums.gb));
            sums.cost += b.cost;
            if reduce {
                let m = Self::inverse2(&b.u, 0.0);
                self.reduce_known_unit(st, k, unit, &m, &b.g, &mut sums.s, Some(&mut sums.rhs));
                if flags.fisher {
                    self.reduce_known_unit(st, k, unit, &m, &b.g, &mut sums.fisher, None);
                }
            }
        }
    }

    /// The damped (`λ`) reduction at `st`, or with `rhs = None` the information.
    pub(crate) fn reduce_known_std(
        &self,
        st: &TrackState,
        lambda: f64,
        mut rhs: Option<&mut [f64]>,
        s: &mut [f64],
    ) {
        let tr = &self.targets[st.target as usize];
        for (k, unit) in tr.units.clone().enumerate() {
            let b = self.known_unit::<false>(st, k, unit, rhs.is_some(), None);
            let m = Self::inverse2(&b.u, lambda);
            self.reduce_known_unit(st, k, unit, &m, &b.g, s, rhs.as_deref_mut());
        }
    }

    /// The trial positions `Δp_k = (U_k + λ D)⁻¹ (g_k − C_k Δβ)` and their predicted
    /// reduction.
    pub(crate) fn step_known_std(
        &self,
        st: &TrackState,
        trial: &Trial<'_, AzimuthRow>,
        out: &mut TrackState,
        sums: &mut Sums,
    ) {
        let tr = &self.targets[st.target as usize];
        let lambda = if trial.stored { 0.0 } else { trial.lambda };
        for (k, unit) in tr.units.clone().enumerate() {
            let b = self.known_unit::<false>(st, k, unit, true, None);
            let (px, py) = (st.s[k][0], st.s[k][2]);
            let mut rhs = b.g;
            for row in self.rows_of(unit) {
                let i = self.sensors[row] as usize;
                let si = self.stations[row] as usize;
                let (hx, hy) = self.table.jacobian_at(si, px, py);
                let wd = self.table.w[si] * trial.dbeta[i];
                rhs[0] -= wd * hx;
                rhs[1] -= wd * hy;
            }
            let m = Self::inverse2(&b.u, lambda);
            let d = [m[0] * rhs[0] + m[1] * rhs[1], m[1] * rhs[0] + m[2] * rhs[1]];
            sums.pred += d[0] * b.g[0]
                + d[1] * b.g[1]
                + lambda * (b.u[0] * d[0] * d[0] + b.u[2] * d[1] * d[1]);
            out.s.push([px + d[0], 0.0, py + d[1], 0.0]);
        }
    }
}

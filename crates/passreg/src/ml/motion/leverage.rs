//! The leverage of every measurement row at an estimate with a motion model (math.md §11,
//! "Leverages"): how much of a row's own bearing its fitted value follows,
//!
//! ```text
//! h_j = w_j a_jᵀ F⁻¹ a_j = w_j (H_j Σ H_jᵀ + vᵀ Σ_g v),   v = g_j − Wᵀ H_jᵀ,
//! ```
//!
//! with `a_j = [H_j on the target's state the row is read from, g_j on the global unknowns]`
//! (`g_j`: 1 on the row's bias, `−H·v_target` on its clock offset when offsets are
//! estimated), `F` the information of every unknown (the tracks' blocks, NCV's prior
//! included, and the globals), `Σ = [U⁻¹]` the state's marginal covariance given the
//! globals, `W = U⁻¹C` and `Σ_g` the globals' covariance (`tracks.rs`,
//! [`for_each_unit`]). It is the per-unit formula of math.md §10.4 with a unit's position
//! replaced by its target's state.
//!
//! For CV and known tracks without a bias prior `Σ_j h_j` is the number of unknowns; NCV's
//! states take less than their number, since its prior's equations take part of them. For
//! the linearised model `E[r_j²] = σ_j² (1 − h_j)` either way (the prior's equations are
//! rows of the same least-squares problem), so `ν_i = Σ_{j∈i} (1 − h_j)` is sensor `i`'s
//! share of the residual degrees of freedom: the σ-scale score test (`score.rs`) and the
//! noise estimate (`--estimate-sigma`) read it.

use nalgebra::DMatrix;

use crate::ml::motion::tracks::for_each_unit;
use crate::nuisance::mat4::{V4, mul_vec};
use crate::nuisance::track::{NO_OFFSET, TrackKind, TrackState, Tracks};

/// Per measurement row (in the order of the measurements, `n_rows` of them): its leverage
/// at the solution `states`, `global` (biases, then offsets) with `cov_g` the globals'
/// covariance (module docs); `NaN` for rows of targets left out.
pub(crate) fn row_leverages(
    tracks: &Tracks<'_>,
    states: &[TrackState],
    global: &[f64],
    cov_g: &DMatrix<f64>,
    n_rows: usize,
) -> Vec<f64> {
    let (n, ng) = (tracks.n, tracks.ng);
    let mut out = vec![f64::NAN; n_rows];
    let mut v = vec![0.0; ng];
    for st in states {
        let kind = tracks.targets[st.target as usize].kind;
        for_each_unit(tracks, st, |unit, s, tau, sigma, w| {
            for row in tracks.rows_of(unit) {
                let i = tracks.sensors[row] as usize;
                let si = tracks.stations[row] as usize;
                // The row's clock offset (an uncertain known position has no offset column).
                let o = match kind {
                    TrackKind::KnownStd => NO_OFFSET,
                    _ => tracks.offset_of[i],
                };
                let delta = if o == NO_OFFSET {
                    0.0
                } else {
                    global[n + o as usize]
                };
                // The target at the row's true time, `τ − δ` after `s`, and the row's
                // Jacobian in `s` there (no 4×4 products per unit: `H T(τ − δ)` directly).
                let tr = tau - delta;
                let (px, py) = (s[0] + tr * s[1], s[2] + tr * s[3]);
                let (hx, hy) = tracks.table.jacobian_at(si, px, py);
                let h: V4 = [hx, tr * hx, hy, tr * hy];
                let sh = mul_vec(sigma, &h);
                let mut q = (0..4).map(|a| h[a] * sh[a]).sum::<f64>();
                for (g, vg) in v.iter_mut().enumerate() {
                    *vg = -(0..4).map(|a| w[g][a] * h[a]).sum::<f64>();
                }
                v[i] += 1.0;
                if o != NO_OFFSET {
                    v[n + o as usize] += -(hx * s[1] + hy * s[3]);
                }
                for a in 0..ng {
                    if v[a] == 0.0 {
                        continue;
                    }
                    for b in 0..ng {
                        q += v[a] * cov_g[(a, b)] * v[b];
                    }
                }
                out[row] = tracks.table.w[si] * q;
            }
        });
    }
    out
}

//! The smoothed tracks of an estimate with a motion model (math.md §11, "Tracks out"): the
//! state of each target at each of its times with standard deviations from the marginal
//! covariance of the joint estimate,
//!
//! ```text
//! Cov(s_k) = [U⁻¹]_kk + (U⁻¹ C)_k Σ_g (U⁻¹ C)_kᵀ
//! ```
//!
//! (`Σ_g` the covariance of the biases and offsets). For NCV the diagonal blocks of `U⁻¹`
//! come from the backward selected-inversion recursion
//! `Σ_kk = L_k⁻ᵀ (I + X_{k+1}ᵀ Σ_{k+1,k+1} X_{k+1}) L_k⁻¹` and `(U⁻¹C)_k` from
//! `W_k = L_k⁻ᵀ (Y_k − X_{k+1}ᵀ W_{k+1})`; for CV the state maps to time `t` by
//! `T(τ) = [[1, τ], [0, 1]]` per axis.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use crate::measurement_model::AzimuthRow;
use crate::ml::motion::result::cv_at;
use crate::motion::TrackPoint;
use crate::nuisance::block::NuisanceBlocks;
use crate::nuisance::block::{Flags, Sums};
use crate::nuisance::mat4::{M4, V4, ZERO4, inverse_spd, mul_vec, solve_lower, solve_lower_t};
use crate::nuisance::track::{TrackKind, TrackState, Tracks};

/// `Aᵀ B A`-style products on 4×4 arrays.
fn mat_mul(a: &M4, b: &M4) -> M4 {
    let mut c = ZERO4;
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose(a: &M4) -> M4 {
    let mut t = ZERO4;
    for i in 0..4 {
        for j in 0..4 {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// The constant-velocity transition over `τ`: `[[1, τ], [0, 1]]` per axis.
fn transition(tau: f64) -> M4 {
    [
        [1.0, tau, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, tau],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

/// `L⁻¹` of a lower-triangular `L`.
fn lower_inverse(l: &M4) -> M4 {
    let mut inv = ZERO4;
    for j in 0..4 {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        let col = solve_lower(l, &e);
        for i in 0..4 {
            inv[i][j] = col[i];
        }
    }
    inv
}

/// `Σ + W Σ_g Wᵀ` with `W` given as one 4-vector per global unknown; the square roots of
/// its diagonal.
fn stds(sigma: &M4, w: &[V4], cov_g: &DMatrix<f64>) -> [f64; 4] {
    let ng = w.len();
    let mut out = [0.0; 4];
    for a in 0..4 {
        let mut v = sigma[a][a];
        for i in 0..ng {
            if w[i][a] == 0.0 {
                continue;
            }
            for j in 0..ng {
                v += w[i][a] * cov_g[(i, j)] * w[j][a];
            }
        }
        out[a] = v.max(0.0).sqrt();
    }
    out
}

/// The smoothed tracks of every target at the solution `states`.
pub(crate) fn smoothed(
    tracks: &Tracks<'_>,
    states: &[TrackState],
    cov_g: &DMatrix<f64>,
) -> Vec<TrackPoint> {
    let mut out = Vec::new();
    for st in states {
        let first = out.len();
        let units = tracks.targets[st.target as usize].units.clone();
        let mut points = vec![None; units.len()];
        let mut wt: Vec<V4> = Vec::new();
        for_each_unit(tracks, st, |unit, s, tau, sigma, w| {
            // The state and its covariance at the unit's time: `T(τ) s`, `T Σ Tᵀ`, `T W`.
            let t = transition(tau);
            let sig = mat_mul(&mat_mul(&t, sigma), &transpose(&t));
            wt.clear();
            wt.extend(w.iter().map(|c| mul_vec(&t, c)));
            points[unit - units.start] = Some(TrackPoint {
                unit,
                time_s: tracks.times[unit],
                state: cv_at(&s, tau),
                std: stds(&sig, &wt, cov_g),
            });
        });
        out.extend(points.into_iter().flatten());
        debug_assert!(out.len() == first || out.len() == first + units.len());
    }
    out
}

/// For every unit of target `st` at the solution: `f(unit, s, τ, Σ, W)` with the state
/// `s = (x, vx, y, vy)` the unit is read from (CV's at its reference time, the NCV state
/// holding the unit, a known point), the unit's time `τ` after it (the unit sees
/// `T(τ) s`, `T = [[1, τ], [0, 1]]` per axis), the marginal covariance `Σ = [U⁻¹]` of `s`
/// given the global unknowns, and `W = (U⁻¹ C)`, one 4-vector per global unknown (module
/// docs). The joint covariance of `s` and the globals is then `[[Σ + W Σ_g Wᵀ, −W Σ_g],
/// [−Σ_g Wᵀ, Σ_g]]`. A known position has `Σ = 0`, `W = 0`; a target whose block is
/// singular is skipped.
pub(crate) fn for_each_unit(
    tracks: &Tracks<'_>,
    st: &TrackState,
    mut f: impl FnMut(usize, V4, f64, &M4, &[V4]),
) {
    let ng = tracks.ng;
    let tr = &tracks.targets[st.target as usize];
    match tr.kind {
        TrackKind::Known => {
            let zero: Vec<V4> = vec![[0.0; 4]; ng];
            for unit in tr.units.clone() {
                let p = tracks.known[unit];
                f(unit, [p[0], p[2], p[1], p[3]], 0.0, &ZERO4, &zero);
            }
        }
        TrackKind::KnownStd => {
            // Per unit: U⁻¹ and W = U⁻¹ C (2-D; velocities the known ones).
            for (k, unit) in tr.units.clone().enumerate() {
                let mut u = [0.0; 3];
                let [sx, sy] = tracks.known_std[unit];
                u[0] = 1.0 / (sx * sx);
                u[2] = 1.0 / (sy * sy);
                let (px, py) = (st.s[k][0], st.s[k][2]);
                let mut c: Vec<V4> = vec![[0.0; 4]; ng];
                for row in tracks.rows_of(unit) {
                    let i = tracks.sensors[row] as usize;
                    let si = tracks.stations[row] as usize;
                    let (hx, hy) = tracks.table.jacobian_at(si, px, py);
                    let w = tracks.table.w[si];
                    u[0] += w * hx * hx;
                    u[1] += w * hx * hy;
                    u[2] += w * hy * hy;
                    c[i][0] += w * hx;
                    c[i][2] += w * hy;
                }
                let det = u[0] * u[2] - u[1] * u[1];
                let mut sigma = ZERO4;
                sigma[0][0] = u[2] / det;
                sigma[0][2] = -u[1] / det;
                sigma[2][0] = -u[1] / det;
                sigma[2][2] = u[0] / det;
                let w: Vec<V4> = c.iter().map(|c| mul_vec(&sigma, c)).collect();
                let kn = tracks.known[unit];
                f(unit, [px, kn[2], py, kn[3]], 0.0, &sigma, &w);
            }
        }
        TrackKind::Cv => {
            // Gauss–Newton U and C at the solution (a settle without Newton blocks).
            let mut s = st.clone();
            let rows: Vec<AzimuthRow> = (0..tracks.n)
                .map(|i| AzimuthRow {
                    x: 0.0,
                    y: 0.0,
                    w: 0.0,
                    cb: st.rot[i].0,
                    sb: st.rot[i].1,
                })
                .collect();
            let mut sums = Sums::new(ng);
            let mut work = tracks.work(std::slice::from_ref(st));
            tracks.settle::<false>(&mut s, &rows, Flags::default(), false, &mut work, &mut sums);
            let Some(p) = inverse_spd(&s.u) else { return };
            let w: Vec<V4> = s.c.iter().map(|c| mul_vec(&p, c)).collect();
            for unit in tr.units.clone() {
                f(unit, st.s[0], tracks.times[unit] - tr.t0, &p, &w);
            }
        }
        TrackKind::Ncv { q } => {
            let mut work = tracks.work(std::slice::from_ref(st));
            let Some(y) = tracks.factors_ncv(st, q, &mut work) else {
                return;
            };
            let t_count = tr.n_states();
            let mut sigma_next = ZERO4;
            let mut w_next: Vec<V4> = vec![[0.0; 4]; ng];
            let mut w_cur: Vec<V4> = vec![[0.0; 4]; ng];
            for k in (0..t_count).rev() {
                let (l, _) = Tracks::factor_at(&work, k);
                let li = lower_inverse(l);
                let mut inner = ZERO4;
                for (a, row) in inner.iter_mut().enumerate() {
                    row[a] = 1.0;
                }
                if k + 1 < t_count {
                    let (_, x1) = Tracks::factor_at(&work, k + 1);
                    let add = mat_mul(&mat_mul(&transpose(x1), &sigma_next), x1);
                    for a in 0..4 {
                        for b in 0..4 {
                            inner[a][b] += add[a][b];
                        }
                    }
                }
                let sigma = mat_mul(&mat_mul(&transpose(&li), &inner), &li);
                for g in 0..ng {
                    let mut b = y[k * ng + g];
                    if k + 1 < t_count {
                        let (_, x1) = Tracks::factor_at(&work, k + 1);
                        for a in 0..4 {
                            for r in 0..4 {
                                b[a] -= x1[r][a] * w_next[g][r];
                            }
                        }
                    }
                    w_cur[g] = solve_lower_t(l, &b);
                }
                // Every unit of the state, at its time τ after the state's.
                for unit in tr.state_units(k) {
                    f(
                        unit,
                        st.s[k],
                        tracks.times[unit] - tr.state_time[k],
                        &sigma,
                        &w_cur,
                    );
                }
                sigma_next = sigma;
                std::mem::swap(&mut w_next, &mut w_cur);
            }
        }
    }
}

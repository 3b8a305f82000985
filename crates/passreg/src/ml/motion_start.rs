//! The start of an estimate with a motion model (math.md §10, "Start"): the biases β₀
//! (from the rows of known targets, else from the per-scan estimator where scans exist,
//! else zero) and each target fitted alone at β₀ by the pseudo-linear equations of its
//! bearings, `(x − s_x) cos θ − (y − s_y) sin θ = 0` with `θ = z − β₀`, which are linear in
//! the state: a 4×4 least-squares problem for CV, the block-tridiagonal system with the
//! prior for NCV. The equation's residual is `ρ sin(θ_true − θ)`, so the fit is reweighted
//! by `w / ρ²` with the ranges `ρ` of the previous fit (twice).

use super::MlConfig;
use super::mat4::{M4, V4, ZERO4, cholesky, dot, inverse_spd, mul_vec, solve_lower, solve_lower_t};
use super::track::{TrackKind, Tracks};
use super::track_ncv::prior_blocks;
use crate::angle::wrap_pi;
use crate::geometry::azimuth;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::Point;

/// Reweighted fits after the first.
const REWEIGHTS: usize = 2;

/// β₀ per sensor: the circular mean of `z − h(p_known)` over the rows of known targets
/// where a sensor has any; otherwise the per-scan estimate where scans exist and a unit is
/// seen by three sensors; otherwise 0.
pub(crate) fn start_biases(
    cfg: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
    tracks: &Tracks<'_>,
) -> Vec<f64> {
    let n = sensors.len();
    let mut beta = if m.time_axis().is_none() && n >= 3 && m.units().any(|u| u.len() >= 3) {
        super::motion::per_scan_start(cfg, sensors, m).unwrap_or_else(|| vec![0.0; n])
    } else {
        vec![0.0; n]
    };
    let mut sums = vec![(0.0f64, 0.0f64, 0usize); n];
    for tr in &tracks.targets {
        if tr.kind != TrackKind::Known {
            continue;
        }
        for unit in tr.units.clone() {
            let p = tracks.known[unit];
            for row in tracks.rows_of(unit) {
                let i = tracks.sensors[row] as usize;
                let z = m.azimuths_rad()[row];
                let d = wrap_pi(z - azimuth(&sensors[i].position, &Point::new(p[0], p[1])));
                sums[i].0 += d.sin();
                sums[i].1 += d.cos();
                sums[i].2 += 1;
            }
        }
    }
    for (b, s) in beta.iter_mut().zip(&sums) {
        if s.2 > 0 {
            *b = s.0.atan2(s.1);
        }
    }
    beta
}

/// The start of target `j` at the biases `beta`: CV one state, NCV one per time, known
/// none; `None` when its pseudo-linear system is singular (its bearings do not determine
/// its track).
pub(crate) fn start_state(tracks: &Tracks<'_>, j: usize, beta: &[f64]) -> Option<Vec<V4>> {
    let tr = &tracks.targets[j];
    // The pseudo-linear equation of every row: a = (cos θ, −sin θ), b = a · s_i.
    let eq = |row: usize| {
        let i = tracks.sensors[row] as usize;
        let (sz, cz) = tracks.trig[row];
        let (sb, cb) = beta[i].sin_cos();
        // θ = z − β.
        let (st, ct) = (sz * cb - cz * sb, cz * cb + sz * sb);
        let (ax, ay) = (ct, -st);
        (i, ax, ay, ax * tracks.table.x[i] + ay * tracks.table.y[i])
    };
    let range = |i: usize, x: f64, y: f64| {
        let r2 = (x - tracks.table.x[i]).powi(2) + (y - tracks.table.y[i]).powi(2);
        r2.max(1e-12)
    };
    match tr.kind {
        TrackKind::Known => Some(Vec::new()),
        TrackKind::Cv => {
            let mut s: Option<V4> = None;
            for _ in 0..=REWEIGHTS {
                let mut u = ZERO4;
                let mut g = [0.0; 4];
                for unit in tr.units.clone() {
                    let tau = tracks.times[unit] - tr.t0;
                    for row in tracks.rows_of(unit) {
                        let (i, ax, ay, b) = eq(row);
                        let w = tracks.table.w[i]
                            / s.map_or(1.0, |s| range(i, s[0] + s[1] * tau, s[2] + s[3] * tau));
                        let jac = [ax, tau * ax, ay, tau * ay];
                        for a in 0..4 {
                            for c in 0..4 {
                                u[a][c] += w * jac[a] * jac[c];
                            }
                            g[a] += w * jac[a] * b;
                        }
                    }
                }
                s = Some(mul_vec(&inverse_spd(&u)?, &g));
            }
            s.map(|s| vec![s])
        }
        TrackKind::Ncv { q } => {
            let mut s: Option<Vec<V4>> = None;
            for _ in 0..=REWEIGHTS {
                s = Some(ncv_pseudo_linear(tracks, j, q, &eq, s.as_deref(), &range)?);
            }
            s
        }
    }
}

/// One weighted pseudo-linear NCV smoothing of target `j` (weights from `prev` when given).
fn ncv_pseudo_linear(
    tracks: &Tracks<'_>,
    j: usize,
    q: f64,
    eq: &dyn Fn(usize) -> (usize, f64, f64, f64),
    prev: Option<&[V4]>,
    range: &dyn Fn(usize, f64, f64) -> f64,
) -> Option<Vec<V4>> {
    let tr = &tracks.targets[j];
    let t_count = tr.units.len();
    let mut ls: Vec<M4> = Vec::with_capacity(t_count);
    let mut xs: Vec<M4> = Vec::with_capacity(t_count);
    let mut ys: Vec<V4> = Vec::with_capacity(t_count);
    for (k, unit) in tr.units.clone().enumerate() {
        let mut u = ZERO4;
        let mut g = [0.0; 4];
        for row in tracks.rows_of(unit) {
            let (i, ax, ay, b) = eq(row);
            let w = tracks.table.w[i] / prev.map_or(1.0, |p| range(i, p[k][0], p[k][2]));
            u[0][0] += w * ax * ax;
            u[0][2] += w * ax * ay;
            u[2][0] += w * ax * ay;
            u[2][2] += w * ay * ay;
            g[0] += w * ax * b;
            g[2] += w * ay * b;
        }
        let mut bk = ZERO4;
        if k > 0 {
            let d = tracks.times[unit] - tracks.times[unit - 1];
            let (qi, _, qif) = prior_blocks(q, d);
            add(&mut u, &qi, 1.0);
            add(&mut bk, &qif, -1.0);
        }
        if k + 1 < t_count {
            let d = tracks.times[unit + 1] - tracks.times[unit];
            let (_, ftqf, _) = prior_blocks(q, d);
            add(&mut u, &ftqf, 1.0);
        }
        let mut x = ZERO4;
        if k > 0 {
            for r in 0..4 {
                x[r] = solve_lower(&ls[k - 1], &bk[r]);
            }
            for a in 0..4 {
                for b in 0..4 {
                    u[a][b] -= dot(&x[a], &x[b]);
                }
                g[a] -= dot(&x[a], &ys[k - 1]);
            }
        }
        let l = cholesky(&u)?;
        ys.push(solve_lower(&l, &g));
        ls.push(l);
        xs.push(x);
    }
    let mut s = vec![[0.0; 4]; t_count];
    for k in (0..t_count).rev() {
        let mut b = ys[k];
        if k + 1 < t_count {
            for a in 0..4 {
                for r in 0..4 {
                    b[a] -= xs[k + 1][r][a] * s[k + 1][r];
                }
            }
        }
        s[k] = solve_lower_t(&ls[k], &b);
    }
    s.iter().all(|v| v.iter().all(|x| x.is_finite())).then_some(s)
}

/// Adds a per-axis 2×2 block `m · f` to both axes of `u`.
fn add(u: &mut M4, m: &[f64; 4], f: f64) {
    for base in [0, 2] {
        u[base][base] += f * m[0];
        u[base][base + 1] += f * m[1];
        u[base + 1][base] += f * m[2];
        u[base + 1][base + 1] += f * m[3];
    }
}

//! The start of an estimate with a motion model (math.md §11, "Start"): the biases β₀
//! (from the rows of known targets, else from the per-scan estimator where scans exist,
//! else zero) and each target fitted alone at β₀ by the pseudo-linear equations of its
//! bearings, `(x − s_x) cos θ − (y − s_y) sin θ = 0` with `θ = z − β₀`, which are linear in
//! the state: a 4×4 least-squares problem for CV, the block-tridiagonal system with the
//! prior for NCV. The equation's residual is `ρ sin(θ_true − θ)`, so the fit is reweighted
//! by `w / ρ²` with the ranges `ρ` of the previous fit (twice).

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use crate::Point;
use crate::angle::wrap_pi;
use crate::measurement_model::AzimuthRow;
use crate::measurements::Measurements;
use crate::ml::MlConfig;
use crate::nuisance::block::{Flags, NuisanceBlocks, Sums, Trial};
use crate::nuisance::mat4::{
    M4, V4, ZERO4, cholesky, dot, inverse_spd, mul_vec, solve_lower, solve_lower_t,
};
use crate::nuisance::ncv::{merge_ncv_states, prior_blocks, range2};
use crate::nuisance::track::{TrackKind, TrackState, Tracks};
use crate::sensor::Sensor;

/// Reweighted fits after the first.
const REWEIGHTS: usize = 2;

/// β₀ per sensor: the circular mean of `z − h(p_known)` over the rows of known targets
/// where a sensor has any; otherwise the per-unit estimate where a unit (scan, or equal
/// times) is seen by three sensors; otherwise 0. Also the per-unit positions, when that
/// estimate was made.
pub(crate) fn start_biases(
    cfg: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
    tracks: &Tracks<'_>,
) -> (Vec<f64>, Option<Vec<Option<Point>>>) {
    let n = sensors.len();
    let scan = if n >= 3 && m.units().any(|u| u.len() >= 3) {
        crate::ml::motion::estimate::per_scan_start(cfg, sensors, m)
    } else {
        None
    };
    let (mut beta, positions) = match scan {
        Some((b, p)) => (b, Some(p)),
        None => (vec![0.0; n], None),
    };
    let mut sums = vec![(0.0f64, 0.0f64, 0usize); n];
    for tr in &tracks.targets {
        if !matches!(tr.kind, TrackKind::Known | TrackKind::KnownStd) {
            continue;
        }
        for unit in tr.units.clone() {
            let p = tracks.known[unit];
            for row in tracks.rows_of(unit) {
                let i = tracks.sensors[row] as usize;
                let si = tracks.stations[row] as usize;
                let z = m.azimuths_rad()[row];
                let d = wrap_pi(z - tracks.table.azimuth(si, p[0], p[1]));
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
    (beta, positions)
}

/// The NCV start of target `j` from positions of its units (a per-scan or CV estimate):
/// the states merged by those positions, each at its first unit's position with the
/// velocity of the positions around it. `None` for other kinds, or when a unit of the
/// target has no position.
pub(crate) fn start_from_positions(
    tracks: &mut Tracks<'_>,
    j: usize,
    positions: &[Option<Point>],
) -> Option<Vec<V4>> {
    let tr = tracks.targets[j].clone();
    let TrackKind::Ncv { q } = tr.kind else {
        return None;
    };
    let pos: Vec<Point> = tr
        .units
        .clone()
        .map(|u| positions[u])
        .collect::<Option<_>>()?;
    let at = |u: usize| pos[u - tr.units.start];
    merge_ncv_states(tracks, j, q, &at);
    let times = &tracks.times;
    let tr = &tracks.targets[j];
    let velocity = |a: usize, b: usize| {
        let d = times[b] - times[a];
        Point::new((at(b).x - at(a).x) / d, (at(b).y - at(a).y) / d)
    };
    let (first, last) = (tr.units.start, tr.units.end - 1);
    Some(
        (0..tr.n_states())
            .map(|k| {
                let u = tr.state_units(k).start;
                let v = if u < last {
                    velocity(u, u + 1)
                } else {
                    velocity(first.max(u.saturating_sub(1)), u)
                };
                let p = at(u);
                [p.x, v.x, p.y, v.y]
            })
            .collect(),
    )
}

/// The pseudo-linear equation of a row at the biases `beta`: its station, `a = (u_y, −u_x)`
/// and `b = a · s` for the line of position through the station `s` along the frame
/// direction `u` of `θ = z − β` (`u = (sin θ, cos θ)` on a plane, so `a = (cos θ, −sin θ)`;
/// in a geodetic field the direction at the station, math.md §13, the line straight in
/// the frame: a start only).
fn equation(tracks: &Tracks<'_>, beta: &[f64], row: usize) -> (usize, f64, f64, f64) {
    let i = tracks.sensors[row] as usize;
    let si = tracks.stations[row] as usize;
    let (sz, cz) = tracks.trig[row];
    let (sb, cb) = beta[i].sin_cos();
    let (st, ct) = (sz * cb - cz * sb, cz * cb + sz * sb);
    let u = tracks.table.direction(si, st, ct);
    let (ax, ay) = (u.y, -u.x);
    (
        si,
        ax,
        ay,
        ax * tracks.table.x[si] + ay * tracks.table.y[si],
    )
}

/// The reweighted pseudo-linear constant-velocity fit of the units `units` around `t0`.
fn cv_pseudo_linear(
    tracks: &Tracks<'_>,
    units: std::ops::Range<usize>,
    t0: f64,
    beta: &[f64],
) -> Option<V4> {
    let mut s: Option<V4> = None;
    for _ in 0..=REWEIGHTS {
        let mut u = ZERO4;
        let mut g = [0.0; 4];
        for unit in units.clone() {
            let tau = tracks.times[unit] - t0;
            for row in tracks.rows_of(unit) {
                let (i, ax, ay, b) = equation(tracks, beta, row);
                let w = tracks.table.w[i]
                    / s.map_or(1.0, |s| {
                        range2(tracks, i, s[0] + s[1] * tau, s[2] + s[3] * tau)
                    });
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
    s
}

/// The start of target `j` at the biases `beta`: CV one state, NCV one per state (after
/// merging close times), known none; `None` when its pseudo-linear system is singular (its
/// bearings do not determine its track).
pub(crate) fn start_state(tracks: &mut Tracks<'_>, j: usize, beta: &[f64]) -> Option<Vec<V4>> {
    let tr = tracks.targets[j].clone();
    match tr.kind {
        TrackKind::Known => Some(Vec::new()),
        TrackKind::KnownStd => Some(
            tr.units
                .clone()
                .map(|u| {
                    let k = tracks.known[u];
                    [k[0], 0.0, k[1], 0.0]
                })
                .collect(),
        ),
        TrackKind::Cv => cv_pseudo_linear(tracks, tr.units.clone(), tr.t0, beta).map(|s| vec![s]),
        TrackKind::Ncv { q } => {
            // Ranges for the merge window from a constant-velocity fit, then from the
            // NCV fit itself (once more if that moves the window).
            let cv = cv_pseudo_linear(tracks, tr.units.clone(), tr.t0, beta)?;
            let times = tracks.times.clone();
            merge_ncv_states(tracks, j, q, &|u| {
                let tau = times[u] - tr.t0;
                Point::new(cv[0] + cv[1] * tau, cv[2] + cv[3] * tau)
            });
            let mut s: Option<Vec<V4>> = None;
            for _ in 0..=REWEIGHTS {
                s = Some(ncv_pseudo_linear(tracks, j, q, beta, s.as_deref())?);
            }
            let s = s?;
            let before = tracks.targets[j].n_states();
            let tj = tracks.targets[j].clone();
            merge_ncv_states(tracks, j, q, &|u| {
                let (sk, tau) = crate::ml::motion::result::ncv_state_of(&tj, &times, &s, u);
                Point::new(sk[0] + tau * sk[1], sk[2] + tau * sk[3])
            });
            if tracks.targets[j].n_states() == before
                && tracks.targets[j].state_first == tj.state_first
            {
                return Some(s);
            }
            let mut s: Option<Vec<V4>> = None;
            for _ in 0..=REWEIGHTS {
                s = Some(ncv_pseudo_linear(tracks, j, q, beta, s.as_deref())?);
            }
            s
        }
    }
}

/// One weighted pseudo-linear NCV smoothing of target `j` over its states (weights from
/// the states `prev` when given).
fn ncv_pseudo_linear(
    tracks: &Tracks<'_>,
    j: usize,
    q: f64,
    beta: &[f64],
    prev: Option<&[V4]>,
) -> Option<Vec<V4>> {
    let tr = &tracks.targets[j];
    let t_count = tr.n_states();
    let mut ls: Vec<M4> = Vec::with_capacity(t_count);
    let mut xs: Vec<M4> = Vec::with_capacity(t_count);
    let mut ys: Vec<V4> = Vec::with_capacity(t_count);
    for k in 0..t_count {
        let tk = tr.state_time[k];
        let mut u = ZERO4;
        let mut g = [0.0; 4];
        for unit in tr.state_units(k) {
            let tau = tracks.times[unit] - tk;
            for row in tracks.rows_of(unit) {
                let (i, ax, ay, b) = equation(tracks, beta, row);
                let w = tracks.table.w[i]
                    / prev.map_or(1.0, |p| {
                        range2(tracks, i, p[k][0] + tau * p[k][1], p[k][2] + tau * p[k][3])
                    });
                let jac = [ax, tau * ax, ay, tau * ay];
                for a in 0..4 {
                    for c in 0..4 {
                        u[a][c] += w * jac[a] * jac[c];
                    }
                    g[a] += w * jac[a] * b;
                }
            }
        }
        let mut bk = ZERO4;
        if k > 0 {
            let d = tk - tr.state_time[k - 1];
            let (qi, _, qif) = prior_blocks(q, d);
            add(&mut u, &qi, 1.0);
            add(&mut bk, &qif, -1.0);
        }
        if k + 1 < t_count {
            let d = tr.state_time[k + 1] - tk;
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
    s.iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
        .then_some(s)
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

/// Most Gauss–Newton steps of a target alone at the start biases.
const REFINE_STEPS: usize = 8;

/// Levenberg–Marquardt on the target's own unknowns at the biases of `rows` (offsets
/// zero), from its pseudo-linear start, while the cost falls by more than 1e-6 of itself
/// (math.md §11, "Start"): the joint iteration then starts next to the targets' optimum for
/// β₀, where its first steps are nearly linear.
pub(crate) fn refine_at_fixed_biases(
    tracks: &Tracks<'_>,
    st: &mut TrackState,
    rows: &[AzimuthRow],
) {
    if tracks.targets[st.target as usize].kind == TrackKind::Known {
        return;
    }
    let ng = tracks.ng;
    let zeros = vec![0.0; ng];
    let mut work = tracks.work(std::slice::from_ref(st));
    let mut sums = Sums::new(ng);
    tracks.settle::<false>(st, rows, Flags::default(), false, &mut work, &mut sums);
    let mut cost = sums.cost;
    if !cost.is_finite() {
        return;
    }
    let mut out = st.clone();
    let mut lambda = 1e-3;
    for _ in 0..REFINE_STEPS {
        sums.clear();
        tracks.reduce_damped(st, lambda, &mut work, &mut sums);
        let trial = Trial {
            dbeta: &zeros,
            rows,
            lambda,
            reduce: false,
            stored: false,
        };
        sums.clear();
        tracks.trial::<false>(st, &mut out, &trial, Flags::default(), &mut work, &mut sums);
        if sums.cost.is_finite() && sums.cost < cost {
            let gain = cost - sums.cost;
            std::mem::swap(st, &mut out);
            cost = sums.cost;
            lambda = (lambda / 3.0).max(1e-12);
            if gain <= 1e-6 * cost {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
}

//! The dense reference for the motion-model tests (math.md §11): an independent
//! Levenberg–Marquardt over every unknown (biases, offsets, every target parameter; the NCV
//! prior as whitened residuals), the simulation of timestamped measurements, and the shared
//! fixtures and assertions of `motion.rs` and `motion_end_to_end.rs`.

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::measurements::TimedRecord;
use crate::motion::{Motion, MotionConfig};
use crate::time::{TimeFormat, Timestamp};
use nalgebra::Matrix2;
use rand::RngExt;
use rand_distr::StandardNormal;

/// An epoch-sized reference, so that the tests exercise exact time differences.
pub(super) const EPOCH_NS: i64 = 1_765_000_000_000_000_000;

/// A target's true position at time `t` (seconds).
pub(super) type Path = Box<dyn Fn(f64) -> Point>;

/// Timestamped measurements: every target seen by sensor `i` at the stamped times
/// `schedule[i]`, taken at `t − offsets[i]`, with bias `β_i` and noise `noise · σ_i`.
pub(super) fn timed(
    sensors: &[Sensor],
    paths: &[(&str, &Path)],
    schedule: &[Vec<f64>],
    offsets: &[f64],
    noise: f64,
    seed: u64,
) -> Measurements {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut records = Vec::new();
    for (label, path) in paths {
        for (i, s) in sensors.iter().enumerate() {
            for &t in &schedule[i] {
                let p = path(t - offsets[i]);
                let e: f64 = rng.sample(StandardNormal);
                records.push(TimedRecord {
                    target: label.to_string(),
                    time: Timestamp(EPOCH_NS + (t * 1e9).round() as i64),
                    sensor: i,
                    azimuth_rad: wrap_pi(
                        azimuth(&s.position, &p)
                            + s.bias_rad.unwrap_or(0.0)
                            + noise * s.sigma_rad * e,
                    ),
                });
            }
        }
    }
    Measurements::from_timed_records(sensors.len(), &records, TimeFormat::Seconds, None).unwrap()
}

/// The dense reference: minimises the same MAP cost over every unknown, from the start
/// `theta` (globals, then each target's parameters in the estimator's order). Returns
/// the globals, their covariance (the global block of the inverse of `JᵀJ`) and the cost.
pub(super) struct Dense<'a> {
    pub sensors: &'a [Sensor],
    pub m: &'a Measurements,
    pub motion: Motion,
    pub q: f64,
    pub offset_of: Vec<Option<usize>>,
    pub scan_period: f64,
    /// NCV: per target, the first unit of each state (the estimator's merged times); `None`
    /// for a state per unit.
    pub groups: Option<Vec<Vec<usize>>>,
    /// The azimuth `h(station, p)` of a target at the frame point `p` from a station (its
    /// Jacobian by central differences); `None`: the planar azimuth from the sensor.
    pub model: Option<&'a dyn Fn(usize, Point) -> f64>,
}

impl Dense<'_> {
    fn ng(&self) -> usize {
        self.sensors.len() + self.offset_of.iter().flatten().count()
    }

    /// Each target's units (contiguous).
    fn targets(&self) -> Vec<std::ops::Range<usize>> {
        let keys = self.m.unit_keys();
        let mut out = Vec::new();
        let mut u = 0;
        while u < keys.len() {
            let mut e = u;
            while e < keys.len() && keys[e].target == keys[u].target {
                e += 1;
            }
            out.push(u..e);
            u = e;
        }
        out
    }

    /// The first unit of each state of target `t` (units `units`).
    fn firsts(&self, t: usize, units: &std::ops::Range<usize>) -> Vec<usize> {
        match (&self.groups, self.motion) {
            (Some(g), Motion::Ncv) => g[t].clone(),
            _ => units.clone().collect(),
        }
    }

    fn time(&self, u: usize) -> f64 {
        self.m.unit_time_s(u, self.scan_period)
    }

    fn residuals(&self, theta: &DVector<f64>, jac: Option<&mut DMatrix<f64>>) -> DVector<f64> {
        let n = self.sensors.len();
        let ng = self.ng();
        let mut res = Vec::new();
        let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut base = ng;
        for (ti, units) in self.targets().into_iter().enumerate() {
            let t0 = units.clone().map(|u| self.time(u)).sum::<f64>() / units.len() as f64;
            let firsts = self.firsts(ti, &units);
            let state_of = |u: usize| firsts.partition_point(|&f| f <= u) - 1;
            for u in units.clone() {
                let k = state_of(u);
                let tk = self.time(firsts[k]);
                let unit = self.m.unit(u);
                for ((&i, &z), &station) in
                    unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations)
                {
                    let i = i as usize;
                    let s = &self.sensors[i];
                    let sw = 1.0 / s.sigma_rad;
                    let d = self.offset_of[i].map_or(0.0, |o| theta[n + o]);
                    let (p, v, idx, tau) = match self.motion {
                        Motion::Cv => {
                            let tau = self.time(u) - d - t0;
                            let th = theta.rows(base, 4);
                            (
                                Point::new(th[0] + th[1] * tau, th[2] + th[3] * tau),
                                (th[1], th[3]),
                                [base, base + 1, base + 2, base + 3],
                                tau,
                            )
                        }
                        _ => {
                            let b = base + 4 * k;
                            let tau = self.time(u) - tk;
                            (
                                Point::new(
                                    theta[b] + tau * theta[b + 1],
                                    theta[b + 2] + tau * theta[b + 3],
                                ),
                                (theta[b + 1], theta[b + 3]),
                                [b, b + 1, b + 2, b + 3],
                                tau,
                            )
                        }
                    };
                    let (h, az) = match self.model {
                        None => (
                            crate::geometry::bearing_jacobian(&s.position, &p),
                            azimuth(&s.position, &p),
                        ),
                        Some(model) => {
                            let f = |dx: f64, dy: f64| {
                                model(station as usize, Point::new(p.x + dx, p.y + dy))
                            };
                            let d = 1e-4;
                            let hx = wrap_pi(f(d, 0.0) - f(-d, 0.0)) / (2.0 * d);
                            let hy = wrap_pi(f(0.0, d) - f(0.0, -d)) / (2.0 * d);
                            (nalgebra::RowVector2::new(hx, hy), f(0.0, 0.0))
                        }
                    };
                    res.push(sw * wrap_pi(z - theta[i] - az));
                    let mut row = vec![(i, -sw), (idx[0], -sw * h[0]), (idx[2], -sw * h[1])];
                    row.push((idx[1], -sw * h[0] * tau));
                    row.push((idx[3], -sw * h[1] * tau));
                    if let Some(o) = self.offset_of[i] {
                        row.push((n + o, sw * (h[0] * v.0 + h[1] * v.1)));
                    }
                    rows.push(row);
                }
                let last_of_state = k + 1 < firsts.len() && firsts[k + 1] == u + 1;
                if self.motion == Motion::Ncv && last_of_state {
                    let dt = self.time(u + 1) - tk;
                    let qm =
                        Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * self.q;
                    let r = qm
                        .try_inverse()
                        .unwrap()
                        .cholesky()
                        .unwrap()
                        .l()
                        .transpose();
                    for axis in 0..2 {
                        let a = base + 4 * k + 2 * axis;
                        let b = a + 4;
                        let e = [
                            theta[b] - theta[a] - dt * theta[a + 1],
                            theta[b + 1] - theta[a + 1],
                        ];
                        for rr in 0..2 {
                            res.push(r[(rr, 0)] * e[0] + r[(rr, 1)] * e[1]);
                            // ∂e0/∂(p, v, p', v') = (−1, −Δ, 1, 0); ∂e1 = (0, −1, 0, 1).
                            rows.push(vec![
                                (a, -r[(rr, 0)]),
                                (a + 1, -r[(rr, 0)] * dt - r[(rr, 1)]),
                                (b, r[(rr, 0)]),
                                (b + 1, r[(rr, 1)]),
                            ]);
                        }
                    }
                }
            }
            base += match self.motion {
                Motion::Cv => 4,
                _ => 4 * firsts.len(),
            };
        }
        if let Some(j) = jac {
            *j = DMatrix::zeros(res.len(), theta.len());
            for (r, row) in rows.iter().enumerate() {
                for &(c, v) in row {
                    j[(r, c)] += v;
                }
            }
        }
        DVector::from_vec(res)
    }

    pub fn solve(&self, theta: DVector<f64>) -> (DVector<f64>, DMatrix<f64>, f64) {
        let (theta, cov, cost) = self.solve_all(theta);
        (theta.rows(0, self.ng()).into_owned(), cov, cost)
    }

    /// [`Dense::solve`] with every unknown of the optimum (the globals, then the targets').
    pub fn solve_all(&self, mut theta: DVector<f64>) -> (DVector<f64>, DMatrix<f64>, f64) {
        let mut jac = DMatrix::zeros(0, 0);
        let mut r = self.residuals(&theta, Some(&mut jac));
        let mut cost = r.norm_squared();
        let mut mu = 1e-6;
        for _ in 0..500 {
            let a = jac.transpose() * &jac;
            let g = -(jac.transpose() * &r);
            let mut am = a.clone();
            for i in 0..am.nrows() {
                am[(i, i)] *= 1.0 + mu;
            }
            let Some(step) = scaled_solve(&am, &g) else {
                mu *= 10.0;
                continue;
            };
            let trial = &theta + &step;
            let mut jt = DMatrix::zeros(0, 0);
            let rt = self.residuals(&trial, Some(&mut jt));
            let ct = rt.norm_squared();
            let small = step.amax() <= 1e-15 * (1.0 + theta.amax());
            if ct <= cost {
                theta = trial;
                r = rt;
                jac = jt;
                cost = ct;
                mu = (mu / 10.0).max(1e-12);
            } else {
                mu *= 10.0;
            }
            if small {
                break;
            }
        }
        // Near the optimum the cost changes by less than its rounding and LM rejects good
        // steps: finish with plain Gauss–Newton steps (a contraction there).
        for _ in 0..30 {
            let a = jac.transpose() * &jac;
            let g = -(jac.transpose() * &r);
            // Undamped, the matrix of a barely determined bias may lose definiteness to
            // rounding: then the LM iterate is the answer.
            let Some(step) = scaled_solve(&a, &g) else {
                break;
            };
            theta += &step;
            r = self.residuals(&theta, Some(&mut jac));
            if step.amax() <= 1e-16 * (1.0 + theta.amax()) {
                break;
            }
        }
        cost = r.norm_squared();
        let info = jac.transpose() * &jac;
        let ng = self.ng();
        let cov = info
            .try_inverse()
            .unwrap()
            .view((0, 0), (ng, ng))
            .into_owned();
        (theta, cov, cost)
    }
}

impl Dense<'_> {
    /// The Gauss–Newton step of every unknown at `theta` and the covariance of the globals
    /// there (the global block of `(JᵀJ)⁻¹`): at an optimum over the other unknowns, the
    /// globals' step in units of their standard deviations is their score test.
    pub fn step_at(&self, theta: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let mut jac = DMatrix::zeros(0, 0);
        let r = self.residuals(theta, Some(&mut jac));
        let a = jac.transpose() * &jac;
        let g = -(jac.transpose() * &r);
        let step = scaled_solve(&a, &g).expect("a positive definite information");
        let ng = self.ng();
        let cov = a.try_inverse().unwrap().view((0, 0), (ng, ng)).into_owned();
        (step, cov)
    }
}

/// `A x = g` by Cholesky of `A` scaled to unit diagonal (the unknowns' scales differ by
/// orders of magnitude: radians, seconds, kilometres, kilometres per second).
/// `None` when the scaled matrix is not numerically positive definite.
fn scaled_solve(a: &DMatrix<f64>, g: &DVector<f64>) -> Option<DVector<f64>> {
    let d = a.diagonal().map(|v| 1.0 / v.sqrt());
    let scaled = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * d[i] * d[j]);
    let y = scaled.cholesky()?.solve(&g.component_mul(&d));
    Some(y.component_mul(&d))
}

/// The dense start from the truth: the true globals, then each target's true parameters.
pub(super) fn truth_start(d: &Dense<'_>, offsets: &[f64], paths: &[&Path]) -> DVector<f64> {
    let mut theta: Vec<f64> = d
        .sensors
        .iter()
        .map(|s| s.bias_rad.unwrap_or(0.0))
        .collect();
    for (i, o) in d.offset_of.iter().enumerate() {
        if o.is_some() {
            theta.push(offsets[i]);
        }
    }
    for (ti, (units, path)) in d.targets().into_iter().zip(paths).enumerate() {
        let vel = |t: f64| {
            let (a, b) = (path(t - 1e-4), path(t + 1e-4));
            ((b.x - a.x) / 2e-4, (b.y - a.y) / 2e-4)
        };
        match d.motion {
            Motion::Cv => {
                let t0 = units.clone().map(|u| d.time(u)).sum::<f64>() / units.len() as f64;
                let (p, v) = (path(t0), vel(t0));
                theta.extend([p.x, v.0, p.y, v.1]);
            }
            _ => {
                for u in d.firsts(ti, &units) {
                    let t = d.time(u);
                    let (p, v) = (path(t), vel(t));
                    theta.extend([p.x, v.0, p.y, v.1]);
                }
            }
        }
    }
    DVector::from_vec(theta)
}

/// `scenarios/async_four.toml` (four asynchronous sensors, clock offsets +2, −3, +4.5 s).
pub(super) fn async_four() -> crate::scenario::Scenario {
    crate::scenario::load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap()
}

pub(super) fn biased_paper_sensors() -> Vec<Sensor> {
    paper_sensors()
}

pub(super) fn straight(x0: f64, y0: f64, vx: f64, vy: f64) -> Path {
    Box::new(move |t| Point::new(x0 + vx * t, y0 + vy * t))
}

pub(super) fn estimate_with(
    m: &Measurements,
    sensors: &[Sensor],
    motion: MotionConfig,
) -> Estimate {
    MlConfig::default()
        .motion(motion)
        .check()
        .unwrap()
        .estimate(sensors, m)
        .unwrap()
}

pub(super) fn motion_details(e: &Estimate) -> &crate::motion::MotionDetails {
    match &e.details {
        MethodDetails::Ml(d) => d.motion.as_deref().unwrap(),
        _ => panic!("not ML"),
    }
}

/// Asserts agreement with the dense reference: globals to `1e-9°` (biases; offsets to
/// 1e-9 s), covariances to 1e-6 relative, the cost to 1e-9 relative.
pub(super) fn assert_matches_dense(
    e: &Estimate,
    dense: &(DVector<f64>, DMatrix<f64>, f64),
    n: usize,
) {
    assert!(e.converged(), "{:?}", e.termination);
    let cov = &motion_details(e).covariance.joint();
    let g = e.bias_rad.len();
    assert_eq!(g, n);
    for i in 0..n {
        let d = (e.bias_rad[i] - dense.0[i]).to_degrees().abs();
        assert!(d < 1e-9, "bias {i}: {d:e}°");
    }
    let md = motion_details(e);
    for a in 0..dense.0.len() {
        if a >= n {
            let got = cov_offset_value(md, a - n);
            assert!(
                (got - dense.0[a]).abs() < 1e-9,
                "offset {}: {got} vs {}",
                a - n,
                dense.0[a]
            );
        }
        for b in 0..dense.0.len() {
            let (x, y) = (cov[(a, b)], dense.1[(a, b)]);
            let scale = (dense.1[(a, a)] * dense.1[(b, b)]).sqrt();
            assert!(
                (x - y).abs() <= 1e-6 * scale,
                "cov ({a},{b}): {x:e} vs {y:e}"
            );
        }
    }
    let c = e.cost.unwrap();
    assert!(
        (c - dense.2).abs() <= 1e-9 * dense.2,
        "cost {c} vs {}",
        dense.2
    );
}

/// The `o`-th estimated offset (sensor order, reference left out).
pub(super) fn cov_offset_value(md: &crate::motion::MotionDetails, o: usize) -> f64 {
    let mut k = 0;
    for (v, s) in md.time_offset_s.iter().zip(&md.time_offset_std_s) {
        if let (Some(v), Some(s)) = (v, s)
            && *s > 0.0
        {
            if k == o {
                return *v;
            }
            k += 1;
        }
    }
    panic!("no offset {o}")
}

/// Asynchronous schedules: sensor `i` every `period[i]` seconds from `phase[i]`.
pub(super) fn async_schedule(periods: &[f64], phases: &[f64], until: f64) -> Vec<Vec<f64>> {
    periods
        .iter()
        .zip(phases)
        .map(|(&p, &ph)| {
            let mut v = Vec::new();
            let mut t = ph;
            while t < until {
                v.push((t * 1000.0).round() / 1000.0);
                t += p;
            }
            v
        })
        .collect()
}

pub(super) fn paper_path() -> Path {
    Box::new(|t| Point::new(130.0 + 150.0 * (0.06 * t).sin(), 30.0 - 5.0 * t))
}

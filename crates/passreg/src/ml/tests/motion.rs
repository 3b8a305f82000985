//! Motion models (math.md §11) against an independent dense Levenberg–Marquardt over every
//! unknown (biases, offsets, every target parameter; the NCV prior as whitened residuals).

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::measurements::TimedRecord;
use crate::ml::{KnownPoint, KnownTracks, Motion, MotionConfig, TimeKey};
use crate::time::{TimeFormat, Timestamp};
use nalgebra::Matrix2;
use rand::RngExt;
use rand_distr::StandardNormal;

/// An epoch-sized reference, so that the tests exercise exact time differences.
const EPOCH_NS: i64 = 1_765_000_000_000_000_000;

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
                for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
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
                    let h = crate::geometry::bearing_jacobian(&s.position, &p);
                    res.push(sw * wrap_pi(z - theta[i] - azimuth(&s.position, &p)));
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

    pub fn solve(&self, mut theta: DVector<f64>) -> (DVector<f64>, DMatrix<f64>, f64) {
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
        (theta.rows(0, ng).into_owned(), cov, cost)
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

fn biased_paper_sensors() -> Vec<Sensor> {
    paper_sensors()
}

fn straight(x0: f64, y0: f64, vx: f64, vy: f64) -> Path {
    Box::new(move |t| Point::new(x0 + vx * t, y0 + vy * t))
}

fn estimate_with(m: &Measurements, sensors: &[Sensor], motion: MotionConfig) -> Estimate {
    MlConfig::default()
        .motion(motion)
        .check()
        .unwrap()
        .estimate(sensors, m)
        .unwrap()
}

fn motion_details(e: &Estimate) -> &crate::ml::MotionDetails {
    match &e.details {
        MethodDetails::Ml(d) => d.motion.as_deref().unwrap(),
        _ => panic!("not ML"),
    }
}

/// Asserts agreement with the dense reference: globals to `1e-9°` (biases; offsets to
/// 1e-9 s), covariances to 1e-6 relative, the cost to 1e-9 relative.
fn assert_matches_dense(e: &Estimate, dense: &(DVector<f64>, DMatrix<f64>, f64), n: usize) {
    assert!(e.converged(), "{:?}", e.termination);
    let cov = &motion_details(e).covariance_global;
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
fn cov_offset_value(md: &crate::ml::MotionDetails, o: usize) -> f64 {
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

#[test]
fn cv_on_scans_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 30.0, 0.0, -5.0);
    let b = straight(50.0, -50.0, 3.0, 2.0);
    let schedule: Vec<Vec<f64>> = (0..3)
        .map(|_| (1..=40).map(|k| k as f64).collect())
        .collect();
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        1,
    );
    let cfg = MotionConfig {
        motion: Motion::Cv,
        ..Default::default()
    };
    let e = estimate_with(&m, &sensors, cfg);
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
    assert_eq!(motion_details(&e).target_parameters, 8);
}

/// Asynchronous schedules: sensor `i` every `period[i]` seconds from `phase[i]`.
fn async_schedule(periods: &[f64], phases: &[f64], until: f64) -> Vec<Vec<f64>> {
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

#[test]
fn cv_on_asynchronous_data_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 80.0, 0.5, -4.0);
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 40.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        2,
    );
    // No two rows share a time: there is no per-scan alternative.
    assert!(m.units().all(|u| u.len() == 1));
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Cv,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn cv_with_clock_offsets_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 80.0, 0.5, -4.0);
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let c = straight(250.0, 50.0, -4.0, -1.0);
    let offsets = [0.0, 2.5, -1.75];
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 40.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b), ("c", &c)],
        &schedule,
        &offsets,
        1.0,
        3,
    );
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Cv,
            estimate_time_offsets: true,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Cv,
        q: 1.0,
        offset_of: vec![None, Some(0), Some(1)],
        scan_period: 1.0,
        groups: None,
    };
    let dense = d.solve(truth_start(&d, &offsets, &[&a, &b, &c]));
    assert_matches_dense(&e, &dense, 3);
    let md = motion_details(&e);
    assert_eq!(md.time_offset_s[0], Some(0.0));
    assert!(md.time_offset_std_s[1].unwrap() > 0.0);
}

fn paper_path() -> Path {
    Box::new(|t| Point::new(130.0 + 150.0 * (0.06 * t).sin(), 30.0 - 5.0 * t))
}

#[test]
fn ncv_on_scans_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = paper_path();
    let schedule: Vec<Vec<f64>> = (0..3)
        .map(|_| (1..=30).map(|k| k as f64).collect())
        .collect();
    let m = timed(&sensors, &[("", &a)], &schedule, &[0.0; 3], 1.0, 4);
    let q = 1.0;
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Ncv,
            process_noise: q,
            ..Default::default()
        },
    );
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Ncv,
        q,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: None,
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn ncv_on_asynchronous_data_matches_dense() {
    let sensors = biased_paper_sensors();
    let a = paper_path();
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 30.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        5,
    );
    let q = 0.5;
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::Ncv,
            process_noise: q,
            ..Default::default()
        },
    );
    // The estimator merged the times closer than its merge window: the same model here.
    let groups = motion_details(&e).ncv_states.clone();
    assert!(groups.iter().map(Vec::len).sum::<usize>() <= m.n_units());
    let d = Dense {
        sensors: &sensors,
        m: &m,
        motion: Motion::Ncv,
        q,
        offset_of: vec![None; 3],
        scan_period: 1.0,
        groups: Some(groups),
    };
    let dense = d.solve(truth_start(&d, &[0.0; 3], &[&a, &b]));
    assert_matches_dense(&e, &dense, 3);
}

#[test]
fn a_single_sensor_is_registered_by_a_known_track() {
    let sensors = vec![Sensor::from_degrees("S", 0.0, 0.0, 0.5, Some(3.0))];
    let a = straight(50.0, 20.0, 1.0, -0.5);
    let schedule = vec![(0..50).map(|k| k as f64 * 0.5).collect::<Vec<_>>()];
    let m = timed(&sensors, &[("gps", &a)], &schedule, &[0.0], 1.0, 6);
    let points = (0..=30)
        .map(|k| {
            let t = k as f64;
            let p = a(t);
            KnownPoint {
                target: "gps".into(),
                at: TimeKey::Time(Timestamp(EPOCH_NS + k * 1_000_000_000)),
                x: p.x,
                y: p.y,
                std: None,
            }
        })
        .collect();
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            motion: Motion::None,
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        },
    );
    // The ML estimate is the mean residual; its std σ/√N.
    let mean: f64 = m
        .units()
        .map(|u| {
            let p = a(m.unit_time_s(m.unit_keys().iter().position(|k| *k == u.key).unwrap(), 1.0));
            wrap_pi(u.azimuth_rad[0] - azimuth(&sensors[0].position, &p))
        })
        .sum::<f64>()
        / m.len() as f64;
    // Within the solver's step tolerance (1e-11 rad): the start, a circular mean, is that close.
    assert!(
        (e.bias_rad[0] - mean).abs() < 1.5e-11,
        "{} vs {mean}",
        e.bias_rad[0]
    );
    let std = e.std_rad()[0];
    assert!((std - sensors[0].sigma_rad / (m.len() as f64).sqrt()).abs() < 1e-12);
}

/// Randomized geometries, biases, tracks and schedules: every estimate that says
/// `converged` is the dense reference's optimum (started from the truth) to 1e-9° (or to
/// 1e-6 of its standard deviation where that is larger), or one of lower cost; the others
/// say they did not converge or are errors.
#[test]
fn random_cases_converged_means_right() {
    let (agreed, flagged) = random_cases(8, 14.0);
    assert!(
        agreed >= 6,
        "only {agreed} of 8 converged ({flagged} flagged)"
    );
}

/// The larger run: `cargo test --release -p passreg --lib random_cases_many -- --ignored --nocapture`.
#[test]
#[ignore]
fn random_cases_many() {
    let (agreed, flagged) = random_cases(200, 25.0);
    eprintln!("{agreed} converged and agreed with the dense reference, {flagged} flagged, of 200");
    assert!(agreed >= 150);
}

/// `count` random cases over `horizon` seconds; returns (converged and right, flagged).
fn random_cases(count: usize, horizon: f64) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut agreed, mut flagged) = (0, 0);
    for case in 0..count {
        let n = 3 + case % 3;
        let sensors: Vec<Sensor> = (0..n)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64 + rng.random_range(-0.3..0.3);
                Sensor::from_degrees(
                    format!("S{i}"),
                    100.0 * a.cos(),
                    100.0 * a.sin(),
                    rng.random_range(0.3..1.0),
                    Some(rng.random_range(-10.0..10.0)),
                )
            })
            .collect();
        let motion = if case % 2 == 0 {
            Motion::Cv
        } else {
            Motion::Ncv
        };
        let offsets_on = motion == Motion::Cv && case % 4 == 0;
        let offsets: Vec<f64> = (0..n)
            .map(|i| {
                if offsets_on && i > 0 {
                    rng.random_range(-3.0..3.0)
                } else {
                    0.0
                }
            })
            .collect();
        let paths: Vec<Path> = (0..1 + case % 2)
            .map(|_| {
                straight(
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-2.0..2.0),
                    rng.random_range(-2.0..2.0),
                )
            })
            .collect();
        let periods: Vec<f64> = (0..n).map(|_| rng.random_range(0.8..1.6)).collect();
        let phases: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.8)).collect();
        let schedule = async_schedule(&periods, &phases, horizon);
        let labels = ["p", "q"];
        let named: Vec<(&str, &Path)> = paths
            .iter()
            .enumerate()
            .map(|(j, p)| (labels[j], p))
            .collect();
        let m = timed(
            &sensors,
            &named,
            &schedule,
            &offsets,
            1.0,
            100 + case as u64,
        );
        let q = 0.2;
        let cfg = MotionConfig {
            motion,
            process_noise: q,
            estimate_time_offsets: offsets_on,
            ..Default::default()
        };
        let e = match MlConfig::default()
            .motion(cfg)
            .check()
            .unwrap()
            .estimate(&sensors, &m)
        {
            Ok(e) => e,
            Err(Error::NotObservable { .. }) => {
                flagged += 1;
                continue;
            }
            Err(other) => panic!("case {case}: {other}"),
        };
        if !e.converged() {
            flagged += 1;
            continue;
        }
        let groups = motion_details(&e).ncv_states.clone();
        let d = Dense {
            sensors: &sensors,
            m: &m,
            motion,
            q,
            offset_of: (0..n)
                .map(|i| (offsets_on && i > 0).then(|| i - 1))
                .collect(),
            scan_period: 1.0,
            groups: (motion == Motion::Ncv).then_some(groups),
        };
        let path_refs: Vec<&Path> = paths.iter().collect();
        let dense = d.solve(truth_start(&d, &offsets, &path_refs));
        let worst = (0..n)
            .map(|i| (e.bias_rad[i] - dense.0[i]).to_degrees().abs())
            .fold(0.0, f64::max);
        // In units of the bias std: where the geometry barely determines a bias, the two
        // solvers' rounding (cost differences of 1e-15 relative) moves the optimum by more
        // than 1e-9° while staying a millionth of a standard deviation.
        let worst_sigma = (0..n)
            .map(|i| (e.bias_rad[i] - dense.0[i]).abs() / e.std_rad()[i])
            .fold(0.0, f64::max);
        let cost = e.cost.unwrap();
        assert!(
            worst < 1e-9 || worst_sigma < 1e-6 || cost < dense.2 * (1.0 - 1e-12),
            "case {case} ({motion:?}, offsets {offsets_on}): converged {worst:e}° \
             ({worst_sigma:e} σ) from the reference, cost {cost} vs {}",
            dense.2
        );
        agreed += 1;
    }
    (agreed, flagged)
}

/// `scenarios/async_four.toml`: asynchronous sensors with clock offsets, simulated by the
/// scenario machinery; CV with offsets recovers biases and offsets within a few of their
/// reported standard deviations, and the per-unit estimator has nothing to work on.
#[test]
fn async_four_scenario_end_to_end() {
    let s = crate::scenario::load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap();
    let clocks = s.clocks.clone().unwrap();
    let sim = crate::simulation::simulate(&s, &mut crate::simulation::run_rng(1, 0));
    let m = &sim.measurements;
    assert!(m.time_axis().is_some());
    assert!(
        m.units().all(|u| u.len() <= 2),
        "sensors should almost never share a time"
    );
    assert!(MlEstimator::new().estimate(&s.sensors, m).is_err());
    let e = estimate_with(
        m,
        &s.sensors,
        MotionConfig {
            motion: Motion::Cv,
            estimate_time_offsets: true,
            ..Default::default()
        },
    );
    assert!(e.converged());
    let std = e.std_rad();
    for (i, sensor) in s.sensors.iter().enumerate() {
        let z = (e.bias_rad[i] - sensor.bias_rad.unwrap()) / std[i];
        assert!(z.abs() < 4.0, "bias of {}: {z} σ", sensor.id);
    }
    let d = motion_details(&e);
    for (i, c) in clocks.iter().enumerate().skip(1) {
        let z = (d.time_offset_s[i].unwrap() - c.clock_offset_s) / d.time_offset_std_s[i].unwrap();
        assert!(z.abs() < 4.0, "offset of {}: {z} σ", s.sensors[i].id);
    }
}

/// Monte Carlo with a motion model (the library side of `montecarlo --motion`): the paper's
/// scenario with NCV q = 1 carries the NCV bound of math.md §9, and the estimates' RMSE is
/// near it; the asynchronous scenario carries its per-run bound.
#[test]
fn monte_carlo_with_a_motion_model() {
    use crate::montecarlo::{MonteCarloConfig, run_monte_carlo};
    use crate::settings::{EstimatorSettings, build_estimators};
    let motion = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1.0,
        ..Default::default()
    };
    let s = Scenario::paper();
    let settings = EstimatorSettings {
        motion: motion.clone(),
        ..EstimatorSettings::for_scenario(&s)
    };
    let est = build_estimators(&[crate::Method::Ml], &settings).unwrap();
    let cfg = MonteCarloConfig {
        runs: 80,
        seed: 5,
        scan_step: None,
        iteration_curve: false,
        motion,
        ..Default::default()
    };
    let r = run_monte_carlo(&s, &est, &cfg, None).unwrap();
    let bound = r.crlb.std_deg.clone().unwrap();
    for (b, want) in bound.iter().zip([0.1830, 0.1570, 0.2536]) {
        assert!((b - want).abs() < 1e-4, "{bound:?}");
    }
    let ml = &r.methods["ml"];
    assert_eq!(ml.converged, 80);
    for (sst, b) in ml.sensors.iter().zip(&bound) {
        let ratio = sst.rmse_deg.unwrap() / b;
        // 80 runs: the RMSE's relative sampling error is about 1/√160 = 8 %.
        assert!(
            (0.7..1.3).contains(&ratio),
            "{}: RMSE / bound {ratio}",
            sst.id
        );
    }

    let a = crate::scenario::load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap();
    let motion = MotionConfig {
        motion: Motion::Cv,
        estimate_time_offsets: true,
        ..Default::default()
    };
    let settings = EstimatorSettings {
        motion: motion.clone(),
        ..EstimatorSettings::default()
    };
    let est = build_estimators(&[crate::Method::Ml], &settings).unwrap();
    let cfg = MonteCarloConfig {
        runs: 20,
        seed: 2,
        scan_step: None,
        iteration_curve: false,
        motion,
        ..Default::default()
    };
    let r = run_monte_carlo(&a, &est, &cfg, None).unwrap();
    let bound = r
        .crlb
        .std_deg
        .clone()
        .expect("a bound for the asynchronous scenario");
    let ml = &r.methods["ml"];
    assert_eq!(ml.converged, 20);
    for (sst, b) in ml.sensors.iter().zip(&bound) {
        let ratio = sst.rmse_deg.unwrap() / b;
        assert!(
            (0.5..1.6).contains(&ratio),
            "{}: RMSE / bound {ratio}",
            sst.id
        );
    }
}

/// Known positions with an uncertainty (`std_x`, `std_y`): two sensors and a GPS-tracked
/// target whose positions carry 0.3 km / 0.5 km errors, against a dense LM over the biases
/// and every unit's position with the Gaussian prior as whitened residuals.
#[test]
fn uncertain_known_track_matches_dense() {
    let sensors = vec![
        Sensor::from_degrees("S", 0.0, 0.0, 0.5, Some(3.0)),
        Sensor::from_degrees("R", 60.0, -10.0, 0.8, Some(-2.0)),
    ];
    let a = straight(40.0, 30.0, 0.8, -0.4);
    let schedule = async_schedule(&[1.0, 1.5], &[0.0, 0.3], 40.0);
    let m = timed(&sensors, &[("gps", &a)], &schedule, &[0.0; 2], 1.0, 9);
    let (sx, sy) = (0.3, 0.5);
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // The known points: the truth plus their own error, at every unit's time.
    let known: Vec<(Point, Timestamp)> = (0..m.n_units())
        .map(|u| {
            let p = a(m.unit_time_s(u, 1.0));
            let (ex, ey): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
            (
                Point::new(p.x + sx * ex, p.y + sy * ey),
                m.unit_timestamp(u).unwrap(),
            )
        })
        .collect();
    let points = known
        .iter()
        .map(|(p, t)| KnownPoint {
            target: "gps".into(),
            at: TimeKey::Time(*t),
            x: p.x,
            y: p.y,
            std: Some((sx, sy)),
        })
        .collect();
    let e = estimate_with(
        &m,
        &sensors,
        MotionConfig {
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        },
    );
    assert!(e.converged());
    // Dense: θ = (β_S, β_R, p_1, …, p_T).
    let n = 2;
    let t_count = m.n_units();
    let residuals = |th: &DVector<f64>, jac: &mut DMatrix<f64>| -> DVector<f64> {
        let rows = m.len() + 2 * t_count;
        *jac = DMatrix::zeros(rows, n + 2 * t_count);
        let mut r = DVector::zeros(rows);
        let mut row = 0;
        for u in 0..t_count {
            let unit = m.unit(u);
            let p = Point::new(th[n + 2 * u], th[n + 2 * u + 1]);
            for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                let s = &sensors[i as usize];
                let sw = 1.0 / s.sigma_rad;
                let h = crate::geometry::bearing_jacobian(&s.position, &p);
                r[row] = sw * wrap_pi(z - th[i as usize] - azimuth(&s.position, &p));
                jac[(row, i as usize)] = -sw;
                jac[(row, n + 2 * u)] = -sw * h[0];
                jac[(row, n + 2 * u + 1)] = -sw * h[1];
                row += 1;
            }
            r[row] = (p.x - known[u].0.x) / sx;
            jac[(row, n + 2 * u)] = 1.0 / sx;
            r[row + 1] = (p.y - known[u].0.y) / sy;
            jac[(row + 1, n + 2 * u + 1)] = 1.0 / sy;
            row += 2;
        }
        r
    };
    let mut th = DVector::zeros(n + 2 * t_count);
    for i in 0..n {
        th[i] = sensors[i].bias_rad.unwrap();
    }
    for u in 0..t_count {
        th[n + 2 * u] = known[u].0.x;
        th[n + 2 * u + 1] = known[u].0.y;
    }
    let mut jac = DMatrix::zeros(0, 0);
    for _ in 0..40 {
        let r = residuals(&th, &mut jac);
        let step = (jac.transpose() * &jac)
            .cholesky()
            .unwrap()
            .solve(&(-(jac.transpose() * r)));
        th += &step;
        if step.amax() < 1e-15 {
            break;
        }
    }
    let r = residuals(&th, &mut jac);
    let cov = (jac.transpose() * &jac).try_inverse().unwrap();
    assert!(e.positions.iter().all(Option::is_some));
    for i in 0..n {
        let d = (e.bias_rad[i] - th[i]).to_degrees().abs();
        assert!(d < 1e-9, "bias {i}: {d:e}°");
        let c = e.covariance_rad2[(i, i)];
        assert!(
            (c - cov[(i, i)]).abs() <= 1e-6 * cov[(i, i)],
            "{c} vs {}",
            cov[(i, i)]
        );
    }
    assert!((e.cost.unwrap() - r.norm_squared()).abs() <= 1e-9 * r.norm_squared());
    assert_eq!(motion_details(&e).target_parameters, 0);
}

/// The measurement reader's `time` column: seconds at epoch size and ISO 8601 give the
/// same units, exact differences, errors that name line and field, and no mixing with
/// `scan`.
#[test]
fn the_reader_takes_a_time_column() {
    use crate::io::parse_measurements;
    let sensors = paper_sensors();
    let seconds =
        "time,sensor,azimuth_deg\n1765792800.125,A,10\n1765792800.125,B,20\n1765792801.126,A,11\n";
    let iso = "time,sensor,azimuth_deg\n2025-12-15T10:00:00.125Z,A,10\n2025-12-15T10:00:00.125Z,B,20\n2025-12-15T10:00:01.126Z,A,11\n";
    let a = parse_measurements(seconds.as_bytes(), "m.csv", &sensors).unwrap();
    let b = parse_measurements(iso.as_bytes(), "m.csv", &sensors).unwrap();
    assert_eq!(a.n_units(), 2);
    assert_eq!(a.unit(0).len(), 2);
    assert_eq!(a.unit_time_s(1, 1.0), 1.001);
    assert_eq!(a.time_axis().unwrap().epoch, b.time_axis().unwrap().epoch);
    assert_eq!(a.unit_keys(), b.unit_keys());
    assert_eq!(b.time_axis().unwrap().format, TimeFormat::Iso);
    let bad = "time,sensor,azimuth_deg\n1765792800.125,A,10\nyesterday,B,20\n";
    let e = parse_measurements(bad.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("m.csv:3: time \"yesterday\" is not a time"),
        "{e}"
    );
    let both = "time,scan,sensor,azimuth_deg\n1,1,A,10\n";
    let e = parse_measurements(both.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(e.contains("one or the other"), "{e}");
    let dup = "time,sensor,azimuth_deg\n5.5,A,10\n5.500,A,11\n";
    let e = parse_measurements(dup.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.csv:3") && e.contains("time 5.5") && e.contains("line 2"),
        "{e}"
    );
}

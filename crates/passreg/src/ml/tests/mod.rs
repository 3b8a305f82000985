//! Tests of the exact ML estimator: shared fixtures and an independent dense Newton solver
//! here, the estimates in `estimates.rs`, the kernels and starts in `kernels.rs`, the motion
//! models in `motion.rs` and `motion_end_to_end.rs` (their dense reference and fixtures in
//! `motion_reference.rs`).

use super::evaluate::Evaluator;
use super::per_unit::position::{UnitPositions, UnitState, UnitSums};
use super::per_unit::start::{Start, needs_two_stages};
use super::*;
use crate::angle::wrap_pi;
use crate::config::Config;
use crate::geometry::azimuth;
use crate::information::SensorTable;
use crate::measurement_model::series::residual;
use crate::measurement_model::{AzimuthRow as Row, PlanarAzimuth};
use crate::measurements::Record;
use crate::nuisance::block::{Flags, NuisanceBlocks, Sums, Trial};
use crate::scenario::Scenario;
use crate::simulation::simulate_trajectory;
use crate::trajectory::{Trajectory, TrajectoryPoint};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

mod at_sensor;
mod estimates;
mod geodetic;
mod kernels;
mod leverage;
mod models;
mod motion;
mod motion_end_to_end;
mod motion_geodetic;
mod motion_reference;
mod moving;
mod ncv_clocks;
mod priors;
mod robust_motion;
mod score;

/// The rows of `blocks` at the biases `beta`.
pub(super) fn rows_at(blocks: &UnitPositions<'_>, beta: &[f64]) -> Vec<Row> {
    let mut rows = blocks.rows();
    for (r, b) in rows.iter_mut().zip(beta) {
        (r.sb, r.cb) = b.sin_cos();
    }
    rows
}

/// Settles one unit alone (its own buffers and sums) and returns the sums.
pub(super) fn settle_one<const F: bool>(
    blocks: &UnitPositions<'_>,
    st: &mut UnitState,
    rows: &[Row],
    reduce: bool,
) -> (Sums, Vec<(f64, f64)>) {
    st.t0 = 0;
    let mut work = blocks.work(std::slice::from_ref(st));
    let mut sums = Sums::new(blocks.table.len());
    blocks.settle::<F>(st, rows, Flags::default(), reduce, &mut work, &mut sums);
    (sums, work.t)
}

/// A count of runs, seeds or cases from the environment variable `name` (a larger run
/// than CI's), else `default`.
pub(super) fn count_from_env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

pub(super) fn paper_sensors() -> Vec<Sensor> {
    Scenario::paper().sensors
}

pub(super) fn paper_point(k: i64) -> Point {
    Scenario::paper().targets[0].positions[k as usize - 1]
}

/// Simulated measurements of `targets` (label, scan, position) with noise scaled by
/// `noise` (0 = noise free), keeping a record only when `keep(point, scan, sensor)`: the
/// library's [`simulate_trajectory`] with ChaCha8 seeded by `seed`.
pub(super) fn simulate(
    sensors: &[Sensor],
    targets: &[(String, i64, Point)],
    noise: f64,
    seed: u64,
    keep: impl Fn(usize, i64, usize) -> bool,
) -> Measurements {
    let truth = Trajectory {
        points: targets
            .iter()
            .map(|(target, scan, x)| TrajectoryPoint {
                target: target.clone(),
                scan: *scan,
                position: *x,
            })
            .collect(),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    simulate_trajectory(sensors, &truth, noise, &mut rng, keep).unwrap()
}

pub(super) fn paper_targets() -> Vec<(String, i64, Point)> {
    (1..=100)
        .map(|k| (String::new(), k, paper_point(k)))
        .collect()
}

pub(super) fn true_bias(sensors: &[Sensor]) -> DVector<f64> {
    DVector::from_iterator(sensors.len(), sensors.iter().map(|s| s.bias_rad.unwrap()))
}

/// An independent reference: dense Newton over the full parameter vector
/// `(x(1), …, x(K), β)` with a step-halving line search, started at `start_beta` and the
/// given positions (Gauss–Newton steps where the exact Hessian is not positive definite;
/// Gauss–Newton alone converges too slowly where a target slides along a baseline). Returns
/// the biases and the inverse of the Fisher (Gauss–Newton) information restricted to them.
/// Only for small problems.
pub(super) fn dense_newton(
    sensors: &[Sensor],
    m: &Measurements,
    start: &[Point],
    start_beta: &DVector<f64>,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = sensors.len();
    let k = m.n_units();
    let p = 2 * k + n;
    let mut theta = DVector::<f64>::zeros(p);
    for (u, x) in start.iter().enumerate() {
        theta[2 * u] = x.x;
        theta[2 * u + 1] = x.y;
    }
    for i in 0..n {
        theta[2 * k + i] = start_beta[i];
    }
    // Each measurement's geometry is its station's (a moving sensor's, math.md §19), its
    // bias its sensor's.
    let stations = m.station_table(sensors);
    let cost = |th: &DVector<f64>| {
        let mut c = 0.0;
        for (u, unit) in m.units().enumerate() {
            let x = Point::new(th[2 * u], th[2 * u + 1]);
            for ((&i, &z), &st) in unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations) {
                let s = stations.get(st as usize);
                let r = wrap_pi(z - th[2 * k + i as usize] - azimuth(&s.position, &x));
                c += r * r / (s.sigma_rad * s.sigma_rad);
            }
        }
        c
    };
    let mut fisher = DMatrix::<f64>::zeros(p, p);
    for _ in 0..40 {
        let mut a = DMatrix::<f64>::zeros(p, p);
        let mut curvature = DMatrix::<f64>::zeros(p, p);
        let mut g = DVector::<f64>::zeros(p);
        for (u, unit) in m.units().enumerate() {
            let x = Point::new(theta[2 * u], theta[2 * u + 1]);
            for ((&i, &z), &st) in unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations) {
                let s = stations.get(st as usize);
                let w = 1.0 / (s.sigma_rad * s.sigma_rad);
                let r = wrap_pi(z - theta[2 * k + i as usize] - azimuth(&s.position, &x));
                let h = crate::geometry::bearing_jacobian(&s.position, &x);
                let mut row = DVector::<f64>::zeros(p);
                row[2 * u] = h[0];
                row[2 * u + 1] = h[1];
                row[2 * k + i as usize] = 1.0;
                a += &row * row.transpose() * w;
                g += &row * (w * r);
                // The exact Hessian's extra term in the position block: −w r ∇²θ, with
                // ∇²θ = [[2 hx hy, hy² − hx²], [hy² − hx², −2 hx hy]].
                let (hx, hy) = (h[0], h[1]);
                let q = [
                    [2.0 * hx * hy, hy * hy - hx * hx],
                    [hy * hy - hx * hx, -2.0 * hx * hy],
                ];
                for (da, qa) in q.iter().enumerate() {
                    for (db, qab) in qa.iter().enumerate() {
                        curvature[(2 * u + da, 2 * u + db)] -= w * r * qab;
                    }
                }
            }
        }
        fisher = a.clone();
        let newton = &a + &curvature;
        let step = match newton.clone().cholesky() {
            Some(c) => c.solve(&g),
            None => a.lu().solve(&g).unwrap(),
        };
        let c0 = cost(&theta);
        let mut t = 1.0;
        while cost(&(&theta + &step * t)) > c0 && t > 1e-6 {
            t *= 0.5;
        }
        theta += &step * t;
        if step.rows(2 * k, n).amax() < 1e-12 {
            break;
        }
    }
    let cov = fisher
        .try_inverse()
        .unwrap()
        .view((2 * k, 2 * k), (n, n))
        .into_owned();
    (theta.rows(2 * k, n).into_owned(), cov)
}

/// Five sensors, 30 scans of the paper's track: scans 3j keep all five sensors, 3j + 1 drop
/// one, 3j + 2 drop two (units of 5, 4 and 3 measurements).
pub(super) fn units_of_three_to_five() -> (Vec<Sensor>, Measurements) {
    let mut s = paper_sensors();
    s.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(3.0)));
    s.push(Sensor::from_degrees("E", -100.0, -50.0, 1.5, Some(-2.0)));
    let m = simulate(&s, &paper_targets()[..30], 1.0, 9, |_, k, i| match k % 3 {
        1 => i != k as usize % 5,
        2 => i > 1,
        _ => true,
    });
    (s, m)
}

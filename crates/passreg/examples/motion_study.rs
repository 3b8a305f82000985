//! Monte Carlo study of the motion models (issue 11, math.md §9–10): the estimates'
//! error statistics against their bounds, the gain of the motion model, and an
//! augmented-state unscented Kalman filter (target state + biases) on the same
//! measurements as a baseline.
//!
//! ```text
//! cargo run --release -p passreg --example motion_study -- [RUNS] [SEED]
//! ```
//!
//! (default 1000 runs, seed 1). Cases:
//!
//! 1. **Straight target, CV** (`x = 130`, `y = 30 − 5k`, the paper's sensors): `--motion cv`
//!    against the per-scan estimator, each against its own bound.
//! 2. **Paper scenario, NCV q = 1** (scan = 1 s): RMSE against the NCV bound and against the
//!    UKF over `(x, vx, y, vy, β_A, β_B, β_C)` with the same NCV model (q = 1).
//! 3. **Asynchronous four sensors, CV with clock offsets**: four sensors at their own
//!    periods and phases with clock offsets of a few seconds, five targets at 0.5 km/s
//!    over 120 s; the offsets' errors against their reported std (NEES).

#[path = "../tests/support/timed.rs"]
mod timed;

use nalgebra::{DMatrix, DVector};
use passreg::Config;
use passreg::angle::wrap_pi;
use passreg::bound::{BoundOptions, bound};
use passreg::geometry::{Point, azimuth, triangulate};
use passreg::measurements::TimedRecord;
use passreg::ml::MlConfig;
use passreg::motion::{Motion, MotionConfig, MotionDetails};
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_trajectory};
use passreg::time::{TimeFormat, Timestamp};
use passreg::{
    Estimate, Estimator, Measurements, MethodDetails, Sensor, Trajectory, TrajectoryPoint,
};
use rand::RngExt;
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// Per-sensor mean, std and RMSE of the errors (degrees), and the mean NEES.
struct Stats {
    mean: Vec<f64>,
    std: Vec<f64>,
    rmse: Vec<f64>,
    nees: f64,
    runs: usize,
}

fn stats(errors: &[(Vec<f64>, f64)]) -> Stats {
    let n = errors[0].0.len();
    let r = errors.len() as f64;
    let mean: Vec<f64> = (0..n)
        .map(|i| errors.iter().map(|e| e.0[i]).sum::<f64>() / r)
        .collect();
    let std = (0..n)
        .map(|i| {
            (errors
                .iter()
                .map(|e| (e.0[i] - mean[i]).powi(2))
                .sum::<f64>()
                / (r - 1.0))
                .sqrt()
        })
        .collect();
    let rmse = (0..n)
        .map(|i| (errors.iter().map(|e| e.0[i].powi(2)).sum::<f64>() / r).sqrt())
        .collect();
    Stats {
        mean,
        std,
        rmse,
        nees: errors.iter().map(|e| e.1).sum::<f64>() / r,
        runs: errors.len(),
    }
}

fn show(name: &str, s: &Stats, bound: &[f64]) {
    let f = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let ratio: Vec<f64> = s.rmse.iter().zip(bound).map(|(r, b)| r / b).collect();
    println!(
        "  {name:<28} runs {:>5}  mean {}  std {}  RMSE {}  bound {}  RMSE/bound {}  NEES {:.2}",
        s.runs,
        f(&s.mean),
        f(&s.std),
        f(&s.rmse),
        f(bound),
        f(&ratio),
        s.nees
    );
}

/// The bias errors (degrees) and NEES of an estimate.
fn errors(e: &Estimate, sensors: &[Sensor]) -> (Vec<f64>, f64) {
    let n = sensors.len();
    let err: Vec<f64> = (0..n)
        .map(|i| e.bias_rad[i] - sensors[i].bias_rad.unwrap())
        .collect();
    let d = DVector::from_vec(err.clone());
    let nees = e
        .covariance_rad2
        .clone()
        .try_inverse()
        .map_or(f64::NAN, |c| (d.transpose() * c * &d)[(0, 0)]);
    (err.iter().map(|v| v.to_degrees()).collect(), nees)
}

fn trajectory(points: impl Iterator<Item = (i64, Point)>) -> Trajectory {
    Trajectory {
        points: points
            .map(|(scan, position)| TrajectoryPoint {
                target: String::new(),
                scan,
                position,
            })
            .collect(),
    }
}

fn estimator(motion: Motion, q: f64, offsets: bool) -> passreg::ml::MlEstimator {
    MlConfig::default()
        .motion(MotionConfig {
            motion,
            process_noise: q,
            estimate_time_offsets: offsets,
            ..Default::default()
        })
        .check()
        .unwrap()
}

fn bound_deg(sensors: &[Sensor], truth: &Trajectory, motion: Motion, q: f64) -> Vec<f64> {
    let cfg = MotionConfig {
        motion,
        process_noise: q,
        ..Default::default()
    };
    let options = BoundOptions {
        motion: Some(&cfg),
        ..Default::default()
    };
    let b = bound(sensors, truth, &options).unwrap();
    b.crlb.std_rad.iter().map(|v| v.to_degrees()).collect()
}

/// An unscented Kalman filter over `(x, vx, y, vy, β_1 … β_n)` with the NCV model of
/// spectral density `q` (scan = 1 s), started at scan 1 from the triangulation (at zero
/// bias) of the pair of its bearings that meet in front of both sensors with the widest
/// crossing (position std 20 km, velocity std 10 km/s, bias std 10°); returns its biases
/// after the last scan.
fn ukf(sensors: &[Sensor], m: &Measurements, q: f64) -> Option<Vec<f64>> {
    let n = sensors.len();
    let dim = 4 + n;
    let first = m.unit(0);
    // The pair of the first scan's bearings (at zero bias) that meet in front of both
    // sensors with the widest crossing.
    let mut best: Option<passreg::geometry::Triangulation> = None;
    for a in 0..first.len() {
        for b in a + 1..first.len() {
            let (ia, ib) = (first.sensors[a] as usize, first.sensors[b] as usize);
            if let Some(t) = triangulate(
                &sensors[ia].position,
                first.azimuth_rad[a],
                &sensors[ib].position,
                first.azimuth_rad[b],
            ) && t.range_a > 0.0
                && t.range_b > 0.0
                && best
                    .as_ref()
                    .is_none_or(|bt| t.sin_crossing.abs() > bt.sin_crossing.abs())
            {
                best = Some(t);
            }
        }
    }
    let t = best?;
    let mut x = DVector::zeros(dim);
    x[0] = t.point.x;
    x[2] = t.point.y;
    let mut p = DMatrix::zeros(dim, dim);
    p[(0, 0)] = 400.0;
    p[(2, 2)] = 400.0;
    p[(1, 1)] = 100.0;
    p[(3, 3)] = 100.0;
    for i in 0..n {
        p[(4 + i, 4 + i)] = 10f64.to_radians().powi(2);
    }
    // Merwe's scaled sigma points with Stone Soup's defaults (α = 0.5, β = 2, κ = 0).
    let (alpha, beta, kappa) = (0.5, 2.0, 0.0);
    let lambda = alpha * alpha * (dim as f64 + kappa) - dim as f64;
    let wm0 = lambda / (dim as f64 + lambda);
    let wc0 = wm0 + 1.0 - alpha * alpha + beta;
    let wi = 1.0 / (2.0 * (dim as f64 + lambda));
    let mut last_scan = m.unit_keys()[0].scan;
    for (u, unit) in m.units().enumerate() {
        let scan = m.unit_keys()[u].scan;
        let d = (scan - last_scan) as f64;
        if d > 0.0 {
            // Predict (linear).
            let mut f = DMatrix::identity(dim, dim);
            f[(0, 1)] = d;
            f[(2, 3)] = d;
            x = &f * &x;
            let mut qm = DMatrix::zeros(dim, dim);
            for b in [0, 2] {
                qm[(b, b)] = q * d.powi(3) / 3.0;
                qm[(b, b + 1)] = q * d * d / 2.0;
                qm[(b + 1, b)] = q * d * d / 2.0;
                qm[(b + 1, b + 1)] = q * d;
            }
            p = &f * &p * f.transpose() + qm;
        }
        last_scan = scan;
        // Update with the unit's bearings (one vector update).
        let k = unit.len();
        let s = (p.clone() * (dim as f64 + lambda)).cholesky()?.l();
        let mut sig = vec![x.clone()];
        for j in 0..dim {
            sig.push(&x + s.column(j));
            sig.push(&x - s.column(j));
        }
        let h = |v: &DVector<f64>| -> DVector<f64> {
            DVector::from_iterator(
                k,
                unit.sensors.iter().map(|&i| {
                    let i = i as usize;
                    azimuth(&sensors[i].position, &Point::new(v[0], v[2])) + v[4 + i]
                }),
            )
        };
        let z: Vec<DVector<f64>> = sig.iter().map(h).collect();
        let z0 = z[0].clone();
        let rel = |v: &DVector<f64>| v.zip_map(&z0, |a, b| wrap_pi(a - b));
        let mut zm = rel(&z[0]) * wm0;
        for zj in &z[1..] {
            zm += rel(zj) * wi;
        }
        let zhat = &z0 + &zm;
        let mut pzz = DMatrix::zeros(k, k);
        let mut pxz = DMatrix::zeros(dim, k);
        for (j, (sj, zj)) in sig.iter().zip(&z).enumerate() {
            let w = if j == 0 { wc0 } else { wi };
            let dz = zj.zip_map(&zhat, |a, b| wrap_pi(a - b));
            let dx = sj - &x;
            pzz += &dz * dz.transpose() * w;
            pxz += &dx * dz.transpose() * w;
        }
        for (a, &i) in unit.sensors.iter().enumerate() {
            pzz[(a, a)] += sensors[i as usize].sigma_rad.powi(2);
        }
        let gain = &pxz * pzz.clone().try_inverse()?;
        let innov = DVector::from_iterator(
            k,
            unit.azimuth_rad
                .iter()
                .zip(zhat.iter())
                .map(|(z, zh)| wrap_pi(z - zh)),
        );
        x += &gain * innov;
        p = &p - &gain * pzz * gain.transpose();
        p = (&p + p.transpose()) * 0.5;
    }
    Some((0..n).map(|i| x[4 + i]).collect())
}

fn details(e: &Estimate) -> &MotionDetails {
    match &e.details {
        MethodDetails::Ml(d) => d.motion.as_deref().expect("a motion estimate"),
        _ => unreachable!(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1000);
    let seed: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let sensors = Scenario::paper().sensors;

    // 1. The straight target.
    let straight = trajectory((1..=100).map(|k| (k, Point::new(130.0, 30.0 - 5.0 * k as f64))));
    println!("1. straight target x = 130, y = 30 − 5k, paper sensors ({runs} runs, seed {seed})");
    let per: Vec<_> = (0..runs)
        .into_par_iter()
        .map(|r| {
            let m = simulate_trajectory(
                &sensors,
                &straight,
                1.0,
                &mut run_rng(seed, r),
                |_, _, _| true,
            )
            .unwrap();
            let cv = estimator(Motion::Cv, 1.0, false)
                .estimate(&sensors, &m)
                .ok();
            let none = passreg::ml::MlEstimator::new().estimate(&sensors, &m).ok();
            (
                cv.filter(|e| e.converged()).map(|e| errors(&e, &sensors)),
                none.filter(|e| e.converged()).map(|e| errors(&e, &sensors)),
            )
        })
        .collect();
    let cv: Vec<_> = per.iter().filter_map(|p| p.0.clone()).collect();
    let none: Vec<_> = per.iter().filter_map(|p| p.1.clone()).collect();
    show(
        "ml --motion cv",
        &stats(&cv),
        &bound_deg(&sensors, &straight, Motion::Cv, 1.0),
    );
    show(
        "ml (per scan)",
        &stats(&none),
        &bound_deg(&sensors, &straight, Motion::None, 1.0),
    );

    // 2. The paper's scenario with NCV q = 1, and the UKF.
    let paper = Scenario::paper().truth();
    println!("2. paper scenario, NCV q = 1 (scan = 1 s), UKF baseline on the same measurements");
    let per: Vec<_> = (0..runs)
        .into_par_iter()
        .map(|r| {
            let m = simulate_trajectory(
                &sensors,
                &paper,
                1.0,
                &mut run_rng(seed + 1, r),
                |_, _, _| true,
            )
            .unwrap();
            let ncv = estimator(Motion::Ncv, 1.0, false)
                .estimate(&sensors, &m)
                .ok();
            let u = ukf(&sensors, &m, 1.0).map(|b| {
                (
                    (0..3)
                        .map(|i| (b[i] - sensors[i].bias_rad.unwrap()).to_degrees())
                        .collect::<Vec<_>>(),
                    f64::NAN,
                )
            });
            (
                ncv.filter(|e| e.converged()).map(|e| errors(&e, &sensors)),
                u,
            )
        })
        .collect();
    let ncv: Vec<_> = per.iter().filter_map(|p| p.0.clone()).collect();
    let u: Vec<_> = per.iter().filter_map(|p| p.1.clone()).collect();
    let b = bound_deg(&sensors, &paper, Motion::Ncv, 1.0);
    show("ml --motion ncv (q = 1)", &stats(&ncv), &b);
    show("UKF, augmented state", &stats(&u), &b);

    // 3. Asynchronous sensors with clock offsets.
    let s4: Vec<Sensor> = timed::sensors().into_iter().take(4).collect();
    let offsets = [0.0, 2.0, -3.0, 4.5];
    let periods = [1.0, 1.3, 0.7, 1.7];
    println!(
        "3. four asynchronous sensors (periods {periods:?} s), five CV targets at 0.5 km/s, clock offsets {offsets:?} s"
    );
    let per: Vec<_> = (0..runs)
        .into_par_iter()
        .map(|r| {
            let mut rng = run_rng(seed + 2, r);
            let mut records = Vec::new();
            for j in 0..5 {
                for (i, s) in s4.iter().enumerate() {
                    let mut t = 0.1 * i as f64;
                    while t < 120.0 {
                        let p = timed::target(j, 25.0 * (t - offsets[i]));
                        let e: f64 = rng.sample(StandardNormal);
                        records.push(TimedRecord {
                            target: format!("T{j}"),
                            time: Timestamp(timed::EPOCH_NS + (t * 1e9).round() as i64),
                            sensor: i,
                            azimuth_rad: wrap_pi(
                                azimuth(&s.position, &p) + s.bias_rad.unwrap() + s.sigma_rad * e,
                            ),
                        });
                        t += periods[i];
                    }
                }
            }
            let m =
                Measurements::from_timed_records(4, &records, TimeFormat::Seconds, None).unwrap();
            let e = estimator(Motion::Cv, 1.0, true).estimate(&s4, &m).ok()?;
            if !e.converged() {
                return None;
            }
            let d = details(&e);
            let nees: f64 = (1..4)
                .map(|i| {
                    ((d.time_offset_s[i].unwrap() - offsets[i]) / d.time_offset_std_s[i].unwrap())
                        .powi(2)
                })
                .sum();
            let off: Vec<f64> = (1..4)
                .map(|i| d.time_offset_s[i].unwrap() - offsets[i])
                .collect();
            let std: Vec<f64> = (1..4).map(|i| d.time_offset_std_s[i].unwrap()).collect();
            Some((errors(&e, &s4), nees, off, std))
        })
        .collect();
    let ok: Vec<_> = per.iter().flatten().collect();
    let bias: Vec<_> = ok.iter().map(|p| p.0.clone()).collect();
    let nees = ok.iter().map(|p| p.1).sum::<f64>() / ok.len() as f64;
    let rms_off: Vec<f64> = (0..3)
        .map(|i| (ok.iter().map(|p| p.2[i].powi(2)).sum::<f64>() / ok.len() as f64).sqrt())
        .collect();
    let mean_std: Vec<f64> = (0..3)
        .map(|i| ok.iter().map(|p| p.3[i]).sum::<f64>() / ok.len() as f64)
        .collect();
    let sb = stats(&bias);
    println!(
        "  biases: RMSE {:?}° (NEES of the biases {:.2} over 4)",
        sb.rmse
            .iter()
            .map(|v| (v * 1e4).round() / 1e4)
            .collect::<Vec<_>>(),
        sb.nees
    );
    println!(
        "  offsets of B, C, D: RMS error {:?} s, mean reported std {:?} s, NEES {:.2} over 3 ({} of {runs} runs converged)",
        rms_off
            .iter()
            .map(|v| (v * 1e5).round() / 1e5)
            .collect::<Vec<_>>(),
        mean_std
            .iter()
            .map(|v| (v * 1e5).round() / 1e5)
            .collect::<Vec<_>>(),
        nees,
        ok.len()
    );
}

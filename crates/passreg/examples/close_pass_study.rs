//! Close passes (issue 10 case 3, issue 20 Deliver 5): the paper's sensors and a track that
//! passes 300 m from sensor C once per `PERIOD` scans (100), at 10²–`MAX_SCANS` scans. Prints, per size, the
//! iterations (of every round of math.md §17 together), the wall-clock time of the estimate
//! (the fastest of `REPEATS`), whether the global search ran, the χ² p-value, the warnings
//! and the errors against the truth in standard deviations.
//!
//! ```text
//! cargo run --release -p passreg --example close_pass_study -- [MAX_SCANS] [SEED] [REPEATS] [PERIOD]
//! ```

use std::time::Instant;

use passreg::Estimator;
use passreg::estimator::MethodDetails;
use passreg::geometry::Point;
use passreg::ml::MlEstimator;
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_trajectory};
use passreg::trajectory::{Trajectory, TrajectoryPoint};

/// The close-pass track: a circle of radius 150 km, once per `period` scans (100 in the
/// tests), passing 300 m from sensor C.
fn track(scans: usize, period: f64) -> Trajectory {
    Trajectory {
        points: (1..=scans)
            .map(|k| {
                let ph = 2.0 * std::f64::consts::PI * k as f64 / period;
                TrajectoryPoint {
                    target: String::new(),
                    scan: k as i64,
                    position: Point::new(150.0 * ph.sin() + 0.3, -200.0 + 150.0 * (1.0 - ph.cos())),
                }
            })
            .collect(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let max: usize = args
        .first()
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let period: f64 = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(100.0);
    let paper = Scenario::paper();
    let truth: Vec<f64> = paper.sensors.iter().map(|s| s.bias_rad.unwrap()).collect();
    let mut scans = 100;
    while scans <= max {
        let m = simulate_trajectory(
            &paper.sensors,
            &track(scans, period),
            1.0,
            &mut run_rng(seed, 0),
            |_, _, _| true,
        )
        .unwrap();
        let mut secs = f64::INFINITY;
        let mut e = None;
        for _ in 0..repeats.max(1) {
            let t0 = Instant::now();
            e = Some(MlEstimator::new().estimate(&paper.sensors, &m).unwrap());
            secs = secs.min(t0.elapsed().as_secs_f64());
        }
        let e = e.unwrap();
        let dof = e.measurements_used as f64 - 2.0 * e.units_used as f64 - e.bias_rad.len() as f64;
        let p = passreg::diagnostics::chi_square_p_value(e.cost.unwrap(), dof).unwrap_or(f64::NAN);
        let (search, cond) = match &e.details {
            MethodDetails::Ml(d) => (d.global_search, d.condition_number),
            _ => (false, f64::NAN),
        };
        let z: Vec<String> = e
            .bias_rad
            .iter()
            .zip(&truth)
            .zip(e.std_rad().iter())
            .map(|((b, t), s)| format!("{:+.2}", (b - t) / s))
            .collect();
        let codes: Vec<String> = e.warnings.iter().map(|w| w.code().to_string()).collect();
        println!(
            "{scans:>8} scans: {:>3} iterations, {secs:>8.3} s, search {search}, condition {cond:.1}, \
             χ² {:.1}/{dof:.0} (excess {:+.1}, p {p:.2e}), errors/σ [{}], {:?}, warnings {codes:?}",
            e.iterations,
            e.cost.unwrap(),
            e.cost.unwrap() - dof,
            z.join(", "),
            e.termination,
        );
        scans *= 10;
    }
}

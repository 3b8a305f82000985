//! Speed and memory of exact ML with a motion model on asynchronous data (issue 11):
//! ten constant-velocity targets seen by five asynchronous sensors, about `ROWS`
//! measurements (default 10⁶), `--motion cv|ncv` (default both).
//!
//! ```text
//! cargo run --release -p passreg --example motion_speed -- 1000000 ncv
//! ```
//!
//! With `write DIR` in place of the model it writes the data set as `DIR/sensors.csv`
//! and `DIR/measurements.csv` instead (times in seconds at epoch size), for timing the
//! command line:
//!
//! ```text
//! cargo run --release -p passreg --example motion_speed -- 1000000 write /tmp/async1e6
//! time passreg estimate --sensors /tmp/async1e6/sensors.csv \
//!     --measurements /tmp/async1e6/measurements.csv --motion ncv --process-noise 1e-6
//! ```
//!
//! Prints the wall time of the estimate alone (the data are built first), its iterations,
//! the biases' errors against their standard deviations, and the memory of the estimate
//! beyond its input (peak resident size during the estimate minus the resident size before
//! it, Linux `/proc/self/status`).

#[path = "../tests/support/timed.rs"]
mod timed;

use std::time::Instant;

use passreg::Config;
use passreg::Estimator;
use passreg::ml::MlConfig;
use passreg::motion::{Motion, MotionConfig};

fn rss_kb() -> (u64, u64) {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        s.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rows: usize = args
        .get(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let models: Vec<Motion> = match args.get(2).map(String::as_str) {
        Some("cv") if std::env::var("ONLY").is_ok() => vec![Motion::Cv],
        Some("write") => Vec::new(),
        Some(m) => vec![m.parse().expect("cv or ncv")],
        None => vec![Motion::Cv, Motion::Ncv],
    };
    let sensors = timed::sensors();
    let t = Instant::now();
    let m = timed::simulate(rows, 1);
    if args.get(2).map(String::as_str) == Some("write") {
        let dir = std::path::PathBuf::from(args.get(3).expect("write DIR"));
        std::fs::create_dir_all(&dir).unwrap();
        passreg::io::write_sensors(
            std::fs::File::create(dir.join("sensors.csv")).unwrap(),
            &sensors,
        )
        .unwrap();
        passreg::io::write_measurements(
            std::fs::File::create(dir.join("measurements.csv")).unwrap(),
            &sensors,
            &m,
        )
        .unwrap();
        println!("wrote {} measurements to {}", m.len(), dir.display());
        return;
    }
    println!(
        "{} measurements in {} units, built in {:.2} s",
        m.len(),
        m.n_units(),
        t.elapsed().as_secs_f64()
    );
    for motion in models {
        let est = MlConfig::default()
            .motion(MotionConfig {
                motion,
                process_noise: 1e-6,
                ..Default::default()
            })
            .check()
            .unwrap();
        let (rss0, _) = rss_kb();
        let _ = std::fs::write("/proc/self/clear_refs", "5");
        let t = Instant::now();
        let e = est.estimate(&sensors, &m).unwrap();
        let solve = t.elapsed().as_secs_f64();
        let (_, hwm) = rss_kb();
        if std::env::var("HISTORY").is_ok() {
            for (k, h) in e.history_rad.iter().enumerate().take(30) {
                let err: Vec<String> = (0..sensors.len())
                    .map(|i| format!("{:.4}", (h[i] - sensors[i].bias_rad.unwrap()).to_degrees()))
                    .collect();
                println!("  iteration {k}: bias errors (deg) {}", err.join(" "));
            }
        }
        let std = e.std_rad();
        let nees: f64 = (0..sensors.len())
            .map(|i| ((e.bias_rad[i] - sensors[i].bias_rad.unwrap()) / std[i]).powi(2))
            .sum();
        println!(
            "{}: solve {:.3} s, {} iterations ({}), {:.0} ns per measurement; memory beyond the \
             input {:.0} B per measurement; bias errors / std: NEES {:.2} over {} sensors",
            motion.name(),
            solve,
            e.iterations,
            e.termination,
            solve * 1e9 / m.len() as f64,
            hwm.saturating_sub(rss0) as f64 * 1024.0 / m.len() as f64,
            nees,
            sensors.len()
        );
    }
}

//! Wall-clock speed of exact ML: the paper scenario (µs per estimate) and a long
//! four-sensor track (solve seconds), optionally writing the long case as CSV files for
//! measuring the command line (`passreg estimate`).
//!
//! ```text
//! cargo run --release -p passreg --example ml_speed -- [SCANS] [--geodetic] [--write DIR]
//! ```
//!
//! `--geodetic` runs the same on the WGS-84 ellipsoid (math.md §13): the scenario `paper_62n`
//! and the four sensors placed about 62°N, 10°E (`--write` then writes them as lat/lon).
//! `--paper-only` stops after the paper scenario; `--callgrind` runs 50 paper estimates
//! instead of 2000 (for `valgrind --tool=callgrind`); `--diagnostics` analyses each paper
//! estimate as well ([`passreg::diagnostics::analyse`], as every front end does), so that
//! `callgrind_annotate --inclusive=yes` gives the cost of the diagnostics beside the
//! estimate's.

#[path = "../tests/support/scenarios.rs"]
mod scenarios;

use std::time::Instant;

use passreg::Estimator;
use passreg::ml::MlEstimator;

/// Nanoseconds this thread has spent on a CPU (Linux `/proc/thread-self/schedstat`), to
/// separate the cost of the code from the load of a shared machine.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// CPU seconds of the whole process (user + system, all threads), from `/proc/self/stat`.
fn process_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scans: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(200_000);
    let write = args
        .iter()
        .position(|a| a == "--write")
        .map(|i| args[i + 1].clone());
    let ml = MlEstimator::new();

    let geodetic = args.iter().any(|a| a == "--geodetic");
    let scenario = if geodetic {
        passreg::scenario::load_scenario("paper_62n").unwrap()
    } else {
        passreg::scenario::Scenario::paper()
    };
    let s3 = &scenario.sensors;
    let paper = scenarios::simulate(s3, &scenario.truth(), 1, 0);
    let reps = if args.iter().any(|a| a == "--callgrind") {
        50
    } else {
        2000
    };
    let diagnostics = args.iter().any(|a| a == "--diagnostics");
    let mut it = 0;
    let t = Instant::now();
    let c0 = thread_cpu_ns();
    for _ in 0..reps {
        let e = ml.estimate(s3, &paper).unwrap();
        if diagnostics {
            let a = passreg::diagnostics::analyse(s3, &paper, &e, &Default::default());
            std::hint::black_box(a);
        }
        it += e.iterations;
    }
    let per = t.elapsed().as_secs_f64() / reps as f64;
    let cpu = c0
        .zip(thread_cpu_ns())
        .map(|(a, b)| (b - a) as f64 * 1e-9 / reps as f64);
    println!(
        "paper scenario: {:.1} µs per estimate wall, {:.1} µs on CPU ({} iterations)",
        per * 1e6,
        cpu.unwrap_or(f64::NAN) * 1e6,
        it / reps
    );

    if args.iter().any(|a| a == "--paper-only") {
        return;
    }
    let s4 = if geodetic {
        scenarios::on_the_earth(&scenarios::sensors(4))
    } else {
        scenarios::sensors(4)
    };
    let t = Instant::now();
    let big = scenarios::simulate(&s4, &scenarios::long_truth(scans), 2, 0);
    println!(
        "{} scans × 4 sensors simulated in {:.2} s",
        scans,
        t.elapsed().as_secs_f64()
    );
    for rep in 0..3 {
        let t = Instant::now();
        let c0 = process_cpu_s();
        let e = ml.estimate(&s4, &big).unwrap();
        if let (Some(a), Some(b)) = (c0, process_cpu_s()) {
            println!(
                "  process CPU time of the solve: {:.3} s (all threads)",
                b - a
            );
        }
        if std::env::var_os("ML_UNITS").is_some() {
            let mut worst: Vec<(f64, usize)> = Vec::new();
            for u in 0..big.n_units() {
                let unit = big.unit(u);
                let Some(x) = e.positions[u] else { continue };
                let mut c = 0.0;
                for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                    let sen = &s4[i as usize];
                    let r = passreg::angle::wrap_pi(
                        z - e.bias_rad[i as usize] - passreg::geometry::azimuth(&sen.position, &x),
                    );
                    c += r * r / (sen.sigma_rad * sen.sigma_rad);
                }
                worst.push((c, u));
            }
            worst.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
            println!(
                "units with cost > 30: {}",
                worst.iter().filter(|w| w.0 > 30.0).count()
            );
            for &(c, u) in worst.iter().take(8) {
                println!(
                    "unit {u} cost {c:.1} est {:?} true {:?}",
                    e.positions[u].unwrap().as_slice(),
                    scenarios::long_point(u as i64 + 1).as_slice()
                );
            }
        }
        if rep == 0 && std::env::var_os("ML_STEPS").is_some() {
            for w in e.history_rad.windows(2) {
                print!("{:.2e} ", (&w[1] - &w[0]).amax());
            }
            println!();
        }
        println!(
            "{} scans × 4 sensors: solve {:.4} s, {} iterations, converged {}, cost {:?}, bias_deg {:?}",
            scans,
            t.elapsed().as_secs_f64(),
            e.iterations,
            e.converged(),
            e.cost,
            e.bias_rad
                .iter()
                .map(|b| b.to_degrees())
                .collect::<Vec<_>>()
        );
    }
    if let Some(dir) = write {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        passreg::io::write_sensors(std::fs::File::create(dir.join("sensors.csv")).unwrap(), &s4)
            .unwrap();
        passreg::io::write_measurements(
            std::fs::File::create(dir.join("measurements.csv")).unwrap(),
            &s4,
            &big,
        )
        .unwrap();
        println!("wrote {}", dir.display());
    }
}

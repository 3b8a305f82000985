//! Reading speed of `measurements.csv` for profiling: builds the files of the read
//! benchmark (`benches/read.rs`) and parses one case (or all three) `REPS` times, printing
//! the throughput of the fastest; the case `columns` reads the same rows from in-memory
//! columns. Under callgrind, with a smaller file:
//!
//! ```text
//! cargo build --release -p passreg --example read_speed
//! valgrind --tool=callgrind target/release/examples/read_speed 20000 3 one_target_shuffled
//! ```

#[path = "../tests/support/measurement_files.rs"]
mod measurement_files;

use std::hint::black_box;
use std::time::Instant;

use passreg::io::{Column, Columns, measurements_from_columns, parse_measurements};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scans: i64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(200_000);
    let reps: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let only = args.get(2);
    let sensors = measurement_files::sensors();
    for (name, file) in measurement_files::cases(scans) {
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            let m = parse_measurements(black_box(file.as_bytes()), "measurements.csv", &sensors)
                .expect("the generated file is valid");
            best = best.min(t.elapsed().as_secs_f64());
            assert_eq!(m.len(), 4 * scans as usize);
            drop(black_box(m));
        }
        println!(
            "{name}: {:.1} MB, {:.2} ms for the fastest of {reps} parses, {:.0} MiB/s",
            file.len() as f64 / 1e6,
            best * 1e3,
            file.len() as f64 / best / (1 << 20) as f64
        );
    }
    if only.is_none_or(|o| o == "columns") {
        let (scan, sensor, azimuth) = measurement_files::measurement_columns(scans);
        let table = Columns::new("measurements")
            .with("scan", Column::I64(&scan))
            .with("sensor", Column::Text(&sensor))
            .with("azimuth_deg", Column::F64(&azimuth));
        let mut best = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            let m = measurements_from_columns(black_box(&table), &sensors)
                .expect("the generated columns are valid");
            best = best.min(t.elapsed().as_secs_f64());
            assert_eq!(m.len(), 4 * scans as usize);
            drop(black_box(m));
        }
        println!(
            "columns: {} rows, {:.3} ms for the fastest of {reps} reads, {:.1} ns per row",
            scan.len(),
            best * 1e3,
            best * 1e9 / scan.len() as f64
        );
    }
}

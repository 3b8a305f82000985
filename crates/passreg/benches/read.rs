//! Reading speed of `measurements.csv` (issue 5: at least 150 MB/s): an in-memory file of
//! 200,000 scans × 4 sensors (~23 MB) parsed by `passreg::io::parse_measurements`: rows
//! in file order (one target, or two targets interleaved by scan), and the same rows
//! shuffled. Also the same rows as in-memory columns (`measurements_from_columns`, the
//! Python package's path), for 200,000 scans and for the paper's 100 scans.

#[path = "../tests/support/measurement_files.rs"]
mod measurement_files;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use passreg::io::{Column, Columns, measurements_from_columns, parse_measurements};

const SCANS: i64 = 200_000;

fn bench_read(c: &mut Criterion) {
    let sensors = measurement_files::sensors();
    let mut g = c.benchmark_group("read_measurements");
    g.sample_size(20);
    for (name, file) in measurement_files::cases(SCANS) {
        g.throughput(Throughput::Bytes(file.len() as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                let m =
                    parse_measurements(black_box(file.as_bytes()), "measurements.csv", &sensors)
                        .unwrap();
                assert_eq!(m.len(), 4 * SCANS as usize);
                m
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("read_columns");
    g.sample_size(20);
    for (name, scans) in [("one_target_200k", SCANS), ("paper_100", 100)] {
        let (scan, sensor, azimuth) = measurement_files::measurement_columns(scans);
        let table = Columns::new("measurements")
            .with("scan", Column::I64(&scan))
            .with("sensor", Column::Text(&sensor))
            .with("azimuth_deg", Column::F64(&azimuth));
        g.throughput(Throughput::Elements(scan.len() as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                let m = measurements_from_columns(black_box(&table), &sensors).unwrap();
                assert_eq!(m.len(), 4 * scans as usize);
                m
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_read);
criterion_main!(benches);

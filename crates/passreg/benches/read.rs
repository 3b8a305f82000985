//! Reading speed of `measurements.csv` (issue 5: at least 150 MB/s): an in-memory file of
//! 200,000 scans × 4 sensors (~23 MB) parsed by `passreg::io::parse_measurements`: rows
//! in file order (one target, or two targets interleaved by scan), and the same rows
//! shuffled.

#[path = "../tests/support/measurement_files.rs"]
mod measurement_files;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use passreg::io::parse_measurements;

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
}

criterion_group!(benches, bench_read);
criterion_main!(benches);

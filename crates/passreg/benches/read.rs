//! Reading speed of `measurements.csv` (issue 5: at least 150 MB/s): an in-memory file of
//! 200,000 scans × 4 sensors (~23 MB) parsed by `passreg::io::parse_measurements`: rows
//! in file order (one target, or two targets interleaved by scan), and the same rows
//! shuffled.

use std::fmt::Write as _;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use passreg::Sensor;
use passreg::io::{parse_measurements, parse_sensors};

const SCANS: i64 = 200_000;

/// A deterministic measurement file with realistic full-precision azimuths.
fn measurement_file(named_targets: bool) -> String {
    let mut s = String::with_capacity(26 << 20);
    s.push_str(if named_targets {
        "scan,sensor,azimuth_deg,target\n"
    } else {
        "scan,sensor,azimuth_deg\n"
    });
    let ids = ["S1", "S2", "S3", "S4"];
    for k in 0..SCANS {
        for (i, id) in ids.iter().enumerate() {
            let az = 360.0 * ((k as f64 * 0.618_033_988_749_895 + i as f64 * 0.414_213_562) % 1.0)
                - 180.0;
            let _ = write!(s, "{k},{id},{az}");
            if named_targets {
                let _ = write!(s, ",T{}", k % 2);
            }
            s.push('\n');
        }
    }
    s
}

/// The same rows in a fixed pseudo-random order (the reader's sorting path).
fn shuffled(file: &str) -> String {
    let mut lines: Vec<&str> = file.lines().collect();
    let (header, rows) = lines.split_at_mut(1);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for i in (1..rows.len()).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        rows.swap(i, (state >> 33) as usize % (i + 1));
    }
    let mut out = String::with_capacity(file.len());
    for l in header.iter().chain(rows.iter()) {
        out.push_str(l);
        out.push('\n');
    }
    out
}

fn sensors() -> Vec<Sensor> {
    parse_sensors(
        b"id,x,y,sigma_deg\nS1,0,0,0.1\nS2,1000,0,0.1\nS3,0,1000,0.1\nS4,1000,1000,0.1\n",
        "sensors.csv",
    )
    .unwrap()
}

fn bench_read(c: &mut Criterion) {
    let sensors = sensors();
    let mut g = c.benchmark_group("read_measurements");
    g.sample_size(20);
    let files = [
        ("one_target", measurement_file(false)),
        ("two_targets", measurement_file(true)),
        ("one_target_shuffled", shuffled(&measurement_file(false))),
    ];
    for (name, file) in files {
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

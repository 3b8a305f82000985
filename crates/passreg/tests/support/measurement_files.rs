//! Deterministic measurement files of `scans` scans × 4 sensors (`S1`..`S4`) for measuring
//! the reader (`benches/read.rs`, `examples/read_speed.rs`): rows in file order with one
//! target or two targets interleaved by scan, and the same rows shuffled; and the same rows
//! as in-memory columns.

#![allow(dead_code)]

use std::fmt::Write as _;

use passreg::Sensor;
use passreg::io::parse_sensors;

/// The azimuth of scan `k`, sensor `i` (0-based), degrees.
fn azimuth_deg(k: i64, i: usize) -> f64 {
    360.0 * ((k as f64 * 0.618_033_988_749_895 + i as f64 * 0.414_213_562) % 1.0) - 180.0
}

/// The rows of [`measurement_file`] without targets as columns: scan, sensor, azimuth_deg.
pub fn measurement_columns(scans: i64) -> (Vec<i64>, Vec<String>, Vec<f64>) {
    let ids = ["S1", "S2", "S3", "S4"];
    let n = scans as usize * ids.len();
    let (mut scan, mut sensor, mut azimuth) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for k in 0..scans {
        for (i, id) in ids.iter().enumerate() {
            scan.push(k);
            sensor.push(id.to_string());
            azimuth.push(azimuth_deg(k, i));
        }
    }
    (scan, sensor, azimuth)
}

/// A measurement file with realistic full-precision azimuths, rows sorted by scan.
pub fn measurement_file(scans: i64, named_targets: bool) -> String {
    let mut s = String::with_capacity(scans as usize * 34 + 64);
    s.push_str(if named_targets {
        "scan,sensor,azimuth_deg,target\n"
    } else {
        "scan,sensor,azimuth_deg\n"
    });
    let ids = ["S1", "S2", "S3", "S4"];
    for k in 0..scans {
        for (i, id) in ids.iter().enumerate() {
            let _ = write!(s, "{k},{id},{}", azimuth_deg(k, i));
            if named_targets {
                let _ = write!(s, ",T{}", k % 2);
            }
            s.push('\n');
        }
    }
    s
}

/// The same rows in a fixed pseudo-random order (the reader's sorting path).
pub fn shuffled(file: &str) -> String {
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

/// The three cases of the read benchmark: (name, file).
pub fn cases(scans: i64) -> [(&'static str, String); 3] {
    [
        ("one_target", measurement_file(scans, false)),
        ("two_targets", measurement_file(scans, true)),
        (
            "one_target_shuffled",
            shuffled(&measurement_file(scans, false)),
        ),
    ]
}

/// The four sensors `S1`..`S4` of the files.
pub fn sensors() -> Vec<Sensor> {
    parse_sensors(
        b"id,x,y,sigma_deg\nS1,0,0,0.1\nS2,1000,0,0.1\nS3,0,1000,0.1\nS4,1000,1000,0.1\n",
        "sensors.csv",
    )
    .unwrap()
}

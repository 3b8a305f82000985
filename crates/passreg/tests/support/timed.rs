//! An asynchronous, timestamped data set for the motion-model benchmark and examples
//! (math.md §11): five sensors with their own period, phase and jitter, ten targets at
//! constant velocity, every sensor seeing every target.
#![allow(dead_code)]

use passreg::geometry::{Point, azimuth};
use passreg::measurements::TimedRecord;
use passreg::time::{TimeFormat, Timestamp};
use passreg::{Measurements, Sensor};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// An epoch-sized start time (2025-12-06), so that time differences are tested exactly.
pub const EPOCH_NS: i64 = 1_765_000_000_000_000_000;

/// Five sensors around a 100 km field (σ 0.5–1°, biases a few degrees).
pub fn sensors() -> Vec<Sensor> {
    vec![
        Sensor::from_degrees("A", 0.0, 0.0, 0.5, Some(-4.0)),
        Sensor::from_degrees("B", 100.0, 0.0, 1.0, Some(7.0)),
        Sensor::from_degrees("C", 50.0, 90.0, 1.0, Some(-7.0)),
        Sensor::from_degrees("D", -40.0, 60.0, 0.8, Some(3.0)),
        Sensor::from_degrees("E", 120.0, 80.0, 0.7, Some(1.5)),
    ]
}

/// Target `j` of ten: a constant-velocity track across the field (km, km/s).
pub fn target(j: usize, t: f64) -> Point {
    let a = j as f64 * 0.63;
    let (x0, y0) = (50.0 + 30.0 * a.cos(), 40.0 + 25.0 * a.sin());
    let (vx, vy) = (0.02 * (a + 1.0).sin(), 0.02 * (a + 1.0).cos());
    Point::new(x0 + vx * t, y0 + vy * t)
}

/// `rows` measurements (about; `rows / 50` per sensor and target): sensor `i` reports
/// every target at its own period `0.1 · (1 + i/7)` s from a phase `0.013 i` s with a
/// Gaussian jitter of 5 ms (times rounded to the microsecond), with its bias and noise.
pub fn simulate(rows: usize, seed: u64) -> Measurements {
    let s = sensors();
    let per_pair = rows / (s.len() * 10);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let unit = Normal::new(0.0, 1.0).unwrap();
    let mut records = Vec::with_capacity(per_pair * s.len() * 10);
    for j in 0..10 {
        let label = format!("T{j}");
        for (i, sensor) in s.iter().enumerate() {
            let period = 0.1 * (1.0 + i as f64 / 7.0);
            for k in 0..per_pair {
                let t = 0.013 * i as f64 + k as f64 * period + 0.005 * unit.sample(&mut rng);
                let t = (t * 1e6).round() / 1e6;
                let p = target(j, t);
                let z = azimuth(&sensor.position, &p)
                    + sensor.bias_rad.unwrap()
                    + sensor.sigma_rad * unit.sample(&mut rng);
                records.push(TimedRecord {
                    target: label.clone(),
                    time: Timestamp(EPOCH_NS + (t * 1e9).round() as i64),
                    sensor: i,
                    azimuth_rad: passreg::angle::wrap_pi(z),
                });
            }
        }
    }
    Measurements::from_timed_records(s.len(), &records, TimeFormat::Seconds, None)
        .expect("distinct times per sensor")
}

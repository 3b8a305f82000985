//! Small simulators shared (through `#[path]`) by the ML statistics test, the ML examples
//! and the ML benchmarks: the paper's scenario (math.md §8) and a long four-sensor track.
#![allow(dead_code)]

use passreg::geometry::{Point, azimuth};
use passreg::{Measurements, Record, Sensor};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The paper's sensors A, B, C (σ = 0.5°, 1°, 1°; biases −4°, 7°, −7°), plus, when
/// `n = 4`, a sensor D at (200, 100) with σ = 0.8° and bias 3°.
pub fn sensors(n: usize) -> Vec<Sensor> {
    let mut s = vec![
        Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
        Sensor::from_degrees("B", 80.0, 75.0, 1.0, Some(7.0)),
        Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
        Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(3.0)),
    ];
    s.truncate(n);
    s
}

/// The paper's trajectory: `x = 130 + 150 sin(0.06k)`, `y = 30 − 5k`.
pub fn paper_point(k: i64) -> Point {
    Point::new(
        130.0 + 150.0 * (0.06 * k as f64).sin(),
        30.0 - 5.0 * k as f64,
    )
}

/// A long track for large problems: the paper's sine in x, a slow sweep in y between −150
/// and 40, which crosses the baselines A–B, B–C and C–D but keeps 35 km or more from every
/// sensor.
pub fn long_point(k: i64) -> Point {
    let t = k as f64;
    Point::new(
        130.0 + 150.0 * (0.06 * t).sin(),
        -55.0 + 95.0 * (0.0007 * t).cos(),
    )
}

/// Biased, noisy bearings of every sensor at every point (one unnamed target); run `run`
/// of `seed` uses ChaCha8 stream `run`.
pub fn simulate(sensors: &[Sensor], points: &[(i64, Point)], seed: u64, run: u64) -> Measurements {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let mut recs = Vec::with_capacity(points.len() * sensors.len());
    for &(scan, x) in points {
        for (i, s) in sensors.iter().enumerate() {
            let e: f64 = normal.sample(&mut rng);
            recs.push(Record {
                target: String::new(),
                scan,
                sensor: i,
                azimuth_rad: azimuth(&s.position, &x) + s.bias_rad.unwrap() + s.sigma_rad * e,
            });
        }
    }
    Measurements::from_records(sensors.len(), &recs).unwrap()
}

/// The paper's 100 scans.
pub fn paper_points() -> Vec<(i64, Point)> {
    (1..=100).map(|k| (k, paper_point(k))).collect()
}

/// `n` scans of the long track.
pub fn long_points(n: usize) -> Vec<(i64, Point)> {
    (1..=n as i64).map(|k| (k, long_point(k))).collect()
}

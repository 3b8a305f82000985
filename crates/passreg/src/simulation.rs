//! Simulation of biased, noisy bearing measurements from a scenario (ChaCha8, seeded).
//!
//! Every sensor `i` that detects target position `x(k)` reports (math.md §2)
//!
//! ```text
//! z_i(k) = wrap( atan2(x − s_x,i, y − s_y,i) + β_i + σ_i·n ),   n ~ N(0, 1)
//! ```
//!
//! A sensor with detection probability `p_i < 1` reports with probability `p_i` (one
//! uniform draw per (target, scan, sensor), before the noise draw; no draw when `p_i = 1`).
//! Draws are made in the order target, scan, sensor, so the same generator state gives the
//! same data. A target at a sensor's own position gets no bearing from that sensor
//! (within `1e-9 · (1 + |sensor|)`).
//!
//! Random numbers: `rand` 0.10 with its `chacha` feature provides
//! [`rand::rngs::ChaCha8Rng`]; the generator trait is [`rand::Rng`] (the old `RngCore`),
//! the convenience methods (`random`, `random_bool`, …) are in [`rand::RngExt`], and
//! `rand_distr` 0.6's [`StandardNormal`] samples from any `R: Rng + ?Sized`. Monte Carlo run
//! `r` of seed `s` uses [`run_rng`]`(s, r)`: `ChaCha8Rng::seed_from_u64(s)` then
//! `set_stream(r)`, independent streams that do not depend on which thread runs them.

use rand::rngs::ChaCha8Rng;
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::angle::wrap_pi;
use crate::error::{Error, Result};
use crate::geometry::{Point, azimuth};
use crate::measurements::{Measurements, Record, RecordStations, Station};
use crate::platform::{Place, Track};
use crate::scenario::Scenario;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// The random generator of Monte Carlo run `run` of seed `seed`:
/// `ChaCha8Rng::seed_from_u64(seed)` followed by `set_stream(run)`.
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// Whether `target` is at `sensor`'s own position ([`crate::geometry::at_position`]), where
/// the bearing is undefined: such pairs are not simulated.
pub(crate) fn at_sensor(sensor: &crate::geometry::Point, target: &crate::geometry::Point) -> bool {
    crate::geometry::at_position(sensor, target)
}

/// One simulated data set.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulated {
    /// The scenario's sensors, with their true biases (and clock offsets).
    pub sensors: Vec<Sensor>,
    /// The simulated measurements (sensor indices refer to `sensors`).
    pub measurements: Measurements,
    /// The true positions of every target at every scan; for an asynchronous scenario at
    /// every (true) report time, `scan` in nanoseconds since [`Simulated::truth_time`]'s
    /// epoch.
    pub truth: Trajectory,
    /// The time axis of `truth` for an asynchronous scenario (its epoch the scenario's
    /// start time); `None` for scans.
    pub truth_time: Option<crate::time::TimeAxis>,
}

/// What [`simulate_measurements_with`] adds to the true azimuths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimulationOptions {
    /// Add the true biases β_i.
    pub bias: bool,
    /// Add Gaussian noise of standard deviation σ_i.
    pub noise: bool,
    /// Drop measurements according to the detection probabilities.
    pub missed_detections: bool,
}

impl Default for SimulationOptions {
    /// Everything on: the measurement model of math.md §2.
    fn default() -> Self {
        SimulationOptions {
            bias: true,
            noise: true,
            missed_detections: true,
        }
    }
}

/// The true azimuth of `x` from sensor `s`: Karney's geodesic azimuth for a sensor on the
/// Earth (a scenario with a `centre`, math.md §13), the planar one otherwise.
fn true_azimuth(s: &Sensor, x: &Point) -> f64 {
    match &s.geodetic {
        Some(g) => g.geodesic_azimuth(x),
        None => azimuth(&s.position, x),
    }
}

/// Simulates the scenario: sensors, measurements and truth (see the module docs).
pub fn simulate<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> Simulated {
    if scenario.clocks.is_some() {
        let (measurements, truth) =
            simulate_asynchronous(scenario, rng, SimulationOptions::default());
        // The sensors carry their true clock offsets, as they carry their true biases.
        let sensors = scenario
            .sensors
            .iter()
            .zip(scenario.clocks.iter().flatten())
            .map(|(s, c)| Sensor {
                clock_offset_s: Some(c.clock_offset_s),
                ..s.clone()
            })
            .collect();
        return Simulated {
            sensors,
            measurements,
            truth,
            truth_time: Some(crate::time::TimeAxis {
                epoch: scenario.start_time,
                format: crate::time::TimeFormat::Seconds,
            }),
        };
    }
    Simulated {
        sensors: scenario.sensors.clone(),
        measurements: simulate_measurements(scenario, rng),
        truth: scenario.truth(),
        truth_time: None,
    }
}

/// Simulates an asynchronous scenario (math.md §11, [`crate::scenario`]): sensor `i`
/// reports every target at the true times `phase + k·period + jitter·e` inside the
/// target's span, with its detection probability, bias and noise, and stamps each row
/// `clock_offset` later (times on the scenario's start time, rounded to the nanosecond).
/// Returns the measurements and the truth at the true report times.
pub fn simulate_asynchronous<R: Rng + ?Sized>(
    scenario: &Scenario,
    rng: &mut R,
    options: SimulationOptions,
) -> (Measurements, Trajectory) {
    use crate::measurements::TimedRecord;
    use crate::time::{TimeFormat, Timestamp};
    let clocks = scenario.clocks.as_deref().unwrap_or(&[]);
    let epoch = scenario.start_time.0;
    let mut records = Vec::new();
    let mut truth = Vec::new();
    for target in &scenario.targets {
        let Some((a, b)) = target.time_span() else {
            continue;
        };
        let mut times: Vec<i64> = Vec::new();
        for (i, (s, c)) in scenario.sensors.iter().zip(clocks).enumerate() {
            let pd = scenario
                .detection_probability
                .get(i)
                .copied()
                .unwrap_or(1.0);
            let first = ((a - c.phase_s) / c.period_s).ceil().max(0.0) as i64;
            let mut k = first;
            loop {
                let nominal = c.phase_s + k as f64 * c.period_s;
                if nominal > b {
                    break;
                }
                k += 1;
                let mut t = nominal;
                if c.jitter_s > 0.0 {
                    let e: f64 = rng.sample(StandardNormal);
                    t += c.jitter_s * e;
                }
                if options.missed_detections && pd < 1.0 && !rng.random_bool(pd) {
                    continue;
                }
                let Some(p) = target.position_at(t) else {
                    continue;
                };
                let mut z = true_azimuth(s, &p);
                if options.bias {
                    z += s.bias_rad.unwrap_or(0.0);
                }
                if options.noise {
                    let w: f64 = rng.sample(StandardNormal);
                    z += s.sigma_rad * w;
                }
                let true_ns = (t * 1e9).round() as i64;
                times.push(true_ns);
                records.push(TimedRecord {
                    target: target.id.clone(),
                    time: Timestamp(epoch + true_ns + (c.clock_offset_s * 1e9).round() as i64),
                    sensor: i,
                    azimuth_rad: wrap_pi(z),
                });
            }
        }
        times.sort_unstable();
        times.dedup();
        for ns in times {
            if let Some(p) = target.position_at(ns as f64 * 1e-9) {
                truth.push(crate::trajectory::TrajectoryPoint {
                    target: target.id.clone(),
                    scan: ns,
                    position: p,
                });
            }
        }
    }
    // Two rows of one sensor at one stamped time (a jitter that reorders reports) keep
    // the first.
    let m = loop {
        match Measurements::from_timed_records(
            scenario.sensors.len(),
            &records,
            TimeFormat::Seconds,
            None,
        ) {
            Ok(m) => break m,
            Err(d) => {
                records.remove(d.second);
            }
        }
    };
    (m, Trajectory { points: truth })
}

/// Simulates the measurements only (what a Monte Carlo run needs).
pub fn simulate_measurements<R: Rng + ?Sized>(scenario: &Scenario, rng: &mut R) -> Measurements {
    if scenario.clocks.is_some() {
        return simulate_asynchronous(scenario, rng, SimulationOptions::default()).0;
    }
    simulate_measurements_with(scenario, rng, SimulationOptions::default())
}

/// Simulates the measurements with parts of the model switched off (e.g. noise-free data
/// for tests). With `noise` off no normal draws are made.
pub fn simulate_measurements_with<R: Rng + ?Sized>(
    scenario: &Scenario,
    rng: &mut R,
    options: SimulationOptions,
) -> Measurements {
    let n = scenario.sensors.len();
    let mut records = Vec::with_capacity(scenario.n_units() * n);
    let mut stations = Stations::new(scenario);
    for target in &scenario.targets {
        for (scan, p) in target.scans().zip(&target.positions) {
            for (i, s) in scenario.sensors.iter().enumerate() {
                let pd = scenario
                    .detection_probability
                    .get(i)
                    .copied()
                    .unwrap_or(1.0);
                if options.missed_detections && pd < 1.0 && !rng.random_bool(pd) {
                    continue;
                }
                // A moving sensor measures from where its track is (math.md §19), and
                // only while it is on its track.
                let station = stations.at(i, scan);
                let moved;
                let at = match station {
                    Some(Some(k)) => {
                        moved = stations.sensor(k);
                        &moved
                    }
                    Some(None) => {
                        // Off its track: no bearing, the draws made all the same.
                        if options.noise {
                            let _: f64 = rng.sample(StandardNormal);
                        }
                        continue;
                    }
                    None => s,
                };
                let mut z = true_azimuth(at, p);
                if options.bias {
                    z += s.bias_rad.unwrap_or(0.0);
                }
                if options.noise {
                    let w: f64 = rng.sample(StandardNormal);
                    z += s.sigma_rad * w;
                }
                // No bearing of a target at the sensor itself (the draws are made all the
                // same, so the other measurements do not change).
                if at_sensor(&at.position, p) {
                    continue;
                }
                records.push(Record {
                    target: target.id.clone(),
                    scan,
                    sensor: i,
                    azimuth_rad: wrap_pi(z),
                });
                stations.record(station.flatten().map_or(i as u32, |k| k));
            }
        }
    }
    // Scenario validation guarantees unique target ids, so (target, scan, sensor) is unique.
    Measurements::from_records_at(n, &records, stations.of_records())
        .expect("scenario targets have unique ids")
}

/// Where sensor `i` of `scenario` measures at `scan`: its position, or for a moving sensor
/// (math.md §19) its track's at that scan (`None` off its track); the scenario's plane.
pub fn station_position(scenario: &Scenario, i: usize, scan: i64) -> Option<Point> {
    match scenario.platforms.get(i).and_then(Option::as_ref) {
        None => Some(scenario.sensors[i].position),
        Some(p) => {
            let j = usize::try_from(scan - p.track.first_scan).ok()?;
            p.track.positions.get(j).copied()
        }
    }
}

/// The stations of a scenario's moving sensors (math.md §19), one per (sensor, scan),
/// made as the simulation meets them.
struct Stations<'s> {
    scenario: &'s Scenario,
    made: std::collections::HashMap<(usize, i64), u32>,
    records: RecordStations,
}

impl<'s> Stations<'s> {
    fn new(scenario: &'s Scenario) -> Self {
        Stations {
            scenario,
            made: Default::default(),
            records: RecordStations::default(),
        }
    }

    /// `None` for a sensor that does not move; `Some(None)` for a moving sensor off its
    /// track at `scan`; else its station's index.
    fn at(&mut self, i: usize, scan: i64) -> Option<Option<u32>> {
        let platform = self.scenario.platforms.get(i)?.as_ref()?;
        let n = self.scenario.sensors.len();
        if let Some(&k) = self.made.get(&(i, scan)) {
            return Some(Some(k));
        }
        let track = &platform.track;
        // Before its track's first scan or after its last: off its track.
        let Some((j, &x)) = usize::try_from(scan - track.first_scan)
            .ok()
            .and_then(|j| Some((j, track.positions.get(j)?)))
        else {
            return Some(None);
        };
        let sensor = &self.scenario.sensors[i];
        let place = |x: Point| match &sensor.geodetic {
            Some(g) => {
                let (lat, lon) = g.frame.to_geodetic(&x);
                Station::geodetic(i as u32, crate::geodesy::GeoPoint::new(lat, lon), &g.frame)
            }
            None => Station::planar(i as u32, x),
        };
        let mut station = place(x);
        if platform.relative_bearings {
            // The heading is the course: towards the next position (from the previous one
            // at the track's end), clockwise from true north at the station.
            let (from, to) = match track.positions.get(j + 1) {
                Some(&next) => (station.at(sensor), next),
                None => (place(track.positions[j - 1]).at(sensor), x),
            };
            station.heading_rad = Some(true_azimuth(&from, &to));
        }
        self.records.table.push(station);
        let k = (n + self.records.table.len() - 1) as u32;
        self.made.insert((i, scan), k);
        Some(Some(k))
    }

    /// Station `k` (beyond the sensors') as a sensor.
    fn sensor(&self, k: u32) -> Sensor {
        let st = &self.records.table[k as usize - self.scenario.sensors.len()];
        st.at(&self.scenario.sensors[st.sensor as usize])
    }

    /// The station of the record just pushed.
    fn record(&mut self, k: u32) {
        self.records.index.push(k);
    }

    /// The records' stations, when a sensor moved.
    fn of_records(&self) -> Option<&RecordStations> {
        (!self.records.table.is_empty()).then_some(&self.records)
    }
}

/// Biased, noisy bearings of the points of `truth` by every sensor, for tests, examples and
/// benchmarks that build their own trajectories ([`simulate_measurements`] simulates a
/// scenario). For each point in order and each sensor in order one standard normal `e` is
/// drawn; then, when `keep(point index, scan, sensor index)`, the measurement
///
/// ```text
/// z = wrap( h_i(x) + β_i + noise_scale · σ_i · e )
/// ```
///
/// is recorded (β_i = 0 for a sensor without a true bias; `noise_scale = 0` gives
/// noise-free data, with the same draws). Fails when two points share (target, scan).
pub fn simulate_trajectory<R: Rng + ?Sized>(
    sensors: &[Sensor],
    truth: &Trajectory,
    noise_scale: f64,
    rng: &mut R,
    keep: impl Fn(usize, i64, usize) -> bool,
) -> Result<Measurements> {
    let mut records = Vec::with_capacity(truth.len() * sensors.len());
    for (j, p) in truth.points.iter().enumerate() {
        for (i, s) in sensors.iter().enumerate() {
            let e: f64 = rng.sample(StandardNormal);
            if !keep(j, p.scan, i) {
                continue;
            }
            records.push(Record {
                target: p.target.clone(),
                scan: p.scan,
                sensor: i,
                azimuth_rad: wrap_pi(
                    true_azimuth(s, &p.position)
                        + s.bias_rad.unwrap_or(0.0)
                        + noise_scale * s.sigma_rad * e,
                ),
            });
        }
    }
    Measurements::from_records(sensors.len(), &records).map_err(|d| {
        let r = &records[d.second];
        Error::input(
            "trajectory",
            None,
            Some("scan"),
            format!("repeats scan {} of target \"{}\"", r.scan, r.target),
        )
    })
}

/// [`simulate_trajectory`] with moving sensors (math.md §19): sensor `i` with
/// `platforms[i]` measures a point of scan `k` from where its track puts it at `k`
/// ([`Track::at`]), one station per (sensor, scan). A geodetic field's station is placed
/// in its sensor's frame. A scan outside a track's span is an error naming the sensor.
pub fn simulate_trajectory_moving<R: Rng + ?Sized>(
    sensors: &[Sensor],
    platforms: &[Option<Track>],
    truth: &Trajectory,
    noise_scale: f64,
    rng: &mut R,
    keep: impl Fn(usize, i64, usize) -> bool,
) -> Result<Measurements> {
    let n = sensors.len();
    let mut records = Vec::with_capacity(truth.len() * n);
    let mut stations = RecordStations::default();
    let mut seen = std::collections::HashMap::<(usize, i64), u32>::new();
    for (j, p) in truth.points.iter().enumerate() {
        for (i, s) in sensors.iter().enumerate() {
            let e: f64 = rng.sample(StandardNormal);
            if !keep(j, p.scan, i) {
                continue;
            }
            let station = match platforms.get(i).and_then(Option::as_ref) {
                None => i as u32,
                Some(track) => match seen.get(&(i, p.scan)) {
                    Some(&k) => k,
                    None => {
                        let fix = track.at(p.scan).ok_or_else(|| {
                            Error::input(
                                "trajectory",
                                None,
                                Some("scan"),
                                format!(
                                    "scan {} is outside the track of moving sensor \"{}\"",
                                    p.scan, s.id
                                ),
                            )
                        })?;
                        let st = match (fix.place, &s.geodetic) {
                            (Place::Geodetic(g), Some(geo)) => {
                                Station::geodetic(i as u32, g, &geo.frame)
                            }
                            (Place::Planar(x), None) => Station::planar(i as u32, x),
                            _ => {
                                return Err(Error::input(
                                    "trajectory",
                                    None,
                                    None,
                                    format!(
                                        "the track of sensor \"{}\" and its position are of \
                                         different kinds (x/y and lat/lon)",
                                        s.id
                                    ),
                                ));
                            }
                        };
                        stations.table.push(st);
                        let k = (n + stations.table.len() - 1) as u32;
                        seen.insert((i, p.scan), k);
                        k
                    }
                },
            };
            let at = match (station as usize).checked_sub(n) {
                Some(k) => stations.table[k].at(s),
                None => s.clone(),
            };
            if (at.position - p.position).norm() <= 1e-9 * (1.0 + at.position.norm()) {
                continue;
            }
            records.push(Record {
                target: p.target.clone(),
                scan: p.scan,
                sensor: i,
                azimuth_rad: wrap_pi(
                    true_azimuth(&at, &p.position)
                        + s.bias_rad.unwrap_or(0.0)
                        + noise_scale * s.sigma_rad * e,
                ),
            });
            stations.index.push(station);
        }
    }
    Measurements::from_records_at(n, &records, Some(&stations)).map_err(|d| {
        let r = &records[d.second];
        Error::input(
            "trajectory",
            None,
            Some("scan"),
            format!("repeats scan {} of target \"{}\"", r.scan, r.target),
        )
    })
}

/// `m` (scans or timestamps alike) with each azimuth replaced, with probability `p`, by a
/// uniform value in (−π, π], and the indices of the rows replaced (the robust estimates'
/// tests, math.md §9); the draws are `run_rng(seed, 1_000_000)`'s, row by row.
#[cfg(test)]
pub(crate) fn with_wild_azimuths(
    m: &Measurements,
    p: f64,
    seed: u64,
) -> (Measurements, Vec<usize>) {
    let mut rng = run_rng(seed, 1_000_000);
    let wild: Vec<Option<f64>> = (0..m.len())
        .map(|_| {
            rng.random_bool(p)
                .then(|| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
        })
        .collect();
    let offsets = m.offsets();
    let out = m.mapped(|u, i, z| {
        let k = m.unit(u).sensors.iter().position(|&s| s as usize == i);
        k.and_then(|k| wild[offsets[u] + k]).unwrap_or(z)
    });
    let replaced = (0..m.len()).filter(|&k| wild[k].is_some()).collect();
    (out, replaced)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::load_scenario;

    #[test]
    fn noise_free_simulation_reproduces_biased_azimuths() {
        let s = Scenario::paper();
        let mut rng = run_rng(1, 0);
        let options = SimulationOptions {
            noise: false,
            ..SimulationOptions::default()
        };
        let m = simulate_measurements_with(&s, &mut rng, options);
        assert_eq!(m.n_units(), 100);
        assert_eq!(m.len(), 300);
        let truth = s.truth();
        for u in m.units() {
            let p = truth.position("", u.key.scan).unwrap();
            for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
                let sensor = &s.sensors[i as usize];
                let expected = wrap_pi(azimuth(&sensor.position, &p) + sensor.bias_rad.unwrap());
                assert_eq!(z, expected);
            }
        }
        let unbiased = simulate_measurements_with(
            &s,
            &mut rng,
            SimulationOptions {
                noise: false,
                bias: false,
                missed_detections: false,
            },
        );
        let u = unbiased.unit(0);
        let p = truth.position("", 1).unwrap();
        assert_eq!(u.azimuth_rad[1], azimuth(&s.sensors[1].position, &p));
    }

    #[test]
    fn same_seed_same_data_different_runs_differ() {
        let s = Scenario::paper();
        let a = simulate(&s, &mut run_rng(7, 3));
        let b = simulate(&s, &mut run_rng(7, 3));
        assert_eq!(a, b);
        let c = simulate(&s, &mut run_rng(7, 4));
        let d = simulate(&s, &mut run_rng(8, 3));
        assert_ne!(a.measurements, c.measurements);
        assert_ne!(a.measurements, d.measurements);
        assert_eq!(a.truth, c.truth);
        assert_eq!(a.sensors, s.sensors);
    }

    #[test]
    fn noise_has_the_scenario_sigma() {
        // Residuals z − h − β over 100 runs × 100 scans: mean ≈ 0, std ≈ σ (4 % tolerance
        // is > 5 standard errors of a std estimated from 10 000 samples).
        let s = Scenario::paper();
        let truth = s.truth();
        let mut sums = [[0.0f64; 2]; 3];
        let runs = 100;
        for r in 0..runs {
            let m = simulate_measurements(&s, &mut run_rng(11, r));
            for u in m.units() {
                let p = truth.position("", u.key.scan).unwrap();
                for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
                    let sensor = &s.sensors[i as usize];
                    let e = wrap_pi(z - azimuth(&sensor.position, &p) - sensor.bias_rad.unwrap());
                    sums[i as usize][0] += e;
                    sums[i as usize][1] += e * e;
                }
            }
        }
        let n = (runs * 100) as f64;
        for (i, sensor) in s.sensors.iter().enumerate() {
            let mean = sums[i][0] / n;
            let std = (sums[i][1] / n - mean * mean).sqrt();
            assert!(
                mean.abs() < 5.0 * sensor.sigma_rad / n.sqrt(),
                "mean {mean}"
            );
            assert!((std / sensor.sigma_rad - 1.0).abs() < 0.04, "std {std}");
        }
    }

    #[test]
    fn detection_probability_drops_measurements() {
        let s = load_scenario("four_sensors").unwrap();
        let m = simulate_measurements(&s, &mut run_rng(5, 0));
        let counts = m.counts_per_sensor();
        let units = s.n_units();
        assert_eq!(m.n_units(), units);
        assert_eq!(counts[0], units);
        // D reports with probability 0.9 over 180 units: 162 expected, sd 4.
        assert!(counts[3] < units && counts[3] > 140, "{counts:?}");
        assert_eq!(m.targets(), &["T1".to_string(), "T2".to_string()]);
    }

    #[test]
    fn trajectory_simulation_keeps_the_chosen_pairs_and_draws_for_all() {
        let s = Scenario::paper();
        let truth = s.truth();
        let all = simulate_trajectory(&s.sensors, &truth, 1.0, &mut run_rng(3, 0), |_, _, _| true)
            .unwrap();
        let some = simulate_trajectory(&s.sensors, &truth, 1.0, &mut run_rng(3, 0), |j, _, i| {
            (j + i) % 4 != 0
        })
        .unwrap();
        assert_eq!(all.len(), 300);
        assert_eq!(some.len(), 225);
        // The same draws: a kept measurement equals its twin in the full data.
        for u in some.units() {
            let full = all.unit(all.find_unit("", u.key.scan).unwrap());
            for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
                assert_eq!(full.azimuth_of(i as usize), Some(z));
            }
        }
        let quiet =
            simulate_trajectory(&s.sensors, &truth, 0.0, &mut run_rng(3, 0), |_, _, _| true)
                .unwrap();
        let p = truth.points[4].position;
        let z = quiet.unit(4).azimuth_rad[2];
        let b = &s.sensors[2];
        assert_eq!(z, wrap_pi(azimuth(&b.position, &p) + b.bias_rad.unwrap()));
        let mut twice = truth.clone();
        twice.points.push(truth.points[0].clone());
        let e = simulate_trajectory(&s.sensors, &twice, 1.0, &mut run_rng(3, 0), |_, _, _| true)
            .unwrap_err();
        assert!(e.to_string().contains("repeats scan 1"), "{e}");
    }
}

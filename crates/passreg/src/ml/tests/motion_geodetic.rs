//! The motion models and known tracks (math.md §11) on a geodetic field (§13) and with
//! moving sensors (§19), against independent solvers: the dense reference of
//! `motion_reference.rs` with Karney's geodesic azimuths (`geographiclib-rs`) from each
//! station to the target's point of the ellipsoid, or with the planar azimuth from each
//! station; for exact known tracks, the closed-form optimum (the mean residual per sensor).

// Matrix code reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::geodetic::geodesic_azimuth;
use super::motion_reference::*;
use super::moving::moving_paper;
use super::*;
use crate::geodesy::{Frame, GeoPoint};
use crate::measurements::TimedRecord;
use crate::motion::{KnownPoint, KnownTracks, Motion, MotionConfig, TimeKey};
use crate::time::{TimeFormat, Timestamp};
use geographiclib_rs::{DirectGeodesic, Geodesic};
use rand::RngExt;
use rand_distr::StandardNormal;

/// A random geodetic field: four sensors within 150 km of a centre between 70°S and 70°N
/// (σ 0.3–1°, biases within ±5°), placed in their frame; with `moving`, the fourth sensor's
/// station at time `t` is 8 m/s along a geodesic from its file position.
struct Field {
    sensors: Vec<Sensor>,
    points: Vec<(f64, f64)>,
    frame: Frame,
    course_deg: f64,
}

impl Field {
    fn new(g: &Geodesic, rng: &mut ChaCha8Rng) -> Field {
        let centre = (
            rng.random_range(-70.0..70.0),
            rng.random_range(-180.0..180.0),
        );
        let points: Vec<(f64, f64)> = (0..4)
            .map(|_| {
                let (dx, dy): (f64, f64) = (
                    rng.random_range(-150.0..150.0),
                    rng.random_range(-150.0..150.0),
                );
                g.direct(
                    centre.0,
                    centre.1,
                    dx.atan2(dy).to_degrees(),
                    dx.hypot(dy) * 1e3,
                )
            })
            .collect();
        let geo: Vec<GeoPoint> = points.iter().map(|p| GeoPoint::new(p.0, p.1)).collect();
        let frame = Frame::of_points(&geo).unwrap();
        let sensors = geo
            .iter()
            .enumerate()
            .map(|(i, p)| {
                Sensor::from_degrees(
                    format!("S{i}"),
                    0.0,
                    0.0,
                    rng.random_range(0.3..1.0),
                    Some(rng.random_range(-5.0..5.0)),
                )
                .placed(*p, &frame)
            })
            .collect();
        Field {
            sensors,
            points,
            frame,
            course_deg: rng.random_range(0.0..360.0),
        }
    }

    /// Where sensor `i` is at true time `t` (lat, lon).
    fn station(&self, g: &Geodesic, i: usize, t: f64, moving: bool) -> (f64, f64) {
        let p = self.points[i];
        if moving && i == 3 {
            g.direct(p.0, p.1, self.course_deg, 8.0 * (t - 200.0))
        } else {
            p
        }
    }
}

/// Timestamped bearings of `paths` (frame points) by every sensor at its own times
/// (`schedule[i]`, its clock; taken at `t − offsets[i]`): Karney's azimuth from its station
/// to the target's point, plus bias and noise. Also each row's station (lat, lon), in the
/// order of the records.
fn geodesic_bearings(
    g: &Geodesic,
    field: &Field,
    paths: &[(&str, &Path)],
    schedule: &[Vec<f64>],
    offsets: &[f64],
    moving: bool,
    rng: &mut ChaCha8Rng,
) -> Measurements {
    let mut records = Vec::new();
    let mut stations = crate::measurements::RecordStations::default();
    let n = field.sensors.len();
    for (label, path) in paths {
        for (i, s) in field.sensors.iter().enumerate() {
            for &t in &schedule[i] {
                let p = path(t - offsets[i]);
                let target = field.frame.to_geodetic(&p);
                let at = field.station(g, i, t, moving);
                let e: f64 = rng.sample(StandardNormal);
                records.push(TimedRecord {
                    target: label.to_string(),
                    time: Timestamp(EPOCH_NS + (t * 1e9).round() as i64),
                    sensor: i,
                    azimuth_rad: wrap_pi(
                        geodesic_azimuth(g, at, target) + s.bias_rad.unwrap() + s.sigma_rad * e,
                    ),
                });
                if moving && i == 3 {
                    let st = crate::measurements::Station::geodetic(
                        3,
                        GeoPoint::new(at.0, at.1),
                        &field.frame,
                    );
                    stations.table.push(st);
                    stations.index.push((n + stations.table.len() - 1) as u32);
                } else {
                    stations.index.push(i as u32);
                }
            }
        }
    }
    let at = moving.then_some(&stations);
    Measurements::from_timed_records_at(n, &records, TimeFormat::Seconds, None, at).unwrap()
}

/// The station (lat, lon) of every station index of `m` for `field`.
fn station_points(field: &Field, m: &Measurements) -> Vec<(f64, f64)> {
    m.station_table(&field.sensors)
        .iter()
        .map(|s| {
            let g = s.geodetic.expect("geodetic station").point;
            (g.lat_deg, g.lon_deg)
        })
        .collect()
}

/// The largest bias difference (degrees) between an estimate and a reference.
fn worst_bias(e: &Estimate, reference: &[f64]) -> f64 {
    e.bias_rad
        .iter()
        .zip(reference)
        .map(|(b, r)| wrap_pi(b - r).to_degrees().abs())
        .fold(0.0, f64::max)
}

/// CV, NCV and CV with clock offsets on random geodetic fields, with fixed and with moving
/// sensors: the estimate is the geodesic MAP optimum of the dense reference (Karney's
/// azimuths from each row's station, tracks linear in the field's frame) to 1e-5°, and its
/// covariance the reference's to 1 %.
#[test]
fn geodetic_motion_models_are_the_geodesic_optimum() {
    let g = Geodesic::wgs84();
    let mut rng = ChaCha8Rng::seed_from_u64(181);
    // PASSREG_MOVING_CASES fields per case (default 1).
    let fields: usize = count_from_env("PASSREG_MOVING_CASES", 1);
    let mut worst = 0.0_f64;
    let mut worst_cov = 0.0_f64;
    let mut runs = 0;
    for _ in 0..fields {
        for (motion, offsets_on, moving) in [
            (Motion::Cv, false, false),
            (Motion::Ncv, false, false),
            (Motion::Cv, true, false),
            (Motion::Cv, false, true),
            (Motion::Ncv, false, true),
        ] {
            let field = Field::new(&g, &mut rng);
            let c = field.frame.to_local(&GeoPoint::new(
                field.points[0].0 + rng.random_range(-1.0..1.0),
                field.points[0].1,
            ));
            let (vx, vy): (f64, f64) = (rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
            let a = straight(c.x - 200.0 * vx, c.y - 200.0 * vy, vx, vy);
            let b = straight(c.x + 80.0, c.y - 60.0, -vy, vx);
            let schedule = async_schedule(&[10.0, 12.5, 15.0, 9.0], &[0.0, 3.0, 6.0, 1.0], 400.0);
            let offsets = if offsets_on {
                [0.0, 2.0, -3.0, 4.5]
            } else {
                [0.0; 4]
            };
            let m = geodesic_bearings(
                &g,
                &field,
                &[("a", &a), ("b", &b)],
                &schedule,
                &offsets,
                moving,
                &mut rng,
            );
            let q = 1e-4;
            let cfg = MotionConfig {
                motion,
                process_noise: q,
                estimate_time_offsets: offsets_on,
                ..Default::default()
            };
            let e = estimate_with(&m, &field.sensors, cfg);
            assert!(e.converged(), "{motion:?}: {:?}", e.termination);
            let points = station_points(&field, &m);
            let model =
                |st: usize, p: Point| geodesic_azimuth(&g, points[st], field.frame.to_geodetic(&p));
            let d = Dense {
                sensors: &field.sensors,
                m: &m,
                motion,
                q,
                offset_of: (0..4)
                    .map(|i| (offsets_on && i > 0).then(|| i - 1))
                    .collect(),
                scan_period: 1.0,
                groups: (motion == Motion::Ncv).then(|| motion_details(&e).ncv_states.clone()),
                model: Some(&model),
            };
            let dense = d.solve(truth_start(&d, &offsets, &[&a, &b]));
            worst = worst.max(worst_bias(&e, dense.0.as_slice()));
            let cov = motion_details(&e).covariance.joint();
            for i in 0..4 {
                let rel = (cov[(i, i)] / dense.1[(i, i)] - 1.0).abs();
                worst_cov = worst_cov.max(rel);
            }
            if offsets_on {
                for o in 0..3 {
                    let got = cov_offset_value(motion_details(&e), o);
                    assert!((got - dense.0[4 + o]).abs() < 1e-4, "offset {o}: {got}");
                }
            }
            runs += 1;
        }
    }
    println!(
        "geodetic motion models vs the geodesic optimum over {runs} cases: largest bias \
         difference {worst:.2e}°, variance {worst_cov:.2e} relative"
    );
    assert!(worst < 1e-5, "{worst}");
    assert!(worst_cov < 0.01, "{worst_cov}");
}

/// Exact known tracks on a geodetic field, a sensor moving: the only unknowns are the
/// biases, whose optimum is each sensor's mean of `wrap(z − h_Karney(p_known))` (the known
/// positions interpolated in the frame); the estimate agrees to 1e-5°.
#[test]
fn geodetic_known_tracks_are_the_geodesic_optimum() {
    let g = Geodesic::wgs84();
    let mut rng = ChaCha8Rng::seed_from_u64(182);
    let mut worst = 0.0_f64;
    for moving in [false, true] {
        let field = Field::new(&g, &mut rng);
        let c = field
            .frame
            .to_local(&GeoPoint::new(field.points[1].0, field.points[1].1));
        let a = straight(c.x + 40.0, c.y - 30.0, 0.15, 0.2);
        let schedule = async_schedule(&[10.0, 12.5, 15.0, 9.0], &[0.0, 3.0, 6.0, 1.0], 400.0);
        let m = geodesic_bearings(
            &g,
            &field,
            &[("ais", &a)],
            &schedule,
            &[0.0; 4],
            moving,
            &mut rng,
        );
        // Known points every 20 s (between them the track is interpolated linearly).
        let points: Vec<KnownPoint> = (0..=21)
            .map(|k| {
                let t = k as f64 * 20.0;
                let p = a(t);
                KnownPoint {
                    target: "ais".into(),
                    at: TimeKey::Time(Timestamp(EPOCH_NS + (t * 1e9) as i64)),
                    x: p.x,
                    y: p.y,
                    std: None,
                }
            })
            .collect();
        let cfg = MotionConfig {
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        };
        let e = estimate_with(&m, &field.sensors, cfg);
        assert!(e.converged());
        let stations = station_points(&field, &m);
        let mut sums = [(0.0, 0usize); 4];
        for u in 0..m.n_units() {
            let unit = m.unit(u);
            let p = field.frame.to_geodetic(&a(m.unit_time_s(u, 1.0)));
            for ((&i, &z), &st) in unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations) {
                let i = i as usize;
                let d = wrap_pi(z - geodesic_azimuth(&g, stations[st as usize], p));
                sums[i].0 += d;
                sums[i].1 += 1;
            }
        }
        let reference: Vec<f64> = sums.iter().map(|(s, k)| s / *k as f64).collect();
        worst = worst.max(worst_bias(&e, &reference));
    }
    println!("geodetic known tracks vs the closed-form optimum: {worst:.2e}°");
    assert!(worst < 1e-5, "{worst}");
}

/// The planar paper scenario with C on a platform (`moving.rs`): CV and NCV read each
/// bearing from its station, and the estimate is the dense reference's optimum over the
/// same stations to 1e-8°; with the paper's track as an exact known track, the biases are
/// each sensor's mean residual from its stations.
#[test]
fn planar_motion_models_read_moving_sensors_at_their_stations() {
    let (s, m) = moving_paper(1.0, 3);
    assert!(m.has_stations());
    let table: Vec<Point> = m.station_table(&s).iter().map(|st| st.position).collect();
    let model = |st: usize, p: Point| azimuth(&table[st], &p);
    let path: Path = Box::new(|t: f64| paper_point_at(t));
    for (motion, q) in [(Motion::Cv, 1.0), (Motion::Ncv, 0.01)] {
        let cfg = MotionConfig {
            motion,
            process_noise: q,
            ..Default::default()
        };
        let e = estimate_with(&m, &s, cfg);
        assert!(e.converged(), "{motion:?}: {:?}", e.termination);
        let d = Dense {
            sensors: &s,
            m: &m,
            motion,
            q,
            offset_of: vec![None; 3],
            scan_period: 1.0,
            groups: (motion == Motion::Ncv).then(|| motion_details(&e).ncv_states.clone()),
            model: Some(&model),
        };
        let reference = d.solve(truth_start(&d, &[0.0; 3], &[&path]));
        let worst = worst_bias(&e, reference.0.as_slice());
        println!("{motion:?} with a moving sensor vs the dense reference: {worst:.2e}°");
        assert!(worst < 1e-8, "{motion:?}: {worst}");
    }
    let points = (1..=100)
        .map(|k| KnownPoint {
            target: String::new(),
            at: TimeKey::Scan(k),
            x: paper_point(k).x,
            y: paper_point(k).y,
            std: None,
        })
        .collect();
    let cfg = MotionConfig {
        known_tracks: Some(KnownTracks { points }),
        ..Default::default()
    };
    let e = estimate_with(&m, &s, cfg);
    let mut sums = [(0.0, 0usize); 3];
    for u in 0..m.n_units() {
        let unit = m.unit(u);
        let p = paper_point(unit.key.scan);
        for ((&i, &z), &st) in unit.sensors.iter().zip(unit.azimuth_rad).zip(unit.stations) {
            sums[i as usize].0 += wrap_pi(z - azimuth(&table[st as usize], &p));
            sums[i as usize].1 += 1;
        }
    }
    let reference: Vec<f64> = sums.iter().map(|(s, k)| s / *k as f64).collect();
    let worst = worst_bias(&e, &reference);
    println!("known track with a moving sensor vs the closed form: {worst:.2e}°");
    assert!(worst < 1e-9, "{worst}");
}

/// The paper's track at time `t` (scans, linear between them).
fn paper_point_at(t: f64) -> Point {
    let k = t.floor().clamp(1.0, 99.0);
    let f = t - k;
    let (a, b) = (paper_point(k as i64), paper_point(k as i64 + 1));
    a + f * (b - a)
}

//! The geodetic exact ML (math.md §13) against an independent solver: a dense
//! Gauss–Newton over the biases and every unit's latitude and longitude, with Karney's
//! geodesic azimuths (`geographiclib-rs`) and their derivatives by central differences.

use super::*;
use crate::geodesy::{Frame, GeoPoint};
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use rand::RngExt;

/// The geodesic azimuth (radians) from `a` to `b` (degrees).
pub(super) fn geodesic_azimuth(g: &Geodesic, a: (f64, f64), b: (f64, f64)) -> f64 {
    let (azi1, _, _): (f64, f64, f64) = g.inverse(a.0, a.1, b.0, b.1);
    azi1.to_radians()
}

/// The geodesic ML optimum by Gauss–Newton from the truth: parameters the biases
/// (radians) and each unit's (lat, lon) in degrees. Returns the biases.
fn geodesic_optimum(
    g: &Geodesic,
    sensors: &[(f64, f64, f64)],
    z: &[Vec<f64>],
    beta0: &[f64],
    targets0: &[(f64, f64)],
) -> Vec<f64> {
    geodesic_optimum_moving(
        g,
        sensors,
        &|_, i| (sensors[i].0, sensors[i].1),
        z,
        beta0,
        targets0,
    )
}

/// [`geodesic_optimum`] with sensor `i` at `station(u, i)` (lat, lon) for unit `u`'s
/// bearing (a moving sensor, math.md §19).
fn geodesic_optimum_moving(
    g: &Geodesic,
    sensors: &[(f64, f64, f64)],
    station: &dyn Fn(usize, usize) -> (f64, f64),
    z: &[Vec<f64>],
    beta0: &[f64],
    targets0: &[(f64, f64)],
) -> Vec<f64> {
    let n = sensors.len();
    let k = targets0.len();
    let dim = n + 2 * k;
    let mut p = DVector::zeros(dim);
    p.rows_mut(0, n).copy_from_slice(beta0);
    for (u, t) in targets0.iter().enumerate() {
        p[n + 2 * u] = t.0;
        p[n + 2 * u + 1] = t.1;
    }
    let d = 1e-6;
    for _ in 0..12 {
        let mut a = DMatrix::<f64>::zeros(dim, dim);
        let mut b = DVector::<f64>::zeros(dim);
        for u in 0..k {
            let (lat, lon) = (p[n + 2 * u], p[n + 2 * u + 1]);
            for (i, s) in sensors.iter().enumerate() {
                let w = 1.0 / (s.2 * s.2);
                let at = station(u, i);
                let r = wrap_pi(z[u][i] - p[i] - geodesic_azimuth(g, at, (lat, lon)));
                let hl = (geodesic_azimuth(g, at, (lat + d, lon))
                    - geodesic_azimuth(g, at, (lat - d, lon)))
                    / (2.0 * d);
                let hm = (geodesic_azimuth(g, at, (lat, lon + d))
                    - geodesic_azimuth(g, at, (lat, lon - d)))
                    / (2.0 * d);
                // ∂h/∂(β_i, lat, lon) = (1, hl, hm)
                let idx = [i, n + 2 * u, n + 2 * u + 1];
                let jac = [1.0, hl, hm];
                for (x, &ix) in idx.iter().enumerate() {
                    b[ix] += w * jac[x] * r;
                    for (y, &iy) in idx.iter().enumerate() {
                        a[(ix, iy)] += w * jac[x] * jac[y];
                    }
                }
            }
        }
        let step = a.cholesky().expect("positive definite").solve(&b);
        p += &step;
        if step.rows(0, n).amax() < 1e-13 {
            break;
        }
    }
    p.rows(0, n).iter().copied().collect()
}

/// On random fields (centres from 70°S to 70°N, sensors within 150 km of the centre,
/// targets within 250 km, biases within ±5°), the geodetic ML biases are the geodesic ML
/// optimum of the independent solver to 1e-5°; on a fourth field, sensors within 400 km
/// and targets within 700 km, some measurements lie beyond the series' range (Karney's
/// correction and the second iteration), and they are too.
#[test]
fn geodetic_ml_is_the_geodesic_optimum() {
    let g = Geodesic::wgs84();
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let mut worst = [0.0_f64; 2];
    for (field, (rs, rt)) in [
        (150.0, 250.0),
        (150.0, 250.0),
        (150.0, 250.0),
        (400.0, 700.0),
    ]
    .into_iter()
    .enumerate()
    {
        let centre = (
            rng.random_range(-70.0..70.0),
            rng.random_range(-180.0..180.0),
        );
        let at = |rng: &mut ChaCha8Rng, r: f64| -> (f64, f64) {
            let (dx, dy): (f64, f64) = (rng.random_range(-r..r), rng.random_range(-r..r));
            g.direct(
                centre.0,
                centre.1,
                dx.atan2(dy).to_degrees(),
                dx.hypot(dy) * 1e3,
            )
        };
        let n = 4;
        let sensors: Vec<(f64, f64, f64)> = (0..n)
            .map(|_| {
                let (lat, lon) = at(&mut rng, rs);
                (lat, lon, rng.random_range(0.3_f64..1.0).to_radians())
            })
            .collect();
        let beta: Vec<f64> = (0..n)
            .map(|_| rng.random_range(-5.0_f64..5.0).to_radians())
            .collect();
        let targets: Vec<(f64, f64)> = (0..40).map(|_| at(&mut rng, rt)).collect();
        let z: Vec<Vec<f64>> = targets
            .iter()
            .map(|t| {
                sensors
                    .iter()
                    .zip(&beta)
                    .map(|(s, b)| {
                        let noise: f64 = rng.sample(rand_distr::StandardNormal);
                        geodesic_azimuth(&g, (s.0, s.1), *t) + b + s.2 * noise
                    })
                    .collect()
            })
            .collect();
        let points: Vec<GeoPoint> = sensors.iter().map(|s| GeoPoint::new(s.0, s.1)).collect();
        let frame = Frame::of_points(&points).unwrap();
        let ss: Vec<Sensor> = sensors
            .iter()
            .zip(&points)
            .enumerate()
            .map(|(i, (s, p))| {
                Sensor::from_degrees(format!("S{i}"), 0.0, 0.0, s.2.to_degrees(), None)
                    .placed(*p, &frame)
            })
            .collect();
        let records: Vec<Record> = z
            .iter()
            .enumerate()
            .flat_map(|(u, zs)| {
                zs.iter().enumerate().map(move |(i, &z)| Record {
                    target: String::new(),
                    scan: u as i64 + 1,
                    sensor: i,
                    azimuth_rad: z,
                })
            })
            .collect();
        let m = Measurements::from_records(n, &records).unwrap();
        let beyond = targets
            .iter()
            .flat_map(|t| {
                let p = frame.to_local(&GeoPoint::new(t.0, t.1));
                ss.iter()
                    .filter(move |s| s.geodetic.unwrap().row.beyond_series(p.x, p.y))
            })
            .count();
        assert_eq!(
            beyond > 0,
            field == 3,
            "{beyond} measurements beyond the series"
        );
        let e = MlEstimator::new().estimate(&ss, &m).unwrap();
        assert!(e.converged());
        let reference = geodesic_optimum(&g, &sensors, &z, &beta, &targets);
        let w = &mut worst[usize::from(field == 3)];
        for (b, r) in e.bias_rad.iter().zip(&reference) {
            *w = w.max(wrap_pi(b - r).to_degrees().abs());
        }
    }
    println!(
        "geodetic ML vs the geodesic optimum: largest bias difference {:.2e}° (the series), \
         {:.2e}° (with Karney's correction beyond it)",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-5 && worst[1] < 1e-5, "{worst:?}");
}

/// A moving sensor on a geodetic field (math.md §19): the fourth sensor steams 120 km
/// over the scans, each bearing read from where it was. On random fields ML's biases are
/// the geodesic optimum of the independent solver (which reads the same stations) to
/// 1e-5°, and so, within their noise, are the modified MLR's.
#[test]
fn geodetic_moving_sensor_is_the_geodesic_optimum() {
    let g = Geodesic::wgs84();
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut worst = 0.0_f64;
    // PASSREG_MOVING_CASES fields (default 3).
    let fields: usize = count_from_env("PASSREG_MOVING_CASES", 3);
    for _ in 0..fields {
        let centre = (
            rng.random_range(-70.0..70.0),
            rng.random_range(-180.0..180.0),
        );
        let at = |rng: &mut ChaCha8Rng, r: f64| -> (f64, f64) {
            let (dx, dy): (f64, f64) = (rng.random_range(-r..r), rng.random_range(-r..r));
            g.direct(
                centre.0,
                centre.1,
                dx.atan2(dy).to_degrees(),
                dx.hypot(dy) * 1e3,
            )
        };
        let n = 4;
        let sensors: Vec<(f64, f64, f64)> = (0..n)
            .map(|_| {
                let (lat, lon) = at(&mut rng, 150.0);
                (lat, lon, rng.random_range(0.3_f64..1.0).to_radians())
            })
            .collect();
        let beta: Vec<f64> = (0..n)
            .map(|_| rng.random_range(-5.0_f64..5.0).to_radians())
            .collect();
        let k = 40;
        let course: f64 = rng.random_range(0.0..360.0);
        // The ship: 3 km per scan along a geodesic from the fourth sensor's position.
        let ship: Vec<(f64, f64)> = (0..k)
            .map(|u| {
                let s = sensors[3];
                g.direct(s.0, s.1, course, (u as f64 - 20.0) * 3e3)
            })
            .collect();
        let station = |u: usize, i: usize| {
            if i == 3 {
                ship[u]
            } else {
                (sensors[i].0, sensors[i].1)
            }
        };
        let targets: Vec<(f64, f64)> = (0..k).map(|_| at(&mut rng, 250.0)).collect();
        let z: Vec<Vec<f64>> = targets
            .iter()
            .enumerate()
            .map(|(u, t)| {
                (0..n)
                    .map(|i| {
                        let noise: f64 = rng.sample(rand_distr::StandardNormal);
                        geodesic_azimuth(&g, station(u, i), *t) + beta[i] + sensors[i].2 * noise
                    })
                    .collect()
            })
            .collect();
        let points: Vec<GeoPoint> = sensors.iter().map(|s| GeoPoint::new(s.0, s.1)).collect();
        let frame = Frame::of_points(&points).unwrap();
        let ss: Vec<Sensor> = sensors
            .iter()
            .zip(&points)
            .enumerate()
            .map(|(i, (s, p))| {
                Sensor::from_degrees(format!("S{i}"), 0.0, 0.0, s.2.to_degrees(), None)
                    .placed(*p, &frame)
            })
            .collect();
        let mut records = Vec::new();
        let mut stations = crate::measurements::RecordStations::default();
        for (u, zs) in z.iter().enumerate() {
            for (i, &z) in zs.iter().enumerate() {
                records.push(Record {
                    target: String::new(),
                    scan: u as i64 + 1,
                    sensor: i,
                    azimuth_rad: z,
                });
                if i == 3 {
                    let p = GeoPoint::new(ship[u].0, ship[u].1);
                    stations
                        .table
                        .push(crate::measurements::Station::geodetic(3, p, &frame));
                    stations.index.push((n + stations.table.len() - 1) as u32);
                } else {
                    stations.index.push(i as u32);
                }
            }
        }
        let m = Measurements::from_records_at(n, &records, Some(&stations)).unwrap();
        let e = MlEstimator::new().estimate(&ss, &m).unwrap();
        assert!(e.converged());
        let reference = geodesic_optimum_moving(&g, &sensors, &station, &z, &beta, &targets);
        for (b, r) in e.bias_rad.iter().zip(&reference) {
            worst = worst.max(wrap_pi(b - r).to_degrees().abs());
        }
        let mmlr = crate::mlr::MlrConfig::modified()
            .check()
            .unwrap()
            .estimate(&ss, &m)
            .unwrap();
        let std = e.std_rad();
        for i in 0..n {
            let d = wrap_pi(mmlr.bias_rad[i] - reference[i]).abs();
            assert!(
                d < 3.0 * std[i],
                "modified MLR S{i}: {d:e} rad against σ {:e}",
                std[i]
            );
        }
    }
    println!(
        "geodetic ML, a moving sensor, vs the geodesic optimum over {fields} fields: {worst:.2e}°"
    );
    assert!(worst < 1e-5, "{worst}");
}

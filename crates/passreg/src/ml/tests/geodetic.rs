//! The geodetic exact ML (math.md §13) against an independent solver: a dense
//! Gauss–Newton over the biases and every unit's latitude and longitude, with Karney's
//! geodesic azimuths (`geographiclib-rs`) and their derivatives by central differences.

use super::*;
use crate::geodesy::{Frame, GeoPoint};
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use rand::RngExt;

/// The geodesic azimuth (radians) from `a` to `b` (degrees).
fn geodesic_azimuth(g: &Geodesic, a: (f64, f64), b: (f64, f64)) -> f64 {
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
                let r = wrap_pi(z[u][i] - p[i] - geodesic_azimuth(g, (s.0, s.1), (lat, lon)));
                let hl = (geodesic_azimuth(g, (s.0, s.1), (lat + d, lon))
                    - geodesic_azimuth(g, (s.0, s.1), (lat - d, lon)))
                    / (2.0 * d);
                let hm = (geodesic_azimuth(g, (s.0, s.1), (lat, lon + d))
                    - geodesic_azimuth(g, (s.0, s.1), (lat, lon - d)))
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

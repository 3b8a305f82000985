use super::*;
use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};

/// A point of the frame stands for the ellipsoid's point it came from, and back.
#[test]
fn local_points_round_trip() {
    let f = Frame::about(45.0, 7.0);
    for (lat, lon) in [(45.0, 7.0), (47.3, 3.1), (41.0, 12.5), (52.0, -1.0)] {
        let g = GeoPoint::new(lat, lon);
        let p = f.to_local(&g);
        assert!(
            (f.ecef_of(&p) - ecef(lat, lon)).norm() < 1e-9,
            "{lat} {lon}"
        );
        let (la, lo) = f.to_geodetic(&p);
        assert!(
            (la - lat).abs() < 1e-11 && (lo - lon).abs() < 1e-11,
            "{la} {lo}"
        );
    }
    assert_eq!(f.to_local(&GeoPoint::new(45.0, 7.0)), Local::zeros());
}

/// `u` and its derivatives, the ENU components' Jacobian and the azimuth's `H` match
/// central differences.
#[test]
fn heights_components_and_jacobian_match_differences() {
    let f = Frame::about(62.0, 25.0);
    let row = f.enu_row(&GeoPoint::new(61.2, 27.5));
    let d = 1e-4;
    for (x, y) in [(150.0, -60.0), (-300.0, 420.0), (20.0, 5.0)] {
        let (_, ux, uy) = f.surface().height(x, y);
        let u = |x: f64, y: f64| f.surface().height(x, y).0;
        assert!((ux - (u(x + d, y) - u(x - d, y)) / (2.0 * d)).abs() < 1e-9);
        assert!((uy - (u(x, y + d) - u(x, y - d)) / (2.0 * d)).abs() < 1e-9);
        let (hx, hy) = row.jacobian(x, y);
        let h = |x: f64, y: f64| row.azimuth(x, y);
        let fx = (h(x + d, y) - h(x - d, y)) / (2.0 * d);
        let fy = (h(x, y + d) - h(x, y - d)) / (2.0 * d);
        assert!(
            (hx - fx).abs() < 1e-10 * (1.0 + hx.abs() * 1e3),
            "{hx} {fx}"
        );
        assert!(
            (hy - fy).abs() < 1e-10 * (1.0 + hy.abs() * 1e3),
            "{hy} {fy}"
        );
    }
}

/// The direction of an azimuth at the sensor points where the azimuth is measured.
#[test]
fn direction_follows_the_azimuth() {
    let f = Frame::about(45.0, 0.0);
    let row = f.enu_row(&GeoPoint::new(44.5, 2.0));
    for a in [0.3_f64, 1.9, -2.4] {
        let (s, c) = a.sin_cos();
        let p = row.local + 1e-3 * row.direction(s, c);
        let z = row.azimuth(p.x, p.y);
        assert!(crate::angle::wrap_pi(z - a).abs() < 1e-6, "{z} {a}");
    }
}

/// The largest difference (degrees) between the ENU azimuth (`series: false`) or the
/// series of the geodesic one ([`EnuRow::azimuth`]) and Karney's geodesic azimuth over
/// directions every 5°, at `lat_deg` and distance `km`.
fn largest_error_deg(lat_deg: f64, km: f64, series: bool) -> f64 {
    let g = Geodesic::wgs84();
    let f = Frame::about(lat_deg, 10.0);
    let row = f.enu_row(&GeoPoint::new(lat_deg, 10.0));
    (0..72)
        .map(|k| {
            let azi = 5.0 * k as f64;
            let (lat2, lon2): (f64, f64) = g.direct(lat_deg, 10.0, azi, km * 1e3);
            let p = f.to_local(&GeoPoint::new(lat2, lon2));
            let (azi1, _, _): (f64, f64, f64) = g.inverse(lat_deg, 10.0, lat2, lon2);
            let z = if series {
                row.azimuth(p.x, p.y)
            } else {
                row.enu_azimuth(p.x, p.y)
            };
            crate::angle::wrap_pi(z - azi1.to_radians())
                .to_degrees()
                .abs()
        })
        .fold(0.0, f64::max)
}

/// The largest error of the series of the geodesic azimuth ([`EnuRow::azimuth`]) against
/// Karney's within [`EnuRow::series_range_km`], radians.
const SERIES_MAX_ERROR_RAD: f64 = 1.1e-8;

/// The series of the geodesic azimuth against Karney's (math.md §13's second table; run
/// with `--nocapture` to print it): within each sensor's `series_range_km` (latitudes
/// every 5° from 85°S to 85°N and 62°, distances every 20 km up to the range) it is below
/// [`SERIES_MAX_ERROR_RAD`].
#[test]
fn geodesic_series_error_against_karney() {
    let mut worst = 0.0_f64;
    for lat in (-17..=17).map(|l| 5.0 * f64::from(l)).chain([62.0]) {
        let range = Frame::about(lat, 10.0)
            .enu_row(&GeoPoint::new(lat, 10.0))
            .series_range_km;
        let steps = (range / 20.0).ceil() as usize;
        let mut here = 0.0_f64;
        for k in 1..=steps {
            let km = (20.0 * k as f64).min(range);
            here = here.max(largest_error_deg(lat, km, true).to_radians());
        }
        if [0.0, 30.0, 45.0, 62.0, 80.0].contains(&lat) {
            let at = |km: f64| format!("{:.1e}°", largest_error_deg(lat, km, true));
            println!(
                "lat {lat:>4}: 100 km {} 300 km {} 500 km {} 1000 km {}; range {range:.0} km: \
                 {here:.2e} rad",
                at(100.0),
                at(300.0),
                at(500.0),
                at(1000.0)
            );
        }
        worst = worst.max(here);
    }
    println!("worst within range: {worst:.3e} rad");
    assert!(worst <= SERIES_MAX_ERROR_RAD, "{worst:e}");
}

/// The ENU model against Karney's geodesic (math.md §13's table; run with `--nocapture`
/// to print it): the difference grows as the distance squared and stays below the
/// bounds written there.
#[test]
fn enu_azimuth_error_against_karney() {
    let mut worst = [0.0_f64; 5];
    let kms = [10.0, 30.0, 100.0, 300.0, 1000.0];
    for lat in [0.0, 30.0, 45.0, 62.0, 80.0] {
        let row: Vec<f64> = kms
            .iter()
            .map(|&km| largest_error_deg(lat, km, false))
            .collect();
        println!(
            "lat {lat:>4}: {}",
            row.iter()
                .map(|e| format!("{e:.2e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        for (w, e) in worst.iter_mut().zip(&row) {
            *w = w.max(*e);
        }
    }
    println!("worst: {worst:?}");
    let bounds = [1e-7, 1e-6, 1e-5, 1e-4, 1e-3];
    for ((w, b), km) in worst.iter().zip(bounds).zip(kms) {
        assert!(*w < b, "{km} km: {w:e}° ≥ {b:e}°");
    }
    // Quadratic in the distance: ×10 in distance is about ×100 in error.
    let ratio = worst[4] / worst[2];
    assert!((50.0..200.0).contains(&ratio), "{ratio}");
}

/// The largest distance (km) between a geodesic of length `km` travelled at constant
/// speed, mapped into the frame of a centre at `lat_deg`, and its least-squares constant
/// velocity fit in the frame (math.md §13, "Motion on the Earth"): over courses every 15°
/// and geodesics through the centre and 200 km beside it.
fn cv_error_km(lat_deg: f64, km: f64) -> f64 {
    let g = Geodesic::wgs84();
    let f = Frame::about(lat_deg, 10.0);
    let mut worst = 0.0_f64;
    for course in (0..12).map(|k| k as f64 * 15.0) {
        for beside in [0.0, 200.0] {
            // The midpoint, `beside` km to the right of the centre, and the start.
            let (la, lo, _): (f64, f64, f64) = g.direct(lat_deg, 10.0, course + 90.0, beside * 1e3);
            let (_, _, azi): (f64, f64, f64) = g.direct(la, lo, course, 0.0);
            let (l0, o0, az0): (f64, f64, f64) = g.direct(la, lo, azi + 180.0, km * 5e2);
            let k = 101;
            let pts: Vec<(f64, Local)> = (0..k)
                .map(|j| {
                    let tau = j as f64 / (k - 1) as f64 - 0.5;
                    let (la, lo): (f64, f64) =
                        g.direct(l0, o0, az0 + 180.0, (tau + 0.5) * km * 1e3);
                    (tau, f.to_local(&GeoPoint::new(la, lo)))
                })
                .collect();
            let n = k as f64;
            let (st, stt) = pts
                .iter()
                .fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.0 * p.0));
            let fit = |c: &dyn Fn(&Local) -> f64| {
                let (s, sp) = pts
                    .iter()
                    .fold((0.0, 0.0), |a, p| (a.0 + c(&p.1), a.1 + c(&p.1) * p.0));
                let v = (n * sp - st * s) / (n * stt - st * st);
                ((s - v * st) / n, v)
            };
            let (x0, vx) = fit(&|p| p.x);
            let (y0, vy) = fit(&|p| p.y);
            for (tau, p) in &pts {
                worst = worst.max((p.x - x0 - vx * tau).hypot(p.y - y0 - vy * tau));
            }
        }
    }
    worst
}

/// The constant-velocity model of the frame against motion at constant speed along a
/// geodesic (math.md §13, "Motion on the Earth"): the table's figures, which grow as the
/// square of the length.
#[test]
fn cv_in_the_frame_against_constant_speed_on_a_geodesic() {
    let lengths = [100.0, 300.0, 1000.0];
    for lat in [0.0, 45.0, 62.0, 80.0] {
        let e: Vec<f64> = lengths.iter().map(|&l| cv_error_km(lat, l) * 1e3).collect();
        println!(
            "latitude {lat}°: {:.3} m, {:.2} m, {:.0} m",
            e[0], e[1], e[2]
        );
        // The square of the length, within 50 %.
        for w in e.windows(2).zip(lengths.windows(2)) {
            let ratio = w.0[1] / w.0[0] / (w.1[1] / w.1[0]).powi(2);
            assert!((0.5..1.5).contains(&ratio), "{lat}: {e:?}");
        }
    }
}

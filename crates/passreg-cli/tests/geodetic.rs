//! Issue 18, "seen" 1 and 2 through the binary: the paper's scenario placed on the WGS-84
//! ellipsoid, read flat (every lat/lon on the centre's tangent plane, km) and geodetic
//! (`lat`, `lon` columns).

mod util;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};
use passreg::geodesy::{Frame, GeoPoint};
use util::{
    PAPER_SENSORS, azimuth_deg, biases, estimate, json_of, paper_point, passreg, stderr_of, write,
};

/// The paper's km point `p` placed about the centre (`centre_km` of the paper's frame at
/// `centre`) by the azimuthal equidistant map: the geodesic from the centre with the
/// point's azimuth and distance.
fn place(g: &Geodesic, centre: (f64, f64), centre_km: (f64, f64), p: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (p.0 - centre_km.0, p.1 - centre_km.1);
    g.direct(
        centre.0,
        centre.1,
        dx.atan2(dy).to_degrees(),
        dx.hypot(dy) * 1e3,
    )
}

/// Writes the seed-`seed` paper data placed about `centre`: geodetic files (true azimuths
/// the geodesic ones, the same errors as the planar simulation) and their flat reading
/// (sensors on the centre's tangent plane, km). Returns (geodetic sensors, flat sensors,
/// measurements).
fn placed_paper(dir: &Path, centre: (f64, f64), seed: u64) -> [PathBuf; 3] {
    // (also trajectory.csv: the true positions, lat/lon)
    let g = Geodesic::wgs84();
    let centre_km = (150.0, -60.0);
    let scenario = passreg::scenario::load_scenario("paper").unwrap();
    let m = passreg::simulation::simulate_measurements(
        &scenario,
        &mut passreg::simulation::run_rng(seed, 0),
    );
    let ll: Vec<(f64, f64)> = PAPER_SENSORS
        .iter()
        .map(|s| place(&g, centre, centre_km, (s.1, s.2)))
        .collect();
    let frame = Frame::about(centre.0, centre.1);
    let (mut geo, mut flat) = (
        String::from("id,lat,lon,sigma_deg,bias_deg\n"),
        String::from("id,x,y,sigma_deg,bias_deg\n"),
    );
    for ((id, _, _, sig, b), &(lat, lon)) in PAPER_SENSORS.iter().zip(&ll) {
        let _ = writeln!(geo, "{id},{lat},{lon},{sig},{b}");
        let p = frame.to_local(&GeoPoint::new(lat, lon));
        let _ = writeln!(flat, "{id},{},{},{sig},{b}", p.x, p.y);
    }
    let mut traj = String::from("scan,lat,lon\n");
    let mut meas = String::from("scan,sensor,azimuth_deg\n");
    for u in m.units() {
        let k = u.key.scan;
        let truth = paper_point(k);
        let t = place(&g, centre, centre_km, truth);
        let _ = writeln!(traj, "{k},{},{}", t.0, t.1);
        for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
            let (id, x, y, _, _) = PAPER_SENSORS[i as usize];
            // bias + noise of the planar simulation, on the geodesic azimuth
            let e = z.to_degrees() - azimuth_deg((x, y), truth);
            let (azi1, _, _): (f64, f64, f64) =
                g.inverse(ll[i as usize].0, ll[i as usize].1, t.0, t.1);
            let _ = writeln!(meas, "{k},{id},{}", azi1 + e);
        }
    }
    write(dir, "trajectory.csv", traj);
    [
        write(dir, "geo_sensors.csv", geo),
        write(dir, "flat_sensors.csv", flat),
        write(dir, "measurements.csv", meas),
    ]
}

/// Largest |error| (°) and largest |error|/std of an estimate report's biases.
fn errors(v: &serde_json::Value) -> (f64, f64) {
    let truth = PAPER_SENSORS.map(|s| s.4);
    let b = biases(v);
    let mut worst = (0.0_f64, 0.0_f64);
    for (k, s) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let e = (b[k] - truth[k]).abs();
        worst.0 = worst.0.max(e);
        worst.1 = worst.1.max(e / s["std_deg"].as_f64().unwrap());
    }
    worst
}

/// Seen 1: the flat reading is confidently wrong (converged, biases many σ off), the
/// geodetic reading of the same data is right.
#[test]
fn flat_reading_is_confidently_wrong_geodetic_reading_is_right() {
    let dir = tempfile::tempdir().unwrap();
    for lat in [45.0, 62.0] {
        let [geo, flat, m] = placed_paper(dir.path(), (lat, 10.0), 1);
        let vf = json_of(&estimate(&flat, &m, &["--format", "json"]).success());
        let vg = json_of(&estimate(&geo, &m, &["--format", "json"]).success());
        let (ef, zf) = errors(&vf);
        let (eg, zg) = errors(&vg);
        println!(
            "{lat}°N: flat biases {:?} worst error {ef:.3}° ({zf:.1} σ), p = {}; geodetic {:?} worst error {eg:.3}° ({zg:.1} σ), p = {}",
            biases(&vf),
            vf["diagnostics"]["chi2_p_value"],
            biases(&vg),
            vg["diagnostics"]["chi2_p_value"],
        );
        assert_eq!(vf["converged"], true);
        assert!(ef > 0.5 && zf > 3.0, "flat at {lat}: {ef} {zf}");
        assert_eq!(vg["converged"], true);
        assert!(zg < 3.0, "geodetic at {lat}: {eg} {zg}");
        // The MLRs triangulate in the local frame; robust ML keeps every unit here.
        for extra in [
            &["--method", "mlr"][..],
            &["--method", "mmlr"],
            &["--robust"],
        ] {
            let mut args = vec!["--format", "json"];
            args.extend_from_slice(extra);
            let v = json_of(&estimate(&geo, &m, &args).success());
            let (e, z) = errors(&v);
            println!(
                "{lat}°N {extra:?}: biases {:?} worst error {e:.3}° ({z:.1} σ)",
                biases(&v)
            );
            assert!(z < 3.5, "{extra:?} at {lat}: {e} {z}");
        }
    }
}

/// Seen 2: a sensor file of `lat`, `lon` (and `alt_m`) is read; one that mixes the kinds
/// or gives neither is refused with the file, line and field named.
#[test]
fn lat_lon_columns_are_read_and_mixed_kinds_refused() {
    let dir = tempfile::tempdir().unwrap();
    let [geo, _, m] = placed_paper(dir.path(), (45.0, 10.0), 2007);
    // With heights, the same answer: a sensor's height does not enter its azimuth.
    let text = std::fs::read_to_string(&geo).unwrap();
    let mut with_alt = String::new();
    for (k, line) in text.lines().enumerate() {
        let _ = writeln!(with_alt, "{line},{}", if k == 0 { "alt_m" } else { "1500" });
    }
    let alt = write(dir.path(), "alt.csv", with_alt);
    let a = json_of(&estimate(&geo, &m, &["--format", "json"]).success());
    let b = json_of(&estimate(&alt, &m, &["--format", "json"]).success());
    assert_eq!(biases(&a), biases(&b));

    let mixed = write(
        dir.path(),
        "mixed.csv",
        "id,x,y,lat,lon,sigma_deg\nA,1,2,45,10,1\n",
    );
    let e = stderr_of(&estimate(&mixed, &m, &[]).code(2));
    assert!(
        e.contains("mixed.csv:1") && e.contains("x") && e.contains("lat"),
        "{e}"
    );
    let half = write(dir.path(), "half.csv", "id,lat,sigma_deg\nA,45,1\n");
    let e = stderr_of(&estimate(&half, &m, &[]).code(2));
    assert!(e.contains("half.csv:1") && e.contains("lon"), "{e}");
    let far = write(dir.path(), "far.csv", "id,lat,lon,sigma_deg\nA,95,10,1\n");
    let e = stderr_of(&estimate(&far, &m, &[]).code(2));
    assert!(e.contains("far.csv:2") && e.contains("lat"), "{e}");
}

/// A motion model on a geodetic field (math.md §13, "Motion on the Earth"): `--motion ncv`
/// on the paper's (manoeuvring) track about 62°N converges within its noise of the truth
/// and of the estimate without a motion model, and `crlb --motion ncv` of the lat/lon
/// trajectory is its standard deviations to 5 %.
#[test]
fn motion_models_on_a_geodetic_field() {
    let dir = tempfile::tempdir().unwrap();
    let [geo, _, m] = placed_paper(dir.path(), (62.0, 10.0), 3);
    let traj = dir.path().join("trajectory.csv");
    let tracks = dir.path().join("tracks.csv");
    let cv = json_of(
        &estimate(
            &geo,
            &m,
            &[
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
                "--scan-period",
                "1",
                "--tracks",
                tracks.to_str().unwrap(),
            ],
        )
        .success(),
    );
    assert_eq!(cv["converged"], true, "{cv}");
    assert_eq!(cv["diagnostics"]["warnings"], serde_json::json!([]), "{cv}");
    let free = json_of(&estimate(&geo, &m, &["--format", "json"]).success());
    let bound = json_of(
        &util::passreg()
            .args([
                "crlb",
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
            ])
            .arg("--sensors")
            .arg(&geo)
            .arg("--trajectory")
            .arg(&traj)
            .assert()
            .success(),
    );
    let truth = [-4.0, 7.0, -7.0];
    for i in 0..3 {
        let (b, s) = (
            cv["sensors"][i]["bias_deg"].as_f64().unwrap(),
            cv["sensors"][i]["std_deg"].as_f64().unwrap(),
        );
        let f = free["sensors"][i]["bias_deg"].as_f64().unwrap();
        let c = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        println!("sensor {i}: ncv {b:.4} ± {s:.4}°, no motion model {f:.4}°, crlb {c:.4}°");
        assert!((b - truth[i]).abs() < 3.5 * s, "{i}: {b} ± {s}");
        assert!((b - f).abs() < 3.0 * s, "{i}: {b} against {f}");
        assert!((s / c - 1.0).abs() < 0.05, "{i}: {s} against {c}");
    }
    // The smoothed track in lat/lon too: within 4 of its standard deviations of the truth.
    let truth: Vec<(f64, f64)> = std::fs::read_to_string(&traj)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            (v[1], v[2])
        })
        .collect();
    let text = std::fs::read_to_string(&tracks).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "target,time,x,y,vx,vy,std_x,std_y,std_vx,std_vy,lat,lon"
    );
    let g = Geodesic::wgs84();
    let mut rows = 0;
    for (k, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .skip(1)
            .map(|c| c.parse().unwrap())
            .collect();
        let (lat, lon, std) = (v[9], v[10], v[5].hypot(v[6]));
        let (d, _, _, _): (f64, f64, f64, f64) = g.inverse(lat, lon, truth[k].0, truth[k].1);
        assert!(
            d < 4e3 * std,
            "scan {}: {d} m from the truth, std {std} km",
            k + 1
        );
        rows += 1;
    }
    assert_eq!(rows, 100);
}

/// Known tracks are read in the sensors' kind (issue 18): a planar known-track file with
/// lat/lon sensors, a lat/lon one with planar sensors, the other kind's standard deviation
/// and a `std_m` that is not > 0 are errors naming the file, the line and the column, in
/// `estimate` and `plot` alike (read before the motion kernels are reached).
#[test]
fn known_tracks_are_read_in_the_sensors_kind() {
    let dir = tempfile::tempdir().unwrap();
    let [geo, flat, m] = placed_paper(dir.path(), (45.0, 10.0), 2007);
    let known = |name: &str, text: &str| write(dir.path(), name, text);
    let cases = [
        (
            &geo,
            known("planar.csv", "scan,x,y\n1,0,0\n"),
            "planar.csv:1: x is a planar position but the sensors are given by lat, lon: give \
             the known tracks as lat, lon too",
        ),
        (
            &flat,
            known("geodetic.csv", "scan,lat,lon\n1,45,10\n"),
            "geodetic.csv:1: lat is a geodetic position but the sensors are given by x, y",
        ),
        (
            &geo,
            known("std_x.csv", "scan,lat,lon,std_x,std_y\n1,45,10,1,1\n"),
            "std_x.csv:1: std_x is not the standard deviation of lat, lon positions: give std_m",
        ),
        (
            &geo,
            known("std_m.csv", "scan,lat,lon,std_m\n1,45,10,5\n2,45.1,10,0\n"),
            "std_m.csv:3: std_m 0 must be > 0",
        ),
    ];
    for (sensors, file, want) in &cases {
        let f = file.to_str().unwrap();
        let e = stderr_of(&estimate(sensors, &m, &["--known-tracks", f]).code(2));
        assert!(e.contains(want), "{e}");
    }
    let (sensors, file, want) = &cases[0];
    let a = passreg()
        .arg("plot")
        .arg("--sensors")
        .arg(sensors)
        .arg("--measurements")
        .arg(&m)
        .arg("--known-tracks")
        .arg(file)
        .arg("--output-dir")
        .arg(dir.path().join("figures"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains(want), "{}", stderr_of(&a));
}

/// The bound of a geodetic field (`crlb` on a lat/lon trajectory) is the information of
/// the estimate at the truth: the ML's reported standard deviations are within 5 % of it.
/// A planar trajectory with geodetic sensors is refused.
#[test]
fn crlb_and_positions_of_a_geodetic_field() {
    let dir = tempfile::tempdir().unwrap();
    let [geo, flat, m] = placed_paper(dir.path(), (62.0, 10.0), 1);
    let traj = dir.path().join("trajectory.csv");
    let o = util::passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&geo)
        .arg("--trajectory")
        .arg(&traj)
        .assert()
        .success();
    let bound = json_of(&o);
    let pos = dir.path().join("positions.csv");
    let v = json_of(
        &estimate(
            &geo,
            &m,
            &["--format", "json", "--positions", pos.to_str().unwrap()],
        )
        .success(),
    );
    for i in 0..3 {
        let b = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        let s = v["sensors"][i]["std_deg"].as_f64().unwrap();
        println!("sensor {i}: crlb {b:.4}°, ML std {s:.4}°");
        assert!((s / b - 1.0).abs() < 0.05, "{s} {b}");
    }
    // The positions: lat/lon within a few km of the truth, with an east/north covariance.
    let text = std::fs::read_to_string(&pos).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let truth = std::fs::read_to_string(&traj).unwrap();
    let g = Geodesic::wgs84();
    for (row, t) in lines.zip(truth.lines().skip(1)) {
        let f: Vec<&str> = row.split(',').collect();
        let t: Vec<f64> = t.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        let (lat, lon): (f64, f64) = (
            f[col("lat")].parse().unwrap(),
            f[col("lon")].parse().unwrap(),
        );
        let d: f64 = g.inverse(lat, lon, t[0], t[1]);
        let var: f64 = f[col("var_east_m2")].parse::<f64>().unwrap()
            + f[col("var_north_m2")].parse::<f64>().unwrap();
        assert!(
            d < 6.0 * var.sqrt() + 1.0,
            "{row}: {d} m from the truth, σ {}",
            var.sqrt()
        );
    }
    let planar = write(dir.path(), "planar_traj.csv", "scan,x,y\n1,0,0\n");
    let o = util::passreg()
        .args(["crlb", "--sensors"])
        .arg(&geo)
        .arg("--trajectory")
        .arg(&planar)
        .assert()
        .code(2);
    let e = stderr_of(&o);
    assert!(
        e.contains("planar_traj.csv:1") && e.contains("lat, lon"),
        "{e}"
    );
    let _ = flat;
}

/// A scenario on the Earth (the built-in `paper_62n`): `simulate` writes lat/lon files of
/// geodesic azimuths, `estimate` reads them back near the truth with the bound's standard
/// deviations, and Monte Carlo's exact ML meets the geodetic bound (200 runs: the sampling
/// error of a std ratio is about 5 %, the tolerance 15 %).
#[test]
fn a_scenario_on_the_earth_simulates_lat_lon_files_that_register() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    util::passreg()
        .args([
            "simulate",
            "--scenario",
            "paper_62n",
            "--seed",
            "1",
            "--output-dir",
        ])
        .arg(&out)
        .assert()
        .success();
    let sensors = std::fs::read_to_string(out.join("sensors.csv")).unwrap();
    assert!(
        sensors.starts_with("id,lat,lon,sigma_deg,bias_deg\n"),
        "{sensors}"
    );
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("scan,lat,lon\n"), "{traj}");
    let e = json_of(
        &estimate(
            &out.join("sensors.csv"),
            &out.join("measurements.csv"),
            &["--format", "json"],
        )
        .success(),
    );
    assert_eq!(e["converged"], true);
    let bound = json_of(
        &util::passreg()
            .args(["crlb", "--format", "json", "--sensors"])
            .arg(out.join("sensors.csv"))
            .arg("--trajectory")
            .arg(out.join("trajectory.csv"))
            .assert()
            .success(),
    );
    for (i, truth) in [-4.0, 7.0, -7.0].iter().enumerate() {
        let b = e["sensors"][i]["bias_deg"].as_f64().unwrap();
        let sd = e["sensors"][i]["std_deg"].as_f64().unwrap();
        let c = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!(
            (b - truth).abs() < 4.0 * sd,
            "sensor {i}: {b} vs {truth} ± {sd}"
        );
        assert!(
            (sd / c - 1.0).abs() < 0.05,
            "sensor {i}: std {sd} vs bound {c}"
        );
    }
    let mc = json_of(
        &util::passreg()
            .args([
                "montecarlo",
                "--scenario",
                "paper_62n",
                "--runs",
                "200",
                "--seed",
                "3",
                "--methods",
                "ml",
                "--format",
                "json",
            ])
            .assert()
            .success(),
    );
    let ml = &mc["methods"]["ml"];
    for (i, s) in ml["sensors"].as_array().unwrap().iter().enumerate() {
        let eff = s["efficiency"].as_f64().unwrap();
        assert!((eff - 1.0).abs() < 0.15, "sensor {i}: std/√CRLB {eff}");
        // The Monte Carlo bound is the bound of the files crlb reads (their own frame).
        let c = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!((s["crlb_std_deg"].as_f64().unwrap() / c - 1.0).abs() < 0.01);
    }
}

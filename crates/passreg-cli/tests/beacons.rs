//! Issue 18, deliver 4 through the binary: `--beacons` (math.md §18). Fixed transmitters
//! at known places register the sensors that took their bearings: against an independent
//! solver (the same bearings as exact known tracks, the joint Levenberg–Marquardt of
//! math.md §11), a single sensor, a geodetic field with Karney's azimuths, the report's
//! fit, the registered rows, and the errors.

mod util;

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;
use util::{Rng, azimuth_deg, biases, estimate, json_of, report, stderr_of, warning_codes, write};

/// A planar field: `k` sensors (σ 0.3–1°, bias ±10°) in a 100 km square, 30 scans of a
/// target "x" seen by all, and two beacons "B1", "B2" seen by the sensors `sees(i, b)` at
/// every other scan. Returns the sensor file, the measurements, the beacon file and the
/// same beacons as exact known tracks at each scan of their bearings.
fn planar_field(
    dir: &Path,
    seed: u64,
    k: usize,
    sees: impl Fn(usize, usize) -> bool,
) -> [std::path::PathBuf; 4] {
    let mut r = Rng(seed);
    let sensors: Vec<(f64, f64, f64, f64)> = (0..k)
        .map(|_| {
            (
                r.uniform(0.0, 100.0),
                r.uniform(0.0, 100.0),
                r.uniform(0.3, 1.0),
                r.uniform(-10.0, 10.0),
            )
        })
        .collect();
    let beacons = [(30.0, 140.0), (130.0, -20.0)];
    let mut s = String::from("id,x,y,sigma_deg\n");
    for (i, t) in sensors.iter().enumerate() {
        let _ = writeln!(s, "S{i},{},{},{}", t.0, t.1, t.2);
    }
    let mut m = String::from("target,scan,sensor,azimuth_deg\n");
    let mut known = String::from("target,scan,x,y\n");
    for scan in 0..30 {
        let p = (10.0 + 3.0 * scan as f64, 80.0 - 2.0 * scan as f64);
        for (i, t) in sensors.iter().enumerate() {
            let z = azimuth_deg((t.0, t.1), p) + t.3 + t.2 * r.normal();
            let _ = writeln!(m, "x,{scan},S{i},{z}");
        }
        if scan % 2 == 0 {
            for (b, q) in beacons.iter().enumerate() {
                let _ = writeln!(known, "B{},{scan},{},{}", b + 1, q.0, q.1);
                for (i, t) in sensors.iter().enumerate() {
                    if sees(i, b) {
                        let z = azimuth_deg((t.0, t.1), *q) + t.3 + t.2 * r.normal();
                        let _ = writeln!(m, "B{},{scan},S{i},{z}", b + 1);
                    }
                }
            }
        }
    }
    [
        write(dir, "s.csv", s),
        write(dir, "m.csv", m),
        write(dir, "b.csv", "id,x,y\nB1,30,140\nB2,130,-20\n"),
        write(dir, "k.csv", known),
    ]
}

fn std_devs(v: &Value) -> Vec<f64> {
    v["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["std_deg"].as_f64().unwrap())
        .collect()
}

/// Randomized (4 fields; `PASSREG_BEACON_CASES` more): `--beacons` gives the biases and standard deviations of the independent
/// solver (the beacons' bearings as exact known tracks, with a CV target) to 1e-7°,
/// whichever sensors see which beacon; the report's beacon block counts their bearings.
#[test]
fn beacons_agree_with_exact_known_tracks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut worst = (0.0_f64, 0.0_f64);
    // PASSREG_BEACON_CASES=N runs N fields (CI: 4).
    let cases: u64 = std::env::var("PASSREG_BEACON_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4);
    for trial in 0..cases {
        let k = 3 + (trial % 2) as usize;
        let [s, m, b, kt] = planar_field(d, 0xBEAC + trial, k, |i, b| {
            !(i + b + trial as usize).is_multiple_of(3)
        });
        // The target moves on a line: CV for it in both (known tracks need a model for
        // the targets that are not known).
        let with = report(
            &s,
            &m,
            &["--motion", "cv", "--beacons", b.to_str().unwrap()],
        );
        let known = report(
            &s,
            &m,
            &["--motion", "cv", "--known-tracks", kt.to_str().unwrap()],
        );
        assert_eq!(with["converged"], true, "{with}");
        for (a, c) in biases(&with).iter().zip(biases(&known)) {
            worst.0 = worst.0.max((a - c).abs());
        }
        for (a, c) in std_devs(&with).iter().zip(std_devs(&known)) {
            worst.1 = worst.1.max((a - c).abs() / c);
        }
        assert!(
            worst.0 < 1e-7 && worst.1 < 1e-6,
            "trial {trial}: {worst:?}\n{with}\n{known}"
        );
        let rows: u64 = with["beacons"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["rows"].as_u64().unwrap())
            .sum();
        let want = (0..k)
            .flat_map(|i| (0..2).map(move |b| (i, b)))
            .filter(|&(i, b)| !(i + b + trial as usize).is_multiple_of(3))
            .count() as u64
            * 15;
        assert_eq!(rows, want);
        assert_eq!(
            warning_codes(&with["diagnostics"]),
            warning_codes(&known["diagnostics"]),
            "{with}"
        );
    }
    println!(
        "largest gap to the known-track solver: bias {:e}°, std {:e} (relative)",
        worst.0, worst.1
    );
}

/// A single sensor is registered by a beacon alone: the mean residual, with std σ/√n; the
/// registered rows carry the note `beacon`. A beacon put 3 km off its place is a misfit.
#[test]
fn a_beacon_registers_a_single_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = write(d, "s.csv", "id,x,y,sigma_deg\nA,0,0,0.5\n");
    let mut r = Rng(7);
    let mut m = String::from("target,scan,sensor,azimuth_deg\n");
    let mut sum = 0.0;
    for scan in 0..50 {
        let e = 0.5 * r.normal();
        sum += e;
        let _ = writeln!(
            m,
            "T,{scan},A,{}",
            azimuth_deg((0.0, 0.0), (20.0, 35.0)) + 6.0 + e
        );
    }
    let m = write(d, "m.csv", m);
    let b = write(d, "b.csv", "id,x,y\nT,20,35\n");
    let v = report(&s, &m, &["--beacons", b.to_str().unwrap()]);
    let bias = v["sensors"][0]["bias_deg"].as_f64().unwrap();
    assert!((bias - (6.0 + sum / 50.0)).abs() < 1e-9, "{v}");
    let sd = v["sensors"][0]["std_deg"].as_f64().unwrap();
    assert!((sd - 0.5 / 50f64.sqrt()).abs() < 1e-12, "{v}");
    assert_eq!(v["converged"], true);
    assert!(warning_codes(&v["diagnostics"]).is_empty(), "{v}");
    assert_eq!(v["beacons"][0]["rows"], 50);
    // With a motion model the same (no other target to model).
    let cv = report(
        &s,
        &m,
        &["--motion", "cv", "--beacons", b.to_str().unwrap()],
    );
    assert_eq!(biases(&cv), biases(&v), "{cv}");
    assert!((v["beacons"][0]["dof"].as_f64().unwrap() - 49.0).abs() < 1e-9);
    let reg = d.join("reg.csv");
    estimate(
        &s,
        &m,
        &[
            "--beacons",
            b.to_str().unwrap(),
            "--registered",
            reg.to_str().unwrap(),
        ],
    )
    .success();
    let text = std::fs::read_to_string(&reg).unwrap();
    assert_eq!(text.lines().count(), 51, "{text}");
    assert!(
        text.lines().skip(1).all(|l| l.ends_with(",true,beacon")),
        "{text}"
    );
    // The bound with the beacon: the same σ/√n (a trajectory is given, its one target
    // unseen); without --measurements the beacons are refused.
    let t = write(d, "t.csv", "scan,x,y\n0,50,50\n");
    let c = json_of(
        &util::passreg()
            .args(["crlb", "--format", "json", "--sensors"])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t)
            .arg("--measurements")
            .arg(&m)
            .arg("--beacons")
            .arg(&b)
            .assert()
            .success(),
    );
    let bound = c["sensors"][0]["crlb_std_deg"].as_f64().unwrap();
    assert!((bound - sd).abs() < 1e-12, "{c}");
    let e = stderr_of(
        &util::passreg()
            .args(["crlb", "--sensors"])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t)
            .arg("--beacons")
            .arg(&b)
            .assert()
            .code(2),
    );
    assert!(
        e.contains("--beacons") && e.contains("--measurements"),
        "{e}"
    );
    // A second beacon, given 3 km off its place: the two no longer agree on the bias (a
    // single beacon's misplacement would only move the bias: it cannot be seen).
    let off = write(d, "off.csv", "id,x,y\nT,20,35\nW,-27,10\n");
    let mut more = std::fs::read_to_string(&m).unwrap();
    for scan in 0..50 {
        let z = azimuth_deg((0.0, 0.0), (-30.0, 10.0)) + 6.0 + 0.5 * r.normal();
        let _ = writeln!(more, "W,{scan},A,{z}");
    }
    let m2 = write(d, "m2.csv", more);
    let w = report(&s, &m2, &["--beacons", off.to_str().unwrap()]);
    let codes = warning_codes(&w["diagnostics"]);
    assert!(codes.contains(&"beacon_misfit".to_string()), "{w}");
    // Given at its place, no warning.
    let right = write(d, "right.csv", "id,x,y\nT,20,35\nW,-30,10\n");
    let w = report(&s, &m2, &["--beacons", right.to_str().unwrap()]);
    assert!(
        warning_codes(&w["diagnostics"])
            .iter()
            .all(|c| !c.starts_with("beacon")),
        "{w}"
    );
    // A beacon without bearings is named.
    let two = write(d, "two.csv", "id,x,y\nT,20,35\nV,1,1\n");
    let w = report(&s, &m, &["--beacons", two.to_str().unwrap()]);
    assert!(
        warning_codes(&w["diagnostics"]).contains(&"beacon_unseen".to_string()),
        "{w}"
    );
}

/// On a geodetic field (lat/lon sensors and beacons, Karney's azimuths) noise-free
/// bearings of targets and beacons give the true biases to 1e-7°; without the beacons the
/// sensor that sees only a beacon has no estimate.
#[test]
fn geodetic_beacons_give_the_true_biases() {
    use passreg::geodesy::{Frame, GeoPoint, Local};
    use passreg::sensor::Sensor;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let frame = Frame::about(61.0, 24.0);
    let places = [
        (-100.0, -40.0),
        (90.0, -70.0),
        (10.0, 120.0),
        (150.0, 150.0),
    ];
    let bias = [-4.0, 7.0, -7.0, 3.0];
    let mut sf = String::from("id,lat,lon,sigma_deg\n");
    let mut sensors = Vec::new();
    for (i, p) in places.iter().enumerate() {
        let (lat, lon) = frame.to_geodetic(&Local::new(p.0, p.1));
        let _ = writeln!(sf, "S{i},{lat},{lon},0.5");
        sensors.push(
            Sensor::from_degrees(format!("S{i}"), 0.0, 0.0, 0.5, None)
                .placed(GeoPoint::new(lat, lon), &frame),
        );
    }
    let s = write(d, "s.csv", sf);
    let beacon = Local::new(40.0, 200.0);
    let (blat, blon) = frame.to_geodetic(&beacon);
    let b = write(d, "b.csv", format!("id,lat,lon,std_m\nTX,{blat},{blon},\n"));
    let mut m = String::from("target,scan,sensor,azimuth_deg\n");
    for scan in 0..20 {
        let p = Local::new(-50.0 + 6.0 * scan as f64, 40.0 + 3.0 * scan as f64);
        // S3 sees only the beacon.
        for i in 0..3 {
            let z = sensors[i]
                .geodetic
                .unwrap()
                .geodesic_azimuth(&p)
                .to_degrees()
                + bias[i];
            let _ = writeln!(m, "x,{scan},S{i},{z}");
        }
        for i in 0..4 {
            let z = sensors[i]
                .geodetic
                .unwrap()
                .geodesic_azimuth(&beacon)
                .to_degrees()
                + bias[i];
            let _ = writeln!(m, "TX,{scan},S{i},{z}");
        }
    }
    let m = write(d, "m.csv", m);
    let v = report(&s, &m, &["--beacons", b.to_str().unwrap()]);
    for (got, want) in biases(&v).iter().zip(bias) {
        assert!((got - want).abs() < 1e-7, "{got} {want}: {v}");
    }
    assert!(v.get("sensors_without_data").is_none(), "{v}");
    assert!(warning_codes(&v["diagnostics"]).is_empty(), "{v}");
    let plain = report(&s, &m, &[]);
    assert_eq!(
        plain["sensors_without_data"].as_array().map(Vec::len),
        None,
        "{plain}"
    );
}

/// Bad beacons: a line of the file named, a beacon that is also a known track's target,
/// the MLR's notice.
#[test]
fn beacon_errors_name_the_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let [s, m, _, kt] = planar_field(d, 3, 3, |_, _| true);
    let bad = write(d, "bad.csv", "id,x,y,std\nB1,30,140,\nB2,130,abc,\n");
    let e = stderr_of(&estimate(&s, &m, &["--beacons", bad.to_str().unwrap()]).code(2));
    assert!(e.contains("bad.csv:3: y"), "{e}");
    let b = write(d, "b.csv", "id,x,y\nB1,30,140\nB2,130,-20\n");
    let e = stderr_of(
        &estimate(
            &s,
            &m,
            &[
                "--beacons",
                b.to_str().unwrap(),
                "--known-tracks",
                kt.to_str().unwrap(),
            ],
        )
        .code(2),
    );
    assert!(e.contains("beacon") && e.contains("known track"), "{e}");
    let (ps, pm) = util::simulated_files(d, "paper", 1);
    let v = report(
        &ps,
        &pm,
        &["--method", "mmlr", "--beacons", b.to_str().unwrap()],
    );
    assert!(
        warning_codes(&v["diagnostics"]).contains(&"option_not_applicable".to_string()),
        "{v}"
    );
}

/// `plot --beacons`: the estimate uses them, the scene marks them (its legend names them),
/// and the figures draw the other targets; a file of beacon bearings alone has nothing to
/// draw (exit 2, saying so).
#[test]
fn plot_marks_the_beacons() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let [s, m, b, _] = planar_field(d, 11, 3, |_, _| true);
    let out = d.join("figs");
    util::passreg()
        .args(["plot", "--motion", "cv", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--beacons")
        .arg(&b)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let svg = std::fs::read_to_string(out.join("scene.svg")).unwrap();
    assert!(svg.contains("beacon (--beacons)"), "no beacon legend");
    let only = write(
        d,
        "only.csv",
        "target,scan,sensor,azimuth_deg\nB1,0,S0,10\n",
    );
    let e = stderr_of(
        &util::passreg()
            .args(["plot", "--sensors"])
            .arg(&s)
            .arg("--measurements")
            .arg(&only)
            .arg("--beacons")
            .arg(&b)
            .arg("--output-dir")
            .arg(&out)
            .assert()
            .code(2),
    );
    assert!(e.contains("every bearing is of a beacon"), "{e}");
}

/// Issue 20, deliver 7: with a motion model and beacons a listed sensor with neither rows
/// nor beacon bearings is left out (`null`), and `--strict` says what it lacks as without
/// beacons; a sensor with beacon bearings alone takes part (its prior).
#[test]
fn a_sensor_without_data_or_beacons_is_left_out_with_a_motion_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let [s, m, b, _] = planar_field(d, 0xBEAC, 3, |_, _| true);
    let listed = std::fs::read_to_string(&s).unwrap() + "Z,50,-40,1\n";
    let s2 = write(d, "s2.csv", listed);
    let args = ["--motion", "cv", "--beacons", b.to_str().unwrap()];
    let v = report(&s2, &m, &args);
    assert_eq!(v["sensors_without_data"], serde_json::json!(["Z"]), "{v}");
    assert!(v["sensors"][3]["bias_deg"].is_null());
    let want = report(&s, &m, &args);
    for (x, y) in biases(&want).iter().zip(v["sensors"].as_array().unwrap()) {
        assert!(
            (x - y["bias_deg"].as_f64().unwrap()).abs() < 1e-9,
            "{x} {y}"
        );
    }
    let a = estimate(&s2, &m, &[&args[..], &["--strict"]].concat()).code(2);
    let e = stderr_of(&a);
    assert!(e.contains("Z: no rows") && e.contains("strict"), "{e}");
}

//! `passreg map` through the binary: its files, its layers against direct `crlb` and
//! `estimate` calls, geodetic sensors, and its refusals.

mod util;

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;
use util::{PAPER_SENSORS, assert_figure, json_of, passreg, stderr_of, write, write_paper};

/// The rows of a map CSV as (header, rows of optional numbers).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<Option<f64>>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|f| f.parse::<f64>().ok()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{name} in {header:?}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The worst √CRLB (degrees) of sensors A, B, C with one more sensor at `(x, y)`, from
/// `passreg crlb`.
fn crlb_with_sensor(dir: &Path, trajectory: &Path, x: f64, y: f64, sigma: f64) -> f64 {
    let mut s = String::from("id,x,y,sigma_deg\n");
    for (id, sx, sy, sig, _) in PAPER_SENSORS {
        let _ = writeln!(s, "{id},{sx},{sy},{sig}");
    }
    let _ = writeln!(s, "D,{x},{y},{sigma}");
    let sensors = write(dir, "with_d.csv", s);
    let a = passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&sensors)
        .arg("--trajectory")
        .arg(trajectory)
        .assert()
        .success();
    let v = json_of(&a);
    v["sensors"].as_array().unwrap()[..3]
        .iter()
        .map(|s| s["crlb_std_deg"].as_f64().unwrap())
        .fold(0.0, f64::max)
}

#[test]
fn paper_map_writes_every_layer_and_its_best_placement_is_the_brute_force_crlb() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let out = dir.path().join("map");
    let a = passreg()
        .args([
            "map",
            "--grid",
            "7",
            "--sigma-deg",
            "0.8",
            "--format",
            "json",
            "--sensors",
        ])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let v = json_of(&a);
    // map.json is what the command printed.
    let file: Value =
        serde_json::from_slice(&std::fs::read(out.join("map.json")).unwrap()).unwrap();
    assert_eq!(file, v);
    for layer in ["crossing", "position", "calibration", "placement"] {
        for ext in ["png", "svg", "csv"] {
            let p = out.join(format!("{layer}.{ext}"));
            assert!(
                v["files"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|f| f.as_str() == Some(p.to_str().unwrap())),
                "{p:?}"
            );
        }
        assert_figure(&out.join(format!("{layer}.png")), (900, 900), "x, east");
    }
    // Every cell of the placement layer is the bound of `crlb` with a sensor D there.
    let (h, rows) = read_csv(&out.join("placement.csv"));
    assert_eq!(rows.len(), 49);
    let (ix, iy, iw) = (
        column(&h, "x"),
        column(&h, "y"),
        column(&h, "worst_bias_crlb_std_deg"),
    );
    let mut brute = (f64::INFINITY, 0.0, 0.0);
    for r in &rows {
        let (x, y, w) = (r[ix].unwrap(), r[iy].unwrap(), r[iw].unwrap());
        let want = crlb_with_sensor(dir.path(), &t, x, y, 0.8);
        assert!(rel(w, want) < 1e-9, "({x}, {y}): {w} vs {want}");
        if want < brute.0 {
            brute = (want, x, y);
        }
    }
    let best = &v["best_placement"];
    assert_eq!(
        (best["x"].as_f64().unwrap(), best["y"].as_f64().unwrap()),
        (brute.1, brute.2)
    );
    assert!(rel(best["worst_bias_crlb_std_deg"].as_f64().unwrap(), brute.0) < 1e-9);
    assert_eq!(v["settings"]["sigma_deg"], 0.8);
    // Without the candidate: the paper's bound (C is the worst, 0.2576°).
    assert!((v["placement"]["without_deg"].as_f64().unwrap() - 0.2576).abs() < 1e-4);
}

#[test]
fn calibration_layer_is_the_crlb_with_one_more_unit() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let out = dir.path().join("map");
    passreg()
        .args([
            "map",
            "--grid",
            "4",
            "--area",
            "-300,500,-600,200",
            "--sensors",
        ])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let (h, rows) = read_csv(&out.join("calibration.csv"));
    let (ix, iy, ig) = (
        column(&h, "x"),
        column(&h, "y"),
        column(&h, "gain_per_deg2"),
    );
    // λ_min of the information from crlb's covariance (deg²): 1 / λ_max.
    let lambda_min = |traj: &Path| {
        let a = passreg()
            .args(["crlb", "--format", "json", "--sensors"])
            .arg(&s)
            .arg("--trajectory")
            .arg(traj)
            .assert()
            .success();
        let c = &json_of(&a)["covariance_deg2"];
        let m = nalgebra::Matrix3::from_fn(|i, j| c[i][j].as_f64().unwrap());
        1.0 / m.symmetric_eigenvalues().max()
    };
    let base = lambda_min(&t);
    let traj = std::fs::read_to_string(&t).unwrap();
    for r in rows.iter().step_by(3) {
        let (x, y, g) = (r[ix].unwrap(), r[iy].unwrap(), r[ig].unwrap());
        let extra = write(dir.path(), "extra.csv", format!("{traj}101,{x},{y}\n"));
        let want = lambda_min(&extra) - base;
        assert!((g - want).abs() < 1e-9 * base, "({x}, {y}): {g} vs {want}");
    }
}

/// The 1σ semi-major axis of a `--positions` row's covariance.
fn semi_major(positions: &Path) -> f64 {
    let (h, rows) = read_csv(positions);
    let r = &rows[0];
    let (a, b, c) = (
        r[column(&h, "var_x")].unwrap(),
        r[column(&h, "cov_xy")].unwrap(),
        r[column(&h, "var_y")].unwrap(),
    );
    (0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt()).sqrt()
}

#[test]
fn position_layer_is_the_position_covariance_of_a_noise_free_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let out = dir.path().join("map");
    // A 2 × 2 grid whose first point is (100, −100).
    passreg()
        .args([
            "map",
            "--grid",
            "2",
            "--area",
            "99,103,-101,-97",
            "--bias-prior-std-deg",
            "2",
            "--sensors",
        ])
        .arg(&s)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let (h, rows) = read_csv(&out.join("position.csv"));
    assert_eq!((rows[0][0], rows[0][1]), (Some(100.0), Some(-100.0)));
    let known = rows[0][column(&h, "semi_major_known")].unwrap();
    let with_prior = rows[0][column(&h, "semi_major_with_prior")].unwrap();
    // One noise-free unit at (100, −100), estimated with the same prior: its position's
    // covariance (the biases' uncertainty included) is the layer's; with a prior of
    // 1e-7°, the biases are as good as known.
    let mut m = String::from("scan,sensor,azimuth_deg\n");
    for (id, x, y, _, _) in PAPER_SENSORS {
        let _ = writeln!(m, "1,{id},{}", util::azimuth_deg((x, y), (100.0, -100.0)));
    }
    let m = write(dir.path(), "one.csv", m);
    for (prior, want) in [("2", with_prior), ("1e-7", known)] {
        let pos = dir.path().join("pos.csv");
        passreg()
            .args(["estimate", "--bias-prior-std-deg", prior, "--sensors"])
            .arg(&s)
            .arg("--measurements")
            .arg(&m)
            .arg("--positions")
            .arg(&pos)
            .assert()
            .success();
        let got = semi_major(&pos);
        assert!(rel(got, want) < 1e-9, "prior {prior}: {got} vs {want}");
    }
    assert!(with_prior > 2.0 * known);
}

#[test]
fn crossing_layer_is_the_geometry_and_the_band_follows_the_primary_pair() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let out = dir.path().join("map");
    passreg()
        .args([
            "map",
            "--grid",
            "30",
            "--primary",
            "A,C",
            "--min-crossing-deg",
            "5",
            "--sensors",
        ])
        .arg(&s)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let (h, rows) = read_csv(&out.join("crossing.csv"));
    let (ix, iy) = (column(&h, "x"), column(&h, "y"));
    let (iw, ip, ib) = (
        column(&h, "widest_crossing_deg"),
        column(&h, "primary_crossing_deg"),
        column(&h, "blind_spot"),
    );
    let fold = |d: f64| d.to_radians().sin().abs().asin().to_degrees();
    let mut band = 0;
    for r in &rows {
        let p = (r[ix].unwrap(), r[iy].unwrap());
        let az: Vec<f64> = PAPER_SENSORS
            .iter()
            .map(|(_, x, y, _, _)| util::azimuth_deg((*x, *y), p))
            .collect();
        let ac = fold(az[2] - az[0]);
        assert!((r[ip].unwrap() - ac).abs() < 1e-9);
        let widest = [fold(az[1] - az[0]), ac, fold(az[2] - az[1])]
            .into_iter()
            .fold(0.0, f64::max);
        assert!((r[iw].unwrap() - widest).abs() < 1e-9);
        assert_eq!(r[ib] == Some(1.0), ac < 5.0);
        // A and C lie on y = −200: the band is the neighbourhood of that line.
        if r[ib] == Some(1.0) {
            band += 1;
            assert!((p.1 + 200.0).abs() < 120.0, "{p:?}");
        }
    }
    assert!(band >= 10, "{band}");
}

#[test]
fn geodetic_sensors_map_in_km_of_the_centre_with_lat_lon() {
    let dir = tempfile::tempdir().unwrap();
    let s = write(
        dir.path(),
        "sensors.csv",
        "id,lat,lon,sigma_deg\nA,45.0,10.0,0.5\nB,45.9,10.2,1\nC,45.2,11.1,1\n",
    );
    let mut t = String::from("scan,lat,lon\n");
    for k in 1..=30 {
        let _ = writeln!(
            t,
            "{k},{},{}",
            45.3 + 0.02 * k as f64,
            10.4 + 0.01 * k as f64
        );
    }
    let t = write(dir.path(), "trajectory.csv", t);
    let out = dir.path().join("map");
    let a = passreg()
        .args(["map", "--grid", "12", "--format", "json", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let v = json_of(&a);
    assert!(v["centre"]["lat"].as_f64().unwrap() > 45.0);
    let best = &v["best_placement"];
    assert!(best["lat"].as_f64().unwrap() > 44.0 && best["lon"].as_f64().unwrap() > 9.0);
    let (h, rows) = read_csv(&out.join("placement.csv"));
    assert_eq!(&h[..4], ["x", "y", "lat", "lon"]);
    assert_eq!(rows.len(), 144);
    assert_figure(
        &out.join("placement.png"),
        (900, 900),
        "east of the centre (km)",
    );
    // The area is in km of the field's centre: 150 km around the sensors.
    let area = &v["area"];
    let span = area["x_max"].as_f64().unwrap() - area["x_min"].as_f64().unwrap();
    assert!(span > 100.0 && span < 300.0, "{span}");
}

#[test]
fn bad_options_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let out = dir.path().join("map");
    for (args, needle) in [
        (&["--area", "0,1,2"][..], "--area"),
        (&["--area", "5,1,0,1"][..], "--area"),
        (&["--grid", "1"][..], "--grid"),
        (&["--primary", "A,Z"][..], "--primary"),
        (&["--primary", "A,A"][..], "--primary"),
        (&["--bias-prior-std-deg", "0"][..], "--bias-prior-std-deg"),
        (&["--min-crossing-deg", "95"][..], "--min-crossing-deg"),
    ] {
        let a = passreg()
            .arg("map")
            .args(args)
            .arg("--sensors")
            .arg(&s)
            .arg("--output-dir")
            .arg(&out)
            .assert()
            .code(2);
        let err = stderr_of(&a);
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    let a = passreg()
        .args(["map", "--output-dir", "-", "--sensors"])
        .arg(&s)
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--output-dir"), "{}", stderr_of(&a));
    assert!(!Path::new("-").exists());
    // One sensor only.
    let one = write(dir.path(), "one.csv", "id,x,y,sigma_deg\nA,0,0,1\n");
    passreg()
        .args(["map", "--sensors"])
        .arg(&one)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .code(2);
    // --sigma-deg without a trajectory does not apply: a notice, exit 0.
    let a = passreg()
        .args(["map", "--grid", "5", "--sigma-deg", "1", "--sensors"])
        .arg(&s)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    assert!(stderr_of(&a).contains("--sigma-deg applies with --trajectory; ignored"));
}

/// The README's figures of `passreg map` are those its example command draws (run with
/// `PASSREG_UPDATE_FIGURES=1` to rewrite them after a deliberate change).
#[test]
fn readme_map_figures_are_those_of_its_command() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    passreg()
        .args([
            "simulate",
            "--scenario",
            "paper",
            "--seed",
            "7",
            "--output-dir",
        ])
        .arg(&data)
        .assert()
        .success();
    let out = dir.path().join("map");
    passreg()
        .args(["map", "--bias-prior-std-deg", "2", "--sensors"])
        .arg(data.join("sensors.csv"))
        .arg("--trajectory")
        .arg(data.join("trajectory.csv"))
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let figures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/figures");
    let update = std::env::var_os("PASSREG_UPDATE_FIGURES").is_some();
    for layer in ["crossing", "position", "calibration", "placement"] {
        let drawn = std::fs::read(out.join(format!("{layer}.png"))).unwrap();
        let shown = figures.join(format!("map_{layer}.png"));
        if update {
            std::fs::write(&shown, &drawn).unwrap();
        }
        let committed = std::fs::read(&shown).unwrap_or_default();
        assert!(
            committed == drawn,
            "{} is not the figure of the README's command: rerun with PASSREG_UPDATE_FIGURES=1",
            shown.display()
        );
    }
}

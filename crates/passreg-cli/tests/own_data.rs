//! Issue 13 items 1, 4 and 5 through the binary: what a user working on their own data
//! came for (`--registered`, `--positions`), numbers without surprises, and data that do
//! not fit (sensors without usable data, measurements dropped, a target at a sensor).

mod util;

use std::fmt::Write as _;

use util::{
    PAPER_SENSORS, azimuth_deg, estimate, json_of, paper_point, passreg, stderr_of, stdout_of,
    write, write_paper,
};

/// Parses a CSV text into its header and rows (no quoted fields in these files).
fn csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

#[test]
fn registered_measurements_and_positions() {
    let dir = tempfile::tempdir().unwrap();
    // C misses every fifth scan.
    let [s, m, t] = write_paper(dir.path(), true, |k, i| k % 5 != 0 || i != 2);
    let reg = dir.path().join("registered.csv");
    let pos = dir.path().join("positions.csv");
    let a = estimate(&s, &m, &["--format", "json", "--registered"])
        .get_output()
        .clone();
    assert_eq!(a.status.code(), Some(2), "--registered needs a value");
    let v = json_of(
        &passreg()
            .args(["estimate", "--format", "json", "--sensors"])
            .arg(&s)
            .arg("--measurements")
            .arg(&m)
            .arg("--registered")
            .arg(&reg)
            .arg("--positions")
            .arg(&pos)
            .assert()
            .success(),
    );
    let bias: Vec<f64> = util::biases(&v);
    let (header, rows) = csv(&std::fs::read_to_string(&reg).unwrap());
    assert_eq!(
        header,
        [
            "scan",
            "sensor",
            "azimuth_deg",
            "azimuth_registered_deg",
            "residual_deg",
            "normalized_residual",
            "used",
            "note"
        ]
    );
    assert_eq!(rows.len(), 280);
    let input: std::collections::HashMap<(String, String), f64> = std::fs::read_to_string(&m)
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            ((f[0].to_owned(), f[1].to_owned()), f[2].parse().unwrap())
        })
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for r in &rows {
        let k: i64 = r[0].parse().unwrap();
        let i = PAPER_SENSORS.iter().position(|p| p.0 == r[1]).unwrap();
        let z: f64 = r[col("azimuth_deg")].parse().unwrap();
        // The azimuth as given: the value read (the file's 17-digit decimals come back
        // as the shortest decimal of the same angle in radians).
        let given = input[&(r[0].clone(), r[1].clone())];
        assert_eq!(z.to_radians(), given.to_radians(), "{r:?}");
        assert!(r[2].len() <= format!("{given}").len());
        let reg: f64 = r[col("azimuth_registered_deg")].parse().unwrap();
        let want = z - bias[i];
        assert!((reg - want).abs() < 1e-9 && reg > -180.0 && reg <= 180.0);
        // Registered azimuths are the true ones (noise-free data).
        let (x, y, _, _) = (PAPER_SENSORS[i].1, PAPER_SENSORS[i].2, 0, 0);
        assert!(
            (reg - azimuth_deg((x, y), paper_point(k))).abs() < 1e-5,
            "{r:?}"
        );
        let used = r[col("used")] == "true";
        assert_eq!(used, k % 5 != 0, "{r:?}");
        if used {
            assert!(r[col("residual_deg")].parse::<f64>().unwrap().abs() < 1e-5);
            assert!(r[col("normalized_residual")].parse::<f64>().is_ok());
            assert_eq!(r[col("note")], "");
        } else {
            assert_eq!(r[col("residual_deg")], "");
            assert_eq!(r[col("note")], "unit with fewer than three bearings");
        }
    }
    let (header, rows) = csv(&std::fs::read_to_string(&pos).unwrap());
    assert_eq!(
        header,
        [
            "target",
            "scan",
            "x",
            "y",
            "var_x",
            "cov_xy",
            "var_y",
            "measurements",
            "used"
        ]
    );
    assert_eq!(rows.len(), 100);
    let truth = std::fs::read_to_string(&t).unwrap();
    assert!(truth.starts_with("scan,x,y"));
    for r in &rows {
        let k: i64 = r[1].parse().unwrap();
        let (x, y): (f64, f64) = (r[2].parse().unwrap(), r[3].parse().unwrap());
        let p = paper_point(k);
        assert!((x - p.0).abs() < 1e-4 && (y - p.1).abs() < 1e-4, "{r:?}");
        let (vx, cxy, vy): (f64, f64, f64) = (
            r[4].parse().unwrap(),
            r[5].parse().unwrap(),
            r[6].parse().unwrap(),
        );
        assert!(vx > 0.0 && vy > 0.0 && cxy * cxy < vx * vy, "{r:?}");
        assert_eq!(r[7], if k % 5 == 0 { "2" } else { "3" });
        assert_eq!(r[8], if k % 5 == 0 { "false" } else { "true" });
    }
    // The report counts the dropped units and explains them.
    let d = &v["diagnostics"]["dropped"];
    assert_eq!(
        (d["units"].as_u64(), d["measurements"].as_u64()),
        (Some(20), Some(40))
    );
    let text = stdout_of(&estimate(&s, &m, &[]).success());
    assert!(
        text.contains(
            "dropped: 20 units, 40 measurements: 20 units with fewer than three bearings"
        ),
        "{text}"
    );
    assert!(text.contains("80 units, 240 measurements used"), "{text}");
}

/// A sensor listed without any usable measurement: a warning, the others estimated, its
/// bias, std and covariance row and column null; `--strict` makes it an error; with fewer
/// than three sensors with data the estimate stays an error (exit 2).
#[test]
fn sensors_without_usable_data() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let mut sensors = std::fs::read_to_string(&s).unwrap();
    sensors.push_str("D,500,500,1,2\n");
    // E reports only in units of two bearings (with A, on a second target).
    sensors.push_str("E,-300,100,1,\n");
    let s2 = write(dir.path(), "sensors4.csv", sensors);
    let mut meas = std::fs::read_to_string(&m)
        .unwrap()
        .replace("scan,sensor,azimuth_deg", "scan,sensor,azimuth_deg,target");
    meas = meas
        .lines()
        .map(|l| {
            if l.starts_with('#') || l.starts_with("scan") {
                l.to_string()
            } else {
                format!("{l},T")
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    for k in 1..=20 {
        let p = (100.0 + k as f64, 300.0);
        let _ = writeln!(meas, "{k},A,{},U", azimuth_deg((300.0, -200.0), p));
        let _ = writeln!(meas, "{k},E,{},U", azimuth_deg((-300.0, 100.0), p));
    }
    let m2 = write(dir.path(), "measurements4.csv", meas);
    for method in ["ml", "mlr", "mmlr"] {
        let a = estimate(&s2, &m2, &["--method", method, "--format", "json"]).success();
        let v = json_of(&a);
        let sensors = v["sensors"].as_array().unwrap();
        assert_eq!(sensors.len(), 5);
        for (k, want) in [-4.0, 7.0, -7.0].iter().enumerate() {
            assert!(
                (sensors[k]["bias_deg"].as_f64().unwrap() - want).abs() < 0.02,
                "{method}"
            );
        }
        for k in [3, 4] {
            assert!(sensors[k]["bias_deg"].is_null() && sensors[k]["std_deg"].is_null());
            let cov = &v["covariance_deg2"];
            for j in 0..5 {
                assert!(cov[k][j].is_null() && cov[j][k].is_null());
            }
        }
        assert!(sensors[3]["error_deg"].is_null() && sensors[3]["true_bias_deg"] == 2.0);
        assert_eq!(v["sensors_without_data"], serde_json::json!(["D", "E"]));
        let err = stderr_of(&a);
        let codes = util::warning_codes(&v["diagnostics"]);
        let k = codes.iter().position(|c| c == "sensor_without_data");
        let w = k.map(|k| v["diagnostics"]["warnings"][k].as_str().unwrap().to_owned());
        assert!(
            w.is_some_and(|w| w.contains("D, E") && err.contains(&w)),
            "{err}"
        );
        assert_eq!(v["diagnostics"]["per_sensor"][3]["measurements_used"], 0);
        assert_eq!(v["diagnostics"]["dropped"]["units"], 20);
        let a = estimate(&s2, &m2, &["--method", method, "--strict"]).code(2);
        assert!(stderr_of(&a).contains("D, E"), "{}", stderr_of(&a));
        assert!(a.get_output().stdout.is_empty());
        estimate(&s2, &m2, &["--method", method, "--fail-on-warning"]).code(3);
    }
    let text = stdout_of(&estimate(&s2, &m2, &[]).success());
    assert!(
        text.contains("not estimated (no usable data): D, E"),
        "{text}"
    );
    // Only A and B report: fewer than three sensors with data.
    let [s3, m3, _] = write_paper(dir.path(), false, |_, i| i != 2);
    let a = estimate(&s3, &m3, &[]).code(2);
    assert!(
        stderr_of(&a).contains("not observable"),
        "{}",
        stderr_of(&a)
    );
}

/// Values given in degrees print as given; biases and errors are wrapped to (−180°, 180°].
#[test]
fn degrees_as_given_and_wrapped() {
    let dir = tempfile::tempdir().unwrap();
    let toml = r#"name = "given"

[[sensors]]
id = "A"
x = 300.0
y = -200.0
sigma_deg = 0.5
bias_deg = -120.0

[[sensors]]
id = "B"
x = 80.0
y = 75.0
sigma_deg = 1.0
bias_deg = 3.0

[[sensors]]
id = "C"
x = 0.0
y = -200.0
sigma_deg = 1.0
bias_deg = 179.5

[[targets]]
id = "T1"
kind = "waypoints"
first_scan = 1
scans = 40
speed = 4.0
waypoints = [[-50.0, 150.0], [150.0, 50.0], [200.0, -180.0]]
"#;
    let scenario = write(dir.path(), "given.toml", toml);
    let out = dir.path().join("sim");
    let v = json_of(
        &passreg()
            .args(["simulate", "--format", "json", "--seed", "3", "--scenario"])
            .arg(&scenario)
            .arg("--output-dir")
            .arg(&out)
            .assert()
            .success(),
    );
    assert_eq!(v["sensors"][0]["bias_deg"], -120.0);
    assert_eq!(v["sensors"][1]["bias_deg"], 3.0);
    let sensors_csv = std::fs::read_to_string(out.join("sensors.csv")).unwrap();
    assert!(
        sensors_csv.contains("A,300,-200,0.5,-120\n"),
        "{sensors_csv}"
    );
    assert!(sensors_csv.contains("B,80,75,1,3\n"), "{sensors_csv}");
    let v = json_of(
        &estimate(
            &out.join("sensors.csv"),
            &out.join("measurements.csv"),
            &["--format", "json"],
        )
        .success(),
    );
    let text = serde_json::to_string(&v).unwrap();
    assert!(text.contains("\"true_bias_deg\":3.0") && !text.contains("3.0000000000000004"));
    for s in v["sensors"].as_array().unwrap() {
        let b = s["bias_deg"].as_f64().unwrap();
        let e = s["error_deg"].as_f64().unwrap();
        assert!(b > -180.0 && b <= 180.0 && e > -180.0 && e <= 180.0, "{s}");
    }
}

/// `simulate` writes no bearing from a sensor to a target at its own position and says so.
#[test]
fn simulate_drops_a_bearing_of_a_target_at_its_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let toml = r#"name = "over_b"

[[sensors]]
id = "A"
x = 300.0
y = -200.0
sigma_deg = 0.5
bias_deg = -4.0

[[sensors]]
id = "B"
x = 80.0
y = 75.0
sigma_deg = 1.0
bias_deg = 7.0

[[sensors]]
id = "C"
x = 0.0
y = -200.0
sigma_deg = 1.0
bias_deg = -7.0

[[targets]]
id = "T1"
kind = "table"
first_scan = 1
positions = [[100.0, 0.0], [90.0, 40.0], [80.0, 75.0], [70.0, 110.0], [60.0, 150.0]]
"#;
    let scenario = write(dir.path(), "over_b.toml", toml);
    let out = dir.path().join("sim");
    let a = passreg()
        .args(["simulate", "--scenario"])
        .arg(&scenario)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let err = stderr_of(&a);
    assert!(
        err.contains("1 (target, scan, sensor) bearing(s) not written"),
        "{err}"
    );
    let m = std::fs::read_to_string(out.join("measurements.csv")).unwrap();
    assert_eq!(m.lines().count(), 1 + 5 * 3 - 1, "{m}");
    assert!(!m.lines().any(|l| l.starts_with("3,B,")), "{m}");
}

/// Long lists are summarised in text (first few, a count, where the full list is).
#[test]
fn long_lists_are_summarised_in_text() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = util::simulated_files(dir.path(), "baseline_linger", 5);
    let text = stdout_of(&estimate(&s, &m, &["--method", "mmlr"]).success());
    let line = text
        .lines()
        .find(|l| l.starts_with("substituted units"))
        .unwrap();
    let count: usize = line["substituted units (".len()..line.find(')').unwrap()]
        .parse()
        .unwrap();
    assert!(count > 10, "{line}");
    assert!(
        line.contains(&format!("({count} in all; full list with --format json)")),
        "{line}"
    );
    assert!(
        line.split_whitespace()
            .filter(|w| w.parse::<i64>().is_ok())
            .count()
            <= 10 + 1
    );
}

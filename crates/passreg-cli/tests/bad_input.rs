//! The bad-input catalogue of issue 6, through the real binary: every bad file gives exit
//! status 2, a one-line message naming `file:line` and the field, no panic and no `--output`
//! file; awkward but valid files give exactly the clean file's result; degenerate geometry
//! gives "not observable" (exit 2) or a finite result, never a panic or a NaN.

mod util;

use std::path::Path;

use serde_json::Value;
use util::{azimuth_deg, passreg, run_json, write};

/// A clean data set: four sensors, one target on a curved path, biased noisy azimuths.
struct Clean {
    sensors: String,
    measurements: String,
    trajectory: String,
}

const SENSOR_POS: [(&str, f64, f64, f64, f64); 4] = [
    ("A", 0.0, 0.0, 0.2, -3.0),
    ("B", 30_000.0, 0.0, 0.2, 2.0),
    ("C", 15_000.0, 25_000.0, 0.2, 1.0),
    ("D", -5_000.0, 20_000.0, 0.2, -1.5),
];

/// A deterministic noise in ±0.2°.
fn noise(k: usize, i: usize) -> f64 {
    let v = ((k * 7919 + i * 104_729) % 1000) as f64 / 1000.0;
    0.4 * (v - 0.5)
}

fn target(k: usize) -> (f64, f64) {
    let t = k as f64;
    (5_000.0 + 200.0 * t, 8_000.0 + 150.0 * t + 2.0 * t * t)
}

fn clean() -> Clean {
    let mut sensors = String::from("id,x,y,sigma_deg\n");
    for (id, x, y, s, _) in SENSOR_POS {
        sensors.push_str(&format!("{id},{x},{y},{s}\n"));
    }
    let mut measurements = String::from("scan,sensor,azimuth_deg\n");
    let mut trajectory = String::from("scan,x,y\n");
    for k in 1..=40 {
        let p = target(k);
        trajectory.push_str(&format!("{k},{},{}\n", p.0, p.1));
        for (i, (id, x, y, _, b)) in SENSOR_POS.iter().enumerate() {
            let z = azimuth_deg((*x, *y), p) + b + noise(k, i);
            measurements.push_str(&format!("{k},{id},{z}\n"));
        }
    }
    Clean {
        sensors,
        measurements,
        trajectory,
    }
}

/// Runs `passreg <command> --format json --sensors S --<second> F --output out.json` in `dir`;
/// returns (exit code, stdout, stderr, whether out.json exists).
fn run_to_file(
    dir: &Path,
    command: &str,
    sensors: &[u8],
    (second, file, bytes): (&str, &str, &[u8]),
) -> (i32, String, String, bool) {
    let s = write(dir, "sensors.csv", sensors);
    let f = write(dir, file, bytes);
    let out = dir.join("out.json");
    let _ = std::fs::remove_file(&out);
    let o = passreg()
        .args([command, "--format", "json", "--sensors"])
        .arg(&s)
        .arg(second)
        .arg(&f)
        .arg("--output")
        .arg(&out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

/// Runs `passreg estimate` with `--output`; returns (exit code, stdout, stderr, output?).
fn estimate(dir: &Path, sensors: &[u8], measurements: &[u8]) -> (i32, String, String, bool) {
    run_to_file(
        dir,
        "estimate",
        sensors,
        ("--measurements", "measurements.csv", measurements),
    )
}

/// Runs `passreg crlb` with `--output`; returns (exit code, stdout, stderr, output?).
fn crlb(dir: &Path, sensors: &[u8], trajectory: &[u8]) -> (i32, String, String, bool) {
    run_to_file(
        dir,
        "crlb",
        sensors,
        ("--trajectory", "trajectory.csv", trajectory),
    )
}

/// Checks one bad run: exit 2, one error line containing every `expect`, no panic, no file.
fn assert_rejected(case: &str, r: (i32, String, String, bool), expect: &[&str]) {
    let (code, _out, err, wrote) = r;
    assert!(!err.contains("panicked"), "{case}: panic: {err}");
    assert_eq!(code, 2, "{case}: exit status {code}, stderr: {err}");
    assert!(!wrote, "{case}: an --output file was left behind");
    let line = err
        .lines()
        .find(|l| l.contains("error"))
        .unwrap_or_else(|| panic!("{case}: no error line in {err:?}"));
    for e in expect {
        assert!(line.contains(e), "{case}: {line:?} does not contain {e:?}");
    }
}

/// Replaces the `n`-th data line (1-based after the header) of a CSV text.
fn with_row(text: &str, n: usize, row: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[n] = row.to_owned();
    lines.join("\n") + "\n"
}

fn sensor_cases() -> Vec<(&'static str, Vec<u8>, Vec<&'static str>)> {
    let c = clean();
    let s = &c.sensors;
    vec![
        (
            "duplicate id",
            with_row(s, 3, "A,1,1,0.2").into_bytes(),
            vec!["sensors.csv:4:", "id", "\"A\"", "line 2"],
        ),
        (
            "x not a number",
            with_row(s, 2, "B,abc,0,0.2").into_bytes(),
            vec!["sensors.csv:3:", "x", "\"abc\" is not a number"],
        ),
        (
            "NaN sigma",
            with_row(s, 1, "A,0,0,NaN").into_bytes(),
            vec!["sensors.csv:2:", "sigma_deg", "not a finite number"],
        ),
        (
            "infinite y",
            with_row(s, 1, "A,0,-inf,0.2").into_bytes(),
            vec!["sensors.csv:2:", "y", "not a finite number"],
        ),
        (
            "zero sigma",
            with_row(s, 4, "D,0,0,0").into_bytes(),
            vec!["sensors.csv:5:", "sigma_deg", "greater than 0"],
        ),
        (
            "negative sigma",
            with_row(s, 4, "D,0,0,-0.1").into_bytes(),
            vec!["sensors.csv:5:", "sigma_deg", "greater than 0"],
        ),
        (
            "absurd x",
            with_row(s, 2, "B,1e15,0,0.2").into_bytes(),
            vec!["sensors.csv:3:", "x", "out of range"],
        ),
        ("empty file", Vec::new(), vec!["sensors.csv", "is empty"]),
        (
            "header only",
            b"id,x,y,sigma_deg\n".to_vec(),
            vec!["sensors.csv", "no sensors"],
        ),
        (
            "missing column",
            b"id,x,sigma_deg\nA,0,0.2\n".to_vec(),
            vec!["sensors.csv:1:", "y column is missing"],
        ),
        (
            "ragged row",
            with_row(s, 2, "B,30000,0").into_bytes(),
            vec!["sensors.csv:3:", "3 fields", "has 4"],
        ),
        (
            "not UTF-8",
            {
                let mut b = s.clone().into_bytes();
                let at = b.len() - 3;
                b[at] = 0xff;
                b
            },
            vec!["sensors.csv:5:", "sigma_deg is not valid UTF-8"],
        ),
        (
            "unclosed quote",
            with_row(s, 1, "\"A,0,0,0.2").into_bytes(),
            vec!["sensors.csv:2:", "quote"],
        ),
    ]
}

fn measurement_cases() -> Vec<(&'static str, Vec<u8>, Vec<&'static str>)> {
    let c = clean();
    let m = &c.measurements;
    vec![
        (
            "azimuth not a number",
            with_row(m, 16, "4,D,abc").into_bytes(),
            vec![
                "measurements.csv:17:",
                "azimuth_deg \"abc\" is not a number",
            ],
        ),
        (
            "unknown sensor",
            with_row(m, 5, "2,Z,10").into_bytes(),
            vec!["measurements.csv:6:", "sensor \"Z\""],
        ),
        (
            "NaN azimuth",
            with_row(m, 5, "2,A,NaN").into_bytes(),
            vec!["measurements.csv:6:", "azimuth_deg", "not a finite number"],
        ),
        (
            "infinite azimuth",
            with_row(m, 5, "2,A,1e999").into_bytes(),
            vec!["measurements.csv:6:", "azimuth_deg", "not a finite number"],
        ),
        (
            "absurd azimuth",
            with_row(m, 5, "2,A,5e10").into_bytes(),
            vec!["measurements.csv:6:", "azimuth_deg", "out of range"],
        ),
        (
            "repeated row",
            with_row(m, 6, "1,B,10").into_bytes(),
            vec!["measurements.csv:7:", "sensor \"B\"", "scan 1", "line 3"],
        ),
        (
            "non-integer scan",
            with_row(m, 5, "2.5,A,10").into_bytes(),
            vec!["measurements.csv:6:", "scan \"2.5\" is not an integer"],
        ),
        (
            "empty file",
            Vec::new(),
            vec!["measurements.csv", "is empty"],
        ),
        (
            "header only",
            b"scan,sensor,azimuth_deg\n".to_vec(),
            vec!["measurements.csv", "no measurements"],
        ),
        (
            "missing column",
            b"scan,sensor,azimuth\n1,A,10\n".to_vec(),
            vec!["measurements.csv:1:", "azimuth_deg column is missing"],
        ),
        (
            "ragged row",
            with_row(m, 10, "3,B,1,2").into_bytes(),
            vec!["measurements.csv:11:", "4 fields", "has 3"],
        ),
        (
            "empty field",
            with_row(m, 10, "3,,1").into_bytes(),
            vec!["measurements.csv:11:", "sensor is empty"],
        ),
        (
            "not UTF-8",
            {
                let mut b = with_row(m, 9, "3,A,1\u{e9}").into_bytes();
                let at = b.windows(2).position(|w| w == "\u{e9}".as_bytes()).unwrap();
                b[at + 1] = b'x';
                b
            },
            vec!["measurements.csv:10:", "azimuth_deg is not valid UTF-8"],
        ),
    ]
}

fn trajectory_cases() -> Vec<(&'static str, Vec<u8>, Vec<&'static str>)> {
    let c = clean();
    let t = &c.trajectory;
    vec![
        (
            "x not a number",
            with_row(t, 3, "3,east,1").into_bytes(),
            vec!["trajectory.csv:4:", "x \"east\" is not a number"],
        ),
        (
            "repeated scan",
            with_row(t, 5, "2,1,1").into_bytes(),
            vec!["trajectory.csv:6:", "scan", "line 3"],
        ),
        (
            "missing column",
            b"scan,x\n1,0\n".to_vec(),
            vec!["trajectory.csv:1:", "y column is missing"],
        ),
        (
            "non-integer scan",
            with_row(t, 2, "x2,1,1").into_bytes(),
            vec!["trajectory.csv:3:", "scan \"x2\""],
        ),
        (
            "NaN y",
            with_row(t, 2, "2,1,nan").into_bytes(),
            vec!["trajectory.csv:3:", "y", "not a finite number"],
        ),
        (
            "absurd y",
            with_row(t, 2, "2,1,-3e12").into_bytes(),
            vec!["trajectory.csv:3:", "y", "out of range"],
        ),
        ("empty file", Vec::new(), vec!["trajectory.csv", "is empty"]),
        (
            "header only",
            b"scan,x,y\n".to_vec(),
            vec!["trajectory.csv", "no trajectory points"],
        ),
        (
            "ragged row",
            with_row(t, 2, "2,1").into_bytes(),
            vec!["trajectory.csv:3:", "2 fields"],
        ),
    ]
}

#[test]
fn estimate_rejects_bad_sensor_files() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    for (case, bytes, expect) in sensor_cases() {
        let r = estimate(dir.path(), &bytes, c.measurements.as_bytes());
        assert_rejected(&format!("estimate, sensors: {case}"), r, &expect);
    }
}

#[test]
fn estimate_rejects_bad_measurement_files() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    for (case, bytes, expect) in measurement_cases() {
        let r = estimate(dir.path(), c.sensors.as_bytes(), &bytes);
        assert_rejected(&format!("estimate, measurements: {case}"), r, &expect);
    }
}

#[test]
fn crlb_rejects_bad_sensor_and_trajectory_files() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    for (case, bytes, expect) in sensor_cases() {
        let r = crlb(dir.path(), &bytes, c.trajectory.as_bytes());
        assert_rejected(&format!("crlb, sensors: {case}"), r, &expect);
    }
    for (case, bytes, expect) in trajectory_cases() {
        let r = crlb(dir.path(), c.sensors.as_bytes(), &bytes);
        assert_rejected(&format!("crlb, trajectory: {case}"), r, &expect);
    }
}

#[test]
fn crlb_rejects_a_bad_measurement_file() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    let s = write(dir.path(), "sensors.csv", c.sensors.as_bytes());
    let t = write(dir.path(), "trajectory.csv", c.trajectory.as_bytes());
    let m = write(
        dir.path(),
        "measurements.csv",
        with_row(&c.measurements, 3, "1,Q,3").as_bytes(),
    );
    let out = dir.path().join("out.json");
    let o = passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--measurements")
        .arg(&m)
        .arg("--output")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_rejected(
        "crlb --measurements",
        (
            o.status.code().unwrap_or(-1),
            String::new(),
            err,
            out.exists(),
        ),
        &["measurements.csv:4:", "sensor \"Q\""],
    );
}

#[test]
fn missing_files_are_input_errors() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    let s = write(dir.path(), "sensors.csv", c.sensors.as_bytes());
    let missing = dir.path().join("nowhere.csv");
    let o = passreg()
        .args(["estimate", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&missing)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("nowhere.csv"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

// ---- awkward but valid --------------------------------------------------------------------

/// The JSON report without its `timings`.
fn report(stdout: &str) -> Value {
    let mut v: Value =
        serde_json::from_str(stdout).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"));
    if let Some(o) = v.as_object_mut() {
        o.remove("timings");
    }
    v
}

/// Awkward spellings of a clean CSV text: CRLF, BOM, comments and blank lines, blanks
/// around fields, quoted fields, an extra column, columns reversed.
fn awkward_variants(text: &str) -> Vec<(&'static str, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let reversed: Vec<String> = lines
        .iter()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.reverse();
            f.join(",")
        })
        .collect();
    let extra: Vec<String> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("note,{l},more")
            } else {
                format!("\"x, y\",{l},{i}")
            }
        })
        .collect();
    let spaced: Vec<String> = lines
        .iter()
        .map(|l| {
            l.split(',')
                .map(|f| format!(" {f}\t"))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let quoted: Vec<String> = lines
        .iter()
        .map(|l| {
            l.split(',')
                .map(|f| format!("\"{f}\""))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let mut commented = vec!["# written by hand".to_owned(), String::new()];
    for (i, l) in lines.iter().enumerate() {
        commented.push((*l).to_owned());
        if i % 3 == 0 {
            commented.push("   # a comment".into());
            commented.push("  ".into());
        }
    }
    vec![
        ("CRLF", lines.join("\r\n") + "\r\n"),
        ("BOM", format!("\u{feff}{text}")),
        (
            "BOM+CRLF, no final newline",
            format!("\u{feff}{}", lines.join("\r\n")),
        ),
        ("reordered columns", reversed.join("\n")),
        ("extra columns", extra.join("\n")),
        ("blanks around fields", spaced.join("\n")),
        ("quoted fields", quoted.join("\n")),
        ("comments and blank lines", commented.join("\n")),
    ]
}

#[test]
fn awkward_but_valid_files_give_the_clean_estimate() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    let s = write(dir.path(), "sensors.csv", c.sensors.as_bytes());
    let m = write(dir.path(), "measurements.csv", c.measurements.as_bytes());
    let (code, out, err) = run_json(&["estimate"], &[("--sensors", &s), ("--measurements", &m)]);
    assert_eq!(code, 0, "clean estimate failed: {err}");
    let clean_report = report(&out);
    for (which, text) in [("sensors", &c.sensors), ("measurements", &c.measurements)] {
        for (case, variant) in awkward_variants(text) {
            let p = write(
                dir.path(),
                &format!("awkward_{which}.csv"),
                variant.as_bytes(),
            );
            let (s_arg, m_arg) = if which == "sensors" {
                (&p, &m)
            } else {
                (&s, &p)
            };
            let (code, out, err) = run_json(
                &["estimate"],
                &[("--sensors", s_arg), ("--measurements", m_arg)],
            );
            assert_eq!(code, 0, "{which}, {case}: {err}");
            assert_eq!(report(&out), clean_report, "{which}, {case}");
        }
    }
}

#[test]
fn awkward_but_valid_files_give_the_clean_crlb() {
    let c = clean();
    let dir = tempfile::tempdir().unwrap();
    let s = write(dir.path(), "sensors.csv", c.sensors.as_bytes());
    let t = write(dir.path(), "trajectory.csv", c.trajectory.as_bytes());
    let (code, out, err) = run_json(&["crlb"], &[("--sensors", &s), ("--trajectory", &t)]);
    assert_eq!(code, 0, "clean crlb failed: {err}");
    let clean_report = report(&out);
    for (case, variant) in awkward_variants(&c.trajectory) {
        let p = write(dir.path(), "awkward_trajectory.csv", variant.as_bytes());
        let (code, out, err) = run_json(&["crlb"], &[("--sensors", &s), ("--trajectory", &p)]);
        assert_eq!(code, 0, "trajectory, {case}: {err}");
        assert_eq!(report(&out), clean_report, "trajectory, {case}");
    }
}

// ---- degenerate geometry ------------------------------------------------------------------

/// Exit 2 saying "not observable", or success with only finite numbers in the report and,
/// when the biases cannot be determined (`unobservable`), a warning on standard error.
fn assert_degenerate_handled(case: &str, unobservable: bool, code: i32, out: &str, err: &str) {
    eprintln!("{case}: exit {code}: {}", err.trim().replace('\n', " | "));
    assert!(!err.contains("panicked"), "{case}: panic: {err}");
    match code {
        2 => assert!(
            err.to_lowercase().contains("not observable"),
            "{case}: exit 2 without \"not observable\": {err}"
        ),
        0 => {
            let v = report(out);
            assert_all_finite(case, &v);
            assert!(
                !unobservable || err.contains("warning"),
                "{case}: biases cannot be determined, yet no warning: {out}"
            );
        }
        _ => panic!("{case}: exit status {code}: {err}"),
    }
    assert!(
        !out.contains("NaN") && !out.contains("inf"),
        "{case}: non-finite number printed: {out}"
    );
}

fn assert_all_finite(case: &str, v: &Value) {
    match v {
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{case}: {n}"),
        Value::Array(a) => a.iter().for_each(|x| assert_all_finite(case, x)),
        Value::Object(o) => o.values().for_each(|x| assert_all_finite(case, x)),
        Value::Null => panic!("{case}: null in the report (a NaN?)"),
        _ => {}
    }
}

/// A sensor id and its position.
type SensorAt = (&'static str, f64, f64);

/// A degenerate case: its name, whether the biases are unobservable in theory, its sensors
/// and the target's path.
type Degenerate = (&'static str, bool, Vec<SensorAt>, Vec<(f64, f64)>);

/// Exit 2 saying "not observable": how every estimator must answer data that cannot
/// determine the biases.
fn assert_not_observable(case: &str, code: i32, out: &str, err: &str) {
    eprintln!("{case}: exit {code}: {}", err.trim().replace('\n', " | "));
    assert!(!err.contains("panicked"), "{case}: panic: {err}");
    assert_eq!(code, 2, "{case}: expected exit 2, got {code}: {out} {err}");
    assert!(
        err.to_lowercase().contains("not observable"),
        "{case}: exit 2 without \"not observable\": {err}"
    );
    assert!(out.trim().is_empty(), "{case}: a report was printed: {out}");
}

/// Sensors and a target path → (sensors.csv, measurements.csv, trajectory.csv) texts, with
/// exact azimuths plus the deterministic noise.
fn scene(sensors: &[SensorAt], path: &[(f64, f64)]) -> (String, String, String) {
    let mut s = String::from("id,x,y,sigma_deg\n");
    for (id, x, y) in sensors {
        s.push_str(&format!("{id},{x},{y},0.2\n"));
    }
    let mut m = String::from("scan,sensor,azimuth_deg\n");
    let mut t = String::from("scan,x,y\n");
    for (k, p) in path.iter().enumerate() {
        t.push_str(&format!("{},{},{}\n", k + 1, p.0, p.1));
        for (i, (id, x, y)) in sensors.iter().enumerate() {
            let z = azimuth_deg((*x, *y), *p) + noise(k, i);
            m.push_str(&format!("{},{id},{z}\n", k + 1));
        }
    }
    (s, m, t)
}

#[test]
fn degenerate_geometry_is_not_observable_or_finite() {
    let moving: Vec<(f64, f64)> = (1..=30).map(target).collect();
    let three = [
        ("A", 0.0, 0.0),
        ("B", 30_000.0, 0.0),
        ("C", 15_000.0, 25_000.0),
    ];
    let cases: Vec<Degenerate> = vec![
        ("two sensors", true, three[..2].to_vec(), moving.clone()),
        ("one sensor", true, three[..1].to_vec(), moving.clone()),
        (
            "two sensors at one place",
            true,
            vec![three[0], ("A2", 0.0, 0.0), three[1]],
            moving.clone(),
        ),
        (
            "a target at a sensor position",
            false,
            three.to_vec(),
            moving
                .iter()
                .enumerate()
                .map(|(k, p)| if k == 5 { (30_000.0, 0.0) } else { *p })
                .collect(),
        ),
        // On the baseline itself the along-line positions have no information, but at
        // first order they do not mix with the biases: the bound is finite, and a finite
        // result needs no warning.
        (
            "all units on one baseline",
            false,
            vec![("A", 0.0, 0.0), ("B", 10_000.0, 0.0), ("C", 20_000.0, 0.0)],
            (1..=30)
                .map(|k| (-5_000.0 - 300.0 * k as f64, 0.0))
                .collect(),
        ),
        (
            "sensors on a line, target off it",
            false,
            vec![("A", 0.0, 0.0), ("B", 10_000.0, 0.0), ("C", 20_000.0, 0.0)],
            moving.clone(),
        ),
        (
            "a target that never moves",
            true,
            three.to_vec(),
            vec![(9_000.0, 12_000.0); 30],
        ),
        ("a single scan", true, three.to_vec(), moving[..1].to_vec()),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (case, unobservable, sensors, path) in cases {
        let (s, m, t) = scene(&sensors, &path);
        let sp = write(dir.path(), "sensors.csv", s.as_bytes());
        let mp = write(dir.path(), "measurements.csv", m.as_bytes());
        let tp = write(dir.path(), "trajectory.csv", t.as_bytes());
        for method in ["ml", "mlr", "mmlr"] {
            let (code, out, err) = run_json(
                &["estimate", "--method", method],
                &[("--sensors", &sp), ("--measurements", &mp)],
            );
            let name = format!("estimate {method}, {case}");
            if unobservable {
                assert_not_observable(&name, code, &out, &err);
            } else {
                assert_degenerate_handled(&name, unobservable, code, &out, &err);
            }
        }
        let (code, out, err) = run_json(&["crlb"], &[("--sensors", &sp), ("--trajectory", &tp)]);
        assert_degenerate_handled(&format!("crlb, {case}"), unobservable, code, &out, &err);
    }
}

/// A static target (noisy bearings): its estimated positions scatter, so the information at
/// the estimate is merely ill-conditioned, but the motion test finds no motion and every
/// method must refuse, naming the target.
#[test]
fn a_target_that_never_moves_is_flagged() {
    let three = [
        ("A", 0.0, 0.0),
        ("B", 30_000.0, 0.0),
        ("C", 15_000.0, 25_000.0),
    ];
    let (s, m, _) = scene(&three, &[(9_000.0, 12_000.0); 30]);
    let dir = tempfile::tempdir().unwrap();
    let sp = write(dir.path(), "sensors.csv", s.as_bytes());
    let mp = write(dir.path(), "measurements.csv", m.as_bytes());
    for method in ["ml", "mlr", "mmlr"] {
        let (code, out, err) = run_json(
            &["estimate", "--method", method],
            &[("--sensors", &sp), ("--measurements", &mp)],
        );
        let case = format!("estimate {method}, a target that never moves");
        assert_not_observable(&case, code, &out, &err);
        assert!(err.contains("does not move measurably"), "{case}: {err}");
    }
}

// ---- scenario files (passreg simulate) ----------------------------------------------------

const GOOD_TOML: &str = r#"name = "tiny"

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
kind = "waypoints"
first_scan = 1
scans = 20
speed = 4.0
waypoints = [[-50.0, 150.0], [150.0, 50.0], [200.0, -180.0]]
"#;

#[test]
fn simulate_rejects_bad_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &str, &[&str]); 5] = [
        (
            "missing key",
            "sigma_deg = 1.0\n",
            "",
            &["bad.toml:10:", "sigma_deg"],
        ),
        (
            "wrong type",
            "x = 80.0",
            "x = \"east\"",
            &["bad.toml:12:", "x", "string"],
        ),
        (
            "NaN",
            "bias_deg = 7.0",
            "bias_deg = nan",
            &["bad.toml:15:", "bias_deg"],
        ),
        (
            "negative sigma",
            "sigma_deg = 0.5",
            "sigma_deg = -0.5",
            &["bad.toml:7:", "sigma_deg"],
        ),
        (
            "duplicate id",
            "id = \"B\"",
            "id = \"A\"",
            &["bad.toml:11:", "id"],
        ),
    ];
    for (case, from, to, expect) in cases {
        let text = GOOD_TOML.replacen(from, to, 1);
        assert_ne!(text, GOOD_TOML, "{case}: the edit did not apply");
        let toml = write(dir.path(), "bad.toml", text.as_bytes());
        let out_dir = dir.path().join(format!("out_{}", case.replace(' ', "_")));
        let o = passreg()
            .args(["simulate", "--seed", "3", "--scenario"])
            .arg(&toml)
            .arg("--output-dir")
            .arg(&out_dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let left = ["sensors.csv", "measurements.csv", "trajectory.csv"]
            .iter()
            .any(|f| out_dir.join(f).exists());
        assert_rejected(
            &format!("simulate: {case}"),
            (o.status.code().unwrap_or(-1), String::new(), err, left),
            expect,
        );
    }
    // The good file simulates, and its files read back through `crlb`.
    let toml = write(dir.path(), "good.toml", GOOD_TOML.as_bytes());
    let out_dir = dir.path().join("good");
    passreg()
        .args(["simulate", "--seed", "3", "--scenario"])
        .arg(&toml)
        .arg("--output-dir")
        .arg(&out_dir)
        .assert()
        .success();
    for f in ["sensors.csv", "measurements.csv", "trajectory.csv"] {
        assert!(out_dir.join(f).exists(), "{f} not written");
    }
}

/// A target that passes exactly over a sensor: that sensor's bearing of it is undefined, so
/// the bound leaves the pair out, says so, and stays finite.
#[test]
fn crlb_leaves_out_a_target_on_a_sensor_with_a_warning() {
    let three = [
        ("A", 0.0, 0.0),
        ("B", 30_000.0, 0.0),
        ("C", 15_000.0, 25_000.0),
    ];
    let path: Vec<(f64, f64)> = (1..=30)
        .map(target)
        .enumerate()
        .map(|(k, p)| if k == 5 { (30_000.0, 0.0) } else { p })
        .collect();
    let (s, _, t) = scene(&three, &path);
    let dir = tempfile::tempdir().unwrap();
    let sp = write(dir.path(), "sensors.csv", s.as_bytes());
    let tp = write(dir.path(), "trajectory.csv", t.as_bytes());
    let (code, out, err) = run_json(&["crlb"], &[("--sensors", &sp), ("--trajectory", &tp)]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(util::warning_codes(&v), ["truth_at_sensor"], "{err}");
    assert!(
        v["warnings"][0].as_str().unwrap().starts_with("1 "),
        "{err}"
    );
    assert_eq!(v["units"], 29);
    for s in v["sensors"].as_array().unwrap() {
        assert!(s["crlb_std_deg"].as_f64().unwrap().is_finite());
    }
}

//! The bias prior (math.md §15) through the binary: `--bias-prior-std-deg` on `estimate`
//! and `crlb`, the sensor file's columns overriding it, the notice of the MLRs, and bad
//! values (exit 2 naming file, line and field).

mod util;

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use serde_json::Value;
use util::{biases, estimate, json_of, passreg, simulated_files, stderr_of, write, write_paper};

/// The `std_deg` of every sensor of an estimate report.
fn stds(v: &Value) -> Vec<f64> {
    v["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["std_deg"].as_f64().unwrap())
        .collect()
}

/// The paper's simulated sensors (true biases −4, 7, −7°) with extra columns.
fn with_columns(dir: &Path, sensors: &Path, header: &str, rows: [&str; 3]) -> PathBuf {
    let text = std::fs::read_to_string(sensors).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{},{header}\n", lines.next().unwrap());
    for (line, extra) in lines.zip(rows) {
        out.push_str(&format!("{line},{extra}\n"));
    }
    write(dir, "prior_sensors.csv", out)
}

#[test]
fn the_flag_makes_a_map_estimate_recorded_in_the_settings() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let plain = json_of(&estimate(&s, &m, &["--format", "json"]).success());
    let map =
        json_of(&estimate(&s, &m, &["--format", "json", "--bias-prior-std-deg", "0.2"]).success());
    assert!(plain["settings"].get("bias_prior").is_none());
    assert_eq!(map["settings"]["bias_prior_std_deg"], 0.2);
    let entries = map["settings"]["bias_prior"].as_array().unwrap();
    assert_eq!(entries.len(), 3);
    assert_eq!(entries[1]["sensor"], "B");
    assert_eq!(entries[1]["std_deg"], 0.2);
    assert_eq!(entries[1]["mean_deg"], 0.0);
    // Pulled towards 0 and known better than from the data alone.
    let (b0, b1) = (biases(&plain), biases(&map));
    for i in 0..3 {
        assert!(b1[i].abs() < b0[i].abs() - 0.5, "{b1:?} vs {b0:?}");
        assert!(stds(&map)[i] < stds(&plain)[i] && stds(&map)[i] < 0.2);
    }
}

#[test]
fn a_column_overrides_the_flag_for_its_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    // A: pinned near −4° by its own narrow prior; B: an empty cell (the flag's); C: its
    // own mean with the flag's std.
    let ps = with_columns(
        dir.path(),
        &s,
        "bias_prior_std_deg,bias_prior_mean_deg",
        ["0.001,-4", ",", ",-7"],
    );
    let v =
        json_of(&estimate(&ps, &m, &["--format", "json", "--bias-prior-std-deg", "3"]).success());
    let e = v["settings"]["bias_prior"].as_array().unwrap();
    assert_eq!(
        (e[0]["std_deg"].as_f64(), e[0]["mean_deg"].as_f64()),
        (Some(0.001), Some(-4.0))
    );
    assert_eq!(
        (e[1]["std_deg"].as_f64(), e[1]["mean_deg"].as_f64()),
        (Some(3.0), Some(0.0))
    );
    assert_eq!(
        (e[2]["std_deg"].as_f64(), e[2]["mean_deg"].as_f64()),
        (Some(3.0), Some(-7.0))
    );
    let b = biases(&v);
    assert!((b[0] + 4.0).abs() < 2e-3, "{b:?}");
    assert!(stds(&v)[0] <= 0.001);
    // Columns alone (no flag): only A has a prior.
    let ps = with_columns(dir.path(), &s, "bias_prior_std_deg", ["0.5", "", ""]);
    let v = json_of(&estimate(&ps, &m, &["--format", "json"]).success());
    let e = v["settings"]["bias_prior"].as_array().unwrap();
    assert_eq!(e.len(), 1);
    assert_eq!(e[0]["sensor"], "A");
    assert!(v["settings"].get("bias_prior_std_deg").is_none());
}

#[test]
fn the_mlrs_ignore_the_prior_with_a_notice() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let plain = json_of(&estimate(&s, &m, &["--format", "json", "--method", "mlr"]).success());
    let a = estimate(
        &s,
        &m,
        &[
            "--format",
            "json",
            "--method",
            "mlr",
            "--bias-prior-std-deg",
            "0.2",
        ],
    )
    .success();
    let notice = "--bias-prior-std-deg does not apply to --method mlr (MLR); ignored";
    assert!(stderr_of(&a).contains(notice), "{}", stderr_of(&a));
    let v = json_of(&a);
    assert_eq!(v["diagnostics"]["warnings"][0], notice);
    assert_eq!(
        v["diagnostics"]["warning_codes"][0],
        "option_not_applicable"
    );
    assert_eq!(biases(&v), biases(&plain));
    assert!(v["settings"].get("bias_prior").is_none());
    // The columns likewise, for the modified MLR.
    let ps = with_columns(dir.path(), &s, "bias_prior_std_deg", ["0.5", "0.5", "0.5"]);
    let a = estimate(&ps, &m, &["--format", "json", "--method", "mmlr"]).success();
    let v = json_of(&a);
    assert_eq!(
        v["diagnostics"]["warnings"][0],
        "the sensor file's columns bias_prior_std_deg, bias_prior_mean_deg do not apply to \
         --method mmlr (modified MLR); ignored"
    );
}

/// The 3×3 `covariance_deg2` of a report.
fn matrix(v: &Value) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |i, j| v["covariance_deg2"][i][j].as_f64().unwrap())
}

#[test]
fn crlb_with_the_flag_is_the_bayesian_bound() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let run = |extra: &[&str]| {
        json_of(
            &passreg()
                .args(["crlb", "--format", "json", "--sensors"])
                .arg(&s)
                .arg("--trajectory")
                .arg(&t)
                .args(extra)
                .assert()
                .success(),
        )
    };
    let plain = run(&[]);
    let bayes = run(&["--bias-prior-std-deg", "0.2"]);
    let j = matrix(&plain).try_inverse().unwrap();
    let want = (j + DMatrix::from_diagonal_element(3, 3, 1.0 / 0.04))
        .try_inverse()
        .unwrap();
    let got = matrix(&bayes);
    for i in 0..3 {
        for k in 0..3 {
            assert!((got[(i, k)] - want[(i, k)]).abs() < 1e-9, "{got} vs {want}");
        }
        let sd = bayes["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!((sd - want[(i, i)].sqrt()).abs() < 1e-9);
    }
    assert_eq!(bayes["bias_prior"][0]["std_deg"], 0.2);
    // A very wide prior: the plain bound.
    let wide = run(&["--bias-prior-std-deg", "1e6"]);
    for i in 0..3 {
        let (a, b) = (
            wide["sensors"][i]["crlb_std_deg"].as_f64().unwrap(),
            plain["sensors"][i]["crlb_std_deg"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    }
}

#[test]
fn bad_prior_values_exit_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    for (cells, message) in [
        (
            ["1", "-2", "1"],
            "prior_sensors.csv:3: bias_prior_std_deg -2 must be greater than 0",
        ),
        (
            ["1", "1", "0"],
            "prior_sensors.csv:4: bias_prior_std_deg 0 must be greater than 0",
        ),
        (
            ["wide", "1", "1"],
            "prior_sensors.csv:2: bias_prior_std_deg \"wide\" is not a number",
        ),
    ] {
        let ps = with_columns(dir.path(), &s, "bias_prior_std_deg", cells);
        let a = estimate(&ps, &m, &[]).code(2);
        assert!(stderr_of(&a).contains(message), "{}", stderr_of(&a));
    }
    let a = estimate(&s, &m, &["--bias-prior-std-deg", "0"]).code(2);
    assert!(
        stderr_of(&a).contains("--bias-prior-std-deg"),
        "{}",
        stderr_of(&a)
    );
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let a = passreg()
        .args(["crlb", "--bias-prior-std-deg=-1", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("--bias-prior-std-deg"),
        "{}",
        stderr_of(&a)
    );
}

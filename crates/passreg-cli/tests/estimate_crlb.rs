//! `passreg estimate` and `passreg crlb` through the real binary.

mod util;

use std::fmt::Write as _;

use util::{PAPER_SENSORS as SENSORS, azimuth_deg, json, passreg, write_paper};

#[test]
fn crlb_golden_paper_values() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let out = passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .assert()
        .success();
    let v = json(&out.get_output().stdout);
    let want = [("A", 0.1833), ("B", 0.1587), ("C", 0.2576)];
    for (i, (id, w)) in want.iter().enumerate() {
        assert_eq!(v["sensors"][i]["id"], *id);
        let got = v["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!((got - w).abs() < 5e-5, "{got} vs {w}");
        let var = v["covariance_deg2"][i][i].as_f64().unwrap();
        assert!((var.sqrt() - got).abs() < 1e-12);
    }
    // Text by default.
    let out = passreg()
        .args(["crlb", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("crlb_std_deg") && text.contains("0.1833"),
        "{text}"
    );
}

#[test]
fn crlb_restricted_to_measured_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, t] = write_paper(dir.path(), false, |k, i| i != 1 || k % 2 == 0);
    let out = passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    let v = json(&out.get_output().stdout);
    let b = v["sensors"][1]["crlb_std_deg"].as_f64().unwrap();
    assert!(b > 0.1587 * 1.2, "{b}");
}

#[test]
fn ml_recovers_noise_free_truth_with_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let out = passreg()
        .args([
            "estimate",
            "--method",
            "ml",
            "--format",
            "json",
            "--sensors",
        ])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    let v = json(&out.get_output().stdout);
    assert_eq!(v["method"], "ml");
    assert_eq!(v["converged"], true);
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    assert_eq!(v["scans_used"], 100);
    assert_eq!(v["measurements_used"], 300);
    assert!(v["timings"]["read_s"].as_f64().unwrap() >= 0.0);
    assert!(v["timings"]["solve_s"].as_f64().unwrap() > 0.0);
    assert!(v.get("substituted_scans").is_none());
    for (i, (id, _, _, _, b)) in SENSORS.iter().enumerate() {
        let e = &v["sensors"][i];
        assert_eq!(e["id"], *id);
        let got = e["bias_deg"].as_f64().unwrap();
        assert!((got - b).abs() < 1e-6, "{got} vs {b}");
        assert_eq!(e["true_bias_deg"].as_f64().unwrap(), *b);
        assert!(e["error_deg"].as_f64().unwrap().abs() < 1e-6);
        let std = e["std_deg"].as_f64().unwrap();
        let var = v["covariance_deg2"][i][i].as_f64().unwrap();
        assert!((std * std - var).abs() < 1e-12 * var.max(1.0));
        // At the truth the ML covariance is the CRLB.
        assert!((std - [0.1833, 0.1587, 0.2576][i]).abs() < 5e-5, "{std}");
        assert_eq!(v["covariance_deg2"][i].as_array().unwrap().len(), 3);
    }
}

#[test]
fn ml_text_report_and_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), false, |k, i| k % 7 != 0 || i != 2);
    let out = passreg()
        .args(["estimate", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("converged") && text.contains("bias_deg") && text.contains("-4.0000"));
    assert!(!text.contains("true_bias_deg"));
    let file = dir.path().join("report.json");
    let out = passreg()
        .args(["estimate", "--format", "json", "--output"])
        .arg(&file)
        .arg("--sensors")
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    assert!(out.get_output().stdout.is_empty());
    let v = json(&std::fs::read(&file).unwrap());
    // The 14 scans that C misses have two bearings: exactly fitted, no information, not used.
    assert_eq!(v["scans_used"], 86);
    assert_eq!(v["measurements_used"], 86 * 3);
    assert!(v["sensors"][0].get("true_bias_deg").is_none());
}

#[test]
fn not_converged_still_prints_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let out = passreg()
        .args([
            "estimate",
            "--max-iterations",
            "1",
            "--format",
            "json",
            "--sensors",
        ])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    let v = json(&out.get_output().stdout);
    assert_eq!(v["converged"], false);
    assert_eq!(v["iterations"], 1);
    let err = String::from_utf8_lossy(&out.get_output().stderr);
    assert_eq!(
        util::warning_codes(&v["diagnostics"]),
        ["not_converged"],
        "{err}"
    );
    assert!(err.contains("passreg: warning: "), "{err}");
}

#[test]
fn unobservable_and_bad_input_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    // Sensor C never reports: its bias cannot be determined.
    let [s, m, t] = write_paper(dir.path(), false, |_, i| i != 2);
    let out = passreg()
        .args(["estimate", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr);
    assert!(err.contains("not observable"), "{err}");
    let out = passreg()
        .args(["crlb", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("not observable"));
    // A malformed measurement names the file and line.
    std::fs::write(&m, "scan,sensor,azimuth_deg\n1,A,abc\n").unwrap();
    let out = passreg()
        .args(["estimate", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr);
    assert!(err.contains("measurements.csv:2"), "{err}");
    // A static target is not observable (exit 2) and prints no number.
    let mut mm = String::from("scan,sensor,azimuth_deg\n");
    for k in 1..=20 {
        for (id, x, y, _, _) in SENSORS {
            let _ = writeln!(mm, "{k},{id},{}", azimuth_deg((x, y), (100.0, 0.0)));
        }
    }
    std::fs::write(&m, mm).unwrap();
    let out = passreg()
        .args(["estimate", "--format", "json", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    assert!(out.get_output().stdout.is_empty());
    let err = String::from_utf8_lossy(&out.get_output().stderr);
    assert!(err.contains("condition number"), "{err}");
}

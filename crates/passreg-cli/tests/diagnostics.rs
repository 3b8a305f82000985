//! Issue 10's diagnostics through the binary: every method's report carries them, the
//! warnings on standard error are exactly those of the JSON, outliers and ill-conditioning
//! are named, `--estimate-sigma`, `crlb`'s condition number, `--fail-on-warning`.

mod util;

use std::fmt::Write as _;

use serde_json::Value;
use util::{
    PAPER_SENSORS, azimuth_deg, estimate, json_of, paper_point, stderr_of, write, write_paper,
};

/// The `passreg: warning: …` lines of standard error, without the prefix.
fn warning_lines(err: &str) -> Vec<String> {
    err.lines()
        .filter_map(|l| l.strip_prefix("passreg: warning: "))
        .map(str::to_owned)
        .collect()
}

fn warnings_of(v: &Value) -> Vec<String> {
    v["diagnostics"]["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_owned())
        .collect()
}

#[test]
fn every_method_reports_the_diagnostics_of_interface_md() {
    let dir = tempfile::tempdir().unwrap();
    // C misses every tenth scan: 10 units of two bearings are dropped.
    let [s, m, _] = write_paper(dir.path(), true, |k, i| k % 10 != 0 || i != 2);
    for method in ["ml", "mlr", "mmlr"] {
        let a = estimate(&s, &m, &["--method", method, "--format", "json"]).success();
        let v = json_of(&a);
        let d = &v["diagnostics"];
        assert_eq!(d["termination"], "converged", "{method}");
        let used = v["measurements_used"].as_i64().unwrap();
        let units = v["units_used"].as_i64().unwrap();
        assert_eq!(v["units_used"], v["scans_used"]);
        assert_eq!(units, 90, "{method}");
        assert_eq!(d["dof"].as_i64().unwrap(), used - 2 * units - 3);
        // Noise-free data: the cost is (nearly) zero, the p-value (nearly) one.
        assert!(d["cost"].as_f64().unwrap() < 1e-3, "{method}: {d}");
        assert!(d["chi2_p_value"].as_f64().unwrap() > 0.99);
        let c = d["condition_number"].as_f64().unwrap();
        assert!(c > 1.0 && c < 100.0, "{method}: {c}");
        let per = d["per_sensor"].as_array().unwrap();
        assert_eq!(per.len(), 3);
        assert_eq!(per[0]["id"], "A");
        assert_eq!(per[2]["measurements_used"], 90);
        assert!(per[1]["residual_rms_deg"].as_f64().unwrap() < 1e-2);
        assert!(per[1]["normalized_rms"].as_f64().is_some());
        assert_eq!(d["outliers"].as_array().unwrap().len(), 0);
        assert_eq!(d["dropped"]["units"], 10);
        assert_eq!(d["dropped"]["measurements"], 20);
        assert_eq!(
            d["dropped"]["reasons"][0],
            "units with fewer than three bearings"
        );
        assert_eq!(warnings_of(&v), Vec::<String>::new());
        assert!(warning_lines(&stderr_of(&a)).is_empty());
        // ε is stated for the MLRs.
        if method != "ml" {
            assert_eq!(v["settings"]["epsilon_deg"], 0.001, "{method}");
        } else {
            assert!(v["settings"].get("epsilon_deg").is_none());
        }
    }
}

/// Seven wild azimuths among 300 (issue 10, case 4): listed as outliers with their scan and
/// sensor, the χ² test warns in words, and the warning on standard error is the JSON's.
#[test]
fn wild_azimuths_are_listed_and_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let mut m = String::from("scan,sensor,azimuth_deg\n");
    for k in 1..=100 {
        for (i, (id, x, y, _, b)) in PAPER_SENSORS.iter().enumerate() {
            // A deterministic noise of about a third of σ, and 7 wild ones on B.
            let noise = 0.3 * PAPER_SENSORS[i].3 * ((k * 37 + i as i64 * 11) % 17 - 8) as f64 / 8.0;
            let wild = if i == 1 && k % 14 == 0 { 25.0 } else { 0.0 };
            let _ = writeln!(
                m,
                "{k},{id},{}",
                azimuth_deg((*x, *y), paper_point(k)) + b + noise + wild
            );
        }
    }
    let m = write(dir.path(), "wild.csv", m);
    for method in ["ml", "mmlr"] {
        let a = estimate(&s, &m, &["--method", method, "--format", "json"]).success();
        let v = json_of(&a);
        let d = &v["diagnostics"];
        assert!(d["chi2_p_value"].as_f64().unwrap() < 1e-3, "{method}: {d}");
        let warnings = warnings_of(&v);
        assert!(
            util::warning_codes(d).contains(&"chi2_high".to_string()),
            "{warnings:?}"
        );
        assert_eq!(warning_lines(&stderr_of(&a)), warnings);
        let outliers = d["outliers"].as_array().unwrap();
        let wild: Vec<i64> = outliers
            .iter()
            .filter(|o| o["sensor"] == "B")
            .map(|o| o["scan"].as_i64().unwrap())
            .collect();
        assert!(
            wild.iter().filter(|k| *k % 14 == 0).count() >= 5,
            "{method}: {outliers:?}"
        );
        for o in outliers {
            let z = o["normalized_residual"].as_f64().unwrap();
            assert!(z.abs() > d["outlier_threshold"].as_f64().unwrap());
            assert!(o["residual_deg"].as_f64().is_some() && o.get("target").is_none());
        }
        // --fail-on-warning: the full report, then exit 3.
        let a = estimate(
            &s,
            &m,
            &["--method", method, "--format", "json", "--fail-on-warning"],
        )
        .code(3);
        assert_eq!(json_of(&a)["method"], method);
        // The text report lists them, the largest first.
        let a = estimate(&s, &m, &["--method", method]).success();
        let text = util::stdout_of(&a);
        assert!(
            text.contains("suspected outliers") && text.contains("/B +"),
            "{text}"
        );
        assert!(text.contains("warnings (1):"), "{text}");
    }
}

/// `--estimate-sigma`: with noise three times the sensor file's σ, the estimates are about
/// three times σ, and the degrees of freedom of the sensors add up to the χ² test's.
#[test]
fn estimate_sigma_reports_the_noise_of_the_residuals() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = passreg::scenario::load_scenario("paper").unwrap();
    let mut sensors = scenario.sensors.clone();
    let truth = scenario.truth();
    let m = passreg::simulation::simulate_trajectory(
        &sensors,
        &truth,
        3.0,
        &mut passreg::simulation::run_rng(5, 0),
        |_, _, _| true,
    )
    .unwrap();
    for s in &mut sensors {
        s.bias_rad = None;
    }
    let sp = dir.path().join("sensors.csv");
    let mp = dir.path().join("measurements.csv");
    passreg::io::write_sensors(std::fs::File::create(&sp).unwrap(), &sensors).unwrap();
    passreg::io::write_measurements(std::fs::File::create(&mp).unwrap(), &sensors, &m).unwrap();
    let a = estimate(&sp, &mp, &["--estimate-sigma", "--format", "json"]).success();
    let v = json_of(&a);
    let mut dof = 0.0;
    for (k, s) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let est = s["sigma_deg_estimated"].as_f64().unwrap();
        let ratio = est / PAPER_SENSORS[k].3;
        // About 33 degrees of freedom per sensor: ±25 % at 2σ.
        assert!((ratio / 3.0 - 1.0).abs() < 0.35, "{}: {ratio}", s["id"]);
        dof += v["diagnostics"]["per_sensor"][k]["residual_dof"]
            .as_f64()
            .unwrap();
    }
    assert!((dof - v["diagnostics"]["dof"].as_f64().unwrap()).abs() < 1e-6);
    assert!(util::warning_codes(&v["diagnostics"]).contains(&"chi2_high".to_string()));
    // Without the flag the key is absent.
    let v = json_of(&estimate(&sp, &mp, &["--format", "json"]).success());
    assert!(v["sensors"][0].get("sigma_deg_estimated").is_none());
    let text = util::stdout_of(&estimate(&sp, &mp, &["--estimate-sigma"]).success());
    assert!(text.contains("sigma_deg_estimated"), "{text}");
}

/// Issue 10, case 6: three collinear sensors and a target 2000 km away. `crlb` reports the
/// condition number and warns with the figure (exit 0); `estimate` refuses (exit 2, "not
/// observable … condition number") or prints its estimate with a warning. (Plain MLR stops
/// at a common rotation of about −75° that fits the data well, p ≈ 1, with a well
/// conditioned geometry at its own positions: only its non-convergence is flagged.)
#[test]
fn ill_conditioning_is_named_by_crlb_and_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let sensors = [
        ("A", 0.0, 0.0, 1.0, 1.0),
        ("B", 50.0, 0.0, 1.0, -2.0),
        ("C", 100.0, 0.0, 1.0, 3.0),
    ];
    let mut s = String::from("id,x,y,sigma_deg,bias_deg\n");
    let mut t = String::from("scan,x,y\n");
    let mut m = String::from("scan,sensor,azimuth_deg\n");
    for (id, x, y, sig, b) in sensors {
        let _ = writeln!(s, "{id},{x},{y},{sig},{b}");
    }
    for k in 1..=100 {
        let p = (-500.0 + 10.0 * k as f64, 2000.0);
        let _ = writeln!(t, "{k},{},{}", p.0, p.1);
        for (i, (id, x, y, _, b)) in sensors.iter().enumerate() {
            let noise = 0.5 * ((k * 13 + i as i64 * 7) % 11 - 5) as f64 / 5.0;
            let _ = writeln!(m, "{k},{id},{}", azimuth_deg((*x, *y), p) + b + noise);
        }
    }
    let sp = write(dir.path(), "sensors.csv", s);
    let tp = write(dir.path(), "trajectory.csv", t);
    let mp = write(dir.path(), "measurements.csv", m);
    let a = util::passreg()
        .args(["crlb", "--format", "json", "--sensors"])
        .arg(&sp)
        .arg("--trajectory")
        .arg(&tp)
        .assert()
        .success();
    let v = json_of(&a);
    let c = v["condition_number"].as_f64().unwrap();
    assert!(c > 1e10, "{c:e}");
    let err = stderr_of(&a);
    assert!(
        util::warning_codes(&v).contains(&"poor_geometry".to_string()),
        "{err}"
    );
    assert!(err.contains("e10"), "the figure is named: {err}");
    assert_eq!(warning_lines(&err), warnings_of_crlb(&v));
    util::passreg()
        .args(["crlb", "--fail-on-warning", "--sensors"])
        .arg(&sp)
        .arg("--trajectory")
        .arg(&tp)
        .assert()
        .code(3);
    for method in ["ml", "mlr", "mmlr"] {
        let a = estimate(&sp, &mp, &["--method", method, "--format", "json"]);
        let out = a.get_output();
        let err = String::from_utf8_lossy(&out.stderr);
        match out.status.code() {
            Some(0) => {
                let v = util::json(&out.stdout);
                let w = warnings_of(&v);
                // No std of tens of degrees as if it were an answer.
                let codes = util::warning_codes(&v["diagnostics"]);
                assert!(
                    codes
                        .iter()
                        .any(|c| c == "poor_geometry" || c == "large_std"),
                    "{method}: {w:?}"
                );
                assert_eq!(warning_lines(&err), w);
            }
            Some(2) => assert!(
                err.contains("not observable") && err.contains("condition number"),
                "{err}"
            ),
            other => panic!("{method}: {other:?} {err}"),
        }
    }
}

fn warnings_of_crlb(v: &Value) -> Vec<String> {
    v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_owned())
        .collect()
}

/// A run that does not converge carries its termination and the warning; with
/// `--fail-on-warning` the report is complete and the exit status 3.
#[test]
fn not_converged_fails_on_warning_with_the_full_report() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let a = estimate(
        &s,
        &m,
        &[
            "--method",
            "mmlr",
            "--max-iterations",
            "2",
            "--format",
            "json",
            "--fail-on-warning",
        ],
    )
    .code(3);
    let v = json_of(&a);
    assert_eq!(v["diagnostics"]["termination"], "max_iterations");
    assert_eq!(v["sensors"].as_array().unwrap().len(), 3);
    let w = warnings_of(&v);
    assert_eq!(
        util::warning_codes(&v["diagnostics"])[0],
        "not_converged",
        "{w:?}"
    );
    assert!(w[0].contains("after 2 iterations"), "{w:?}");
    assert_eq!(warning_lines(&stderr_of(&a)), w);
    // Clean and converged: exit 0 even with the flag.
    estimate(&s, &m, &["--fail-on-warning"]).success();
}

/// `--robust` (any method): the same seven wild azimuths are left out, listed with weight 0,
/// the fit is plausible again, and the biases move back towards the clean estimate.
#[test]
fn robust_estimates_leave_the_wild_azimuths_out() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let mut clean = String::from("scan,sensor,azimuth_deg\n");
    let mut wild = clean.clone();
    for k in 1..=100 {
        for (i, (id, x, y, _, b)) in PAPER_SENSORS.iter().enumerate() {
            let noise = 0.3 * PAPER_SENSORS[i].3 * ((k * 37 + i as i64 * 11) % 17 - 8) as f64 / 8.0;
            let z = azimuth_deg((*x, *y), paper_point(k)) + b + noise;
            let w = if i == 1 && k % 14 == 0 { 25.0 } else { 0.0 };
            let _ = writeln!(clean, "{k},{id},{z}");
            let _ = writeln!(wild, "{k},{id},{}", z + w);
        }
    }
    let clean = write(dir.path(), "clean.csv", clean);
    let wild = write(dir.path(), "wild.csv", wild);
    for method in ["ml", "mlr", "mmlr"] {
        let reference =
            json_of(&estimate(&s, &clean, &["--method", method, "--format", "json"]).success());
        let plain =
            json_of(&estimate(&s, &wild, &["--method", method, "--format", "json"]).success());
        let a = estimate(
            &s,
            &wild,
            &["--method", method, "--format", "json", "--robust"],
        )
        .success();
        let v = json_of(&a);
        let d = &v["diagnostics"];
        assert_eq!(v["settings"]["robust"], true, "{method}");
        assert!(plain["settings"].get("robust").is_none(), "{method}");
        assert!(d["chi2_p_value"].as_f64().unwrap() > 1e-3, "{method}: {d}");
        let mut left_out: Vec<i64> = d["outliers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|o| o["weight"].as_f64() == Some(0.0))
            .map(|o| o["scan"].as_i64().unwrap())
            .collect();
        // A unit of three bearings is left out whole (each of its bearings is listed).
        left_out.sort_unstable();
        left_out.dedup();
        assert!(
            (1..=100)
                .filter(|k| k % 14 == 0)
                .all(|k| left_out.contains(&k)),
            "{method}: {left_out:?}"
        );
        assert!(left_out.len() <= 10, "{method}: {left_out:?}");
        let error = |r: &Value| {
            (0..3)
                .map(|i| {
                    let b = |v: &Value| v["sensors"][i]["bias_deg"].as_f64().unwrap();
                    (b(r) - b(&reference)).abs()
                })
                .fold(0.0, f64::max)
        };
        assert!(
            error(&v) < 0.25 * error(&plain),
            "{method}: robust {} plain {}",
            error(&v),
            error(&plain)
        );
    }
}

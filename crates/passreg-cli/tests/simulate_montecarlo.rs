//! Integration tests of `passreg simulate` and `passreg montecarlo` through the binary.

mod util;

use predicates::prelude::*;
use serde_json::Value;
use util::{passreg, scenario_file};

#[test]
fn simulate_writes_three_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new/sub");
    let assert = passreg()
        .args([
            "simulate",
            "--scenario",
            "paper",
            "--seed",
            "5",
            "--format",
            "json",
        ])
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let v: Value = serde_json::from_slice(&assert.get_output().stdout).unwrap();
    assert_eq!(v["measurements"], 300);
    assert_eq!(v["units"], 100);
    assert_eq!(v["sensors"][1]["id"], "B");
    assert_eq!(v["sensors"][1]["bias_deg"], 7.0);
    let sensors = std::fs::read_to_string(out.join("sensors.csv")).unwrap();
    assert!(
        sensors.starts_with("id,x,y,sigma_deg,bias_deg\n"),
        "{sensors}"
    );
    assert!(sensors.contains("A,300,-200,0.5,-4"), "{sensors}");
    let m = std::fs::read_to_string(out.join("measurements.csv")).unwrap();
    assert_eq!(m.lines().count(), 301);
    assert!(m.starts_with("scan,sensor,azimuth_deg\n"));
    let t = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_eq!(t.lines().count(), 101);
    assert!(t.lines().nth(100).unwrap().starts_with("100,"));
    // No temporary files are left behind.
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);

    // Same seed: the same files; another seed: other measurements.
    let again = dir.path().join("again");
    passreg()
        .args(["simulate", "--seed", "5", "--output-dir"])
        .arg(&again)
        .assert()
        .success()
        .stdout(predicate::str::contains("300 measurements"));
    assert_eq!(
        m,
        std::fs::read_to_string(again.join("measurements.csv")).unwrap()
    );
    let other = dir.path().join("other");
    passreg()
        .args(["simulate", "--seed", "6", "--output-dir"])
        .arg(&other)
        .assert()
        .success();
    assert_ne!(
        m,
        std::fs::read_to_string(other.join("measurements.csv")).unwrap()
    );
}

#[test]
fn simulated_files_estimate_back() {
    // The files written by simulate are read back by the library's readers.
    let dir = tempfile::tempdir().unwrap();
    passreg()
        .args(["simulate", "--scenario"])
        .arg(scenario_file("four_sensors.toml"))
        .arg("--output-dir")
        .arg(dir.path())
        .assert()
        .success();
    let sensors = passreg::io::read_sensors(&dir.path().join("sensors.csv")).unwrap();
    assert_eq!(sensors.len(), 4);
    assert_eq!(sensors[3].bias_rad, Some(3f64.to_radians()));
    let m = passreg::io::read_measurements(&dir.path().join("measurements.csv"), &sensors).unwrap();
    assert_eq!(m.targets().len(), 2);
    let t = passreg::io::read_trajectory(&dir.path().join("trajectory.csv")).unwrap();
    assert_eq!(t.len(), 180);
    // Identical to the library's simulation of run 0 of seed 1.
    let s = passreg::scenario::load_scenario("four_sensors").unwrap();
    let sim = passreg::simulation::simulate(&s, &mut passreg::simulation::run_rng(1, 0));
    assert_eq!(m.n_units(), sim.measurements.n_units());
    for (a, b) in m.azimuths_rad().iter().zip(sim.measurements.azimuths_rad()) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn bad_scenarios_exit_2_with_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(scenario_file("paper.toml"))
        .unwrap()
        .replace("sigma_deg = 0.5", "sigma_deg = -0.5");
    std::fs::write(&bad, &text).unwrap();
    let line = text.lines().position(|l| l.contains("-0.5")).unwrap() + 1;
    let out = dir.path().join("out");
    passreg()
        .args(["simulate", "--scenario"])
        .arg(&bad)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(format!(
            "bad.toml:{line}: sigma_deg must be > 0"
        )));
    assert!(!out.exists());
    std::fs::write(&bad, "[[sensors]]\nid = 'A'\nx = [1]\n").unwrap();
    passreg()
        .args(["montecarlo", "--runs", "2", "--scenario"])
        .arg(&bad)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.toml:3: x invalid type"));
    passreg()
        .args(["montecarlo", "--runs", "2", "--scenario", "nosuch"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("not a built-in scenario")
                .or(predicate::str::contains("neither a built-in")),
        );
}

fn montecarlo_json(threads: &str, extra: &[&str]) -> Value {
    let out = passreg()
        .env("RAYON_NUM_THREADS", threads)
        .args([
            "montecarlo",
            "--runs",
            "12",
            "--seed",
            "9",
            "--format",
            "json",
        ])
        .args(extra)
        .assert()
        .success();
    serde_json::from_slice(&out.get_output().stdout).unwrap()
}

#[test]
fn montecarlo_json_contract_and_determinism() {
    let mut one = montecarlo_json("1", &["--scan-step", "50"]);
    let mut two = montecarlo_json("2", &["--scan-step", "50"]);
    assert_eq!(one["runs"], 12);
    assert_eq!(one["seed"], 9);
    assert_eq!(one["timings"]["threads"], 1);
    assert_eq!(two["timings"]["threads"], 2);
    for m in ["ml", "mlr", "mmlr"] {
        let sensors = one["methods"][m]["sensors"].as_array().unwrap();
        assert_eq!(sensors.len(), 3);
        assert_eq!(sensors[0]["id"], "A");
        for key in ["mean_error_deg", "std_deg", "rmse_deg", "crlb_std_deg"] {
            assert!(sensors[2][key].is_number(), "{m} {key}");
        }
        assert!(one["timings"]["methods"][m]["mean_us"].is_number());
        let curve = one["methods"][m]["scan_curve"].as_array().unwrap();
        assert_eq!(curve.len(), 2);
        assert_eq!(curve[0]["scans"], 50);
        assert!(
            !one["methods"][m]["iteration_curve"]
                .as_array()
                .unwrap()
                .is_empty()
        );
    }
    // ML on the paper's scenario: near the bound (12 runs: loose).
    let a = &one["methods"]["ml"]["sensors"][0];
    assert!((a["crlb_std_deg"].as_f64().unwrap() - 0.1833).abs() < 1e-3);
    assert!(a["rmse_deg"].as_f64().unwrap() < 0.4);
    assert_eq!(one["methods"]["ml"]["convergence_rate"], 1.0);
    // Identical apart from the timings, on one thread and on two.
    one.as_object_mut().unwrap().remove("timings");
    two.as_object_mut().unwrap().remove("timings");
    assert_eq!(one, two);
}

/// `--robust`: stated in the settings, and the same numbers on one thread and on two.
#[test]
fn montecarlo_robust_is_stated_and_deterministic() {
    let plain = montecarlo_json("2", &["--methods", "ml"]);
    assert!(plain["settings"].get("robust").is_none());
    let mut one = montecarlo_json("1", &["--methods", "ml", "--robust"]);
    let mut two = montecarlo_json("2", &["--methods", "ml", "--robust"]);
    assert_eq!(one["settings"]["robust"], true);
    assert_eq!(one["methods"]["ml"]["convergence_rate"], 1.0);
    one.as_object_mut().unwrap().remove("timings");
    two.as_object_mut().unwrap().remove("timings");
    assert_eq!(one, two);
}

#[test]
fn montecarlo_text_table_and_method_selection() {
    passreg()
        .args([
            "montecarlo",
            "--runs",
            "4",
            "--methods",
            "mmlr,ml",
            "--scan-step",
            "0",
        ])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("mean_err")
                .and(predicate::str::contains("sqrtCRB"))
                .and(predicate::str::contains("mmlr   C"))
                .and(predicate::str::contains("ml     A"))
                .and(predicate::str::contains("mlr    ").not()),
        );
    let v = montecarlo_json(
        "2",
        &[
            "--methods",
            "mlr",
            "--scenario",
            "baseline_linger",
            "--scan-step",
            "0",
        ],
    );
    assert!(v["methods"]["mlr"].is_object());
    assert!(v["methods"].get("ml").is_none());
    assert_eq!(
        v["methods"]["mlr"]["scan_curve"].as_array().unwrap().len(),
        0
    );
    passreg()
        .args(["montecarlo", "--runs", "0"])
        .assert()
        .code(2);
    passreg()
        .args([
            "montecarlo",
            "--runs",
            "2",
            "--methods",
            "mlr",
            "--epsilon-deg=-1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("epsilon"));
}

#[test]
fn montecarlo_with_unobservable_biases_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let two = dir.path().join("two.toml");
    let text = std::fs::read_to_string(scenario_file("paper.toml")).unwrap();
    let cut = text.rfind("[[sensors]]").unwrap();
    let targets = text.rfind("[[targets]]").unwrap();
    std::fs::write(&two, format!("{}{}", &text[..cut], &text[targets..])).unwrap();
    passreg()
        .args(["montecarlo", "--runs", "3", "--scenario"])
        .arg(&two)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not observable"));
}

#[test]
fn montecarlo_writes_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mc.json");
    passreg()
        .args([
            "montecarlo",
            "--runs",
            "3",
            "--methods",
            "ml",
            "--format",
            "json",
            "--output",
        ])
        .arg(&file)
        .assert()
        .success()
        .stdout(predicate::str::is_empty());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["runs"], 3);
    assert_eq!(v["settings"]["methods"][0], "ml");
}

//! `passreg reproduce` through the real binary: files, summary.json fields, determinism
//! across thread counts.

mod util;

use std::path::Path;

use serde_json::Value;
use util::passreg;

const FIGURES: [&str; 6] = [
    "fig1_unregistered",
    "fig3_registered",
    "fig4a_mean_error",
    "fig4b_std_error",
    "fig5_convergence",
    "fig6_blind_spot_case",
];

fn reproduce(dir: &Path, threads: &str, runs: &str, seed: &str) -> Value {
    let out = passreg()
        .env("RAYON_NUM_THREADS", threads)
        .args(["reproduce", "--runs", runs, "--seed", seed, "--output-dir"])
        .arg(dir)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let stdout = String::from_utf8(out).unwrap();
    assert!(stdout.contains("| modified MLR | C |"), "{stdout}");
    assert!(stdout.contains("summary.json"), "{stdout}");
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn writes_all_files_with_the_required_fields() {
    let dir = tempfile::tempdir().unwrap();
    let v = reproduce(dir.path(), "2", "4", "11");
    for f in FIGURES {
        let png = std::fs::read(dir.path().join(format!("{f}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}.png");
        let svg = std::fs::read_to_string(dir.path().join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}.svg"
        );
    }
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains("| exact ML | A |"), "{md}");

    assert_eq!(v["runs"], 4);
    assert_eq!(v["seed"], 11);
    for m in ["ml", "mlr", "mmlr"] {
        let sensors = v["methods"][m]["sensors"].as_array().unwrap();
        let ids: Vec<&str> = sensors.iter().map(|s| s["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["A", "B", "C"], "{m}");
        for s in sensors {
            for key in ["mean_error_deg", "std_deg", "rmse_deg", "crlb_std_deg"] {
                let x = s[key].as_f64().unwrap_or_else(|| panic!("{m} {key}: {s}"));
                assert!(x.is_finite(), "{m} {key}");
            }
            // RMSE² = mean² + (n−1)/n std² for the same errors.
            let (mean, std, rmse) = (
                s["mean_error_deg"].as_f64().unwrap(),
                s["std_deg"].as_f64().unwrap(),
                s["rmse_deg"].as_f64().unwrap(),
            );
            let n = v["methods"][m]["estimates"].as_f64().unwrap();
            assert!((rmse * rmse - (mean * mean + (n - 1.0) / n * std * std)).abs() < 1e-9);
        }
    }
    // The reference √CRLB of math.md §8 over the full 100 scans.
    let crlb: Vec<f64> = v["methods"]["ml"]["sensors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["crlb_std_deg"].as_f64().unwrap())
        .collect();
    for (c, want) in crlb.iter().zip([0.1833, 0.1587, 0.2576]) {
        assert!((c - want).abs() < 5e-4, "√CRLB {c} vs {want}");
    }
    assert!(v["timings"]["total_s"].as_f64().unwrap() > 0.0);
    // The blind-spot case: the same methods on scenario baseline_linger.
    let hard = &v["blind_spot_case"];
    assert_eq!(hard["scenario"], "baseline_linger");
    for m in ["ml", "mlr", "mmlr"] {
        assert_eq!(hard["methods"][m]["sensors"].as_array().unwrap().len(), 3);
    }
    assert!(hard.get("timings").is_none());
}

#[test]
fn same_seed_gives_the_same_summary_on_one_and_two_threads() {
    let (d1, d2) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut a = reproduce(d1.path(), "1", "3", "5");
    let mut b = reproduce(d2.path(), "2", "3", "5");
    a.as_object_mut().unwrap().remove("timings");
    b.as_object_mut().unwrap().remove("timings");
    assert_eq!(a, b);
}

#[test]
fn too_few_runs_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    passreg()
        .args(["reproduce", "--runs", "1", "--output-dir"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--runs"));
}

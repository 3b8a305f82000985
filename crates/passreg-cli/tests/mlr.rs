//! `passreg estimate --method mlr|mmlr` through the real binary.

mod util;

use util::{biases, estimate, json_of as json, simulated_files};

#[test]
fn modified_mlr_json_reports_blind_spot_scans() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 3);
    let a = estimate(
        &s,
        &m,
        &[
            "--method",
            "mmlr",
            "--epsilon-deg",
            "0.0107",
            "--format",
            "json",
        ],
    )
    .success();
    let v = json(&a);
    assert_eq!(v["method"], "mmlr");
    assert_eq!(v["converged"], true);
    let it = v["iterations"].as_u64().unwrap();
    assert!((5..=60).contains(&it), "{it}");
    assert_eq!(v["scans_used"], 100);
    assert_eq!(v["measurements_used"], 300);
    for (b, t) in biases(&v).iter().zip([-4.0, 7.0, -7.0]) {
        assert!((b - t).abs() < 1.0, "{b} vs {t}");
    }
    let sub = v["substituted_scans"].as_array().unwrap();
    assert!(!sub.is_empty());
    assert!(sub.iter().all(|k| (1..=100).contains(&k.as_i64().unwrap())));
    assert!(v["skipped_scans"].as_array().is_some());
    for s in v["sensors"].as_array().unwrap() {
        assert!(s["std_deg"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn plain_mlr_substitutes_nothing_and_primary_changes_the_pair() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 4);
    let v = json(&estimate(&s, &m, &["--method", "mlr", "--format", "json"]).success());
    assert_eq!(v["method"], "mlr");
    assert_eq!(v["substituted_scans"].as_array().unwrap().len(), 0);
    assert_eq!(v["skipped_scans"].as_array().unwrap().len(), 0);
    let w = json(
        &estimate(
            &s,
            &m,
            &["--method", "mlr", "--primary", "A,C", "--format", "json"],
        )
        .success(),
    );
    assert_ne!(biases(&v), biases(&w));
    for (b, t) in biases(&w).iter().zip([-4.0, 7.0, -7.0]) {
        assert!((b - t).abs() < 1.5, "{b} vs {t}");
    }
}

#[test]
fn text_report_shows_blind_spot_counts() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "baseline_linger", 5);
    let a = estimate(&s, &m, &["--method", "mmlr"]).success();
    let out = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(out.contains("substituted"), "{out}");
    assert!(out.contains("skipped"), "{out}");
    assert!(
        out.contains("modified MLR") || out.contains("mmlr"),
        "{out}"
    );
}

#[test]
fn bad_mlr_flags_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 6);
    for (args, needle) in [
        (&["--method", "mlr", "--primary", "A,X"][..], "--primary"),
        (&["--method", "mmlr", "--primary", "B,B"], "--primary"),
        (&["--method", "mlr", "--epsilon-deg=-1"], "--epsilon-deg"),
        (
            &["--method", "mmlr", "--min-crossing-deg", "95"],
            "--min-crossing-deg",
        ),
        (
            &["--method", "mlr", "--max-iterations", "0"],
            "--max-iterations",
        ),
    ] {
        let a = estimate(&s, &m, args).code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(a.get_output().stdout.is_empty());
    }
    let a = estimate(&s, &m, &["--method", "mlr", "--primary", "A,X"]).code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("\"X\""), "{err}");
}

#[test]
fn not_converged_still_prints_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 7);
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
        ],
    )
    .success();
    let v = json(&a);
    assert_eq!(v["converged"], false);
    assert_eq!(v["iterations"], 2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        util::warning_codes(&v["diagnostics"]).contains(&"not_converged".to_string()),
        "{err}"
    );
}

#[test]
fn several_targets_list_scans_with_their_target() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = passreg::scenario::load_scenario("paper").unwrap();
    let s = dir.path().join("sensors.csv");
    passreg::io::write_sensors(std::fs::File::create(&s).unwrap(), &scenario.sensors).unwrap();
    // Two targets: the paper's trajectory (noise free) as "p", and a copy shifted east as "q".
    let mut csv = String::from("target,scan,sensor,azimuth_deg\n");
    for (label, shift) in [("p", 0.0), ("q", 40.0)] {
        for (k, x) in scenario.targets[0].positions.iter().enumerate() {
            let x = x + passreg::Point::new(shift, 0.0);
            for q in &scenario.sensors {
                let z = passreg::geometry::azimuth(&q.position, &x) + q.bias_rad.unwrap();
                csv.push_str(&format!("{label},{},{},{}\n", k + 1, q.id, z.to_degrees()));
            }
        }
    }
    let m = dir.path().join("measurements.csv");
    std::fs::write(&m, csv).unwrap();
    let v = json(
        &estimate(
            &s,
            &m,
            &[
                "--method",
                "mmlr",
                "--epsilon-deg",
                "1e-9",
                "--max-iterations",
                "1000",
                "--format",
                "json",
            ],
        )
        .success(),
    );
    assert_eq!(
        v["scans_used"].as_u64().unwrap() + v["skipped_scans"].as_array().unwrap().len() as u64,
        200
    );
    assert_eq!(v["converged"], true, "{v}");
    for (b, t) in biases(&v).iter().zip([-4.0, 7.0, -7.0]) {
        assert!((b - t).abs() < 1e-6, "{b} vs {t}");
    }
    let sub = v["substituted_scans"].as_array().unwrap();
    assert!(!sub.is_empty());
    for e in sub {
        let t = e["target"].as_str().unwrap();
        assert!(t == "p" || t == "q", "{e}");
        assert!(e["scan"].as_i64().is_some(), "{e}");
    }
}

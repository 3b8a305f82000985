//! `passreg plot` through the binary: the three figures of the user's own data, PNG and SVG,
//! decoded and checked for size and content; with and without `--estimate`.

mod util;

use util::{assert_figure, decode_png, passreg, stderr_of, stdout_of, write, write_paper};

const FIGURES: [(&str, (u32, u32), &str); 3] = [
    ("scene", (1000, 1000), "after registration"),
    ("residuals", (1500, 600), "sensor C"),
    ("residual_histogram", (1000, 700), "expected count per bin"),
];

#[test]
fn plots_the_users_data_with_an_estimate_made_first() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = util::simulated_files(dir.path(), "paper", 4);
    let out = dir.path().join("figures");
    let a = passreg()
        .args(["plot", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    let text = stdout_of(&a);
    for (name, min, needle) in FIGURES {
        let png = out.join(format!("{name}.png"));
        assert!(text.contains(&png.display().to_string()), "{text}");
        assert_figure(&png, min, needle);
    }
}

#[test]
fn plots_with_a_given_estimate_and_shows_the_registration() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let est = dir.path().join("est.json");
    passreg()
        .args([
            "estimate", "--method", "mmlr", "--format", "json", "--output",
        ])
        .arg(&est)
        .arg("--sensors")
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    let out = dir.path().join("figures");
    passreg()
        .args(["plot", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--estimate")
        .arg(&est)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    for (name, min, needle) in FIGURES {
        assert_figure(&out.join(format!("{name}.png")), min, needle);
    }
    let svg = std::fs::read_to_string(out.join("scene.svg")).unwrap();
    assert!(
        svg.contains("modified MLR"),
        "the scene names the estimate's method"
    );
    // Biases of zero leave the raw positions where they are: the two scenes differ.
    let zero = std::fs::read_to_string(&est)
        .unwrap()
        .replace("\"bias_deg\": -3.", "\"bias_deg\": 0.0, \"old\": -3.")
        .replace("\"bias_deg\": 7.", "\"bias_deg\": 0.0, \"old\": 7.")
        .replace("\"bias_deg\": -7.", "\"bias_deg\": 0.0, \"old\": -7.")
        .replace("\"bias_deg\": -4.", "\"bias_deg\": 0.0, \"old\": -4.")
        .replace("\"bias_deg\": 6.", "\"bias_deg\": 0.0, \"old\": 6.")
        .replace("\"bias_deg\": -6.", "\"bias_deg\": 0.0, \"old\": -6.");
    let zp = write(dir.path(), "zero.json", zero);
    let out0 = dir.path().join("zero");
    passreg()
        .args(["plot", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--estimate")
        .arg(&zp)
        .arg("--output-dir")
        .arg(&out0)
        .assert()
        .success();
    assert_ne!(
        decode_png(&out.join("scene.png")).pixels,
        decode_png(&out0.join("scene.png")).pixels
    );
    // A report that does not match the sensor file is bad input.
    let bad = write(
        dir.path(),
        "bad.json",
        r#"{"sensors": [{"id": "X", "bias_deg": 1}]}"#,
    );
    let a = passreg()
        .args(["plot", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--estimate")
        .arg(&bad)
        .arg("--output-dir")
        .arg(dir.path().join("bad"))
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("bad.json: sensor \"X\" is not in the sensor file"),
        "{}",
        stderr_of(&a)
    );
}

/// The reports written before the report types could be read back (tests/data/
/// before-deserialize/README.md).
fn old_report(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/before-deserialize")
        .join(name)
}

#[test]
fn reads_reports_written_before_the_report_types_were_deserialisable() {
    for name in ["mmlr.json", "ml.json", "async/cv.json"] {
        let text = std::fs::read_to_string(old_report(name)).unwrap();
        let report: passreg::report::EstimateReport =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        // Every field is read: written again, the report is the same JSON, with the codes
        // of its warnings added ("unclassified": the report predates the codes).
        let mut again = serde_json::to_value(&report).unwrap();
        let original: serde_json::Value = serde_json::from_str(&text).unwrap();
        let diagnostics = again["diagnostics"].as_object_mut().unwrap();
        let codes = diagnostics.remove("warning_codes").unwrap();
        let n = original["diagnostics"]["warnings"]
            .as_array()
            .unwrap()
            .len();
        assert_eq!(codes, serde_json::json!(vec!["unclassified"; n]), "{name}");
        assert_eq!(again, original, "{name}");
    }
    let dir = tempfile::tempdir().unwrap();
    for name in ["mmlr.json", "ml.json"] {
        let out = dir.path().join(name);
        let a = passreg()
            .args(["plot", "--sensors"])
            .arg(old_report("sensors.csv"))
            .arg("--measurements")
            .arg(old_report("measurements.csv"))
            .arg("--estimate")
            .arg(old_report(name))
            .arg("--output-dir")
            .arg(&out)
            .assert()
            .success();
        assert!(stdout_of(&a).contains("scene.png"));
        for (figure, min, needle) in FIGURES {
            assert_figure(&out.join(format!("{figure}.png")), min, needle);
        }
    }
    let svg = std::fs::read_to_string(dir.path().join("mmlr.json/scene.svg")).unwrap();
    assert!(svg.contains("modified MLR"), "the method is read");
}

/// `passreg plot` of `scenarios/async_four.toml` (timestamped rows, four targets) with
/// `args`: (exit code, standard output, standard error) and the output directory.
fn plot_async(dir: &std::path::Path, args: &[&str]) -> (i32, String, String, std::path::PathBuf) {
    let data = dir.join("data");
    passreg()
        .args([
            "simulate",
            "--scenario",
            &util::scenario_file("async_four.toml"),
        ])
        .arg("--output-dir")
        .arg(&data)
        .assert()
        .success();
    let out = dir.join("figures");
    let o = passreg()
        .args(["plot", "--sensors"])
        .arg(data.join("sensors.csv"))
        .arg("--measurements")
        .arg(data.join("measurements.csv"))
        .arg("--output-dir")
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

/// Issue 21, Deliver 2: timestamped data with a motion model: the tracks with their 1σ
/// bands, each target in its own colour, the residuals over time, the histogram.
#[test]
fn plots_timestamped_data_with_a_motion_model() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err, out) = plot_async(dir.path(), &["--motion", "cv"]);
    assert_eq!(code, 0, "{err}");
    assert_figure(&out.join("scene.png"), (1000, 1000), "track T1: 1σ band");
    let svg = std::fs::read_to_string(out.join("scene.svg")).unwrap();
    for t in ["T1", "T2", "T3", "T4"] {
        assert!(svg.contains(&format!("track {t} (motion model)")), "{t}");
    }
    // Four targets, four colours of the palette (blue, green, purple, red).
    for colour in ["#0072B2", "#009E73", "#CC79A7", "#D55E00"] {
        assert!(
            svg.to_uppercase().contains(colour),
            "{colour} missing from the scene"
        );
    }
    // Raw positions do not exist (one bearing per time): no empty legend entry for them.
    assert!(!svg.contains("before registration"));
    assert_figure(
        &out.join("residuals.png"),
        (1500, 600),
        "time since the first row (s)",
    );
    assert_figure(
        &out.join("residual_histogram.png"),
        (1000, 700),
        "variance dof / measurements",
    );
}

/// An empty figure is an error: timestamped rows with the biases of a given estimate form
/// units of one bearing each, nothing to draw; exit status 2 with the remedy named.
#[test]
fn an_empty_figure_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err, _) = plot_async(dir.path(), &["--motion", "cv"]);
    assert_eq!(code, 0, "{err}");
    let data = dir.path().join("data");
    let est = dir.path().join("est.json");
    passreg()
        .args(["estimate", "--motion", "cv", "--format", "json", "--output"])
        .arg(&est)
        .arg("--sensors")
        .arg(data.join("sensors.csv"))
        .arg("--measurements")
        .arg(data.join("measurements.csv"))
        .assert()
        .success();
    let out = dir.path().join("empty");
    let a = passreg()
        .args(["plot", "--sensors"])
        .arg(data.join("sensors.csv"))
        .arg("--measurements")
        .arg(data.join("measurements.csv"))
        .arg("--estimate")
        .arg(&est)
        .args(["--motion", "cv", "--robust"])
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .code(2);
    let err = stderr_of(&a);
    // The options of the estimate plot would make do not apply to a given one.
    for flag in ["--motion", "--robust"] {
        assert!(
            err.contains(&format!(
                "{flag} does not apply with --estimate (the report's biases are used); ignored"
            )),
            "{err}"
        );
    }
    assert!(err.contains("the scene would be empty"), "{err}");
    assert!(
        err.contains("plot without --estimate, with --motion or --time-tolerance"),
        "{err}"
    );
    assert!(!out.join("scene.png").exists());
}

/// Known tracks are marked in the scene; `--robust` and `--time-tolerance` are taken.
#[test]
fn plot_takes_known_tracks_robust_and_time_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err, _) = plot_async(dir.path(), &["--time-tolerance", "0.5", "--robust"]);
    assert_eq!(code, 0, "{err}");
    let data = dir.path().join("data");
    let truth = std::fs::read_to_string(data.join("trajectory.csv")).unwrap();
    let mut known = String::from("target,time,x,y\n");
    for l in truth.lines().skip(1).filter(|l| l.ends_with(",T1")) {
        let c: Vec<&str> = l.split(',').collect();
        known.push_str(&format!("T1,{},{},{}\n", c[0], c[1], c[2]));
    }
    let known = write(dir.path(), "known.csv", known);
    let out = dir.path().join("known");
    passreg()
        .args(["plot", "--motion", "cv", "--sensors"])
        .arg(data.join("sensors.csv"))
        .arg("--measurements")
        .arg(data.join("measurements.csv"))
        .arg("--known-tracks")
        .arg(&known)
        .arg("--output-dir")
        .arg(&out)
        .assert()
        .success();
    assert_figure(&out.join("scene.png"), (1000, 1000), "known track");
}

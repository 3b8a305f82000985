//! Motion models through the real binary (issue 11, math.md §11): `estimate --motion`,
//! its options, `--tracks`, `--known-tracks`, `crlb --motion`, `montecarlo --motion` and
//! `simulate --time-format`.

mod util;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use util::{
    PAPER_SENSORS, azimuth_deg, biases, estimate, json_of, passreg, scenario_file, stderr_of,
    stdout_of, write, write_paper,
};

/// `passreg simulate` of `scenarios/async_four.toml` into `dir` (seed 1).
fn async_four(dir: &Path, format: &str) -> (PathBuf, PathBuf, PathBuf) {
    passreg()
        .args(["simulate", "--seed", "1", "--scenario"])
        .arg(scenario_file("async_four.toml"))
        .arg("--output-dir")
        .arg(dir)
        .args(["--time-format", format])
        .assert()
        .success();
    (
        dir.join("sensors.csv"),
        dir.join("measurements.csv"),
        dir.join("trajectory.csv"),
    )
}

/// The JSON of `crlb --measurements` with the motion flags `motion` (sensors `s`,
/// trajectory `t`, measurements `m`).
fn measured_bound(s: &Path, t: &Path, m: &Path, motion: &[&str]) -> serde_json::Value {
    json_of(
        &passreg()
            .args(["crlb", "--format", "json"])
            .args(motion)
            .arg("--sensors")
            .arg(s)
            .arg("--trajectory")
            .arg(t)
            .arg("--measurements")
            .arg(m)
            .assert()
            .success(),
    )
}

#[test]
fn simulate_writes_times_in_the_format_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let (_, m, t) = async_four(dir.path(), "iso");
    let m = std::fs::read_to_string(m).unwrap();
    let t = std::fs::read_to_string(t).unwrap();
    assert!(
        m.starts_with("time,sensor,azimuth_deg,target\n2026-12-15T"),
        "{}",
        &m[..80]
    );
    assert!(
        m.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .ends_with('Z')
    );
    assert!(
        t.starts_with("time,x,y,target\n2026-12-15T"),
        "{}",
        &t[..80]
    );
    let (_, m, _) = async_four(dir.path(), "seconds");
    let m = std::fs::read_to_string(m).unwrap();
    let first: f64 = m
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((1.79e9..1.8e9).contains(&first), "{first}");
    // A scenario of scans keeps its scans, with a warning.
    let a = passreg()
        .args(["simulate", "--time-format", "iso", "--output-dir"])
        .arg(dir.path().join("paper"))
        .assert()
        .success();
    assert!(stderr_of(&a).contains("--time-format applies to scenarios in continuous time"));
    let m = std::fs::read_to_string(dir.path().join("paper/measurements.csv")).unwrap();
    assert!(m.starts_with("scan,"));
}

#[test]
fn cv_with_clock_offsets_on_asynchronous_sensors() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, _) = async_four(dir.path(), "iso");
    // The per-unit model has nothing to work on (no time seen by three sensors).
    estimate(&s, &m, &[]).code(2);
    let a = estimate(
        &s,
        &m,
        &[
            "--format",
            "json",
            "--motion",
            "cv",
            "--estimate-time-offsets",
        ],
    )
    .success();
    let v = json_of(&a);
    assert_eq!(v["converged"], true);
    let motion = &v["settings"]["motion"];
    assert_eq!(motion["model"], "cv");
    assert_eq!(motion["estimate_time_offsets"], true);
    assert_eq!(motion["time_reference"], "A");
    assert!(motion.get("scan_period_s").is_none() && motion.get("process_noise").is_none());
    let truth_offset = [0.0, 2.0, -3.0, 4.5];
    let truth_bias = [-4.0, 7.0, -7.0, 3.0];
    for (i, s) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let o = s["time_offset_s"].as_f64().unwrap();
        let so = s["time_offset_std_s"].as_f64().unwrap();
        if i == 0 {
            assert_eq!((o, so), (0.0, 0.0));
        } else {
            assert!(so > 0.0 && (o - truth_offset[i]).abs() < 4.0 * so, "{s}");
        }
        let b = s["bias_deg"].as_f64().unwrap();
        let sb = s["std_deg"].as_f64().unwrap();
        assert!((b - truth_bias[i]).abs() < 4.0 * sb, "{s}");
    }
    // dof = measurements − 4 per target − biases − offsets.
    let d = &v["diagnostics"];
    let used = v["measurements_used"].as_i64().unwrap();
    assert_eq!(d["dof"].as_i64().unwrap(), used - 16 - 4 - 3);
    let p = d["chi2_p_value"].as_f64().unwrap();
    assert!(p > 1e-3, "{d}");
    assert!(d["per_sensor"][2]["measurements_used"].as_i64().unwrap() > 0);
    // Another reference sensor: B's offset is 0, A's the negative of B's above.
    let w = json_of(
        &estimate(
            &s,
            &m,
            &[
                "--format",
                "json",
                "--motion",
                "cv",
                "--estimate-time-offsets",
                "--time-reference",
                "B",
            ],
        )
        .success(),
    );
    assert_eq!(w["sensors"][1]["time_offset_s"], 0.0);
    let a_off = w["sensors"][0]["time_offset_s"].as_f64().unwrap();
    let b_off = v["sensors"][1]["time_offset_s"].as_f64().unwrap();
    assert!((a_off + b_off).abs() < 1e-6, "{a_off} {b_off}");
    // Text shows the offsets.
    let text =
        stdout_of(&estimate(&s, &m, &["--motion", "cv", "--estimate-time-offsets"]).success());
    assert!(
        text.contains("time_offset_s") && text.contains("motion cv"),
        "{text}"
    );
}

/// Issue 20, Deliver 2: `--estimate-time-offsets` with `ncv` (math.md §11, "Clock offsets
/// with NCV") on `async_four`: converged, offsets and biases within 4 std of the truth, no
/// clock warning; its tracks lie on the true trajectory at the rows' stamped times on the
/// reference clock. The stds are those of `crlb --motion ncv --estimate-time-offsets
/// --measurements` at the truth: the biases' within 20 %, the offsets' within 40 % (the
/// estimate's offsets' std is an observed information, which varies from run to run).
#[test]
fn ncv_with_clock_offsets_on_asynchronous_sensors() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, t) = async_four(dir.path(), "seconds");
    let motion = [
        "--motion",
        "ncv",
        "--process-noise",
        "1",
        "--estimate-time-offsets",
    ];
    let tracks = dir.path().join("tracks.csv");
    let tracks_arg = tracks.to_str().unwrap();
    let v = json_of(
        &estimate(
            &s,
            &m,
            &[
                &["--format", "json", "--tracks", tracks_arg][..],
                &motion[..],
            ]
            .concat(),
        )
        .success(),
    );
    assert_eq!(v["converged"], true, "{}", v["diagnostics"]["warnings"]);
    // Each track row is at its unit's stamped time on the reference clock (A's, the true
    // one here): within 3 std of the true trajectory there in at least 99 % of the rows.
    let read = |p: &Path| -> Vec<Vec<String>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect()
    };
    let truth = read(&t); // time,x,y,target
    let (mut rows, mut near) = (0, 0);
    for r in read(&tracks) {
        // target,time,x,y,vx,vy,std_x,std_y,...
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        let mut path: Vec<(f64, f64, f64)> = truth
            .iter()
            .filter(|p| p[3] == r[0])
            .map(|p| {
                (
                    p[0].parse().unwrap(),
                    p[1].parse().unwrap(),
                    p[2].parse().unwrap(),
                )
            })
            .collect();
        path.sort_by(|a, b| a.0.total_cmp(&b.0));
        let k = path.partition_point(|p| p.0 <= f(1));
        if k == 0 || k == path.len() {
            continue;
        }
        let (a, b) = (path[k - 1], path[k]);
        let w = (f(1) - a.0) / (b.0 - a.0);
        let (x, y) = (a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2));
        rows += 1;
        near += usize::from((f(2) - x).abs() < 3.0 * f(6) && (f(3) - y).abs() < 3.0 * f(7));
    }
    assert!(
        rows > 4000 && near as f64 >= 0.99 * rows as f64,
        "{near} of {rows}"
    );
    let codes = v["diagnostics"]["warning_codes"].to_string();
    assert!(!codes.contains("clock_offset"), "{codes}");
    let bound = measured_bound(&s, &t, &m, &motion);
    let truth_offset = [0.0, 2.0, -3.0, 4.5];
    let truth_bias = [-4.0, 7.0, -7.0, 3.0];
    for (i, sv) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let (b, sb) = (
            sv["bias_deg"].as_f64().unwrap(),
            sv["std_deg"].as_f64().unwrap(),
        );
        assert!((b - truth_bias[i]).abs() < 4.0 * sb, "{sv}");
        let cb = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!(
            (0.8..1.2).contains(&(sb / cb)),
            "sensor {i}: std {sb} vs bound {cb}"
        );
        let (o, so) = (
            sv["time_offset_s"].as_f64().unwrap(),
            sv["time_offset_std_s"].as_f64().unwrap(),
        );
        if i == 0 {
            assert_eq!((o, so), (0.0, 0.0));
            continue;
        }
        assert!((o - truth_offset[i]).abs() < 4.0 * so, "{sv}");
        let co = bound["sensors"][i]["time_offset_crlb_std_s"]
            .as_f64()
            .unwrap();
        assert!(
            (0.6..1.4).contains(&(so / co)),
            "sensor {i}: offset std {so} vs bound {co}"
        );
    }
}

/// Issue 20, seen 2: `async_four` (clock offsets +2, −3, +4.5 s) estimated with `cv` or
/// `ncv` and no offsets used to be a confident wrong answer. The score test of each clock
/// (math.md §11) now names every offset sensor, its size and the flag; with
/// `--estimate-time-offsets` it is quiet.
#[test]
fn a_clock_offset_left_out_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, _) = async_four(dir.path(), "seconds");
    let run = |extra: &[&str]| {
        let mut args = vec!["--format", "json"];
        args.extend_from_slice(extra);
        json_of(&estimate(&s, &m, &args).success())
    };
    for (model, flag) in [
        (
            &["--motion", "cv"][..],
            "estimate it with --estimate-time-offsets",
        ),
        (
            &["--motion", "ncv", "--process-noise", "1"][..],
            "ncv's tracks absorb part of an offset, so it may be larger; estimate it with --estimate-time-offsets",
        ),
    ] {
        let v = run(model);
        let d = &v["diagnostics"];
        let codes: Vec<&str> = d["warning_codes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert_eq!(
            codes.iter().filter(|c| **c == "clock_offset").count(),
            3,
            "{model:?}: {codes:?}"
        );
        let warnings: Vec<&str> = d["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        for (id, offset) in [("B", 2.0), ("C", -3.0), ("D", 4.5)] {
            let w = warnings
                .iter()
                .find(|w| w.starts_with(&format!("the clock of sensor {id} seems offset from A's")))
                .unwrap_or_else(|| panic!("{model:?}: {warnings:?}"));
            assert!(w.contains(flag) && !w.contains("  "), "{w}");
            // "about +2.03 s (± 0.18 s; …": the size, roughly the truth with CV; with
            // NCV, whose states absorb part of an offset, its sign and a part of it.
            println!("{w}");
            let size: f64 = w
                .split("about ")
                .nth(1)
                .unwrap()
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            if model[1] == "cv" {
                assert!((size - offset).abs() < 0.3 * offset.abs(), "{w}");
            } else {
                assert!(
                    size * offset > 0.0 && size.abs() < 1.2 * offset.abs(),
                    "{w}"
                );
            }
        }
    }
    let v = run(&["--motion", "cv", "--estimate-time-offsets"]);
    assert_eq!(
        v["diagnostics"]["warning_codes"],
        serde_json::json!([]),
        "{v}"
    );
}

#[test]
fn tracks_are_written_per_target_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, _) = async_four(dir.path(), "seconds");
    let tracks = dir.path().join("tracks.csv");
    let a = estimate(
        &s,
        &m,
        &[
            "--format",
            "json",
            "--motion",
            "ncv",
            "--process-noise",
            "0.001",
            "--tracks",
            tracks.to_str().unwrap(),
        ],
    )
    .success();
    let v = json_of(&a);
    assert_eq!(v["settings"]["motion"]["model"], "ncv");
    assert_eq!(v["settings"]["motion"]["process_noise"], 0.001);
    let text = std::fs::read_to_string(&tracks).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "target,time,x,y,vx,vy,std_x,std_y,std_vx,std_vy"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, v["units_used"].as_u64().unwrap());
    // Straight targets at 0.25–0.5 km/s: every smoothed speed is near that, every std > 0.
    for r in &rows {
        let f = |k: usize| r[k].parse::<f64>().unwrap();
        let speed = f(4).hypot(f(5));
        assert!((0.1..0.7).contains(&speed), "{r:?}");
        assert!((6..10).all(|k| f(k) > 0.0), "{r:?}");
        assert!(r[1].parse::<f64>().unwrap() > 1.7e9, "{r:?}");
    }
    assert!(rows.iter().any(|r| r[0] == "T4"));
    // --registered: every row with its residual at the tracks, named by its time.
    let reg = dir.path().join("registered.csv");
    estimate(
        &s,
        &m,
        &["--motion", "cv", "--registered", reg.to_str().unwrap()],
    )
    .success();
    let reg = std::fs::read_to_string(&reg).unwrap();
    assert!(
        reg.starts_with("target,time,sensor,azimuth_deg,"),
        "{}",
        &reg[..80]
    );
    let body: Vec<&str> = reg.lines().skip(1).collect();
    assert_eq!(body.len() as u64, v["measurements_used"].as_u64().unwrap());
    for l in &body {
        // target,time,sensor,azimuth_deg,azimuth_registered_deg,residual_deg,
        // normalized_residual,used,note
        let f: Vec<&str> = l.split(',').collect();
        assert!(
            f[5].parse::<f64>().unwrap().abs() < 10.0 && f[7] == "true",
            "{l}"
        );
    }
    // `-`: the tracks on standard output, the report on standard error.
    let a = estimate(&s, &m, &["--motion", "cv", "--tracks", "-"]).success();
    assert!(stdout_of(&a).starts_with("target,time,x,y,vx,vy,"));
    assert!(stderr_of(&a).contains("method ml"));
    let a = estimate(
        &s,
        &m,
        &["--motion", "cv", "--tracks", "-", "--registered", "-"],
    )
    .code(2);
    assert!(
        stderr_of(&a).contains("at most one output"),
        "{}",
        stderr_of(&a)
    );
    // No motion model, no tracks.
    let [ps, pm, _] = write_paper(dir.path(), true, |_, _| true);
    let a = estimate(&ps, &pm, &["--tracks", "-"]).code(2);
    assert!(stderr_of(&a).contains("--tracks needs a motion model"));
}

/// Issue 20, Deliver 6: `--robust` and `--estimate-sigma` with a motion model. On
/// `async_four` with every 50th azimuth moved by 137°, the robust CV estimate with clock
/// offsets leaves out every moved row (listed as outliers of weight 0, their residuals at
/// the track) and its biases stay within 4 σ of the truth; the noise estimate reads the
/// rows' leverages (math.md §11) and finds sensor B twice as noisy as a sensor file that
/// halves its σ says.
#[test]
fn robust_and_the_noise_estimate_with_a_motion_model() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, _) = async_four(dir.path(), "iso");
    let text = std::fs::read_to_string(&m).unwrap();
    let mut wild = 0;
    let mut out = String::new();
    for (k, line) in text.lines().enumerate() {
        let mut f: Vec<String> = line.split(',').map(str::to_owned).collect();
        if k > 0 && k % 50 == 0 {
            let z: f64 = f[2].parse().unwrap();
            f[2] = format!("{}", (z + 137.0 + 180.0).rem_euclid(360.0) - 180.0);
            wild += 1;
        }
        writeln!(out, "{}", f.join(",")).unwrap();
    }
    let w = write(dir.path(), "wild.csv", &out);
    let args = [
        "--format",
        "json",
        "--motion",
        "cv",
        "--estimate-time-offsets",
        "--robust",
        "--estimate-sigma",
    ];
    let v = json_of(&estimate(&s, &w, &args).success());
    assert_eq!(v["converged"], true, "{v}");
    let truth_bias = [-4.0, 7.0, -7.0, 3.0];
    let truth_sigma = [0.5, 1.0, 1.0, 0.8];
    for (i, s) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let b = s["bias_deg"].as_f64().unwrap();
        let sb = s["std_deg"].as_f64().unwrap();
        assert!((b - truth_bias[i]).abs() < 4.0 * sb, "{s}");
        let est = s["sigma_deg_estimated"].as_f64().unwrap();
        assert!((est / truth_sigma[i] - 1.0).abs() < 0.1, "{s}");
    }
    let d = &v["diagnostics"];
    let left_out: Vec<&serde_json::Value> = d["outliers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["weight"] == 0.0)
        .collect();
    let far = left_out
        .iter()
        .filter(|o| o["residual_deg"].as_f64().unwrap().abs() > 100.0)
        .count();
    assert_eq!(far, wild, "{d}");
    assert!(
        left_out.len() <= wild + wild / 5,
        "{} of {wild}",
        left_out.len()
    );
    assert!(d["per_sensor"][0]["residual_dof"].as_f64().unwrap() > 0.0);
    // Without --robust the moved rows wreck the fit.
    let plain = json_of(&estimate(&s, &w, &args[..5]).success());
    let codes = plain["diagnostics"]["warning_codes"].to_string();
    assert!(codes.contains("chi2_high"), "{codes}");
    // A sensor file that halves B's σ: the noise estimate finds B's true one.
    let sensors = std::fs::read_to_string(&s)
        .unwrap()
        .replace("B,100,0,1,", "B,100,0,0.5,");
    let halved = write(dir.path(), "halved.csv", &sensors);
    let v = json_of(
        &estimate(
            &halved,
            &m,
            &args[..5]
                .iter()
                .chain(&["--estimate-sigma"])
                .copied()
                .collect::<Vec<_>>(),
        )
        .success(),
    );
    let b = v["sensors"][1]["sigma_deg_estimated"].as_f64().unwrap();
    assert!((b - 1.0).abs() < 0.05, "{b}");
    let codes = v["diagnostics"]["warning_codes"].to_string();
    assert!(codes.contains("sigma_scale"), "{codes}");
}

#[test]
fn options_that_do_not_apply_are_errors_or_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let err = |extra: &[&str], needle: &str| {
        let a = estimate(&s, &m, extra).code(2);
        let e = stderr_of(&a);
        assert!(e.contains(needle), "{extra:?}: {needle:?} not in {e}");
        assert!(!e.contains("panicked"));
    };
    err(&["--motion", "ncv"], "--motion ncv needs --process-noise");
    err(
        &["--motion", "ncv", "--process-noise", "0"],
        "invalid parameter --process-noise",
    );
    err(
        &["--motion", "cv", "--scan-period", "0"],
        "invalid parameter --scan-period",
    );
    err(&["--estimate-time-offsets"], "--estimate-time-offsets");
    err(&["--motion", "cv", "--method", "mmlr"], "--method ml only");
    err(&["--motion", "cv", "--positions", "p.csv"], "use --tracks");
    err(
        &[
            "--motion",
            "cv",
            "--estimate-time-offsets",
            "--time-reference",
            "Z",
        ],
        "time-reference",
    );
    let warned = |extra: &[&str], needle: &str| {
        let mut args = vec!["--format", "json"];
        args.extend_from_slice(extra);
        let a = estimate(&s, &m, &args).success();
        let v = json_of(&a);
        let w: Vec<String> = v["diagnostics"]["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_owned())
            .collect();
        assert!(
            w.iter().any(|x| x.contains(needle)),
            "{needle:?} not in {w:?}"
        );
        assert!(stderr_of(&a).contains(needle));
        v
    };
    warned(
        &["--motion", "cv", "--process-noise", "2"],
        "--process-noise applies to --motion ncv only",
    );
    warned(
        &["--scan-period", "2"],
        "--scan-period applies with a motion model",
    );
    warned(
        &["--time-reference", "B"],
        "--time-reference applies with --estimate-time-offsets",
    );
    warned(
        &["--method", "mlr", "--process-noise", "2"],
        "--process-noise does not apply to --method mlr",
    );
    // Tracks of scan data: the time is scan · scan period.
    let a = estimate(
        &s,
        &m,
        &["--motion", "cv", "--scan-period", "0.5", "--tracks", "-"],
    )
    .success();
    let out = stdout_of(&a);
    let second = out.lines().nth(1).unwrap();
    assert!(second.starts_with(",0.5,"), "{second}");
    // --scan-period is used: 2 s per scan halves the velocities, the biases stay.
    let one = json_of(
        &estimate(
            &s,
            &m,
            &[
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
            ],
        )
        .success(),
    );
    assert_eq!(one["settings"]["motion"]["scan_period_s"], 1.0);
    let two = json_of(
        &estimate(
            &s,
            &m,
            &[
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "0.125",
                "--scan-period",
                "2",
            ],
        )
        .success(),
    );
    // q·P³ is what the scan-time prior sees: q = 1 at P = 1 equals q = 1/8 at P = 2.
    for (a, b) in biases(&one).iter().zip(biases(&two)) {
        assert!((a - b).abs() < 1e-7, "{a} {b}");
    }
}

#[test]
fn motion_none_is_todays_estimator() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |k, i| !(k % 7 == 0 && i == 1));
    let strip = |mut v: serde_json::Value| {
        v["timings"] = serde_json::Value::Null;
        v
    };
    let plain = strip(json_of(&estimate(&s, &m, &["--format", "json"]).success()));
    let none = strip(json_of(
        &estimate(&s, &m, &["--format", "json", "--motion", "none"]).success(),
    ));
    assert_eq!(plain, none);
    assert!(plain["settings"].get("motion").is_none());
    assert!(plain["sensors"][0].get("time_offset_s").is_none());
}

#[test]
fn ncv_on_the_papers_scans_is_within_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = util::simulated_files(dir.path(), "paper", 3);
    let v = json_of(
        &estimate(
            &s,
            &m,
            &[
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
            ],
        )
        .success(),
    );
    assert_eq!(v["converged"], true);
    let truth = [-4.0, 7.0, -7.0];
    for (i, sv) in v["sensors"].as_array().unwrap().iter().enumerate() {
        let (b, sd) = (
            sv["bias_deg"].as_f64().unwrap(),
            sv["std_deg"].as_f64().unwrap(),
        );
        assert!((b - truth[i]).abs() < 4.0 * sd, "{sv}");
        // The reported std is near the NCV bound (0.183, 0.157, 0.254).
        let bound = [0.1830, 0.1570, 0.2536][i];
        assert!((sd / bound - 1.0).abs() < 0.2, "{sd} vs {bound}");
    }
    // NCV reports the posterior cost: dof counts 4 per target.
    let d = &v["diagnostics"];
    assert_eq!(d["dof"], 300 - 4 - 3);
}

/// A process noise far larger than the paper's straight target needs leaves NCV's χ² (its
/// prior's terms included) far below its degrees of freedom: the `chi2_low` warning names
/// the process noise beside σ and radians; CV on the same files gives no such warning.
#[test]
fn a_process_noise_too_large_is_named_by_the_low_chi2() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = util::simulated_files(dir.path(), "paper", 3);
    let run = |args: &[&str]| {
        let mut all = vec!["--format", "json"];
        all.extend_from_slice(args);
        json_of(&estimate(&s, &m, &all).success())
    };
    // The warnings with their codes (JSON: diagnostics.warnings, diagnostics.warning_codes).
    let chi2_low = |v: &serde_json::Value| -> Vec<String> {
        let d = &v["diagnostics"];
        d["warning_codes"]
            .as_array()
            .unwrap()
            .iter()
            .zip(d["warnings"].as_array().unwrap())
            .filter(|(c, _)| *c == "chi2_low")
            .map(|(_, w)| w.as_str().unwrap().to_owned())
            .collect()
    };
    let low = chi2_low(&run(&["--motion", "ncv", "--process-noise", "100"]));
    assert_eq!(low.len(), 1, "{low:?}");
    assert!(
        low[0].contains(
            "the process noise larger than the targets need (see --process-noise; targets \
             that fly straight: --motion cv)"
        ),
        "{}",
        low[0]
    );
    assert!(chi2_low(&run(&["--motion", "cv"])).is_empty());
}

#[test]
fn a_known_track_registers_a_single_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let s = write(
        dir.path(),
        "s.csv",
        "id,x,y,sigma_deg,bias_deg\nA,300,-200,0.5,-4\n",
    );
    let (x, y) = (PAPER_SENSORS[0].1, PAPER_SENSORS[0].2);
    let mut known = String::from("target,time,x,y\n");
    let mut known_std = String::from("target,time,x,y,std_x,std_y\n");
    let mut meas = String::from("time,sensor,azimuth_deg,target\n");
    for k in 0..=40 {
        let p = (100.0 + 2.0 * k as f64, 50.0 - 3.0 * k as f64);
        let t = format!("2026-12-15T10:00:{k:02}Z");
        let _ = writeln!(known, "cal,{t},{},{}", p.0, p.1);
        let _ = writeln!(known_std, "cal,{t},{},{},0.01,0.01", p.0, p.1);
        if k % 2 == 1 {
            let _ = writeln!(meas, "{t},A,{},cal", azimuth_deg((x, y), p) - 4.0);
        }
    }
    let m = write(dir.path(), "m.csv", meas);
    let kt = write(dir.path(), "known.csv", known);
    let ks = write(dir.path(), "known_std.csv", known_std);
    let v = json_of(
        &estimate(
            &s,
            &m,
            &["--format", "json", "--known-tracks", kt.to_str().unwrap()],
        )
        .success(),
    );
    assert!(
        (v["sensors"][0]["bias_deg"].as_f64().unwrap() + 4.0).abs() < 1e-9,
        "{v}"
    );
    assert_eq!(v["settings"]["motion"]["known_targets"], 1);
    assert_eq!(v["settings"]["motion"]["model"], "none");
    let w = json_of(
        &estimate(
            &s,
            &m,
            &["--format", "json", "--known-tracks", ks.to_str().unwrap()],
        )
        .success(),
    );
    let b = w["sensors"][0]["bias_deg"].as_f64().unwrap();
    let sd = w["sensors"][0]["std_deg"].as_f64().unwrap();
    assert!(
        (b + 4.0).abs() < 1e-6 && sd > v["sensors"][0]["std_deg"].as_f64().unwrap(),
        "{w}"
    );
    // Bad known tracks: errors naming file, line and field.
    let bad = write(
        dir.path(),
        "bad.csv",
        "target,time,x,y,std_x,std_y\ncal,2026-12-15T10:00:00Z,1,2,0,1\n",
    );
    let a = estimate(&s, &m, &["--known-tracks", bad.to_str().unwrap()]).code(2);
    assert!(
        stderr_of(&a).contains("bad.csv:2: std_x"),
        "{}",
        stderr_of(&a)
    );
    let bad = write(
        dir.path(),
        "bad2.csv",
        "target,time,x,y,std_x\ncal,1,1,2,1\n",
    );
    let a = estimate(&s, &m, &["--known-tracks", bad.to_str().unwrap()]).code(2);
    assert!(
        stderr_of(&a).contains("std_x is a column but std_y is not"),
        "{}",
        stderr_of(&a)
    );
}

#[test]
fn crlb_with_a_motion_model() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, t] = write_paper(dir.path(), false, |_, _| true);
    let v = json_of(
        &passreg()
            .args([
                "crlb",
                "--format",
                "json",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
                "--sensors",
            ])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t)
            .assert()
            .success(),
    );
    // math.md §9's independent reference values.
    for (i, w) in [0.1830, 0.1570, 0.2536].iter().enumerate() {
        let got = v["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!((got - w).abs() < 5e-5, "{got} vs {w}");
    }
    assert!(v["condition_number"].as_f64().unwrap() > 1.0);
    let a = passreg()
        .args(["crlb", "--motion", "ncv", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t)
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--process-noise"));
    // Asynchronous trajectory with times: the offsets' bound (0 for the reference).
    let (s, _, t) = async_four(dir.path(), "iso");
    let v = json_of(
        &passreg()
            .args([
                "crlb",
                "--format",
                "json",
                "--motion",
                "cv",
                "--estimate-time-offsets",
                "--sensors",
            ])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t)
            .assert()
            .success(),
    );
    assert_eq!(v["sensors"][0]["time_offset_crlb_std_s"], 0.0);
    for i in 1..4 {
        let o = v["sensors"][i]["time_offset_crlb_std_s"].as_f64().unwrap();
        assert!(o > 0.0 && o < 1.0, "{o}");
    }
}

#[test]
fn montecarlo_with_a_motion_model() {
    let v = json_of(
        &passreg()
            .args([
                "montecarlo",
                "--format",
                "json",
                "--runs",
                "4",
                "--methods",
                "ml",
                "--motion",
                "ncv",
                "--process-noise",
                "1",
            ])
            .assert()
            .success(),
    );
    assert_eq!(v["settings"]["motion"]["model"], "ncv");
    for (i, w) in [0.1830, 0.1570, 0.2536].iter().enumerate() {
        let got = v["crlb"]["std_deg"][i].as_f64().unwrap();
        assert!((got - w).abs() < 5e-5, "{got} vs {w}");
    }
    assert_eq!(v["methods"]["ml"]["estimates"], 4);
    let a = passreg()
        .args([
            "montecarlo",
            "--runs",
            "2",
            "--motion",
            "ncv",
            "--process-noise",
            "1",
        ])
        .assert()
        .success();
    assert!(stderr_of(&a).contains("--motion ncv applies to ml only"));
}

/// `crlb --motion cv --measurements` on asynchronous times: the bound of the pairs
/// measured, which a noise-free CV estimate's reported standard deviations reproduce
/// (its covariance is the same expression at an estimate that is the truth).
#[test]
fn crlb_of_the_measured_times_matches_a_noise_free_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), true, |_, _| true);
    let mut traj = String::from("time,x,y\n");
    let mut meas = String::from("time,sensor,azimuth_deg\n");
    for k in 1..=50 {
        for (i, (id, x, y, _, b)) in PAPER_SENSORS.iter().enumerate() {
            let t = k as f64 + 0.3 * i as f64;
            let p = (130.0 + 0.5 * t, 30.0 - 5.0 * t);
            let stamp = format!("{:.1}", 1_765_000_000.0 + t);
            let _ = writeln!(traj, "{stamp},{},{}", p.0, p.1);
            let _ = writeln!(meas, "{stamp},{id},{}", azimuth_deg((*x, *y), p) + b);
        }
    }
    let t = write(dir.path(), "t.csv", traj);
    let m = write(dir.path(), "m.csv", meas);
    let crlb = |extra: &[&str]| {
        json_of(
            &passreg()
                .args(["crlb", "--format", "json", "--motion", "cv", "--sensors"])
                .arg(&s)
                .arg("--trajectory")
                .arg(&t)
                .args(extra)
                .assert()
                .success(),
        )
    };
    let measured = crlb(&["--measurements", m.to_str().unwrap()]);
    let every = crlb(&[]);
    let e = json_of(&estimate(&s, &m, &["--format", "json", "--motion", "cv"]).success());
    for i in 0..3 {
        let b = measured["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        let all = every["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        let sd = e["sensors"][i]["std_deg"].as_f64().unwrap();
        assert!((sd - b).abs() < 1e-6 * b, "{sd} vs {b}");
        // Every sensor at every time: three times the rows, a tighter bound.
        assert!(all < 0.8 * b, "{all} vs {b}");
        let truth = PAPER_SENSORS[i].4;
        assert!((e["sensors"][i]["bias_deg"].as_f64().unwrap() - truth).abs() < 1e-8);
    }
    assert_eq!(measured["units"], 150);
}

/// Issue 20's case 3: on asynchronous sensors with clock offsets the measurements' times are
/// each sensor's clock and the trajectory's true time. With the sensors' offsets (the
/// `clock_offset_s` column `simulate` writes) `crlb --measurements` maps them and gives the
/// bound the estimate's standard deviations show (within 5 %); without the column the
/// error says what is missing.
#[test]
fn crlb_with_clock_offsets_maps_measured_times_to_true_times() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, t) = async_four(dir.path(), "seconds");
    let sensors = std::fs::read_to_string(&s).unwrap();
    assert!(
        sensors.starts_with("id,x,y,sigma_deg,bias_deg,clock_offset_s\n"),
        "{sensors}"
    );
    assert!(sensors.contains("\nB,100,0,1,7,2\n"));
    let motion = ["--motion", "cv", "--estimate-time-offsets"];
    let bound = measured_bound(&s, &t, &m, &motion);
    let e =
        json_of(&estimate(&s, &m, &[&["--format", "json"][..], &motion[..]].concat()).success());
    for i in 0..4 {
        let b = bound["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        let sd = e["sensors"][i]["std_deg"].as_f64().unwrap();
        assert!(
            (sd / b - 1.0).abs() < 0.05,
            "sensor {i}: std {sd} vs bound {b}"
        );
        if i > 0 {
            let bo = bound["sensors"][i]["time_offset_crlb_std_s"]
                .as_f64()
                .unwrap();
            let so = e["sensors"][i]["time_offset_std_s"].as_f64().unwrap();
            assert!(
                (so / bo - 1.0).abs() < 0.05,
                "sensor {i}: offset std {so} vs bound {bo}"
            );
        }
    }
    assert_eq!(bound["units"], e["units_used"]);
    // Without the offsets the clocks' times miss the trajectory's: the error says why.
    let stripped: String = sensors
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
        .collect();
    let s2 = write(dir.path(), "no_clock.csv", stripped);
    let a = passreg()
        .arg("crlb")
        .args(motion)
        .arg("--sensors")
        .arg(&s2)
        .arg("--trajectory")
        .arg(&t)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("clock_offset_s column of the sensor file"),
        "{}",
        stderr_of(&a)
    );
}

/// Issue 20, deliver 7: with a motion model or known tracks a listed sensor without data
/// the model can use (E: no rows; F: rows of a target no other sensor sees) is left out
/// with a warning naming what it lacks, as the per-unit model leaves out a sensor without
/// usable data: its bias is `null`, and the others' are those of an estimate without it.
/// `--strict` makes it an error that says the same; a reference clock without data is an
/// error naming `--time-reference`.
#[test]
fn a_sensor_without_data_is_left_out_with_a_motion_model() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m, t) = async_four(dir.path(), "seconds");
    let d = dir.path();
    let sensors = std::fs::read_to_string(&s).unwrap();
    let meas = std::fs::read_to_string(&m).unwrap();
    let s6 = write(
        d,
        "s6.csv",
        format!("{sensors}E,20,-50,1,1,0\nF,-60,-20,1,2,0\n"),
    );
    let s5 = write(d, "s5.csv", format!("{sensors}E,20,-50,1,1,0\n"));
    // F alone sees "lone", a straight track: 60 bearings over 120 s.
    let t0: f64 = meas
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let mut lone = meas.clone();
    for k in 0..60 {
        let p = (-10.0 + 0.2 * k as f64, 40.0 - 0.1 * k as f64);
        let _ = writeln!(
            lone,
            "{:.3},F,{},lone",
            t0 + 2.0 * k as f64,
            azimuth_deg((-60.0, -20.0), p) + 2.0
        );
    }
    let m6 = write(d, "m6.csv", lone);
    let kt = t.to_str().unwrap();
    let cases: [(&[&str], &Path, &Path, &[&str]); 4] = [
        (&["--motion", "cv"], &s6, &m6, &["E", "F"]),
        (
            &["--motion", "cv", "--estimate-time-offsets"],
            &s6,
            &m6,
            &["E", "F"],
        ),
        (
            &["--motion", "ncv", "--process-noise", "1"],
            &s6,
            &m6,
            &["E", "F"],
        ),
        (&["--known-tracks", kt], &s5, &m, &["E"]),
    ];
    for (model, with, meas, left_out) in cases {
        let want = util::report(&s, &m, model);
        let a = estimate(with, meas, &[&["--format", "json"][..], model].concat()).success();
        let v = json_of(&a);
        assert_eq!(
            v["sensors_without_data"],
            serde_json::json!(left_out),
            "{model:?}"
        );
        let got = v["sensors"].as_array().unwrap();
        for (k, id) in left_out.iter().enumerate() {
            let e = &got[4 + k];
            assert_eq!(e["id"], *id);
            assert!(e["bias_deg"].is_null() && e["std_deg"].is_null(), "{e}");
            assert_eq!(
                v["diagnostics"]["per_sensor"][4 + k]["measurements_used"],
                0
            );
        }
        let codes = util::warning_codes(&v["diagnostics"]);
        let k = codes.iter().position(|c| c == "sensor_without_data");
        let w = v["diagnostics"]["warnings"][k.expect("a warning")]
            .as_str()
            .unwrap();
        assert!(w.contains("E: no rows"), "{w}");
        if left_out.len() == 2 {
            assert!(
                w.contains("F: its rows are all of target lone, which no other sensor sees"),
                "{w}"
            );
        }
        assert!(stderr_of(&a).contains(w), "{}", stderr_of(&a));
        // The others as estimated without E and F, with the same degrees of freedom.
        let (b, b0) = (&got[..4], biases(&want));
        for (x, y) in b.iter().zip(&b0) {
            let x = x["bias_deg"].as_f64().unwrap();
            assert!((x - y).abs() < 1e-9, "{model:?}: {x} {y}");
        }
        assert_eq!(
            v["diagnostics"]["dof"], want["diagnostics"]["dof"],
            "{model:?}"
        );
        assert_eq!(
            v["measurements_used"], want["measurements_used"],
            "{model:?}"
        );
        let strict = estimate(with, meas, &[&["--strict"][..], model].concat()).code(2);
        let e = stderr_of(&strict);
        assert!(e.contains("E: no rows") && e.contains("strict"), "{e}");
    }
    // A bias prior determines a sensor without data: it takes part, its bias the prior's.
    let v = util::report(&s5, &m, &["--motion", "cv", "--bias-prior-std-deg", "2"]);
    assert!(v.get("sensors_without_data").is_none(), "{v}");
    let e = &v["sensors"][4];
    let (b, sd) = (
        e["bias_deg"].as_f64().unwrap(),
        e["std_deg"].as_f64().unwrap(),
    );
    assert!(b.abs() < 1e-6 && (sd - 2.0).abs() < 1e-6, "{e}");
    // The clock offsets' reference: the first sensor with data by default, an error when
    // named without data.
    let s_first = write(
        d,
        "s_first.csv",
        format!(
            "id,x,y,sigma_deg,bias_deg,clock_offset_s\nE,20,-50,1,1,0\n{}",
            sensors.split_once('\n').unwrap().1
        ),
    );
    let v = util::report(&s_first, &m, &["--motion", "cv", "--estimate-time-offsets"]);
    assert_eq!(v["settings"]["motion"]["time_reference"], "A", "{v}");
    assert_eq!(v["sensors"][1]["time_offset_s"], 0.0);
    assert!(v["sensors"][0]["time_offset_s"].is_null(), "{v}");
    let a = estimate(
        &s_first,
        &m,
        &[
            "--motion",
            "cv",
            "--estimate-time-offsets",
            "--time-reference",
            "E",
        ],
    )
    .code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("--time-reference") && e.contains("E: no rows"),
        "{e}"
    );
}

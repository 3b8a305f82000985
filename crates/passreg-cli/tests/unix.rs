//! Issue 13 items 2, 3 and 6 through the binary: `-` for standard input and output, quiet
//! closed pipes, completions, `--quiet`/`--verbose`, help that lists choices and defaults,
//! options that do not apply, `reproduce --output`, the exit statuses.

mod util;

use std::fmt::Write as _;
use std::io::Read;
use std::process::Stdio;

use util::{estimate, json, json_of, passreg, stderr_of, stdout_of, write, write_paper};

#[test]
fn dash_reads_standard_input_and_writes_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, t] = write_paper(dir.path(), true, |_, _| true);
    let from_file = json_of(&estimate(&s, &m, &["--format", "json"]).success());
    let a = passreg()
        .args([
            "estimate",
            "--format",
            "json",
            "--measurements",
            "-",
            "--sensors",
        ])
        .arg(&s)
        .write_stdin(std::fs::read(&m).unwrap())
        .assert()
        .success();
    let mut from_stdin = json_of(&a);
    let mut want = from_file.clone();
    for v in [&mut from_stdin, &mut want] {
        v.as_object_mut().unwrap().remove("timings");
    }
    assert_eq!(from_stdin, want);
    let a = passreg()
        .args([
            "estimate",
            "--format",
            "json",
            "--output",
            "-",
            "--sensors",
            "-",
            "--measurements",
        ])
        .arg(&m)
        .write_stdin(std::fs::read(&s).unwrap())
        .assert()
        .success();
    assert_eq!(json_of(&a)["method"], "ml");
    // crlb and plot read `-` too.
    let a = passreg()
        .args(["crlb", "--format", "json", "--trajectory", "-", "--sensors"])
        .arg(&s)
        .write_stdin(std::fs::read(&t).unwrap())
        .assert()
        .success();
    assert_eq!(json_of(&a)["units"], 100);
    // `--registered -`: the table on standard output, the text report on standard error.
    let a = passreg()
        .args([
            "estimate",
            "--registered",
            "-",
            "--measurements",
            "-",
            "--sensors",
        ])
        .arg(&s)
        .write_stdin(std::fs::read(&m).unwrap())
        .assert()
        .success();
    let out = stdout_of(&a);
    assert!(
        out.starts_with("scan,sensor,azimuth_deg,azimuth_registered_deg"),
        "{out}"
    );
    assert_eq!(out.lines().count(), 301);
    assert!(
        stderr_of(&a).contains("method ml (exact ML), converged"),
        "{}",
        stderr_of(&a)
    );
    // At most one input and one output may be `-`.
    for args in [
        &["--sensors", "-", "--measurements", "-"][..],
        &["--registered", "-", "--positions", "-"],
        &["--output", "-", "--registered", "-"],
    ] {
        let mut cmd = passreg();
        cmd.arg("estimate").args(args);
        if !args.contains(&"--sensors") {
            cmd.arg("--sensors").arg(&s).arg("--measurements").arg(&m);
        }
        let a = cmd.assert().code(2);
        assert!(stderr_of(&a).contains("at most one"), "{}", stderr_of(&a));
    }
    // A missing standard input file name is reported as <stdin>.
    let a = passreg()
        .args(["estimate", "--measurements", "-", "--sensors"])
        .arg(&s)
        .write_stdin("scan,sensor,azimuth_deg\n1,A,abc\n")
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("<stdin>:2: azimuth_deg"),
        "{}",
        stderr_of(&a)
    );
}

/// `passreg … | head`: the reader closes the pipe early; the command ends with status 0
/// and prints nothing on standard error.
#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = tempfile::tempdir().unwrap();
    // 3000 scans: a registered table of about 300 kB, beyond any pipe buffer.
    let mut m = String::from("scan,sensor,azimuth_deg\n");
    for k in 1..=3000 {
        let p = (100.0 + 0.05 * k as f64, 50.0 - 0.1 * k as f64);
        for (id, x, y, _, b) in util::PAPER_SENSORS {
            let _ = writeln!(m, "{k},{id},{}", util::azimuth_deg((x, y), p) + b);
        }
    }
    let [s, _, _] = write_paper(dir.path(), false, |_, _| true);
    let mp = write(dir.path(), "long.csv", m);
    for extra in [
        &["--registered", "-"][..],
        &["--positions", "-"],
        &["--format", "json"],
    ] {
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("passreg"))
            .arg("estimate")
            .arg("--sensors")
            .arg(&s)
            .arg("--measurements")
            .arg(&mp)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut head = [0u8; 64];
        child
            .stdout
            .as_mut()
            .unwrap()
            .read_exact(&mut head)
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{extra:?}: {err}");
        assert!(
            !err.contains("error") && !err.contains("panicked"),
            "{extra:?}: {err}"
        );
    }
}

#[test]
fn completions_for_three_shells() {
    for (shell, needle) in [
        ("bash", "_passreg()"),
        ("zsh", "#compdef passreg"),
        ("fish", "complete -c passreg"),
    ] {
        let a = passreg().args(["completions", shell]).assert().success();
        let script = stdout_of(&a);
        assert!(
            script.contains(needle),
            "{shell}: {}",
            &script[..script.len().min(200)]
        );
        assert!(
            script.contains("estimate") && script.contains("registered"),
            "{shell}"
        );
    }
    passreg().args(["completions", "tcsh"]).assert().code(2);
}

#[test]
fn quiet_and_verbose() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let loud = estimate(&s, &m, &["--max-iterations", "1"]).success();
    assert!(stderr_of(&loud).contains("passreg: warning:"));
    let a = passreg()
        .args([
            "--quiet",
            "estimate",
            "--format",
            "json",
            "--max-iterations",
            "1",
            "--sensors",
        ])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .success();
    assert_eq!(stderr_of(&a), "", "--quiet prints no warning");
    // The warning is still in the report.
    assert!(
        !json_of(&a)["diagnostics"]["warnings"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    // Errors are printed all the same.
    let a = estimate(&s, &s, &["-q"]).code(2);
    assert!(stderr_of(&a).contains("error"));
    let reg = dir.path().join("reg.csv");
    let a = passreg()
        .args(["estimate", "-v", "--sensors"])
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--registered")
        .arg(&reg)
        .assert()
        .success();
    let err = stderr_of(&a);
    assert!(
        err.contains("passreg: read 3 sensors, 300 measurements in 100 units"),
        "{err}"
    );
    assert!(err.contains("wrote ") && err.contains("reg.csv"), "{err}");
    passreg()
        .args(["-q", "-v", "completions", "bash"])
        .assert()
        .code(2);
}

/// Each `--help` lists the choices with one line each and the defaults, the latter read
/// from the library.
#[test]
fn help_lists_choices_and_defaults() {
    let help = stdout_of(&passreg().args(["estimate", "--help"]).assert().success());
    for needle in [
        "ml:",
        "exact maximum likelihood",
        "mlr:",
        "mmlr:",
        "blind spot",
        "[default: ml]",
        &format!("[default: {}]", passreg::mlr::DEFAULT_EPSILON_DEG),
        &format!("[default: {}]", passreg::mlr::DEFAULT_MIN_CROSSING_DEG),
        "0.0107",
        "--registered",
        "--estimate-sigma",
        "--fail-on-warning",
    ] {
        assert!(
            help.contains(needle),
            "{needle:?} missing from estimate --help"
        );
    }
    let ml_max = passreg::settings::EstimatorSettings::default()
        .ml_config()
        .max_iterations;
    assert!(help.contains(&format!("ml {ml_max}")), "{help}");
    let help = stdout_of(&passreg().args(["montecarlo", "--help"]).assert().success());
    for name in passreg::scenario::BUILT_IN {
        assert!(help.contains(name), "{name} missing from montecarlo --help");
    }
    assert!(help.contains("the scenario's"), "{help}");
    let help = stdout_of(&passreg().args(["--help"]).assert().success());
    for needle in [
        "plot",
        "completions",
        "Exit status",
        "3 with --fail-on-warning",
    ] {
        assert!(help.contains(needle), "{needle:?} missing from --help");
    }
}

/// Options that do not apply to the chosen method are a warning, not silently ignored.
#[test]
fn options_that_do_not_apply_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    let a = estimate(
        &s,
        &m,
        &[
            "--method",
            "ml",
            "--epsilon-deg",
            "0.01",
            "--primary",
            "A,C",
            "--format",
            "json",
        ],
    )
    .success();
    let v = json_of(&a);
    let w: Vec<&str> = v["diagnostics"]["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        w.iter()
            .any(|w| w.starts_with("--epsilon-deg does not apply to --method ml")),
        "{w:?}"
    );
    assert!(
        w.iter().any(|w| w.starts_with("--primary does not apply")),
        "{w:?}"
    );
    assert!(stderr_of(&a).contains("--epsilon-deg does not apply"));
    let a = estimate(&s, &m, &["--method", "mlr", "--min-crossing-deg", "5"]).success();
    assert!(stderr_of(&a).contains("--min-crossing-deg does not apply to --method mlr"));
    // Defaults given explicitly are not "given": no warning without the flag.
    let a = estimate(
        &s,
        &m,
        &[
            "--method",
            "mmlr",
            "--min-crossing-deg",
            "5",
            "--epsilon-deg",
            "0.01",
        ],
    )
    .success();
    assert!(!stderr_of(&a).contains("does not apply"));
    let a = passreg()
        .args([
            "montecarlo",
            "--runs",
            "2",
            "--methods",
            "ml",
            "--epsilon-deg",
            "0.01",
            "--format",
            "json",
        ])
        .assert()
        .success();
    assert!(stderr_of(&a).contains("--epsilon-deg applies to mlr and mmlr only"));
    assert!(
        json_of(&a)["warnings"][0]
            .as_str()
            .unwrap()
            .contains("--epsilon-deg")
    );
}

#[test]
fn reproduce_takes_output() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("summary-copy.json");
    let a = passreg()
        .args(["reproduce", "--runs", "2", "--seed", "3", "--output"])
        .arg(&file)
        .arg("--output-dir")
        .arg(dir.path().join("r"))
        .assert()
        .success();
    assert!(stdout_of(&a).contains("| modified MLR |"));
    let copy: serde_json::Value = json(&std::fs::read(&file).unwrap());
    let orig: serde_json::Value = json(&std::fs::read(dir.path().join("r/summary.json")).unwrap());
    assert_eq!(copy, orig);
    let a = passreg()
        .args([
            "reproduce",
            "--runs",
            "2",
            "--seed",
            "3",
            "--output",
            "-",
            "--output-dir",
        ])
        .arg(dir.path().join("r2"))
        .assert()
        .success();
    let mut v = json_of(&a);
    let mut o = orig.clone();
    for x in [&mut v, &mut o] {
        x.as_object_mut().unwrap().remove("timings");
    }
    assert_eq!(v, o);
    assert!(
        stderr_of(&a).contains("| modified MLR |"),
        "the table goes to standard error"
    );
}

/// The exit-status table of docs/exit-status.md: 0, 1 is not reachable from here without a
/// fault, 2 for bad input and flags, 3 for --fail-on-warning.
#[test]
fn exit_statuses() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, _] = write_paper(dir.path(), true, |_, _| true);
    estimate(&s, &m, &[]).code(0);
    estimate(&s, &m, &["--fail-on-warning"]).code(0);
    estimate(&s, &m, &["--fail-on-warning", "--max-iterations", "1"]).code(3);
    estimate(&s, &m, &["--method", "magic"]).code(2);
    estimate(&s, &dir.path().join("missing.csv"), &[]).code(2);
    passreg().args(["estimate"]).assert().code(2);
    let doc = std::fs::read_to_string(format!(
        "{}/../../docs/exit-status.md",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for code in ["| 0 |", "| 1 |", "| 2 |", "| 3 |"] {
        assert!(
            doc.contains(code),
            "{code} missing from docs/exit-status.md"
        );
    }
    // An empty standard input is bad input, not a crash.
    let a = passreg()
        .args(["estimate", "--measurements", "-", "--sensors"])
        .arg(&s)
        .write_stdin("")
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("<stdin>"), "{}", stderr_of(&a));
}

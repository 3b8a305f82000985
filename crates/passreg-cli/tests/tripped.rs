//! Issue 21, "what a new user tripped on": each item through the binary.

mod util;

use util::{estimate, json_of, passreg, simulated_files, stderr_of, stdout_of, write};

/// The four-sensor scenario with one wild bearing (30° added to the 10th row): a robust
/// estimate leaves that one bearing out of a unit it keeps.
fn one_wild_bearing(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let (s, m) = simulated_files(dir, "four_sensors", 1);
    let text = std::fs::read_to_string(&m).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut cells: Vec<String> = lines[10].split(',').map(str::to_owned).collect();
    cells[2] = (cells[2].parse::<f64>().unwrap() + 30.0).to_string();
    lines[10] = cells.join(",");
    let wild = write(dir, "wild.csv", lines.join("\n") + "\n");
    (s, wild)
}

/// `--robust` that leaves out a single bearing (no whole unit): the text report says so,
/// as the JSON does, instead of `dropped: none`.
#[test]
fn robust_text_names_a_single_bearing_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = one_wild_bearing(dir.path());
    let v = json_of(&estimate(&s, &m, &["--robust", "--format", "json"]).success());
    let d = &v["diagnostics"]["dropped"];
    assert_eq!(
        (d["units"].as_u64(), d["measurements"].as_u64()),
        (Some(0), Some(1)),
        "{d}"
    );
    let text = stdout_of(&estimate(&s, &m, &["--robust"]).success());
    let line = text.lines().find(|l| l.starts_with("dropped:")).unwrap();
    assert_eq!(
        line,
        "dropped: 0 units, 1 measurement: units and measurements left out by the estimate \
         (the robust gate, or bearings at their own sensor) (1 measurement)"
    );
}

/// `--output-dir -` is refused with exit status 2 (a directory is needed, `-` is standard
/// output), by every command that writes a directory, and no directory `-` is created.
#[test]
fn output_dir_dash_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let cases: [Vec<std::ffi::OsString>; 3] = [
        vec!["simulate".into()],
        vec!["reproduce".into(), "--runs".into(), "1".into()],
        vec![
            "plot".into(),
            "--sensors".into(),
            s.into(),
            "--measurements".into(),
            m.into(),
        ],
    ];
    for args in cases {
        let a = passreg()
            .current_dir(dir.path())
            .args(&args)
            .args(["--output-dir", "-"])
            .assert()
            .code(2);
        assert!(
            stderr_of(&a).contains("`-` (standard output) cannot receive several files"),
            "{args:?}: {}",
            stderr_of(&a)
        );
        assert!(!dir.path().join("-").exists(), "{args:?}");
    }
}

/// `plot --format json` lists the files it wrote; `--output FILE` takes the list.
#[test]
fn plot_takes_format_json_and_output() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let figs = dir.path().join("figs");
    let a = passreg()
        .arg("plot")
        .arg("--sensors")
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--output-dir")
        .arg(&figs)
        .args(["--format", "json"])
        .assert()
        .success();
    let v = json_of(&a);
    let files: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 6, "{v}");
    for stem in ["scene", "residuals", "residual_histogram"] {
        for ext in ["png", "svg"] {
            let f = figs.join(format!("{stem}.{ext}"));
            assert!(files.contains(&f.display().to_string().as_str()), "{v}");
            assert!(f.is_file());
        }
    }
    assert_eq!(v["output_dir"], figs.display().to_string());
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{v}");
    assert!(v["warning_codes"].as_array().unwrap().is_empty(), "{v}");
    let listed = dir.path().join("plot.json");
    let a = passreg()
        .arg("plot")
        .arg("--sensors")
        .arg(&s)
        .arg("--measurements")
        .arg(&m)
        .arg("--output-dir")
        .arg(&figs)
        .args(["--format", "json", "--output"])
        .arg(&listed)
        .assert()
        .success();
    assert!(stdout_of(&a).is_empty());
    assert_eq!(
        util::json(&std::fs::read(&listed).unwrap())["files"],
        v["files"]
    );
}

/// `completions` takes `--format json` (the script as a string) and `--output FILE`, and
/// PowerShell.
#[test]
fn completions_take_format_output_and_powershell() {
    let text = stdout_of(&passreg().args(["completions", "bash"]).assert().success());
    let v = json_of(
        &passreg()
            .args(["completions", "bash", "--format", "json"])
            .assert()
            .success(),
    );
    assert_eq!(v["shell"], "bash");
    assert_eq!(v["script"], text.as_str());
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("passreg.ps1");
    let a = passreg()
        .args(["completions", "powershell", "--output"])
        .arg(&file)
        .assert()
        .success();
    assert!(stdout_of(&a).is_empty());
    let script = std::fs::read_to_string(&file).unwrap();
    assert!(script.contains("Register-ArgumentCompleter"), "{script}");
    assert!(script.contains("--estimate-sigma"));
}

/// `--epsilon-deg`'s help gives the value of the default, not the name of a constant.
#[test]
fn epsilon_help_names_the_value() {
    for cmd in ["estimate", "montecarlo"] {
        let help = stdout_of(&passreg().args([cmd, "--help"]).assert().success());
        assert!(!help.contains("DEFAULT_EPSILON_DEG"), "{cmd}: {help}");
        let default = passreg::mlr::DEFAULT_EPSILON_DEG.to_string();
        let at = help.find("--epsilon-deg <").unwrap();
        let end = help[at..].find("\n      --").unwrap();
        assert!(
            help[at..at + end].contains(&default),
            "{cmd}: {}",
            &help[at..at + end]
        );
    }
}

/// The χ² warning names the option that estimates the noise as the command line spells it.
#[test]
fn chi2_warning_names_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    // A sensor file whose σ are a third of the truth: the residuals are too large.
    let text = std::fs::read_to_string(&s).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let sigma = header.split(',').position(|c| c == "sigma_deg").unwrap();
    let mut small = format!("{header}\n");
    for l in lines {
        let mut cells: Vec<String> = l.split(',').map(str::to_owned).collect();
        cells[sigma] = (cells[sigma].parse::<f64>().unwrap() / 3.0).to_string();
        small.push_str(&(cells.join(",") + "\n"));
    }
    let s = write(dir.path(), "small_sigma.csv", small);
    let a = estimate(&s, &m, &["--format", "json"]).success();
    let v = json_of(&a);
    let i = util::warning_codes(&v["diagnostics"])
        .iter()
        .position(|c| c == "chi2_high")
        .unwrap();
    let w = v["diagnostics"]["warnings"][i].as_str().unwrap();
    assert!(
        w.ends_with("(--estimate-sigma estimates each sensor's noise from the residuals)"),
        "{w}"
    );
    assert!(stderr_of(&a).contains(w));
}

/// Choices are case-insensitive on the command line as in Python: `--method ML`,
/// `--methods ML,MMLR`, `--motion CV`, `completions BASH`.
#[test]
fn choices_are_case_insensitive() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    for method in ["ML", "Mlr", "MMLR"] {
        let v = json_of(&estimate(&s, &m, &["--method", method, "--format", "json"]).success());
        assert_eq!(v["method"], method.to_lowercase());
    }
    let v = json_of(
        &passreg()
            .args([
                "montecarlo",
                "--runs",
                "1",
                "--methods",
                "ML,MMLR",
                "--format",
                "json",
            ])
            .assert()
            .success(),
    );
    assert!(v.to_string().contains("\"mmlr\""), "{v}");
    passreg().args(["completions", "BASH"]).assert().success();
}

/// A file separated by `;` with decimal commas, or by tabs, reads as its comma-separated
/// twin: the same estimate.
#[test]
fn semicolon_and_tab_separated_files_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let comma = std::fs::read_to_string(&m).unwrap();
    let semicolon = write(
        dir.path(),
        "semicolon.csv",
        comma.replace(',', ";").replace('.', ","),
    );
    let tab = write(dir.path(), "tab.tsv", comma.replace(',', "\t"));
    let sensors_text = std::fs::read_to_string(&s).unwrap();
    let s_semicolon = write(
        dir.path(),
        "sensors_semicolon.csv",
        sensors_text.replace(',', ";").replace('.', ","),
    );
    let reference = json_of(&estimate(&s, &m, &["--format", "json"]).success());
    for (s, m) in [(&s, &semicolon), (&s, &tab), (&s_semicolon, &semicolon)] {
        let v = json_of(&estimate(s, m, &["--format", "json"]).success());
        assert_eq!(
            util::biases(&v),
            util::biases(&reference),
            "{}",
            m.display()
        );
    }
}

/// With the noise estimate the residuals table gives, beside normalized_rms, the value a
/// correct σ gives (√(dof / measurements)) and the degrees of freedom, and a legend; so
/// paper A's 0.283 reads against 0.267, as its σ̂ 0.530° reads against σ 0.5°.
#[test]
fn normalized_rms_reads_with_the_noise_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let (s, m) = simulated_files(dir.path(), "paper", 1);
    let v = json_of(&estimate(&s, &m, &["--estimate-sigma", "--format", "json"]).success());
    let text = stdout_of(&estimate(&s, &m, &["--estimate-sigma"]).success());
    assert!(
        text.contains("rms_deg normalized_rms expected_nrms residual_dof"),
        "{text}"
    );
    assert!(
        text.contains("legend: normalized_rms = rms_deg / sigma_deg"),
        "{text}"
    );
    let sigma = [0.5, 1.0, 1.0];
    for (k, p) in v["diagnostics"]["per_sensor"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let n = p["measurements_used"].as_f64().unwrap();
        let expected = (p["residual_dof"].as_f64().unwrap() / n).sqrt();
        let ratio = p["normalized_rms"].as_f64().unwrap() / expected;
        let est = v["sensors"][k]["sigma_deg_estimated"].as_f64().unwrap();
        // The legend's identity: σ̂ / σ = normalized_rms / expected_nrms.
        assert!((ratio - est / sigma[k]).abs() < 1e-9, "{p}");
        let row = text
            .lines()
            .filter(|l| l.starts_with(p["id"].as_str().unwrap()))
            .nth(1)
            .unwrap();
        assert!(row.contains(&format!("{expected:.3}")), "{row}");
    }
}

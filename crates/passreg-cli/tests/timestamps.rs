//! Timestamped data through the real binary (issue 11, math.md §11): `time` in place of
//! `scan` in measurements.csv and trajectory.csv (seconds at epoch size, ISO 8601 UTC),
//! `--time-tolerance`, and reports that name units by time in the file's format.

mod util;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use util::{
    PAPER_SENSORS, azimuth_deg, biases, estimate, json_of, paper_point, passreg, stderr_of,
    stdout_of, write, write_paper,
};

/// How a test writes the time of scan `k`, with `skew_ms` per sensor index.
#[derive(Clone, Copy)]
enum Stamp {
    /// 1765000000.125 + k seconds (epoch-sized, millisecond decimals).
    Seconds,
    /// 2026-12-15T10:00:00.125Z + k seconds.
    Iso,
}

fn stamp(k: i64, ms: i64, how: Stamp) -> String {
    let total_ms = 125 + 1000 * k + ms;
    match how {
        Stamp::Seconds => format!("{}.{:03}", 1_765_000_000 + total_ms / 1000, total_ms % 1000),
        Stamp::Iso => {
            let s = total_ms / 1000;
            format!(
                "2026-12-15T10:{:02}:{:02}.{:03}Z",
                s / 60,
                s % 60,
                total_ms % 1000
            )
        }
    }
}

/// The paper's noise-free biased measurements with a `time` column: sensor `i` stamps
/// scan `k` at `stamp(k) + skew_ms[i]` milliseconds; `wild` adds 10° to (scan, sensor).
fn timed_paper(
    dir: &Path,
    how: Stamp,
    skew_ms: [i64; 3],
    wild: Option<(i64, usize)>,
) -> (PathBuf, PathBuf) {
    let [s, _, _] = write_paper(dir, true, |_, _| true);
    let mut m = String::from("time,sensor,azimuth_deg\n");
    for k in 1..=100 {
        let p = paper_point(k);
        for (i, (id, x, y, _, b)) in PAPER_SENSORS.iter().enumerate() {
            let extra = if wild == Some((k, i)) { 10.0 } else { 0.0 };
            let _ = writeln!(
                m,
                "{},{id},{}",
                stamp(k, skew_ms[i], how),
                azimuth_deg((*x, *y), p) + b + extra
            );
        }
    }
    (s, write(dir, "measurements_timed.csv", m))
}

fn scan_biases(dir: &Path) -> Vec<f64> {
    let [s, m, _] = write_paper(dir, true, |_, _| true);
    biases(&json_of(&estimate(&s, &m, &["--format", "json"]).success()))
}

#[test]
fn seconds_and_iso_times_give_the_scan_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let want = scan_biases(dir.path());
    for how in [Stamp::Seconds, Stamp::Iso] {
        let (s, m) = timed_paper(dir.path(), how, [0, 0, 0], None);
        let v = json_of(&estimate(&s, &m, &["--format", "json"]).success());
        for (g, w) in biases(&v).iter().zip(&want) {
            assert!((g - w).abs() < 1e-9, "{g} vs {w}");
        }
        assert_eq!(v["units_used"], 100);
        assert!(v["settings"].get("motion").is_none(), "{v}");
    }
}

#[test]
fn reports_name_units_by_time_in_the_files_format() {
    let dir = tempfile::tempdir().unwrap();
    for (how, want) in [
        (Stamp::Seconds, "1765000017.125"),
        (Stamp::Iso, "2026-12-15T10:00:17.125Z"),
    ] {
        let (s, m) = timed_paper(dir.path(), how, [0, 0, 0], Some((17, 1)));
        let reg = dir.path().join("registered.csv");
        let pos = dir.path().join("positions.csv");
        let a = estimate(
            &s,
            &m,
            &[
                "--format",
                "json",
                "--registered",
                reg.to_str().unwrap(),
                "--positions",
                pos.to_str().unwrap(),
            ],
        )
        .success();
        let v = json_of(&a);
        let o = &v["diagnostics"]["outliers"][0];
        assert_eq!(o["time"], want, "{o}");
        assert!(o.get("scan").is_none(), "{o}");
        assert_eq!(o["sensor"], "B");
        let reg = std::fs::read_to_string(&reg).unwrap();
        assert!(reg.starts_with("time,sensor,azimuth_deg,"), "{reg}");
        assert!(
            reg.lines()
                .any(|l| l.starts_with(&format!("{want},B,")) && l.ends_with("suspected outlier")),
            "{reg}"
        );
        let pos = std::fs::read_to_string(&pos).unwrap();
        assert!(pos.starts_with("target,time,x,y,"), "{pos}");
        assert!(
            pos.lines().any(|l| l.starts_with(&format!(",{want},"))),
            "{pos}"
        );
        // Text names it the same way.
        let text = stdout_of(&estimate(&s, &m, &[]).success());
        assert!(text.contains(&format!("{want}/B")), "{text}");
    }
}

#[test]
fn time_tolerance_groups_the_rows_of_a_scan() {
    let dir = tempfile::tempdir().unwrap();
    let want = scan_biases(dir.path());
    // B stamps 1 ms and C 3 ms after A.
    let (s, m) = timed_paper(dir.path(), Stamp::Iso, [0, 1, 3], None);
    // Without a tolerance no time has three bearings: the biases are not determined.
    let a = estimate(&s, &m, &[]).code(2);
    assert!(stderr_of(&a).contains("error"), "{}", stderr_of(&a));
    let v =
        json_of(&estimate(&s, &m, &["--format", "json", "--time-tolerance", "0.005"]).success());
    for (g, w) in biases(&v).iter().zip(&want) {
        assert!((g - w).abs() < 1e-9, "{g} vs {w}");
    }
    assert_eq!(v["units_used"], 100);
    assert_eq!(v["settings"]["time_tolerance_s"], 0.005);
    // Not chained: with 2 ms, C (3 ms after A) is a unit of its own.
    let a = estimate(&s, &m, &["--time-tolerance", "0.002"]).code(2);
    assert!(stderr_of(&a).contains("error"));
    // Negative tolerance: an error naming the flag.
    let a = estimate(&s, &m, &["--time-tolerance=-1"]).code(2);
    assert!(
        stderr_of(&a).contains("--time-tolerance"),
        "{}",
        stderr_of(&a)
    );
    // On scans it warns.
    let [s2, m2, _] = write_paper(dir.path(), true, |_, _| true);
    let a = estimate(&s2, &m2, &["--format", "json", "--time-tolerance", "0.5"]).success();
    let d = &json_of(&a)["diagnostics"];
    assert_eq!(util::warning_codes(d)[0], "option_not_applicable");
    assert!(
        d["warnings"][0]
            .as_str()
            .unwrap()
            .contains("--time-tolerance"),
        "{}",
        stderr_of(&a)
    );
}

#[test]
fn bad_times_are_errors_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let [s, _, _] = write_paper(dir.path(), true, |_, _| true);
    let cases: [(&str, &[&str], &[&str]); 4] = [
        (
            "time,sensor,azimuth_deg\n1765000000.125,A,1\nteatime,B,2\n",
            &[],
            &["m.csv:3: time \"teatime\" is not a time"],
        ),
        (
            "time,scan,sensor,azimuth_deg\n1,1,A,1\n",
            &[],
            &["m.csv", "time", "one or the other"],
        ),
        (
            "time,sensor,azimuth_deg\n2026-12-15T10:00:00Z,A,1\n2026-12-15T10:00:00.000Z,A,2\n",
            &[],
            &["m.csv:3: sensor \"A\" at time 2026-12-15T10:00:00Z repeats line 2"],
        ),
        (
            "time,sensor,azimuth_deg\n5.000,A,1\n5.001,B,2\n5.002,A,3\n",
            &["--time-tolerance", "0.01"],
            &[
                "m.csv:4: sensor \"A\" in the unit of from time 5",
                "repeats line 2",
            ],
        ),
    ];
    for (text, extra, needles) in cases {
        let m = write(dir.path(), "m.csv", text);
        let a = passreg()
            .current_dir(dir.path())
            .args(["estimate", "--sensors"])
            .arg(&s)
            .args(["--measurements", "m.csv"])
            .args(extra)
            .assert()
            .code(2);
        let err = stderr_of(&a);
        for n in needles {
            assert!(err.contains(n), "{n:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        let _ = m;
    }
}

#[test]
fn crlb_of_a_timestamped_trajectory_is_that_of_its_scans() {
    let dir = tempfile::tempdir().unwrap();
    let [s, m, t] = write_paper(dir.path(), false, |k, i| !(k % 4 == 0 && i == 2));
    let scans = json_of(
        &passreg()
            .args(["crlb", "--format", "json", "--sensors"])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t)
            .arg("--measurements")
            .arg(&m)
            .assert()
            .success(),
    );
    // The same trajectory and measurements with times; the trajectory starts a scan
    // earlier (its own epoch, one second before the measurements').
    let mut tt = String::from("time,x,y\n");
    for k in 0..=100 {
        let p = paper_point(k);
        let _ = writeln!(tt, "{},{},{}", stamp(k, 0, Stamp::Iso), p.0, p.1);
    }
    let t2 = write(dir.path(), "t_timed.csv", tt);
    let mut mm = String::from("time,sensor,azimuth_deg\n");
    for k in 1..=100 {
        for (i, (id, ..)) in PAPER_SENSORS.iter().enumerate() {
            if !(k % 4 == 0 && i == 2) {
                let _ = writeln!(mm, "{},{id},0", stamp(k, 0, Stamp::Iso));
            }
        }
    }
    let m2 = write(dir.path(), "m_timed.csv", mm);
    let timed = json_of(
        &passreg()
            .args(["crlb", "--format", "json", "--sensors"])
            .arg(&s)
            .arg("--trajectory")
            .arg(&t2)
            .arg("--measurements")
            .arg(&m2)
            .assert()
            .success(),
    );
    for i in 0..3 {
        let a = scans["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        let b = timed["sensors"][i]["crlb_std_deg"].as_f64().unwrap();
        assert!((a - b).abs() < 1e-12 * a, "{a} {b}");
    }
    assert_eq!(timed["units"], scans["units"]);
    // Scans against times: an error.
    let a = passreg()
        .args(["crlb", "--sensors"])
        .arg(&s)
        .arg("--trajectory")
        .arg(&t2)
        .arg("--measurements")
        .arg(&m)
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("both must have scans or both times"));
}

//! Issue 20, seen 1, through the binary: no estimate uses a unit at its own sensor
//! (math.md §17).

mod util;

use util::{json, passreg, simulated_files, write};

/// The case 1 (three collinear sensors 100 km apart, a target 2000 km away), run 0
/// of seed 2: main's exact ML put units 0.0000 from a sensor and reported standard
/// deviations of 1.3–2.5° (√CRLB about 4000°). Now every method either refuses or leaves
/// no used unit next to a sensor, and exact ML counts the bearings it left out.
#[test]
fn collinear_far_case_leaves_out_bearings_at_their_sensor() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write(
        dir.path(),
        "collinear_far.toml",
        include_str!("data/collinear_far.toml"),
    );
    let (s, m) = simulated_files(dir.path(), scenario.to_str().unwrap(), 2);
    for method in ["ml", "mlr", "mmlr"] {
        let out = passreg()
            .args(["-q", "estimate", "--format", "json", "--method", method])
            .arg("--sensors")
            .arg(&s)
            .arg("--measurements")
            .arg(&m)
            .output()
            .unwrap();
        if out.status.code() == Some(2) {
            continue;
        }
        assert_eq!(out.status.code(), Some(0), "{method}");
        let v = json(&out.stdout);
        let near = v["diagnostics"]["near_sensor"].as_array().unwrap();
        assert!(near.is_empty(), "{method}: {near:?}");
        if method == "ml" {
            assert!(
                v["diagnostics"]["dropped"]["measurements"]
                    .as_u64()
                    .unwrap()
                    >= 1
            );
        }
    }
}

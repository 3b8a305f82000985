//! Robustness of the scenario reader and of every estimator on arbitrary input (issue 6):
//! no panic, no endless loop, iteration counts bounded, and never a non-finite number in a
//! result. Every estimate either succeeds with finite numbers or fails with an error that
//! says why (not observable, or an input problem).
//!
//! A few dozen cases run in `cargo test`, from a fixed seed; a longer run:
//! `PASSREG_FUZZ_CASES=20000 cargo test -p passreg --release --test fuzz_estimators`.

use passreg::scenario::Scenario;
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::{Error, Measurements, Method, Record, Sensor};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn config(default: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PASSREG_FUZZ_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default),
        rng_seed: RngSeed::Fixed(6_004_107),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

const PAPER_TOML: &str = include_str!("../../../scenarios/paper.toml");

/// Ok, or an input error naming the file in one line.
fn check_scenario(r: passreg::Result<Scenario>) -> Result<(), TestCaseError> {
    match r {
        Ok(s) => {
            prop_assert!(!s.sensors.is_empty() && !s.targets.is_empty());
            for t in &s.targets {
                prop_assert!(
                    t.positions
                        .iter()
                        .all(|p| p.x.is_finite() && p.y.is_finite())
                );
            }
            Ok(())
        }
        Err(e @ Error::Input { .. }) => {
            let m = e.to_string();
            prop_assert!(
                m.starts_with("fuzz.toml"),
                "message does not name the file: {m}"
            );
            prop_assert!(!m.contains('\n'), "message is not one line: {m:?}");
            Ok(())
        }
        Err(e) => Err(TestCaseError::fail(format!("not an input error: {e:?}"))),
    }
}

/// A byte-level mutation of a valid scenario file.
fn mutate(text: &str, edits: &[(usize, u8)], cut: Option<usize>) -> String {
    let mut b = text.as_bytes().to_vec();
    for &(at, byte) in edits {
        let i = at % b.len().max(1);
        if i < b.len() {
            b[i] = byte;
        }
    }
    if let Some(c) = cut {
        b.truncate(c % (b.len() + 1));
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Arbitrary but finite sensors and measurements: 1–5 sensors anywhere (possibly at one
/// place), σ from 1e-3° to 20°, 1–40 scans of up to two targets, any sensor may miss any
/// scan, any finite azimuth.
fn problem() -> impl Strategy<Value = (Vec<Sensor>, Vec<Record>)> {
    (1usize..=5).prop_flat_map(|n| {
        let sensors = prop::collection::vec(
            (
                prop_oneof![Just(0.0), -1e4f64..1e4],
                prop_oneof![Just(0.0), -1e4f64..1e4],
                1e-3f64..20.0,
            ),
            n,
        );
        let records = prop::collection::vec(
            (
                0usize..2,
                1i64..40,
                0usize..n,
                prop_oneof![-7.0f64..7.0, -1e3f64..1e3],
            ),
            0..150,
        );
        (sensors, records).prop_map(|(s, r)| {
            let sensors: Vec<Sensor> = s
                .into_iter()
                .enumerate()
                .map(|(i, (x, y, sigma))| Sensor::from_degrees(format!("S{i}"), x, y, sigma, None))
                .collect();
            let mut seen = std::collections::HashSet::new();
            let records = r
                .into_iter()
                .filter(|&(t, k, i, _)| seen.insert((t, k, i)))
                .map(|(t, scan, sensor, azimuth_rad)| Record {
                    target: if t == 0 { String::new() } else { "T2".into() },
                    scan,
                    sensor,
                    azimuth_rad,
                })
                .collect();
            (sensors, records)
        })
    })
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn mutated_scenarios_never_panic(
        edits in prop::collection::vec((any::<usize>(), any::<u8>()), 0..6),
        cut in prop::option::of(any::<usize>()),
    ) {
        let text = mutate(PAPER_TOML, &edits, cut);
        check_scenario(Scenario::from_toml_str(&text, "fuzz.toml", "fuzz"))?;
    }

    #[test]
    fn arbitrary_text_scenarios_never_panic(text in "[\\[\\]a-z_=\"., 0-9\n#-]{0,200}") {
        check_scenario(Scenario::from_toml_str(&text, "fuzz.toml", "fuzz"))?;
    }

    #[test]
    fn estimators_never_panic_and_stay_finite((sensors, records) in problem()) {
        let m = Measurements::from_records(sensors.len(), &records).unwrap();
        let settings = EstimatorSettings::default();
        for method in Method::all() {
            let est = build_estimator(method, &settings).unwrap();
            match est.estimate(&sensors, &m) {
                Ok(e) => {
                    prop_assert!(e.iterations <= 1000, "{method}: {} iterations", e.iterations);
                    prop_assert!(e.bias_rad.iter().all(|v| v.is_finite()), "{method}: bias {}", e.bias_rad);
                    prop_assert!(e.covariance_rad2.iter().all(|v| v.is_finite()), "{method}: covariance");
                    prop_assert!(e.std_rad().iter().all(|v| v.is_finite()));
                    prop_assert!(e.positions.iter().flatten().all(|p| p.x.is_finite() && p.y.is_finite()));
                }
                Err(Error::NotObservable { condition_number, .. }) => {
                    prop_assert!(condition_number.is_none_or(|c| !c.is_nan()));
                }
                Err(Error::InvalidParameter { .. } | Error::Input { .. }) => {}
                Err(other) => prop_assert!(false, "{method}: unexpected error {other:?}"),
            }
        }
    }
}

//! Issue 20, seen 1: no information from impossible positions (math.md §17).

use super::*;
use crate::estimator::Estimator;
use crate::settings::{EstimatorSettings, build_estimator};
use crate::simulation::{run_rng, simulate_measurements};

/// Three collinear sensors 100 km apart and 80 scans of a target 2000 km away
/// (the issue's case 1): the biases are all but undetermined (√CRLB about 4000°).
pub(crate) const COLLINEAR_FAR: &str = r#"
name = "collinear_far"
[[sensors]]
id = "A"
x = 0.0
y = 0.0
sigma_deg = 0.5
bias_deg = 1.0
[[sensors]]
id = "B"
x = 100.0
y = 0.0
sigma_deg = 0.5
bias_deg = -1.0
[[sensors]]
id = "C"
x = 200.0
y = 0.0
sigma_deg = 0.5
bias_deg = 2.0
[[targets]]
id = "T"
kind = "parametric"
first_scan = 0
scans = 80
x = { offset = -300.0, rate = 7.594936708860759 }
y = { offset = 2000.0 }
"#;

/// The (unit, sensor) pairs of `m` whose unit `e` puts within 1e-3 sensor spreads of that
/// sensor, among the measurements `e` used.
fn at_own_sensor(sensors: &[Sensor], m: &Measurements, e: &Estimate) -> Vec<(usize, u32)> {
    let near = crate::at_sensor::AT_SENSOR_FRACTION
        * crate::at_sensor::station_spread(m.station_table(sensors));
    let left_out = e.downweighted();
    let mut out = Vec::new();
    for (u, unit) in m.units().enumerate() {
        let Some(x) = e.positions[u] else { continue };
        let kept: Vec<u32> = unit
            .sensors
            .iter()
            .copied()
            .filter(|&i| !left_out.iter().any(|d| d.unit == u && d.sensor == i))
            .collect();
        if kept.len() < 3 {
            continue;
        }
        for i in kept {
            if crate::at_sensor::is_at(&x, &sensors[i as usize], near) {
                out.push((u, i));
            }
        }
    }
    out
}

/// On main the exact ML of this case parked units on a sensor (seeds 2 and 4 of eight,
/// with standard deviations of 1.3–2.5° and 0.2° against a bound of thousands of
/// degrees); now no estimate of any method uses a unit at its own sensor, the estimates
/// that left bearings out list them, and the diagnostics find no unit next to a sensor.
#[test]
fn no_estimate_uses_a_unit_at_its_own_sensor() {
    let sc = Scenario::from_toml_str(COLLINEAR_FAR, "collinear_far.toml", "collinear_far").unwrap();
    let mut collapsed = 0;
    let mut left_out = 0;
    for seed in 1..=8 {
        let m = simulate_measurements(&sc, &mut run_rng(seed, 0));
        // The estimate before the check (what main returned).
        if let Ok(e) = MlEstimator::new().estimate_plain(&sc.sensors, &m)
            && !at_own_sensor(&sc.sensors, &m, &e).is_empty()
        {
            collapsed += 1;
        }
        for method in Method::all() {
            let est = build_estimator(method, &EstimatorSettings::default())
                .unwrap()
                .estimate(&sc.sensors, &m);
            let Ok(e) = est else { continue };
            assert_eq!(
                at_own_sensor(&sc.sensors, &m, &e),
                vec![],
                "{method} seed {seed}"
            );
            let d = diagnostics_of(&sc.sensors, &m, &e);
            assert!(
                d.near_sensor.is_empty(),
                "{method} seed {seed}: {:?}",
                d.near_sensor
            );
            let warned = e
                .warnings
                .iter()
                .any(|w| w.code() == crate::warning::WarningCode::BearingsAtSensor);
            assert!(
                !warned || !e.downweighted().is_empty(),
                "{method} seed {seed}"
            );
            left_out += usize::from(!e.downweighted().is_empty());
        }
    }
    assert!(collapsed >= 2, "{collapsed}");
    assert!(left_out >= 2, "{left_out}");
}

/// Bearings counter-clockwise from east read as clockwise from north (the paper's
/// scenario, `a → 90° − a`): exact ML parked a quarter of the units on sensor A; now no
/// used unit is at a sensor, and the bearings left out are named.
#[test]
fn other_convention_places_no_unit_on_a_sensor() {
    let sc = Scenario::paper();
    let m = simulate_measurements(&sc, &mut run_rng(1, 0));
    let turned = m.mapped(|_, _, z| std::f64::consts::FRAC_PI_2 - z);
    let plain = MlEstimator::new()
        .estimate_plain(&sc.sensors, &turned)
        .unwrap();
    assert!(at_own_sensor(&sc.sensors, &turned, &plain).len() >= 10);
    let e = MlEstimator::new().estimate(&sc.sensors, &turned).unwrap();
    assert_eq!(at_own_sensor(&sc.sensors, &turned, &e), vec![]);
    assert!(
        e.warnings
            .iter()
            .any(|w| w.code() == crate::warning::WarningCode::BearingsAtSensor)
    );
}

/// Issue 20, Deliver 1: on case 1 (√CRLB about 4000°) every method refuses, or reports an
/// honest standard deviation (every error within 3.5 σ) with a warning; exact ML's are at
/// least 10° on every sensor (MLR's not always: 9.3° on A at seed 5, whose error is 1.6 σ).
/// Exact ML's answers
/// there were 95–100° off with standard deviations of 1.5–6.5° on seeds 2, 3 and 7: its
/// curvature at a point that did not converge, or at one of several solutions. Now the
/// covariance counts the rivals the search found (`with_rivals`) and, for a point that did
/// not converge or whose profile comes back (`judge_geometry`), the cost profile's
/// extent (`profile::widened`). Over seeds 1–40 (`PASSREG_CASE1_SEEDS=40`) exact ML answers
/// every seed with a warning, its smallest std below 10° on one (seed 34: 5.1°, the answer
/// 14.8 σ off); errors beyond 3.5 σ on seeds 11, 18, 24, 34, 35 (3.52, 6.6, 6.4, 14.8,
/// 3.52): the test fails there. Before the profile's widening at a poorly determined
/// answer: five seeds below 10° (0.84–6.23°), eight beyond 3.5 σ (up to 117).
#[test]
fn case_1_refuses_or_reports_an_honest_std() {
    let sc = Scenario::from_toml_str(COLLINEAR_FAR, "collinear_far.toml", "collinear_far").unwrap();
    let mut smallest = f64::INFINITY;
    // More seeds on request: PASSREG_CASE1_SEEDS=40 cargo test -p passreg --lib case_1.
    let seeds: u64 = count_from_env("PASSREG_CASE1_SEEDS", 8);
    for seed in 1..=seeds {
        let m = simulate_measurements(&sc, &mut run_rng(seed, 0));
        for method in Method::all() {
            let Ok(e) = build_estimator(method, &EstimatorSettings::default())
                .unwrap()
                .estimate(&sc.sensors, &m)
            else {
                continue;
            };
            let d = diagnostics_of(&sc.sensors, &m, &e);
            let std = e.std_rad();
            let least = std
                .iter()
                .map(|s| s.to_degrees())
                .fold(f64::INFINITY, f64::min);
            // Every error within 3.5 σ of the truth, whatever the method (measured: 3.06 at
            // most, exact ML at seed 5).
            let worst = (0..std.len())
                .map(|i| {
                    let err =
                        crate::angle::wrap_pi(e.bias_rad[i] - sc.sensors[i].bias_rad.unwrap());
                    err.abs() / std[i]
                })
                .fold(0.0, f64::max);
            println!(
                "{method} seed {seed}: smallest std {least:.2}°, largest |error|/std {worst:.2}"
            );
            assert!(worst <= 3.5, "{method} seed {seed}: |error|/std {worst:.2}");
            if method == Method::Ml {
                smallest = smallest.min(least);
                assert!(least >= 10.0, "{method} seed {seed}: std {least:.2}°");
            }
            assert!(
                !d.warnings.is_empty() || !e.warnings.is_empty(),
                "{method} seed {seed}"
            );
        }
    }
    println!("exact ML's smallest std: {smallest:.1}°");
}

/// The diagnostics of `e` with the default options, as every front end analyses it.
fn diagnostics_of(
    sensors: &[crate::Sensor],
    m: &crate::Measurements,
    e: &crate::Estimate,
) -> crate::diagnostics::Diagnostics {
    crate::diagnostics::analyse(
        sensors,
        m,
        e,
        &crate::diagnostics::DiagnosticsOptions::default(),
    )
    .diagnostics
}

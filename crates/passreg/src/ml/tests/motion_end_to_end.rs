//! Motion models (math.md §11) end to end: a scenario file with asynchronous sensors and
//! clock offsets, Monte Carlo with a motion model, and the measurement reader's `time`
//! column they rest on.

use super::motion_reference::*;
use super::*;
use crate::motion::{Motion, MotionConfig};
use crate::time::TimeFormat;

/// `scenarios/async_four.toml`: asynchronous sensors with clock offsets, simulated by the
/// scenario machinery; CV with offsets recovers biases and offsets within a few of their
/// reported standard deviations, and the per-unit estimator has nothing to work on.
#[test]
fn async_four_scenario_end_to_end() {
    let s = crate::scenario::load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap();
    let clocks = s.clocks.clone().unwrap();
    let sim = crate::simulation::simulate(&s, &mut crate::simulation::run_rng(1, 0));
    let m = &sim.measurements;
    assert!(m.time_axis().is_some());
    assert!(
        m.units().all(|u| u.len() <= 2),
        "sensors should almost never share a time"
    );
    assert!(MlEstimator::new().estimate(&s.sensors, m).is_err());
    let e = estimate_with(
        m,
        &s.sensors,
        MotionConfig {
            motion: Motion::Cv,
            estimate_time_offsets: true,
            ..Default::default()
        },
    );
    assert!(e.converged());
    let std = e.std_rad();
    for (i, sensor) in s.sensors.iter().enumerate() {
        let z = (e.bias_rad[i] - sensor.bias_rad.unwrap()) / std[i];
        assert!(z.abs() < 4.0, "bias of {}: {z} σ", sensor.id);
    }
    let d = motion_details(&e);
    for (i, c) in clocks.iter().enumerate().skip(1) {
        let z = (d.time_offset_s[i].unwrap() - c.clock_offset_s) / d.time_offset_std_s[i].unwrap();
        assert!(z.abs() < 4.0, "offset of {}: {z} σ", s.sensors[i].id);
    }
}

/// Monte Carlo with a motion model (the library side of `montecarlo --motion`): the paper's
/// scenario with NCV q = 1 carries the NCV bound of math.md §9, and the estimates' RMSE is
/// near it; the asynchronous scenario carries its per-run bound.
#[test]
fn monte_carlo_with_a_motion_model() {
    use crate::montecarlo::{MonteCarloConfig, run_monte_carlo};
    use crate::settings::{EstimatorSettings, build_estimators};
    let motion = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1.0,
        ..Default::default()
    };
    let s = Scenario::paper();
    let settings = EstimatorSettings {
        motion: motion.clone(),
        ..EstimatorSettings::for_scenario(&s)
    };
    let est = build_estimators(&[crate::Method::Ml], &settings).unwrap();
    let cfg = MonteCarloConfig {
        runs: 80,
        seed: 5,
        scan_step: None,
        iteration_curve: false,
        motion,
        ..Default::default()
    };
    let r = run_monte_carlo(&s, &est, &cfg, None).unwrap();
    let bound = r.crlb.std_deg.clone().unwrap();
    for (b, want) in bound.iter().zip([0.1830, 0.1570, 0.2536]) {
        assert!((b - want).abs() < 1e-4, "{bound:?}");
    }
    let ml = &r.methods["ml"];
    assert_eq!(ml.converged, 80);
    for (sst, b) in ml.sensors.iter().zip(&bound) {
        let ratio = sst.rmse_deg.unwrap() / b;
        // 80 runs: the RMSE's relative sampling error is about 1/√160 = 8 %.
        assert!(
            (0.7..1.3).contains(&ratio),
            "{}: RMSE / bound {ratio}",
            sst.id
        );
    }

    let a = crate::scenario::load_scenario(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/async_four.toml"
    ))
    .unwrap();
    let motion = MotionConfig {
        motion: Motion::Cv,
        estimate_time_offsets: true,
        ..Default::default()
    };
    let settings = EstimatorSettings {
        motion: motion.clone(),
        ..EstimatorSettings::default()
    };
    let est = build_estimators(&[crate::Method::Ml], &settings).unwrap();
    let cfg = MonteCarloConfig {
        runs: 20,
        seed: 2,
        scan_step: None,
        iteration_curve: false,
        motion,
        ..Default::default()
    };
    let r = run_monte_carlo(&a, &est, &cfg, None).unwrap();
    let bound = r
        .crlb
        .std_deg
        .clone()
        .expect("a bound for the asynchronous scenario");
    let ml = &r.methods["ml"];
    assert_eq!(ml.converged, 20);
    for (sst, b) in ml.sensors.iter().zip(&bound) {
        let ratio = sst.rmse_deg.unwrap() / b;
        assert!(
            (0.5..1.6).contains(&ratio),
            "{}: RMSE / bound {ratio}",
            sst.id
        );
    }
}

/// The measurement reader's `time` column: seconds at epoch size and ISO 8601 give the
/// same units, exact differences, errors that name line and field, and no mixing with
/// `scan`.
#[test]
fn the_reader_takes_a_time_column() {
    use crate::io::parse_measurements;
    let sensors = paper_sensors();
    let seconds =
        "time,sensor,azimuth_deg\n1765792800.125,A,10\n1765792800.125,B,20\n1765792801.126,A,11\n";
    let iso = "time,sensor,azimuth_deg\n2025-12-15T10:00:00.125Z,A,10\n2025-12-15T10:00:00.125Z,B,20\n2025-12-15T10:00:01.126Z,A,11\n";
    let a = parse_measurements(seconds.as_bytes(), "m.csv", &sensors).unwrap();
    let b = parse_measurements(iso.as_bytes(), "m.csv", &sensors).unwrap();
    assert_eq!(a.n_units(), 2);
    assert_eq!(a.unit(0).len(), 2);
    assert_eq!(a.unit_time_s(1, 1.0), 1.001);
    assert_eq!(a.time_axis().unwrap().epoch, b.time_axis().unwrap().epoch);
    assert_eq!(a.unit_keys(), b.unit_keys());
    assert_eq!(b.time_axis().unwrap().format, TimeFormat::Iso);
    let bad = "time,sensor,azimuth_deg\n1765792800.125,A,10\nyesterday,B,20\n";
    let e = parse_measurements(bad.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("m.csv:3: time \"yesterday\" is not a time"),
        "{e}"
    );
    let both = "time,scan,sensor,azimuth_deg\n1,1,A,10\n";
    let e = parse_measurements(both.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(e.contains("one or the other"), "{e}");
    let dup = "time,sensor,azimuth_deg\n5.5,A,10\n5.500,A,11\n";
    let e = parse_measurements(dup.as_bytes(), "m.csv", &sensors)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.csv:3") && e.contains("time 5.5") && e.contains("line 2"),
        "{e}"
    );
}

//! The robust estimate with a motion model (math.md §9, §11; `robust/rows.rs`): on
//! `async_four` with 2 % of its azimuths replaced by wild values, CV with clock offsets
//! made robust stays within 1.3× the clean estimate's RMSE, where the plain estimate is
//! far off; on clean data the gate leaves out about one row in a thousand.

use super::motion_reference::{async_four, motion_details};
use super::*;
use crate::motion::{Motion, MotionConfig};
use crate::scenario::Scenario;
use crate::settings::{EstimatorSettings, build_estimator};

/// Runs (PASSREG_ROBUST_MOTION_RUNS, default 6) of `async_four` with CV and clock offsets,
/// and without its offsets with NCV: the RMSE over runs and sensors of the biases of the
/// clean plain estimate, the contaminated robust one and the contaminated plain one
/// (degrees), and the rows the robust gate left out of the clean data and of the
/// contaminated data (with the wild rows' count).
#[test]
fn robust_motion_models_shrug_off_wild_azimuths() {
    let runs: usize = count_from_env("PASSREG_ROBUST_MOTION_RUNS", 6);
    let scenario = async_four();
    let cv = MotionConfig {
        motion: Motion::Cv,
        estimate_time_offsets: true,
        ..Default::default()
    };
    // NCV on the same data without its clock offsets (zeroed), which NCV cannot estimate.
    let mut no_offsets = scenario.clone();
    for c in no_offsets.clocks.as_mut().unwrap() {
        c.clock_offset_s = 0.0;
    }
    let ncv = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1e-2,
        ..Default::default()
    };
    for (scenario, motion) in [(scenario, cv), (no_offsets, ncv)] {
        check_robust(&scenario, motion, runs);
    }
}

/// The runs of [`robust_motion_models_shrug_off_wild_azimuths`] for one model.
fn check_robust(scenario: &Scenario, motion: MotionConfig, runs: usize) {
    let settings = |robust| EstimatorSettings {
        motion: motion.clone(),
        robust,
        ..Default::default()
    };
    let plain = build_estimator(Method::Ml, &settings(false)).unwrap();
    let robust = build_estimator(Method::Ml, &settings(true)).unwrap();
    let truth: Vec<f64> = scenario
        .sensors
        .iter()
        .map(|s| s.bias_rad.unwrap())
        .collect();
    let sq = |e: &Estimate| -> f64 {
        (0..truth.len())
            .map(|i| (e.bias_rad[i] - truth[i]).to_degrees().powi(2))
            .sum()
    };
    let (mut clean, mut wild_robust, mut wild_plain) = (0.0, 0.0, 0.0);
    let (mut left_clean, mut left_wild, mut rows) = (0usize, 0usize, 0usize);
    for run in 0..runs {
        let sim =
            crate::simulation::simulate(scenario, &mut crate::simulation::run_rng(5, run as u64));
        let m = &sim.measurements;
        let sensors = &scenario.sensors;
        let e = plain.estimate(sensors, m).unwrap();
        clean += sq(&e);
        let r = robust.estimate(sensors, m).unwrap();
        left_clean += r.downweighted().len();
        rows += m.len();
        let (w, _) = crate::simulation::with_wild_azimuths(m, 0.02, run as u64);
        let r = robust.estimate(sensors, &w).unwrap();
        assert!(r.converged(), "run {run}: {:?}", r.termination);
        assert!(motion_details(&r).residual_rad.len() == w.len());
        // Every row left out has its residual at the track; the wild ones are far off.
        let md = motion_details(&r);
        let offsets = w.offsets();
        for d in r.downweighted() {
            let k = w
                .unit(d.unit)
                .sensors
                .iter()
                .position(|&i| i == d.sensor)
                .unwrap();
            assert!(md.residual_rad[offsets[d.unit] + k].is_finite(), "{d:?}");
        }
        wild_robust += sq(&r);
        left_wild += r.downweighted().len();
        if let Ok(p) = plain.estimate(sensors, &w) {
            wild_plain += sq(&p);
        } else {
            wild_plain = f64::INFINITY;
        }
    }
    let k = (runs * truth.len()) as f64;
    let (clean, wild_robust, wild_plain) = (
        (clean / k).sqrt(),
        (wild_robust / k).sqrt(),
        (wild_plain / k).sqrt(),
    );
    println!(
        "{:?}, async_four over {runs} runs, RMSE: clean {clean:.4}°, 2 % wild robust {wild_robust:.4}° \
         ({:.2}×), plain {wild_plain:.3}°; left out: {left_clean} of {rows} clean rows, \
         {left_wild} with about {} wild",
        motion.motion,
        wild_robust / clean,
        rows / 50
    );
    assert!(wild_robust <= 1.3 * clean, "{wild_robust} vs {clean}");
    assert!(
        wild_plain > 3.0 * clean,
        "the contamination is harmless: {wild_plain}"
    );
    assert!(left_clean <= 3 * rows / 1000 + 1, "{left_clean} of {rows}");
}

//! NCV with clock offsets (math.md §11, "Clock offsets with NCV", `ml/motion/ncv_clocks.rs`):
//! the estimate against the dense reference on random fields, and its standard deviations
//! against the spread of the estimates over runs of `async_four`.

use super::motion_reference::*;
use super::*;
use crate::ml::motion::ncv_clocks::retimed;
use crate::motion::{Motion, MotionConfig};
use rand::RngExt;

/// Re-timing moves each row of sensor `i` to `t − δ_i` and keeps every row once, with its
/// target (two here).
#[test]
fn retiming_moves_each_sensors_rows_by_its_offset() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 80.0, 0.5, -4.0);
    let b = straight(20.0, -20.0, 3.0, 1.0);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 20.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0; 3],
        1.0,
        1,
    );
    let delta = [0.0, 0.5, -2.25];
    let (mt, map) = retimed(&m, &delta, 1.0);
    assert_eq!(mt.len(), m.len());
    let mut seen = vec![false; m.len()];
    let time_of_row = |m: &Measurements, j: usize| {
        let u = m.offsets().partition_point(|&o| o <= j) - 1;
        m.unit_time_s(u, 1.0)
    };
    for (jt, &j) in map.iter().enumerate() {
        assert!(!seen[j]);
        seen[j] = true;
        let i = m.sensor_indices()[j] as usize;
        assert_eq!(mt.sensor_indices()[jt] as usize, i);
        let target = |m: &Measurements, j: usize| {
            let u = m.offsets().partition_point(|&o| o <= j) - 1;
            m.target_label(m.unit_keys()[u]).to_owned()
        };
        assert_eq!(target(&mt, jt), target(&m, j));
        assert_eq!(mt.azimuths_rad()[jt], m.azimuths_rad()[j]);
        let moved = time_of_row(&mt, jt) - time_of_row(&m, j);
        assert!((moved + delta[i]).abs() < 1e-9, "{moved} for {}", delta[i]);
    }
}

/// On random fields (PASSREG_NCV_CLOCK_CASES, default 3: two straight targets at 2–5 km/s, random
/// offsets within ±3 s, process noise 1e-2 to 1), the estimate is the fixed point that the
/// dense reference checks independently: its biases are the dense NCV optimum of the rows
/// re-timed by the estimated offsets (to 1e-7°), and there the dense Gauss–Newton step of
/// every offset, in the extrapolation of the rows from their states, is below 0.05 of its
/// standard deviation (the estimate stops at 0.01 of it).
#[test]
fn ncv_clock_offsets_are_the_fixed_point_the_dense_reference_finds() {
    let cases: u64 = count_from_env("PASSREG_NCV_CLOCK_CASES", 3);
    let sensors = biased_paper_sensors();
    for case in 0..cases {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + case);
        let mut path = || {
            straight(
                rng.random_range(20.0..160.0),
                rng.random_range(-60.0..90.0),
                rng.random_range(2.0..4.0) * if rng.random::<bool>() { 1.0 } else { -1.0 },
                rng.random_range(-3.0..3.0),
            )
        };
        let (a, b) = (path(), path());
        let offsets = [
            0.0,
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
        ];
        let q = 10f64.powf(rng.random_range(-2.0..0.0));
        let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 40.0);
        let m = timed(
            &sensors,
            &[("a", &a), ("b", &b)],
            &schedule,
            &offsets,
            1.0,
            case,
        );
        let ncv = MotionConfig {
            motion: Motion::Ncv,
            process_noise: q,
            ..Default::default()
        };
        let e = estimate_with(
            &m,
            &sensors,
            MotionConfig {
                estimate_time_offsets: true,
                ..ncv.clone()
            },
        );
        assert!(e.converged(), "case {case}: {:?}", e.warnings);
        let delta: Vec<f64> = motion_details(&e)
            .time_offset_s
            .iter()
            .map(|d| d.unwrap())
            .collect();
        // The dense NCV optimum of the re-timed rows, with the estimator's merged times.
        let (mt, _) = retimed(&m, &delta, 1.0);
        let groups = motion_details(&estimate_with(&mt, &sensors, ncv))
            .ncv_states
            .clone();
        let mut d = Dense {
            sensors: &sensors,
            m: &mt,
            motion: Motion::Ncv,
            q,
            offset_of: vec![None; 3],
            scan_period: 1.0,
            groups: Some(groups),
            model: None,
        };
        let (theta, _, _) = d.solve_all(truth_start(&d, &[0.0; 3], &[&a, &b]));
        for i in 0..3 {
            let diff = (e.bias_rad[i] - theta[i]).to_degrees().abs();
            assert!(diff < 1e-7, "case {case}, bias {i}: {diff:e}°");
        }
        // The offsets' step there, every other unknown at the dense optimum.
        d.offset_of = vec![None, Some(0), Some(1)];
        let mut with = theta.rows(0, 3).iter().copied().collect::<Vec<_>>();
        with.extend([0.0, 0.0]);
        with.extend(theta.rows(3, theta.len() - 3).iter());
        let (step, cov) = d.step_at(&DVector::from_vec(with));
        for o in 0..2 {
            let z = step[3 + o] / cov[(3 + o, 3 + o)].sqrt();
            let std = motion_details(&e).time_offset_std_s[o + 1].unwrap();
            println!(
                "case {case} (q = {q:.3}): offset {o} {:.4} ± {std:.4} s (truth {:.4}), dense step \
                 {z:.2e} std",
                delta[o + 1],
                offsets[o + 1]
            );
            assert!(z.abs() < 0.05, "case {case}, offset {o}: {z}");
            assert!(
                (delta[o + 1] - offsets[o + 1]).abs() < 5.0 * std,
                "case {case}"
            );
        }
    }
}

/// Over runs of `async_four` (PASSREG_NCV_CLOCK_RUNS, default 8) with `--motion ncv
/// --process-noise 1 --estimate-time-offsets`, every estimate converges without a clock
/// warning, and the errors of the offsets and biases in units of their reported standard
/// deviations have a root mean square within [0.65, 1.5] and a mean within 4/√N. (The
/// joint information of the linearised model alone, without the re-timed estimates'
/// response, gives offsets' standard deviations about 1.8× too small: a root mean square
/// near 1.85. Measured over 60 runs the offsets' root mean square is 1.42 and the biases'
/// 1.07: the offsets' stds are still about 1.4× too narrow, math.md §11.)
#[test]
fn ncv_clock_offsets_have_honest_standard_deviations() {
    let runs: usize = count_from_env("PASSREG_NCV_CLOCK_RUNS", 8);
    let scenario = async_four();
    let truth: Vec<f64> = scenario
        .sensors
        .iter()
        .map(|s| s.bias_rad.unwrap())
        .collect();
    let clocks: Vec<f64> = scenario
        .clocks
        .as_ref()
        .unwrap()
        .iter()
        .map(|c| c.clock_offset_s)
        .collect();
    let cfg = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1.0,
        estimate_time_offsets: true,
        ..Default::default()
    };
    let (mut offsets, mut biases) = (Vec::new(), Vec::new());
    // Runs with a warning from the estimator (these data are right: each is a false alarm).
    let mut warned = 0;
    for run in 0..runs {
        let sim =
            crate::simulation::simulate(&scenario, &mut crate::simulation::run_rng(11, run as u64));
        let e = estimate_with(&sim.measurements, &scenario.sensors, cfg.clone());
        assert!(e.converged(), "run {run}: {:?}", e.warnings);
        warned += usize::from(!e.warnings.is_empty());
        let md = motion_details(&e);
        assert!(md.clock_offset_tests.iter().all(Option::is_none));
        for i in 0..truth.len() {
            biases.push((e.bias_rad[i] - truth[i]) / e.covariance_rad2[(i, i)].sqrt());
            let (d, s) = (
                md.time_offset_s[i].unwrap(),
                md.time_offset_std_s[i].unwrap(),
            );
            if s > 0.0 {
                offsets.push((d - clocks[i]) / s);
            }
        }
    }
    println!("{warned} of {runs} runs with an estimator warning");
    for (what, z) in [("offsets", &offsets), ("biases", &biases)] {
        let k = z.len() as f64;
        let rms = (z.iter().map(|v| v * v).sum::<f64>() / k).sqrt();
        let mean = z.iter().sum::<f64>() / k;
        println!("{what} over {runs} runs: error/std RMS {rms:.3}, mean {mean:.3}");
        assert!((0.65..1.5).contains(&rms), "{what}: {rms}");
        assert!(mean.abs() < 4.0 / k.sqrt(), "{what}: {mean}");
    }
}

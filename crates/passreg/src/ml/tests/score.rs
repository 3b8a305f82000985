//! The score tests of an estimate with a motion model (math.md §11, "Score tests",
//! `ml/motion/score.rs`): the clock offset's score and information against the profile
//! cost's central differences, and the tests' power and false alarms on `async_four`.

use super::motion_reference::*;
use super::*;
use crate::measurements::TimedRecord;
use crate::motion::{Motion, MotionConfig, ScoreTest};
use crate::time::{TimeFormat, Timestamp};

/// `m` with the stamps of `sensor` moved by `by_s` seconds (every other row as it is).
fn shifted(m: &Measurements, sensor: u32, by_s: f64) -> Measurements {
    let mut records = Vec::new();
    for u in 0..m.n_units() {
        let unit = m.unit(u);
        let t = m.unit_timestamp(u).unwrap();
        for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
            let by = if i == sensor {
                (by_s * 1e9).round() as i64
            } else {
                0
            };
            records.push(TimedRecord {
                target: m.target_label(unit.key).to_owned(),
                time: Timestamp(t.0 + by),
                sensor: i as usize,
                azimuth_rad: z,
            });
        }
    }
    Measurements::from_timed_records(m.n_sensors(), &records, TimeFormat::Seconds, None).unwrap()
}

fn clock_test(e: &Estimate, i: usize) -> ScoreTest {
    motion_details(e).clock_offset_tests[i].expect("a clock test")
}

/// The score `g` and efficient information `I` of sensor B's clock
/// offset are the derivatives of the profile cost `c(δ)` (every other unknown
/// re-estimated with B's rows moved to `t − δ`): `g = −c'(0)/2`, `I = c''(0)/2`, by central
/// differences, for CV (to 1e-3 and 2 %); for NCV the score to 2 % (the state's velocity
/// for the row's; its profile cost's second difference is not smooth: moving rows moves
/// the prior's time steps), and as the process noise vanishes its information is CV's
/// (to 1 %).
#[test]
fn clock_offset_score_is_the_profile_cost_derivative() {
    let sensors = biased_paper_sensors();
    let a = straight(130.0, 30.0, 0.0, -0.5);
    let b = straight(50.0, -50.0, 0.3, 0.2);
    let schedule = async_schedule(&[1.0, 1.3, 0.7], &[0.0, 0.21, 0.47], 120.0);
    let m = timed(
        &sensors,
        &[("a", &a), ("b", &b)],
        &schedule,
        &[0.0, 0.4, 0.0],
        1.0,
        3,
    );
    let mut cv_information = 0.0;
    for (motion, tol_g, tol_i) in [(Motion::Cv, 1e-3, 0.02), (Motion::Ncv, 0.02, f64::NAN)] {
        let cfg = MotionConfig {
            motion,
            process_noise: 1e-4,
            ..Default::default()
        };
        let cost = |by: f64| {
            let e = estimate_with(&shifted(&m, 1, -by), &sensors, cfg.clone());
            assert!(e.converged());
            e.cost.unwrap()
        };
        let e = estimate_with(&m, &sensors, cfg.clone());
        let t = clock_test(&e, 1);
        let (g, info) = (t.score, t.information);
        let h = 0.01;
        let (cm, c0, cp) = (cost(-h), e.cost.unwrap(), cost(h));
        let g_fd = -(cp - cm) / (4.0 * h);
        let i_fd = (cp - 2.0 * c0 + cm) / (2.0 * h * h);
        println!(
            "{motion:?}: score {g:.5e} vs {g_fd:.5e}, information {info:.5e} vs {i_fd:.5e}, \
             offset {:+.3} ± {:.3} s, p {:.1e}",
            t.size, t.std, t.p_value
        );
        assert!(
            (g - g_fd).abs() <= tol_g * g_fd.abs(),
            "{motion:?}: {g} {g_fd}"
        );
        if motion == Motion::Cv {
            assert!(
                (info - i_fd).abs() <= tol_i * i_fd,
                "{motion:?}: {info} {i_fd}"
            );
            cv_information = info;
        }
        assert!(motion_details(&e).clock_offset_tests[0].is_none());
    }
    let stiff = MotionConfig {
        motion: Motion::Ncv,
        process_noise: 1e-10,
        ..Default::default()
    };
    let info = clock_test(&estimate_with(&m, &sensors, stiff), 1).information;
    println!("NCV at q = 1e-10: information {info:.5e} against CV's {cv_information:.5e}");
    assert!(
        (info / cv_information - 1.0).abs() < 0.01,
        "{info} {cv_information}"
    );
}

/// Runs of `async_four` (PASSREG_SCORE_RUNS, default 12) estimated without offsets: the
/// runs in which some sensor's clock test (or σ test) has p below 1e-3.
fn flagged_runs(
    scenario: &Scenario,
    motion: Motion,
    runs: usize,
    scale_sigma_of: Option<usize>,
) -> (usize, usize) {
    let mut clock = 0;
    let mut sigma = 0;
    for run in 0..runs {
        let sim =
            crate::simulation::simulate(scenario, &mut crate::simulation::run_rng(7, run as u64));
        let mut sensors = scenario.sensors.clone();
        if let Some(i) = scale_sigma_of {
            // The sensor is twice as noisy as its file says.
            sensors[i].sigma_rad /= 2.0;
        }
        let cfg = MotionConfig {
            motion,
            process_noise: 1.0,
            ..Default::default()
        };
        let e = estimate_with(&sim.measurements, &sensors, cfg);
        let d = motion_details(&e);
        let significant = |t: &Option<ScoreTest>| t.is_some_and(|t| t.p_value < 1e-3);
        clock += usize::from(d.clock_offset_tests.iter().any(significant));
        sigma += usize::from(d.sigma_scale_tests.iter().any(significant));
    }
    (clock, sigma)
}

/// `async_four` (clock offsets +2, −3, +4.5 s) estimated with `cv` or `ncv` and no offsets:
/// the clock test fires in every run; with the offsets zeroed it fires in at most one of
/// the runs (0.3 % expected at p < 1e-3 for three sensors), as the σ test does; with one
/// sensor twice as noisy as its σ, the σ test fires in every run.
#[test]
fn score_tests_find_what_was_left_out_and_only_that() {
    let runs: usize = count_from_env("PASSREG_SCORE_RUNS", 12);
    let offset = async_four();
    let mut right = offset.clone();
    for c in right.clocks.as_mut().unwrap() {
        c.clock_offset_s = 0.0;
    }
    for motion in [Motion::Cv, Motion::Ncv] {
        let (found, _) = flagged_runs(&offset, motion, runs, None);
        let (false_clock, false_sigma) = flagged_runs(&right, motion, runs, None);
        let (_, found_sigma) = flagged_runs(&right, motion, runs, Some(2));
        println!(
            "{motion:?} over {runs} runs: clock offsets found in {found}, false alarms {false_clock} \
             (clock) and {false_sigma} (σ); a sensor 2 × noisier found in {found_sigma}"
        );
        assert_eq!(found, runs, "{motion:?}");
        assert_eq!(found_sigma, runs, "{motion:?}");
        assert!(false_clock <= 1 + runs / 100, "{motion:?}: {false_clock}");
        assert!(false_sigma <= 1 + runs / 100, "{motion:?}: {false_sigma}");
    }
}

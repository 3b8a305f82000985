//! Exact ML finds the global optimum, or says it may not have: issue 10's cases (large
//! biases, close passes) and a randomized sweep against the optimum started from the true
//! biases (`examples/global_sweep.rs` runs the large version and prints its counts).

#[path = "support/global.rs"]
mod global;

use global::{Outcome, case, judge, judge_with_flags};
use passreg::Estimator;
use passreg::geometry::Point;
use passreg::ml::MlEstimator;
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_trajectory};
use passreg::trajectory::{Trajectory, TrajectoryPoint};
use passreg::{Measurements, Sensor};

fn estimate_errors_deg(sensors: &[Sensor], m: &Measurements) -> (passreg::Estimate, Vec<f64>) {
    let e = MlEstimator::new().estimate(sensors, m).unwrap();
    let err = e
        .bias_rad
        .iter()
        .zip(sensors)
        .map(|(b, s)| passreg::angle::wrap_pi(b - s.bias_rad.unwrap()).to_degrees())
        .collect();
    (e, err)
}

/// Issue 10, case 1: north references off by up to 180° (before: not converged, errors of
/// tens of degrees). Every estimate is now within 5 σ of the truth, converged.
#[test]
fn large_biases_are_found() {
    let paper = Scenario::paper();
    let truth = paper.truth();
    let mut cases: Vec<Vec<Sensor>> = Vec::new();
    let mut a178 = paper.sensors.clone();
    a178[0].bias_rad = Some(178f64.to_radians());
    cases.push(a178);
    let mut five = paper.sensors.clone();
    five.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, None));
    five.push(Sensor::from_degrees("E", -100.0, -50.0, 1.5, None));
    for s in five.iter_mut() {
        s.bias_rad = Some(90f64.to_radians());
    }
    cases.push(five);
    let mut four = paper.sensors.clone();
    four.push(Sensor::from_degrees("D", 200.0, 100.0, 0.8, Some(-60.0)));
    four[1].bias_rad = Some(45f64.to_radians());
    cases.push(four);
    for (c, sensors) in cases.iter().enumerate() {
        for seed in 1..=3 {
            let m =
                simulate_trajectory(sensors, &truth, 1.0, &mut run_rng(seed, 0), |_, _, _| true)
                    .unwrap();
            let (e, err) = estimate_errors_deg(sensors, &m);
            assert!(e.converged(), "case {c} seed {seed}: {:?}", e.termination);
            for (i, (err, std)) in err.iter().zip(e.std_rad().iter()).enumerate() {
                assert!(
                    err.abs() < 5.0 * std.to_degrees(),
                    "case {c} seed {seed} sensor {i}: error {err}° std {}°",
                    std.to_degrees()
                );
            }
            // Reported biases are wrapped to (−180°, 180°].
            assert!(e.bias_rad.iter().all(|b| b.abs() <= std::f64::consts::PI));
        }
    }
}

/// Issue 10, case 3: a track passing 300 m from sensor C once per 100 scans. Before, the
/// iteration count grew with the data (31, 64, 144 without converging for 10², 10³, 10⁴
/// scans); now it stays bounded, at the lowest optimum found by any start. The count holds
/// every iteration of the rounds that leave out bearings whose unit sits on C (math.md
/// §17): 19, 49 and 67 (the first solve alone 19, 16 and 38). The fit is plausible and
/// nothing warns (issue 20: the close passes raised a χ² false alarm at 10⁶ scans, which
/// `cargo run --release -p passreg --example close_pass_study` shows gone).
#[test]
fn close_passes_converge_in_few_iterations() {
    let paper = Scenario::paper();
    for scans in [100usize, 1000, 10_000] {
        let truth = Trajectory {
            points: (1..=scans)
                .map(|k| {
                    let ph = 2.0 * std::f64::consts::PI * k as f64 / 100.0;
                    TrajectoryPoint {
                        target: String::new(),
                        scan: k as i64,
                        position: Point::new(
                            150.0 * ph.sin() + 0.3,
                            -200.0 + 150.0 * (1.0 - ph.cos()),
                        ),
                    }
                })
                .collect(),
        };
        let m = simulate_trajectory(
            &paper.sensors,
            &truth,
            1.0,
            &mut run_rng(1, 0),
            |_, _, _| true,
        )
        .unwrap();
        let (e, err) = estimate_errors_deg(&paper.sensors, &m);
        assert!(e.converged(), "{scans} scans: {:?}", e.termination);
        assert!(
            e.iterations <= 80,
            "{scans} scans: {} iterations",
            e.iterations
        );
        assert!(global::p_value(&e) >= 1e-3, "{scans} scans: χ² p-value");
        assert!(e.warnings.is_empty(), "{scans} scans: {:?}", e.warnings);
        for (err, std) in err.iter().zip(e.std_rad().iter()) {
            assert!(err.abs() < 5.0 * std.to_degrees(), "{scans} scans: {err}°");
        }
    }
}

/// The randomized sweep in small: every estimate is at the truth-started optimum (or
/// lower), or says it may not be; none is wrong without a flag.
#[test]
fn random_geometries_are_right_or_flagged() {
    let cases: u64 = std::env::var("PASSREG_GLOBAL_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    let (mut at, mut false_alarms, mut poorly) = (0, 0, 0);
    for (seed, max_bias) in [(11u64, 15.0), (12, 180.0)] {
        for i in 0..cases {
            let (o, flags) = judge_with_flags(&case(seed, i, max_bias));
            assert_ne!(o, Outcome::WrongUnflagged, "seed {seed}, case {i}");
            at += usize::from(o.at_optimum());
            if o == Outcome::AtOptimumFlagged {
                false_alarms += 1;
                poorly += usize::from(flags.iter().any(|f| f == "poorly_determined"));
            }
        }
    }
    // ≥ 99 % in the large sweep; here a tolerance that still fails on a real regression.
    let all = 2 * cases;
    assert!(at as f64 >= 0.95 * all as f64, "{at} of {all}");
    // Right answers flagged: about 2 % in the large sweeps (9 % before the profile of
    // math.md §9, 7 % of it the condition number alone); here at most 5 %, and the
    // poorly-determined warning on at most 2 %.
    println!("{false_alarms} right answers flagged of {all}, {poorly} poorly determined");
    assert!(
        false_alarms as f64 <= 0.05 * all as f64,
        "{false_alarms} of {all}"
    );
    assert!(poorly as f64 <= 0.02 * all as f64, "{poorly} of {all}");
}

/// The five cases of the 10,000-case sweep (seed 11, ±15°) that were wrong without a flag
/// before the restart after a slow convergence and the search over three pairs: a unit in
/// a worse minimum of its own (cases 963, 5625), a grid on a pair of nearby sensors that
/// missed the basin (1309, 7036), and a far target seen by two nearby sensors (2575); and
/// the two of the ±180° sweep (seed 12), where a better solution found by the search was
/// itself weakly determined and its own least determined direction held the optimum
/// (1217, 1675); and seed 13's case 8139, where a restart needed a second restart, and
/// 1455, three nearly collinear sensors with a rival 40–80° away that the search misses
/// (now a warning: the geometry determines the biases poorly).
#[test]
fn the_sweeps_former_failures_are_right_or_flagged() {
    let cases = [
        (11u64, 963u64, 15.0),
        (11, 1309, 15.0),
        (11, 2575, 15.0),
        (11, 5625, 15.0),
        (11, 7036, 15.0),
        (12, 1217, 180.0),
        (12, 1675, 180.0),
        (13, 8139, 180.0),
        (13, 1455, 180.0),
    ];
    for (seed, i, range) in cases {
        let o = judge(&case(seed, i, range));
        assert_ne!(o, Outcome::WrongUnflagged, "seed {seed}, case {i}");
    }
}

/// Beyond 20,000 units the global search runs on a sample of the units: a north reference
/// off by 178° on 25,000 scans of the paper's track is found all the same.
#[test]
fn large_data_with_a_large_bias_is_found() {
    let paper = Scenario::paper();
    let mut sensors = paper.sensors.clone();
    sensors[0].bias_rad = Some(178f64.to_radians());
    let truth = Trajectory {
        points: (1..=25_000)
            .map(|k| TrajectoryPoint {
                target: String::new(),
                scan: k,
                position: Point::new(
                    130.0 + 150.0 * (0.06 * k as f64).sin(),
                    30.0 - 5.0 * (k % 100) as f64,
                ),
            })
            .collect(),
    };
    let m = simulate_trajectory(&sensors, &truth, 1.0, &mut run_rng(4, 0), |_, _, _| true).unwrap();
    let (e, err) = estimate_errors_deg(&sensors, &m);
    assert!(e.converged(), "{:?}", e.termination);
    let passreg::MethodDetails::Ml(d) = &e.details else {
        panic!("not an ML estimate")
    };
    // The track passes within 1e-3 sensor spreads of C a few times: those bearings are
    // left out (math.md §17; 13 units of 25,000).
    assert!(
        d.global_search && e.units_used >= 24_950,
        "{}",
        e.units_used
    );
    for (err, std) in err.iter().zip(e.std_rad().iter()) {
        assert!(
            err.abs() < 5.0 * std.to_degrees(),
            "{err}° ({:?})",
            e.bias_rad
        );
    }
}

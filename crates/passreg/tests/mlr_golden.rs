//! Golden MLR and modified-MLR estimates, recorded before the restructuring of issue 14
//! (commit 2ab641d) so that any later change to the MLRs (speed, structure) must land on
//! the same numbers to 1e-12°. `PASSREG_PRINT_GOLDEN=1 cargo test --test mlr_golden --
//! --nocapture` prints the current values in the form of the table below.

use passreg::Config;
use passreg::mlr::MlrConfig;
use passreg::scenario::{Scenario, load_scenario};
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Estimate, Estimator};

/// (scenario, seed, run, modified, epsilon_deg)
const CASES: [(&str, u64, u64, bool, f64); 10] = [
    ("paper", 2007, 0, false, 0.0107),
    ("paper", 2007, 0, true, 0.0107),
    ("paper", 2007, 1, false, 1e-3),
    ("paper", 2007, 1, true, 1e-3),
    ("paper", 11, 5, true, 1e-6),
    ("four_sensors", 3, 0, false, 1e-3),
    ("four_sensors", 3, 0, true, 1e-3),
    ("baseline_linger", 5, 0, true, 0.0107),
    ("baseline_linger", 5, 6, false, 0.0107),
    ("baseline_linger", 5, 3, true, 1e-4),
];

fn run_case(case: (&str, u64, u64, bool, f64)) -> (Scenario, Estimate) {
    let (name, seed, run, modified, eps) = case;
    let scenario = load_scenario(name).unwrap();
    let m = simulate_measurements(&scenario, &mut run_rng(seed, run));
    let config = if modified {
        MlrConfig::modified()
    } else {
        MlrConfig::mlr()
    };
    let est = config
        .epsilon_rad(eps.to_radians())
        .check()
        .unwrap()
        .estimate(&scenario.sensors, &m)
        .unwrap();
    (scenario, est)
}

/// Per case: biases (radians), iterations, substituted and skipped unit counts.
type Golden = (&'static [f64], usize, usize, usize);

const GOLDEN: [Golden; 10] = include!("golden/mlr.in");

#[test]
fn mlr_estimates_are_the_recorded_ones() {
    let print = std::env::var_os("PASSREG_PRINT_GOLDEN").is_some();
    if print {
        println!("[");
    }
    for (c, case) in CASES.iter().enumerate() {
        let (_, e) = run_case(*case);
        if print {
            let b: Vec<String> = e.bias_rad.iter().map(|v| format!("{v:?}")).collect();
            println!(
                "    (&[{}], {}, {}, {}),",
                b.join(", "),
                e.iterations,
                e.substituted_units().len(),
                e.skipped_units().len()
            );
            continue;
        }
        let (bias, iterations, substituted, skipped) = GOLDEN[c];
        for (i, (&got, &want)) in e.bias_rad.iter().zip(bias).enumerate() {
            assert!(
                (got - want).abs() <= 1e-12f64.to_radians(),
                "case {case:?}, sensor {i}: {got:?} vs {want:?} rad"
            );
        }
        assert_eq!(e.iterations, iterations, "case {case:?}");
        assert_eq!(e.substituted_units().len(), substituted, "case {case:?}");
        assert_eq!(e.skipped_units().len(), skipped, "case {case:?}");
    }
    if print {
        println!("]");
    }
}

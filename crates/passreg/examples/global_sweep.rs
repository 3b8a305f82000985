//! The global-optimum sweep of issue 10: exact ML on random geometries (3–6 sensors, one or
//! two straight targets across the field, biases uniform in ±B degrees), each judged
//! against the optimum started from the true biases. Prints the counts and the cases that
//! are wrong without saying so.
//!
//! ```text
//! cargo run --release -p passreg --example global_sweep -- [CASES] [SEED] [MAX_BIAS_DEG]
//! ```

#[path = "../tests/support/global.rs"]
mod global;

use std::collections::BTreeMap;

use global::{Outcome, case, judge_in_full};
use rayon::prelude::*;

/// A case's outcome, its flags and its condition number.
type Judged = (Outcome, Vec<String>, f64);

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cases: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let max_bias: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(180.0);
    let t0 = std::time::Instant::now();
    let judged: Vec<(u64, Judged)> = (0..cases)
        .into_par_iter()
        .map(|i| (i, judge_in_full(&case(seed, i, max_bias))))
        .collect();
    let outcomes: Vec<(u64, Outcome)> = judged.iter().map(|(i, (o, ..))| (*i, *o)).collect();
    // The scaled condition numbers of the right answers and of the others.
    let bands = [1e3, 1e4, 1e5, f64::INFINITY];
    let mut right = [0usize; 4];
    for (_, (o, _, c)) in &judged {
        if o.at_optimum() && *c > 100.0 {
            right[bands.iter().position(|b| c < b).unwrap_or(3)] += 1;
        }
    }
    println!("  right answers of condition number 1e2–1e3, 1e3–1e4, 1e4–1e5, beyond: {right:?}");
    for (i, (o, flags, c)) in &judged {
        if !o.at_optimum() && *o != Outcome::NotObservable {
            println!("  not at the optimum: case {i}, condition {c:.3e}, flags {flags:?}");
        }
    }
    // What flags the right answers (false alarms), by kind.
    let mut false_alarms: BTreeMap<&str, usize> = BTreeMap::new();
    for (_, (o, flags, _)) in &judged {
        if *o == Outcome::AtOptimumFlagged {
            for f in flags {
                *false_alarms.entry(f.as_str()).or_default() += 1;
            }
        }
    }
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for (_, o) in &outcomes {
        *counts.entry(format!("{o:?}")).or_default() += 1;
    }
    println!(
        "{cases} cases, seed {seed}, biases within ±{max_bias}°, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    for (k, v) in &counts {
        println!(
            "  {k:<16} {v:>7} ({:.2} %)",
            100.0 * *v as f64 / cases as f64
        );
    }
    for (k, v) in &false_alarms {
        println!(
            "  right answer flagged by {k:<20} {v:>7} ({:.2} %)",
            100.0 * *v as f64 / cases as f64
        );
    }
    let decided = outcomes
        .iter()
        .filter(|(_, o)| *o != Outcome::NotObservable)
        .count();
    let at = outcomes.iter().filter(|(_, o)| o.at_optimum()).count();
    println!(
        "  at the truth-started optimum or lower: {at} of {decided} observable ({:.2} %)",
        100.0 * at as f64 / decided.max(1) as f64
    );
    for (i, o) in &outcomes {
        if *o == Outcome::WrongUnflagged {
            println!("  wrong without a flag: case {i}");
        }
    }
}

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

use global::{Outcome, case, judge};
use rayon::prelude::*;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cases: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let max_bias: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(180.0);
    let t0 = std::time::Instant::now();
    let outcomes: Vec<(u64, Outcome)> = (0..cases)
        .into_par_iter()
        .map(|i| (i, judge(&case(seed, i, max_bias))))
        .collect();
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

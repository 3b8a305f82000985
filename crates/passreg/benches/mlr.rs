//! Criterion benchmarks of MLR and the modified MLR (math.md §4–5).
//!
//! ```text
//! cargo bench -p passreg --bench mlr                 # both
//! cargo bench -p passreg --bench mlr -- mmlr/paper   # one
//! ```
//!
//! * `mlr/paper`, `mmlr/paper`: the paper's scenario (3 sensors × 100 scans, one data set
//!   of `run_rng(1, 0)`, ε = 0.0107° as in the scenario), one estimate. Compare with
//!   `cargo bench -p passreg --bench ml -- ml/paper`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use passreg::mlr::MlrConfig;
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Config, Estimator};

fn paper(c: &mut Criterion) {
    let scenario = Scenario::paper();
    let m = simulate_measurements(&scenario, &mut run_rng(1, 0));
    let epsilon = scenario.epsilon_rad.expect("the paper's ε");
    for (name, config) in [
        ("mlr/paper", MlrConfig::mlr()),
        ("mmlr/paper", MlrConfig::modified()),
    ] {
        let est = config.epsilon_rad(epsilon).check().unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                est.estimate(black_box(&scenario.sensors), black_box(&m))
                    .unwrap()
            })
        });
    }
}

criterion_group!(benches, paper);
criterion_main!(benches);

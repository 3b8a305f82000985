//! Criterion benchmarks of exact ML with a motion model on asynchronous data (issue 11):
//! ten constant-velocity targets seen by five asynchronous sensors (`tests/support/timed.rs`).
//!
//! ```text
//! cargo bench -p passreg --bench motion                    # everything
//! cargo bench -p passreg --bench motion -- motion/cv       # one model
//! ```
//!
//! * `motion/cv/<rows>`, `motion/ncv/<rows>`: one estimate of 10⁴, 10⁵ and 10⁶
//!   measurements (throughput in measurements, for the cost per measurement: linear when
//!   the time per element stays flat). Targets of the issue: 10⁶ in ≤ 0.5 s (cv) and ≤ 2 s
//!   (ncv) on the 2-core machine.

#[path = "../tests/support/timed.rs"]
mod timed;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use passreg::Config;
use passreg::Estimator;
use passreg::ml::MlConfig;
use passreg::motion::{Motion, MotionConfig};

fn motion(c: &mut Criterion) {
    let sensors = timed::sensors();
    for model in [Motion::Cv, Motion::Ncv] {
        let est = MlConfig::default()
            .motion(MotionConfig {
                motion: model,
                process_noise: 1e-6,
                ..Default::default()
            })
            .check()
            .unwrap();
        let mut g = c.benchmark_group(format!("motion/{}", model.name()));
        g.sample_size(10).measurement_time(Duration::from_secs(8));
        for rows in [10_000usize, 100_000, 1_000_000] {
            let m = timed::simulate(rows, 1);
            g.throughput(Throughput::Elements(m.len() as u64));
            g.bench_with_input(BenchmarkId::from_parameter(rows), &m, |b, m| {
                b.iter(|| est.estimate(black_box(&sensors), black_box(m)).unwrap())
            });
        }
        g.finish();
    }
}

criterion_group!(benches, motion);
criterion_main!(benches);

//! Criterion benchmarks of the map layers (math.md §16).
//!
//! ```text
//! cargo bench -p passreg --bench map                       # every layer
//! cargo bench -p passreg --bench map -- map/placement_200  # the issue's figure
//! ```
//!
//! The paper's sensors and its 100-scan trajectory, over the area `passreg map` frames
//! around them by default, on the current rayon pool (every core):
//!
//! * `map/placement_200`: the placement layer on a 200 × 200 grid (target: ≤ 2 s);
//! * `map/calibration_200`, `map/position_200`, `map/crossing_200`: the other layers on
//!   the same grid.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use passreg::map::{Area, Grid, calibration, crossing, placement, position};
use passreg::scenario::Scenario;

fn layers(c: &mut Criterion) {
    let paper = Scenario::paper();
    let (sensors, truth) = (&paper.sensors, paper.truth());
    let area = Area::around(
        sensors
            .iter()
            .map(|s| s.position)
            .chain(truth.points.iter().map(|p| p.position)),
    )
    .unwrap();
    let grid = Grid::new(area, 200).unwrap();
    let sigma = 1f64.to_radians();
    let mut g = c.benchmark_group("map");
    g.sample_size(10);
    g.bench_function("placement_200", |b| {
        b.iter(|| placement(black_box(sensors), &truth, &grid, sigma, None).unwrap())
    });
    g.bench_function("calibration_200", |b| {
        b.iter(|| calibration(black_box(sensors), &truth, &grid, None).unwrap())
    });
    g.bench_function("position_200", |b| {
        b.iter(|| position(black_box(sensors), &grid, Some(1f64.to_radians())).unwrap())
    });
    g.bench_function("crossing_200", |b| {
        b.iter(|| crossing(black_box(sensors), &grid, (0, 1), 10.0).unwrap())
    });
    g.finish();
}

criterion_group!(benches, layers);
criterion_main!(benches);

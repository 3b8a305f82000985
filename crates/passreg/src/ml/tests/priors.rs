//! The global blocks' prior hook in the solver: a quadratic prior on the biases enters the
//! cost, the step and the information.

use super::globals::{AzimuthBiases, BiasPrior, Globals};
use super::*;

/// The paper's units at their starts, ready for a solve.
fn solve(s: &[Sensor], m: &Measurements, prior: Option<BiasPrior>) -> solver::Solution<UnitState> {
    let blocks = UnitPositions::new(s, m, false);
    let offsets = m.offsets();
    let units: Vec<u32> = (0..m.n_units())
        .filter(|&u| offsets[u + 1] - offsets[u] >= 3)
        .map(|u| u as u32)
        .collect();
    let mut starts = vec![None; units.len()];
    blocks.starts(&units, &mut starts, None, false);
    let mut cur: Vec<UnitState> = units
        .iter()
        .zip(&starts)
        .filter_map(|(&unit, st)| {
            st.map(|st| UnitState {
                unit,
                x: st.x,
                anchor: st.x,
                ..Default::default()
            })
        })
        .collect();
    blocks.assign_offsets(&mut cur);
    let n = s.len();
    let mut ev = Evaluator::new(&blocks, &cur, n, false);
    let mut biases = AzimuthBiases::new(s, 1e-11);
    biases.prior = prior;
    let globals = Globals::new(vec![&biases]);
    let settings = solver::Settings {
        max_iterations: 100,
        cost_tolerance: 0.0,
        initial_damping: 1e-3,
        fast: true,
    };
    let rows = blocks.rows();
    solver::Solver::new(
        &mut ev,
        &globals,
        cur,
        vec![0.0; n],
        rows,
        settings,
        Vec::new(),
        0,
    )
    .unwrap()
    .run()
}

/// A prior `(β_0 − μ)² w` moves the estimate as the Gaussian update of the linearised
/// problem says, `β̂' − β̂ = (J + P)⁻¹ P (μ − β̂)` (to the problem's small nonlinearity),
/// pins `β_0` when it is strong, and its weight is part of the information.
#[test]
fn bias_prior_enters_the_solve() {
    let (s, m) = super::estimates::golden_case(0);
    let plain = solve(&s, &m, None);
    assert!(plain.termination.is_converged());
    let n = s.len();
    let mu = plain.beta[0] + 0.01;
    let w0 = plain.information[(0, 0)];
    let prior = |w: f64| BiasPrior {
        mean: vec![mu, 0.0, 0.0],
        weight: vec![w, 0.0, 0.0],
    };
    let with = solve(&s, &m, Some(prior(w0)));
    assert!(with.termination.is_converged());
    let mut p = DMatrix::zeros(n, n);
    p[(0, 0)] = w0;
    let shift = (&plain.information + &p).try_inverse().unwrap()
        * (&p * DVector::from_fn(n, |i, _| if i == 0 { mu - plain.beta[0] } else { 0.0 }));
    for i in 0..n {
        let got = with.beta[i] - plain.beta[i];
        assert!(
            (got - shift[i]).abs() < 2e-2 * shift.amax(),
            "sensor {i}: {got} vs {}",
            shift[i]
        );
    }
    let d = with.information[(0, 0)] - plain.information[(0, 0)];
    // The data part moves with the point (by 0.4 % here).
    assert!((d - w0).abs() < 1e-2 * w0, "{d} vs {w0}");
    assert!(with.cost > plain.cost);
    let pinned = solve(&s, &m, Some(prior(1e6 * w0)));
    assert!(pinned.termination.is_converged());
    assert!((pinned.beta[0] - mu).abs() < 1e-5 * 0.01);
}

/// The prior of the sensors: each sensor's own std and mean, else the flag's std and mean
/// 0; the search window is `μ ± 4 s` (wrapped), and sensors without a prior are free.
#[test]
fn bias_prior_of_the_sensors_and_its_window() {
    let mut s: Vec<Sensor> = ["A", "B", "C"]
        .iter()
        .map(|&id| Sensor::from_degrees(id, 0.0, 0.0, 1.0, None))
        .collect();
    assert!(BiasPrior::of(&s, None).is_none());
    s[1].bias_prior_std_rad = Some(0.5);
    s[1].bias_prior_mean_rad = Some(0.25);
    let only_b = BiasPrior::of(&s, None).unwrap();
    assert_eq!(only_b.mean, vec![0.0, 0.25, 0.0]);
    assert_eq!(only_b.weight, vec![0.0, 4.0, 0.0]);
    assert!(only_b.within_window(&[3.0, 0.25 + 1.99, -3.0]));
    assert!(!only_b.within_window(&[0.0, 0.25 + 2.01, 0.0]));
    assert!(!only_b.within_window(&[0.0, 0.25 - 2.01, 0.0]));
    let all = BiasPrior::of(&s, Some(0.1)).unwrap();
    assert_eq!(all.mean, vec![0.0, 0.25, 0.0]);
    assert!((all.weight[0] - 100.0).abs() < 1e-9 && all.weight[1] == 4.0);
    assert!(all.within_window(&[0.39, 0.0, -0.39]));
    assert!(!all.within_window(&[0.41, 0.0, 0.0]));
    // Wrapped: a bias near ±π is near a mean near ∓π.
    s[0].bias_prior_mean_rad = Some(3.1);
    let wrapped = BiasPrior::of(&s, Some(0.1)).unwrap();
    assert!(wrapped.within_window(&[-3.1, 0.0, 0.0]));
}

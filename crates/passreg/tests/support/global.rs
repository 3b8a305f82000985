//! Random geometries for the global-optimum sweep (shared through `#[path]` by the
//! `global_start` test and the `global_sweep` example): 3–6 sensors in a 600 km square,
//! biases drawn from a given range, one or two targets flying straight across the field.
#![allow(dead_code)]

use passreg::geometry::Point;
use passreg::ml::MlConfig;
use passreg::simulation::{run_rng, simulate_trajectory};
use passreg::trajectory::{Trajectory, TrajectoryPoint};
use passreg::{Config, Estimate, Estimator, Measurements, Sensor};
use rand::RngExt;

/// One random case.
pub struct Case {
    pub sensors: Vec<Sensor>,
    pub measurements: Measurements,
}

/// Case `index` of the sweep with seed `seed`, biases uniform in ±`max_bias_deg`.
pub fn case(seed: u64, index: u64, max_bias_deg: f64) -> Case {
    let mut rng = run_rng(seed, index);
    let n = rng.random_range(3..=6usize);
    let sensors: Vec<Sensor> = (0..n)
        .map(|i| {
            Sensor::from_degrees(
                format!("S{i}"),
                rng.random_range(-300.0..300.0),
                rng.random_range(-300.0..300.0),
                rng.random_range(0.3..2.0),
                Some(rng.random_range(-max_bias_deg..=max_bias_deg)),
            )
        })
        .collect();
    let targets = rng.random_range(1..=2usize);
    let mut points = Vec::new();
    for t in 0..targets {
        // A straight track across the field: from one side of the square to the other.
        let a = Point::new(
            rng.random_range(-400.0..400.0),
            rng.random_range(-400.0..-250.0),
        );
        let b = Point::new(
            rng.random_range(-400.0..400.0),
            rng.random_range(250.0..400.0),
        );
        let (from, to) = if rng.random_bool(0.5) { (a, b) } else { (b, a) };
        let (from, to) = if rng.random_bool(0.5) {
            (from, to)
        } else {
            (Point::new(from.y, from.x), Point::new(to.y, to.x))
        };
        let scans = rng.random_range(40..=120i64);
        for k in 0..scans {
            let f = k as f64 / (scans - 1) as f64;
            points.push(TrajectoryPoint {
                target: format!("T{t}"),
                scan: k,
                position: from + (to - from) * f,
            });
        }
    }
    let truth = Trajectory { points };
    let measurements =
        simulate_trajectory(&sensors, &truth, 1.0, &mut rng, |_, _, _| true).unwrap();
    Case {
        sensors,
        measurements,
    }
}

/// What one case gave.
#[derive(Debug, PartialEq, Eq, Clone, Copy)]
pub enum Outcome {
    /// At the optimum started from the truth (or at one of lower cost), nothing flagged.
    AtOptimum,
    /// At that optimum, and flagged all the same (a warning, e.g. several near-equal
    /// optima, or a poor fit).
    AtOptimumFlagged,
    /// Not at that optimum, and the estimate says it may be wrong: not converged, a χ²
    /// p-value below 1e-3 (which the diagnostics turn into a warning), or a warning.
    Flagged,
    /// The data do not determine the biases (an error that says so).
    NotObservable,
    /// A converged, plausible estimate without warnings, of higher cost than the
    /// truth-started optimum and with biases more than 0.01° from it: wrong without saying
    /// so.
    WrongUnflagged,
}

impl Outcome {
    /// At the truth-started optimum or lower.
    pub fn at_optimum(self) -> bool {
        matches!(self, Outcome::AtOptimum | Outcome::AtOptimumFlagged)
    }
}

/// χ² p-value of an estimate's fit.
pub fn p_value(e: &Estimate) -> f64 {
    let dof = e.measurements_used as f64 - 2.0 * e.units_used as f64 - e.bias_rad.len() as f64;
    passreg::diagnostics::chi_square_p_value(e.cost.unwrap(), dof.max(1.0)).unwrap_or(f64::NAN)
}

/// A χ² rise as a bin label: below 25, 100, 1000, or beyond.
fn bin(rise: f64) -> &'static str {
    match rise {
        r if r < 25.0 => "lt25",
        r if r < 100.0 => "lt100",
        r if r < 1000.0 => "lt1000",
        _ => "ge1000",
    }
}

/// The outcome of exact ML on `c` against the optimum started from the true biases.
pub fn judge(c: &Case) -> Outcome {
    judge_with_flags(c).0
}

/// [`judge`], and what flagged the estimate: its warnings' codes, `chi2` for a p-value
/// below 1e-3, `not_converged`.
pub fn judge_with_flags(c: &Case) -> (Outcome, Vec<String>) {
    let (o, flags, _) = judge_in_full(c);
    (o, flags)
}

/// [`judge_with_flags`], and the estimate's scaled condition number (NaN without one).
pub fn judge_in_full(c: &Case) -> (Outcome, Vec<String>, f64) {
    let got = match passreg::ml::MlEstimator::new().estimate(&c.sensors, &c.measurements) {
        Ok(e) => e,
        Err(passreg::Error::NotObservable { .. }) => {
            return (Outcome::NotObservable, Vec::new(), f64::NAN);
        }
        Err(e) => panic!("{e}"),
    };
    let condition = match &got.details {
        passreg::estimator::MethodDetails::Ml(d) => d.condition_number,
        _ => f64::NAN,
    };
    let mut flags: Vec<String> = got.warnings.iter().map(|w| w.code().to_string()).collect();
    // Which reading made a poorly-determined warning (math.md §9): a fall into another
    // basin (with the height of its lowest point on the profile, χ² units) or the
    // condition number alone.
    for w in &got.warnings {
        if w.code() == passreg::warning::WarningCode::PoorlyDetermined {
            let m = w.message();
            let kind = if let Some(rest) = m.split("falls again outwards, to ").nth(1) {
                let rise: f64 = rest
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(f64::NAN);
                flags.push(format!("pd_fall_rise_{}", bin(rise)));
                "falls"
            } else {
                "always"
            };
            flags.push(format!("poorly_determined_{kind}"));
        }
    }
    if p_value(&got) < 1e-3 {
        flags.push("chi2".into());
    }
    if !got.converged() {
        flags.push("not_converged".into());
    }
    flags.sort();
    flags.dedup();
    let flagged = !flags.is_empty();
    let truth: Vec<f64> = c.sensors.iter().map(|s| s.bias_rad.unwrap()).collect();
    let from_truth = MlConfig {
        initial_bias_rad: Some(truth),
        ..MlConfig::default()
    }
    .check()
    .unwrap()
    .estimate(&c.sensors, &c.measurements);
    let at = match from_truth {
        Err(_) => true,
        Ok(reference) => {
            let (cg, cr) = (got.cost.unwrap(), reference.cost.unwrap());
            let apart = got
                .bias_rad
                .iter()
                .zip(reference.bias_rad.iter())
                .map(|(a, b)| passreg::angle::wrap_pi(a - b).abs())
                .fold(0.0, f64::max);
            got.converged() && (cg <= cr * (1.0 + 1e-9) + 1e-9 || apart < 0.01f64.to_radians())
        }
    };
    let outcome = match (at, flagged) {
        (true, false) => Outcome::AtOptimum,
        (true, true) => Outcome::AtOptimumFlagged,
        (false, true) => Outcome::Flagged,
        (false, false) => Outcome::WrongUnflagged,
    };
    (outcome, flags, condition)
}

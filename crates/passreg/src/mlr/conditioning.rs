//! When an MLR estimate must not be returned as an answer (issue 10, items 6–7).
//!
//! Two tests run at the returned estimate, after
//! [`crate::observability::check_observable`]:
//!
//! 1. **Conditioning.** The normalised condition number of the exact bias information
//!    `J_β` at the estimated positions (returned by `check_observable`) above
//!    [`MAX_CONDITION_NUMBER`] is [`Error::NotObservable`] with that number.
//! 2. **Blind spot of the reference pair.** A root of MLR's estimating equation can sit
//!    where the reference points mean nothing: three collinear sensors watching a target
//!    2000 km away (`J_β` at the truth has a normalised condition number of about 1e10)
//!    gave plain MLR a "converged" estimate 95° from the truth, with every bias turned so
//!    that all bearing lines run along the baseline. `J_β` at *those* positions is well
//!    conditioned (about 37), so test 1 cannot see it; but the primary pair is then in
//!    the blind spot (math.md §3) in nearly every unit. When more than
//!    [`MAX_BLIND_SPOT_FRACTION`] of the units used had their reference pair in the blind
//!    spot at the estimate, the estimate is [`Error::NotObservable`]. (The modified MLR
//!    substitutes such pairs and skips the units without a usable one: the same data then
//!    leave it without usable units.) On the paper's scenario the fraction is about 0.05,
//!    on `baseline_linger` 0.4.

use crate::error::{Error, Result};

/// Largest normalised condition number of `J_β` at the estimate accepted as an answer:
/// the library's [`crate::information::ILL_CONDITIONED`] (1e8; it catches the 1.6e10 of
/// the collinear case while the paper (4.5), `baseline_linger` (12) and `four_sensors`
/// (2.5) are far below). MLR refuses such an estimate, having no warnings to carry it.
pub const MAX_CONDITION_NUMBER: f64 = crate::information::ILL_CONDITIONED;

/// Largest fraction of the used units whose reference pair may be in the blind spot at the
/// estimate (module docs).
pub const MAX_BLIND_SPOT_FRACTION: f64 = 0.5;

/// Test 1 of the module docs.
pub(crate) fn check_condition_number(condition_number: f64) -> Result<()> {
    if condition_number <= MAX_CONDITION_NUMBER {
        return Ok(());
    }
    Err(Error::NotObservable {
        reason: format!(
            "the geometry barely determines the biases: the bias information at the \
             estimate has a condition number of {condition_number:.2e} (above \
             {MAX_CONDITION_NUMBER:.0e})"
        ),
        condition_number: Some(condition_number),
    })
}

/// Test 2 of the module docs: `blind` of the `used` units had their reference pair in the
/// blind spot at the estimate.
pub(crate) fn check_blind_spots(blind: usize, used: usize, condition_number: f64) -> Result<()> {
    if used == 0 || (blind as f64) <= MAX_BLIND_SPOT_FRACTION * used as f64 {
        return Ok(());
    }
    Err(Error::NotObservable {
        reason: format!(
            "at the estimate the reference pair is in the blind spot in {blind} of {used} \
             units (its bearing lines meet behind a sensor or cross at less than the minimum \
             crossing angle): MLR's reference points are meaningless there and the estimate \
             cannot be trusted; the geometry may not determine the biases (try the modified \
             MLR or exact ML)"
        ),
        condition_number: Some(condition_number),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::estimator::Estimator;
    use crate::geometry::Point;
    use crate::mlr::MlrConfig;
    use crate::sensor::Sensor;
    use crate::simulation::{run_rng, simulate_trajectory};
    use crate::trajectory::{Trajectory, TrajectoryPoint};

    /// Three collinear sensors (the paper's, moved onto y = −200 km) and the paper's
    /// trajectory moved 2000 km north, compressed into `scans` scans.
    fn collinear_far(scans: usize) -> (Vec<Sensor>, Trajectory) {
        let sensors = vec![
            Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
            Sensor::from_degrees("B", 80.0, -200.0, 1.0, Some(7.0)),
            Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
        ];
        let points = (0..scans)
            .map(|k| {
                let t = (k + 1) as f64 * 100.0 / scans as f64;
                TrajectoryPoint {
                    target: String::new(),
                    scan: k as i64 + 1,
                    position: Point::new(130.0 + 150.0 * (0.06 * t).sin(), 2030.0 - 5.0 * t),
                }
            })
            .collect();
        (sensors, Trajectory { points })
    }

    /// Issue 10 item 7 (small version): MLR must never say "converged" far from the truth
    /// with a small std. Before this test, run 0 with 20 scans gave plain MLR "converged"
    /// with errors of −96°, −89°, −87° and std 0.5°–1.4°.
    #[test]
    fn collinear_far_target_is_never_a_confident_wrong_answer() {
        let mut refused = 0;
        for scans in [20, 100] {
            let (sensors, truth) = collinear_far(scans);
            for run in 0..3 {
                let m =
                    simulate_trajectory(&sensors, &truth, 1.0, &mut run_rng(2, run), |_, _, _| {
                        true
                    })
                    .unwrap();
                for config in [MlrConfig::mlr(), MlrConfig::modified()] {
                    match config.check().unwrap().estimate(&sensors, &m) {
                        Err(Error::NotObservable {
                            condition_number, ..
                        }) => {
                            assert!(condition_number.is_some());
                            refused += 1;
                        }
                        Err(e) => panic!("{e}"),
                        Ok(e) if e.converged() => {
                            let std = e.std_rad();
                            for (i, s) in sensors.iter().enumerate() {
                                let err = (e.bias_rad[i] - s.bias_rad.unwrap()).abs();
                                assert!(
                                    err <= 4.0 * std[i],
                                    "{scans} scans, run {run}, {:?}: sensor {} error {:.1}° \
                                     with std {:.2}° and converged",
                                    e.method,
                                    s.id,
                                    err.to_degrees(),
                                    std[i].to_degrees()
                                );
                            }
                        }
                        Ok(_) => {}
                    }
                }
            }
        }
        assert!(refused >= 3, "{refused}");
    }

    #[test]
    fn thresholds_name_the_condition_number() {
        assert!(check_condition_number(4.5).is_ok());
        match check_condition_number(1.6e10) {
            Err(Error::NotObservable {
                reason,
                condition_number,
            }) => {
                assert_eq!(condition_number, Some(1.6e10));
                assert!(reason.contains("1.60e10"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(check_blind_spots(5, 100, 4.0).is_ok());
        assert!(check_blind_spots(50, 100, 4.0).is_ok());
        assert!(matches!(
            check_blind_spots(51, 100, 4.0),
            Err(Error::NotObservable { .. })
        ));
    }
}

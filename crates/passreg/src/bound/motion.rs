//! The bound on the biases (and clock offsets) with a motion model (math.md §11, "The
//! bound"): the inverse of the reduced information of the motion model's track blocks at
//! the truth, the same expression the estimator's covariance is at its estimate.
//!
//! * **CV**: the truth's least-squares constant-velocity fit per target (exact for a CV
//!   trajectory) gives the states; the information is `V − Σ_j C_jᵀ U_j⁻¹ C_j`.
//! * **NCV**: a posterior (Van Trees) bound: the bearings' information at the true
//!   positions plus the prior's (which depends on the time steps and `q` only), reduced
//!   over every state by the block-tridiagonal elimination. The velocities do not enter
//!   (a bearing's Jacobian depends on the position only).
//!
//! Times are the trajectory's scans times `scan_period_s`, or, for timestamped
//! trajectories, their times on the given [`TimeAxis`] (scans in nanoseconds since its
//! epoch, as [`Measurements`] keeps them).

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::DVector;

use super::Crlb;
use crate::error::{Error, Result};
use crate::information::covariance_from_information;
use crate::measurements::{Measurements, Record};
use crate::motion::MotionConfig;
use crate::sensor::{Sensor, validate_sensors};
use crate::time::TimeAxis;
use crate::trajectory::Trajectory;

/// What the bound with a motion model gives beyond the biases' bound.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionCrlb {
    /// The bound on each sensor's clock offset, seconds (`Some(0)` for the reference,
    /// `None` when offsets are not estimated).
    pub time_offset_std_s: Vec<Option<f64>>,
    /// The scaled condition number of the information of every global unknown.
    pub condition_number: f64,
}

/// The bound of `sensors` for the truth `truth` under the motion options `cfg`
/// (`cfg.motion` must be `cv` or `ncv`): the biases' bound (`units`: units used;
/// `dropped_at_sensor`: 0) and what it gives beyond. Without `measured`, every sensor sees
/// every trajectory point; with it, only the measured (unit, sensor) pairs count, matched
/// to trajectory points by (target, scan or time). `time` is the trajectory's time axis
/// when it has times. With a bias prior, the Bayesian bound (math.md §15).
pub(super) fn crlb_motion(
    sensors: &[Sensor],
    truth: &Trajectory,
    time: Option<TimeAxis>,
    measured: Option<&Measurements>,
    cfg: &MotionConfig,
    bias_prior_std_rad: Option<f64>,
) -> Result<(Crlb, MotionCrlb)> {
    validate_sensors(sensors, "sensors")?;
    cfg.check()?;
    let n = sensors.len();
    // The pairs: a Measurements whose units are the trajectory's points.
    let owned;
    let m: &Measurements = match measured {
        Some(m) => {
            if m.n_sensors() != n {
                return Err(Error::InvalidParameter {
                    name: "measurements".into(),
                    message: format!("refer to {} sensors but {} were given", m.n_sensors(), n),
                });
            }
            m
        }
        None => {
            let records: Vec<Record> = truth
                .points
                .iter()
                .flat_map(|p| {
                    (0..n).map(move |i| Record {
                        target: p.target.clone(),
                        scan: p.scan,
                        sensor: i,
                        azimuth_rad: 0.0,
                    })
                })
                .collect();
            owned = Measurements::from_records(n, &records)
                .map_err(|d| {
                    let r = &records[d.second];
                    Error::input(
                        "trajectory",
                        None,
                        Some(if time.is_some() { "time" } else { "scan" }),
                        format!("repeats a point of target \"{}\"", r.target),
                    )
                })?
                .with_time_axis(time);
            &owned
        }
    };
    let index = truth.index();
    let mut positions = Vec::with_capacity(m.n_units());
    for (ui, u) in m.units().enumerate() {
        let label = m.target_label(u.key);
        // Timestamped measurements and trajectory may have different epochs.
        let key = match (m.time_axis(), time) {
            (Some(a), Some(b)) => u.key.scan + a.epoch.0 - b.epoch.0,
            _ => u.key.scan,
        };
        let what = if time.is_some() { "time" } else { "scan" };
        let p = index.get(&(label, key)).ok_or_else(|| {
            let at = m
                .unit_timestamp(ui)
                .map_or_else(|| u.key.scan.to_string(), |t| t.to_string());
            // Rows stamped by offset clocks miss the true times of the trajectory.
            let hint =
                if m.time_axis().is_some() && sensors.iter().all(|s| s.clock_offset_s.is_none()) {
                    " (the measurements' times are each sensor's clock: for clocks that are off, \
                 give each sensor's offset in a clock_offset_s column of the sensor file, as \
                 passreg simulate writes it)"
                } else {
                    ""
                };
            Error::input(
                "trajectory",
                None,
                Some(what),
                format!(
                    "has no point for target \"{label}\" at {what} {at} of the measurements{hint}"
                ),
            )
        })?;
        positions.push(*p);
    }
    let mut info = crate::nuisance::information::information_at_truth(sensors, m, &positions, cfg)?;
    let prior = super::prior_information(sensors, bias_prior_std_rad);
    super::add_prior(&mut info.0, prior.as_deref());
    let ng = info.0.nrows();
    let names = crate::nuisance::build::global_names(sensors, &info.1);
    let cov = covariance_from_information(
        &info.0,
        &names,
        crate::information::MIN_RECIPROCAL_CONDITION,
    )?;
    let covariance_rad2 = cov.view((0, 0), (n, n)).into_owned();
    let std_rad =
        DVector::from_iterator(n, (0..n).map(|i| covariance_rad2[(i, i)].max(0.0).sqrt()));
    let mut time_offset_std_s = vec![None; n];
    if cfg.estimate_time_offsets {
        for i in 0..n {
            time_offset_std_s[i] = Some(match info.1[i] {
                u32::MAX => 0.0,
                o => cov[(n + o as usize, n + o as usize)].max(0.0).sqrt(),
            });
        }
    }
    debug_assert_eq!(ng, cov.nrows());
    let crlb = Crlb {
        covariance_rad2,
        std_rad,
        units: info.2,
        dropped_at_sensor: 0,
    };
    Ok((
        crlb,
        MotionCrlb {
            time_offset_std_s,
            condition_number: crate::information::scaled_condition_number(&info.0),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;
    use crate::scenario::Scenario;
    use crate::trajectory::TrajectoryPoint;

    fn bound(truth: &Trajectory, motion: Motion, q: f64) -> Vec<f64> {
        let s = Scenario::paper();
        let cfg = MotionConfig {
            motion,
            process_noise: q,
            ..Default::default()
        };
        crlb_motion(&s.sensors, truth, None, None, &cfg, None)
            .unwrap()
            .0
            .std_rad
            .iter()
            .map(|v| v.to_degrees())
            .collect()
    }

    fn assert_close(got: &[f64], want: [f64; 3]) {
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 5e-5, "{got:?} vs {want:?}");
        }
    }

    /// math.md §9's independent reference values.
    #[test]
    fn reproduces_the_reference_bounds() {
        let paper = Scenario::paper().truth();
        assert_close(&bound(&paper, Motion::Ncv, 1.0), [0.1830, 0.1570, 0.2536]);
        assert_close(&bound(&paper, Motion::Ncv, 0.01), [0.1720, 0.1360, 0.2079]);
        let straight = Trajectory {
            points: (1..=100)
                .map(|k| TrajectoryPoint {
                    target: String::new(),
                    scan: k,
                    position: crate::Point::new(130.0, 30.0 - 5.0 * k as f64),
                })
                .collect(),
        };
        assert_close(&bound(&straight, Motion::Cv, 1.0), [0.1213, 0.1258, 0.1682]);
    }
}

//! The Cramér–Rao lower bound of the biases (and clock offsets) at the truth: one entry
//! point, [`bound`], for both target models.
//!
//! * **A free position per unit** (math.md §7, `per_unit.rs`): with `W_k = diag(1/σ_i²)`
//!   over the sensors reporting unit `k` and `A_k` their stacked bearing Jacobians at the
//!   true position,
//!
//!   ```text
//!   J_β = Σ_k ( W_k − W_k A_k (A_kᵀ W_k A_k)⁻¹ A_kᵀ W_k ),    CRLB(β) = J_β⁻¹
//!   ```
//!
//! * **A motion model** (math.md §11, "The bound", `motion.rs`): the inverse of the reduced
//!   information of the model's track blocks at states fitted to the truth (CV: the
//!   least-squares constant-velocity fit; NCV: a posterior bound with the prior's
//!   information), over the biases and, with [`MotionConfig::estimate_time_offsets`], each
//!   sensor's clock offset.
//!
//! A singular or ill-conditioned information is an [`Error::NotObservable`](crate::Error),
//! never numbers.

mod motion;
mod per_unit;

pub use motion::MotionCrlb;
pub use per_unit::Crlb;

use std::borrow::Cow;

use crate::error::Result;
use crate::measurements::Measurements;
use crate::motion::MotionConfig;
use crate::sensor::Sensor;
use crate::time::TimeAxis;
use crate::trajectory::Trajectory;

/// What the bound is taken over (default: every sensor sees every trajectory point, a free
/// position per unit).
#[derive(Clone, Copy, Debug, Default)]
pub struct BoundOptions<'a> {
    /// Only these measured (unit, sensor) pairs count, matched to the trajectory's points by
    /// (target label, scan or time); a measured unit without a point is an error.
    pub measured: Option<&'a Measurements>,
    /// The motion model and its options; `None`, or a configuration that is not active
    /// ([`MotionConfig::is_active`]): a free position per unit.
    pub motion: Option<&'a MotionConfig>,
    /// The trajectory's time axis, when it has times (a timestamped trajectory is matched
    /// to timestamped measurements on their own axis).
    pub time: Option<TimeAxis>,
    /// The std of a Gaussian prior on every bias, radians (a sensor's own
    /// [`Sensor::bias_prior_std_rad`] overrides it): the bound is then the Bayesian one,
    /// `(J + P⁻¹)⁻¹` (math.md §15). Without either, the plain bound.
    pub bias_prior_std_rad: Option<f64>,
}

/// Each sensor's clock offset in nanoseconds (`round(o_i · 10⁹)`, 0 for a sensor without
/// one), or `None` when no sensor has a nonzero offset ([`Sensor::clock_offset_s`]).
fn clock_offsets_ns(sensors: &[Sensor]) -> Option<Vec<i64>> {
    let ns: Vec<i64> = sensors
        .iter()
        .map(|s| (s.clock_offset_s.unwrap_or(0.0) * 1e9).round() as i64)
        .collect();
    ns.iter().any(|&o| o != 0).then_some(ns)
}

/// The diagonal of the prior's information `P⁻¹`, `1/s_i²` per sensor (0 for a sensor
/// without a prior; math.md §15), or `None` when no sensor has a prior.
pub fn prior_information(sensors: &[Sensor], default_std_rad: Option<f64>) -> Option<Vec<f64>> {
    let w: Vec<f64> = sensors
        .iter()
        .map(|s| {
            s.bias_prior_rad(default_std_rad)
                .map_or(0.0, |(_, s)| 1.0 / (s * s))
        })
        .collect();
    w.iter().any(|&v| v > 0.0).then_some(w)
}

/// Adds the prior's information (see [`prior_information`]) to the leading `n × n` block
/// of `info` (the biases come first).
fn add_prior(info: &mut nalgebra::DMatrix<f64>, prior: Option<&[f64]>) {
    for (i, &w) in prior.unwrap_or_default().iter().enumerate() {
        info[(i, i)] += w;
    }
}

/// The bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The bound on the biases.
    pub crlb: Crlb,
    /// With a motion model: the clock offsets' bound and the condition number of every
    /// global unknown's information.
    pub motion: Option<MotionCrlb>,
}

/// The bound of `sensors` for the true trajectory `truth` (module docs), over what
/// `options` says.
pub fn bound(sensors: &[Sensor], truth: &Trajectory, options: &BoundOptions<'_>) -> Result<Bound> {
    // Timestamped measurements are stamped by each sensor's clock; the trajectory is in
    // true time: with the sensors' clock offsets known, their rows move to true time.
    let on_true_time;
    let mut options = *options;
    if let (Some(m), Some(offsets)) = (options.measured, clock_offsets_ns(sensors))
        && m.time_axis().is_some()
    {
        on_true_time = m.to_true_time(&offsets);
        options.measured = Some(&on_true_time);
    }
    let options = &options;
    if let Some(cfg) = options.motion.filter(|c| c.is_active()) {
        let (crlb, motion) = motion::crlb_motion(
            sensors,
            truth,
            options.time,
            options.measured,
            cfg,
            options.bias_prior_std_rad,
        )?;
        return Ok(Bound {
            crlb,
            motion: Some(motion),
        });
    }
    // A timestamped truth keyed on the measurements' time axis.
    let measured_axis = options.measured.and_then(|m| m.time_axis());
    let truth = match (options.time, measured_axis) {
        (Some(from), Some(to)) if from.epoch != to.epoch => {
            Cow::Owned(truth.clone().rebased(from, to))
        }
        _ => Cow::Borrowed(truth),
    };
    Ok(Bound {
        crlb: per_unit::crlb(
            sensors,
            &truth,
            options.measured,
            options.bias_prior_std_rad,
        )?,
        motion: None,
    })
}

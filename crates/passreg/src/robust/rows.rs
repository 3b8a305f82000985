//! The gate of a robust estimate with a motion model (math.md §9 "Robustness", §11): a
//! track ties its target's rows together, so the gate judges rows, not units. A row's
//! residual at the estimate, studentised by its leverage `h_j` (math.md §11,
//! "Leverages"), `t_j² = (r_j/σ_j)² / (1 − h_j)`, is `χ²(1)` on clean data, and the gate
//! of a round is
//!
//! ```text
//! t_j² > s · χ²_{0.999}(1),   s = max(1, median_j(t_j²) / ν̃)
//! ```
//!
//! with the unit gate's scale rule (`s` only shrinks from round to round; the wrapped
//! estimate must compute the leverages, `MotionConfig::leverages`). Every row over
//! the gate is left out (a wild bearing is one row; its target's track stays determined by
//! the others), and what is left out stays out.

use std::collections::BTreeSet;

use super::{GATE_PROBABILITY, MEDIAN_CHI2_1};
use crate::estimator::Estimate;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::stats::chi_square_quantile;

/// The rows (unit index, sensor index) left out by the gate at the motion estimate `est`
/// (rows indexed as in `m`), beside those `dropped` before, and the scale of this round
/// (the smaller of `scale` and the data's); `None` for an estimate without a motion model.
pub(super) fn gate_rows(
    sensors: &[Sensor],
    m: &Measurements,
    est: &Estimate,
    dropped: &BTreeSet<(usize, u32)>,
    scale: f64,
) -> Option<(BTreeSet<(usize, u32)>, f64)> {
    let crate::estimator::MethodDetails::Ml(d) = &est.details else {
        return None;
    };
    let md = d.motion.as_deref()?;
    let offsets = m.offsets();
    let mut rows: Vec<(usize, u32, f64)> = Vec::new();
    for (u, &first) in offsets[..m.n_units()].iter().enumerate() {
        for (k, &i) in m.unit(u).sensors.iter().enumerate() {
            let j = first + k;
            let (r, h) = (
                md.residual_rad.get(j).copied().unwrap_or(f64::NAN),
                md.leverage.get(j).copied().unwrap_or(f64::NAN),
            );
            if dropped.contains(&(u, i)) || !est.bias_rad[i as usize].is_finite() {
                continue;
            }
            if r.is_finite() && h.is_finite() && h < 1.0 {
                let z = r / sensors[i as usize].sigma_rad;
                rows.push((u, i, z * z / (1.0 - h)));
            }
        }
    }
    let mut t2: Vec<f64> = rows.iter().map(|r| r.2).collect();
    t2.sort_by(f64::total_cmp);
    let median = t2.get(t2.len() / 2).copied().unwrap_or(MEDIAN_CHI2_1);
    let scale = scale.min((median / MEDIAN_CHI2_1).max(1.0));
    let limit = scale * chi_square_quantile(GATE_PROBABILITY, 1.0);
    let mut out = dropped.clone();
    out.extend(rows.iter().filter(|r| r.2 > limit).map(|&(u, i, _)| (u, i)));
    Some((out, scale))
}

/// The residuals of the rows `dropped` left out of the motion estimate `est` (whose
/// smoothed tracks it carries), at their targets' tracks: the target's smoothed state
/// nearest in time moved at its velocity to the row's true time `t − δ_i` (exact for CV
/// and a known track's straight legs; for NCV the state's own constant-velocity
/// extrapolation, as its rows are evaluated). Rows of targets without a track keep `NaN`.
pub(super) fn residuals_left_out(
    sensors: &[Sensor],
    m: &Measurements,
    est: &mut Estimate,
    dropped: &BTreeSet<(usize, u32)>,
) {
    let crate::estimator::MethodDetails::Ml(d) = &mut est.details else {
        return;
    };
    let Some(md) = d.motion.as_deref_mut() else {
        return;
    };
    if md.residual_rad.len() != m.len() {
        return;
    }
    let keys = m.unit_keys();
    // The scan period of scan data, from any track point (`time_s = scan · period`).
    let period = md
        .tracks
        .iter()
        .find(|p| keys[p.unit].scan != 0)
        .map_or(1.0, |p| p.time_s / keys[p.unit].scan as f64);
    // Each target's track points by time.
    let mut by_target: std::collections::HashMap<u32, Vec<&crate::motion::TrackPoint>> =
        Default::default();
    for p in &md.tracks {
        by_target.entry(keys[p.unit].target).or_default().push(p);
    }
    for points in by_target.values_mut() {
        points.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }
    let stations = m.station_table(sensors);
    let offsets = m.offsets();
    for &(u, i) in dropped {
        let unit = m.unit(u);
        let Some(k) = unit.sensors.iter().position(|&s| s == i) else {
            continue;
        };
        let Some(points) = by_target.get(&keys[u].target) else {
            continue;
        };
        let delta = md.time_offset_s[i as usize].unwrap_or(0.0);
        let t = m.unit_time_s(u, period) - delta;
        let at = points.partition_point(|p| p.time_s < t);
        let nearest = [at.checked_sub(1), (at < points.len()).then_some(at)]
            .into_iter()
            .flatten()
            .min_by(|&a, &b| {
                (points[a].time_s - t)
                    .abs()
                    .total_cmp(&(points[b].time_s - t).abs())
            });
        let Some(p) = nearest.map(|j| points[j]) else {
            continue;
        };
        let tau = t - p.time_s;
        let x = crate::geometry::Point::new(
            p.state[0] + tau * p.state[1],
            p.state[2] + tau * p.state[3],
        );
        let s = stations.get(unit.stations[k] as usize);
        md.residual_rad[offsets[u] + k] = crate::angle::wrap_pi(
            unit.azimuth_rad[k] - est.bias_rad[i as usize] - s.azimuth_to(&x),
        );
    }
}

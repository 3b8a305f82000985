//! The track blocks of a motion estimate from the measurements (math.md §11): every target's
//! units on the time axis (scans times `scan_period_s`, or seconds), its kind (CV, NCV, known
//! or known with an uncertainty, "Known tracks": the known positions interpolated at the
//! target's times), the targets with too little data left out, and the index of every
//! sensor's clock offset ("Clock offsets").

use crate::config::invalid;
use crate::error::{Error, Result};
use crate::information::SensorTable;
use crate::measurements::Measurements;
use crate::motion::{Motion, MotionConfig, TimeKey};
use crate::nuisance::ncv::group_states;
use crate::nuisance::track::{NO_OFFSET, TargetTrack, TrackKind, Tracks};
use crate::sensor::Sensor;

/// Fewest rows of a target with a motion model (four unknowns and one for the biases).
const MIN_TARGET_ROWS: usize = 5;

/// Linear interpolation of a known track (sorted by time) at `t`: `(x, y, vx, vy)`, or
/// `None` outside its span.
fn interpolate(track: &[(f64, f64, f64)], t: f64) -> Option<[f64; 4]> {
    let k = track.partition_point(|p| p.0 < t);
    if k < track.len() && track[k].0 == t {
        let (a, b) = if k + 1 < track.len() {
            (track[k], track[k + 1])
        } else if k > 0 {
            (track[k - 1], track[k])
        } else {
            return Some([track[k].1, track[k].2, 0.0, 0.0]);
        };
        let d = b.0 - a.0;
        return Some([track[k].1, track[k].2, (b.1 - a.1) / d, (b.2 - a.2) / d]);
    }
    if k == 0 || k == track.len() {
        return None;
    }
    let (a, b) = (track[k - 1], track[k]);
    let d = b.0 - a.0;
    let f = (t - a.0) / d;
    Some([
        a.1 + f * (b.1 - a.1),
        a.2 + f * (b.2 - a.2),
        (b.1 - a.1) / d,
        (b.2 - a.2) / d,
    ])
}

/// The blocks of `m` under `cfg` (targets with too little data left out), and the number
/// of targets dropped.
pub(crate) fn build_tracks<'a>(
    cfg: &MotionConfig,
    sensors: &[Sensor],
    m: &'a Measurements,
    offset_of: Vec<u32>,
) -> Result<(Tracks<'a>, usize)> {
    let n = sensors.len();
    let ng = n + offset_of.iter().filter(|&&o| o != NO_OFFSET).count();
    let times: Vec<f64> = (0..m.n_units())
        .map(|u| m.unit_time_s(u, cfg.scan_period_s))
        .collect();
    let axis = m.time_axis();
    // Known tracks by label: (time s, x, y) sorted.
    let mut known_by: std::collections::HashMap<&str, Vec<(f64, f64, f64)>> = Default::default();
    let mut std_by: std::collections::HashMap<&str, Vec<(f64, f64, f64)>> = Default::default();
    if let Some(k) = &cfg.known_tracks {
        for p in &k.points {
            let t = match (p.at, axis) {
                (TimeKey::Scan(s), None) => s as f64 * cfg.scan_period_s,
                (TimeKey::Time(ts), Some(a)) => a.seconds(ts),
                (TimeKey::Scan(_), Some(_)) => {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("scan"),
                        "has scans but the measurements have times",
                    ));
                }
                (TimeKey::Time(_), None) => {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("time"),
                        "has times but the measurements have scans",
                    ));
                }
            };
            known_by
                .entry(p.target.as_str())
                .or_default()
                .push((t, p.x, p.y));
            if let Some((sx, sy)) = p.std {
                if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0) {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("std_x"),
                        format!(
                            "std_x, std_y ({sx}, {sy}) of target \"{}\" must be > 0",
                            p.target
                        ),
                    ));
                }
                std_by
                    .entry(p.target.as_str())
                    .or_default()
                    .push((t, sx, sy));
            }
        }
        for (label, v) in known_by.iter_mut() {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v.dedup_by(|b, a| a.0 == b.0);
            if let Some(sv) = std_by.get_mut(label) {
                sv.sort_by(|a, b| a.0.total_cmp(&b.0));
                sv.dedup_by(|b, a| a.0 == b.0);
                if sv.len() != v.len() {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("std_x"),
                        format!("target \"{label}\" has std_x, std_y on some points only"),
                    ));
                }
            }
        }
        if cfg.estimate_time_offsets && !std_by.is_empty() {
            return Err(invalid(
                "estimate_time_offsets",
                "is not implemented with uncertain known tracks (std_x, std_y)",
            ));
        }
    }
    let mut known = vec![[0.0; 4]; if known_by.is_empty() { 0 } else { m.n_units() }];
    let mut known_std = vec![[0.0; 2]; if std_by.is_empty() { 0 } else { m.n_units() }];
    let keys = m.unit_keys();
    let offsets = m.offsets();
    let mut targets = Vec::new();
    let mut dropped = 0;
    let mut u = 0;
    while u < keys.len() {
        let t = keys[u].target;
        let mut end = u;
        while end < keys.len() && keys[end].target == t {
            end += 1;
        }
        let label = m.targets()[t as usize].as_str();
        let (kind, units) = match known_by.get(label) {
            Some(track) => {
                // The units inside the known span (contiguous: units are in time order).
                let inside: Vec<usize> = (u..end)
                    .filter(|&k| match interpolate(track, times[k]) {
                        Some(p) => {
                            known[k] = p;
                            true
                        }
                        None => false,
                    })
                    .collect();
                let kind = match std_by.get(label) {
                    Some(sv) => {
                        for &k in &inside {
                            // The std interpolated like the position (x, y ← std_x, std_y).
                            if let Some(v) = interpolate(sv, times[k]) {
                                known_std[k] = [v[0], v[1]];
                            }
                        }
                        TrackKind::KnownStd
                    }
                    None => TrackKind::Known,
                };
                match (inside.first(), inside.last()) {
                    (Some(&a), Some(&b)) => (kind, a..b + 1),
                    _ => (kind, u..u),
                }
            }
            None => match cfg.motion {
                Motion::Cv => (TrackKind::Cv, u..end),
                Motion::Ncv => (
                    TrackKind::Ncv {
                        q: cfg.process_noise,
                    },
                    u..end,
                ),
                Motion::None => {
                    return Err(invalid(
                        "known_tracks",
                        format!(
                            "have no points of target \"{label}\": give a motion model (cv or \
                             ncv) for the targets that are not known"
                        ),
                    ));
                }
            },
        };
        let rows = offsets[units.end] - offsets[units.start];
        let enough = match kind {
            TrackKind::Known | TrackKind::KnownStd => rows > 0,
            _ => units.len() >= 2 && rows >= MIN_TARGET_ROWS,
        };
        if enough {
            let t0 = units.clone().map(|k| times[k]).sum::<f64>() / units.len() as f64;
            // NCV: one state per unit until the start merges close times (ncv.rs).
            let (state_first, state_time) = match kind {
                TrackKind::Ncv { .. } => group_states(&times[units.clone()], units.start, &[]),
                _ => (Vec::new(), Vec::new()),
            };
            targets.push(TargetTrack {
                kind,
                units,
                t0,
                state_first,
                state_time,
            });
        } else {
            dropped += 1;
        }
        u = end;
    }
    let azimuths = m.azimuths_rad();
    let trig = azimuths.iter().map(|&z| crate::angle::sin_cos(z)).collect();
    Ok((
        Tracks {
            table: SensorTable::of_stations(m.station_table(sensors)),
            n,
            ng,
            newton: ng == n,
            offset_of,
            offsets,
            sensors: m.sensor_indices(),
            stations: m.station_indices(),
            trig,
            times,
            known,
            known_std,
            targets,
        },
        dropped,
    ))
}

/// The offset index of every sensor: none without offsets; else every sensor but the
/// reference (the first, or [`MotionConfig::time_reference`]) in order.
pub(crate) fn offsets_of(mc: &MotionConfig, sensors: &[Sensor]) -> Result<Vec<u32>> {
    let reference = match &mc.time_reference {
        Some(id) => sensors
            .iter()
            .position(|s| &s.id == id)
            .ok_or_else(|| invalid("time_reference", format!("no sensor has the id \"{id}\"")))?,
        None => 0,
    };
    let mut offset_of = vec![NO_OFFSET; sensors.len()];
    if mc.estimate_time_offsets {
        let mut o = 0;
        for (i, slot) in offset_of.iter_mut().enumerate() {
            if i != reference {
                *slot = o;
                o += 1;
            }
        }
    }
    Ok(offset_of)
}

/// Names of the global unknowns for the observability messages: the sensors, then
/// "time offset of …".
pub(crate) fn global_names(sensors: &[Sensor], offset_of: &[u32]) -> Vec<Sensor> {
    let mut names = sensors.to_vec();
    for (i, &o) in offset_of.iter().enumerate() {
        if o != NO_OFFSET {
            let mut s = sensors[i].clone();
            s.id = format!("time offset of {}", sensors[i].id);
            names.push(s);
        }
    }
    names
}

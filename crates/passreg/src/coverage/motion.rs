//! Sensors with and without data a motion model can use (math.md §11, "Sensors without
//! data"), and estimating with those that have it.
//!
//! With a motion model a unit needs no three bearings: a target's track ties its units
//! together. A sensor's bias is determined by its rows of a target the estimate uses (not
//! left out for too little data, inside a known track's times) that is known, or that
//! another sensor also sees. The bearings of a CV or NCV target that one sensor alone sees
//! say nothing on its bias: turning the whole track about the sensor turns every bearing by
//! the same angle (and leaves the NCV prior, which is isotropic, unchanged), so the bias and
//! the track's direction are one unknown. No cascade follows: leaving such a sensor out
//! removes only its own targets and rows of targets left out, so every other target stays
//! as it was.

use crate::config::invalid;
use crate::error::{Error, Result};
use crate::estimator::Estimate;
use crate::measurements::Measurements;
use crate::motion::MotionConfig;
use crate::nuisance::build::build_tracks;
use crate::nuisance::track::{NO_OFFSET, TrackKind};
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

use super::{CoveredEstimate, sensor_names, subset_of};

/// What the motion model lacks for a sensor's rows of one target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Lack {
    /// A CV or NCV target no other sensor sees.
    Alone,
    /// A target left out: too little data for the motion model.
    LeftOut,
    /// A known target whose known times the rows lie outside of.
    OutsideKnown,
}

impl Lack {
    const ALL: [Lack; 3] = [Lack::Alone, Lack::LeftOut, Lack::OutsideKnown];

    /// Said of the targets `labels`.
    fn say(self, labels: &[String]) -> String {
        let t = if labels.len() == 1 {
            "target"
        } else {
            "targets"
        };
        let names = labels.join(", ");
        match self {
            Lack::Alone => format!("{t} {names}, which no other sensor sees"),
            Lack::LeftOut => format!(
                "{t} {names}, left out (too little data for the motion model: at least two \
                 times and five rows)"
            ),
            Lack::OutsideKnown => format!("{t} {names}, outside the known track's times"),
        }
    }
}

/// A target's label as messages name it.
fn label(m: &Measurements, t: usize) -> String {
    match m.targets()[t].as_str() {
        "" => "(unnamed)".into(),
        l => l.to_owned(),
    }
}

/// Per sensor, `None` when a motion estimate with `mc` can determine its bias (module
/// docs), else why not, as a sentence part naming the sensor (`"E: no rows"`, `"F: its
/// rows are all of target T9, which no other sensor sees …"`). Errors: those of building
/// the track blocks (known tracks that do not fit the measurements).
pub fn motion_coverage(
    mc: &MotionConfig,
    sensors: &[Sensor],
    m: &Measurements,
) -> Result<Vec<Option<String>>> {
    let n = sensors.len();
    let (tracks, _) = build_tracks(mc, sensors, m, vec![NO_OFFSET; n])?;
    let keys = m.unit_keys();
    let offsets = m.offsets();
    let sensor_of = m.sensor_indices();
    let nt = m.targets().len();
    // Per target used: whether it is known; per row: whether a used track holds it.
    let mut used: Vec<Option<bool>> = vec![None; nt];
    let mut in_use = vec![false; m.len()];
    for tr in &tracks.targets {
        if tr.units.is_empty() {
            continue;
        }
        let t = keys[tr.units.start].target as usize;
        used[t] = Some(matches!(tr.kind, TrackKind::Known | TrackKind::KnownStd));
        in_use[offsets[tr.units.start]..offsets[tr.units.end]].fill(true);
    }
    // Per target, the sensors of its used rows; per sensor, the targets of its rows.
    let mut seen_by: Vec<Vec<usize>> = vec![Vec::new(); nt];
    let mut rows_of: Vec<Vec<(usize, bool)>> = vec![Vec::new(); n];
    for (u, key) in keys.iter().enumerate() {
        let t = key.target as usize;
        for r in offsets[u]..offsets[u + 1] {
            let i = sensor_of[r] as usize;
            if in_use[r] {
                seen_by[t].push(i);
            }
            rows_of[i].push((t, in_use[r]));
        }
    }
    for s in &mut seen_by {
        s.sort_unstable();
        s.dedup();
    }
    let known: std::collections::HashSet<&str> = mc
        .known_tracks
        .iter()
        .flat_map(|k| k.points.iter().map(|p| p.target.as_str()))
        .collect();
    let lack = |i: usize, t: usize, in_use: bool| -> Option<Lack> {
        match used[t] {
            Some(true) if in_use => None,
            Some(true) => Some(Lack::OutsideKnown),
            Some(false) if seen_by[t].len() >= 2 => None,
            Some(false) => {
                debug_assert_eq!(seen_by[t], [i]);
                Some(Lack::Alone)
            }
            None if known.contains(m.targets()[t].as_str()) => Some(Lack::OutsideKnown),
            None => Some(Lack::LeftOut),
        }
    };
    Ok((0..n)
        .map(|i| {
            if rows_of[i].is_empty() {
                return Some(format!("{}: no rows", sensors[i].id));
            }
            let mut why: Vec<(Lack, usize)> = Vec::new();
            for &(t, r) in &rows_of[i] {
                why.push((lack(i, t, r)?, t));
            }
            why.sort_unstable_by_key(|&(l, t)| (l as u8, t));
            why.dedup();
            let parts: Vec<String> = Lack::ALL
                .into_iter()
                .filter_map(|l| {
                    let labels: Vec<String> = why
                        .iter()
                        .filter(|w| w.0 == l)
                        .map(|w| label(m, w.1))
                        .collect();
                    (!labels.is_empty()).then(|| l.say(&labels))
                })
                .collect();
            Some(format!(
                "{}: its rows are all of {}",
                sensors[i].id,
                parts.join("; and of ")
            ))
        })
        .collect())
}

/// Estimates the biases with a motion model `mc` and `estimate` (exact ML's, math.md §11)
/// from the sensors with data it can use ([`motion_coverage`]), as
/// [`super::estimate_usable`] does for the per-unit model: when every sensor has such data
/// this is exactly `estimate(sensors, measurements)`; otherwise the others are left out,
/// named in a warning (`sensor_without_data`, with what each lacks) and not estimated
/// (`NaN`). A sensor with a bias prior (its own, or `prior_std_rad` for all; math.md §15)
/// takes part whatever its data: the prior determines its bias. The clock offsets'
/// reference is `mc.time_reference`, by default the first sensor that has data. Errors: no sensor with data, or `strict` and any sensor without
/// ([`Error::NotObservable`], naming what each lacks); a reference sensor
/// (`mc.time_reference`) without data ([`Error::InvalidParameter`] `time_reference`); and
/// whatever the estimate returns.
pub fn estimate_motion_usable(
    mc: &MotionConfig,
    sensors: &[Sensor],
    measurements: &Measurements,
    strict: bool,
    prior_std_rad: Option<f64>,
    estimate: impl FnOnce(&[Sensor], &Measurements) -> Result<Estimate>,
) -> Result<CoveredEstimate> {
    // The options' own errors first, as the estimate gives them.
    mc.check()?;
    let mut why = if measurements.n_sensors() == sensors.len() {
        motion_coverage(mc, sensors, measurements)?
    } else {
        Vec::new()
    };
    // A bias prior determines its sensor's bias whatever the data (math.md §15).
    for (w, s) in why.iter_mut().zip(sensors) {
        if s.bias_prior_rad(prior_std_rad).is_some() {
            *w = None;
        }
    }
    let without: Vec<usize> = (0..why.len()).filter(|&i| why[i].is_some()).collect();
    if without.is_empty() {
        return Ok(CoveredEstimate {
            estimate: estimate(sensors, measurements)?,
            without_data: Vec::new(),
        });
    }
    let reasons = without
        .iter()
        .map(|&i| why[i].as_deref().unwrap_or_default())
        .collect::<Vec<_>>()
        .join("; ");
    let kept: Vec<usize> = (0..why.len()).filter(|&i| why[i].is_none()).collect();
    if kept.is_empty() {
        return Err(Error::NotObservable {
            reason: format!("no sensor has data the motion model can use ({reasons})"),
            condition_number: None,
        });
    }
    let names = sensor_names(sensors, &without);
    if strict {
        return Err(Error::NotObservable {
            reason: format!(
                "sensor(s) {names} have no data the motion model can use ({reasons}; strict: \
                 every sensor must have usable data)"
            ),
            condition_number: None,
        });
    }
    if let Some(id) = &mc.time_reference
        && let Some(&i) = without.iter().find(|&&i| &sensors[i].id == id)
    {
        return Err(invalid(
            "time_reference",
            format!(
                "sensor {id} has no data the motion model can use ({}): name a sensor with \
                 data as the reference, or leave the option out (the first sensor with data)",
                why[i].as_deref().unwrap_or_default()
            ),
        ));
    }
    let (sub_sensors, sub, map) = subset_of(sensors, measurements, &kept);
    let mut est = map.estimate_to_full(estimate(&sub_sensors, &sub)?);
    est.warnings.insert(
        0,
        Warning::new(
            WarningCode::SensorWithoutData,
            format!(
                "sensor(s) {names} have no data the motion model can use ({reasons}): left \
                 out, their biases are not estimated"
            ),
        ),
    );
    Ok(CoveredEstimate {
        estimate: est,
        without_data: without,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Point, azimuth};
    use crate::measurements::Record;
    use crate::motion::{KnownPoint, KnownTracks, Motion, TimeKey};

    /// A, B, C see target "" over 20 scans; D alone sees "lone"; E and A see "short" at two
    /// scans (four rows: left out); F has no rows; G sees the known "cal" after its known
    /// times only (A sees it within them).
    fn data() -> (Vec<Sensor>, Measurements, MotionConfig) {
        let sensors: Vec<Sensor> = ["A", "B", "C", "D", "E", "F", "G"]
            .iter()
            .enumerate()
            .map(|(i, id)| Sensor::from_degrees(*id, 100.0 * i as f64, -50.0 * i as f64, 1.0, None))
            .collect();
        let mut records = Vec::new();
        let mut see = |target: &str, scan: i64, i: usize, x: Point| {
            records.push(Record {
                target: target.into(),
                scan,
                sensor: i,
                azimuth_rad: azimuth(&sensors[i].position, &x),
            });
        };
        for k in 1..=20i64 {
            let x = Point::new(50.0 + 3.0 * k as f64, 300.0 - 2.0 * k as f64);
            for i in 0..3 {
                see("", k, i, x);
            }
            see("lone", k, 3, x + Point::new(40.0, 0.0));
        }
        for k in 1..=2 {
            see("short", k, 0, Point::new(0.0, 500.0));
            see("short", k, 4, Point::new(0.0, 500.0));
        }
        let cal = |k: i64| Point::new(-200.0 + 5.0 * k as f64, 100.0);
        for k in 1..=5 {
            see("cal", k, 0, cal(k));
        }
        for k in 10..=12 {
            see("cal", k, 6, cal(k));
        }
        let m = Measurements::from_records(sensors.len(), &records).unwrap();
        let points = (1..=5)
            .map(|k| KnownPoint {
                target: "cal".into(),
                at: TimeKey::Scan(k),
                x: cal(k).x,
                y: cal(k).y,
                std: None,
            })
            .collect();
        let mc = MotionConfig {
            motion: Motion::Cv,
            known_tracks: Some(KnownTracks { points }),
            ..Default::default()
        };
        (sensors, m, mc)
    }

    #[test]
    fn names_what_each_sensor_lacks() {
        let (sensors, m, mc) = data();
        let why = motion_coverage(&mc, &sensors, &m).unwrap();
        assert_eq!(why[..3], [None, None, None]);
        assert_eq!(
            why[3].as_deref(),
            Some("D: its rows are all of target lone, which no other sensor sees")
        );
        assert_eq!(
            why[4].as_deref(),
            Some(
                "E: its rows are all of target short, left out (too little data for the motion \
                 model: at least two times and five rows)"
            )
        );
        assert_eq!(why[5].as_deref(), Some("F: no rows"));
        assert_eq!(
            why[6].as_deref(),
            Some("G: its rows are all of target cal, outside the known track's times")
        );
        // Known tracks alone: every target must be known (the error of the track blocks).
        let known_only = MotionConfig {
            motion: Motion::None,
            ..mc.clone()
        };
        let e = motion_coverage(&known_only, &sensors, &m).unwrap_err();
        assert!(e.to_string().contains("known_tracks"), "{e}");
    }

    #[test]
    fn no_sensor_with_data_strict_and_the_reference_are_errors() {
        let (sensors, m, mc) = data();
        let never =
            |_: &[Sensor], _: &Measurements| -> Result<Estimate> { panic!("not estimated") };
        let e = estimate_motion_usable(&mc, &sensors, &m, true, None, never).unwrap_err();
        assert!(matches!(e, Error::NotObservable { .. }));
        let text = e.to_string();
        assert!(
            text.contains("sensor(s) D, E, F, G") && text.contains("F: no rows"),
            "{text}"
        );
        let named = MotionConfig {
            time_reference: Some("F".into()),
            ..mc.clone()
        };
        match estimate_motion_usable(&named, &sensors, &m, false, None, never) {
            Err(Error::InvalidParameter { name, message }) => {
                assert_eq!(name, "time_reference");
                assert!(message.contains("F: no rows"), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // A prior on every bias: every sensor takes part.
        let all = |s: &[Sensor], _: &Measurements| -> Result<Estimate> {
            assert_eq!(s.len(), 7);
            Err(Error::NotObservable {
                reason: "reached".into(),
                condition_number: None,
            })
        };
        let e = estimate_motion_usable(&mc, &sensors, &m, true, Some(0.1), all).unwrap_err();
        assert!(e.to_string().contains("reached"), "{e}");
        // Only D (alone on "lone") and F: nobody left.
        let lone = m.filtered(|_, i| i == 3);
        let e = estimate_motion_usable(&mc, &sensors, &lone, false, None, never).unwrap_err();
        assert!(
            e.to_string()
                .contains("no sensor has data the motion model can use"),
            "{e}"
        );
    }
}

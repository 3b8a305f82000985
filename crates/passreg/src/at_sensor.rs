//! No information from impossible positions (math.md §17): a bearing whose unit an
//! estimate puts at the sensor that reports it is left out, and the estimate is made again.
//!
//! The bearing `h_i(x) = atan2(x − s_x,i, y − s_y,i)` is undefined at `x = s_i`, and near
//! `s_i` it takes every value: a unit placed there fits sensor `i`'s bearing exactly,
//! whatever it is, and the unit's position is pinned to a point, so that its other
//! bearings act as direct measurements of their sensors' biases. A fit can lower its cost
//! that way (and report a standard deviation four orders of magnitude below the bound)
//! with information the data do not hold. [`leave_out_at_sensors`] therefore checks a
//! returned estimate: every bearing whose unit lies within [`AT_SENSOR_FRACTION`] of the
//! largest sensor-to-sensor distance of its own sensor is left out (listed among the
//! estimate's [`Estimate::downweighted`], weight 0; a [`WarningCode::BearingsAtSensor`]
//! warning when they concern [`WARN_SHARE`] of the units or more), and the method estimates
//! again without them,
//! from the biases it found, until no unit lies at a sensor ([`ROUNDS`] at most; the data
//! are refused as not observable when that does not settle).

use std::collections::BTreeSet;

use crate::error::{Error, Result};
use crate::estimator::{Downweighted, Estimate, MethodDetails};
use crate::geometry::Point;
use crate::measurements::{Measurements, StationTable};
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

/// A unit closer to a sensor that reports it than this fraction of the largest
/// sensor-to-sensor distance is at the sensor (the diagnostics' "next to a sensor").
pub const AT_SENSOR_FRACTION: f64 = 1e-3;

/// Share of the units of the first estimate from which the bearings left out are a warning
/// ([`WarningCode::BearingsAtSensor`]): below it they are only counted (random paper-like
/// geometries: main's exact ML parked a unit or three on a sensor in 19 of 299, at right
/// biases; the other bearing convention parks 26 of 100).
pub(crate) const WARN_SHARE: f64 = 0.05;

/// The words of the refusal when the rounds do not settle ([`is_unsettled`]).
const UNSETTLED: &str = "rounds of leaving out bearings whose unit the fit put at their own sensor";

/// Whether `e` is the refusal of data whose fit kept putting units at their own sensors
/// (the rounds did not settle): bearings that fit the model nowhere else, e.g. read in the
/// wrong bearing convention.
pub(crate) fn is_unsettled(e: &Error) -> bool {
    matches!(e, Error::NotObservable { reason, .. } if reason.contains(UNSETTLED))
}

/// Most rounds of leaving bearings out and estimating again.
pub(crate) const ROUNDS: usize = 8;

/// The largest distance between two stations (the sensors, and the moving sensors'
/// stations, math.md §19; 0 for fewer than two); for more than [`SPREAD_PAIRS_MAX`] the
/// diagonal of their bounding box, which is within a factor √2 above it, in one pass.
pub(crate) fn station_spread(stations: StationTable<'_>) -> f64 {
    spread(&stations.iter().map(|s| s.position).collect::<Vec<_>>())
}

/// The largest distance between two of `points` (see [`station_spread`]).
fn spread(points: &[Point]) -> f64 {
    if points.len() > SPREAD_PAIRS_MAX {
        let (mut lo, mut hi) = (
            Point::repeat(f64::INFINITY),
            Point::repeat(f64::NEG_INFINITY),
        );
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        return (hi - lo).norm();
    }
    points
        .iter()
        .flat_map(|a| points.iter().map(move |b| (a - b).norm()))
        .fold(0.0f64, f64::max)
}

/// Most stations whose spread [`station_spread`] takes over every pair.
const SPREAD_PAIRS_MAX: usize = 64;

/// Whether `x` is at the sensor `s`: within `near`, or at its position to rounding.
#[cfg(test)]
pub(crate) fn is_at(x: &Point, s: &Sensor, near: f64) -> bool {
    is_at_point(x, &s.position, near)
}

/// Whether `x` is at the point `p` (a station): within `near`, or at it to rounding.
pub(crate) fn is_at_point(x: &Point, p: &Point, near: f64) -> bool {
    (x - p).norm() < near || crate::geometry::at_position(p, x)
}

/// The estimate of `fit` with no unit at a sensor that reports it (see the module docs).
/// `fit(m, previous)` is the method's own estimate of the measurements `m`: first of all
/// of them (`previous` `None`), then without the bearings left out, given the estimate
/// before (the method may start from its biases: exact ML iterates from them, without a
/// new global search); `refit` makes the check on each unit's position
/// re-fitted at the estimated biases ([`crate::fit::refit_positions`], the position the
/// diagnostics judge a method by) instead of the estimate's own positions (exact ML's,
/// which are those).
pub fn leave_out_at_sensors(
    sensors: &[Sensor],
    measurements: &Measurements,
    refit: bool,
    fit: impl Fn(&Measurements, Option<&Estimate>) -> Result<Estimate>,
) -> Result<Estimate> {
    let mut est = fit(measurements, None)?;
    let units_first = est.units_used;
    // Where each bearing was taken from: a moving sensor's stations (math.md §19).
    let stations = measurements.station_table(sensors);
    let near = AT_SENSOR_FRACTION * station_spread(stations);
    let mut dropped: BTreeSet<(usize, u32)> = BTreeSet::new();
    for round in 0..=ROUNDS {
        let found = at_sensors(sensors, stations, measurements, &est, &dropped, refit, near);
        if found.is_empty() {
            break;
        }
        if round == ROUNDS {
            return Err(Error::NotObservable {
                reason: format!(
                    "after {ROUNDS} {UNSETTLED} (within {near:.4} of it), the fit still puts \
                     units there"
                ),
                condition_number: None,
            });
        }
        dropped.extend(found);
        let kept = without(measurements, &dropped);
        let mut e = map_back(fit(&kept, Some(&est))?, measurements, &kept);
        // The iterations of every round are the estimate's.
        e.iterations += est.iterations;
        // What the estimate before found about the data (e.g. several solutions) holds.
        for w in est.warnings.drain(..) {
            if !e.warnings.iter().any(|x| x.code() == w.code()) {
                e.warnings.push(w);
            }
        }
        est = e;
    }
    if dropped.is_empty() {
        return Ok(est);
    }
    let units: BTreeSet<usize> = dropped.iter().map(|&(u, _)| u).collect();
    add_left_out(&mut est, &dropped);
    if (units.len() as f64) < WARN_SHARE * units_first as f64 {
        // A few targets passing over a sensor (or a few units parked there): counted among
        // the measurements dropped, nothing to warn of.
        return Ok(est);
    }
    est.warnings.push(Warning::new(
        WarningCode::BearingsAtSensor,
        format!(
            "{} bearing(s) of {} unit(s) left out: the fit put their unit within {near:.4} of \
             the sensor that reports the bearing ({AT_SENSOR_FRACTION} of the largest distance \
             between sensors), where a bearing is undefined and fits any value; the estimate is \
             made without them",
            dropped.len(),
            units.len(),
        ),
    ));
    Ok(est)
}

/// The kept bearings (unit, sensor) of `m` whose unit lies at their own sensor at `est`.
fn at_sensors(
    sensors: &[Sensor],
    stations: StationTable<'_>,
    m: &Measurements,
    est: &Estimate,
    dropped: &BTreeSet<(usize, u32)>,
    refit: bool,
    near: f64,
) -> BTreeSet<(usize, u32)> {
    let kept = |u: usize, i: u32| !dropped.contains(&(u, i));
    let refitted: Option<Vec<Option<Point>>> = refit.then(|| {
        let keep: Vec<bool> = m
            .units()
            .enumerate()
            .flat_map(|(u, unit)| unit.sensors.iter().map(move |&i| kept(u, i)))
            .collect();
        let beta: Vec<f64> = est.bias_rad.iter().copied().collect();
        crate::fit::refit_positions(sensors, m, &beta, Some(&est.positions), Some(&keep))
            .into_iter()
            .map(|f| f.map(|f| f.position))
            .collect()
    });
    let positions = refitted.as_deref().unwrap_or(&est.positions);
    let mut out = BTreeSet::new();
    for (u, unit) in m.units().enumerate() {
        let Some(Some(x)) = positions.get(u) else {
            continue;
        };
        // Only units the estimate used (three or more bearings kept).
        let n_kept = unit.sensors.iter().filter(|&&i| kept(u, i)).count();
        if n_kept < 3 || est.positions.get(u).is_none_or(|p| p.is_none()) {
            continue;
        }
        for (&i, &st) in unit.sensors.iter().zip(unit.stations) {
            if kept(u, i) && is_at_point(x, &stations.get(st as usize).position, near) {
                out.insert((u, i));
            }
        }
    }
    out
}

/// Adds the bearings `dropped` to the estimate's measurements left out (weight 0), sorted
/// by unit and sensor.
fn add_left_out(est: &mut Estimate, dropped: &BTreeSet<(usize, u32)>) {
    let list = match &mut est.details {
        MethodDetails::Ml(d) => &mut d.downweighted,
        MethodDetails::Mlr(d) => &mut d.downweighted,
    };
    merge_left_out(list, dropped);
}

/// `list` with the bearings `extra` left out (weight 0) as well, sorted by unit and sensor.
pub(crate) fn merge_left_out(list: &mut Vec<Downweighted>, extra: &BTreeSet<(usize, u32)>) {
    for &(u, i) in extra {
        if !list.iter().any(|d| d.unit == u && d.sensor == i) {
            list.push(Downweighted::left_out(u, i));
        }
    }
    list.sort_by_key(|d| (d.unit, d.sensor));
}

/// The measurements without the rows of `dropped` (units that lose every row disappear).
pub(crate) fn without(m: &Measurements, dropped: &BTreeSet<(usize, u32)>) -> Measurements {
    m.filtered(|u, i| !dropped.contains(&(u, i)))
}

/// The estimate `e` of `kept` (a subset of the units of `m`) with its per-unit results
/// (positions, the measurements it left out) indexed by the units of `m`.
pub(crate) fn map_back(mut e: Estimate, m: &Measurements, kept: &Measurements) -> Estimate {
    let mut positions = vec![None; m.n_units()];
    let mut index = vec![None; kept.n_units()];
    for (j, key) in kept.unit_keys().iter().enumerate() {
        if let Some(u) = m.find_unit(kept.target_label(*key), key.scan) {
            positions[u] = e.positions[j];
            index[j] = Some(u);
        }
    }
    e.positions = positions;
    if let MethodDetails::Ml(d) = &mut e.details
        && let Some(map) = d
            .motion
            .as_deref()
            .and_then(|md| rows_of(m, kept, &index, md.time_offset_s.len()))
        && let Some(md) = d.motion.take()
    {
        d.motion = Some(Box::new(map.motion_details_to_full(*md)));
    }
    let to_m = |j: &mut usize| {
        if let Some(Some(u)) = index.get(*j) {
            *j = *u;
        }
    };
    let list = match &mut e.details {
        MethodDetails::Ml(d) => &mut d.downweighted,
        MethodDetails::Mlr(d) => {
            d.substituted_units.iter_mut().for_each(to_m);
            d.skipped_units.iter_mut().for_each(to_m);
            &mut d.downweighted
        }
    };
    for d in list.iter_mut() {
        if let Some(Some(u)) = index.get(d.unit) {
            d.unit = *u;
        }
    }
    list.sort_by_key(|d| (d.unit, d.sensor));
    e
}

/// The map of `kept`'s units and rows (a subset of `m`'s, the same `n` sensors) onto
/// `m`'s (`index`: every unit of `kept`'s unit in `m`), for the per-row and per-unit
/// results of a motion estimate ([`crate::subset::SubsetIndices::motion_details_to_full`]);
/// `None` if a unit or row of `kept` is not in `m` (never, for a subset).
fn rows_of(
    m: &Measurements,
    kept: &Measurements,
    index: &[Option<usize>],
    n: usize,
) -> Option<crate::subset::SubsetIndices> {
    let unit: Vec<usize> = index.iter().copied().collect::<Option<_>>()?;
    let mut row = Vec::with_capacity(kept.len());
    for (j, &u) in unit.iter().enumerate() {
        let full = m.unit(u).sensors;
        for i in kept.unit(j).sensors {
            row.push(m.offsets()[u] + full.iter().position(|f| f == i)?);
        }
    }
    Some(crate::subset::SubsetIndices {
        sensor: (0..n).collect(),
        unit,
        row,
        n_sensors: n,
        n_units: m.n_units(),
        n_rows: m.len(),
    })
}

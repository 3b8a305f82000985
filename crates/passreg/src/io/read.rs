//! The three readers: sensors, measurements, trajectory. Every value is checked here, once,
//! and every error names the file, the physical line and the column.

use std::collections::HashMap;

use super::group::{Grouper, Parts, Row};
use super::table::{Col, Table};
use super::{MAX_ABS_ANGLE_DEG, MAX_ABS_POSITION, MAX_SIGMA_DEG, MIN_SIGMA_DEG};
use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::trajectory::{Trajectory, TrajectoryPoint};

const WHY_POSITION: &str = "a coordinate this large leaves no precision for the geometry";
pub(super) const WHY_ANGLE: &str =
    "an angle this large in degrees has lost its fractional precision";

fn position(t: &Table<'_>, c: Col) -> Result<f64> {
    t.number(c, MAX_ABS_POSITION, WHY_POSITION)
}

/// Parses a sensor file (`id`, `x`, `y`, `sigma_deg`, optional `bias_deg`).
pub fn parse_sensors(bytes: &[u8], file_name: &str) -> Result<Vec<Sensor>> {
    let mut t = Table::new(bytes, file_name)?;
    let id = t.column("id")?;
    let x = t.column("x")?;
    let y = t.column("y")?;
    let sigma = t.column("sigma_deg")?;
    let bias = t.optional_column("bias_deg");
    let mut sensors: Vec<Sensor> = Vec::new();
    let mut seen: HashMap<String, u64> = HashMap::new();
    while t.next_row()? {
        let name = t.text(id)?;
        if name.trim().is_empty() {
            return Err(t.error(Some("id"), "is blank"));
        }
        if let Some(first) = seen.get(name) {
            return Err(t.error(
                Some("id"),
                format!("\"{name}\" repeats the sensor of line {first}"),
            ));
        }
        seen.insert(name.to_owned(), t.line_no());
        let px = position(&t, x)?;
        let py = position(&t, y)?;
        let s = t.number(sigma, f64::MAX, "")?;
        let raw = t.field(sigma.index);
        if s <= 0.0 {
            return Err(t.error(Some("sigma_deg"), format!("{raw} must be greater than 0")));
        }
        if s < MIN_SIGMA_DEG {
            return Err(t.error(
                Some("sigma_deg"),
                format!(
                    "{raw} is too small: it must be at least {MIN_SIGMA_DEG:e} (its inverse square would overflow the weights)"
                ),
            ));
        }
        if s > MAX_SIGMA_DEG {
            return Err(t.error(
                Some("sigma_deg"),
                format!(
                    "{raw} is too large: it must be at most {MAX_SIGMA_DEG} (a wider azimuth noise carries no information)"
                ),
            ));
        }
        let b = match bias {
            Some(c) => t.optional_number(c, MAX_ABS_ANGLE_DEG, WHY_ANGLE)?,
            None => None,
        };
        sensors.push(Sensor::from_degrees(name, px, py, s, b));
    }
    if sensors.is_empty() {
        return Err(Error::input(
            file_name,
            None,
            None,
            "has no sensors: a header and nothing else",
        ));
    }
    Ok(sensors)
}

/// Packs a text of at most 8 bytes into an integer (with its length), for fast equality.
#[inline]
fn pack(s: &str) -> Option<u64> {
    let b = s.as_bytes();
    if b.len() > 7 {
        return None;
    }
    let mut w = [0u8; 8];
    w[..b.len()].copy_from_slice(b);
    w[7] = b.len() as u8;
    Some(u64::from_le_bytes(w))
}

/// Finds a sensor index by id: packed short ids compared as integers, else a map.
pub(super) struct SensorIndex<'s> {
    packed: Vec<u64>,
    map: HashMap<&'s str, u32>,
    next: usize,
}

impl<'s> SensorIndex<'s> {
    /// The index of `sensors`.
    pub(super) fn new(sensors: &'s [Sensor]) -> Self {
        SensorIndex {
            // u64::MAX never matches a packed id (its length byte would be 255).
            packed: sensors
                .iter()
                .map(|s| pack(&s.id).unwrap_or(u64::MAX))
                .collect(),
            map: sensors
                .iter()
                .enumerate()
                .map(|(i, s)| (s.id.as_str(), i as u32))
                .collect(),
            next: 0,
        }
    }

    /// The index of the sensor with this id, if any.
    #[inline]
    pub(super) fn get(&mut self, id: &str) -> Option<usize> {
        let found = match pack(id) {
            Some(p) if self.packed.len() <= 16 => {
                // Files usually cycle through the sensors: try the one after the last first;
                // else compare with all ids (unique) without an early exit, which leaves no
                // branch to mispredict when rows come in any order.
                if self.packed.get(self.next) == Some(&p) {
                    Some(self.next)
                } else {
                    let mut found = usize::MAX;
                    for (k, &q) in self.packed.iter().enumerate() {
                        if q == p {
                            found = k;
                        }
                    }
                    (found != usize::MAX).then_some(found)
                }
            }
            _ => self.map.get(id).map(|&i| i as usize),
        };
        if let Some(i) = found {
            self.next = i + 1;
        }
        found
    }
}

/// Parses a measurement file (`scan`, `sensor`, `azimuth_deg`, optional `target`) against
/// the sensor list (sensor ids are looked up by name).
///
/// Units come out sorted by (target in order of first appearance, scan), each unit's
/// measurements by sensor index, whatever the order of the rows.
pub fn parse_measurements(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
) -> Result<Measurements> {
    let rows = measurement_rows(bytes, file_name, sensors)?;
    group_measurements(rows, file_name, sensors)
}

/// The rows of a measurement file, each target's grouper holding its rows (see
/// [`parse_measurements`]); nothing in it borrows the file's bytes, which can be freed
/// before the rows are grouped.
pub(super) struct MeasurementRows {
    groups: Vec<Grouper>,
    targets: Vec<String>,
}

/// Reads and checks every row of a measurement file (first part of
/// [`parse_measurements`]).
pub(super) fn measurement_rows(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
) -> Result<MeasurementRows> {
    let mut t = Table::new(bytes, file_name)?;
    let scan = t.column("scan")?;
    let sensor = t.column("sensor")?;
    let azimuth = t.column("azimuth_deg")?;
    let target = t.optional_column("target");
    let mut index = SensorIndex::new(sensors);
    // One grouper per target (slot 0: the unnamed target, "" when there is no target
    // column): each target's rows usually come sorted even when targets interleave.
    let mut groups: Vec<Grouper> = vec![Grouper::default()];
    let mut targets: Vec<String> = vec![String::new()];
    let mut target_index: HashMap<String, u32> = HashMap::from([(String::new(), 0)]);
    let mut last_target = 0u32;
    let mut any = false;
    while t.next_row()? {
        let k = t.integer(scan)?;
        let id = t.text(sensor)?;
        let Some(s) = index.get(id) else {
            return Err(t.error(
                Some("sensor"),
                format!("\"{id}\" is not the id of a sensor in the sensor file"),
            ));
        };
        let a = t.number(azimuth, MAX_ABS_ANGLE_DEG, WHY_ANGLE)?;
        if let Some(c) = target {
            let label = t.field(c.index);
            if label != targets[last_target as usize] {
                last_target = match target_index.get(label) {
                    Some(&i) => i,
                    None => {
                        targets.push(label.to_owned());
                        groups.push(Grouper::default());
                        let i = (targets.len() - 1) as u32;
                        target_index.insert(label.to_owned(), i);
                        i
                    }
                };
            }
        }
        let row = Row {
            scan: k,
            sensor: s as u32,
            line: u32::try_from(t.line_no()).unwrap_or(u32::MAX),
            azimuth_rad: a.to_radians(),
        };
        let g = &mut groups[last_target as usize];
        if !any {
            // Room for all rows, from the file size and the length of the first row, so
            // that the arrays are not grown (and their capacity doubled) on the way.
            g.reserve(t.rows_left_estimate());
            any = true;
        }
        if let Err(first_line) = g.push(row) {
            return Err(duplicate(
                file_name,
                sensors,
                &targets[last_target as usize],
                &row,
                first_line,
            ));
        }
    }
    Ok(MeasurementRows { groups, targets })
}

/// Groups the rows of every target into units and assembles the measurements (second part
/// of [`parse_measurements`]).
pub(super) fn group_measurements(
    rows: MeasurementRows,
    file_name: &str,
    sensors: &[Sensor],
) -> Result<Measurements> {
    let MeasurementRows {
        mut groups,
        mut targets,
    } = rows;
    // Targets in order of first appearance.
    let mut order: Vec<usize> = (0..groups.len())
        .filter(|&i| groups[i].first_line.is_some())
        .collect();
    if order.is_empty() {
        return Err(Error::input(
            file_name,
            None,
            None,
            "has no measurements: a header and nothing else",
        ));
    }
    order.sort_by_key(|&i| groups[i].first_line);
    let mut labels = Vec::with_capacity(order.len());
    let mut parts: Option<Parts> = None;
    for (new, &old) in order.iter().enumerate() {
        let g = std::mem::take(&mut groups[old]);
        let (mut units, offsets, sensor_of, azimuth_rad) = g
            .finish()
            .map_err(|(r, first)| duplicate(file_name, sensors, &targets[old], &r, first))?;
        for u in &mut units {
            u.target = new as u32;
        }
        labels.push(std::mem::take(&mut targets[old]));
        match &mut parts {
            None => parts = Some((units, offsets, sensor_of, azimuth_rad)),
            Some((all_units, all_offsets, all_sensors, all_azimuths)) => {
                let base = all_sensors.len();
                all_offsets.pop();
                all_offsets.extend(offsets.iter().map(|o| o + base));
                all_units.extend(units);
                all_sensors.extend(sensor_of);
                all_azimuths.extend(azimuth_rad);
            }
        }
    }
    let (mut units, mut offsets, mut sensor_of, mut azimuth_rad) =
        parts.expect("at least one target");
    // Give back what the estimate of the row count reserved beyond the rows (a shrink in
    // place for large arrays).
    units.shrink_to_fit();
    offsets.shrink_to_fit();
    sensor_of.shrink_to_fit();
    azimuth_rad.shrink_to_fit();
    Ok(Measurements::from_sorted_parts(
        sensors.len(),
        labels,
        units,
        offsets,
        sensor_of,
        azimuth_rad,
    ))
}

/// The error for a row that repeats the (target, scan, sensor) of line `first_line`.
fn duplicate(file_name: &str, sensors: &[Sensor], label: &str, r: &Row, first_line: u32) -> Error {
    let unit = if label.is_empty() {
        format!("scan {}", r.scan)
    } else {
        format!("target \"{label}\" scan {}", r.scan)
    };
    Error::input(
        file_name,
        Some(u64::from(r.line)),
        Some("sensor"),
        format!(
            "\"{}\" at {unit} repeats line {first_line}: at most one row per target, scan and sensor",
            sensors[r.sensor as usize].id
        ),
    )
}

/// Parses a trajectory file (`scan`, `x`, `y`, optional `target`). Points come out sorted by
/// target (in order of first appearance) and scan.
pub fn parse_trajectory(bytes: &[u8], file_name: &str) -> Result<Trajectory> {
    let mut t = Table::new(bytes, file_name)?;
    let scan = t.column("scan")?;
    let x = t.column("x")?;
    let y = t.column("y")?;
    let target = t.optional_column("target");
    let mut targets: Vec<String> = Vec::new();
    let mut target_index: HashMap<String, usize> = HashMap::new();
    let mut rows: Vec<(u32, i64, u64, Point)> = Vec::new();
    while t.next_row()? {
        let k = t.integer(scan)?;
        let px = position(&t, x)?;
        let py = position(&t, y)?;
        let label = target.map_or("", |c| t.field(c.index));
        let ti = match target_index.get(label) {
            Some(&i) => i,
            None => {
                targets.push(label.to_owned());
                target_index.insert(label.to_owned(), targets.len() - 1);
                targets.len() - 1
            }
        };
        rows.push((ti as u32, k, t.line_no(), Point::new(px, py)));
    }
    if rows.is_empty() {
        return Err(Error::input(
            file_name,
            None,
            None,
            "has no trajectory points: a header and nothing else",
        ));
    }
    rows.sort_by_key(|r| (r.0, r.1, r.2));
    for w in rows.windows(2) {
        if w[0].0 == w[1].0 && w[0].1 == w[1].1 {
            let (first, second) = (w[0].2.min(w[1].2), w[0].2.max(w[1].2));
            let label = &targets[w[1].0 as usize];
            let unit = if label.is_empty() {
                format!("{}", w[1].1)
            } else {
                format!("{} of target \"{label}\"", w[1].1)
            };
            return Err(Error::input(
                file_name,
                Some(second),
                Some("scan"),
                format!("{unit} repeats line {first}: one position per target and scan"),
            ));
        }
    }
    Ok(Trajectory {
        points: rows
            .into_iter()
            .map(|(ti, scan, _, position)| TrajectoryPoint {
                target: targets[ti as usize].clone(),
                scan,
                position,
            })
            .collect(),
    })
}

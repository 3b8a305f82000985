//! The three readers: sensors, measurements, trajectory. Every value is checked here, once,
//! and every error names the file, the physical line and the column.

use std::collections::HashMap;

use super::table::{Col, Table};
use super::{MAX_ABS_ANGLE_DEG, MAX_ABS_POSITION, MAX_SIGMA_DEG, MIN_SIGMA_DEG};
use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::measurements::{Measurements, Record};
use crate::sensor::Sensor;
use crate::trajectory::{Trajectory, TrajectoryPoint};

const WHY_POSITION: &str = "a coordinate this large leaves no precision for the geometry";
const WHY_ANGLE: &str = "an angle this large in degrees has lost its fractional precision";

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
    let mut lines: Vec<u64> = Vec::new();
    while t.next_row()? {
        let name = t.text(id)?;
        if name.trim().is_empty() {
            return Err(t.error(Some("id"), "is blank"));
        }
        if let Some(k) = sensors.iter().position(|s| s.id == name) {
            return Err(t.error(
                Some("id"),
                format!("\"{name}\" repeats the sensor of line {}", lines[k]),
            ));
        }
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
        lines.push(t.line_no());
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

/// Finds a sensor index by id: a linear scan for a few sensors, a map for many.
struct SensorIndex<'s> {
    ids: Vec<&'s str>,
    map: Option<HashMap<&'s str, u32>>,
}

impl<'s> SensorIndex<'s> {
    fn new(sensors: &'s [Sensor]) -> Self {
        let ids: Vec<&str> = sensors.iter().map(|s| s.id.as_str()).collect();
        let map = (ids.len() > 12).then(|| {
            ids.iter()
                .enumerate()
                .map(|(i, s)| (*s, i as u32))
                .collect()
        });
        SensorIndex { ids, map }
    }

    #[inline]
    fn get(&self, id: &str) -> Option<usize> {
        match &self.map {
            Some(m) => m.get(id).map(|&i| i as usize),
            None => self.ids.iter().position(|s| *s == id),
        }
    }
}

/// Parses a measurement file (`scan`, `sensor`, `azimuth_deg`, optional `target`) against
/// the sensor list (sensor ids are looked up by name).
pub fn parse_measurements(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
) -> Result<Measurements> {
    let mut t = Table::new(bytes, file_name)?;
    let scan = t.column("scan")?;
    let sensor = t.column("sensor")?;
    let azimuth = t.column("azimuth_deg")?;
    let target = t.optional_column("target");
    let index = SensorIndex::new(sensors);
    // A rough capacity from the file size: ~30 bytes a row.
    let mut records: Vec<Record> = Vec::with_capacity(bytes.len() / 24 + 1);
    let mut lines: Vec<u32> = Vec::with_capacity(bytes.len() / 24 + 1);
    let mut last_target = String::new();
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
        let label = match target {
            Some(c) => {
                let l = t.field(c.index);
                if l != last_target {
                    last_target.clear();
                    last_target.push_str(l);
                }
                last_target.clone()
            }
            None => String::new(),
        };
        records.push(Record {
            target: label,
            scan: k,
            sensor: s,
            azimuth_rad: a.to_radians(),
        });
        lines.push(t.line_no() as u32);
    }
    if records.is_empty() {
        return Err(Error::input(
            file_name,
            None,
            None,
            "has no measurements: a header and nothing else",
        ));
    }
    Measurements::from_records(sensors.len(), &records).map_err(|d| {
        let r = &records[d.second];
        let unit = if r.target.is_empty() {
            format!("scan {}", r.scan)
        } else {
            format!("target \"{}\" scan {}", r.target, r.scan)
        };
        Error::input(
            file_name,
            Some(u64::from(lines[d.second])),
            Some("sensor"),
            format!(
                "\"{}\" at {unit} repeats line {}: at most one row per target, scan and sensor",
                sensors[r.sensor].id, lines[d.first]
            ),
        )
    })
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
    let mut rows: Vec<(u32, i64, u64, Point)> = Vec::new();
    while t.next_row()? {
        let k = t.integer(scan)?;
        let px = position(&t, x)?;
        let py = position(&t, y)?;
        let label = target.map_or("", |c| t.field(c.index));
        let ti = match targets.iter().position(|l| l == label) {
            Some(i) => i,
            None => {
                targets.push(label.to_owned());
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

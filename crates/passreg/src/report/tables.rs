//! The per-row tables of `estimate`: `--registered` (every measurement with its
//! registered azimuth and residual) and `--positions` (every unit's position with its
//! covariance), as rows for any front end and as CSV (interface.md, "New options of
//! estimate").

use std::io::Write;

use serde::Serialize;

use super::wrap_deg;
use crate::diagnostics::Analysis;
use crate::diagnostics::uncertainty::position_covariance;
use crate::estimator::Estimate;
use crate::io::degrees_exact;
use crate::measurements::{Measurements, UnitAt};
use crate::sensor::Sensor;

/// One measurement row of `--registered`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegisteredRow {
    /// The target (`""` for a single unnamed target).
    pub target: String,
    /// The unit's key: its scan, or for timestamped data its time in nanoseconds since
    /// the measurements' time axis epoch (reports write [`Self::at`]).
    #[serde(skip)]
    pub scan: i64,
    /// The unit's scan, or time for timestamped data (in the file's format).
    #[serde(flatten)]
    pub at: UnitAt,
    /// The sensor id.
    pub sensor: String,
    /// The azimuth as read, degrees.
    pub azimuth_deg: f64,
    /// `wrap(z − β̂)`, degrees in (−180°, 180°]; `None` when the sensor's bias is not
    /// estimated.
    pub azimuth_registered_deg: Option<f64>,
    /// `wrap(z − β̂ − h(x̂))` at the unit's re-fitted position, degrees; `None` for rows
    /// not used.
    pub residual_deg: Option<f64>,
    /// `residual / σ`; `None` for rows not used.
    pub normalized_residual: Option<f64>,
    /// Whether the estimate used the row.
    pub used: bool,
    /// Why it was not used, or `suspected outlier` for a used row beyond the outlier
    /// threshold; empty otherwise.
    pub note: String,
    /// Where a moving sensor took the row from (math.md §19), `sensor_x, sensor_y` of a
    /// planar field or `sensor_lat, sensor_lon` of a geodetic one; `None` for a row taken
    /// from the sensor file's position.
    #[serde(flatten)]
    pub station: Option<StationPlace>,
}

/// A moving sensor's position at one row, as the measurement file gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum StationPlace {
    /// `sensor_x`, `sensor_y`.
    Planar {
        /// x.
        sensor_x: f64,
        /// y.
        sensor_y: f64,
    },
    /// `sensor_lat`, `sensor_lon`, degrees.
    Geodetic {
        /// Latitude.
        sensor_lat: f64,
        /// Longitude.
        sensor_lon: f64,
    },
}

impl StationPlace {
    /// The place of station `st` of `m` (`None` for a sensor's own, `st < n_sensors`).
    pub fn of(m: &Measurements, st: u32) -> Option<Self> {
        let station = m
            .stations()
            .get((st as usize).checked_sub(m.n_sensors())?)?;
        Some(match &station.geodetic {
            Some(g) => StationPlace::Geodetic {
                sensor_lat: g.point.lat_deg,
                sensor_lon: g.point.lon_deg,
            },
            None => StationPlace::Planar {
                sensor_x: station.position.x,
                sensor_y: station.position.y,
            },
        })
    }

    /// The two values, in column order.
    pub fn values(self) -> (f64, f64) {
        match self {
            StationPlace::Planar { sensor_x, sensor_y } => (sensor_x, sensor_y),
            StationPlace::Geodetic {
                sensor_lat,
                sensor_lon,
            } => (sensor_lat, sensor_lon),
        }
    }
}

/// Every measurement of `measurements`, unit by unit (targets, then scans, then sensors
/// in sensor order), with the registration of `estimate` and its `analysis`.
pub fn registered_rows(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
) -> Vec<RegisteredRow> {
    let offsets = measurements.offsets();
    let threshold = analysis.diagnostics.outlier_threshold;
    let mut rows = Vec::with_capacity(measurements.len());
    for (u, d) in analysis.units.iter().enumerate() {
        let unit = measurements.unit(u);
        let target = measurements.target_label(unit.key).to_owned();
        for (k, (&i, &z)) in unit.sensors.iter().zip(unit.azimuth_rad).enumerate() {
            let s = &sensors[i as usize];
            let bias = estimate.bias_rad[i as usize];
            let azimuth_deg = degrees_exact(z);
            let r = analysis.residual_rad[offsets[u] + k];
            let left_out = analysis.weight[offsets[u] + k] == 0.0;
            let used = d.used && !left_out;
            let (residual_deg, normalized) = if used && r.is_finite() {
                (Some(r.to_degrees()), Some(r / s.sigma_rad))
            } else {
                (None, None)
            };
            let note = if !bias.is_finite() {
                "sensor without usable data: bias not estimated".to_string()
            } else if let Some(why) = d.dropped {
                why.note().to_string()
            } else if left_out {
                "left out by the estimate (robust gate, or at its own sensor)".to_string()
            } else if normalized.is_some_and(|z| z.abs() > threshold) {
                "suspected outlier".to_string()
            } else {
                String::new()
            };
            rows.push(RegisteredRow {
                target: target.clone(),
                scan: unit.key.scan,
                at: measurements.unit_at(u),
                sensor: s.id.clone(),
                azimuth_deg,
                azimuth_registered_deg: bias
                    .is_finite()
                    .then(|| wrap_deg(azimuth_deg - bias.to_degrees())),
                residual_deg,
                normalized_residual: normalized,
                used,
                note,
                station: StationPlace::of(measurements, unit.stations[k]),
            });
        }
    }
    rows
}

/// One unit of `--positions`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PositionRow {
    /// The target (`""` for a single unnamed target).
    pub target: String,
    /// The unit's key: its scan, or for timestamped data its time in nanoseconds since
    /// the measurements' time axis epoch (reports write [`Self::at`]).
    #[serde(skip)]
    pub scan: i64,
    /// The unit's scan, or time for timestamped data (in the file's format).
    #[serde(flatten)]
    pub at: UnitAt,
    /// The re-fitted position at `β̂` (the unit's exact-ML position for those biases);
    /// `None` when the unit has none.
    pub x: Option<f64>,
    /// See `x`.
    pub y: Option<f64>,
    /// The position's covariance with the bias uncertainty included,
    /// `U⁻¹ + U⁻¹ C P Cᵀ U⁻¹` (math.md §10.3), length unit².
    pub var_x: Option<f64>,
    /// See `var_x`.
    pub cov_xy: Option<f64>,
    /// See `var_x`.
    pub var_y: Option<f64>,
    /// Bearings of the unit.
    pub measurements: usize,
    /// Whether the estimate used the unit.
    pub used: bool,
    /// The position's latitude (degrees, WGS-84) in a geodetic field (math.md §13; `x`, `y`
    /// are then km east and north of the field's centre in its local frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// The position's longitude, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// The covariance east/north at the position, metres²: `M C Mᵀ` of the frame's `C`
    /// ([`crate::geodesy::Frame::east_north_map`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub var_east_m2: Option<f64>,
    /// See `var_east_m2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cov_en_m2: Option<f64>,
    /// See `var_east_m2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub var_north_m2: Option<f64>,
}

/// Every unit of `measurements` with its position at the estimate and the covariance of
/// that position (`P` = the estimate's covariance of the biases).
pub fn position_rows(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
    analysis: &Analysis,
) -> Vec<PositionRow> {
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    let stations = measurements.station_table(sensors);
    (0..measurements.n_units())
        .map(|u| {
            let unit = measurements.unit(u);
            let d = &analysis.units[u];
            let x = d.fit.map(|f| f.position);
            let cov = x.and_then(|x| {
                let p = &estimate.covariance_rad2;
                position_covariance(stations, unit.sensors, unit.stations, &x, p)
            });
            let mut row = PositionRow {
                target: measurements.target_label(unit.key).to_owned(),
                scan: unit.key.scan,
                at: measurements.unit_at(u),
                x: x.map(|p| p.x),
                y: x.map(|p| p.y),
                var_x: cov.map(|c| c[(0, 0)]),
                cov_xy: cov.map(|c| c[(0, 1)]),
                var_y: cov.map(|c| c[(1, 1)]),
                measurements: unit.len(),
                used: d.used,
                lat: None,
                lon: None,
                var_east_m2: None,
                cov_en_m2: None,
                var_north_m2: None,
            };
            if let (Some(frame), Some(p)) = (frame, x) {
                let (lat, lon) = frame.to_geodetic(&p);
                (row.lat, row.lon) = (Some(lat), Some(lon));
                if let Some(c) = cov {
                    let m = frame.east_north_map(&p);
                    let m = nalgebra::Matrix2::new(m[0], m[1], m[2], m[3]);
                    let en = m * c * m.transpose() * 1e6;
                    row.var_east_m2 = Some(en[(0, 0)]);
                    row.cov_en_m2 = Some(en[(0, 1)]);
                    row.var_north_m2 = Some(en[(1, 1)]);
                }
            }
            row
        })
        .collect()
}

/// One point of a smoothed track (`--tracks`): a target's state at one of its times.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackRow {
    /// The target (`""` for a single unnamed target).
    pub target: String,
    /// The time: for timestamped data as the measurement file wrote it (seconds or ISO
    /// 8601 UTC), for scans `scan · scan_period_s` in seconds.
    pub time: String,
    /// Position.
    pub x: f64,
    /// See `x`.
    pub y: f64,
    /// Velocity, length unit per second.
    pub vx: f64,
    /// See `vx`.
    pub vy: f64,
    /// Standard deviations from the marginal covariance of the joint estimate (the biases'
    /// and offsets' uncertainty included; math.md §11, "Tracks out"); 0 for exactly known
    /// tracks.
    pub std_x: f64,
    /// See `std_x`.
    pub std_y: f64,
    /// See `std_x`.
    pub std_vx: f64,
    /// See `std_x`.
    pub std_vy: f64,
    /// The position's latitude (degrees, WGS-84) in a geodetic field (math.md §13; `x`,
    /// `y`, `vx`, `vy` are then km and km/s east and north in the field's local frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// The position's longitude, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
}

/// The smoothed tracks of an estimate made with a motion model and
/// [`crate::motion::MotionConfig::tracks`], in the order of the measurements' units; empty
/// for any other estimate. In a geodetic field of `sensors` each point also has its
/// latitude and longitude.
pub fn track_rows(
    sensors: &[Sensor],
    measurements: &Measurements,
    estimate: &Estimate,
) -> Vec<TrackRow> {
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    let motion = match &estimate.details {
        crate::estimator::MethodDetails::Ml(d) => d.motion.as_deref(),
        crate::estimator::MethodDetails::Mlr(_) => None,
    };
    let Some(md) = motion else {
        return Vec::new();
    };
    let keys = measurements.unit_keys();
    md.tracks
        .iter()
        .map(|p| {
            let place =
                frame.map(|f| f.to_geodetic(&crate::geometry::Point::new(p.state[0], p.state[2])));
            TrackRow {
                target: measurements.target_label(keys[p.unit]).to_owned(),
                time: match measurements.unit_at(p.unit) {
                    UnitAt::Time(t) => t,
                    UnitAt::Scan(_) => p.time_s.to_string(),
                },
                x: p.state[0],
                y: p.state[2],
                vx: p.state[1],
                vy: p.state[3],
                std_x: p.std[0],
                std_y: p.std[2],
                std_vx: p.std[1],
                std_vy: p.std[3],
                lat: place.map(|l| l.0),
                lon: place.map(|l| l.1),
            }
        })
        .collect()
}

/// Writes `--tracks`: `target,time,x,y,vx,vy,std_x,std_y,std_vx,std_vy`, and `lat,lon` at
/// the end in a geodetic field.
pub fn write_tracks(w: impl Write, rows: &[TrackRow]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, w);
    let geodetic = rows.iter().any(|r| r.lat.is_some());
    w.write_all(b"target,time,x,y,vx,vy,std_x,std_y,std_vx,std_vy")?;
    w.write_all(if geodetic { b",lat,lon\n" } else { b"\n" })?;
    let mut buf = String::new();
    for r in rows {
        buf.clear();
        push_text(&mut buf, &r.target);
        buf.push(',');
        buf.push_str(&r.time);
        for v in [r.x, r.y, r.vx, r.vy, r.std_x, r.std_y, r.std_vx, r.std_vy] {
            buf.push(',');
            push_number(&mut buf, Some(v));
        }
        if geodetic {
            for v in [r.lat, r.lon] {
                buf.push(',');
                push_number(&mut buf, v);
            }
        }
        buf.push('\n');
        w.write_all(buf.as_bytes())?;
    }
    w.flush()
}

/// Appends a CSV text field, quoted when it would not read back as it is.
fn push_text(buf: &mut String, s: &str) {
    let quote =
        s.contains([',', '"', '\n', '\r']) || s.starts_with('#') || s.trim_ascii().len() != s.len();
    if quote {
        buf.push('"');
        buf.push_str(&s.replace('"', "\"\""));
        buf.push('"');
    } else {
        buf.push_str(s);
    }
}

/// Appends a number (shortest round-trip form), or nothing for `None`.
fn push_number(buf: &mut String, v: Option<f64>) {
    if let Some(v) = v.filter(|v| v.is_finite()) {
        buf.push_str(&v.to_string());
    }
}

/// Writes `--registered` (`time` in place of `scan` for timestamped data): `scan,sensor,azimuth_deg,azimuth_registered_deg,residual_deg,
/// normalized_residual,used,note` (empty fields for `None`), after a first column `target`
/// when a row names a target (as the measurement file does).
pub fn write_registered(w: impl Write, rows: &[RegisteredRow]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, w);
    let named = rows.iter().any(|r| !r.target.is_empty());
    if named {
        w.write_all(b"target,")?;
    }
    w.write_all(rows.first().map_or("scan", |r| r.at.key()).as_bytes())?;
    w.write_all(
        b",sensor,azimuth_deg,azimuth_registered_deg,residual_deg,normalized_residual,used,note",
    )?;
    // A moving sensor's rows say where they were taken from (math.md §19).
    let stations = rows.iter().find_map(|r| r.station);
    match stations {
        Some(StationPlace::Planar { .. }) => w.write_all(b",sensor_x,sensor_y\n")?,
        Some(StationPlace::Geodetic { .. }) => w.write_all(b",sensor_lat,sensor_lon\n")?,
        None => w.write_all(b"\n")?,
    }
    let mut buf = String::new();
    for r in rows {
        buf.clear();
        if named {
            push_text(&mut buf, &r.target);
            buf.push(',');
        }
        buf.push_str(&format!("{},", r.at));
        push_text(&mut buf, &r.sensor);
        buf.push(',');
        push_number(&mut buf, Some(r.azimuth_deg));
        buf.push(',');
        push_number(&mut buf, r.azimuth_registered_deg);
        buf.push(',');
        push_number(&mut buf, r.residual_deg);
        buf.push(',');
        push_number(&mut buf, r.normalized_residual);
        buf.push_str(if r.used { ",true," } else { ",false," });
        push_text(&mut buf, &r.note);
        if stations.is_some() {
            let (a, b) = r.station.map_or((None, None), |p| {
                let (a, b) = p.values();
                (Some(a), Some(b))
            });
            buf.push(',');
            push_number(&mut buf, a);
            buf.push(',');
            push_number(&mut buf, b);
        }
        buf.push('\n');
        w.write_all(buf.as_bytes())?;
    }
    w.flush()
}

/// Writes `--positions`: `target,scan,x,y` (`time` in place of `scan` for timestamped data),,var_x,cov_xy,var_y,measurements,used`.
pub fn write_positions(w: impl Write, rows: &[PositionRow]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 16, w);
    let key = rows.first().map_or("scan", |r| r.at.key());
    let geodetic = rows.iter().any(|r| r.lat.is_some());
    let extra = if geodetic {
        ",lat,lon,var_east_m2,cov_en_m2,var_north_m2"
    } else {
        ""
    };
    w.write_all(
        format!("target,{key},x,y,var_x,cov_xy,var_y,measurements,used{extra}\n").as_bytes(),
    )?;
    let mut buf = String::new();
    for r in rows {
        buf.clear();
        push_text(&mut buf, &r.target);
        buf.push_str(&format!(",{}", r.at));
        for v in [r.x, r.y, r.var_x, r.cov_xy, r.var_y] {
            buf.push(',');
            push_number(&mut buf, v);
        }
        buf.push_str(&format!(",{},{}", r.measurements, r.used));
        if geodetic {
            for v in [r.lat, r.lon, r.var_east_m2, r.cov_en_m2, r.var_north_m2] {
                buf.push(',');
                push_number(&mut buf, v);
            }
        }
        buf.push('\n');
        w.write_all(buf.as_bytes())?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::diagnostics::{DiagnosticsOptions, analyse};
    use crate::estimator::Estimator;
    use crate::scenario::Scenario;
    use crate::simulation::{run_rng, simulate_trajectory};

    #[test]
    fn rows_cover_every_measurement_and_unit() {
        let s = Scenario::paper();
        // Sensor C misses every fifth scan: those units have two bearings.
        let m = simulate_trajectory(
            &s.sensors,
            &s.truth(),
            1.0,
            &mut run_rng(4, 0),
            |j, _, i| !(j % 5 == 0 && i == 2),
        )
        .unwrap();
        let est = crate::ml::MlConfig::default()
            .check()
            .unwrap()
            .estimate(&s.sensors, &m)
            .unwrap();
        let a = analyse(&s.sensors, &m, &est, &DiagnosticsOptions::default());
        let rows = registered_rows(&s.sensors, &m, &est, &a);
        assert_eq!(rows.len(), m.len());
        let used = rows.iter().filter(|r| r.used).count();
        assert_eq!(used, est.measurements_used);
        for r in &rows {
            let reg = r.azimuth_registered_deg.unwrap();
            let b = est.bias_rad[s.sensors.iter().position(|x| x.id == r.sensor).unwrap()];
            assert!((wrap_deg(r.azimuth_deg - b.to_degrees()) - reg).abs() < 1e-12);
            assert!(reg > -180.0 && reg <= 180.0);
            assert_eq!(r.used, r.residual_deg.is_some());
            if !r.used {
                assert_eq!(r.note, "unit with fewer than three bearings");
            }
        }
        let pos = position_rows(&s.sensors, &m, &est, &a);
        assert_eq!(pos.len(), 100);
        for (u, p) in pos.iter().enumerate() {
            assert!(p.x.is_some() && p.var_x.unwrap() > 0.0 && p.var_y.unwrap() > 0.0);
            assert!(p.cov_xy.unwrap().powi(2) < p.var_x.unwrap() * p.var_y.unwrap());
            assert_eq!(p.used, u % 5 != 0);
            let truth = s.truth().points[u].position;
            let (dx, dy) = (p.x.unwrap() - truth.x, p.y.unwrap() - truth.y);
            // Within 6 standard deviations of the truth.
            assert!(dx * dx < 36.0 * p.var_x.unwrap() && dy * dy < 36.0 * p.var_y.unwrap());
        }
        let mut csv = Vec::new();
        write_registered(&mut csv, &rows).unwrap();
        let text = String::from_utf8(csv).unwrap();
        assert_eq!(text.lines().count(), m.len() + 1);
        assert!(
            text.lines().nth(1).unwrap().starts_with("1,A,"),
            "{}",
            text.lines().nth(1).unwrap()
        );
        let mut csv = Vec::new();
        write_positions(&mut csv, &pos).unwrap();
        assert_eq!(String::from_utf8(csv).unwrap().lines().count(), 101);
    }
}

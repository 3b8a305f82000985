//! Tables in and out. In: a path (read by `passreg::io`, errors as `file:line: field …`)
//! or the columns of an in-memory table. Out: the library's sensors, measurements and
//! trajectories as columns (a dict of name → list or NumPy array), angles written as by
//! `passreg::io`'s writers, so that a table read back gives the same `f64`, and times
//! (`time` in place of `scan`, math.md §11) as the text the writers write (seconds or ISO
//! 8601 UTC, in the input's format), so that none is rounded.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use passreg::convention::columns::{TableKind, UnusedColumns, unused_columns};
use passreg::io::{Platforms, ReadOptions, SensorField, degrees_exact};
use passreg::motion::KnownTracks;
use passreg::request::conventions::ReadContext;
use passreg::time::{TimeAxis, Timestamp};
use passreg::{Measurements, Sensor, Trajectory};

use crate::errors::to_py;

/// An input table as the Python layer hands it over: a path, or columns.
pub enum Table<'py> {
    /// A CSV file.
    Path(PathBuf),
    /// Column name → sequence (list, tuple or NumPy array).
    Columns(Bound<'py, PyDict>),
}

impl<'py> FromPyObject<'_, 'py> for Table<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(d) = ob.cast::<PyDict>() {
            return Ok(Table::Columns(d.to_owned()));
        }
        Ok(Table::Path(ob.extract()?))
    }
}

/// The sensors of a table.
pub fn sensors(table: &Table<'_>) -> PyResult<Vec<Sensor>> {
    match table {
        Table::Path(p) => passreg::io::read_sensors(p).map_err(to_py),
        Table::Columns(c) => crate::columns::sensors(c),
    }
}

/// The measurements of a table, checked against `sensors`, rows grouped into units with
/// `options` (the time tolerance of a `time` column).
pub fn measurements(
    table: &Table<'_>,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> PyResult<Measurements> {
    match table {
        Table::Path(p) => passreg::io::read_measurements_with(p, sensors, options).map_err(to_py),
        Table::Columns(c) => crate::columns::measurements(c, sensors, options),
    }
}

/// The sensors of a table, a sensor's position possibly empty where its measurements give
/// their own (math.md §19; completed by [`field`]).
pub fn sensor_field(table: &Table<'_>) -> PyResult<SensorField> {
    match table {
        Table::Path(p) => {
            let bytes = read_path(p)?;
            passreg::io::parse_sensor_field(&bytes, &p.display().to_string()).map_err(to_py)
        }
        Table::Columns(c) => {
            crate::columns::with_columns("sensors", c, passreg::io::sensor_field_from_columns)
        }
    }
}

/// The platforms of a table (`platforms`: `sensor`, `time` or `scan`, a position,
/// optional `heading_deg`) for the sensor field `field`, headings in the unit of
/// `options`.
pub fn platforms(
    table: &Table<'_>,
    field: &SensorField,
    options: &ReadOptions,
) -> PyResult<Platforms> {
    match table {
        Table::Path(p) => {
            let bytes = read_path(p)?;
            passreg::io::parse_platforms(
                &bytes,
                &p.display().to_string(),
                field,
                &options.conventions,
            )
            .map_err(to_py)
        }
        Table::Columns(c) => crate::columns::with_columns("platforms", c, |cols| {
            passreg::io::platforms_from_columns(cols, field, &options.conventions)
        }),
    }
}

/// The bytes of a file, or the library's I/O error.
fn read_path(p: &std::path::Path) -> PyResult<Vec<u8>> {
    std::fs::read(p).map_err(|source| {
        to_py(passreg::Error::Io {
            path: p.to_path_buf(),
            source,
        })
    })
}

/// The sensors (their positions completed) and the measurements of the field `field`
/// (math.md §19: per-row positions, the platforms' tracks), with what the reader noted.
pub fn field(
    table: &Table<'_>,
    field: &SensorField,
    options: &ReadOptions,
    platforms: Option<&Platforms>,
) -> PyResult<(Vec<Sensor>, Measurements, passreg::io::ReadNotes)> {
    match table {
        Table::Path(p) => {
            let bytes = read_path(p)?;
            passreg::io::parse_field(&bytes, &p.display().to_string(), field, options, platforms)
                .map_err(to_py)
        }
        Table::Columns(c) => crate::columns::with_columns("measurements", c, |cols| {
            passreg::io::field_from_columns(cols, field, options, platforms)
        }),
    }
}

/// [`field`] with the columns of the sensor table `sensors_table` that are not used: what
/// the conventions' warnings look at.
pub fn field_noted(
    table: &Table<'_>,
    sensors_table: &Table<'_>,
    sensors: &SensorField,
    options: &ReadOptions,
    platforms: Option<&Platforms>,
) -> PyResult<(Vec<Sensor>, Measurements, ReadContext)> {
    let (s, m, notes) = field(table, sensors, options, platforms)?;
    Ok((s, m, context(sensors_table, notes)?))
}

/// The reading context: what the reader of the measurements noted, and the columns of the
/// sensor table that are not used.
fn context(sensors_table: &Table<'_>, notes: passreg::io::ReadNotes) -> PyResult<ReadContext> {
    let sensor_columns = match sensors_table {
        Table::Path(p) => match std::fs::read(p) {
            Ok(bytes) => {
                passreg::io::sensor_file_columns(&bytes, &p.display().to_string()).map_err(to_py)?
            }
            Err(_) => UnusedColumns::default(),
        },
        Table::Columns(c) => {
            let names: Vec<String> = c.keys().iter().filter_map(|k| k.extract().ok()).collect();
            unused_columns(TableKind::Sensors, names.iter().map(String::as_str))
        }
    };
    Ok(ReadContext {
        notes,
        sensor_columns,
    })
}

/// The trajectory of a table, with its time axis for a `time` column (`None` for scans).
pub fn trajectory(table: &Table<'_>) -> PyResult<(Trajectory, Option<TimeAxis>)> {
    match table {
        Table::Path(p) => passreg::io::read_trajectory_timed(p).map_err(to_py),
        Table::Columns(c) => crate::columns::trajectory(c),
    }
}

/// [`trajectory`] for the field of `sensors`: `lat`, `lon` with geodetic sensors (placed in
/// their frame), `x`, `y` otherwise.
pub fn trajectory_in(
    table: &Table<'_>,
    sensors: &[Sensor],
) -> PyResult<(Trajectory, Option<TimeAxis>)> {
    match table {
        Table::Path(p) => passreg::io::read_trajectory_in(p, sensors).map_err(to_py),
        Table::Columns(c) => crate::columns::trajectory_in(c, sensors),
    }
}

/// The known tracks of a table (`--known-tracks`: `target`, `scan` or `time`, `x`, `y`,
/// optional `std_x`, `std_y`; or `lat`, `lon`[, `alt_m`], optional `std_m`, the kind of
/// the sensors) for the field of `sensors`, read by the library's reader.
pub fn known_tracks(table: &Table<'_>, sensors: &[Sensor]) -> PyResult<KnownTracks> {
    match table {
        Table::Path(p) => passreg::io::read_known_tracks_in(p, sensors).map_err(to_py),
        Table::Columns(c) => crate::columns::known_tracks(c, sensors),
    }
}

/// The beacons of a table (`--beacons`: `id`, `x`, `y`[, `std`] or `lat`, `lon`[,
/// `alt_m`, `std_m`]) for the field of `sensors`.
pub fn beacons(table: &Table<'_>, sensors: &[Sensor]) -> PyResult<Vec<passreg::beacon::Beacon>> {
    match table {
        Table::Path(p) => passreg::io::read_beacons(p, sensors).map_err(to_py),
        Table::Columns(c) => crate::columns::with_columns("beacons", c, |cols| {
            passreg::io::beacons_from_columns(cols, sensors)
        }),
    }
}

/// How messages name a table: a file by its path, columns by `name`.
pub fn name_of(table: &Table<'_>, name: &str) -> String {
    match table {
        Table::Path(p) => p.display().to_string(),
        Table::Columns(_) => name.to_owned(),
    }
}

/// The text of the time `key` nanoseconds after the epoch of `axis`, in its format (as
/// `passreg::io`'s writers write it).
pub fn time_text(axis: TimeAxis, key: i64) -> String {
    Timestamp(axis.epoch.0 + key).format(axis.format)
}

/// Sensors as columns `id`, `x`, `y` (`lat`, `lon` for sensors on the Earth, as the
/// library's writer writes them), `sigma_deg` and, when any sensor has one, `bias_deg` and
/// `clock_offset_s` (NaN for a sensor without).
pub fn sensor_columns<'py>(py: Python<'py>, sensors: &[Sensor]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let ids: Vec<&str> = sensors.iter().map(|s| s.id.as_str()).collect();
    d.set_item("id", PyList::new(py, ids)?)?;
    let col = |f: &dyn Fn(&Sensor) -> f64| {
        PyArray1::from_vec(py, sensors.iter().map(f).collect::<Vec<f64>>())
    };
    if !sensors.is_empty() && sensors.iter().all(|s| s.geodetic.is_some()) {
        let point = |s: &Sensor| {
            s.geodetic
                .map(|g| g.point)
                .expect("every sensor is geodetic")
        };
        d.set_item("lat", col(&|s| point(s).lat_deg))?;
        d.set_item("lon", col(&|s| point(s).lon_deg))?;
        if sensors.iter().any(|s| point(s).alt_m.is_some()) {
            d.set_item("alt_m", col(&|s| point(s).alt_m.unwrap_or(f64::NAN)))?;
        }
    } else {
        d.set_item("x", col(&|s| s.position.x))?;
        d.set_item("y", col(&|s| s.position.y))?;
    }
    d.set_item("sigma_deg", col(&|s| degrees_exact(s.sigma_rad)))?;
    if sensors.iter().any(|s| s.bias_rad.is_some()) {
        d.set_item(
            "bias_deg",
            col(&|s| s.bias_rad.map_or(f64::NAN, degrees_exact)),
        )?;
    }
    if sensors.iter().any(|s| s.clock_offset_s.is_some()) {
        d.set_item(
            "clock_offset_s",
            col(&|s| s.clock_offset_s.unwrap_or(f64::NAN)),
        )?;
    }
    Ok(d)
}

/// Measurements as columns `scan` (or `time`, as text, for timestamped measurements),
/// `sensor`, `azimuth_deg` and, when the measurements name their targets, `target`: one
/// row per measurement, unit by unit (targets in order of first appearance, scans or
/// times ascending), sensors in sensor-list order within a unit. Measurements of moving
/// sensors (math.md §19) add where each row was taken from, `sensor_x`, `sensor_y` (or
/// `sensor_lat`, `sensor_lon`), NaN for the rows taken from the sensor file's position.
pub fn measurement_columns<'py>(
    py: Python<'py>,
    sensors: &[Sensor],
    m: &Measurements,
) -> PyResult<Bound<'py, PyDict>> {
    let n = m.len();
    let mut scan = Vec::with_capacity(n);
    let mut azimuth = Vec::with_capacity(n);
    // One string object per sensor and target, shared by every row that names it.
    let ids: Vec<Bound<'py, PyString>> = sensors.iter().map(|s| PyString::new(py, &s.id)).collect();
    let labels: Vec<Bound<'py, PyString>> =
        m.targets().iter().map(|t| PyString::new(py, t)).collect();
    let mut sensor = Vec::with_capacity(n);
    let mut target = Vec::with_capacity(if m.has_named_targets() { n } else { 0 });
    let axis = m.time_axis();
    let mut time = Vec::with_capacity(if axis.is_some() { n } else { 0 });
    let moving = m.has_stations();
    let mut place = (Vec::new(), Vec::new());
    for u in m.units() {
        // One string object per unit, shared by its rows.
        let at = axis.map(|a| PyString::new(py, &time_text(a, u.key.scan)));
        for ((&s, &a), &st) in u.sensors.iter().zip(u.azimuth_rad).zip(u.stations) {
            if moving {
                let (x, y) = match passreg::report::tables::StationPlace::of(m, st) {
                    Some(p) => p.values(),
                    None => (f64::NAN, f64::NAN),
                };
                place.0.push(x);
                place.1.push(y);
            }
            match &at {
                Some(t) => time.push(t.clone()),
                None => scan.push(u.key.scan),
            }
            sensor.push(ids[s as usize].clone());
            azimuth.push(degrees_exact(a));
            if m.has_named_targets() {
                target.push(labels[u.key.target as usize].clone());
            }
        }
    }
    let d = PyDict::new(py);
    if axis.is_some() {
        d.set_item("time", PyList::new(py, time)?)?;
    } else {
        d.set_item("scan", PyArray1::from_vec(py, scan))?;
    }
    d.set_item("sensor", PyList::new(py, sensor)?)?;
    d.set_item("azimuth_deg", PyArray1::from_vec(py, azimuth))?;
    if m.has_named_targets() {
        d.set_item("target", PyList::new(py, target)?)?;
    }
    if moving {
        let geodetic = sensors.iter().any(|s| s.geodetic.is_some());
        let (a, b) = if geodetic {
            ("sensor_lat", "sensor_lon")
        } else {
            ("sensor_x", "sensor_y")
        };
        d.set_item(a, PyArray1::from_vec(py, place.0))?;
        d.set_item(b, PyArray1::from_vec(py, place.1))?;
    }
    Ok(d)
}

/// A trajectory as columns `scan` (or, on the time axis `axis`, `time` as text), `x`, `y`
/// and, when any point has a label, `target`.
pub fn trajectory_columns<'py>(
    py: Python<'py>,
    t: &Trajectory,
    axis: Option<TimeAxis>,
    frame: Option<&passreg::geodesy::Frame>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let points = &t.points;
    match axis {
        Some(a) => d.set_item(
            "time",
            PyList::new(py, points.iter().map(|p| time_text(a, p.scan)))?,
        )?,
        None => d.set_item(
            "scan",
            PyArray1::from_vec(py, points.iter().map(|p| p.scan).collect::<Vec<i64>>()),
        )?,
    }
    // The frame's km, or the points of the ellipsoid they stand for.
    let (a, b): (Vec<f64>, Vec<f64>) = points
        .iter()
        .map(|p| match frame {
            Some(f) => f.to_geodetic(&p.position),
            None => (p.position.x, p.position.y),
        })
        .unzip();
    let (na, nb) = if frame.is_some() {
        ("lat", "lon")
    } else {
        ("x", "y")
    };
    d.set_item(na, PyArray1::from_vec(py, a))?;
    d.set_item(nb, PyArray1::from_vec(py, b))?;
    if points.iter().any(|p| !p.target.is_empty()) {
        d.set_item(
            "target",
            PyList::new(py, points.iter().map(|p| p.target.as_str()))?,
        )?;
    }
    Ok(d)
}

//! Tables in and out. In: a path (read by `passreg::io`, errors as `file:line: field …`)
//! or the columns of an in-memory table. Out: the library's sensors, measurements and
//! trajectories as columns (a dict of name → list or NumPy array), angles written as by
//! `passreg::io`'s writers, so that a table read back gives the same `f64`.

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use passreg::io::degrees_exact;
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

/// The measurements of a table, checked against `sensors`.
pub fn measurements(table: &Table<'_>, sensors: &[Sensor]) -> PyResult<Measurements> {
    match table {
        Table::Path(p) => passreg::io::read_measurements(p, sensors).map_err(to_py),
        Table::Columns(c) => crate::columns::measurements(c, sensors),
    }
}

/// The trajectory of a table.
pub fn trajectory(table: &Table<'_>) -> PyResult<Trajectory> {
    match table {
        Table::Path(p) => passreg::io::read_trajectory(p).map_err(to_py),
        Table::Columns(c) => crate::columns::trajectory(c),
    }
}

/// Sensors as columns `id`, `x`, `y`, `sigma_deg` and, when any sensor has one,
/// `bias_deg` (NaN for a sensor without).
pub fn sensor_columns<'py>(py: Python<'py>, sensors: &[Sensor]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let ids: Vec<&str> = sensors.iter().map(|s| s.id.as_str()).collect();
    d.set_item("id", PyList::new(py, ids)?)?;
    let col = |f: &dyn Fn(&Sensor) -> f64| {
        PyArray1::from_vec(py, sensors.iter().map(f).collect::<Vec<f64>>())
    };
    d.set_item("x", col(&|s| s.position.x))?;
    d.set_item("y", col(&|s| s.position.y))?;
    d.set_item("sigma_deg", col(&|s| degrees_exact(s.sigma_rad)))?;
    if sensors.iter().any(|s| s.bias_rad.is_some()) {
        d.set_item(
            "bias_deg",
            col(&|s| s.bias_rad.map_or(f64::NAN, degrees_exact)),
        )?;
    }
    Ok(d)
}

/// Measurements as columns `scan`, `sensor`, `azimuth_deg` and, when the measurements
/// name their targets, `target`: one row per measurement, unit by unit (targets in order
/// of first appearance, scans ascending), sensors in sensor-list order within a unit.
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
    for u in m.units() {
        for (&s, &a) in u.sensors.iter().zip(u.azimuth_rad) {
            scan.push(u.key.scan);
            sensor.push(ids[s as usize].clone());
            azimuth.push(degrees_exact(a));
            if m.has_named_targets() {
                target.push(labels[u.key.target as usize].clone());
            }
        }
    }
    let d = PyDict::new(py);
    d.set_item("scan", PyArray1::from_vec(py, scan))?;
    d.set_item("sensor", PyList::new(py, sensor)?)?;
    d.set_item("azimuth_deg", PyArray1::from_vec(py, azimuth))?;
    if m.has_named_targets() {
        d.set_item("target", PyList::new(py, target)?)?;
    }
    Ok(d)
}

/// A trajectory as columns `scan`, `x`, `y` and, when any point has a label, `target`.
pub fn trajectory_columns<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let points = &t.points;
    d.set_item(
        "scan",
        PyArray1::from_vec(py, points.iter().map(|p| p.scan).collect::<Vec<i64>>()),
    )?;
    d.set_item(
        "x",
        PyArray1::from_vec(
            py,
            points.iter().map(|p| p.position.x).collect::<Vec<f64>>(),
        ),
    )?;
    d.set_item(
        "y",
        PyArray1::from_vec(
            py,
            points.iter().map(|p| p.position.y).collect::<Vec<f64>>(),
        ),
    )?;
    if points.iter().any(|p| !p.target.is_empty()) {
        d.set_item(
            "target",
            PyList::new(py, points.iter().map(|p| p.target.as_str()))?,
        )?;
    }
    Ok(d)
}

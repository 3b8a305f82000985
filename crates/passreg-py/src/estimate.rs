//! `passreg.estimate` (the native part): the keywords parsed into the library's request
//! ([`passreg::request::EstimateRequest`]) and resolved in the steps of `passreg estimate`,
//! so that the first error is the same: the keywords and the types of their values, the
//! method, what the options refuse whatever the data, the sensor table, the measurement
//! table, the known tracks, the settings (checked by the library); then the estimate over
//! the sensors with usable data and its analysis. The library's notices for the keywords
//! that do not apply come first in the warnings. The result keeps the estimate, its
//! analysis and the tables, so that the report, the registered measurements, the positions
//! and the tracks are built when asked for. With a motion model the smoothed tracks are
//! always computed (the command line computes them for `--tracks` only; they change
//! nothing else).

use std::sync::OnceLock;
use std::time::Instant;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use passreg::report::tables::{TrackRow, position_rows, track_rows};
use passreg::report::{EstimateReport, matrix_deg2, wrap_deg};
use passreg::request::{OptionId, Outcome, RequestError};
use passreg::{Measurements, Sensor, UnitAt};

use crate::errors::{SPELLING, refused, to_py};
use crate::options::{self, known_tracks_table};
use crate::tables::{self, Table};
use crate::{method, runtime};

/// Estimates the biases; see the module docs.
#[pyfunction]
#[pyo3(signature = (sensors, measurements, method_name, options = None))]
pub fn estimate(
    py: Python<'_>,
    sensors: Table<'_>,
    measurements: Table<'_>,
    method_name: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyEstimate> {
    let t0 = Instant::now();
    let mut request = options::parse("estimate", options)?;
    let known = known_tracks_table(options)?;
    let beacons = crate::options::table_keyword(options, "beacons")?;
    let platforms = crate::options::table_keyword(options, "platforms")?;
    request.method = method(method_name)?;
    let plan = request.plan().map_err(refused)?;
    let sensors_table = sensors;
    let field = tables::sensor_field(&sensors_table)?;
    let platforms = match &platforms {
        Some(p) => Some(tables::platforms(p, &field, &plan.read_options)?),
        None => None,
    };
    let (sensors, measurements, read) = tables::field_noted(
        &measurements,
        &sensors_table,
        &field,
        &plan.read_options,
        platforms.as_ref(),
    )?;
    let known = match &known {
        Some(k) => Some(tables::known_tracks(k, &sensors)?),
        None => None,
    };
    let resolved = plan
        .resolve(&sensors, &measurements, known)
        .map_err(refused)?
        .noting(read);
    let beacons = match &beacons {
        Some(b) => Some(tables::beacons(b, &sensors)?),
        None => None,
    };
    let mut resolved = resolved.with_beacons(beacons).map_err(to_py)?;
    let motion = &mut resolved.settings.motion;
    motion.tracks = motion.is_active();
    let read_s = t0.elapsed().as_secs_f64();
    let outcome = py
        .detach(|| resolved.run(&sensors, &measurements, read_s))
        .map_err(to_py)?;
    Ok(PyEstimate {
        sensors,
        measurements,
        outcome,
        report: OnceLock::new(),
    })
}

/// The result of `passreg.estimate` (the native part; `passreg.EstimateResult` wraps it).
#[pyclass(module = "passreg._passreg", frozen, name = "Estimate")]
pub struct PyEstimate {
    sensors: Vec<Sensor>,
    measurements: Measurements,
    outcome: Outcome,
    /// The report, built on first use.
    report: OnceLock<EstimateReport>,
}

impl PyEstimate {
    /// The report of this estimate, the keywords named as Python names them.
    fn report(&self) -> &EstimateReport {
        self.report.get_or_init(|| {
            self.outcome
                .report(&self.sensors, &self.measurements, SPELLING)
        })
    }

    /// Whether the estimate went through the track blocks (a motion model or known tracks).
    fn tracked(&self) -> bool {
        self.outcome.settings.motion.is_active()
    }

    /// Sensor id → `f(i)`, in sensor order.
    fn per_sensor<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(usize) -> f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (i, s) in self.sensors.iter().enumerate() {
            d.set_item(&s.id, f(i))?;
        }
        Ok(d)
    }
}

#[pymethods]
impl PyEstimate {
    /// The report as JSON text: the command line's `estimate --format json`, the options in
    /// its warnings named as `spelling` names them: `"keyword"` (Python's) or `"flag"` (the
    /// command line's: the very report of `passreg estimate`).
    #[pyo3(signature = (spelling = "keyword"))]
    fn json(&self, spelling: &str) -> PyResult<String> {
        let s = crate::spelling(spelling)?;
        if s == SPELLING {
            serde_json::to_string(self.report()).map_err(runtime)
        } else {
            let r = self.outcome.report(&self.sensors, &self.measurements, s);
            serde_json::to_string(&r).map_err(runtime)
        }
    }

    /// Sensor id → estimated bias, degrees wrapped to (−180°, 180°] (the report's
    /// `bias_deg`), in sensor order; NaN for a sensor without usable data.
    fn bias_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = &self.outcome.covered.estimate.bias_rad;
        self.per_sensor(py, |i| wrap_deg(b[i].to_degrees()))
    }

    /// Sensor id → standard deviation of the bias, degrees (the report's `std_deg`);
    /// NaN for a sensor without usable data.
    fn std_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.report();
        let d = PyDict::new(py);
        for s in &r.sensors {
            d.set_item(&s.id, s.std_deg.unwrap_or(f64::NAN))?;
        }
        Ok(d)
    }

    /// The covariance of the biases, degrees², an n × n array in sensor order (NaN in the
    /// row and column of a sensor without usable data, `null` in the JSON).
    fn covariance_deg2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = matrix_deg2(&self.outcome.covered.estimate.covariance_rad2);
        let n = rows.len();
        let flat: Vec<f64> = rows
            .into_iter()
            .flatten()
            .map(|v| if v.is_finite() { v } else { f64::NAN })
            .collect();
        PyArray1::from_vec(py, flat).reshape([n, n])
    }

    /// The ids of the sensors without usable data (not estimated), in sensor order.
    #[getter]
    fn sensors_without_data(&self) -> Vec<String> {
        self.outcome
            .covered
            .without_data
            .iter()
            .map(|&i| self.sensors[i].id.clone())
            .collect()
    }

    /// The method's name (`ml`, `mlr`, `mmlr`).
    #[getter]
    fn method(&self) -> &'static str {
        self.outcome.covered.estimate.method.name()
    }

    /// Iterations performed.
    #[getter]
    fn iterations(&self) -> usize {
        self.outcome.covered.estimate.iterations
    }

    /// Whether the stopping rule was met.
    #[getter]
    fn converged(&self) -> bool {
        self.outcome.covered.estimate.converged()
    }

    /// The warnings of the estimate (the report's `diagnostics.warnings`: what the
    /// command line prints on standard error).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        passreg::warning::messages(&self.outcome.warnings(SPELLING))
            .into_iter()
            .map(str::to_string)
            .collect()
    }

    /// The codes of the warnings, in the same order (the report's
    /// `diagnostics.warning_codes`).
    #[getter]
    fn warning_codes(&self) -> Vec<&'static str> {
        let w = self.outcome.warnings(SPELLING);
        w.iter().map(|w| w.code().as_str()).collect()
    }

    /// `(read_s, solve_s)`: the time taken by the inputs (reading files, or taking the
    /// columns) and by the estimation alone, seconds.
    #[getter]
    fn timings(&self) -> (f64, f64) {
        (self.outcome.timings.read_s, self.outcome.timings.solve_s)
    }

    /// Every measurement with its registration, as columns: the command line's
    /// `--registered` table (`target` first when the measurements name targets; empty
    /// fields there are NaN here).
    fn registered_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = self
            .outcome
            .registered_rows(&self.sensors, &self.measurements);
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        if rows.iter().any(|r| !r.target.is_empty()) {
            d.set_item(
                "target",
                PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
            )?;
        }
        key_column(py, &d, rows.iter().map(|r| (&r.at, r.scan)))?;
        d.set_item(
            "sensor",
            PyList::new(py, rows.iter().map(|r| r.sensor.as_str()))?,
        )?;
        d.set_item("azimuth_deg", array(py, rows.iter().map(|r| r.azimuth_deg)))?;
        d.set_item(
            "azimuth_registered_deg",
            array(py, rows.iter().map(|r| nan(r.azimuth_registered_deg))),
        )?;
        d.set_item(
            "residual_deg",
            array(py, rows.iter().map(|r| nan(r.residual_deg))),
        )?;
        d.set_item(
            "normalized_residual",
            array(py, rows.iter().map(|r| nan(r.normalized_residual))),
        )?;
        d.set_item("used", array(py, rows.iter().map(|r| r.used)))?;
        d.set_item(
            "note",
            PyList::new(py, rows.iter().map(|r| r.note.as_str()))?,
        )?;
        Ok(d)
    }

    /// Every unit's position at the estimate and its covariance, as columns: the command
    /// line's `--positions` table (empty fields there are NaN here). With a motion model
    /// or known tracks an `InputError`, as `--positions` is at the command line: the
    /// positions are the tracks ([`PyEstimate::track_columns`]).
    fn position_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if self.tracked() {
            return Err(refused(RequestError::NotWithMotion(OptionId::Positions)));
        }
        let rows = position_rows(
            &self.sensors,
            self.outcome.measurements(&self.measurements),
            &self.outcome.covered.estimate,
            &self.outcome.analysis,
        );
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        d.set_item(
            "target",
            PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
        )?;
        key_column(py, &d, rows.iter().map(|r| (&r.at, r.scan)))?;
        d.set_item("x", array(py, rows.iter().map(|r| nan(r.x))))?;
        d.set_item("y", array(py, rows.iter().map(|r| nan(r.y))))?;
        d.set_item("var_x", array(py, rows.iter().map(|r| nan(r.var_x))))?;
        d.set_item("cov_xy", array(py, rows.iter().map(|r| nan(r.cov_xy))))?;
        d.set_item("var_y", array(py, rows.iter().map(|r| nan(r.var_y))))?;
        d.set_item(
            "measurements",
            array(py, rows.iter().map(|r| r.measurements as i64)),
        )?;
        d.set_item("used", array(py, rows.iter().map(|r| r.used)))?;
        Ok(d)
    }

    /// The smoothed tracks, as columns: the command line's `--tracks` table (`target`,
    /// `time` as text, `x`, `y`, `vx`, `vy`, `std_x`, `std_y`, `std_vx`, `std_vy`, and
    /// `lat`, `lon` in a geodetic field; for scans `time` is `scan · scan_period` seconds). Without a motion model or known
    /// tracks an `InputError`, as `--tracks` is at the command line.
    fn track_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if !self.tracked() {
            return Err(refused(RequestError::TracksNeedMotion));
        }
        let rows = track_rows(
            &self.sensors,
            self.outcome.measurements(&self.measurements),
            &self.outcome.covered.estimate,
        );
        let d = PyDict::new(py);
        d.set_item(
            "target",
            PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
        )?;
        d.set_item(
            "time",
            PyList::new(py, rows.iter().map(|r| r.time.as_str()))?,
        )?;
        let columns: [(&str, TrackField); 8] = [
            ("x", |r| r.x),
            ("y", |r| r.y),
            ("vx", |r| r.vx),
            ("vy", |r| r.vy),
            ("std_x", |r| r.std_x),
            ("std_y", |r| r.std_y),
            ("std_vx", |r| r.std_vx),
            ("std_vy", |r| r.std_vy),
        ];
        for (name, f) in columns {
            d.set_item(name, array(py, rows.iter().map(f)))?;
        }
        if rows.iter().any(|r| r.lat.is_some()) {
            let lat = rows.iter().map(|r| r.lat.unwrap_or(f64::NAN));
            d.set_item("lat", array(py, lat))?;
            let lon = rows.iter().map(|r| r.lon.unwrap_or(f64::NAN));
            d.set_item("lon", array(py, lon))?;
        }
        Ok(d)
    }
}

/// A number of a row of the tracks.
type TrackField = fn(&TrackRow) -> f64;

/// The unit key column of a table of rows (`at`, `scan`): `scan` (integers) or, for
/// timestamped data, `time` (the text the command line writes).
fn key_column<'a, 'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    rows: impl ExactSizeIterator<Item = (&'a UnitAt, i64)> + Clone,
) -> PyResult<()> {
    let timed = rows
        .clone()
        .next()
        .is_some_and(|(at, _)| matches!(at, UnitAt::Time(_)));
    if timed {
        let text = rows.map(|(at, _)| match at {
            UnitAt::Time(t) => t.as_str(),
            UnitAt::Scan(_) => "",
        });
        d.set_item("time", PyList::new(py, text)?)
    } else {
        d.set_item("scan", array(py, rows.map(|(_, scan)| scan)))
    }
}

/// A NumPy array of the values (`f64`, `i64` or `bool`).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    values: impl Iterator<Item = T>,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, values.collect())
}

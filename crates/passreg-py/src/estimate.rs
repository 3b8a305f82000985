//! `passreg.estimate` (the native part): the steps of `passreg estimate`, in its order, so
//! that the first error is the same: the keywords and the types of their values, the
//! method, the sensor table, the measurement table, the settings (checked by the
//! library); then the estimate over the sensors with usable data
//! ([`passreg::coverage::estimate_covered`]) and its analysis
//! ([`passreg::diagnostics::analyse`]), with the warnings for keywords the method does
//! not use first in the diagnostics' warnings. The result keeps the estimate, its analysis
//! and the tables, so that the report, the registered measurements and the positions are
//! built when asked for.

use std::sync::OnceLock;
use std::time::Instant;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use passreg::coverage::{CoveredEstimate, estimate_covered};
use passreg::diagnostics::{Analysis, DiagnosticsOptions, analyse};
use passreg::report::tables::{position_rows, registered_rows};
use passreg::report::{EstimateReport, EstimateTimings, matrix_deg2, wrap_deg};
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::{Measurements, Sensor};

use crate::errors::to_py;
use crate::options::Options;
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
    let options = Options::parse("estimate", options)?;
    let method = method(method_name)?;
    let sensors = tables::sensors(&sensors)?;
    let measurements = tables::measurements(&measurements, &sensors)?;
    let settings = options.settings(EstimatorSettings::default(), &sensors)?;
    build_estimator(method, &settings).map_err(to_py)?;
    let read_s = t0.elapsed().as_secs_f64();
    let warnings = options.inapplicable(method);
    let (covered, analysis, solve_s) = py
        .detach(|| {
            let t = Instant::now();
            let covered =
                estimate_covered(method, &settings, &sensors, &measurements, options.strict)?;
            let solve_s = t.elapsed().as_secs_f64();
            let diagnostics = DiagnosticsOptions {
                estimate_sigma: options.estimate_sigma,
                ..Default::default()
            };
            let mut analysis = analyse(&sensors, &measurements, &covered.estimate, &diagnostics);
            analysis.diagnostics.warnings.splice(0..0, warnings);
            Ok::<_, passreg::Error>((covered, analysis, solve_s))
        })
        .map_err(to_py)?;
    Ok(PyEstimate {
        sensors,
        measurements,
        covered,
        analysis,
        settings,
        timings: EstimateTimings { read_s, solve_s },
        report: OnceLock::new(),
    })
}

/// The result of `passreg.estimate` (the native part; `passreg.EstimateResult` wraps it).
#[pyclass(module = "passreg._passreg", frozen, name = "Estimate")]
pub struct PyEstimate {
    sensors: Vec<Sensor>,
    measurements: Measurements,
    covered: CoveredEstimate,
    analysis: Analysis,
    settings: EstimatorSettings,
    timings: EstimateTimings,
    /// The report, built on first use.
    report: OnceLock<EstimateReport>,
}

impl PyEstimate {
    /// The command line's report of this estimate.
    fn report(&self) -> &EstimateReport {
        self.report.get_or_init(|| {
            EstimateReport::with_analysis(
                &self.covered.estimate,
                &self.sensors,
                &self.measurements,
                self.timings.clone(),
                &self.analysis,
                Some(&self.settings),
            )
        })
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
    /// The report as JSON text: the command line's `estimate --format json`.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(self.report()).map_err(runtime)
    }

    /// Sensor id → estimated bias, degrees wrapped to (−180°, 180°] (the report's
    /// `bias_deg`), in sensor order; NaN for a sensor without usable data.
    fn bias_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = &self.covered.estimate.bias_rad;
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
        let rows = matrix_deg2(&self.covered.estimate.covariance_rad2);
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
        self.covered
            .without_data
            .iter()
            .map(|&i| self.sensors[i].id.clone())
            .collect()
    }

    /// The method's name (`ml`, `mlr`, `mmlr`).
    #[getter]
    fn method(&self) -> &'static str {
        self.covered.estimate.method.name()
    }

    /// Iterations performed.
    #[getter]
    fn iterations(&self) -> usize {
        self.covered.estimate.iterations
    }

    /// Whether the stopping rule was met.
    #[getter]
    fn converged(&self) -> bool {
        self.covered.estimate.converged()
    }

    /// The warnings of the estimate (the report's `diagnostics.warnings`: what the
    /// command line prints on standard error).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.analysis.diagnostics.warnings.clone()
    }

    /// `(read_s, solve_s)`: the time taken by the inputs (reading files, or taking the
    /// columns) and by the estimation alone, seconds.
    #[getter]
    fn timings(&self) -> (f64, f64) {
        (self.timings.read_s, self.timings.solve_s)
    }

    /// Every measurement with its registration, as columns: the command line's
    /// `--registered` table (`target` first when the measurements name targets; empty
    /// fields there are NaN here).
    fn registered_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = registered_rows(
            &self.sensors,
            &self.measurements,
            &self.covered.estimate,
            &self.analysis,
        );
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        if rows.iter().any(|r| !r.target.is_empty()) {
            d.set_item(
                "target",
                PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
            )?;
        }
        d.set_item("scan", array(py, rows.iter().map(|r| r.scan)))?;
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
    /// line's `--positions` table (empty fields there are NaN here).
    fn position_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = position_rows(
            &self.sensors,
            &self.measurements,
            &self.covered.estimate,
            &self.analysis,
        );
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        d.set_item(
            "target",
            PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
        )?;
        d.set_item("scan", array(py, rows.iter().map(|r| r.scan)))?;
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
}

/// A NumPy array of the values (`f64`, `i64` or `bool`).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    values: impl Iterator<Item = T>,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, values.collect())
}

//! The results handed to Python: the library's reports, kept as they are and serialised on
//! request (serde_json), so that `to_dict()` is the command line's JSON key for key.

use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::report::{CrlbReport, EstimateReport};

/// A covariance in degrees² as a 2-D NumPy array.
fn matrix<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let m = rows.first().map_or(0, Vec::len);
    numpy::PyArray1::from_vec(py, flat).reshape([n, m])
}

/// The result of `passreg.estimate` (the native part; `passreg.EstimateResult` wraps it).
#[pyclass(module = "passreg._passreg", frozen, name = "Estimate")]
pub struct PyEstimate {
    pub report: EstimateReport,
    /// The estimate's warnings, as the command line prints them on standard error.
    pub warnings: Vec<String>,
}

#[pymethods]
impl PyEstimate {
    /// The report as JSON text: the command line's `estimate --format json`.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(&self.report)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Sensor id → estimated bias, degrees, in sensor order.
    fn bias_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.report.sensors {
            d.set_item(&s.id, s.bias_deg)?;
        }
        Ok(d)
    }

    /// Sensor id → standard deviation of the bias, degrees.
    fn std_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.report.sensors {
            d.set_item(&s.id, s.std_deg)?;
        }
        Ok(d)
    }

    /// The covariance of the biases, degrees², an n × n array in sensor order (NaN in the
    /// row and column of a sensor without usable data, `null` in the JSON).
    fn covariance_deg2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .report
            .covariance_deg2
            .iter()
            .map(|r| r.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
            .collect();
        matrix(py, &rows)
    }

    /// Whether the stopping rule was met.
    #[getter]
    fn converged(&self) -> bool {
        self.report.converged
    }

    /// The warnings of the estimate.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// `(read_s, solve_s)`: the time taken by the inputs (reading files, or taking the
    /// columns) and by the estimation alone, seconds.
    #[getter]
    fn timings(&self) -> (f64, f64) {
        (self.report.timings.read_s, self.report.timings.solve_s)
    }
}

/// The result of `passreg.crlb` (the native part).
#[pyclass(module = "passreg._passreg", frozen, name = "Crlb")]
pub struct PyCrlb {
    pub report: CrlbReport,
    pub warnings: Vec<String>,
}

#[pymethods]
impl PyCrlb {
    /// The report as JSON text: the command line's `crlb --format json`.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(&self.report)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Sensor id → `√CRLB_ii`, degrees.
    fn crlb_std_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.report.sensors {
            d.set_item(&s.id, s.crlb_std_deg)?;
        }
        Ok(d)
    }

    /// The bound, degrees², n × n.
    fn covariance_deg2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.report.covariance_deg2)
    }

    /// The warnings of the bound.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
}

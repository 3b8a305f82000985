//! `passreg.crlb` (the native part): the Cramér–Rao lower bound of the biases, reported
//! as `passreg crlb --format json` ([`passreg::report::CrlbReport`], warnings included).

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::report::CrlbReport;

use crate::errors::to_py;
use crate::runtime;
use crate::tables::{self, Table};

/// The bound of `sensors` for the true `trajectory`; with `measurements`, only the
/// (unit, sensor) pairs that were measured count.
#[pyfunction]
#[pyo3(signature = (sensors, trajectory, measurements = None))]
pub fn crlb(
    py: Python<'_>,
    sensors: Table<'_>,
    trajectory: Table<'_>,
    measurements: Option<Table<'_>>,
) -> PyResult<PyCrlb> {
    let sensors = tables::sensors(&sensors)?;
    let truth = tables::trajectory(&trajectory)?;
    let measured = match &measurements {
        Some(m) => Some(tables::measurements(m, &sensors)?),
        None => None,
    };
    let bound = py
        .detach(|| passreg::crlb::crlb(&sensors, &truth, measured.as_ref()))
        .map_err(to_py)?;
    Ok(PyCrlb {
        report: CrlbReport::new(&bound, &sensors),
    })
}

/// The result of `passreg.crlb` (the native part; `passreg.CrlbResult` wraps it).
#[pyclass(module = "passreg._passreg", frozen, name = "Crlb")]
pub struct PyCrlb {
    report: CrlbReport,
}

#[pymethods]
impl PyCrlb {
    /// The report as JSON text: the command line's `crlb --format json`.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(&self.report).map_err(runtime)
    }

    /// Sensor id → `√CRLB_ii`, degrees.
    fn crlb_std_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.report.sensors {
            d.set_item(&s.id, s.crlb_std_deg)?;
        }
        Ok(d)
    }

    /// The bound, degrees², n × n in sensor order.
    fn covariance_deg2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = &self.report.covariance_deg2;
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat).reshape([rows.len(), rows.len()])
    }

    /// Scaled condition number of the bias information (`None` when it cannot be formed).
    #[getter]
    fn condition_number(&self) -> Option<f64> {
        self.report.condition_number
    }

    /// The warnings of the bound (the report's `warnings`).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.report.warnings.clone()
    }
}

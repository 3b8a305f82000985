//! `passreg.crlb` (the native part): the Cramér–Rao lower bound of the biases, reported
//! as `passreg crlb --format json` ([`passreg::report::CrlbReport`], warnings included),
//! in the steps of `passreg crlb`: the tables (a trajectory and measurements with times
//! or with scans, not one of each), the motion keywords (`passreg-cli/src/motion.rs`),
//! then the bound ([`passreg::bound::bound`]: of the per-unit model, or of the motion model,
//! math.md §11).

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::io::ReadOptions;
use passreg::motion::Motion;
use passreg::report::CrlbReport;

use crate::errors::{input, to_py};
use crate::options::Options;
use crate::runtime;
use crate::tables::{self, Table};

/// The bound of `sensors` for the true `trajectory`; with `measurements`, only the
/// (unit, sensor) pairs that were measured count. `options` are the motion keywords.
#[pyfunction]
#[pyo3(signature = (sensors, trajectory, measurements = None, options = None))]
pub fn crlb(
    py: Python<'_>,
    sensors: Table<'_>,
    trajectory: Table<'_>,
    measurements: Option<Table<'_>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyCrlb> {
    let options = Options::parse("crlb", options)?;
    let sensors = tables::sensors(&sensors)?;
    let (truth, truth_axis) = tables::trajectory(&trajectory)?;
    let measured = match &measurements {
        Some(m) => Some(tables::measurements(m, &sensors, &ReadOptions::default())?),
        None => None,
    };
    let measured_axis = measured.as_ref().and_then(|m| m.time_axis());
    if let Some(m) = &measurements
        && truth_axis.is_some() != measured_axis.is_some()
    {
        let has = |timed: bool| if timed { "times" } else { "scans" };
        return Err(input(format!(
            "{} has {} but {} has {}: both must have scans or both times",
            tables::name_of(&trajectory, "trajectory"),
            has(truth_axis.is_some()),
            tables::name_of(m, "measurements"),
            has(measured_axis.is_some()),
        )));
    }
    let (motion, warnings) = options.motion_config(truth_axis.is_some(), false)?;
    if motion.motion == Motion::None && motion.estimate_time_offsets {
        return Err(input(
            "estimate_time_offsets needs a motion model (motion cv) to tie the clocks together",
        ));
    }
    let options = passreg::bound::BoundOptions {
        measured: measured.as_ref(),
        motion: Some(&motion),
        time: truth_axis,
    };
    let bound = py
        .detach(|| passreg::bound::bound(&sensors, &truth, &options))
        .map_err(to_py)?;
    let mut report = CrlbReport::of(&bound, &sensors);
    report.warnings.splice(0..0, warnings);
    Ok(PyCrlb { report })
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

    /// Sensor id → the bound of its clock offset's standard deviation, seconds (0 for the
    /// reference; `None` without `estimate_time_offsets`): the report's
    /// `time_offset_crlb_std_s`.
    fn time_offset_crlb_std_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.report.sensors {
            d.set_item(&s.id, s.time_offset_crlb_std_s)?;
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

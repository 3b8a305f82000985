//! `passreg._passreg`: the native part of the Python package `passreg` (python/).
//!
//! It only turns Python values into calls of the `passreg` library and the library's
//! results into Python values; the mathematics, the checks of every input value and the
//! reports are the library's. The Python layer (python/passreg/) turns DataFrames into
//! columns, columns back into DataFrames, and documents the API.
//!
//! The GIL is released while estimating, bounding and simulating Monte Carlo runs
//! ([`Python::detach`]), so that Python threads can run estimates side by side.

mod columns;
mod errors;
mod montecarlo;
mod options;
mod results;
mod scenario;
mod sweep;
mod tables;

use std::time::Instant;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::Method;
use passreg::report::{CrlbReport, EstimateReport, EstimateTimings};
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::simulation::{run_rng, simulate as simulate_scenario};

use errors::{InputError, input, to_py};
use results::{PyCrlb, PyEstimate};
use scenario::PyScenario;
use tables::Table;

/// A method name (`ml`, `mlr`, `mmlr`) as a [`Method`].
pub(crate) fn method(name: &str) -> PyResult<Method> {
    name.parse::<Method>()
        .map_err(|e| input(format!("invalid parameter method: {e}")))
}

/// A scenario argument: a `Scenario`, a built-in name or the path of a TOML file.
pub(crate) fn scenario_of(ob: &Bound<'_, PyAny>) -> PyResult<Py<PyScenario>> {
    if let Ok(s) = ob.cast::<PyScenario>() {
        return Ok(s.clone().unbind());
    }
    let path: std::path::PathBuf = ob.extract().map_err(|_| {
        input(format!(
            "scenario: expected a passreg.Scenario, a built-in name or a path, got {}",
            ob.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    Py::new(ob.py(), PyScenario::load(path)?)
}

/// Estimates the biases (the native part of `passreg.estimate`): the steps of
/// `passreg estimate`, in its order, so that the first error is the same.
#[pyfunction]
#[pyo3(signature = (sensors, measurements, method_name, options = None))]
fn estimate(
    py: Python<'_>,
    sensors: Table<'_>,
    measurements: Table<'_>,
    method_name: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyEstimate> {
    let t0 = Instant::now();
    let method = method(method_name)?;
    let sensors = tables::sensors(&sensors)?;
    let settings = options::apply("estimate", EstimatorSettings::default(), options, &sensors)?;
    let estimator = build_estimator(method, &settings).map_err(to_py)?;
    let measurements = tables::measurements(&measurements, &sensors)?;
    let read_s = t0.elapsed().as_secs_f64();
    let (result, solve_s) = py.detach(|| {
        let t1 = Instant::now();
        let r = estimator.estimate(&sensors, &measurements);
        (r, t1.elapsed().as_secs_f64())
    });
    let result = result.map_err(to_py)?;
    let mut warnings = Vec::new();
    if !result.converged() {
        warnings.push(format!(
            "{} did not converge after {} iterations; the estimate is returned as it stands",
            result.method.label(),
            result.iterations
        ));
    }
    let report = EstimateReport::new(
        &result,
        &sensors,
        &measurements,
        EstimateTimings { read_s, solve_s },
    );
    Ok(PyEstimate { report, warnings })
}

/// The Cramér–Rao lower bound of the biases (the native part of `passreg.crlb`).
#[pyfunction]
#[pyo3(signature = (sensors, trajectory, measurements = None))]
fn crlb(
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
    let mut warnings = Vec::new();
    if bound.dropped_at_sensor > 0 {
        warnings.push(format!(
            "{} (scan, sensor) pair(s) left out: the true position is at the sensor, where its \
             bearing is undefined",
            bound.dropped_at_sensor
        ));
    }
    Ok(PyCrlb {
        report: CrlbReport::new(&bound, &sensors),
        warnings,
    })
}

/// One simulated data set of a scenario: ChaCha8 stream 0 of `seed` (the data of
/// `passreg simulate --seed` and of Monte Carlo run 0), as three column dicts.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    seed: u64,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let scenario = scenario_of(scenario)?;
    let sc = &scenario.get().scenario;
    let sim = py.detach(|| simulate_scenario(sc, &mut run_rng(seed, 0)));
    Ok((
        tables::sensor_columns(py, &sim.sensors)?,
        tables::measurement_columns(py, &sim.sensors, &sim.measurements)?,
        tables::trajectory_columns(py, &sim.truth)?,
    ))
}

/// The sensors of a table, as columns (a file is read and checked by the library).
#[pyfunction]
fn read_sensors<'py>(py: Python<'py>, sensors: Table<'py>) -> PyResult<Bound<'py, PyDict>> {
    tables::sensor_columns(py, &tables::sensors(&sensors)?)
}

/// The measurements of a table, checked against the sensors, as columns.
#[pyfunction]
fn read_measurements<'py>(
    py: Python<'py>,
    measurements: Table<'py>,
    sensors: Table<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let sensors = tables::sensors(&sensors)?;
    let m = tables::measurements(&measurements, &sensors)?;
    tables::measurement_columns(py, &sensors, &m)
}

/// The trajectory of a table, as columns.
#[pyfunction]
fn read_trajectory<'py>(py: Python<'py>, trajectory: Table<'py>) -> PyResult<Bound<'py, PyDict>> {
    tables::trajectory_columns(py, &tables::trajectory(&trajectory)?)
}

/// The estimator keywords (`estimate(**options)`), in order.
#[pyfunction]
fn estimator_options() -> Vec<&'static str> {
    options::ESTIMATOR.iter().map(|k| k.name).collect()
}

/// The module.
#[pymodule]
fn _passreg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyEstimate>()?;
    m.add_class::<PyCrlb>()?;
    m.add_function(wrap_pyfunction!(estimate, m)?)?;
    m.add_function(wrap_pyfunction!(crlb, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(read_sensors, m)?)?;
    m.add_function(wrap_pyfunction!(read_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(estimator_options, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_check, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_runs, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_reduce, m)?)?;
    m.add("BUILT_IN_SCENARIOS", passreg::scenario::BUILT_IN.to_vec())?;
    m.add("COLUMNAR", columns::SUPPORTED)?;
    Ok(())
}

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
mod crlb;
mod errors;
mod estimate;
mod import;
mod map;
mod montecarlo;
mod options;
mod scenario;
mod sweep;
mod tables;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::Method;
use passreg::io::ReadOptions;
use passreg::request::Spelling;
use passreg::request::simulate::simulation;
use passreg::time::TimeFormat;

use errors::{InputError, SPELLING, input};
use scenario::PyScenario;
use tables::Table;

/// A failure that is not the input's fault, as a `RuntimeError`.
pub(crate) fn runtime(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(e.to_string())
}

/// A method name (`ml`, `mlr`, `mmlr`) as a [`Method`].
pub(crate) fn method(name: &str) -> PyResult<Method> {
    name.parse::<Method>()
        .map_err(|e| input(format!("invalid parameter method: {e}")))
}

/// A spelling of the options by name: `keyword` (Python's) or `flag` (the command line's).
pub(crate) fn spelling(name: &str) -> PyResult<Spelling> {
    match name {
        "keyword" => Ok(Spelling::Keyword),
        "flag" => Ok(Spelling::Flag),
        other => Err(input(format!(
            "invalid parameter spelling: \"{other}\" (expected keyword or flag)"
        ))),
    }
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

/// One simulated data set of a scenario: ChaCha8 stream 0 of `seed` (the data of
/// `passreg simulate --seed` and of Monte Carlo run 0), as three column dicts, and the
/// warnings of `passreg simulate` as (code, message) pairs. `time_format` (`seconds`,
/// `iso`) is how the times of a scenario in continuous time are written (scans stay scans,
/// with a warning).
#[pyfunction]
#[pyo3(signature = (scenario, seed, time_format = "seconds"))]
#[allow(clippy::type_complexity)]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    seed: u64,
    time_format: &str,
) -> PyResult<(
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Vec<(&'static str, String)>,
)> {
    let format = match time_format {
        "seconds" => TimeFormat::Seconds,
        "iso" => TimeFormat::Iso,
        other => {
            return Err(input(format!(
                "invalid parameter time_format: \"{other}\" (expected seconds or iso)"
            )));
        }
    };
    let scenario = scenario_of(scenario)?;
    let sc = &scenario.get().scenario;
    let out = py.detach(|| simulation(sc, seed, format, SPELLING));
    let (sim, warnings) = (out.simulated, out.warnings);
    Ok((
        tables::sensor_columns(py, &sim.sensors)?,
        tables::measurement_columns(py, &sim.sensors, &sim.measurements)?,
        tables::trajectory_columns(
            py,
            &sim.truth,
            sim.truth_time,
            sim.sensors
                .iter()
                .find_map(|s| s.geodetic.map(|g| g.frame))
                .as_ref(),
        )?,
        warnings
            .into_iter()
            .map(|w| (w.code().as_str(), w.message().to_string()))
            .collect(),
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
    let m = tables::measurements(&measurements, &sensors, &ReadOptions::default())?;
    tables::measurement_columns(py, &sensors, &m)
}

/// The trajectory of a table, as columns.
#[pyfunction]
fn read_trajectory<'py>(py: Python<'py>, trajectory: Table<'py>) -> PyResult<Bound<'py, PyDict>> {
    let (t, axis) = tables::trajectory(&trajectory)?;
    tables::trajectory_columns(py, &t, axis, None)
}

/// The keywords of `estimate(**options)`, in order (`montecarlo` and `sweep` take those
/// of [`estimator_settings`], `crlb` those of [`motion_options`]).
#[pyfunction]
fn estimator_options() -> Vec<String> {
    options::keyword_names("estimate")
}

/// The keywords of `montecarlo(**options)` and `sweep(**options)`: the estimator settings
/// and the motion options.
#[pyfunction]
fn estimator_settings() -> Vec<String> {
    options::keyword_names("montecarlo")
}

/// The keywords of `crlb(**options)`: the motion options and the bias prior.
#[pyfunction]
fn motion_options() -> Vec<String> {
    options::keyword_names("crlb")
}

/// The module.
#[pymodule]
fn _passreg(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let input_error = m.py().get_type::<InputError>();
    // The keyword of the option at fault; `None` unless an error is about one.
    input_error.setattr("option", m.py().None())?;
    m.add("InputError", input_error)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<estimate::PyEstimate>()?;
    m.add_class::<crlb::PyCrlb>()?;
    m.add_function(wrap_pyfunction!(estimate::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(crlb::crlb, m)?)?;
    m.add_function(wrap_pyfunction!(map::map, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(read_sensors, m)?)?;
    m.add_function(wrap_pyfunction!(read_measurements, m)?)?;
    m.add_function(wrap_pyfunction!(read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(import::read_format, m)?)?;
    m.add_function(wrap_pyfunction!(estimator_options, m)?)?;
    m.add_function(wrap_pyfunction!(estimator_settings, m)?)?;
    m.add_function(wrap_pyfunction!(motion_options, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_check, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_runs, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::montecarlo_reduce, m)?)?;
    m.add("BUILT_IN_SCENARIOS", passreg::scenario::BUILT_IN.to_vec())?;
    Ok(())
}

//! Scenarios from Python: a built-in name, a TOML file, or TOML text, parsed by the
//! library. A `Scenario` pickles as its source, so that it can travel to Dask workers.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use passreg::scenario::{Scenario, load_scenario};

use crate::errors::to_py;
use crate::tables::{sensor_columns, trajectory_columns};

/// Where a scenario came from (what it pickles as).
#[derive(Clone, Debug)]
enum Source {
    /// A built-in name or the path of a TOML file.
    Load(String),
    /// TOML text with the name it gets when it has no `name` key.
    Toml { text: String, name: String },
}

/// A simulation scenario: sensors with their true biases and the true target trajectories.
#[pyclass(module = "passreg._passreg", frozen, name = "Scenario")]
pub struct PyScenario {
    pub scenario: Scenario,
    source: Source,
}

impl PyScenario {
    fn from_source(source: Source) -> PyResult<Self> {
        let scenario = match &source {
            Source::Load(s) => load_scenario(s),
            Source::Toml { text, name } => {
                Scenario::from_toml_str(text, &format!("<scenario {name}>"), name)
            }
        }
        .map_err(to_py)?;
        Ok(PyScenario { scenario, source })
    }
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario (`paper`, `four_sensors`, `baseline_linger`) or a TOML file.
    #[staticmethod]
    pub fn load(name_or_path: std::path::PathBuf) -> PyResult<Self> {
        let s = name_or_path.to_string_lossy().into_owned();
        let is_builtin = passreg::scenario::BUILT_IN.contains(&s.as_str());
        // A file is kept by its absolute path, so that a copy unpickled elsewhere (a Dask
        // worker with another working directory) reads the same file.
        let s = if is_builtin {
            s
        } else {
            std::path::absolute(&name_or_path)
                .map(|p| p.to_string_lossy().into_owned())
                .unwrap_or(s)
        };
        Self::from_source(Source::Load(s))
    }

    /// A scenario from TOML text (the format of `scenarios/paper.toml`); `name` is its
    /// name when the text has no `name` key.
    #[staticmethod]
    #[pyo3(signature = (text, name = "scenario".to_string()))]
    fn from_toml(text: String, name: String) -> PyResult<Self> {
        Self::from_source(Source::Toml { text, name })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// Its description.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.description
    }

    /// The sensors, as columns (with `bias_deg`).
    fn sensor_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        sensor_columns(py, &self.scenario.sensors)
    }

    /// The true trajectory, as columns.
    fn trajectory_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let frame = self
            .scenario
            .sensors
            .iter()
            .find_map(|s| s.geodetic.map(|g| g.frame));
        trajectory_columns(py, &self.scenario.truth(), None, frame.as_ref())
    }

    fn __repr__(&self) -> String {
        format!(
            "passreg.Scenario({:?}: {} sensors, {} target(s), {} units)",
            self.scenario.name,
            self.scenario.sensors.len(),
            self.scenario.targets.len(),
            self.scenario.n_units()
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        let cls = py.get_type::<PyScenario>();
        let (ctor, args) = match &this.source {
            Source::Load(s) => (cls.getattr("load")?, (s.clone(),).into_pyobject(py)?),
            Source::Toml { text, name } => (
                cls.getattr("from_toml")?,
                (text.clone(), name.clone()).into_pyobject(py)?,
            ),
        };
        PyTuple::new(py, [ctor, args.into_any()])
    }
}

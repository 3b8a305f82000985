//! Monte Carlo from Python: `passreg.montecarlo` (the library's engine with the settings of
//! `passreg montecarlo`, reported as its JSON: the library's report plus the settings) and
//! the two halves of `passreg.sweep` (a range of runs on a worker; the reduction of all the
//! runs elsewhere, identical to one process).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::montecarlo::{MonteCarloReport, run_monte_carlo};
use passreg::request::{Experiment as Resolved, MonteCarloRequest};

use crate::errors::refused;
use crate::options;
use crate::scenario::PyScenario;
use crate::{method, scenario_of};

/// One experiment, from the arguments of `montecarlo` (the same for every call of a sweep,
/// so that every worker runs the same estimators).
pub(crate) struct Experiment {
    /// The scenario simulated.
    pub(crate) scenario: Py<PyScenario>,
    /// The library's experiment: the estimators, the configuration, the notices.
    pub(crate) resolved: Resolved,
}

impl Experiment {
    pub(crate) fn new(
        scenario: &Bound<'_, PyAny>,
        runs: usize,
        seed: u64,
        methods: &[String],
        scan_step: usize,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut request = MonteCarloRequest {
            runs,
            seed,
            methods: Vec::new(),
            scan_step,
            options: options::parse("montecarlo", options)?.options,
        };
        request.check().map_err(refused)?;
        request.methods = methods.iter().map(|m| method(m)).collect::<PyResult<_>>()?;
        let scenario = scenario_of(scenario)?;
        let resolved = request.resolve(&scenario.get().scenario).map_err(refused)?;
        Ok(Experiment { scenario, resolved })
    }

    /// The command line's JSON of `report`, its warnings naming the options as `spelling`
    /// names them (`"keyword"` or `"flag"`); an `InputError` when every estimate of every
    /// run failed, as at the command line.
    pub(crate) fn json(&self, report: &MonteCarloReport, spelling: &str) -> PyResult<String> {
        let s = crate::spelling(spelling)?;
        Ok(self.resolved.json(report, s).map_err(refused)?.to_string())
    }
}

/// The Monte Carlo experiment in this process; returns the command line's
/// `montecarlo --format json` as text. `options` are the estimator keywords
/// (`epsilon_deg` defaults to the scenario's); `spelling` names the options in the
/// warnings (`"keyword"` or `"flag"`).
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, methods, scan_step, options = None, spelling = "keyword"))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    runs: usize,
    seed: u64,
    methods: Vec<String>,
    scan_step: usize,
    options: Option<&Bound<'_, PyDict>>,
    spelling: &str,
) -> PyResult<String> {
    let e = Experiment::new(scenario, runs, seed, &methods, scan_step, options)?;
    let sc = &e.scenario.get().scenario;
    let r = &e.resolved;
    let report = py
        .detach(|| run_monte_carlo(sc, &r.estimators, &r.config, None))
        .map_err(crate::errors::to_py)?;
    e.json(&report, spelling)
}

//! Monte Carlo from Python: `passreg.montecarlo` (the library's engine with the settings of
//! `passreg montecarlo`, reported as its JSON: the library's report plus the settings) and
//! the two halves of `passreg.sweep` (a range of runs on a worker; the reduction of all the
//! runs elsewhere, identical to one process).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::montecarlo::{MonteCarloConfig, MonteCarloReport, run_monte_carlo};
use passreg::motion::Motion;
use passreg::report::MonteCarloSettings;
use passreg::settings::{EstimatorSettings, build_estimators};
use passreg::{Estimator, Method};

use crate::errors::{input, to_py};
use crate::options::Options;
use crate::scenario::PyScenario;
use crate::{method, runtime, scenario_of};

/// One experiment's settings, from the arguments of `montecarlo` (the same for every call
/// of a sweep, so that every worker runs the same estimators).
pub(crate) struct Experiment {
    /// The scenario simulated.
    pub(crate) scenario: Py<PyScenario>,
    /// The methods, each once, in the order given.
    pub(crate) methods: Vec<Method>,
    /// Their estimators, with the settings of the keywords.
    pub(crate) estimators: Vec<Box<dyn Estimator>>,
    /// Runs, seed, curves.
    pub(crate) config: MonteCarloConfig,
    /// The settings block of the JSON.
    settings: MonteCarloSettings,
    /// The warnings for keywords that do not apply (motion keywords, keywords that none
    /// of the methods uses), in the command line's order.
    inapplicable: Vec<String>,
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
        let options = Options::parse("montecarlo", options)?;
        if runs == 0 {
            return Err(input("invalid parameter runs: must be at least 1"));
        }
        // As `passreg montecarlo`: each method once, in the order given.
        let mut list = Vec::new();
        for m in methods {
            let m = method(m)?;
            if !list.contains(&m) {
                list.push(m);
            }
        }
        let scenario = scenario_of(scenario)?;
        let sc = &scenario.get().scenario;
        // The motion model of exact ML and of the bound (math.md §11).
        let timed = sc.clocks.is_some();
        let (motion, mut inapplicable) = options.motion_config(timed, false)?;
        if motion.motion != Motion::None && list.iter().any(|&m| m != Method::Ml) {
            inapplicable.push(format!(
                "motion {} applies to ml only; mlr and mmlr estimate with a free position per \
                 scan",
                motion.motion.name()
            ));
        }
        let settings = options.settings(
            EstimatorSettings::for_scenario(sc),
            &sc.sensors,
            motion.clone(),
        )?;
        let estimators = build_estimators(&list, &settings).map_err(to_py)?;
        // The settings block of the command line states γ_min as it was given.
        let min_crossing_deg = options
            .min_crossing_deg
            .unwrap_or(passreg::mlr::DEFAULT_MIN_CROSSING_DEG);
        inapplicable.extend(options.unused_by_any(&list));
        let block = MonteCarloSettings::new(&list, &settings, min_crossing_deg, scan_step)
            .with_time(&settings, timed);
        Ok(Experiment {
            scenario,
            methods: list,
            estimators,
            config: MonteCarloConfig {
                runs,
                seed,
                scan_step: (scan_step > 0).then_some(scan_step),
                iteration_curve: true,
                keep_runs: false,
                motion,
            },
            settings: block,
            inapplicable,
        })
    }

    /// The command line's JSON of `report`: the report and the settings used; an error
    /// when every estimate of every run failed, as at the command line.
    pub(crate) fn json(&self, report: &MonteCarloReport) -> PyResult<String> {
        if let Some(why) = report.every_estimate_failed() {
            return Err(input(format!("every estimate of every run failed: {why}")));
        }
        let mut v = serde_json::to_value(report).map_err(runtime)?;
        // As `passreg montecarlo`: keywords that do not apply, then per method its failed
        // runs and the estimates that did not converge.
        let mut warnings = self.inapplicable.clone();
        warnings.extend(report.warnings(&self.methods));
        v["settings"] = serde_json::to_value(&self.settings).map_err(runtime)?;
        v["warnings"] = serde_json::json!(warnings);
        Ok(v.to_string())
    }
}

/// The Monte Carlo experiment in this process; returns the command line's
/// `montecarlo --format json` as text. `options` are the estimator keywords
/// (`epsilon_deg` defaults to the scenario's).
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, methods, scan_step, options = None))]
pub fn montecarlo(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    runs: usize,
    seed: u64,
    methods: Vec<String>,
    scan_step: usize,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let e = Experiment::new(scenario, runs, seed, &methods, scan_step, options)?;
    let sc = &e.scenario.get().scenario;
    let report = py
        .detach(|| run_monte_carlo(sc, &e.estimators, &e.config, None))
        .map_err(to_py)?;
    e.json(&report)
}

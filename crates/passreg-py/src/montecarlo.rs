//! `passreg.montecarlo`: the library's Monte Carlo engine with the settings of
//! `passreg montecarlo`, reported as its JSON (the library's report plus the settings).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::montecarlo::{MonteCarloConfig, run_monte_carlo};
use passreg::settings::{EstimatorSettings, build_estimators};

use crate::errors::{input, to_py};
use crate::{method, options, scenario_of};

/// The Monte Carlo experiment; returns the command line's `montecarlo --format json` as
/// text. `options` are the estimator keywords (`epsilon_deg` defaults to the scenario's).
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
    if runs == 0 {
        return Err(input("invalid parameter runs: must be at least 1"));
    }
    let mut list = Vec::new();
    for m in &methods {
        let m = method(m)?;
        if !list.contains(&m) {
            list.push(m);
        }
    }
    let scenario = scenario_of(scenario)?;
    let sc = &scenario.get().scenario;
    let settings = options::apply(
        "montecarlo",
        EstimatorSettings::for_scenario(sc),
        options,
        &sc.sensors,
    )?;
    let estimators = build_estimators(&list, &settings).map_err(to_py)?;
    let config = MonteCarloConfig {
        runs,
        seed,
        scan_step: (scan_step > 0).then_some(scan_step),
        iteration_curve: true,
        keep_runs: false,
    };
    let report = py
        .detach(|| run_monte_carlo(sc, &estimators, &config, None))
        .map_err(to_py)?;
    if report.methods.values().all(|m| m.estimates == 0) {
        let why = report
            .methods
            .values()
            .find_map(|m| m.failure_reasons.first())
            .map(|f| f.message.clone())
            .unwrap_or_default();
        return Err(input(format!("every estimate of every run failed: {why}")));
    }
    let min_crossing_deg = match options
        .map(|o| o.get_item("min_crossing_deg"))
        .transpose()?
    {
        Some(Some(v)) if !v.is_none() => v.extract::<f64>()?,
        _ => EstimatorSettings::default().min_crossing_rad.to_degrees(),
    };
    let mut v = serde_json::to_value(&report)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    v["settings"] = serde_json::json!({
        "methods": list.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "epsilon_deg": settings.epsilon_rad.to_degrees(),
        "min_crossing_deg": min_crossing_deg,
        "scan_step": scan_step,
    });
    Ok(v.to_string())
}

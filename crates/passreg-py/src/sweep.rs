//! The two halves of `passreg.sweep` (python/passreg/_sweep.py): a range of runs of a Monte
//! Carlo experiment on a worker ([`passreg::montecarlo::run_range`]), and the reduction of
//! all the runs elsewhere ([`passreg::montecarlo::reduce`]), identical (timings aside) to
//! the experiment in one process. Runs travel as JSON (serde_json with `float_roundtrip`:
//! every `f64` reads back bit for bit).

use std::ops::Range;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::montecarlo::{MonteCarloReport, RunResult, reduce, run_range};

use crate::errors::to_py;
use crate::montecarlo::Experiment;
use crate::runtime;

/// Checks the arguments of an experiment (what [`montecarlo_runs`] would refuse), so that
/// a sweep fails before it sends any task.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, methods, scan_step, options = None))]
pub fn montecarlo_check(
    scenario: &Bound<'_, PyAny>,
    runs: usize,
    seed: u64,
    methods: Vec<String>,
    scan_step: usize,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    Experiment::new(scenario, runs, seed, &methods, scan_step, options).map(|_| ())
}

/// Runs `start..end` of the experiment (a sweep's chunk, on a worker): the runs' results
/// as JSON text, for [`montecarlo_reduce`].
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, methods, scan_step, start, end, options = None))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_runs(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    runs: usize,
    seed: u64,
    methods: Vec<String>,
    scan_step: usize,
    start: usize,
    end: usize,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let e = Experiment::new(scenario, runs, seed, &methods, scan_step, options)?;
    let sc = &e.scenario.get().scenario;
    let range: Range<u64> = start as u64..end as u64;
    let results = py
        .detach(|| run_range(sc, &e.resolved.estimators, &e.resolved.config, range))
        .map_err(to_py)?;
    serde_json::to_string(&results).map_err(runtime)
}

/// Reduces the results of every run (`parts`: the texts of [`montecarlo_runs`] for chunks
/// that cover `0..runs`, in run order) into the command line's JSON, identical (timings
/// aside) to [`montecarlo`](crate::montecarlo::montecarlo) with the same arguments.
#[pyfunction]
#[pyo3(signature = (scenario, runs, seed, methods, scan_step, parts, options = None, spelling = "keyword"))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_reduce(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    runs: usize,
    seed: u64,
    methods: Vec<String>,
    scan_step: usize,
    parts: Vec<String>,
    options: Option<&Bound<'_, PyDict>>,
    spelling: &str,
) -> PyResult<String> {
    let e = Experiment::new(scenario, runs, seed, &methods, scan_step, options)?;
    let sc = &e.scenario.get().scenario;
    let report = py.detach(|| -> PyResult<MonteCarloReport> {
        let mut results: Vec<RunResult> = Vec::with_capacity(runs);
        for p in &parts {
            let chunk: Vec<RunResult> = serde_json::from_str(p).map_err(runtime)?;
            results.extend(chunk);
        }
        reduce(sc, &e.resolved.config, &results).map_err(to_py)
    })?;
    e.json(&report, spelling)
}

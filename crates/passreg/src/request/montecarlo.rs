//! The `montecarlo` request: the methods (each once, in the order given), the estimator
//! options, resolved for a scenario into the estimators, the engine's configuration, the
//! settings block of the JSON and the notices; and the JSON of the report with them.

use crate::estimator::{Estimator, Method};
use crate::montecarlo::{MonteCarloConfig, MonteCarloReport};
use crate::motion::Motion;
use crate::report::MonteCarloSettings;
use crate::scenario::Scenario;
use crate::settings::{EstimatorSettings, build_estimators};

use super::estimate::EstimatorOptions;
use crate::warning::Warning;

use super::notice::{Notice, NoticeKind, RequestError, warnings};
use super::option::{OptionId, Spelling};

/// The `montecarlo` request as given.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarloRequest {
    /// Number of runs (at least 1).
    pub runs: usize,
    /// Seed; run `r` uses ChaCha8 stream `r` of it.
    pub seed: u64,
    /// The methods, in the order given (repeats are dropped).
    pub methods: Vec<Method>,
    /// Step of the curves over the number of scans used (0: none).
    pub scan_step: usize,
    /// The estimator options (`epsilon_deg` defaults to the scenario's).
    pub options: EstimatorOptions,
}

/// A Monte Carlo experiment ready to run.
pub struct Experiment {
    /// The methods, each once, in the order given.
    pub methods: Vec<Method>,
    /// The settings of the estimators.
    pub settings: EstimatorSettings,
    /// One estimator per method.
    pub estimators: Vec<Box<dyn Estimator>>,
    /// The engine's configuration.
    pub config: MonteCarloConfig,
    /// The settings block of the JSON.
    pub block: MonteCarloSettings,
    /// The options given that do not apply, in the command line's order.
    pub notices: Vec<Notice>,
}

impl MonteCarloRequest {
    /// What the request refuses before the scenario is read: no run.
    pub fn check(&self) -> Result<(), RequestError> {
        if self.runs == 0 {
            return Err(RequestError::RunsZero);
        }
        Ok(())
    }

    /// The experiment on `scenario`: the motion model of exact ML and of the bound
    /// (math.md §11), the settings (the scenario's ε unless given), the estimators checked
    /// by their configurations, and the notices (motion options that do not apply, a
    /// motion model with the MLRs, options none of the methods uses).
    pub fn resolve(&self, scenario: &Scenario) -> Result<Experiment, RequestError> {
        self.check()?;
        let mut methods = Vec::new();
        for &m in &self.methods {
            if !methods.contains(&m) {
                methods.push(m);
            }
        }
        let timed = scenario.clocks.is_some();
        let (motion, mut notices) = self.options.motion.resolve(timed, false)?;
        if motion.motion != Motion::None && methods.iter().any(|m| !m.capabilities().motion) {
            notices.push(Notice::new(
                OptionId::Motion,
                NoticeKind::MlOnly(motion.motion),
            ));
        }
        let settings = self.options.settings(
            EstimatorSettings::for_scenario(scenario),
            &scenario.sensors,
            motion.clone(),
        )?;
        let estimators = build_estimators(&methods, &settings)?;
        notices.extend(self.options.left_out_by(&methods));
        // The block states γ_min as it was given.
        let min_crossing_deg = self
            .options
            .min_crossing_deg
            .unwrap_or(crate::mlr::DEFAULT_MIN_CROSSING_DEG);
        let block = MonteCarloSettings::new(&methods, &settings, min_crossing_deg, self.scan_step)
            .with_time(&settings, timed);
        Ok(Experiment {
            methods,
            settings,
            estimators,
            config: MonteCarloConfig {
                runs: self.runs,
                seed: self.seed,
                scan_step: (self.scan_step > 0).then_some(self.scan_step),
                iteration_curve: true,
                keep_runs: false,
                motion,
            },
            block,
            notices,
        })
    }
}

impl Experiment {
    /// The warnings of `report`: the notices spelled as `s` spells them, then per method
    /// its failed runs and the estimates that did not converge.
    pub fn warnings(&self, report: &MonteCarloReport, s: Spelling) -> Vec<Warning> {
        let mut w = warnings(&self.notices, s);
        w.extend(report.warnings(&self.methods));
        w
    }

    /// The JSON of `report` (interface.md, "JSON of montecarlo"): the report, the settings
    /// block and the warnings ([`Experiment::warnings`]); an error when every estimate of
    /// every run failed.
    pub fn json(
        &self,
        report: &MonteCarloReport,
        s: Spelling,
    ) -> Result<serde_json::Value, RequestError> {
        if let Some(why) = report.every_estimate_failed() {
            return Err(RequestError::EveryEstimateFailed(why));
        }
        // Structs of numbers, strings and maps with string keys: they always serialise
        // (a non-finite number becomes `null`).
        let mut v = serde_json::to_value(report).expect("the report serialises");
        v["settings"] = serde_json::to_value(&self.block).expect("the settings serialise");
        let w = self.warnings(report, s);
        v["warnings"] = serde_json::json!(crate::warning::messages(&w));
        v["warning_codes"] = serde_json::json!(crate::warning::codes(&w));
        Ok(v)
    }
}

//! Settings shared by the estimators, validated once, and the factory that builds an
//! [`Estimator`] from a [`Method`] (used by the Monte Carlo engine and the command line).

use crate::config::Config;
use crate::error::Result;
use crate::estimator::{Estimator, Method};
use crate::ml::MlConfig;
use crate::mlr::MlrConfig;

/// Estimator settings common to the methods, in **radians** (each method uses what it needs).
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorSettings {
    /// MLR / modified MLR stopping threshold ε on `‖β̂_new − β̂‖` (radians, > 0). Default
    /// [`crate::mlr::DEFAULT_EPSILON_DEG`]; the paper's scenario carries 0.0107°.
    pub epsilon_rad: f64,
    /// Iteration limit; `None` keeps each method's own default.
    pub max_iterations: Option<usize>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR), radians in [0, π/2).
    /// Default 10°.
    pub min_crossing_rad: f64,
    /// MLR's primary pair as sensor indices; `None`: the first two sensors.
    pub primary: Option<(usize, usize)>,
    /// Outlier-resistant estimation (`--robust`); today used by MLR and the modified MLR.
    pub robust: bool,
    /// The motion model of exact ML (`--motion` and its options; math.md §11).
    pub motion: crate::motion::MotionConfig,
}

impl Default for EstimatorSettings {
    /// The defaults of [`MlrConfig::default`] (ε = 1e-3°, γ_min = 10°, the first two sensors
    /// as primary pair) and each method's own iteration limit.
    fn default() -> Self {
        let mlr = MlrConfig::default();
        EstimatorSettings {
            epsilon_rad: mlr.epsilon_rad,
            max_iterations: None,
            min_crossing_rad: mlr.min_crossing_rad,
            primary: mlr.primary,
            robust: mlr.robust,
            motion: crate::motion::MotionConfig::default(),
        }
    }
}

impl EstimatorSettings {
    /// The defaults with the scenario's stopping threshold ε, when it gives one (the
    /// paper's scenario: 0.0107°).
    pub fn for_scenario(scenario: &crate::scenario::Scenario) -> Self {
        let mut s = Self::default();
        if let Some(e) = scenario.epsilon_rad {
            s.epsilon_rad = e;
        }
        s
    }

    /// The configuration of exact ML with these settings.
    pub fn ml_config(&self) -> MlConfig {
        let mut config = MlConfig {
            robust: self.robust,
            ..MlConfig::default()
        };
        if let Some(n) = self.max_iterations {
            config.max_iterations = n;
        }
        config.motion = self.motion.clone();
        config
    }

    /// The configuration of MLR (`modified == false`) or the modified MLR with these
    /// settings.
    pub fn mlr_config(&self, modified: bool) -> MlrConfig {
        let defaults = MlrConfig::default();
        MlrConfig {
            primary: self.primary,
            epsilon_rad: self.epsilon_rad,
            max_iterations: self.max_iterations.unwrap_or(defaults.max_iterations),
            min_crossing_rad: self.min_crossing_rad,
            modified,
            robust: self.robust,
        }
    }
}

/// Builds the estimator of `method` with `settings`, validated by the method's own
/// [`Config::check`] (errors name the configuration field).
pub fn build_estimator(method: Method, settings: &EstimatorSettings) -> Result<Box<dyn Estimator>> {
    Ok(match method {
        Method::Ml => Box::new(settings.ml_config().check()?),
        Method::Mlr => Box::new(settings.mlr_config(false).check()?),
        Method::Mmlr => Box::new(settings.mlr_config(true).check()?),
    })
}

/// Builds one estimator per method, in the given order (see [`build_estimator`]).
pub fn build_estimators(
    methods: &[Method],
    settings: &EstimatorSettings,
) -> Result<Vec<Box<dyn Estimator>>> {
    methods
        .iter()
        .map(|&m| build_estimator(m, settings))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_every_method() {
        let s = EstimatorSettings {
            max_iterations: Some(7),
            primary: Some((0, 2)),
            ..Default::default()
        };
        for m in Method::ALL {
            let e = build_estimator(m, &s).unwrap();
            assert_eq!(e.method(), m);
        }
        let all = build_estimators(&[Method::Mmlr, Method::Ml], &s).unwrap();
        assert_eq!(all[0].method(), Method::Mmlr);
        assert_eq!(all[1].method(), Method::Ml);
        let paper = EstimatorSettings::for_scenario(&crate::scenario::Scenario::paper());
        assert!((paper.epsilon_rad.to_degrees() - 0.0107).abs() < 1e-15);
    }

    #[test]
    fn settings_are_checked_by_the_method_configs_with_field_names() {
        let bad = [
            (
                EstimatorSettings {
                    epsilon_rad: 0.0,
                    ..Default::default()
                },
                "epsilon_rad",
            ),
            (
                EstimatorSettings {
                    epsilon_rad: f64::NAN,
                    ..Default::default()
                },
                "epsilon_rad",
            ),
            (
                EstimatorSettings {
                    min_crossing_rad: 2.0,
                    ..Default::default()
                },
                "min_crossing_rad",
            ),
            (
                EstimatorSettings {
                    max_iterations: Some(0),
                    ..Default::default()
                },
                "max_iterations",
            ),
            (
                EstimatorSettings {
                    primary: Some((1, 1)),
                    ..Default::default()
                },
                "primary",
            ),
        ];
        for (s, field) in bad {
            match build_estimator(Method::Mlr, &s) {
                Err(crate::Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
                Err(e) => panic!("{e}"),
                Ok(_) => panic!("{field} accepted"),
            }
        }
        match build_estimator(
            Method::Ml,
            &EstimatorSettings {
                max_iterations: Some(0),
                ..Default::default()
            },
        ) {
            Err(crate::Error::InvalidParameter { name, .. }) => assert_eq!(name, "max_iterations"),
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("max_iterations 0 accepted"),
        }
    }
}

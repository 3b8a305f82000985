//! Settings shared by the estimators, validated once, and the factory that builds an
//! [`Estimator`] from a [`Method`] (used by the Monte Carlo engine and the command line).

use crate::error::{Error, Result};
use crate::estimator::{Estimator, Method};
use crate::ml::MlConfig;
use crate::mlr::MlrConfig;

/// Estimator settings common to the methods, in **radians** (each method uses what it needs).
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorSettings {
    /// MLR / modified MLR stopping threshold ε on `‖β̂_new − β̂‖` (radians, > 0). Default
    /// 1e-3°; the paper uses 0.0107°.
    pub epsilon_rad: f64,
    /// Iteration limit; `None` keeps each method's own default.
    pub max_iterations: Option<usize>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR), radians in [0, π/2).
    /// Default 10°.
    pub min_crossing_rad: f64,
    /// MLR's primary pair as sensor indices; `None`: the first two sensors.
    pub primary: Option<(usize, usize)>,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        EstimatorSettings {
            epsilon_rad: 1e-3f64.to_radians(),
            max_iterations: None,
            min_crossing_rad: 10f64.to_radians(),
            primary: None,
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

    /// Checks the values once, before any work: finite ε > 0, γ_min in [0°, 90°), at least
    /// one iteration, two distinct primary sensors.
    pub fn check(&self) -> Result<()> {
        if !(self.epsilon_rad.is_finite() && self.epsilon_rad > 0.0) {
            return Err(Error::InvalidParameter {
                name: "--epsilon-deg".into(),
                message: format!(
                    "{} must be a finite number > 0",
                    self.epsilon_rad.to_degrees()
                ),
            });
        }
        if !(self.min_crossing_rad.is_finite()
            && (0.0..std::f64::consts::FRAC_PI_2).contains(&self.min_crossing_rad))
        {
            return Err(Error::InvalidParameter {
                name: "--min-crossing-deg".into(),
                message: format!("{} must be in [0, 90)", self.min_crossing_rad.to_degrees()),
            });
        }
        if self.max_iterations == Some(0) {
            return Err(Error::InvalidParameter {
                name: "--max-iterations".into(),
                message: "must be at least 1".into(),
            });
        }
        if let Some((a, b)) = self.primary
            && a == b
        {
            return Err(Error::InvalidParameter {
                name: "--primary".into(),
                message: "the two sensors of the primary pair must differ".into(),
            });
        }
        Ok(())
    }
}

/// Builds the estimator of `method` with `settings` (checked first).
pub fn build_estimator(method: Method, settings: &EstimatorSettings) -> Result<Box<dyn Estimator>> {
    settings.check()?;
    match method {
        Method::Mlr | Method::Mmlr => {
            let config = MlrConfig {
                primary: settings.primary,
                epsilon_rad: settings.epsilon_rad,
                max_iterations: settings
                    .max_iterations
                    .unwrap_or(crate::mlr::DEFAULT_MAX_ITERATIONS),
                min_crossing_rad: settings.min_crossing_rad,
                modified: method == Method::Mmlr,
            };
            Ok(Box::new(config.check()?))
        }
        Method::Ml => {
            let mut config = MlConfig::default();
            if let Some(n) = settings.max_iterations {
                config = config.max_iterations(n);
            }
            Ok(Box::new(config.build()?))
        }
    }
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
    fn settings_are_checked() {
        assert!(EstimatorSettings::default().check().is_ok());
        let bad = [
            EstimatorSettings {
                epsilon_rad: 0.0,
                ..Default::default()
            },
            EstimatorSettings {
                epsilon_rad: f64::NAN,
                ..Default::default()
            },
            EstimatorSettings {
                min_crossing_rad: 2.0,
                ..Default::default()
            },
            EstimatorSettings {
                max_iterations: Some(0),
                ..Default::default()
            },
            EstimatorSettings {
                primary: Some((1, 1)),
                ..Default::default()
            },
        ];
        for s in bad {
            assert!(build_estimator(Method::Mlr, &s).is_err());
            let e = s.check().unwrap_err();
            assert!(e.is_input_error(), "{e}");
        }
    }
}

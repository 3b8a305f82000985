//! Settings shared by the estimators, validated once, and the factory that builds an
//! [`Estimator`] from a [`Method`] (used by the Monte Carlo engine and the command line).
//! The factory composes robust estimation ([`Robust`]) around the method: for the MLRs
//! seeded by the robust exact ML (see [`build_estimator`]).

use crate::config::{Config, invalid};
pub use crate::coverage::CoveredEstimate;
use crate::coverage::{estimate_motion_usable, estimate_usable};
use crate::error::Result;
use crate::estimator::{Estimator, Method};
use crate::measurements::Measurements;
use crate::ml::{MlConfig, MlEstimator};
use crate::mlr::{MlrConfig, MlrVariant};
use crate::robust::Robust;
use crate::sensor::Sensor;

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
    /// Outlier-resistant estimation (`--robust`): the method wrapped in [`Robust`].
    pub robust: bool,
    /// The motion model of exact ML (`--motion` and its options; math.md §11).
    pub motion: crate::motion::MotionConfig,
    /// The std of a Gaussian prior `N(0, s²)` on every bias, radians (exact ML's MAP
    /// estimate, math.md §15; a sensor's own prior overrides it); `None`: none.
    pub bias_prior_std_rad: Option<f64>,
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
            robust: false,
            motion: crate::motion::MotionConfig::default(),
            bias_prior_std_rad: None,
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

    /// The configuration of exact ML with these settings (robust estimation wraps the
    /// estimator: [`build_estimator`]).
    pub fn ml_config(&self) -> MlConfig {
        let mut config = MlConfig::default();
        if let Some(n) = self.max_iterations {
            config.max_iterations = n;
        }
        config.motion = self.motion.clone();
        config.bias_prior_std_rad = self.bias_prior_std_rad;
        config
    }

    /// The configuration of `variant` (MLR or the modified MLR) with these settings
    /// (robust estimation wraps the estimator: [`build_estimator`]).
    pub fn mlr_config(&self, variant: MlrVariant) -> MlrConfig {
        let defaults = MlrConfig::default();
        MlrConfig {
            primary: self.primary,
            epsilon_rad: self.epsilon_rad,
            max_iterations: self.max_iterations.unwrap_or(defaults.max_iterations),
            min_crossing_rad: self.min_crossing_rad,
            variant,
        }
    }
}

/// Builds the estimator of `method` with `settings`, validated by the method's own
/// [`Config::check`] (errors name the configuration field). With `settings.robust` the
/// method is wrapped in [`Robust`]; the MLRs' gate starts from what the robust exact ML
/// (default settings) left out, since an outlier can pull their first estimate too far for
/// the gate to recover. With a motion model or known tracks the gate judges rows (math.md
/// §9, §11).
pub fn build_estimator(method: Method, settings: &EstimatorSettings) -> Result<Box<dyn Estimator>> {
    if settings.robust && !method.capabilities().robust {
        return Err(invalid(
            "robust",
            format!("is not implemented for {} ({})", method, method.label()),
        ));
    }
    (crate::registry::registration(method).build)(method, settings)
}

/// The factory of exact ML (its registration, see [`build_estimator`]).
pub(crate) fn build_ml(_: Method, settings: &EstimatorSettings) -> Result<Box<dyn Estimator>> {
    let motion = settings.motion.is_active();
    let mut cfg = settings.ml_config();
    if settings.robust && motion {
        // With a motion model the gate judges rows by their leverages (math.md §9, §11),
        // and the estimate reports the residuals of the rows it left out at their targets'
        // smoothed tracks (`robust/rows.rs`).
        cfg.motion.tracks = true;
        cfg.motion.leverages = true;
    }
    let ml = cfg.check()?;
    if !settings.robust {
        return Ok(Box::new(ml));
    }
    if settings.motion.motion != crate::motion::Motion::Ncv {
        return Ok(Box::new(Robust::new(ml)));
    }
    // NCV's states follow wild bearings further than a straight track does: the rows the
    // robust CV estimate leaves out are left out from the start.
    let mut cv = settings.ml_config();
    cv.motion.motion = crate::motion::Motion::Cv;
    cv.motion.tracks = false;
    cv.motion.leverages = true;
    Ok(Box::new(Robust::new(ml).seeded(Robust::new(cv.check()?))))
}

/// The factory of the MLR of `method`, plain or modified (their registration, see
/// [`build_estimator`]).
pub(crate) fn build_mlr(
    method: Method,
    settings: &EstimatorSettings,
) -> Result<Box<dyn Estimator>> {
    let variant = MlrVariant::ALL
        .into_iter()
        .find(|v| v.method() == method)
        .ok_or_else(|| invalid("method", format!("{method} is not an MLR")))?;
    let mlr = settings.mlr_config(variant).check()?;
    if !settings.robust {
        return Ok(Box::new(mlr));
    }
    Ok(Box::new(
        Robust::new(mlr).seeded(Robust::new(MlEstimator::new())),
    ))
}

/// Estimates the biases with `method` and `settings` from the sensors with usable data
/// (a sensor's measurement is usable when its unit holds at least three bearings of usable
/// sensors, found as a fixed point: the others are reported as not estimated; `strict`
/// makes them an error). When every sensor has usable data this is exactly `build_estimator(method,
/// settings)?.estimate(sensors, measurements)`; `settings.primary` refers to the full
/// sensor list. With a motion model (exact ML, math.md §11) a unit needs no three bearings
/// (a target's track ties its units together): a sensor has data when it has rows of a
/// known target, or of a target another sensor also sees, that the estimate uses; the
/// others are left out the same way ([`estimate_motion_usable`]).
pub fn estimate_covered(
    method: Method,
    settings: &EstimatorSettings,
    sensors: &[Sensor],
    measurements: &Measurements,
    strict: bool,
) -> Result<CoveredEstimate> {
    if settings.motion.is_active() && method.capabilities().motion {
        return estimate_motion_usable(
            &settings.motion,
            sensors,
            measurements,
            strict,
            settings.bias_prior_std_rad,
            |sensors, measurements| {
                build_estimator(method, settings)?.estimate(sensors, measurements)
            },
        );
    }
    estimate_usable(
        sensors,
        measurements,
        strict,
        settings.primary,
        |sensors, measurements, primary| {
            let settings = EstimatorSettings {
                primary,
                ..settings.clone()
            };
            build_estimator(method, &settings)?.estimate(sensors, measurements)
        },
    )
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
        for m in Method::all() {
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

//! The keyword options of `estimate`, `montecarlo` and `sweep`: the command line's flags
//! without `--`, with `_` for `-` ([`KEYWORDS`]). They are taken in two steps, as the
//! command line takes its flags: [`Options::parse`] checks the keywords and the types of
//! their values before any table is read (an unknown keyword is a `TypeError`, a value of
//! the wrong type an `InputError` naming the keyword), and [`Options::settings`] turns
//! them into the library's [`EstimatorSettings`] once the sensors are known (the primary
//! pair is given by sensor ids), for the library to check. A keyword that the method (or
//! every method of a Monte Carlo experiment) does not use is ignored with the command
//! line's warning, naming the keyword as typed ([`Options::inapplicable`],
//! [`Options::unused_by_any`]).

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::angle::deg_to_rad;
use passreg::mlr::MlrConfig;
use passreg::settings::EstimatorSettings;
use passreg::{Method, Sensor};

use crate::errors::{InputError, input, to_py};

/// Which functions take a keyword.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// `estimate`, `montecarlo` and `sweep` (an estimator setting).
    Estimator,
    /// `estimate` alone (what is computed or refused besides the estimate).
    Estimate,
}

/// One keyword option.
pub struct Keyword {
    /// The Python keyword (the command line's flag without `--`, `_` for `-`).
    pub name: &'static str,
    /// The library field it sets (`Error::InvalidParameter::name`), when it sets one.
    pub field: &'static str,
    /// The methods it applies to (`None`: every method). Given for another method, it is
    /// ignored with a warning, as at the command line.
    pub used_by: Option<&'static [Method]>,
    /// The functions that take it.
    pub scope: Scope,
}

const MLRS: &[Method] = &[Method::Mlr, Method::Mmlr];

/// Every keyword, in the order of `passreg estimate --help` (whose `--registered` and
/// `--positions` are methods of the result in Python, and whose `--fail-on-warning`,
/// `--format`, `--output` and `--quiet` are about the process and its files).
pub const KEYWORDS: &[Keyword] = &[
    Keyword {
        name: "epsilon_deg",
        field: "epsilon_rad",
        used_by: Some(MLRS),
        scope: Scope::Estimator,
    },
    Keyword {
        name: "max_iterations",
        field: "max_iterations",
        used_by: None,
        scope: Scope::Estimator,
    },
    Keyword {
        name: "min_crossing_deg",
        field: "min_crossing_rad",
        used_by: Some(&[Method::Mmlr]),
        scope: Scope::Estimator,
    },
    Keyword {
        name: "primary",
        field: "primary",
        used_by: Some(MLRS),
        scope: Scope::Estimator,
    },
    Keyword {
        name: "estimate_sigma",
        field: "estimate_sigma",
        used_by: None,
        scope: Scope::Estimate,
    },
    Keyword {
        name: "robust",
        field: "robust",
        used_by: None,
        scope: Scope::Estimator,
    },
    Keyword {
        name: "strict",
        field: "strict",
        used_by: None,
        scope: Scope::Estimate,
    },
];

/// The keywords a function takes (`estimate` takes every one).
pub fn keywords(estimate: bool) -> impl Iterator<Item = &'static Keyword> {
    KEYWORDS
        .iter()
        .filter(move |k| estimate || k.scope == Scope::Estimator)
}

/// The keyword of a library field (`epsilon_rad` → `epsilon_deg`); other names as they are.
pub fn keyword_of(field: &str) -> &str {
    KEYWORDS
        .iter()
        .find(|k| k.field == field)
        .map_or(field, |k| k.name)
}

/// The options of one call, typed (`None` / `false`: not given, or given as `None`).
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// `epsilon_deg`: the MLRs' stopping threshold ε, degrees.
    pub epsilon_deg: Option<f64>,
    /// `max_iterations`: the iteration limit.
    pub max_iterations: Option<usize>,
    /// `min_crossing_deg`: the modified MLR's γ_min, degrees.
    pub min_crossing_deg: Option<f64>,
    /// `primary`: the MLRs' primary pair as the ids given (resolved against the sensors
    /// by the library).
    pub primary: Option<Vec<String>>,
    /// `robust`: outlier-resistant estimation ([`EstimatorSettings::robust`]).
    pub robust: bool,
    /// `estimate_sigma`: also estimate each sensor's noise from the residuals.
    pub estimate_sigma: bool,
    /// `strict`: a sensor without usable data is an error.
    pub strict: bool,
    /// The keywords given a value other than `None`, in the order given.
    given: Vec<&'static str>,
}

/// The primary pair: two sensor ids, as a sequence or as the command line's `"A,B"`.
fn primary_ids(v: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    match v.extract::<String>() {
        Ok(text) => Ok(text.split(',').map(str::to_owned).collect()),
        Err(_) => v.extract(),
    }
}

impl Options {
    /// The options of `options` for `function` (`"estimate"` takes every keyword, the
    /// others the estimator settings). Keywords whose value is `None` keep their default.
    pub fn parse(function: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut o = Options::default();
        let Some(options) = options else {
            return Ok(o);
        };
        let estimate = function == "estimate";
        for (key, v) in options.iter() {
            let key: String = key.extract()?;
            let Some(k) = keywords(estimate).find(|k| k.name == key) else {
                let known: Vec<&str> = keywords(estimate).map(|k| k.name).collect();
                return Err(PyTypeError::new_err(format!(
                    "{function}() got an unexpected keyword argument '{key}' (the options are {})",
                    known.join(", ")
                )));
            };
            if v.is_none() {
                continue;
            }
            o.set(k.name, &v).map_err(|e| {
                if e.is_instance_of::<InputError>(v.py()) {
                    e
                } else {
                    let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
                    input(format!(
                        "invalid parameter {key}: {shown} is not a valid value ({e})"
                    ))
                }
            })?;
            o.given.push(k.name);
        }
        Ok(o)
    }

    fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        match name {
            "epsilon_deg" => self.epsilon_deg = Some(v.extract()?),
            "max_iterations" => self.max_iterations = Some(v.extract()?),
            "min_crossing_deg" => self.min_crossing_deg = Some(v.extract()?),
            "primary" => self.primary = Some(primary_ids(v)?),
            "robust" => self.robust = v.extract()?,
            "estimate_sigma" => self.estimate_sigma = v.extract()?,
            "strict" => self.strict = v.extract()?,
            other => unreachable!("keyword {other} without a setter"),
        }
        Ok(())
    }

    /// Whether the keyword `name` was given (a value other than `None`).
    pub fn given(&self, name: &str) -> bool {
        self.given.contains(&name)
    }

    /// `base` with the options applied; `sensors` resolve the primary pair's ids. The
    /// values are checked later, by the library ([`passreg::settings::build_estimator`]).
    pub fn settings(
        &self,
        mut base: EstimatorSettings,
        sensors: &[Sensor],
    ) -> PyResult<EstimatorSettings> {
        if let Some(e) = self.epsilon_deg {
            base.epsilon_rad = deg_to_rad(e);
        }
        if let Some(n) = self.max_iterations {
            base.max_iterations = Some(n);
        }
        if let Some(g) = self.min_crossing_deg {
            base.min_crossing_rad = deg_to_rad(g);
        }
        if let Some(ids) = &self.primary {
            base.primary = MlrConfig::default()
                .primary_ids(sensors, ids)
                .map_err(to_py)?
                .primary;
        }
        base.robust = self.robust;
        Ok(base)
    }

    /// The keywords given that apply to some methods only, in the order of the command
    /// line's warnings about them ([`WARNING_ORDER`]).
    fn given_restricted(&self) -> impl Iterator<Item = (&'static str, &'static [Method])> + '_ {
        WARNING_ORDER
            .iter()
            .filter(|&&n| self.given(n))
            .filter_map(|&n| KEYWORDS.iter().find(|k| k.name == n))
            .filter_map(|k| Some((k.name, k.used_by?)))
    }

    /// The warnings of `estimate` for keywords given that `method` does not use: the
    /// command line's, naming what the user typed (`epsilon_deg does not apply to method
    /// "ml" (exact ML); ignored` for `--epsilon-deg does not apply to --method ml (exact
    /// ML); ignored`).
    pub fn inapplicable(&self, method: Method) -> Vec<String> {
        self.given_restricted()
            .filter(|(_, used_by)| !used_by.contains(&method))
            .map(|(name, _)| {
                format!(
                    "{name} does not apply to method \"{}\" ({}); ignored",
                    method.name(),
                    method.label()
                )
            })
            .collect()
    }

    /// The warnings of `montecarlo` and `sweep` for keywords given that none of `methods`
    /// uses: the command line's, naming what the user typed (`min_crossing_deg applies to
    /// mmlr only, which methods leaves out; ignored`).
    pub fn unused_by_any(&self, methods: &[Method]) -> Vec<String> {
        self.given_restricted()
            .filter(|(_, used_by)| !used_by.iter().any(|m| methods.contains(m)))
            .map(|(name, used_by)| {
                let names: Vec<&str> = used_by.iter().map(|m| m.name()).collect();
                format!(
                    "{name} applies to {} only, which methods leaves out; ignored",
                    names.join(" and ")
                )
            })
            .collect()
    }
}

/// The keywords that apply to some methods only, in the order in which the command line
/// warns about them (`passreg estimate`: `--epsilon-deg`, `--primary`,
/// `--min-crossing-deg`), so that the warnings come in the same order.
const WARNING_ORDER: [&str; 3] = ["epsilon_deg", "primary", "min_crossing_deg"];

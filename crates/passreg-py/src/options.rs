//! The keyword options of `estimate`, `montecarlo`, `sweep` and `crlb`: the command line's
//! flags without `--`, with `_` for `-` ([`KEYWORDS`]). They are taken in steps, as the
//! command line takes its flags: [`Options::parse`] checks the keywords and the types of
//! their values before any table is read (an unknown keyword is a `TypeError`, a value of
//! the wrong type an `InputError` naming the keyword); [`Options::motion_config`] turns
//! the motion keywords into the library's [`MotionConfig`] once it is known whether the
//! data have times (math.md §11; the command line's `motion.rs`, its refusals and
//! warnings); [`Options::settings`] turns them all into the library's
//! [`EstimatorSettings`] once the sensors are known (the primary pair is given by sensor
//! ids), for the library to check. A keyword that the method (or every method of a Monte
//! Carlo experiment) does not use is ignored with the command line's warning, naming the
//! keyword as typed ([`Options::inapplicable`], [`Options::unused_by_any`]).

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

use passreg::angle::deg_to_rad;
use passreg::mlr::MlrConfig;
use passreg::motion::{Motion, MotionConfig};
use passreg::settings::EstimatorSettings;
use passreg::{Method, Sensor};

use crate::errors::{InputError, input, to_py};
use crate::tables::Table;

/// Which functions take a keyword.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// `estimate`, `montecarlo` and `sweep` (an estimator setting).
    Estimator,
    /// `estimate`, `montecarlo`, `sweep` and `crlb`: a motion option (math.md §11), as the
    /// command line's `estimate`, `montecarlo` and `crlb` take it.
    Motion,
    /// `estimate` alone (what is read, computed or refused besides the estimate).
    Estimate,
}

impl Scope {
    /// Whether `function` (`estimate`, `montecarlo`, `sweep`, `crlb`) takes keywords of
    /// this scope.
    fn taken_by(self, function: &str) -> bool {
        match self {
            Scope::Estimate => function == "estimate",
            Scope::Estimator => function != "crlb",
            Scope::Motion => true,
        }
    }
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
const ML: &[Method] = &[Method::Ml];

/// Every keyword, in the order of `passreg estimate --help` (whose `--registered`,
/// `--positions` and `--tracks` are methods of the result in Python, and whose
/// `--fail-on-warning`, `--format`, `--output` and `--quiet` are about the process and its
/// files). The motion keywords (`motion` … `time_reference`) are those of `passreg crlb`
/// and `passreg montecarlo` too.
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
        name: "motion",
        field: "motion",
        used_by: None,
        scope: Scope::Motion,
    },
    Keyword {
        name: "process_noise",
        field: "process_noise",
        used_by: Some(ML),
        scope: Scope::Motion,
    },
    Keyword {
        name: "scan_period",
        field: "scan_period_s",
        used_by: Some(ML),
        scope: Scope::Motion,
    },
    Keyword {
        name: "estimate_time_offsets",
        field: "estimate_time_offsets",
        used_by: Some(ML),
        scope: Scope::Motion,
    },
    Keyword {
        name: "time_reference",
        field: "time_reference",
        used_by: Some(ML),
        scope: Scope::Motion,
    },
    Keyword {
        name: "time_tolerance",
        field: "time_tolerance_s",
        used_by: None,
        scope: Scope::Estimate,
    },
    Keyword {
        name: "known_tracks",
        field: "known_tracks",
        used_by: None,
        scope: Scope::Estimate,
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

/// The keywords `function` takes (`estimate` takes every one; `montecarlo` and `sweep`
/// the estimator settings and the motion options; `crlb` the motion options).
pub fn keywords(function: &str) -> impl Iterator<Item = &'static Keyword> + '_ {
    KEYWORDS.iter().filter(move |k| k.scope.taken_by(function))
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
    /// `motion`: the target motion model of exact ML (`"none"`, `"cv"`, `"ncv"`).
    pub motion: Option<Motion>,
    /// `process_noise`: the NCV white-acceleration spectral density q, length²/time³.
    pub process_noise: Option<f64>,
    /// `scan_period`: seconds per scan, for scans with a motion model.
    pub scan_period: Option<f64>,
    /// `estimate_time_offsets`: also estimate each sensor's clock offset.
    pub estimate_time_offsets: bool,
    /// `time_reference`: the sensor whose clock is the reference (offset 0).
    pub time_reference: Option<String>,
    /// `time_tolerance`: without a motion model, rows of one target within this many
    /// seconds of a unit's first row form that unit.
    pub time_tolerance: Option<f64>,
    /// `known_tracks`: whether a table of known tracks was given (the table itself is
    /// read by the caller, [`known_tracks_table`]).
    pub known_tracks: bool,
    /// `robust`: outlier-resistant estimation ([`EstimatorSettings::robust`]).
    pub robust: bool,
    /// `estimate_sigma`: also estimate each sensor's noise from the residuals.
    pub estimate_sigma: bool,
    /// `strict`: a sensor without usable data is an error.
    pub strict: bool,
    /// The keywords given a value other than `None` (and, for a flag, other than
    /// `False`: a flag the command line was not given), in the order given.
    given: Vec<&'static str>,
}

/// The primary pair: two sensor ids, as a sequence or as the command line's `"A,B"`.
fn primary_ids(v: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    match v.extract::<String>() {
        Ok(text) => Ok(text.split(',').map(str::to_owned).collect()),
        Err(_) => v.extract(),
    }
}

/// The table of the `known_tracks` keyword of `options`, when one was given (not `None`).
pub fn known_tracks_table<'py>(
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Option<Table<'py>>> {
    match options
        .map(|o| o.get_item("known_tracks"))
        .transpose()?
        .flatten()
    {
        Some(v) if !v.is_none() => Ok(Some(v.extract()?)),
        _ => Ok(None),
    }
}

impl Options {
    /// The options of `options` for `function` (`"estimate"` takes every keyword;
    /// `"montecarlo"` and `"sweep"` the estimator settings and the motion options;
    /// `"crlb"` the motion options). Keywords whose value is `None` keep their default.
    pub fn parse(function: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut o = Options::default();
        let Some(options) = options else {
            return Ok(o);
        };
        for (key, v) in options.iter() {
            let key: String = key.extract()?;
            let Some(k) = keywords(function).find(|k| k.name == key) else {
                let known: Vec<&str> = keywords(function).map(|k| k.name).collect();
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
            let unset_flag = v.cast::<PyBool>().is_ok_and(|b| !b.is_true());
            if !unset_flag {
                o.given.push(k.name);
            }
        }
        Ok(o)
    }

    fn set(&mut self, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
        match name {
            "epsilon_deg" => self.epsilon_deg = Some(v.extract()?),
            "max_iterations" => self.max_iterations = Some(v.extract()?),
            "min_crossing_deg" => self.min_crossing_deg = Some(v.extract()?),
            "primary" => self.primary = Some(primary_ids(v)?),
            "motion" => {
                let text: String = v.extract()?;
                self.motion = Some(
                    text.parse()
                        .map_err(|e| input(format!("invalid parameter motion: {e}")))?,
                );
            }
            "process_noise" => self.process_noise = Some(v.extract()?),
            "scan_period" => self.scan_period = Some(v.extract()?),
            "estimate_time_offsets" => self.estimate_time_offsets = v.extract()?,
            "time_reference" => self.time_reference = Some(v.extract()?),
            "time_tolerance" => self.time_tolerance = Some(v.extract()?),
            "known_tracks" => {
                // A path or columns (the Python layer turns a DataFrame into columns).
                v.extract::<Table<'_>>()?;
                self.known_tracks = true;
            }
            "robust" => self.robust = v.extract()?,
            "estimate_sigma" => self.estimate_sigma = v.extract()?,
            "strict" => self.strict = v.extract()?,
            other => unreachable!("keyword {other} without a setter"),
        }
        Ok(())
    }

    /// Whether the keyword `name` was given (a value other than `None`, a flag `True`).
    pub fn given(&self, name: &str) -> bool {
        self.given.contains(&name)
    }

    /// The motion model asked for (`none` when not given).
    pub fn motion_model(&self) -> Motion {
        self.motion.unwrap_or_default()
    }

    /// `base` with the options applied, `motion` the motion configuration
    /// ([`Options::motion_config`]); `sensors` resolve the primary pair's ids. The values
    /// are checked later, by the library ([`passreg::settings::build_estimator`]).
    pub fn settings(
        &self,
        mut base: EstimatorSettings,
        sensors: &[Sensor],
        motion: MotionConfig,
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
        base.motion = motion;
        Ok(base)
    }

    /// The motion configuration of the motion keywords, and the warnings for those given
    /// that do not apply: the command line's (`passreg-cli/src/motion.rs`), naming the
    /// keywords. `timed`: whether the data have times rather than scans; `known`: whether
    /// known tracks are given (they use the options as a motion model does). The known
    /// tracks themselves and `tracks` are the caller's to set.
    pub fn motion_config(&self, timed: bool, known: bool) -> PyResult<(MotionConfig, Vec<String>)> {
        let motion = self.motion_model();
        let mut warnings = Vec::new();
        let defaults = MotionConfig::default();
        let process_noise = match (motion, self.process_noise) {
            (Motion::Ncv, Some(q)) => q,
            (Motion::Ncv, None) => {
                return Err(input(
                    "motion ncv needs process_noise Q: the spectral density of the targets' \
                     white acceleration, length²/time³ in the units of the files (e.g. 1 for a \
                     target in km that may change its speed by about 1 km/s in a second)",
                ));
            }
            (_, Some(_)) => {
                warnings.push(format!(
                    "process_noise applies to motion ncv only (not motion {}); ignored",
                    motion.name()
                ));
                defaults.process_noise
            }
            (_, None) => defaults.process_noise,
        };
        let active = motion != Motion::None || known;
        if self.given("scan_period") {
            if !active {
                warnings.push(
                    "scan_period applies with a motion model (motion cv or ncv) or known \
                     tracks; ignored"
                        .into(),
                );
            } else if timed {
                warnings.push(
                    "scan_period applies to a scan column; the data have times; ignored".into(),
                );
            }
        }
        if self.time_reference.is_some() && !self.estimate_time_offsets {
            warnings.push("time_reference applies with estimate_time_offsets; ignored".into());
        }
        Ok((
            MotionConfig {
                motion,
                process_noise,
                scan_period_s: self.scan_period.unwrap_or(defaults.scan_period_s),
                estimate_time_offsets: self.estimate_time_offsets,
                time_reference: self
                    .time_reference
                    .clone()
                    .filter(|_| self.estimate_time_offsets),
                known_tracks: None,
                tracks: false,
            },
            warnings,
        ))
    }

    /// The keywords of `order` given that apply to some methods only.
    fn given_restricted<'a>(
        &'a self,
        order: &'a [&'static str],
    ) -> impl Iterator<Item = (&'static str, &'static [Method])> + 'a {
        order
            .iter()
            .filter(|&&n| self.given(n))
            .filter_map(|&n| KEYWORDS.iter().find(|k| k.name == n))
            .filter_map(|k| Some((k.name, k.used_by?)))
    }

    /// The warnings of `estimate` for keywords given that `method` does not use: the
    /// command line's, naming what the user typed (`epsilon_deg does not apply to method
    /// "ml" (exact ML); ignored` for `--epsilon-deg does not apply to --method ml (exact
    /// ML); ignored`), in its order ([`ESTIMATE_WARNING_ORDER`]).
    pub fn inapplicable(&self, method: Method) -> Vec<String> {
        self.given_restricted(&ESTIMATE_WARNING_ORDER)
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
    /// mmlr only, which methods leaves out; ignored`), in its order
    /// ([`MONTECARLO_WARNING_ORDER`]).
    pub fn unused_by_any(&self, methods: &[Method]) -> Vec<String> {
        self.given_restricted(&MONTECARLO_WARNING_ORDER)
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

/// The keywords that apply to some methods only, in the order in which `passreg estimate`
/// warns about them (`--epsilon-deg`, `--primary`, `--min-crossing-deg`, then the motion
/// options of exact ML), so that the warnings come in the same order.
const ESTIMATE_WARNING_ORDER: [&str; 7] = [
    "epsilon_deg",
    "primary",
    "min_crossing_deg",
    "process_noise",
    "scan_period",
    "estimate_time_offsets",
    "time_reference",
];

/// The keywords `montecarlo` and `sweep` warn about when no method uses them, in the order
/// of `passreg montecarlo` (which has no `--primary`; its motion options apply to exact ML
/// and to the bound, so none is ignored for the methods).
const MONTECARLO_WARNING_ORDER: [&str; 3] = ["epsilon_deg", "primary", "min_crossing_deg"];

//! The keyword options of `estimate` and `montecarlo`: one row per option, holding the
//! keyword (the command-line flag without `--`, with `_` for `-`), the library field it
//! sets (so that a library error about that field names the keyword) and how it sets it.
//! Adding an option of the command line is adding one row to [`ESTIMATOR`].

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::Sensor;
use passreg::angle::deg_to_rad;
use passreg::mlr::MlrConfig;
use passreg::settings::EstimatorSettings;

use crate::errors::{InputError, input, to_py};

/// Sets one option from its Python value (never `None`: `None` keeps the default). A
/// value of the wrong type fails here and becomes an `InputError` naming the keyword.
type Apply = fn(&mut EstimatorSettings, &Bound<'_, PyAny>, &[Sensor]) -> PyResult<()>;

/// One keyword option.
pub struct Keyword {
    /// The Python keyword.
    pub name: &'static str,
    /// The library configuration field it sets (`Error::InvalidParameter::name`).
    pub field: &'static str,
    /// How.
    pub apply: Apply,
}

/// `keyword!(name, field, |settings, value, sensors| statement)`: one [`Keyword`].
macro_rules! keyword {
    ($name:literal, $field:literal, |$s:ident, $v:ident, $sensors:pat_param| $body:expr) => {
        Keyword {
            name: $name,
            field: $field,
            apply: |$s, $v, $sensors| {
                $body;
                Ok(())
            },
        }
    };
}

/// The estimator options of `passreg estimate` (and of `montecarlo`), in the order of
/// `passreg estimate --help`.
pub const ESTIMATOR: &[Keyword] = &[
    keyword!("epsilon_deg", "epsilon_rad", |s, v, _| s.epsilon_rad =
        deg_to_rad(v.extract()?)),
    keyword!("max_iterations", "max_iterations", |s, v, _| s
        .max_iterations =
        Some(v.extract()?)),
    keyword!("min_crossing_deg", "min_crossing_rad", |s, v, _| s
        .min_crossing_rad =
        deg_to_rad(v.extract()?)),
    keyword!("primary", "primary", |s, v, sensors| s.primary =
        primary(v, sensors)?),
];

/// The keyword of a library field (`epsilon_rad` → `epsilon_deg`); other names as they are.
pub fn keyword_of(field: &str) -> &str {
    ESTIMATOR
        .iter()
        .find(|k| k.field == field)
        .map_or(field, |k| k.name)
}

/// The primary pair: two sensor ids, as a sequence or as the command line's `"A,B"`,
/// resolved by the library against the sensor list.
fn primary(v: &Bound<'_, PyAny>, sensors: &[Sensor]) -> PyResult<Option<(usize, usize)>> {
    let ids: Vec<String> = match v.extract::<String>() {
        Ok(text) => text.split(',').map(str::to_owned).collect(),
        Err(_) => v.extract()?,
    };
    Ok(MlrConfig::default()
        .primary_ids(sensors, &ids)
        .map_err(to_py)?
        .primary)
}

/// `settings` with every option of `options` applied (keywords whose value is `None` keep
/// their default). An unknown keyword is a `TypeError`, as for any Python function; a value
/// of the wrong type an `InputError` naming the keyword.
pub fn apply(
    function: &str,
    mut settings: EstimatorSettings,
    options: Option<&Bound<'_, PyDict>>,
    sensors: &[Sensor],
) -> PyResult<EstimatorSettings> {
    let Some(options) = options else {
        return Ok(settings);
    };
    for (key, v) in options.iter() {
        let key: String = key.extract()?;
        let Some(k) = ESTIMATOR.iter().find(|k| k.name == key) else {
            let known: Vec<&str> = ESTIMATOR.iter().map(|k| k.name).collect();
            return Err(PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{key}' (the options are {})",
                known.join(", ")
            )));
        };
        if v.is_none() {
            continue;
        }
        (k.apply)(&mut settings, &v, sensors).map_err(|e| {
            if e.is_instance_of::<InputError>(v.py()) {
                e
            } else {
                let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
                input(format!(
                    "invalid parameter {key}: {shown} is not a valid value ({e})"
                ))
            }
        })?;
    }
    Ok(settings)
}

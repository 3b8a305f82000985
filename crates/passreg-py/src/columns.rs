//! In-memory tables (column name → sequence) into library values, through the library's
//! columnar reader ([`passreg::io::Columns`]), which checks every value with the rules and
//! messages of the CSV readers and names rows (`measurements row 3: azimuth_deg "NaN" is
//! not a finite number`). Here a Python column only becomes a [`Column`]:
//!
//! * a NumPy `float64` or `int64` array is borrowed as it is (the Python layer converts
//!   other numeric dtypes exactly, and unicode arrays to a 2-D `uint32` array of their
//!   UTF-32 code units, tagged `("utf32", array)`);
//! * any other sequence (a list, an object array) is read element by element: all text →
//!   text; all integers → integers; numbers → reals; `None` a missing cell; anything else
//!   (booleans, dates, mixtures of text and numbers) → its `str()` as text, for the
//!   library to accept or refuse as it would that text in a file.
//!
//! Text is stored once per distinct string (sensor ids and target labels repeat): the
//! same Python object, or the same UTF-32 code units, map to one Rust string.

use std::collections::HashMap;

use numpy::{
    PyArrayDescrMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods,
    dtype,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use passreg::io::{Column, Columns};
use passreg::{Measurements, Sensor, Trajectory};

use crate::errors::{input, to_py};

/// A column's values, owned or borrowed from NumPy, for as long as the [`Columns`] view.
enum Values<'py> {
    F64(PyReadonlyArray1<'py, f64>),
    I64(PyReadonlyArray1<'py, i64>),
    Reals(Vec<f64>),
    Integers(Vec<i64>),
    OptReals(Vec<Option<f64>>),
    OptIntegers(Vec<Option<i64>>),
    /// Distinct strings and, per row, the index of its string.
    Text(Vec<String>, Vec<u32>),
    OptText(Vec<Option<String>>),
}

/// Interns strings: each distinct key once in `strings`. The first few keys are searched
/// in a short list (a table's sensor ids and targets are few), the others in a map.
struct Interner<K> {
    strings: Vec<String>,
    small: Vec<K>,
    index: HashMap<K, u32>,
}

/// Keys kept in the short list of an [`Interner`].
const SMALL: usize = 16;

impl<K: std::hash::Hash + Eq + Clone> Interner<K> {
    fn new() -> Self {
        Interner {
            strings: Vec::new(),
            small: Vec::with_capacity(SMALL),
            index: HashMap::new(),
        }
    }

    #[inline]
    fn get(&mut self, key: K, make: impl FnOnce() -> PyResult<String>) -> PyResult<u32> {
        if let Some(i) = self.small.iter().position(|k| *k == key) {
            return Ok(i as u32);
        }
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        self.strings.push(make()?);
        let i = (self.strings.len() - 1) as u32;
        if self.small.len() < SMALL {
            self.small.push(key);
        } else {
            self.index.insert(key, i);
        }
        Ok(i)
    }
}

/// What an element of a Python sequence is.
enum Kind {
    Missing,
    Text,
    Integer,
    Real,
    Other,
}

fn kind(x: &Bound<'_, PyAny>) -> Kind {
    if x.is_none() {
        Kind::Missing
    } else if x.is_instance_of::<PyString>() {
        Kind::Text
    } else if x.is_instance_of::<PyBool>() {
        Kind::Other
    } else if x.is_instance_of::<PyInt>() {
        Kind::Integer
    } else if x.is_instance_of::<PyFloat>() {
        Kind::Real
    } else {
        // NumPy scalars (np.float64 is a float; np.int64 and others are not).
        let name = x
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        if name.starts_with("int") || name.starts_with("uint") {
            Kind::Integer
        } else if name.starts_with("float") {
            Kind::Real
        } else {
            Kind::Other
        }
    }
}

fn text_of(x: &Bound<'_, PyAny>) -> PyResult<String> {
    match x.cast::<PyString>() {
        Ok(s) => Ok(s.to_cow()?.into_owned()),
        Err(_) => Ok(x.str()?.to_cow()?.into_owned()),
    }
}

/// A column of text only (the usual case of ids, sensors and targets), in one pass:
/// `None` as soon as an element is not a string.
fn all_text<'a, 'py: 'a>(
    items: impl ExactSizeIterator<Item = Borrowed<'a, 'py, PyAny>>,
) -> PyResult<Option<Values<'py>>> {
    let mut interner: Interner<usize> = Interner::new();
    let mut rows = Vec::with_capacity(items.len());
    for x in items {
        if !x.is_instance_of::<PyString>() {
            return Ok(None);
        }
        rows.push(interner.get(x.as_ptr() as usize, || text_of(&x.to_owned()))?);
    }
    Ok(Some(Values::Text(interner.strings, rows)))
}

/// A sequence's values, element by element (see the module docs).
fn sequence<'py>(name: &str, seq: &Bound<'py, PyAny>) -> PyResult<Values<'py>> {
    let py = seq.py();
    if let Ok(list) = seq.cast::<PyList>() {
        let items: Vec<Bound<'py, PyAny>> = list.iter().collect();
        if let Some(v) = all_text(items.iter().map(|x| x.as_borrowed()))? {
            return Ok(v);
        }
    }
    if let Ok(a) = seq.cast::<PyUntypedArray>()
        && a.dtype().is_equiv_to(&dtype::<Py<PyAny>>(py))
        && let Ok(a) = seq.extract::<PyReadonlyArray1<'py, Py<PyAny>>>()
        && let Ok(slice) = a.as_slice()
        && let Some(v) = all_text(slice.iter().map(|o| o.bind_borrowed(py)))?
    {
        return Ok(v);
    }
    // An object array: its elements without Python's iteration protocol.
    let items: Vec<Bound<'py, PyAny>> = if let Ok(list) = seq.cast::<PyList>() {
        list.iter().collect()
    } else if let Ok(a) = seq.cast::<PyUntypedArray>()
        && a.dtype().is_equiv_to(&dtype::<Py<PyAny>>(seq.py()))
        && let Ok(a) = seq.extract::<PyReadonlyArray1<'py, Py<PyAny>>>()
        && let Ok(slice) = a.as_slice()
    {
        let py = seq.py();
        slice.iter().map(|o| o.bind(py).clone()).collect()
    } else {
        seq.try_iter()
            .map_err(|_| {
                input(format!(
                    "column {name}: expected a sequence, got {}",
                    type_name(seq)
                ))
            })?
            .collect::<PyResult<_>>()?
    };
    let (mut text, mut integer, mut real, mut other, mut missing) = (0, 0, 0, 0, 0);
    for x in &items {
        match kind(x) {
            Kind::Missing => missing += 1,
            Kind::Text => text += 1,
            Kind::Integer => integer += 1,
            Kind::Real => real += 1,
            Kind::Other => other += 1,
        }
    }
    let n = items.len();
    if text + missing == n && missing == 0 {
        let mut interner: Interner<usize> = Interner::new();
        let mut rows = Vec::with_capacity(n);
        for x in &items {
            rows.push(interner.get(x.as_ptr() as usize, || text_of(x))?);
        }
        return Ok(Values::Text(interner.strings, rows));
    }
    if integer + missing == n && integer > 0 {
        let v: Option<Vec<Option<i64>>> = items
            .iter()
            .map(|x| {
                if x.is_none() {
                    Some(None)
                } else {
                    x.extract::<i64>().ok().map(Some)
                }
            })
            .collect();
        if let Some(v) = v {
            return Ok(if missing == 0 {
                Values::Integers(v.into_iter().map(Option::unwrap_or_default).collect())
            } else {
                Values::OptIntegers(v)
            });
        }
        // Integers beyond i64: as their text, which the library refuses with the value.
    } else if integer + real + missing == n && integer + real > 0 {
        let v: Vec<Option<f64>> = items
            .iter()
            .map(|x| {
                if x.is_none() {
                    Ok(None)
                } else {
                    x.extract::<f64>().map(Some)
                }
            })
            .collect::<PyResult<_>>()?;
        return Ok(if missing == 0 {
            Values::Reals(v.into_iter().map(Option::unwrap_or_default).collect())
        } else {
            Values::OptReals(v)
        });
    }
    let _ = other;
    Ok(Values::OptText(
        items
            .iter()
            .map(|x| {
                if x.is_none() {
                    Ok(None)
                } else {
                    text_of(x).map(Some)
                }
            })
            .collect::<PyResult<_>>()?,
    ))
}

/// Unicode text as UTF-32 code units, one row per string (NUL-padded).
fn utf32<'py>(name: &str, a: &Bound<'py, PyAny>) -> PyResult<Values<'py>> {
    let a: PyReadonlyArray2<'py, u32> = a.extract()?;
    let width = a.shape()[1];
    let flat = a
        .as_slice()
        .map_err(|e| input(format!("column {name}: {e}")))?;
    let mut interner: Interner<&[u32]> = Interner::new();
    let mut rows = Vec::with_capacity(a.shape()[0]);
    for r in 0..a.shape()[0] {
        let units = &flat[r * width..(r + 1) * width];
        let end = units.iter().rposition(|&u| u != 0).map_or(0, |i| i + 1);
        let units = &units[..end];
        rows.push(interner.get(units, || {
            units
                .iter()
                .map(|&u| char::from_u32(u))
                .collect::<Option<String>>()
                .ok_or_else(|| input(format!("column {name} row {}: not valid Unicode", r + 1)))
        })?);
    }
    Ok(Values::Text(interner.strings, rows))
}

fn type_name(x: &Bound<'_, PyAny>) -> String {
    x.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default()
}

/// A Python column's values. NumPy arrays are told apart by their dtype (without failed
/// conversions, which cost more than the rest of a small table).
fn values<'py>(name: &str, col: &Bound<'py, PyAny>) -> PyResult<Values<'py>> {
    let py = col.py();
    if let Ok(a) = col.cast::<PyUntypedArray>()
        && a.ndim() == 1
    {
        let dt = a.dtype();
        if dt.is_equiv_to(&dtype::<f64>(py)) {
            let a: PyReadonlyArray1<'py, f64> = col.extract()?;
            return Ok(if a.is_contiguous() {
                Values::F64(a)
            } else {
                Values::Reals(a.as_array().iter().copied().collect())
            });
        }
        if dt.is_equiv_to(&dtype::<i64>(py)) {
            let a: PyReadonlyArray1<'py, i64> = col.extract()?;
            return Ok(if a.is_contiguous() {
                Values::I64(a)
            } else {
                Values::Integers(a.as_array().iter().copied().collect())
            });
        }
        return sequence(name, col);
    }
    if let Ok(t) = col.cast::<PyTuple>()
        && t.len() == 2
        && t.get_item(0)?.extract::<String>().ok().as_deref() == Some("utf32")
    {
        return utf32(name, &t.get_item(1)?);
    }
    if col.is_instance_of::<PyString>() {
        return Err(input(format!(
            "column {name}: expected a sequence of values, got a single string"
        )));
    }
    sequence(name, col)
}

/// Takes the columns of `dict` as the library's [`Columns`] named `table` and calls `read`.
fn with_columns<T>(
    table: &str,
    dict: &Bound<'_, PyDict>,
    read: impl FnOnce(&Columns<'_>) -> passreg::Result<T>,
) -> PyResult<T> {
    let mut names = Vec::with_capacity(dict.len());
    let mut owned = Vec::with_capacity(dict.len());
    for (k, v) in dict.iter() {
        let name: String = k.extract().map_err(|_| {
            input(format!(
                "{table}: column names must be text, got {}",
                type_name(&k)
            ))
        })?;
        owned.push(values(&name, &v)?);
        names.push(name);
    }
    // Views of the text columns (one &str per row, into the distinct strings).
    let views: Vec<Vec<&str>> = owned
        .iter()
        .map(|v| match v {
            Values::Text(strings, rows) => {
                rows.iter().map(|&i| strings[i as usize].as_str()).collect()
            }
            _ => Vec::new(),
        })
        .collect();
    let mut cols = Columns::new(table);
    for ((name, v), view) in names.iter().zip(&owned).zip(&views) {
        let c = match v {
            Values::F64(a) => Column::F64(
                a.as_slice()
                    .map_err(|e| input(format!("{table} column {name}: {e}")))?,
            ),
            Values::I64(a) => Column::I64(
                a.as_slice()
                    .map_err(|e| input(format!("{table} column {name}: {e}")))?,
            ),
            Values::Reals(v) => Column::F64(v),
            Values::Integers(v) => Column::I64(v),
            Values::OptReals(v) => Column::OptF64(v),
            Values::OptIntegers(v) => Column::OptI64(v),
            Values::Text(..) => Column::Str(view),
            Values::OptText(v) => Column::OptText(v),
        };
        cols.push(name, c);
    }
    read(&cols).map_err(to_py)
}

/// The sensors of a table given as columns.
pub fn sensors(c: &Bound<'_, PyDict>) -> PyResult<Vec<Sensor>> {
    with_columns("sensors", c, passreg::io::sensors_from_columns)
}

/// The measurements of a table given as columns, checked against `sensors`.
pub fn measurements(c: &Bound<'_, PyDict>, sensors: &[Sensor]) -> PyResult<Measurements> {
    with_columns("measurements", c, |cols| {
        passreg::io::measurements_from_columns(cols, sensors)
    })
}

/// The trajectory of a table given as columns.
pub fn trajectory(c: &Bound<'_, PyDict>) -> PyResult<Trajectory> {
    with_columns("trajectory", c, passreg::io::trajectory_from_columns)
}

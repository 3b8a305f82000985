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
//!
//! Two tables need a step of their own, because the library's columnar API lacks them: the
//! time axis of a trajectory with a `time` column ([`trajectory`]) and known tracks
//! ([`known_tracks`], read through the library's CSV reader).

use std::collections::HashMap;

use numpy::{
    PyArrayDescrMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods,
    dtype,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use passreg::io::{Column, Columns, ReadOptions};
use passreg::motion::KnownTracks;
use passreg::time::{TimeAxis, Timestamp};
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
pub fn with_columns<T>(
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

/// The measurements of a table given as columns, checked against `sensors`, grouped with
/// `options`.
pub fn measurements(
    c: &Bound<'_, PyDict>,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> PyResult<Measurements> {
    measurements_noted(c, sensors, options).map(|(m, _)| m)
}

/// [`measurements`] with what the reader noted (the conventions' warnings, the
/// declinations applied).
pub fn measurements_noted(
    c: &Bound<'_, PyDict>,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> PyResult<(Measurements, passreg::io::ReadNotes)> {
    with_columns("measurements", c, |cols| {
        passreg::io::measurements_from_columns_noted(cols, sensors, options)
    })
}

/// The trajectory of a table given as columns, with its time axis for a `time` column.
///
/// The library's columnar reader checks the table and gives the points (with a `time`
/// column their keys are nanoseconds since the earliest time) but not the time axis,
/// which is found here as its file reader finds it
/// ([`passreg::io::parse_trajectory_timed`]): the epoch is the earliest time, the format
/// that of the first row, each cell's text being the one the reader parsed.
pub fn trajectory(c: &Bound<'_, PyDict>) -> PyResult<(Trajectory, Option<TimeAxis>)> {
    with_columns("trajectory", c, |cols| {
        let t = passreg::io::trajectory_from_columns(cols)?;
        Ok((t, time_axis(cols)))
    })
}

/// [`trajectory`] for the field of `sensors` (`lat`, `lon` with geodetic sensors).
pub fn trajectory_in(
    c: &Bound<'_, PyDict>,
    sensors: &[Sensor],
) -> PyResult<(Trajectory, Option<TimeAxis>)> {
    with_columns("trajectory", c, |cols| {
        let t = passreg::io::trajectory_from_columns_in(cols, sensors)?;
        Ok((t, time_axis(cols)))
    })
}

/// The time axis of a checked table's `time` column (see [`trajectory`]).
fn time_axis(cols: &Columns<'_>) -> Option<TimeAxis> {
    let (_, col) = cols.columns().iter().find(|(name, _)| *name == "time")?;
    let mut epoch: Option<Timestamp> = None;
    let mut format = None;
    for i in 0..col.len() {
        let Ok((t, f)) = Timestamp::parse(&cell_text(col, i, true)) else {
            continue;
        };
        format.get_or_insert(f);
        epoch = Some(epoch.map_or(t, |e: Timestamp| if t.0 < e.0 { t } else { e }));
    }
    Some(TimeAxis {
        epoch: epoch?,
        format: format?,
    })
}

/// The text of row `i` of a column as the library's columnar reader reads the cell: text
/// as it is, an empty string for a missing cell, numbers as passreg writes them (the
/// shortest text that reads back to the same `f64`, in exponent form outside
/// [1e-5, 1e16): `passreg::io`'s `real_text`). `nan_empty`: NaN is a missing cell (a column
/// the reader takes as text) rather than `NaN` (a column of numbers, where the reader
/// refuses NaN).
fn cell_text(col: &Column<'_>, i: usize, nan_empty: bool) -> String {
    let real = |v: f64| {
        let a = v.abs();
        if v.is_nan() && nan_empty {
            String::new()
        } else if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    };
    match col {
        Column::Text(v) => v[i].clone(),
        Column::Str(v) => v[i].to_owned(),
        Column::OptText(v) => v[i].clone().unwrap_or_default(),
        Column::F64(v) => real(v[i]),
        Column::OptF64(v) => v[i].map(real).unwrap_or_default(),
        Column::I64(v) => v[i].to_string(),
        Column::OptI64(v) => v[i].map(|x| x.to_string()).unwrap_or_default(),
    }
}

/// The known tracks of a table given as columns (`target`, `scan` or `time`, `x`, `y`,
/// optional `std_x`, `std_y`; or `lat`, `lon`[, `alt_m`], optional `std_m`) for the field
/// of `sensors`.
///
/// The library reads known tracks from CSV only ([`passreg::io::parse_known_tracks_in`]; its
/// reader of any source is private to `passreg::io`), so the columns are written as the
/// CSV text the columnar reader would see (text cells quoted, nothing trimmed; numbers as
/// [`cell_text`]) and read by it; its messages are then located by row as for other
/// tables: `known_tracks row 3: x "abc" is not a number` for line 4 of that text (the
/// header is line 1). A library function reading known tracks from [`Columns`] would make
/// this detour unnecessary.
pub fn known_tracks(c: &Bound<'_, PyDict>, sensors: &[Sensor]) -> PyResult<KnownTracks> {
    const NAME: &str = "known_tracks";
    with_columns(NAME, c, |cols| {
        let columns = cols.columns();
        let rows = columns.first().map_or(0, |(_, c)| c.len());
        if let Some((name, col)) = columns.iter().find(|(_, c)| c.len() != rows) {
            return Err(passreg::Error::input(
                NAME,
                None,
                Some(name),
                format!(
                    "column has {} rows but {} has {rows}: the columns of a table have one length",
                    col.len(),
                    columns[0].0
                ),
            ));
        }
        let mut csv = String::new();
        let quoted = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
        let header: Vec<String> = columns.iter().map(|(n, _)| quoted(n)).collect();
        csv.push_str(&header.join(","));
        csv.push('\n');
        for i in 0..rows {
            for (k, (name, col)) in columns.iter().enumerate() {
                if k > 0 {
                    csv.push(',');
                }
                match col {
                    Column::Text(_) | Column::Str(_) | Column::OptText(_) => {
                        if let Column::OptText(v) = col
                            && v[i].is_none()
                        {
                            continue;
                        }
                        csv.push_str(&quoted(&cell_text(col, i, true)));
                    }
                    _ => {
                        let text_column = matches!(*name, "time" | "target");
                        csv.push_str(&cell_text(col, i, text_column));
                    }
                }
            }
            csv.push('\n');
        }
        passreg::io::parse_known_tracks_in(csv.as_bytes(), NAME, sensors)
            .map_err(|e| located_by_row(e, NAME))
    })
}

/// An error of the CSV reader on the text of [`known_tracks`], located as the columnar
/// reader locates its errors: line `l` > 1 is row `l − 1`, the header line the table, and
/// `line N` in a message (a repeated point) `row N − 1`.
fn located_by_row(e: passreg::Error, name: &str) -> passreg::Error {
    let passreg::Error::Input { location, message } = e else {
        return e;
    };
    let mut words: Vec<String> = Vec::new();
    let mut it = message.split(' ').peekable();
    while let Some(w) = it.next() {
        if w == "line"
            && let Some(n) = it.peek().and_then(|n| {
                let digits = n.trim_end_matches(|c: char| !c.is_ascii_digit());
                digits.parse::<u64>().ok().map(|v| (v, &n[digits.len()..]))
            })
        {
            words.push(format!("row {}{}", n.0.saturating_sub(1), n.1));
            it.next();
            continue;
        }
        words.push(w.to_owned());
    }
    let message = words
        .join(" ")
        .replace("from the header", "from the table")
        .replace("in the header", "in the table")
        .replace("a header and nothing else", "the table has no rows");
    let field = location.field.as_deref();
    match location.line {
        Some(l) if l > 1 => {
            passreg::Error::input(format!("{name} row {}", l - 1), None, field, message)
        }
        _ => passreg::Error::input(name, None, field, message),
    }
}

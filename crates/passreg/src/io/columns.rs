//! In-memory tables: named columns of text, real numbers or integers (a pandas DataFrame,
//! a dict of NumPy arrays, vectors in Rust), read into sensors, measurements and
//! trajectories by [`sensors_from_columns`](super::sensors_from_columns),
//! [`measurements_from_columns`](super::measurements_from_columns) and
//! [`trajectory_from_columns`](super::trajectory_from_columns) with exactly the checks and
//! messages of the CSV readers; a message names the table and the 1-based data row instead
//! of a file and line: `measurements row 3: azimuth_deg "NaN" is not a finite number`.
//!
//! Column names are those of the CSV files; extra columns are ignored. A cell is read as
//! the CSV field with the same value would be: a text cell as a quoted field (nothing
//! trimmed; parsed when the field is a number), an empty text or a missing cell (`None`) as
//! an empty field, a number as itself. A column of numbers where text is expected (numeric
//! sensor ids) reads as the numbers' text as passreg writes it (`7`, `2.5`); NaN there is a
//! missing cell.

use std::borrow::Cow;

use super::field::{Cell, real_text};
use super::source::{Col, Kind, Origin, Source};
use crate::error::{Error, Result};

/// One column of an in-memory table, borrowed from its owner.
#[derive(Clone, Copy, Debug)]
pub enum Column<'a> {
    /// Text, one string per row.
    Text(&'a [String]),
    /// Text, one string slice per row.
    Str(&'a [&'a str]),
    /// Text or missing (`None` reads as an empty CSV field).
    OptText(&'a [Option<String>]),
    /// Real numbers (a NumPy `float64` array).
    F64(&'a [f64]),
    /// Real numbers or missing.
    OptF64(&'a [Option<f64>]),
    /// Integers (a NumPy `int64` array).
    I64(&'a [i64]),
    /// Integers or missing.
    OptI64(&'a [Option<i64>]),
}

impl Column<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::Text(v) => v.len(),
            Column::Str(v) => v.len(),
            Column::OptText(v) => v.len(),
            Column::F64(v) => v.len(),
            Column::OptF64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::OptI64(v) => v.len(),
        }
    }

    /// True when the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell of row `i` (0-based, `i < len`).
    #[inline]
    fn cell(&self, i: usize) -> Cell<'_> {
        match *self {
            Column::Text(v) => Cell::Text(&v[i]),
            Column::Str(v) => Cell::Text(v[i]),
            Column::OptText(v) => Cell::Text(v[i].as_deref().unwrap_or("")),
            Column::F64(v) => Cell::Float(v[i]),
            Column::OptF64(v) => v[i].map_or(Cell::Text(""), Cell::Float),
            Column::I64(v) => Cell::Int(v[i]),
            Column::OptI64(v) => v[i].map_or(Cell::Text(""), Cell::Int),
        }
    }

    /// True for columns of text.
    fn is_text(&self) -> bool {
        matches!(self, Column::Text(_) | Column::Str(_) | Column::OptText(_))
    }
}

/// An in-memory table: a name for messages (`measurements`) and named columns of one
/// length.
///
/// ```
/// use passreg::io::{Column, Columns, measurements_from_columns, sensors_from_columns};
///
/// let ids = ["A", "B", "C"].map(String::from);
/// let sensors = sensors_from_columns(
///     &Columns::new("sensors")
///         .with("id", Column::Text(&ids))
///         .with("x", Column::F64(&[0.0, 1000.0, 500.0]))
///         .with("y", Column::F64(&[0.0, 0.0, 800.0]))
///         .with("sigma_deg", Column::F64(&[0.2, 0.1, 0.15])),
/// )?;
/// let seen_by = ["A", "B", "C", "A", "C"].map(String::from);
/// let m = measurements_from_columns(
///     &Columns::new("measurements")
///         .with("scan", Column::I64(&[1, 1, 1, 2, 2]))
///         .with("sensor", Column::Text(&seen_by))
///         .with("azimuth_deg", Column::F64(&[45.0, -45.25, 180.0, 44.5, f64::NAN])),
///     &sensors,
/// );
/// assert_eq!(
///     m.unwrap_err().to_string(),
///     "measurements row 5: azimuth_deg \"NaN\" is not a finite number"
/// );
/// # Ok::<(), passreg::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Columns<'a> {
    name: Cow<'a, str>,
    columns: Vec<(&'a str, Column<'a>)>,
}

impl<'a> Columns<'a> {
    /// An empty table named `name` (messages say `{name} row N`).
    pub fn new(name: impl Into<Cow<'a, str>>) -> Self {
        Columns {
            name: name.into(),
            columns: Vec::new(),
        }
    }

    /// The table with one more column.
    pub fn with(mut self, name: &'a str, column: Column<'a>) -> Self {
        self.push(name, column);
        self
    }

    /// Adds a column.
    pub fn push(&mut self, name: &'a str, column: Column<'a>) {
        self.columns.push((name, column));
    }

    /// The table's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The columns, in the order they were added.
    pub fn columns(&self) -> &[(&'a str, Column<'a>)] {
        &self.columns
    }
}

/// The rows of a [`Columns`] table, read one at a time.
pub(crate) struct ColumnSource<'t> {
    table: &'t Columns<'t>,
    /// Text of the columns of numbers read as text, converted once (by column index).
    converted: Vec<Option<Vec<String>>>,
    rows: usize,
    /// The current row, 1-based (0 before the first).
    row: usize,
}

impl<'t> ColumnSource<'t> {
    /// Checks the table: column names appear once, all columns have one length.
    pub fn new(table: &'t Columns<'t>) -> Result<Self> {
        let origin = Origin::Table(&table.name);
        let cols = &table.columns;
        for (i, (name, _)) in cols.iter().enumerate() {
            if let Some(j) = cols[..i]
                .iter()
                .position(|(h, _)| !name.is_empty() && h == name)
            {
                return Err(origin.error(
                    None,
                    Some(name),
                    format!(
                        "column appears twice in the table (columns {} and {})",
                        j + 1,
                        i + 1
                    ),
                ));
            }
        }
        let rows = cols.first().map_or(0, |(_, c)| c.len());
        if let Some((name, c)) = cols.iter().find(|(_, c)| c.len() != rows) {
            return Err(origin.error(
                None,
                Some(name),
                format!(
                    "column has {} rows but {} has {rows}: the columns of a table have one length",
                    c.len(),
                    cols[0].0
                ),
            ));
        }
        Ok(ColumnSource {
            table,
            converted: vec![None; cols.len()],
            rows,
            row: 0,
        })
    }
}

/// The text of every cell of a column of numbers: as passreg writes the number, empty for
/// a missing cell or NaN.
fn as_text(c: &Column<'_>) -> Vec<String> {
    (0..c.len())
        .map(|i| match c.cell(i) {
            Cell::Float(v) if v.is_nan() => String::new(),
            Cell::Float(v) => real_text(v),
            Cell::Int(v) => v.to_string(),
            Cell::Text(s) => s.to_owned(),
        })
        .collect()
}

impl Source for ColumnSource<'_> {
    fn origin(&self) -> Origin<'_> {
        Origin::Table(&self.table.name)
    }

    fn names(&self) -> Vec<&str> {
        self.table.columns.iter().map(|(h, _)| *h).collect()
    }

    fn optional_column(&mut self, name: &'static str, kind: Kind) -> Option<Col> {
        let index = self.table.columns.iter().position(|(h, _)| *h == name)?;
        let column = &self.table.columns[index].1;
        if kind == Kind::Text && !column.is_text() && self.converted[index].is_none() {
            self.converted[index] = Some(as_text(column));
        }
        Some(Col { index, name })
    }

    fn header_error(&self, name: &str, message: String) -> Error {
        self.origin().error(None, Some(name), message)
    }

    fn missing_column(&self, name: &'static str) -> Error {
        let found: Vec<&str> = self.table.columns.iter().map(|(h, _)| *h).collect();
        self.origin().error(
            None,
            Some(name),
            format!(
                "column is missing from the table (found: {})",
                found.join(", ")
            ),
        )
    }

    fn next_row(&mut self) -> Result<bool> {
        if self.row >= self.rows {
            return Ok(false);
        }
        self.row += 1;
        Ok(true)
    }

    #[inline]
    fn cell(&self, c: Col) -> Cell<'_> {
        let i = self.row - 1;
        match &self.converted[c.index] {
            Some(text) => Cell::Text(&text[i]),
            None => self.table.columns[c.index].1.cell(i),
        }
    }

    fn at(&self) -> u64 {
        self.row as u64
    }

    fn rows_left_estimate(&self) -> usize {
        self.rows + 1 - self.row
    }
}

//! A table, whatever it comes from: a CSV file ([`super::table::Table`]) or in-memory
//! columns ([`super::columns`]). The readers ask a [`Source`] for columns and, row by row,
//! for cells, which the checks of [`super::field`] turn into values; only the location of a
//! message depends on the source: `measurements.csv:17: …` for a file (the physical line),
//! `measurements row 3: …` for columns (the 1-based data row).

use super::field::{self, Cell, Limit};
use crate::error::{Error, Result};

/// What a reader expects in a column. Sources of typed columns convert columns of numbers
/// read as [`Kind::Text`] (numeric sensor ids) to their text once. The `time` column of
/// issue 11 would be one more kind (seconds as a real, or ISO 8601 text), checked by its
/// own function in `field` and read in place of `scan` as the unit's ordered key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Text: ids, sensor names, target labels.
    Text,
    /// An integer: `scan`.
    Integer,
    /// A real number: positions, angles.
    Number,
}

/// A column of the table: its index and its name (for messages).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Col {
    pub index: usize,
    pub name: &'static str,
}

/// Where the rows come from, for messages: a file (rows are its physical lines) or an
/// in-memory table (rows are numbered from 1 over the data rows).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Origin<'n> {
    /// A CSV file, by the name the user gave.
    File(&'n str),
    /// In-memory columns, by the table's name (`measurements`).
    Table(&'n str),
}

impl<'n> Origin<'n> {
    /// An input error at row `at` (a line of a file, a row of a table), or about the whole
    /// table when `at` is `None`.
    pub fn error(self, at: Option<u64>, field: Option<&str>, message: impl Into<String>) -> Error {
        match (self, at) {
            (Origin::File(name), line) => Error::input(name, line, field, message),
            (Origin::Table(name), Some(row)) => {
                Error::input(format!("{name} row {row}"), None, field, message)
            }
            (Origin::Table(name), None) => Error::input(name, None, field, message),
        }
    }

    /// How a message names another row of the same source: `line 3`, `row 3`.
    pub fn place(self, at: u64) -> String {
        match self {
            Origin::File(_) => format!("line {at}"),
            Origin::Table(_) => format!("row {at}"),
        }
    }

    /// The end of the message for a table without data rows (`has no sensors: …`).
    pub fn no_rows(self) -> &'static str {
        match self {
            Origin::File(_) => "a header and nothing else",
            Origin::Table(_) => "the table has no rows",
        }
    }
}

/// Rows of named cells, read one row at a time. The provided methods check a cell of the
/// current row with [`super::field`] and locate any problem at that row.
pub(crate) trait Source {
    /// Where the rows come from.
    fn origin(&self) -> Origin<'_>;

    /// The names of the table's columns, in order.
    fn names(&self) -> Vec<&str>;

    /// An optional column, expected to hold `kind`.
    fn optional_column(&mut self, name: &'static str, kind: Kind) -> Option<Col>;

    /// The error for a required column that the table lacks.
    fn missing_column(&self, name: &'static str) -> Error;

    /// An error about the header (the columns given), located at it.
    fn header_error(&self, name: &str, message: String) -> Error;

    /// Moves to the next row; `Ok(false)` after the last.
    fn next_row(&mut self) -> Result<bool>;

    /// The cell of column `c` in the current row.
    fn cell(&self, c: Col) -> Cell<'_>;

    /// The number of the current row (a file's physical line, a table's 1-based row).
    fn at(&self) -> u64;

    /// Rows still to come, the current one included, for reserving room (an estimate).
    fn rows_left_estimate(&self) -> usize;

    /// A required column, expected to hold `kind`.
    fn column(&mut self, name: &'static str, kind: Kind) -> Result<Col> {
        self.optional_column(name, kind)
            .ok_or_else(|| self.missing_column(name))
    }

    /// An input error at the current row.
    fn error(&self, field: Option<&str>, message: impl Into<String>) -> Error {
        self.origin().error(Some(self.at()), field, message)
    }

    /// The text of a cell, as it is (empty allowed: an unnamed target).
    #[inline]
    fn label(&self, c: Col) -> Result<&str> {
        match self.cell(c) {
            Cell::Text(s) => Ok(s),
            _ => field::text(self.cell(c)).map_err(|m| self.error(Some(c.name), m)),
        }
    }

    /// A non-empty text.
    #[inline]
    fn text(&self, c: Col) -> Result<&str> {
        field::text(self.cell(c)).map_err(|m| self.error(Some(c.name), m))
    }

    /// A sensor id: non-empty, not blank.
    fn sensor_id(&self, c: Col) -> Result<&str> {
        field::sensor_id(self.cell(c)).map_err(|m| self.error(Some(c.name), m))
    }

    /// A finite number within `limit`.
    #[inline]
    fn number(&self, c: Col, limit: Limit) -> Result<f64> {
        field::number(self.cell(c), c.name, limit).map_err(|m| self.error(Some(c.name), m))
    }

    /// An optional number within `limit`: an empty cell is `None`.
    fn optional_number(&self, c: Col, limit: Limit) -> Result<Option<f64>> {
        field::optional_number(self.cell(c), c.name, limit).map_err(|m| self.error(Some(c.name), m))
    }

    /// A noise standard deviation in degrees.
    fn sigma_deg(&self, c: Col) -> Result<f64> {
        field::sigma_deg(self.cell(c)).map_err(|m| self.error(Some(c.name), m))
    }

    /// An optional bias prior standard deviation in degrees (empty: `None`).
    fn prior_std_deg(&self, c: Col) -> Result<Option<f64>> {
        field::prior_std_deg(self.cell(c)).map_err(|m| self.error(Some(c.name), m))
    }

    /// An integer.
    #[inline]
    fn integer(&self, c: Col) -> Result<i64> {
        field::integer(self.cell(c)).map_err(|m| self.error(Some(c.name), m))
    }
}

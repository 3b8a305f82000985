//! In-memory tables (column name → sequence) into library values.
//!
//! PENDING: this goes through the library's columnar reader (`passreg::io::Columns` and
//! `sensors_from_columns`, `measurements_from_columns`, `trajectory_from_columns`), which
//! is on the `reader` branch and not yet on main. The implementation against it is
//! `crates/passreg-py/pending/columns.rs` (checked against that branch: it compiles and the
//! Python tests of in-memory tables pass); once the reader lands, it replaces this file.
//! Until then an in-memory table is refused with an `InputError` that says so, rather
//! than checked by code of the binding's own.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::{Measurements, Sensor, Trajectory};

use crate::errors::input;

/// Whether in-memory tables are supported (`passreg._passreg.COLUMNAR`).
pub const SUPPORTED: bool = false;

fn pending(table: &str) -> PyErr {
    input(format!(
        "{table}: in-memory tables need passreg's columnar reader, which this build does not \
         have yet; pass the path of a CSV file"
    ))
}

/// The sensors of a table given as columns.
pub fn sensors(_c: &Bound<'_, PyDict>) -> PyResult<Vec<Sensor>> {
    Err(pending("sensors"))
}

/// The measurements of a table given as columns, checked against `sensors`.
pub fn measurements(_c: &Bound<'_, PyDict>, _sensors: &[Sensor]) -> PyResult<Measurements> {
    Err(pending("measurements"))
}

/// The trajectory of a table given as columns.
pub fn trajectory(_c: &Bound<'_, PyDict>) -> PyResult<Trajectory> {
    Err(pending("trajectory"))
}

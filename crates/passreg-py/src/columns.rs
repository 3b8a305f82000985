//! In-memory tables (column name → sequence) into library values, through the library's
//! columnar reader, which checks every value and names rows (`measurements row 3:
//! azimuth_deg NaN is not finite`).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::{Measurements, Sensor, Trajectory};

use crate::errors::input;

// PENDING: the library's columnar reader (passreg::io, reader helper) has not landed.
fn pending() -> PyErr {
    input("in-memory tables are not supported yet: pass a path")
}

/// The sensors of a table given as columns.
pub fn sensors(_c: &Bound<'_, PyDict>) -> PyResult<Vec<Sensor>> {
    Err(pending())
}

/// The measurements of a table given as columns, checked against `sensors`.
pub fn measurements(_c: &Bound<'_, PyDict>, _sensors: &[Sensor]) -> PyResult<Measurements> {
    Err(pending())
}

/// The trajectory of a table given as columns.
pub fn trajectory(_c: &Bound<'_, PyDict>) -> PyResult<Trajectory> {
    Err(pending())
}

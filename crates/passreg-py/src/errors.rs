//! Library errors as Python exceptions: bad input (everything the command line answers with
//! exit status 2) is `passreg.InputError`, a `ValueError`; anything else a `RuntimeError`.
//! The message is the command line's, with a configuration field named by its keyword.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::options::keyword_of;

pyo3::create_exception!(
    passreg,
    InputError,
    PyValueError,
    "Bad input: a table, file, scenario or option that passreg cannot use. The message names \
     the file and line (or, for an in-memory table, the row) and the field."
);

/// The message of `err`, as the command line prints it after `passreg: error: `, with a
/// library configuration field named by its Python keyword (`epsilon_rad` is
/// `epsilon_deg`).
pub fn describe(err: &passreg::Error) -> String {
    match err {
        passreg::Error::InvalidParameter { name, message } => {
            format!("invalid parameter {}: {message}", keyword_of(name))
        }
        other => other.to_string(),
    }
}

/// The Python exception of a library error.
pub fn to_py(err: passreg::Error) -> PyErr {
    let message = describe(&err);
    if err.is_input_error() {
        InputError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

/// An `InputError` with this message.
pub fn input(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

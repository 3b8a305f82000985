//! Library errors as Python exceptions: bad input (everything the command line answers with
//! exit status 2) is `passreg.InputError`, a `ValueError`; anything else a `RuntimeError`.
//! The message is the library's, the options named as Python names them (by keyword:
//! [`SPELLING`]); an `InputError` about one option carries its keyword as `.option`.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use passreg::request::{RequestError, Spelling};

/// How Python spells the options: as keywords.
pub const SPELLING: Spelling = Spelling::Keyword;

pyo3::create_exception!(
    passreg,
    InputError,
    PyValueError,
    "Bad input: a table, file, scenario or option that passreg cannot use. The message names \
     the file and line (or, for an in-memory table, the row) and the field; `option` is the \
     keyword of the option at fault, when one is (else `None`)."
);

/// The Python exception of a library error.
pub fn to_py(err: passreg::Error) -> PyErr {
    refused(RequestError::Library(err))
}

/// The Python exception of a refused request: an `InputError` whose `option` is the
/// keyword of the option at fault (a `RuntimeError` for a library error that is not the
/// input's fault).
pub fn refused(err: RequestError) -> PyErr {
    let message = err.message(SPELLING);
    if !err.is_input_error() {
        return PyRuntimeError::new_err(message);
    }
    let option = err.option().map(|o| SPELLING.option(o));
    input_about(option, message)
}

/// An `InputError` with this message about the option of keyword `option` (its `option`).
pub fn input_about(option: Option<String>, message: impl Into<String>) -> PyErr {
    Python::attach(|py| {
        let e = InputError::new_err(message.into());
        // Setting an attribute of a fresh exception cannot fail.
        let _ = e.value(py).setattr("option", option);
        e
    })
}

/// An `InputError` with this message (about no one option).
pub fn input(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

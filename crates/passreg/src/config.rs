//! The one way every estimator is configured.
//!
//! Each estimator has a plain `…Config` struct with public fields, a `Default` that holds the
//! only copy of each default value, and builder-style setters. [`Config::check`] validates
//! every field once, before any work, and returns the estimator ready to run (the pattern of
//! linfa's `ParamGuard`). A rejected value is an [`Error::InvalidParameter`] whose `name` is
//! the field's name (`epsilon_rad`, `max_iterations`, …): the library knows nothing of
//! command-line flags, and front ends map field names to their own spelling.

use crate::error::{Error, Result};

/// A configuration that validates into the thing it configures.
pub trait Config {
    /// The validated product (an estimator).
    type Checked;

    /// Checks every field and returns the product, or the first field in error.
    fn check(&self) -> Result<Self::Checked>;
}

/// The [`Error::InvalidParameter`] of field `name`.
pub(crate) fn invalid(name: &str, message: impl Into<String>) -> Error {
    Error::InvalidParameter {
        name: name.into(),
        message: message.into(),
    }
}

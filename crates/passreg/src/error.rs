//! The one error type of the library.

use std::path::PathBuf;

/// Where in an input a problem was found: `file:line: field`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// The file's name as the user gave it (or a description such as `<built-in paper>`).
    pub file: String,
    /// 1-based line number, when the problem is on one line.
    pub line: Option<u64>,
    /// The column or key the problem is in, when there is one.
    pub field: Option<String>,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        Ok(())
    }
}

/// Everything that can go wrong in passreg.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Input data (a file, a scenario, a parameter) is invalid. Displayed as
    /// `file:line: field message`.
    #[error("{location}: {}{message}", location.field.as_ref().map(|f| format!("{f} ")).unwrap_or_default())]
    Input {
        /// Where the problem is.
        location: Location,
        /// What is wrong, phrased to follow the field name.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The data cannot determine the biases: too few sensors share units, or the
    /// information matrix is singular or ill-conditioned.
    #[error("biases not observable: {reason}{}", condition_number.map(|c| format!(" (condition number {c:.3e})")).unwrap_or_default())]
    NotObservable {
        /// Why, in words.
        reason: String,
        /// Condition number of the information matrix, when one was formed
        /// (`f64::INFINITY` when it is exactly singular).
        condition_number: Option<f64>,
    },
    /// A configuration value is out of range (e.g. a negative tolerance).
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// The parameter's name as the user knows it (e.g. `--epsilon-deg`).
        name: String,
        /// What is wrong.
        message: String,
    },
}

impl Error {
    /// Shorthand for an [`Error::Input`].
    pub fn input(
        file: impl Into<String>,
        line: Option<u64>,
        field: Option<&str>,
        message: impl Into<String>,
    ) -> Self {
        Error::Input {
            location: Location {
                file: file.into(),
                line,
                field: field.map(str::to_owned),
            },
            message: message.into(),
        }
    }

    /// True for errors caused by the user's input (exit status 2 at the command line).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            Error::Input { .. } | Error::NotObservable { .. } | Error::InvalidParameter { .. }
        ) || matches!(self, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound
            || source.kind() == std::io::ErrorKind::InvalidData
            || source.kind() == std::io::ErrorKind::PermissionDenied
            || source.kind() == std::io::ErrorKind::IsADirectory)
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_error_names_file_line_and_field() {
        let e = Error::input(
            "measurements.csv",
            Some(17),
            Some("azimuth_deg"),
            "\"abc\" is not a number",
        );
        assert_eq!(
            e.to_string(),
            "measurements.csv:17: azimuth_deg \"abc\" is not a number"
        );
        let e = Error::input("sensors.csv", None, None, "is empty");
        assert_eq!(e.to_string(), "sensors.csv: is empty");
    }

    #[test]
    fn not_observable_prints_condition_number() {
        let e = Error::NotObservable {
            reason: "singular information".into(),
            condition_number: Some(1.5e17),
        };
        assert_eq!(
            e.to_string(),
            "biases not observable: singular information (condition number 1.500e17)"
        );
    }
}

//! The serde form of an estimator's [`Error`] inside a [`super::RunResult`]: every variant
//! with its fields, so that a deserialised error is the same value (same variant, same
//! message, same [`Error::is_input_error`]). Externally tagged enums only, so that any serde
//! format works (JSON, MessagePack, bincode, …).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::run::Fit;
use crate::error::{Error, Location};

/// [`Error`] field by field.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ErrorRepr {
    Input {
        file: String,
        line: Option<u64>,
        field: Option<String>,
        message: String,
    },
    Io {
        path: PathBuf,
        /// `std::io::ErrorKind` by its name (`NotFound`, …).
        io_kind: String,
        /// The operating system's message.
        message: String,
    },
    NotObservable {
        reason: String,
        condition_number: Option<Real>,
    },
    InvalidParameter {
        name: String,
        message: String,
    },
}

/// An `f64` that survives formats without infinities or NaN.
#[derive(Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Real {
    Finite(f64),
    Infinity,
    MinusInfinity,
    Nan,
}

impl From<f64> for Real {
    fn from(v: f64) -> Self {
        if v.is_finite() {
            Real::Finite(v)
        } else if v.is_nan() {
            Real::Nan
        } else if v > 0.0 {
            Real::Infinity
        } else {
            Real::MinusInfinity
        }
    }
}

impl From<Real> for f64 {
    fn from(r: Real) -> f64 {
        match r {
            Real::Finite(v) => v,
            Real::Infinity => f64::INFINITY,
            Real::MinusInfinity => f64::NEG_INFINITY,
            Real::Nan => f64::NAN,
        }
    }
}

/// The I/O error kinds [`Error::is_input_error`] distinguishes, and the common others;
/// any other kind reads back as `Other` (with its message unchanged).
const IO_KINDS: [std::io::ErrorKind; 8] = [
    std::io::ErrorKind::NotFound,
    std::io::ErrorKind::PermissionDenied,
    std::io::ErrorKind::InvalidData,
    std::io::ErrorKind::IsADirectory,
    std::io::ErrorKind::InvalidInput,
    std::io::ErrorKind::UnexpectedEof,
    std::io::ErrorKind::AlreadyExists,
    std::io::ErrorKind::Other,
];

impl From<&Error> for ErrorRepr {
    fn from(e: &Error) -> Self {
        match e {
            Error::Input { location, message } => ErrorRepr::Input {
                file: location.file.clone(),
                line: location.line,
                field: location.field.clone(),
                message: message.clone(),
            },
            Error::Io { path, source } => ErrorRepr::Io {
                path: path.clone(),
                io_kind: format!("{:?}", source.kind()),
                message: source.to_string(),
            },
            Error::NotObservable {
                reason,
                condition_number,
            } => ErrorRepr::NotObservable {
                reason: reason.clone(),
                condition_number: condition_number.map(Real::from),
            },
            Error::InvalidParameter { name, message } => ErrorRepr::InvalidParameter {
                name: name.clone(),
                message: message.clone(),
            },
        }
    }
}

impl From<ErrorRepr> for Error {
    fn from(r: ErrorRepr) -> Self {
        match r {
            ErrorRepr::Input {
                file,
                line,
                field,
                message,
            } => Error::Input {
                location: Location { file, line, field },
                message,
            },
            ErrorRepr::Io {
                path,
                io_kind,
                message,
            } => {
                let kind = IO_KINDS
                    .into_iter()
                    .find(|k| format!("{k:?}") == io_kind)
                    .unwrap_or(std::io::ErrorKind::Other);
                Error::Io {
                    path,
                    source: std::io::Error::new(kind, message),
                }
            }
            ErrorRepr::NotObservable {
                reason,
                condition_number,
            } => Error::NotObservable {
                reason,
                condition_number: condition_number.map(f64::from),
            },
            ErrorRepr::InvalidParameter { name, message } => {
                Error::InvalidParameter { name, message }
            }
        }
    }
}

/// `#[serde(with)]` for `Result<Fit, Error>`: `{"ok": …}` or `{"err": …}`.
pub(super) mod fit_or_error {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::{ErrorRepr, Fit};
    use crate::error::Error;

    #[derive(Serialize)]
    #[serde(rename_all = "snake_case")]
    enum Ref<'a> {
        Ok(&'a Fit),
        Err(ErrorRepr),
    }

    #[derive(Deserialize)]
    #[serde(rename_all = "snake_case")]
    enum Owned {
        Ok(Fit),
        Err(ErrorRepr),
    }

    pub fn serialize<S: Serializer>(
        r: &std::result::Result<Fit, Error>,
        s: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        match r {
            Ok(f) => Ref::Ok(f),
            Err(e) => Ref::Err(e.into()),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> std::result::Result<std::result::Result<Fit, Error>, D::Error> {
        Ok(match Owned::deserialize(d)? {
            Owned::Ok(f) => Ok(f),
            Owned::Err(e) => Err(e.into()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(e: &Error) -> Error {
        let text = serde_json::to_string(&ErrorRepr::from(e)).unwrap();
        serde_json::from_str::<ErrorRepr>(&text).unwrap().into()
    }

    #[test]
    fn every_error_variant_survives_json() {
        let errors = [
            Error::input("s.toml", Some(3), Some("x"), "NaN is not a finite number"),
            Error::input("s.toml", None, None, "is empty"),
            Error::Io {
                path: "/nonexistent/m.csv".into(),
                source: std::io::Error::from(std::io::ErrorKind::NotFound),
            },
            Error::Io {
                path: "m.csv".into(),
                source: std::io::Error::new(std::io::ErrorKind::WouldBlock, "busy"),
            },
            Error::NotObservable {
                reason: "singular".into(),
                condition_number: Some(f64::INFINITY),
            },
            Error::NotObservable {
                reason: "ill-conditioned".into(),
                condition_number: Some(3.164e14),
            },
            Error::NotObservable {
                reason: "no scan".into(),
                condition_number: None,
            },
            Error::InvalidParameter {
                name: "epsilon_rad".into(),
                message: "must be > 0".into(),
            },
        ];
        for e in &errors {
            let back = round_trip(e);
            assert_eq!(back.to_string(), e.to_string());
            assert_eq!(back.is_input_error(), e.is_input_error());
            assert_eq!(
                std::mem::discriminant(&back),
                std::mem::discriminant(e),
                "{e}"
            );
        }
        match round_trip(&errors[4]) {
            Error::NotObservable {
                condition_number: Some(c),
                ..
            } => assert_eq!(c, f64::INFINITY),
            other => panic!("{other:?}"),
        }
        for v in [f64::NAN, f64::NEG_INFINITY, -0.0, 1e-300] {
            let r: f64 = Real::from(v).into();
            assert_eq!(r.to_bits(), v.to_bits());
        }
    }
}

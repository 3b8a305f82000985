//! The checks of one field, shared by every source of tables: a CSV file (each cell a
//! text) and in-memory columns (cells of text, real numbers or integers). Each check turns a
//! [`Cell`] into a value or into the message that follows the field's name
//! (`"abc" is not a number`); the source adds the location (`file:line` or `table row N`).
//!
//! A cell that is not text is checked as the text passreg would write for it (the shortest
//! decimal that reads back as the same `f64`), so that a value gives the same message
//! whether it comes from a file or from a column: the real number `2.5` in a `scan` column
//! is `"2.5" is not an integer`, NaN in `azimuth_deg` is `"NaN" is not a finite number`.

use std::borrow::Cow;

use super::{MAX_ABS_ANGLE_DEG, MAX_ABS_POSITION, MAX_SIGMA_DEG, MIN_SIGMA_DEG};

/// One cell of a table row. An empty text is an empty (missing) cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Cell<'a> {
    /// Text: a CSV field without its surrounding blanks and quotes, a string of a column
    /// as it is.
    Text(&'a str),
    /// A real number of a column.
    Float(f64),
    /// An integer of a column.
    Int(i64),
}

/// The result of a check: the value, or the message after the field's name.
pub(crate) type Checked<T> = std::result::Result<T, String>;

/// The limits of a real-valued field: `|v| ≤ max_abs`, and why.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Limit {
    /// Largest accepted magnitude.
    pub max_abs: f64,
    /// Why values beyond it are refused (ends the message).
    pub why: &'static str,
}

/// Positions `x`, `y` of sensors and trajectories.
pub(crate) const POSITION: Limit = Limit {
    max_abs: MAX_ABS_POSITION,
    why: "a coordinate this large leaves no precision for the geometry",
};

/// Latitudes `lat`, degrees.
pub(crate) const LATITUDE: Limit = Limit {
    max_abs: 90.0,
    why: "a latitude lies within ±90°",
};

/// Longitudes `lon`, degrees.
pub(crate) const LONGITUDE: Limit = Limit {
    max_abs: 540.0,
    why: "a longitude lies within ±180° (±540° accepted, wrapped)",
};

/// Heights `alt_m` above the ellipsoid, metres.
pub(crate) const ALTITUDE: Limit = Limit {
    max_abs: 1.0e8,
    why: "a height this large is not near the Earth",
};

/// Clock offsets `clock_offset_s`, seconds.
pub(crate) const CLOCK_OFFSET: Limit = Limit {
    max_abs: 1.0e6,
    why: "a clock this far off (more than 11 days) is not an offset of one data set",
};

/// Angles in degrees: `azimuth_deg`, `bias_deg`.
pub(crate) const ANGLE: Limit = Limit {
    max_abs: MAX_ABS_ANGLE_DEG,
    why: "an angle this large in degrees has lost its fractional precision",
};

/// The text of a real number as passreg writes it: the shortest decimal that reads back
/// as the same `f64`, in exponent form for very large or very small magnitudes.
pub(crate) fn real_text(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl<'a> Cell<'a> {
    /// True for an empty (missing) cell.
    #[inline]
    pub fn is_empty(&self) -> bool {
        matches!(self, Cell::Text(""))
    }

    /// The cell as it would be written in a file (for messages and for text fields).
    pub fn shown(&self) -> Cow<'a, str> {
        match *self {
            Cell::Text(s) => Cow::Borrowed(s),
            Cell::Float(v) => Cow::Owned(real_text(v)),
            Cell::Int(i) => Cow::Owned(i.to_string()),
        }
    }
}

/// A text field: empty is an error.
#[inline]
pub(crate) fn text(cell: Cell<'_>) -> Checked<&str> {
    match cell {
        Cell::Text("") => Err("is empty".into()),
        Cell::Text(s) => Ok(s),
        // Sources give text fields as text (columns of numbers are converted first).
        other => Err(format!(
            "{} is a number where text is expected",
            other.shown()
        )),
    }
}

/// A sensor id: non-empty and not blank.
pub(crate) fn sensor_id(cell: Cell<'_>) -> Checked<&str> {
    let name = text(cell)?;
    if name.trim().is_empty() {
        return Err("is blank".into());
    }
    Ok(name)
}

/// A finite real number of the field `name` with `|v| ≤ limit.max_abs`.
#[inline]
pub(crate) fn number(cell: Cell<'_>, name: &str, limit: Limit) -> Checked<f64> {
    let v = finite(cell)?;
    if v.abs() <= limit.max_abs {
        return Ok(v);
    }
    Err(format!(
        "{} is out of range: |{name}| must be at most {:e} ({})",
        cell.shown(),
        limit.max_abs,
        limit.why
    ))
}

/// An optional real number: an empty cell is `None`.
pub(crate) fn optional_number(cell: Cell<'_>, name: &str, limit: Limit) -> Checked<Option<f64>> {
    if cell.is_empty() {
        return Ok(None);
    }
    number(cell, name, limit).map(Some)
}

/// A finite real number.
#[inline]
fn finite(cell: Cell<'_>) -> Checked<f64> {
    let v = match cell {
        Cell::Text("") => return Err("is empty".into()),
        Cell::Text(s) => s
            .parse::<f64>()
            .map_err(|_| format!("\"{s}\" is not a number"))?,
        Cell::Float(v) => v,
        // Exact up to 2^53, beyond every limit of the fields.
        Cell::Int(i) => i as f64,
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("\"{}\" is not a finite number", cell.shown()))
    }
}

/// `sigma_deg`: finite, greater than 0, within [`MIN_SIGMA_DEG`, `MAX_SIGMA_DEG`].
pub(crate) fn sigma_deg(cell: Cell<'_>) -> Checked<f64> {
    let s = finite(cell)?;
    let raw = cell.shown();
    if s <= 0.0 {
        return Err(format!("{raw} must be greater than 0"));
    }
    if s < MIN_SIGMA_DEG {
        return Err(format!(
            "{raw} is too small: it must be at least {MIN_SIGMA_DEG:e} (its inverse square would overflow the weights)"
        ));
    }
    if s > MAX_SIGMA_DEG {
        return Err(format!(
            "{raw} is too large: it must be at most {MAX_SIGMA_DEG} (a wider azimuth noise carries no information)"
        ));
    }
    Ok(s)
}

/// An optional bias prior standard deviation in degrees (`bias_prior_std_deg`, math.md
/// §15): empty is `None`, else a finite number > 0 and at most [`MAX_ABS_ANGLE_DEG`].
pub(crate) fn prior_std_deg(cell: Cell<'_>) -> Checked<Option<f64>> {
    let Some(s) = optional_number(cell, "bias_prior_std_deg", ANGLE)? else {
        return Ok(None);
    };
    if s <= 0.0 {
        return Err(format!("{} must be greater than 0", cell.shown()));
    }
    Ok(Some(s))
}

/// An integer (`scan`). A real number of a column is accepted when it is an integer within
/// the range of `i64` (a column of integers with a missing value is often stored as reals);
/// anything else gets the message of its text.
#[inline]
pub(crate) fn integer(cell: Cell<'_>) -> Checked<i64> {
    match cell {
        Cell::Int(i) => Ok(i),
        // -2^63 ≤ v < 2^63: an integer there converts without rounding.
        Cell::Float(v) if v.fract() == 0.0 && (MIN_I64..-MIN_I64).contains(&v) => Ok(v as i64),
        Cell::Float(_) => integer_text(&cell.shown()),
        Cell::Text("") => Err("is empty".into()),
        Cell::Text(s) => integer_text(s),
    }
}

/// -2^63, exact.
const MIN_I64: f64 = i64::MIN as f64;

/// An integer written as text: digits with an optional sign.
#[inline]
fn integer_text(s: &str) -> Checked<i64> {
    s.parse::<i64>().map_err(|_| {
        let why = match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v.fract() == 0.0 && v.abs() >= 9.2e18 => {
                "is out of range for an integer (at most 9223372036854775807 in size)"
            }
            Ok(v) if v.is_finite() && v.fract() == 0.0 => {
                "is not an integer: write it with digits only"
            }
            _ => "is not an integer",
        };
        format!("\"{s}\" {why}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_of_every_kind_give_the_messages_of_their_text() {
        for (cell, text) in [
            (Cell::Float(f64::NAN), "NaN"),
            (Cell::Float(f64::INFINITY), "inf"),
            (Cell::Float(-2.5), "-2.5"),
            (Cell::Float(1e13), "10000000000000"),
            (Cell::Float(1e20), "1e20"),
            (Cell::Float(2.0), "2"),
            (Cell::Int(-7), "-7"),
            (Cell::Int(i64::MAX), "9223372036854775807"),
        ] {
            let t = Cell::Text(text);
            assert_eq!(cell.shown(), text);
            for limit in [POSITION, ANGLE] {
                assert_eq!(number(cell, "x", limit), number(t, "x", limit), "{text}");
            }
            assert_eq!(sigma_deg(cell), sigma_deg(t), "{text}");
            if !matches!(cell, Cell::Float(v) if v == 2.0) {
                assert_eq!(integer(cell), integer(t), "{text}");
            }
        }
        // The real 2 is the integer 2; the text "2.0" asks for digits.
        assert_eq!(integer(Cell::Float(2.0)), Ok(2));
        assert_eq!(
            integer(Cell::Text("2.0")),
            Err("\"2.0\" is not an integer: write it with digits only".into())
        );
        assert_eq!(integer(Cell::Float(MIN_I64)), Ok(i64::MIN));
        assert_eq!(
            integer(Cell::Float(-MIN_I64)),
            Err("\"9.223372036854776e18\" is out of range for an integer (at most 9223372036854775807 in size)".into())
        );
        assert_eq!(
            number(Cell::Float(f64::NAN), "azimuth_deg", ANGLE),
            Err("\"NaN\" is not a finite number".into())
        );
        assert_eq!(text(Cell::Text("")), Err("is empty".into()));
        assert_eq!(sensor_id(Cell::Text("\u{3000}")), Err("is blank".into()));
        assert_eq!(optional_number(Cell::Text(""), "bias_deg", ANGLE), Ok(None));
        assert!(text(Cell::Int(3)).is_err());
    }
}

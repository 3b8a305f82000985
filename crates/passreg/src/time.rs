//! Time values of timestamped measurements and trajectories (math.md §11): seconds as a
//! real number or ISO 8601 UTC, kept exactly as integer nanoseconds since the Unix epoch.
//!
//! An epoch-sized time such as `1765000000.125` has only about 7 significant digits left
//! below the second in an `f64` (its spacing is 2.4e-7 s), and differences of two such
//! values carry that rounding. [`Timestamp`] parses the decimal text exactly into
//! nanoseconds, and [`TimeAxis`] turns timestamps into `f64` seconds relative to a
//! per-file reference epoch, so that differences are exact to the nanosecond.
//!
//! ISO 8601 is parsed by [`jiff`] (a well-kept date-time crate): `2026-12-15T10:00:00.125Z`,
//! also with an explicit offset (`+00:00`, `+01:00`: converted to UTC). A time without a
//! zone is rejected (it would be local time, which passreg cannot know).

use std::fmt;

/// Nanoseconds per second.
const NANOS: i64 = 1_000_000_000;

/// A point in time: integer nanoseconds since 1970-01-01T00:00:00Z (about ±292 years).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Default,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Timestamp(pub i64);

/// How a time was written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeFormat {
    /// Seconds as a real number (`1765000000.125`).
    #[default]
    Seconds,
    /// ISO 8601 UTC (`2026-12-15T10:00:00.125Z`).
    Iso,
}

impl std::str::FromStr for TimeFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "seconds" => Ok(TimeFormat::Seconds),
            "iso" => Ok(TimeFormat::Iso),
            other => Err(format!(
                "unknown time format \"{other}\" (expected seconds or iso)"
            )),
        }
    }
}

impl Timestamp {
    /// Parses seconds (`-12.5`, `1765000000.125`, `1.765e9`) or ISO 8601 with a zone
    /// (`2026-12-15T10:00:00.125Z`). Decimal seconds are exact to the nanosecond (digits
    /// beyond the ninth decimal are rounded half away from zero); a number in exponent form
    /// goes through `f64`. The error is a phrase that follows the field name
    /// (`time "x" is not …`).
    pub fn parse(text: &str) -> Result<(Timestamp, TimeFormat), String> {
        let s = text.trim();
        if s.is_empty() {
            return Err("is empty".into());
        }
        if let Some(t) = parse_decimal_seconds(s) {
            return Ok((t, TimeFormat::Seconds));
        }
        if s.bytes()
            .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
        {
            return match s.parse::<f64>() {
                Ok(v) => Timestamp::from_seconds(v)
                    .map(|t| (t, TimeFormat::Seconds))
                    .ok_or_else(|| format!("\"{s}\" is out of range")),
                Err(_) => Err(format!("\"{s}\" is not a number of seconds")),
            };
        }
        match s.parse::<jiff::Timestamp>() {
            Ok(ts) => {
                let ns = ts.as_nanosecond();
                i64::try_from(ns)
                    .map(|ns| (Timestamp(ns), TimeFormat::Iso))
                    .map_err(|_| format!("\"{s}\" is out of range"))
            }
            Err(e) => Err(format!(
                "\"{s}\" is not a time (seconds, or ISO 8601 UTC such as \
                 2026-12-15T10:00:00.125Z): {e}"
            )),
        }
    }

    /// The timestamp of `seconds` (rounded to the nanosecond); `None` when not finite or out
    /// of range.
    pub fn from_seconds(seconds: f64) -> Option<Timestamp> {
        let ns = (seconds * NANOS as f64).round();
        (ns.is_finite() && ns.abs() < 9.2e18).then_some(Timestamp(ns as i64))
    }

    /// Seconds since the Unix epoch as `f64` (rounded; use [`TimeAxis`] for differences).
    pub fn as_seconds(self) -> f64 {
        self.0 as f64 / NANOS as f64
    }

    /// `self − earlier` in seconds, exact to the nanosecond before the final rounding.
    pub fn seconds_since(self, earlier: Timestamp) -> f64 {
        (self.0 - earlier.0) as f64 / NANOS as f64
    }

    /// The text of this time in `format`: seconds with as many decimals as needed (at most
    /// nine), or ISO 8601 UTC with a `Z`.
    pub fn format(self, format: TimeFormat) -> String {
        match format {
            TimeFormat::Seconds => {
                let (s, ns) = (self.0.div_euclid(NANOS), self.0.rem_euclid(NANOS));
                if ns == 0 {
                    format!("{s}")
                } else if s < 0 && ns > 0 {
                    // −0.25 s is s = −1, ns = 750 000 000.
                    let (s, ns) = (s + 1, NANOS - ns);
                    let frac = format!("{ns:09}");
                    let frac = frac.trim_end_matches('0');
                    if s == 0 {
                        format!("-0.{frac}")
                    } else {
                        format!("{s}.{frac}")
                    }
                } else {
                    let frac = format!("{ns:09}");
                    format!("{s}.{}", frac.trim_end_matches('0'))
                }
            }
            TimeFormat::Iso => match jiff::Timestamp::from_nanosecond(self.0 as i128) {
                Ok(ts) => format!("{ts}"),
                Err(_) => format!("{}", self.as_seconds()),
            },
        }
    }
}

impl fmt::Display for Timestamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.format(TimeFormat::Seconds))
    }
}

/// Exact decimal seconds: `[+-]digits[.digits]`, at most 18 integer digits.
fn parse_decimal_seconds(s: &str) -> Option<Timestamp> {
    let (neg, body) = match s.as_bytes()[0] {
        b'-' => (true, &s[1..]),
        b'+' => (false, &s[1..]),
        _ => (false, s),
    };
    let (int, frac) = match body.split_once('.') {
        Some((i, f)) => (i, f),
        None => (body, ""),
    };
    if (int.is_empty() && frac.is_empty())
        || !int.bytes().all(|b| b.is_ascii_digit())
        || !frac.bytes().all(|b| b.is_ascii_digit())
        || int.len() > 10
    {
        return None;
    }
    let whole: i64 = if int.is_empty() { 0 } else { int.parse().ok()? };
    let mut ns: i64 = 0;
    for (k, b) in frac.bytes().take(9).enumerate() {
        ns += (b - b'0') as i64 * 10i64.pow(8 - k as u32);
    }
    if frac.len() > 9 && frac.as_bytes()[9] >= b'5' {
        ns += 1;
    }
    let total = whole.checked_mul(NANOS)?.checked_add(ns)?;
    Some(Timestamp(if neg { -total } else { total }))
}

/// Seconds relative to a reference epoch: `t − epoch` as `f64`, exact to the nanosecond for
/// spans up to 104 days (2⁵³ ns) and rounded to 16 digits beyond.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct TimeAxis {
    /// The reference epoch (passreg takes the earliest time of a file).
    pub epoch: Timestamp,
    /// How the file wrote its times (reports write them back the same way).
    pub format: TimeFormat,
}

impl TimeAxis {
    /// Seconds of `t` since the epoch.
    pub fn seconds(&self, t: Timestamp) -> f64 {
        t.seconds_since(self.epoch)
    }

    /// The timestamp `seconds` after the epoch (rounded to the nanosecond).
    pub fn timestamp(&self, seconds: f64) -> Timestamp {
        Timestamp(self.epoch.0 + (seconds * NANOS as f64).round() as i64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_seconds_are_exact_at_epoch_size() {
        let (a, f) = Timestamp::parse("1765000000.125").unwrap();
        assert_eq!(f, TimeFormat::Seconds);
        assert_eq!(a.0, 1_765_000_000_125_000_000);
        let (b, _) = Timestamp::parse("1765000000.126").unwrap();
        assert_eq!(b.seconds_since(a), 0.001);
        // Through f64 the difference would carry the rounding of the epoch-sized value.
        assert_ne!(1765000000.126f64 - 1765000000.125f64, 0.001);
        assert_eq!(Timestamp::parse("-0.5").unwrap().0.0, -500_000_000);
        assert_eq!(Timestamp::parse("+3").unwrap().0.0, 3 * NANOS);
        assert_eq!(Timestamp::parse(".25").unwrap().0.0, 250_000_000);
        assert_eq!(Timestamp::parse("0.0000000015").unwrap().0.0, 2);
        assert_eq!(
            Timestamp::parse("1.7e9").unwrap().0.0,
            1_700_000_000 * NANOS
        );
    }

    #[test]
    fn iso_utc_and_offsets() {
        let (t, f) = Timestamp::parse("2026-12-15T10:00:00.125Z").unwrap();
        assert_eq!(f, TimeFormat::Iso);
        let (s, _) = Timestamp::parse("2026-12-15T11:00:00.125+01:00").unwrap();
        assert_eq!(t, s);
        let (u, _) = Timestamp::parse("2026-12-15T10:00:01Z").unwrap();
        assert_eq!(u.seconds_since(t), 0.875);
        assert_eq!(t.format(TimeFormat::Iso), "2026-12-15T10:00:00.125Z");
        assert_eq!(
            Timestamp::parse(&t.format(TimeFormat::Seconds)).unwrap().0,
            t
        );
    }

    #[test]
    fn bad_times_are_errors() {
        for bad in [
            "",
            "abc",
            "1.2.3",
            "2026-12-15T10:00:00",
            "12:00",
            "nan",
            "1e400",
        ] {
            assert!(Timestamp::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn seconds_round_trip() {
        for ns in [
            0i64,
            1,
            -1,
            250_000_000,
            -250_000_000,
            -1_250_000_000,
            1_765_000_000_125_000_000,
        ] {
            let t = Timestamp(ns);
            assert_eq!(
                Timestamp::parse(&t.format(TimeFormat::Seconds)).unwrap().0,
                t,
                "{ns}"
            );
        }
        assert_eq!(Timestamp(-250_000_000).format(TimeFormat::Seconds), "-0.25");
        assert_eq!(
            Timestamp(-1_250_000_000).format(TimeFormat::Seconds),
            "-1.25"
        );
        let axis = TimeAxis {
            epoch: Timestamp(1_765_000_000 * NANOS),
            format: TimeFormat::Seconds,
        };
        assert_eq!(
            axis.seconds(Timestamp(1_765_000_000 * NANOS + 1_000_000)),
            0.001
        );
        assert_eq!(
            axis.timestamp(0.001),
            Timestamp(1_765_000_000 * NANOS + 1_000_000)
        );
    }
}

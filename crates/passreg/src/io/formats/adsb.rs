//! readsb / dump1090 `aircraft.json` snapshots, as known tracks: each aircraft (its ICAO
//! `hex` address) is a target whose positions are known.
//!
//! The fields are readsb's `README-json.md` (and dump1090's `README-json.md`): the file is
//! an object with `now` (the snapshot's time, seconds since the Unix epoch) and `aircraft`,
//! a list of objects with `hex`, and, when a position is known, `lat`, `lon` and
//! `seen_pos` (seconds since the position was last updated). A position is taken at
//! `now − seen_pos`. Aircraft without a position are skipped and counted (`no_position`);
//! the same position of one aircraft in several snapshots (the same `now − seen_pos`) is
//! read once and the repeats are counted (`repeated`).

use std::collections::HashSet;

use serde_json::Value;

use super::{Format, ImportOptions, Imported, KnownRow};
use crate::error::{Error, Result};
use crate::time::Timestamp;

/// Parses `aircraft.json` snapshots (see the module's documentation).
pub fn parse(files: &[(&str, &[u8])], _options: &ImportOptions) -> Result<Imported> {
    let mut out = Imported::new(Format::Adsb);
    let mut seen: HashSet<(String, Timestamp)> = HashSet::new();
    for &(name, bytes) in files {
        let v: Value = serde_json::from_slice(bytes).map_err(|e| {
            Error::input(
                name,
                Some(e.line() as u64),
                None,
                format!("is not JSON: {e}"),
            )
        })?;
        let now = v
            .get("now")
            .and_then(Value::as_f64)
            .filter(|t| t.is_finite())
            .ok_or_else(|| {
                Error::input(
                    name,
                    None,
                    Some("now"),
                    "is missing or not a number of seconds",
                )
            })?;
        let list = v.get("aircraft").and_then(Value::as_array).ok_or_else(|| {
            Error::input(name, None, Some("aircraft"), "is missing or not a list")
        })?;
        for (k, a) in list.iter().enumerate() {
            out.counts.read += 1;
            let place = format!("{name}: aircraft {}", k + 1);
            let err = |field: &str, m: String| Error::input(&place, None, Some(field), m);
            let hex = a
                .get("hex")
                .and_then(Value::as_str)
                .map(str::trim)
                .filter(|h| !h.is_empty())
                .ok_or_else(|| err("hex", "is missing or not a text".into()))
                .and_then(|h| super::plain(h).map_err(|m| err("hex", m)))?;
            let (lat, lon) = match (a.get("lat"), a.get("lon")) {
                (None, None) => {
                    out.counts.skip("no_position");
                    continue;
                }
                (la, lo) => (
                    number(la, 90.0).map_err(|m| err("lat", m))?,
                    number(lo, 180.0).map_err(|m| err("lon", m))?,
                ),
            };
            let seen_pos = match a.get("seen_pos") {
                None => 0.0,
                s => number(s, 1e9).map_err(|m| err("seen_pos", m))?,
            };
            if seen_pos < 0.0 {
                return Err(err("seen_pos", format!("{seen_pos} must be ≥ 0 (seconds)")));
            }
            let at = exact(now)
                .zip(exact(seen_pos))
                .and_then(|(n, s)| n.0.checked_sub(s.0))
                .map(Timestamp)
                .ok_or_else(|| err("seen_pos", "gives a time out of range".into()))?;
            if !seen.insert((hex.to_owned(), at)) {
                out.counts.skip("repeated");
                continue;
            }
            out.known.push(KnownRow {
                target: hex.to_owned(),
                time: at,
                lat,
                lon,
            });
        }
    }
    out.counts.used = out.known.len() as u64;
    out.assumed.push(
        "a position is taken at now − seen_pos (seen_pos 0 when absent); now is UTC seconds".into(),
    );
    out.assumed
        .push("each aircraft (hex) is a target whose positions are known".into());
    out.unused_fields = [
        "flight, squawk, category (identity, not positions)",
        "alt_baro, alt_geom, gs, track, baro_rate (heights and motion: the known positions \
         are on the ground plane)",
        "messages, seen, rssi (reception statistics)",
    ]
    .map(String::from)
    .to_vec();
    Ok(out)
}

/// The time of a number of seconds as JSON wrote it: its shortest decimal (which is the
/// text written, for up to 17 digits), read exactly to the nanosecond, so that
/// `now − seen_pos` has no rounding of an epoch-sized `f64`.
fn exact(seconds: f64) -> Option<Timestamp> {
    Timestamp::parse(&format!("{seconds}")).ok().map(|(t, _)| t)
}

/// A finite JSON number within ±`max`.
fn number(v: Option<&Value>, max: f64) -> std::result::Result<f64, String> {
    match v {
        None => Err("is missing".into()),
        Some(v) => match v.as_f64() {
            Some(x) if x.is_finite() && x.abs() <= max => Ok(x),
            Some(x) => Err(format!("{x} is out of range (at most {max} in size)")),
            None => Err(format!("{v} is not a number")),
        },
    }
}

//! The KrakenSDR DOA software's other two outputs: its XML (`doa.xml`, Kerberos-style) and
//! the JSON it posts to its app server. The fields are those of `wr_xml` and `wr_json` of
//! `_sdr/_signal_processing/kraken_sdr_signal_processor.py` in krakenrf/krakensdr_doa:
//!
//! - XML: `<DATA>` with `STATION_ID`, `TIME` (epoch ms), `FREQUENCY` (MHz), `LOCATION`
//!   (`LATITUDE`, `LONGITUDE`, `HEADING`), `DOA`, `PWR`, `CONF`; a file may hold one `DATA`
//!   element or several under any root.
//! - JSON: `tStamp` (epoch ms), `latitude`, `longitude`, `gpsBearing` (the heading),
//!   `radioBearing` (the DOA), `conf`, `power`, `freq` (Hz), `antType`, `latency`,
//!   `doaArray`; numbers may be strings. A file holds one object, a list of them, or one
//!   object per line. The post names no station: `station_id` is read when present, else
//!   the station is named after the file.
//!
//! Their DOA is the raw counter-clockwise θ (the CSV writes `360 − θ`): the relative
//! bearing, clockwise, is `360 − θ`. `PWR`, `CONF`, `power`, `conf`, `latency` and
//! `doaArray` are not used.

use serde_json::Value;

use super::krakensdr::{DEGREES_360, Line};
use crate::error::{Error, Result};
use crate::io::field::{self, Cell, LATITUDE, LONGITUDE, Limit};
use crate::time::Timestamp;

/// A value without line breaks or other control characters (messages are one line).
fn one_line(s: &str) -> std::result::Result<&str, String> {
    if s.chars().any(char::is_control) {
        Err(format!(
            "{s:?} contains a line break or a control character"
        ))
    } else {
        Ok(s)
    }
}

/// The clockwise relative bearing of a raw counter-clockwise θ, in (0°, 360°].
fn relative(theta: f64) -> f64 {
    360.0 - theta
}

fn milliseconds(ms: f64) -> Option<Timestamp> {
    (ms.is_finite() && ms.fract() == 0.0 && ms.abs() < 9e15)
        .then_some(ms as i64)?
        .checked_mul(1_000_000)
        .map(Timestamp)
}

/// Reads the `DATA` elements of a `doa.xml` text, calling `take` with each.
pub(super) fn xml(name: &str, text: &str, take: &mut dyn FnMut(Line<'_>)) -> Result<()> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        Error::input(
            name,
            Some(e.pos().row as u64),
            None,
            format!("is not KrakenSDR XML: {e}"),
        )
    })?;
    let mut found = false;
    for data in doc.descendants().filter(|n| n.has_tag_name("DATA")) {
        found = true;
        let line = doc.text_pos_at(data.range().start).row as u64;
        let err = |f: &str, m: String| Error::input(name, Some(line), Some(f), m);
        let get = |tag: &str| -> Result<&str> {
            data.descendants()
                .find(|n| n.has_tag_name(tag))
                .and_then(|n| n.text())
                .map(str::trim)
                .ok_or_else(|| err(tag, "is missing".into()))
                .and_then(|t| one_line(t).map_err(|m| err(tag, m)))
        };
        let num = |tag: &str, limit: Limit| -> Result<f64> {
            field::number(Cell::Text(get(tag)?), tag, limit).map_err(|m| err(tag, m))
        };
        let ms = num("TIME", ANY)?;
        let time =
            milliseconds(ms).ok_or_else(|| err("TIME", format!("{ms} is not milliseconds")))?;
        let theta = num("DOA", DEGREES_360)?;
        if theta < 0.0 {
            return Err(err("DOA", format!("{theta} must be within 0–360°")));
        }
        let mhz = num("FREQUENCY", ANY)?;
        if mhz <= 0.0 {
            return Err(err("FREQUENCY", format!("{mhz} must be > 0 (MHz)")));
        }
        let heading = num("HEADING", DEGREES_360)?;
        let station =
            field::sensor_id(Cell::Text(get("STATION_ID")?)).map_err(|m| err("STATION_ID", m))?;
        take(Line {
            time,
            bearing: relative(theta),
            frequency: (mhz * 1e6).round(),
            array: "",
            station,
            lat: num("LATITUDE", LATITUDE)?,
            lon: num("LONGITUDE", LONGITUDE)?,
            heading,
            compass: heading,
        });
    }
    if !found {
        return Err(Error::input(
            name,
            None,
            Some("DATA"),
            "element is missing: not KrakenSDR XML",
        ));
    }
    Ok(())
}

const ANY: Limit = Limit {
    max_abs: 1e300,
    why: "a finite number",
};

/// Reads the JSON posts of a text (one object, a list, or one object per line), calling
/// `take` with each.
pub(super) fn json(name: &str, text: &str, take: &mut dyn FnMut(Line<'_>)) -> Result<()> {
    let whole: std::result::Result<Value, _> = serde_json::from_str(text);
    let objects: Vec<(Option<u64>, Value)> = match whole {
        Ok(Value::Array(list)) => list.into_iter().map(|v| (None, v)).collect(),
        Ok(v) => vec![(None, v)],
        Err(_) => {
            let mut out = Vec::new();
            for (k, l) in text.lines().enumerate() {
                if l.trim().is_empty() {
                    continue;
                }
                let v: Value = serde_json::from_str(l).map_err(|e| {
                    Error::input(name, Some(k as u64 + 1), None, format!("is not JSON: {e}"))
                })?;
                out.push((Some(k as u64 + 1), v));
            }
            out
        }
    };
    let stem = std::path::Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.to_owned());
    for (k, (line, v)) in objects.iter().enumerate() {
        let place = if line.is_none() && objects.len() > 1 {
            format!("{name}: object {}", k + 1)
        } else {
            name.to_owned()
        };
        let at = *line;
        let err = |f: &str, m: String| Error::input(&place, at, Some(f), m);
        let num = |key: &str, limit: Limit| -> Result<f64> {
            let cell = match v.get(key) {
                Some(Value::String(s)) => Cell::Text(one_line(s.trim()).map_err(|m| err(key, m))?),
                Some(Value::Number(n)) => Cell::Float(n.as_f64().unwrap_or(f64::NAN)),
                Some(other) => return Err(err(key, format!("{other} is not a number"))),
                None => return Err(err(key, "is missing".into())),
            };
            field::number(cell, key, limit).map_err(|m| err(key, m))
        };
        let ms = num("tStamp", ANY)?;
        let time =
            milliseconds(ms).ok_or_else(|| err("tStamp", format!("{ms} is not milliseconds")))?;
        let theta = num("radioBearing", DEGREES_360)?;
        if theta < 0.0 {
            return Err(err(
                "radioBearing",
                format!("{theta} must be within 0–360°"),
            ));
        }
        let freq = num("freq", ANY)?;
        if freq <= 0.0 {
            return Err(err("freq", format!("{freq} must be > 0 (Hz)")));
        }
        let heading = num("gpsBearing", DEGREES_360)?;
        let station = match v.get("station_id") {
            Some(Value::String(s)) if !s.trim().is_empty() => {
                one_line(s.trim()).map_err(|m| err("station_id", m))?
            }
            _ => stem.as_str(),
        };
        take(Line {
            time,
            bearing: relative(theta),
            frequency: freq,
            array: v.get("antType").and_then(Value::as_str).unwrap_or(""),
            station,
            lat: num("latitude", LATITUDE)?,
            lon: num("longitude", LONGITUDE)?,
            heading,
            compass: heading,
        });
    }
    Ok(())
}

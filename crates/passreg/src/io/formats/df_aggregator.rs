//! df-aggregator's SQLite database: the table `lobs`, one line of bearing per row.
//!
//! The schema is df-aggregator's own (`_SCHEMA_DDL` of `database.py` in
//! ckoval7/df-aggregator): `lobs(id INTEGER PRIMARY KEY AUTOINCREMENT, time INTEGER,
//! station_id TEXT, latitude REAL, longitude REAL, confidence INTEGER, power REAL,
//! frequency REAL, lob REAL)`; `power` and `frequency` were added later (its
//! `_LOBS_MIGRATIONS`) and `id` may be absent in older databases, so passreg reads the
//! `rowid` and needs only `time` (ms), `station_id`, `latitude`, `longitude`, `lob`.
//!
//! `lob` is already absolute, clockwise from true north: df-aggregator made it from each
//! receiver's reported bearing and heading by its own per-receiver rule, so passreg adds no
//! heading to it (`azimuth_deg`). Rows whose latitude and longitude are both 0 (a receiver
//! without a GPS fix) are skipped and counted, as for KrakenSDR, unless `--station` gives
//! the station's fixed position. Errors name the file, the `lobs` row id and the column.

use std::collections::BTreeSet;
use std::path::Path;

use rusqlite::types::ValueRef;

use super::{Bearing, Format, ImportOptions, Imported, MeasurementRow};
use crate::error::{Error, Result};
use crate::io::MAX_ABS_ANGLE_DEG;
use crate::time::Timestamp;

/// The columns passreg needs.
pub const REQUIRED: [&str; 5] = ["time", "station_id", "latitude", "longitude", "lob"];

/// Reads df-aggregator databases (see the module's documentation).
pub fn read(files: &[&Path], options: &ImportOptions) -> Result<Imported> {
    let mut out = Imported::new(Format::DfAggregator);
    let mut seen: Vec<String> = Vec::new();
    let mut frequencies: BTreeSet<u64> = BTreeSet::new();
    let mut rows: Vec<(MeasurementRow, Option<f64>)> = Vec::new();
    for path in files {
        read_one(
            path,
            options,
            &mut out,
            &mut seen,
            &mut frequencies,
            &mut rows,
        )?;
    }
    super::check_station_options(&seen, options)?;
    if frequencies.len() > 1 && options.frequency_hz.is_none() {
        let list: Vec<String> = frequencies
            .iter()
            .map(|&b| format!("{}", f64::from_bits(b)))
            .collect();
        return Err(Error::input(
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            None,
            Some("frequency"),
            format!(
                "has {} frequencies ({}): one frequency per run, choose it with --frequency HZ",
                list.len(),
                list.join(", ")
            ),
        ));
    }
    for (mut r, f) in rows {
        r.target = options.target.clone().or_else(|| f.map(|f| format!("{f}")));
        out.measurements.push(r);
    }
    out.counts.used = out.measurements.len() as u64;
    out.stations = super::stations_of(&out.measurements, options);
    out.assumed.push(
        "lob is absolute, clockwise from true north (df-aggregator applied each receiver's \
         heading): no heading is added"
            .into(),
    );
    out.assumed
        .push("times are epoch milliseconds (UTC), written as seconds".into());
    for (id, (lat, lon)) in &options.stations {
        out.assumed.push(format!(
            "station {id} is fixed at {lat}, {lon} (--station): its rows' own positions are \
             not used"
        ));
    }
    out.unused_fields = [
        "id (the row id names rows in messages)",
        "confidence (a quality figure in the receiver's own units, not a noise)",
        "power (not a bearing)",
    ]
    .map(String::from)
    .to_vec();
    Ok(out)
}

fn read_one(
    path: &Path,
    options: &ImportOptions,
    out: &mut Imported,
    seen: &mut Vec<String>,
    frequencies: &mut BTreeSet<u64>,
    rows: &mut Vec<(MeasurementRow, Option<f64>)>,
) -> Result<()> {
    let name = path.display().to_string();
    let db_err = |e: rusqlite::Error| {
        Error::input(
            &name,
            None,
            None,
            format!("is not a df-aggregator database: {e}"),
        )
    };
    if !path.is_file() {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    let conn = rusqlite::Connection::open_with_flags(
        path,
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(db_err)?;
    let mut columns: Vec<String> = Vec::new();
    {
        let mut st = conn
            .prepare("SELECT name FROM pragma_table_info('lobs')")
            .map_err(db_err)?;
        let mut q = st.query([]).map_err(db_err)?;
        while let Some(r) = q.next().map_err(db_err)? {
            columns.push(r.get::<_, String>(0).map_err(db_err)?);
        }
    }
    if columns.is_empty() {
        return Err(Error::input(
            &name,
            None,
            Some("lobs"),
            "table is missing: not a df-aggregator database",
        ));
    }
    for c in REQUIRED {
        if !columns.iter().any(|n| n == c) {
            return Err(Error::input(
                &name,
                None,
                Some(c),
                format!(
                    "column is missing from table lobs (it has {})",
                    columns.join(", ")
                ),
            ));
        }
    }
    let with_freq = columns.iter().any(|n| n == "frequency");
    let sql = format!(
        "SELECT rowid, time, station_id, latitude, longitude, lob{} FROM lobs ORDER BY rowid",
        if with_freq { ", frequency" } else { "" }
    );
    let mut st = conn.prepare(&sql).map_err(db_err)?;
    let mut q = st.query([]).map_err(db_err)?;
    let mut last_id = String::new();
    while let Some(r) = q.next().map_err(db_err)? {
        out.counts.read += 1;
        let rowid: i64 = r.get(0).map_err(db_err)?;
        let err = |field: &str, m: String| {
            Error::input(format!("{name}: lobs row id {rowid}"), None, Some(field), m)
        };
        let ms = match r.get_ref(1).map_err(db_err)? {
            ValueRef::Integer(i) => i,
            ValueRef::Real(v) if v.is_finite() && v.fract() == 0.0 && v.abs() < 9e15 => v as i64,
            other => return Err(err("time", format!("{} is not milliseconds", shown(other)))),
        };
        let time = ms
            .checked_mul(1_000_000)
            .map(Timestamp)
            .ok_or_else(|| err("time", format!("{ms} is out of range (milliseconds)")))?;
        match r.get_ref(2).map_err(db_err)? {
            ValueRef::Text(t) => {
                let t = std::str::from_utf8(t)
                    .map_err(|_| err("station_id", "is not UTF-8 text".into()))?
                    .trim();
                if t.is_empty() {
                    return Err(err("station_id", "is empty".into()));
                }
                super::plain(t).map_err(|m| err("station_id", m))?;
                if t != last_id {
                    last_id = t.to_owned();
                }
            }
            ValueRef::Integer(i) => last_id = i.to_string(),
            other => return Err(err("station_id", format!("{} is not an id", shown(other)))),
        }
        let real = |i: usize, field: &str, max: f64| -> Result<f64> {
            let v = match r.get_ref(i).map_err(db_err)? {
                ValueRef::Real(v) => v,
                ValueRef::Integer(i) => i as f64,
                other => return Err(err(field, format!("{} is not a number", shown(other)))),
            };
            if !(v.is_finite() && v.abs() <= max) {
                return Err(err(
                    field,
                    format!("{v} is out of range: |{field}| ≤ {max}"),
                ));
            }
            Ok(v)
        };
        let lat = real(3, "latitude", 90.0)?;
        let lon = real(4, "longitude", 540.0)?;
        let lob = real(5, "lob", MAX_ABS_ANGLE_DEG)?;
        let freq = if with_freq {
            match r.get_ref(6).map_err(db_err)? {
                ValueRef::Null => None,
                _ => Some(real(6, "frequency", 1e300)?),
            }
        } else {
            None
        };
        if !seen.contains(&last_id) {
            seen.push(last_id.clone());
        }
        if let (Some(want), Some(f)) = (options.frequency_hz, freq)
            && want != f
        {
            out.counts.skip("other_frequency");
            continue;
        }
        let position = match options.stations.get(&last_id) {
            Some(&p) => p,
            None if lat == 0.0 && lon == 0.0 => {
                out.counts.skip("no_gps_fix");
                continue;
            }
            None => (lat, lon),
        };
        if let Some(f) = freq {
            frequencies.insert(f.to_bits());
        }
        rows.push((
            MeasurementRow {
                time,
                sensor: last_id.clone(),
                target: None,
                bearing: Bearing::Absolute { azimuth_deg: lob },
                position,
            },
            freq,
        ));
    }
    Ok(())
}

/// A database value as a message shows it.
fn shown(v: ValueRef<'_>) -> String {
    match v {
        ValueRef::Null => "NULL".into(),
        ValueRef::Integer(i) => i.to_string(),
        ValueRef::Real(r) => format!("{r}"),
        ValueRef::Text(t) => format!("\"{}\"", String::from_utf8_lossy(t)),
        ValueRef::Blob(b) => format!("a blob of {} bytes", b.len()),
    }
}

//! Marine Cadastre AIS CSV (the U.S. Bureau of Ocean Energy Management and NOAA's AIS
//! archive, "AIS Data Dictionary"): one position report per row, with the header
//! `MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName,IMO,CallSign,VesselType,Status,
//! Length,Width,Draft,Cargo,TransceiverClass`. Read as known tracks: ships are targets of
//! opportunity whose positions are known (`target` = MMSI, `time`, `lat`, `lon`).
//!
//! `BaseDateTime` is UTC without a zone (`2023-01-01T00:00:01`): passreg assumes UTC and
//! says so. AIS writes 91 / 181 for a latitude / longitude that is not available: such rows
//! are skipped and counted. A second report of one ship at the same time is skipped and
//! counted (`repeated`).

use std::collections::HashSet;

use super::{Format, ImportOptions, Imported, KnownRow};
use crate::error::Result;
use crate::io::field::LATITUDE;
use crate::io::source::{Kind, Source};
use crate::io::table::{Table, comma_separated};
use crate::time::Timestamp;

/// Parses Marine Cadastre AIS CSV files (see the module's documentation).
pub fn parse(files: &[(&str, &[u8])], _options: &ImportOptions) -> Result<Imported> {
    let mut out = Imported::new(Format::Ais);
    let mut seen: HashSet<(String, Timestamp)> = HashSet::new();
    let mut zone_assumed = false;
    for &(name, bytes) in files {
        let bytes = comma_separated(bytes);
        let mut t = Table::new(&bytes, name)?;
        let mmsi = t.column("MMSI", Kind::Text)?;
        let time = t.column("BaseDateTime", Kind::Text)?;
        let lat = t.column("LAT", Kind::Number)?;
        let lon = t.column("LON", Kind::Number)?;
        while t.next_row()? {
            out.counts.read += 1;
            let id = super::plain(t.sensor_id(mmsi)?)
                .map_err(|m| t.error(Some("MMSI"), m))?
                .to_owned();
            let text = t.text(time)?;
            let has_zone = text.ends_with('Z')
                || text.ends_with("z")
                || text.get(19..).is_some_and(|s| s.contains(['+', '-']));
            let parsed = if has_zone {
                Timestamp::parse(text)
            } else {
                zone_assumed = true;
                Timestamp::parse(&format!("{text}Z"))
            };
            let at = parsed.map_err(|m| t.error(Some("BaseDateTime"), m))?.0;
            let la = t.number(lat, LATITUDE_AIS)?;
            let lo = t.number(lon, LONGITUDE_AIS)?;
            if la == 91.0 || lo == 181.0 {
                out.counts.skip("position_not_available");
                continue;
            }
            if la.abs() > LATITUDE.max_abs {
                return Err(t.error(
                    Some("LAT"),
                    format!("{la} is outside ±90° (91: not available)"),
                ));
            }
            if lo.abs() > 180.0 {
                return Err(t.error(
                    Some("LON"),
                    format!("{lo} is outside ±180° (181: not available)"),
                ));
            }
            if !seen.insert((id.clone(), at)) {
                out.counts.skip("repeated");
                continue;
            }
            out.known.push(KnownRow {
                target: id,
                time: at,
                lat: la,
                lon: lo,
            });
        }
    }
    out.counts.used = out.known.len() as u64;
    if zone_assumed {
        out.assumed
            .push("BaseDateTime has no zone: it is UTC (the archive's own rule)".into());
    }
    out.assumed
        .push("each ship (MMSI) is a target whose positions are known".into());
    out.unused_fields = [
        "SOG, COG, Heading (the known positions are used, not the motion)",
        "VesselName, IMO, CallSign, VesselType, Status, Length, Width, Draft, Cargo, \
         TransceiverClass (not positions)",
    ]
    .map(String::from)
    .to_vec();
    Ok(out)
}

/// AIS latitudes: ±90°, and 91 for "not available".
const LATITUDE_AIS: crate::io::field::Limit = crate::io::field::Limit {
    max_abs: 91.0,
    why: "an AIS latitude lies within ±90° (91: not available)",
};

/// AIS longitudes: ±180°, and 181 for "not available".
const LONGITUDE_AIS: crate::io::field::Limit = crate::io::field::Limit {
    max_abs: 181.0,
    why: "an AIS longitude lies within ±180° (181: not available)",
};

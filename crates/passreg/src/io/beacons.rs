//! The beacon file of `--beacons` (math.md §18): `id`, a position (`x`, `y`, or `lat`,
//! `lon` and optional `alt_m`, the kind of the sensor file), optional standard deviation
//! of the position per axis (`std_m`, metres, for `lat`, `lon`; `std`, the positions'
//! unit, for `x`, `y`; empty or absent: exact).

use std::collections::HashMap;

use super::field::POSITION;
use super::read::positions;
use super::source::{Kind, Source};
use super::table::{Table, comma_separated};
use crate::beacon::Beacon;
use crate::error::Result;
use crate::geometry::Point;
use crate::sensor::Sensor;

/// Parses a beacon file for the field of `sensors` (module docs): lat/lon beacons are
/// placed in the geodetic sensors' frame; the other kind of position, a repeated id or a
/// standard deviation that is not a number > 0 is an error naming the file, the line and
/// the column.
pub fn parse_beacons(bytes: &[u8], file_name: &str, sensors: &[Sensor]) -> Result<Vec<Beacon>> {
    beacons(
        &mut Table::new(&comma_separated(bytes), file_name)?,
        sensors,
    )
}

/// Reads and checks the beacons of any source (see [`parse_beacons`]).
pub(super) fn beacons(t: &mut impl Source, sensors: &[Sensor]) -> Result<Vec<Beacon>> {
    let id = t.column("id", Kind::Text)?;
    let place = positions(t)?;
    let field = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    let frame = place.frame_in(t, Some(field.as_ref()), "beacons")?;
    // The frame's unit is the km (math.md §13): `std_m` is metres.
    let (std_name, scale) = match frame {
        None => ("std", 1.0),
        Some(_) => ("std_m", 1e-3),
    };
    let other = if std_name == "std" { "std_m" } else { "std" };
    if t.optional_column(other, Kind::Number).is_some() {
        return Err(t.header_error(
            other,
            format!(
                "is not the standard deviation of these positions: {std_name} is ({})",
                if std_name == "std" {
                    "in the unit of x, y"
                } else {
                    "in metres, for lat, lon"
                }
            ),
        ));
    }
    let std = t.optional_column(std_name, Kind::Number);
    let mut out: Vec<Beacon> = Vec::new();
    let mut seen: HashMap<String, u64> = HashMap::new();
    while t.next_row()? {
        let name = t.label(id)?.to_owned();
        if name.is_empty() {
            return Err(t.error(
                Some("id"),
                "is empty: a beacon needs the id its bearings name",
            ));
        }
        if let Some(&first) = seen.get(&name) {
            let place = t.origin().place(first);
            return Err(t.error(
                Some("id"),
                format!("\"{name}\" repeats the beacon of {place}"),
            ));
        }
        seen.insert(name.clone(), t.at());
        let (px, py, geo) = place.read(t)?;
        let position = match (geo, &frame) {
            (Some(g), Some(f)) => f.to_local(&g),
            _ => Point::new(px, py),
        };
        let sd = match std {
            Some(c) => t.optional_number(c, POSITION)?,
            None => None,
        };
        if let Some(v) = sd
            && v <= 0.0
        {
            return Err(t.error(
                Some(std_name),
                format!("{v} must be > 0 (leave it empty for an exact position)"),
            ));
        }
        out.push(Beacon {
            id: name,
            position,
            geodetic: geo,
            std: sd.map(|v| v * scale),
        });
    }
    if out.is_empty() {
        let origin = t.origin();
        return Err(origin.error(None, None, format!("has no beacons: {}", origin.no_rows())));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar() -> Vec<Sensor> {
        super::super::parse_sensors(b"id,x,y,sigma_deg\nA,0,0,1\nB,10,0,1\n", "s.csv").unwrap()
    }

    fn geodetic() -> Vec<Sensor> {
        super::super::parse_sensors(b"id,lat,lon,sigma_deg\nA,60,10,1\nB,60.1,10.2,1\n", "s.csv")
            .unwrap()
    }

    fn err(text: &str, s: &[Sensor]) -> String {
        parse_beacons(text.as_bytes(), "b.csv", s)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn beacons_read_planar_and_geodetic_positions() {
        let b = parse_beacons(b"id,x,y,std\nT1,1,2,\nT2,3,4,0.5\n", "b.csv", &planar()).unwrap();
        assert_eq!(b[0].position, Point::new(1.0, 2.0));
        assert_eq!((b[0].std, b[1].std), (None, Some(0.5)));
        let s = geodetic();
        let b = parse_beacons(b"id,lat,lon,std_m\nT,60.05,10.1,20\n", "b.csv", &s).unwrap();
        let frame = s[0].geodetic.unwrap().frame;
        let want = frame.to_local(&crate::geodesy::GeoPoint::new(60.05, 10.1));
        assert_eq!(b[0].position, want);
        assert_eq!(b[0].std, Some(0.02));
        assert!(b[0].geodetic.is_some());
    }

    #[test]
    fn beacon_errors_name_line_and_field() {
        let p = planar();
        assert!(
            err("id,x,y\nT,1,2\nT,3,4\n", &p).starts_with("b.csv:3: id \"T\" repeats the beacon"),
            "{}",
            err("id,x,y\nT,1,2\nT,3,4\n", &p)
        );
        assert!(err("id,x,y,std\nT,1,2,0\n", &p).starts_with("b.csv:2: std 0 must be > 0"));
        assert!(err("id,x,y,std_m\nT,1,2,5\n", &p).starts_with("b.csv:1: std_m is not"));
        assert!(err("id,lat,lon\nT,1,2\n", &p).starts_with("b.csv:1: lat is a geodetic"));
        assert!(err("id,x,y\nT,1,2\n", &geodetic()).starts_with("b.csv:1: x is a planar"));
        assert!(err("id,x,y\n", &p).contains("has no beacons"));
        assert!(err("id,x,y\n,1,2\n", &p).starts_with("b.csv:2: id is empty"));
    }
}

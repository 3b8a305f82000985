//! The known-track file of `--known-tracks` (math.md §11, "Known tracks"): targets whose
//! positions are known at given scans or times, exactly or with a standard deviation. The
//! positions are `x`, `y` (with optional `std_x`, `std_y`, the unit of x, y) or `lat`,
//! `lon` and optional `alt_m` (with optional `std_m`, metres, the same on both axes), the
//! kind of the sensor file; lat/lon points are placed in the geodetic sensors' frame (km,
//! math.md §13), where the motion kernels read them.

use std::collections::HashMap;

use super::field::POSITION;
use super::read::positions;
use super::source::{Col, Kind, Source};
use super::table::{Table, comma_separated};
use crate::error::Result;
use crate::geodesy::Frame;
use crate::motion::KnownTracks;
use crate::sensor::Sensor;

/// Parses a planar known-track file (math.md §11, "Known tracks"): `scan` or `time`, `x`,
/// `y`, optional `target` (default the single unnamed target), optional `std_x`, `std_y`
/// (both or neither; > 0: an uncertain known position). Times are exact (nanoseconds since
/// the Unix epoch); they match the measurements' times on the reference clock. Without the
/// sensors a `lat`, `lon` file is an error: read it with [`parse_known_tracks_in`].
pub fn parse_known_tracks(bytes: &[u8], file_name: &str) -> Result<KnownTracks> {
    known_tracks(&mut Table::new(&comma_separated(bytes), file_name)?, None)
}

/// Parses a known-track file for the field of `sensors` (module docs): `x`, `y` with
/// planar sensors, as [`parse_known_tracks`]; `lat`, `lon`[, `alt_m`] with geodetic
/// sensors, each point placed in their frame ([`Frame::to_local`], km) and an optional
/// `std_m` (metres, > 0) giving the standard deviation `std_m / 1000` km on both axes. The
/// other kind of position, or the other kind's standard deviation (`std_x`, `std_y` with
/// lat/lon, `std_m` with x/y), is an error naming the file, the header and the column.
pub fn parse_known_tracks_in(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
) -> Result<KnownTracks> {
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    known_tracks(
        &mut Table::new(&comma_separated(bytes), file_name)?,
        Some(frame.as_ref()),
    )
}

/// The standard-deviation columns of a known-track file.
enum StdColumns {
    /// Exact positions.
    None,
    /// `std_x`, `std_y` of a planar file, in the unit of x, y.
    Planar(Col, Col),
    /// `std_m` of a lat/lon file, metres on both axes.
    Metres(Col),
}

/// Finds the standard-deviation columns of `t` for its kind of position: the other
/// kind's columns, or one of `std_x`, `std_y` without the other, are errors.
fn std_columns(t: &mut impl Source, geodetic: bool) -> Result<StdColumns> {
    let (others, kind, give): (&[&'static str], &str, &str) = if geodetic {
        (
            &["std_x", "std_y"],
            "lat, lon",
            "std_m (metres, the same on both axes)",
        )
    } else {
        (&["std_m"], "x, y", "std_x, std_y (in the unit of x, y)")
    };
    for &other in others {
        if t.optional_column(other, Kind::Number).is_some() {
            return Err(t.header_error(
                other,
                format!("is not the standard deviation of {kind} positions: give {give}"),
            ));
        }
    }
    if geodetic {
        return Ok(match t.optional_column("std_m", Kind::Number) {
            Some(c) => StdColumns::Metres(c),
            None => StdColumns::None,
        });
    }
    match (
        t.optional_column("std_x", Kind::Number),
        t.optional_column("std_y", Kind::Number),
    ) {
        (Some(a), Some(b)) => Ok(StdColumns::Planar(a, b)),
        (None, None) => Ok(StdColumns::None),
        (a, _) => {
            let (has, lacks) = if a.is_some() {
                ("std_x", "std_y")
            } else {
                ("std_y", "std_x")
            };
            Err(t.origin().error(
                None,
                Some(has),
                format!("is a column but {lacks} is not: give both or neither"),
            ))
        }
    }
}

/// Reads and checks the known tracks of any source (see [`parse_known_tracks_in`]);
/// `field`: the frame of the sensors' field when known (`Some(None)`: a planar field;
/// `None`: not known, so planar positions only).
pub(super) fn known_tracks(
    t: &mut impl Source,
    field: Option<Option<&Frame>>,
) -> Result<KnownTracks> {
    use crate::motion::{KnownPoint, TimeKey};
    let time = t.optional_column("time", Kind::Text);
    let scan = t.optional_column("scan", Kind::Integer);
    match (scan, time) {
        (Some(_), Some(_)) => {
            return Err(t.origin().error(
                None,
                Some("time"),
                "and scan are both columns: a file has one or the other",
            ));
        }
        (None, None) => return Err(t.missing_column("scan")),
        _ => {}
    }
    let place = positions(t)?;
    let frame = place.frame_in(t, field, "known tracks")?;
    let target = t.optional_column("target", Kind::Text);
    let std_columns = std_columns(t, frame.is_some())?;
    let mut points = Vec::new();
    let mut seen: HashMap<(String, TimeKey), u64> = HashMap::new();
    while t.next_row()? {
        let at = match (scan, time) {
            (Some(c), _) => TimeKey::Scan(t.integer(c)?),
            (None, Some(c)) => TimeKey::Time(
                crate::time::Timestamp::parse(t.text(c)?)
                    .map_err(|m| t.error(Some("time"), m))?
                    .0,
            ),
            (None, None) => unreachable!("a key column was found above"),
        };
        let (mut px, mut py, geo) = place.read(t)?;
        if let (Some(g), Some(f)) = (geo, &frame) {
            let p = f.to_local(&g);
            (px, py) = (p.x, p.y);
        }
        let label = match target {
            Some(c) => t.label(c)?.to_owned(),
            None => String::new(),
        };
        let std = match std_columns {
            StdColumns::None => None,
            StdColumns::Planar(a, b) => {
                let sa = positive_std(t, a)?;
                let sb = positive_std(t, b)?;
                Some((sa, sb))
            }
            // The frame's unit is the km (math.md §13): `std_m` is metres.
            StdColumns::Metres(c) => {
                let s = positive_std(t, c)? * 1e-3;
                Some((s, s))
            }
        };
        if let Some(&first) = seen.get(&(label.clone(), at)) {
            let place = t.origin().place(first);
            return Err(t.error(
                Some(if time.is_some() { "time" } else { "scan" }),
                format!("repeats the point of target \"{label}\" of {place}"),
            ));
        }
        seen.insert((label.clone(), at), t.at());
        points.push(KnownPoint {
            target: label,
            at,
            x: px,
            y: py,
            std,
        });
    }
    if points.is_empty() {
        let origin = t.origin();
        return Err(origin.error(
            None,
            None,
            format!("has no known track points: {}", origin.no_rows()),
        ));
    }
    Ok(KnownTracks { points })
}

/// The standard deviation in column `c` of the current row: a number > 0.
fn positive_std(t: &impl Source, c: Col) -> Result<f64> {
    let v = t.number(c, POSITION)?;
    if v <= 0.0 {
        return Err(t.error(
            Some(c.name),
            format!("{v} must be > 0 (leave the columns out for an exact track)"),
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::TimeKey;

    fn err(text: &str) -> String {
        parse_known_tracks(text.as_bytes(), "k.csv")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn known_tracks_read_exact_and_uncertain_points() {
        let k = parse_known_tracks(b"scan,x,y\n3,1.5,2\n1,0,0\n", "k.csv").unwrap();
        assert_eq!(k.points.len(), 2);
        assert_eq!(k.points[0].at, TimeKey::Scan(3));
        assert_eq!(
            (k.points[0].x, k.points[0].y, k.points[0].std),
            (1.5, 2.0, None)
        );
        assert_eq!(k.points[0].target, "");
        let k = parse_known_tracks(
            b"target,time,x,y,std_x,std_y\ncal,2026-12-15T10:00:00.5Z,1,2,0.1,0.2\n",
            "k.csv",
        )
        .unwrap();
        assert_eq!(k.points[0].std, Some((0.1, 0.2)));
        let TimeKey::Time(t) = k.points[0].at else {
            panic!("a time")
        };
        assert_eq!(
            t.format(crate::time::TimeFormat::Iso),
            "2026-12-15T10:00:00.5Z"
        );
        assert!(err("scan,x,y\n1,0,0\n1,2,2\n").starts_with("k.csv:3: scan repeats the point"));
        assert!(
            err("scan,x,y,std_x,std_y\n1,0,0,-1,1\n").starts_with("k.csv:2: std_x -1 must be > 0")
        );
        assert!(err("x,y\n1,1\n").contains("scan"));
        assert!(err("scan,x,y\n").contains("has no known track points"));
    }

    fn planar() -> Vec<Sensor> {
        super::super::parse_sensors(b"id,x,y,sigma_deg\nA,0,0,1\nB,10,0,1\n", "s.csv").unwrap()
    }

    fn geodetic() -> Vec<Sensor> {
        super::super::parse_sensors(b"id,lat,lon,sigma_deg\nA,60,10,1\nB,60.1,10.2,1\n", "s.csv")
            .unwrap()
    }

    fn err_in(text: &str, s: &[Sensor]) -> String {
        parse_known_tracks_in(text.as_bytes(), "k.csv", s)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn lat_lon_known_tracks_land_in_the_sensors_frame() {
        let s = geodetic();
        let frame = s[0].geodetic.unwrap().frame;
        let k = parse_known_tracks_in(
            b"target,scan,lat,lon,alt_m,std_m\ncal,1,60.2,10.3,,20\ncal,2,59.9,9.8,100,0.5\n",
            "k.csv",
            &s,
        )
        .unwrap();
        assert_eq!(k.points.len(), 2);
        for (p, (lat, lon)) in k.points.iter().zip([(60.2, 10.3), (59.9, 9.8)]) {
            let want = frame.to_local(&crate::geodesy::GeoPoint::new(lat, lon));
            assert!((p.x - want.x).abs() < 1e-9 && (p.y - want.y).abs() < 1e-9);
            assert!(
                p.x.abs() + p.y.abs() > 1.0,
                "a point away from the frame's origin"
            );
        }
        assert_eq!(k.points[0].std, Some((0.02, 0.02)));
        assert_eq!(k.points[1].std, Some((0.0005, 0.0005)));
        let k = parse_known_tracks_in(b"time,lat,lon\n2026-12-15T10:00:00Z,60,10\n", "k.csv", &s)
            .unwrap();
        assert_eq!((k.points[0].std, k.points[0].target.as_str()), (None, ""));
        // Planar sensors: the planar reader's points.
        let text = b"scan,x,y,std_x,std_y\n1,1.5,2,0.1,0.2\n";
        assert_eq!(
            parse_known_tracks_in(text, "k.csv", &planar()).unwrap(),
            parse_known_tracks(text, "k.csv").unwrap()
        );
    }

    #[test]
    fn known_tracks_of_the_other_kind_are_errors_naming_the_column() {
        let (p, g) = (planar(), geodetic());
        let e = err_in("scan,x,y\n1,0,0\n", &g);
        assert!(
            e.starts_with("k.csv:1: x is a planar position") && e.contains("known tracks"),
            "{e}"
        );
        let e = err_in("scan,lat,lon\n1,60,10\n", &p);
        assert!(e.starts_with("k.csv:1: lat is a geodetic position"), "{e}");
        let e = err("scan,lat,lon\n1,60,10\n");
        assert!(e.starts_with("k.csv:1: lat is a geodetic position"), "{e}");
        let e = err_in("scan,lat,lon,std_x,std_y\n1,60,10,1,1\n", &g);
        assert!(
            e.starts_with("k.csv:1: std_x is not the standard deviation"),
            "{e}"
        );
        assert!(e.contains("give std_m"), "{e}");
        let e = err_in("scan,x,y,std_m\n1,0,0,5\n", &p);
        assert!(
            e.starts_with("k.csv:1: std_m is not the standard deviation"),
            "{e}"
        );
        assert!(e.contains("give std_x, std_y"), "{e}");
        for v in ["0", "-3"] {
            let e = err_in(&format!("scan,lat,lon,std_m\n1,60,10,5\n2,60,10,{v}\n"), &g);
            assert!(
                e.starts_with(&format!("k.csv:3: std_m {v} must be > 0")),
                "{e}"
            );
        }
        let e = err_in("scan,lat,lon\n1,60,abc\n", &g);
        assert!(e.starts_with("k.csv:2: lon \"abc\" is not a number"), "{e}");
        let e = err_in("scan,lat,lon\n1,95,10\n", &g);
        assert!(e.starts_with("k.csv:2: lat"), "{e}");
    }
}

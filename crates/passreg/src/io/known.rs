//! The known-track file of `--known-tracks` (math.md §11, "Known tracks"): targets whose
//! positions are known at given scans or times, exactly or with `std_x`, `std_y`.

use std::collections::HashMap;

use super::field::POSITION;
use super::source::{Kind, Source};
use super::table::{Table, comma_separated};
use crate::error::Result;

/// Parses a known-track file (math.md §11, "Known tracks"): `scan` or `time`, `x`, `y`,
/// optional `target` (default the single unnamed target), optional `std_x`, `std_y`
/// (both or neither; > 0: an uncertain known position). Times are exact (nanoseconds since
/// the Unix epoch); they match the measurements' times on the reference clock.
pub fn parse_known_tracks(bytes: &[u8], file_name: &str) -> Result<crate::motion::KnownTracks> {
    known_tracks(&mut Table::new(&comma_separated(bytes), file_name)?)
}

/// Reads and checks the known tracks of any source (see [`parse_known_tracks`]).
pub(super) fn known_tracks(t: &mut impl Source) -> Result<crate::motion::KnownTracks> {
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
    let x = t.column("x", Kind::Number)?;
    let y = t.column("y", Kind::Number)?;
    let target = t.optional_column("target", Kind::Text);
    let std_x = t.optional_column("std_x", Kind::Number);
    let std_y = t.optional_column("std_y", Kind::Number);
    if std_x.is_some() != std_y.is_some() {
        let (has, lacks) = if std_x.is_some() {
            ("std_x", "std_y")
        } else {
            ("std_y", "std_x")
        };
        return Err(t.origin().error(
            None,
            Some(has),
            format!("is a column but {lacks} is not: give both or neither"),
        ));
    }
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
        let px = t.number(x, POSITION)?;
        let py = t.number(y, POSITION)?;
        let label = match target {
            Some(c) => t.label(c)?.to_owned(),
            None => String::new(),
        };
        let std = match (std_x, std_y) {
            (Some(a), Some(b)) => {
                let sa = t.number(a, POSITION)?;
                let sb = t.number(b, POSITION)?;
                for (name, v) in [("std_x", sa), ("std_y", sb)] {
                    if v <= 0.0 {
                        return Err(t.error(
                            Some(name),
                            format!("{v} must be > 0 (leave the columns out for an exact track)"),
                        ));
                    }
                }
                Some((sa, sb))
            }
            _ => None,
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
    Ok(crate::motion::KnownTracks { points })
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
}

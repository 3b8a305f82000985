//! The reference point of a unit: the triangulation that gives MLR its pseudo-ranges
//! (math.md §4 step 2), and the modified MLR's blind-spot substitution (math.md §5).

use crate::geometry::{Triangulation, classify_pair, triangulate};
use crate::sensor::Sensor;

/// The pair that gave a unit its reference point, as indices into the unit's measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Reference {
    /// Index (into the unit's measurements) of the first sensor of the pair.
    pub first: usize,
    /// Index (into the unit's measurements) of the second sensor of the pair.
    pub second: usize,
    /// The triangulated reference point `T` of the pair.
    pub triangulation: Triangulation,
    /// True when the pair is not the primary pair (modified MLR's substitution).
    pub substituted: bool,
}

/// Chooses the reference pair of one unit.
///
/// `sensor_of[k]` and `theta_rad[k]` are the sensor index and corrected bearing of the
/// unit's k-th measurement; `primary = (a, b)` are sensor indices.
///
/// * Plain MLR (`modified == false`): the primary pair, even in the blind spot; `None` when
///   a primary sensor did not report or the pair is exactly singular.
/// * Modified MLR: the primary pair when it is not in the blind spot
///   ([`classify_pair`] with `min_crossing_rad`); otherwise a with the partner c that is not
///   in the blind spot with a and has the widest crossing angle. When a itself did not
///   report, the usable pair of the unit with the widest crossing angle. `None` when no
///   candidate is usable.
pub(crate) fn choose_reference(
    sensors: &[Sensor],
    sensor_of: impl Fn(usize) -> usize,
    theta_rad: impl Fn(usize) -> f64,
    len: usize,
    primary: (usize, usize),
    modified: bool,
    min_crossing_rad: f64,
) -> Option<Reference> {
    let (a, b) = primary;
    let find = |s: usize| (0..len).find(|&k| sensor_of(k) == s);
    let ia = find(a);
    let ib = find(b);
    let pos = |k: usize| sensors[sensor_of(k)].position;
    let classify = |i: usize, j: usize| {
        classify_pair(
            &pos(i),
            theta_rad(i),
            &pos(j),
            theta_rad(j),
            min_crossing_rad,
        )
        .ok()
    };

    if !modified {
        let (ia, ib) = (ia?, ib?);
        let t = triangulate(&pos(ia), theta_rad(ia), &pos(ib), theta_rad(ib))?;
        return Some(Reference {
            first: ia,
            second: ib,
            triangulation: t,
            substituted: false,
        });
    }

    if let (Some(ia), Some(ib)) = (ia, ib)
        && let Some(t) = classify(ia, ib)
    {
        return Some(Reference {
            first: ia,
            second: ib,
            triangulation: t,
            substituted: false,
        });
    }

    // The widest usable crossing among the candidate pairs.
    let mut best: Option<Reference> = None;
    let mut consider = |i: usize, j: usize| {
        if let Some(t) = classify(i, j)
            && best.is_none_or(|r| t.crossing_angle_rad() > r.triangulation.crossing_angle_rad())
        {
            best = Some(Reference {
                first: i,
                second: j,
                triangulation: t,
                substituted: true,
            });
        }
    };
    match ia {
        Some(ia) => {
            for c in (0..len).filter(|&c| c != ia && Some(c) != ib) {
                consider(ia, c);
            }
        }
        None => {
            for i in 0..len {
                for j in i + 1..len {
                    consider(i, j);
                }
            }
        }
    }
    best
}

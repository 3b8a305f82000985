//! True target trajectories: a position per (target, scan).

use crate::geometry::Point;

/// One point of a true trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// Target label (`""` for a single unnamed target).
    pub target: String,
    /// Scan number.
    pub scan: i64,
    /// Position, in the scene's length unit.
    pub position: Point,
}

/// True positions of one or more targets, sorted by (target in order of first
/// appearance, scan).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// The points.
    pub points: Vec<TrajectoryPoint>,
}

impl Trajectory {
    /// The true position of `target` at `scan`, if the trajectory has it.
    pub fn position(&self, target: &str, scan: i64) -> Option<Point> {
        self.points
            .iter()
            .find(|p| p.scan == scan && p.target == target)
            .map(|p| p.position)
    }

    /// A map from (target, scan) to position, for repeated look-ups.
    pub fn index(&self) -> std::collections::HashMap<(&str, i64), Point> {
        self.points
            .iter()
            .map(|p| ((p.target.as_str(), p.scan), p.position))
            .collect()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

impl Trajectory {
    /// The trajectory of a timestamped file on time axis `from`, moved onto axis `to`
    /// (another file's: its scans, nanoseconds since `to`'s epoch, then match that file's).
    pub fn rebased(mut self, from: crate::time::TimeAxis, to: crate::time::TimeAxis) -> Self {
        let shift = from.epoch.0 - to.epoch.0;
        for p in &mut self.points {
            p.scan += shift;
        }
        self
    }
}

//! Known tracks (math.md §11, "Known tracks"): targets whose positions are known at some
//! times, exactly or with a standard deviation.

use crate::time::Timestamp;

/// When a point of a known track was taken.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum TimeKey {
    /// A scan number (times `scan · scan_period_s`).
    Scan(i64),
    /// A time stamp.
    Time(Timestamp),
}

/// One point of a known track.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KnownPoint {
    /// The target label, as in the measurements.
    pub target: String,
    /// When (on the reference clock).
    pub at: TimeKey,
    /// Known position.
    pub x: f64,
    /// Known position.
    pub y: f64,
    /// Standard deviations of the known position in x and y (`std_x`, `std_y`), when it is
    /// uncertain; `None`: exact.
    #[serde(default)]
    pub std: Option<(f64, f64)>,
}

/// Targets whose positions are known (math.md §11, "Known tracks").
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KnownTracks {
    /// The points, in any order.
    pub points: Vec<KnownPoint>,
}

//! The motion of a target: the checked forms (parametric in the scan number, constant
//! speed along waypoints, an explicit table) and their sampling into one position per scan.
//!
//! Targets in continuous time (issue 11, math.md §11: parametric in seconds, waypoints with
//! a speed per second) are the variants [`Motion::TimeParametric`] and
//! [`Motion::TimeWaypoints`], sampled at the times of their sensors by
//! [`Target::position_at`]; their `positions` hold one sample per second (the whole
//! seconds of their span, `first_scan` the first), for the per-scan consumers.

use std::ops::Range;

use super::MAX_SCANS;
use crate::geometry::Point;

/// One target: a label, its motion and its true position at every scan.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// Target label (`""` for a single unnamed target).
    pub id: String,
    /// The scan number of `positions[0]`.
    pub first_scan: i64,
    /// How the positions were generated.
    pub motion: Motion,
    /// True position at scans `first_scan, first_scan + 1, …` (at least one).
    pub positions: Vec<Point>,
}

impl Target {
    /// Whether the target moves in continuous time.
    pub fn is_timed(&self) -> bool {
        matches!(
            self.motion,
            Motion::TimeParametric { .. } | Motion::TimeWaypoints { .. }
        )
    }

    /// The time span `(start, end)` in seconds of a target in continuous time.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        match &self.motion {
            Motion::TimeParametric { start_s, end_s, .. } => Some((*start_s, *end_s)),
            Motion::TimeWaypoints {
                waypoints,
                speed_per_s,
                start_s,
            } => Some((*start_s, start_s + path_length(waypoints) / speed_per_s)),
            _ => None,
        }
    }

    /// The position at `t` seconds of a target in continuous time; `None` outside its span
    /// or for a per-scan target.
    pub fn position_at(&self, t: f64) -> Option<Point> {
        let (a, b) = self.time_span()?;
        if !(a..=b).contains(&t) {
            return None;
        }
        match &self.motion {
            Motion::TimeParametric { x, y, .. } => Some(Point::new(x.at(t), y.at(t))),
            Motion::TimeWaypoints {
                waypoints,
                speed_per_s,
                start_s,
            } => Some(point_at_arc(waypoints, (t - start_s) * speed_per_s)),
            _ => None,
        }
    }

    /// The scan numbers of the target, in order.
    pub fn scans(&self) -> Range<i64> {
        self.first_scan..self.first_scan + self.positions.len() as i64
    }
}

/// One coordinate of a parametric motion:
/// `c(k) = offset + rate·k + amplitude·sin(omega_rad·k + phase_rad)`, with `k` the scan
/// number (the paper's `x(k) = 130 + 150 sin(0.06k)` is `offset = 130`, `amplitude = 150`,
/// `omega_rad = 0.06`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Axis {
    /// Constant term.
    pub offset: f64,
    /// Linear rate per scan.
    pub rate: f64,
    /// Amplitude of the sinusoid.
    pub amplitude: f64,
    /// Angular frequency of the sinusoid, radians per scan.
    pub omega_rad: f64,
    /// Phase of the sinusoid, radians.
    pub phase_rad: f64,
}

impl Axis {
    /// The coordinate at scan `k`.
    #[inline]
    pub fn at(&self, k: f64) -> f64 {
        let mut c = self.offset + self.rate * k;
        if self.amplitude != 0.0 {
            c += self.amplitude * (self.omega_rad * k + self.phase_rad).sin();
        }
        c
    }
}

/// How a target moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// `x(k) = x.at(k)`, `y(k) = y.at(k)` with `k` the scan number.
    Parametric {
        /// The x coordinate.
        x: Axis,
        /// The y coordinate.
        y: Axis,
    },
    /// Constant speed along a polyline starting at its first waypoint at `first_scan`;
    /// the position at scan `first_scan + j` is at arc length `j·speed`.
    Waypoints {
        /// The corners of the path, at least two.
        waypoints: Vec<Point>,
        /// Length units per scan, > 0.
        speed: f64,
    },
    /// One position per scan, given explicitly.
    Table,
    /// In continuous time: `x(t) = x.at(t)`, `y(t) = y.at(t)` with `t` in seconds, for
    /// `start_s ≤ t ≤ end_s`.
    TimeParametric {
        /// The x coordinate (coefficients per second).
        x: Axis,
        /// The y coordinate.
        y: Axis,
        /// First time, seconds after the scenario's start time.
        start_s: f64,
        /// Last time.
        end_s: f64,
    },
    /// In continuous time: constant speed along a polyline, at its first waypoint at
    /// `start_s` and at its last at `start_s + length / speed_per_s`.
    TimeWaypoints {
        /// The corners of the path, at least two.
        waypoints: Vec<Point>,
        /// Length units per second, > 0.
        speed_per_s: f64,
        /// The time at the first waypoint, seconds after the scenario's start time.
        start_s: f64,
    },
}

impl Motion {
    /// Positions of a parametric motion at scans `first_scan .. first_scan + scans`.
    pub fn sample_parametric(x: &Axis, y: &Axis, first_scan: i64, scans: usize) -> Vec<Point> {
        (0..scans as i64)
            .map(|j| {
                let k = (first_scan + j) as f64;
                Point::new(x.at(k), y.at(k))
            })
            .collect()
    }

    /// Positions at constant `speed` along `waypoints`, one per scan: `scans` of them, or
    /// (when `None`) as many as fit before the last waypoint, `⌊L/speed⌋ + 1` for a path of
    /// length `L`. Fails (with a message) when `scans` runs past the end of the path.
    pub fn sample_waypoints(
        waypoints: &[Point],
        speed: f64,
        scans: Option<usize>,
    ) -> std::result::Result<Vec<Point>, String> {
        let length: f64 = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        // A tiny tolerance so that a path of exactly n·speed reaches its last waypoint.
        let steps = (length / speed * (1.0 + 1e-12)).floor();
        if steps.is_nan() || steps >= MAX_SCANS as f64 {
            return Err(format!(
                "a path of length {length:.6} at speed {speed} needs more than {MAX_SCANS} scans"
            ));
        }
        let fit = steps as usize + 1;
        let n = match scans {
            None => fit,
            Some(n) if n <= fit => n,
            Some(n) => {
                return Err(format!(
                    "{n} scans at speed {speed} run past the end of the path (length {length:.6}, room for {fit} scans)"
                ));
            }
        };
        let mut out = Vec::with_capacity(n);
        let mut seg = 0usize;
        let mut seg_start = 0.0; // arc length at waypoints[seg]
        for j in 0..n {
            let s = (j as f64 * speed).min(length);
            loop {
                let len = (waypoints[seg + 1] - waypoints[seg]).norm();
                if s <= seg_start + len || seg + 2 == waypoints.len() {
                    let t = if len > 0.0 {
                        ((s - seg_start) / len).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    out.push(waypoints[seg] + (waypoints[seg + 1] - waypoints[seg]) * t);
                    break;
                }
                seg_start += len;
                seg += 1;
            }
        }
        Ok(out)
    }
}

/// The length of a polyline.
pub(super) fn path_length(waypoints: &[Point]) -> f64 {
    waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// The point at arc length `s` along a polyline (clamped to its ends).
fn point_at_arc(waypoints: &[Point], s: f64) -> Point {
    let mut start = 0.0;
    for w in waypoints.windows(2) {
        let len = (w[1] - w[0]).norm();
        if s <= start + len {
            let f = if len > 0.0 {
                ((s - start) / len).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return w[0] + (w[1] - w[0]) * f;
        }
        start += len;
    }
    *waypoints.last().expect("at least two waypoints")
}

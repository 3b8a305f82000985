//! Scenarios: sensors and true trajectories, from TOML files or built in (`paper`).
//!
//! A scenario is everything a simulation needs: the sensors (position, noise σ, true
//! bias β, optional detection probability) and one or more targets, each with a true
//! position at every scan. [`load_scenario`] takes a built-in name ([`BUILT_IN`]) or the
//! path of a TOML file; the format is documented in `scenarios/paper.toml` and below.
//!
//! ```toml
//! name = "paper"                       # optional, default: the file's stem
//! description = "…"                    # optional
//! epsilon_deg = 0.0107                 # optional MLR stopping threshold ε (degrees)
//!
//! [[sensors]]                          # one table per sensor, in report order
//! id = "A"
//! x = 300.0                            # position (any length unit, the same as targets)
//! y = -200.0
//! sigma_deg = 0.5                      # azimuth noise σ (degrees, > 0)
//! bias_deg = -4.0                      # true bias β (degrees, default 0)
//! detection_probability = 1.0          # optional, in [0, 1], default 1
//!
//! [[targets]]                          # one table per target
//! id = ""                              # optional with one target; required and unique with several
//! first_scan = 1                       # optional, default 1
//! scans = 100                          # number of scans
//! kind = "parametric"                  # x(k) = offset + rate·k + amplitude·sin(omega_rad·k + phase_rad)
//! x = { offset = 130.0, amplitude = 150.0, omega_rad = 0.06 }
//! y = { offset = 30.0, rate = -5.0 }
//! ```
//!
//! The other kinds of target motion are `kind = "waypoints"` (`waypoints = [[x, y], …]`
//! and `speed` in length units per scan: constant speed along the polyline, one position
//! per scan, `scans` optional) and `kind = "table"` (`positions = [[x, y], …]`, one per
//! scan from `first_scan`).
//!
//! Every problem in a file is an [`Error::Input`] naming the file, the line and the key.

use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Result};
use crate::geometry::Point;
use crate::sensor::{Sensor, validate_sensors};
use crate::trajectory::{Trajectory, TrajectoryPoint};

/// The largest number of scans of one target a scenario may ask for.
pub const MAX_SCANS: usize = 10_000_000;

/// The largest magnitude of a target's `first_scan`.
pub const MAX_FIRST_SCAN: u64 = 1 << 52;

/// Names of the built-in scenarios accepted by [`load_scenario`].
pub const BUILT_IN: [&str; 3] = ["paper", "four_sensors", "baseline_linger"];

/// The TOML text of `scenarios/four_sensors.toml`, built in under the name `four_sensors`.
const FOUR_SENSORS_TOML: &str = include_str!("../../../scenarios/four_sensors.toml");
/// The TOML text of `scenarios/baseline_linger.toml`, built in as `baseline_linger`.
const BASELINE_LINGER_TOML: &str = include_str!("../../../scenarios/baseline_linger.toml");

/// A simulation scenario: sensors with their true biases and the true target trajectories.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short name (`paper`, or the file's `name`, or its stem).
    pub name: String,
    /// Free text describing the scenario.
    pub description: String,
    /// The sensors, in report order; every `bias_rad` is `Some` (default 0).
    pub sensors: Vec<Sensor>,
    /// Probability in [0, 1] that each sensor reports at a scan, parallel to `sensors`.
    pub detection_probability: Vec<f64>,
    /// The MLR stopping threshold ε of the scenario (radians), when it specifies one.
    pub epsilon_rad: Option<f64>,
    /// The targets, at least one.
    pub targets: Vec<Target>,
}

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

impl Scenario {
    /// The true trajectory of every target, sorted by (target in scenario order, scan).
    pub fn truth(&self) -> Trajectory {
        let mut points = Vec::with_capacity(self.targets.iter().map(|t| t.positions.len()).sum());
        for t in &self.targets {
            for (k, p) in t.scans().zip(&t.positions) {
                points.push(TrajectoryPoint {
                    target: t.id.clone(),
                    scan: k,
                    position: *p,
                });
            }
        }
        Trajectory { points }
    }

    /// Total number of (target, scan) units.
    pub fn n_units(&self) -> usize {
        self.targets.iter().map(|t| t.positions.len()).sum()
    }

    /// The largest number of scans of any target.
    pub fn max_scans(&self) -> usize {
        self.targets
            .iter()
            .map(|t| t.positions.len())
            .max()
            .unwrap_or(0)
    }

    /// The true biases in radians, in sensor order.
    pub fn true_biases_rad(&self) -> Vec<f64> {
        self.sensors
            .iter()
            .map(|s| s.bias_rad.unwrap_or(0.0))
            .collect()
    }

    /// The paper's experiment (math.md §8): sensors A (300, −200), B (80, 75), C (0, −200) km
    /// with biases [−4°, 7°, −7°] and noise σ = [0.5°, 1°, 1°]; one target
    /// `x(k) = 130 + 150 sin(0.06k)`, `y(k) = 30 − 5k`, k = 1..100; ε = 0.0107°.
    /// Identical to `scenarios/paper.toml`.
    pub fn paper() -> Scenario {
        let x = Axis {
            offset: 130.0,
            amplitude: 150.0,
            omega_rad: 0.06,
            ..Axis::default()
        };
        let y = Axis {
            offset: 30.0,
            rate: -5.0,
            ..Axis::default()
        };
        Scenario {
            name: "paper".into(),
            description: PAPER_DESCRIPTION.into(),
            sensors: vec![
                Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
                Sensor::from_degrees("B", 80.0, 75.0, 1.0, Some(7.0)),
                Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
            ],
            detection_probability: vec![1.0; 3],
            epsilon_rad: Some(0.0107f64.to_radians()),
            targets: vec![Target {
                id: String::new(),
                first_scan: 1,
                positions: Motion::sample_parametric(&x, &y, 1, 100),
                motion: Motion::Parametric { x, y },
            }],
        }
    }

    /// Parses a scenario from TOML text; `file` names the source in error messages and
    /// `default_name` is the name used when the text has no `name` key.
    pub fn from_toml_str(text: &str, file: &str, default_name: &str) -> Result<Scenario> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
        raw.into_scenario(text, file, default_name)
    }
}

/// The description of the built-in `paper` scenario (also in `scenarios/paper.toml`).
const PAPER_DESCRIPTION: &str = "Qi, Jing and Hu's experiment: three passive sensors A, B, C, one target on x(k) = 130 + 150 sin(0.06k), y(k) = 30 - 5k km, k = 1..100.";

/// Loads a scenario: a built-in name (see [`BUILT_IN`]) or the path of a TOML file.
pub fn load_scenario(name_or_path: &str) -> Result<Scenario> {
    match name_or_path {
        "paper" => return Ok(Scenario::paper()),
        "four_sensors" => {
            return Scenario::from_toml_str(
                FOUR_SENSORS_TOML,
                "<built-in four_sensors>",
                "four_sensors",
            );
        }
        "baseline_linger" => {
            return Scenario::from_toml_str(
                BASELINE_LINGER_TOML,
                "<built-in baseline_linger>",
                "baseline_linger",
            );
        }
        _ => {}
    }
    let path = Path::new(name_or_path);
    let text = std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound && path.extension().is_none() {
            Error::input(
                name_or_path,
                None,
                None,
                format!(
                    "is neither a built-in scenario ({}) nor a file",
                    BUILT_IN.join(", ")
                ),
            )
        } else {
            Error::Io {
                path: path.to_path_buf(),
                source: e,
            }
        }
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    Scenario::from_toml_str(&text, name_or_path, &stem)
}

// ---------------------------------------------------------------------------------------
// The TOML shape, with spans for line numbers.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    description: Option<String>,
    epsilon_deg: Option<Spanned<f64>>,
    #[serde(default)]
    sensors: Vec<Spanned<RawSensor>>,
    #[serde(default)]
    targets: Vec<Spanned<RawTarget>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSensor {
    id: Spanned<String>,
    x: Spanned<f64>,
    y: Spanned<f64>,
    sigma_deg: Spanned<f64>,
    bias_deg: Option<Spanned<f64>>,
    detection_probability: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    id: Option<Spanned<String>>,
    kind: Spanned<String>,
    first_scan: Option<Spanned<i64>>,
    scans: Option<Spanned<i64>>,
    x: Option<Spanned<RawAxis>>,
    y: Option<Spanned<RawAxis>>,
    waypoints: Option<Spanned<Vec<[f64; 2]>>>,
    speed: Option<Spanned<f64>>,
    positions: Option<Spanned<Vec<[f64; 2]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    rate: f64,
    #[serde(default)]
    amplitude: f64,
    #[serde(default)]
    omega_rad: f64,
    #[serde(default)]
    phase_rad: f64,
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> u64 {
    let at = at.min(text.len());
    text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64
        + 1
}

/// Converts a toml error into an [`Error::Input`] with the line of its span and, when the
/// line is a `key = value` pair, the key.
fn toml_error(e: &toml::de::Error, text: &str, file: &str) -> Error {
    let message = e.message().trim().replace('\n', "; ");
    let Some(span) = e.span() else {
        return Error::input(file, None, None, message);
    };
    let line = line_of(text, span.start);
    let line_text = text.lines().nth(line as usize - 1).unwrap_or("");
    let key = line_text
        .split_once('=')
        .map(|(k, _)| k.trim().trim_start_matches('{').trim())
        .filter(|k| !k.is_empty() && !k.starts_with('[') && !k.starts_with('#'));
    // Mention the key only when the message does not already.
    let key = key.filter(|k| !message.contains(&format!("`{k}`")));
    Error::input(file, Some(line), key, message)
}

/// Context for validation errors.
struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> Error {
        Error::input(
            self.file,
            Some(line_of(self.text, span.start)),
            Some(key),
            message,
        )
    }

    fn finite(&self, v: &Spanned<f64>, key: &str) -> Result<f64> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), key, format!("{x} is not a finite number")))
        }
    }

    fn points(&self, v: &Spanned<Vec<[f64; 2]>>, key: &str) -> Result<Vec<Point>> {
        v.get_ref()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if p[0].is_finite() && p[1].is_finite() {
                    Ok(Point::new(p[0], p[1]))
                } else {
                    Err(self.err(
                        v.span(),
                        key,
                        format!("point {} [{}, {}] is not finite", i + 1, p[0], p[1]),
                    ))
                }
            })
            .collect()
    }
}

impl RawScenario {
    fn into_scenario(self, text: &str, file: &str, default_name: &str) -> Result<Scenario> {
        let cx = Ctx { text, file };
        let epsilon_rad = match &self.epsilon_deg {
            Some(e) => {
                let v = cx.finite(e, "epsilon_deg")?;
                if v <= 0.0 {
                    return Err(cx.err(e.span(), "epsilon_deg", "must be > 0"));
                }
                Some(v.to_radians())
            }
            None => None,
        };
        if self.sensors.is_empty() {
            return Err(Error::input(
                file,
                None,
                Some("sensors"),
                "is missing: a scenario needs at least one [[sensors]] table",
            ));
        }
        let mut sensors = Vec::with_capacity(self.sensors.len());
        let mut detection_probability = Vec::with_capacity(self.sensors.len());
        for s in &self.sensors {
            let id = s.get_ref().id.get_ref().trim().to_owned();
            if id.is_empty() {
                return Err(cx.err(s.get_ref().id.span(), "id", "is empty"));
            }
            if let Some(j) = sensors.iter().position(|o: &Sensor| o.id == id) {
                return Err(cx.err(
                    s.get_ref().id.span(),
                    "id",
                    format!("\"{id}\" repeats sensor {}", j + 1),
                ));
            }
            let r = s.get_ref();
            let x = cx.finite(&r.x, "x")?;
            let y = cx.finite(&r.y, "y")?;
            let sigma = cx.finite(&r.sigma_deg, "sigma_deg")?;
            if sigma <= 0.0 {
                return Err(cx.err(r.sigma_deg.span(), "sigma_deg", "must be > 0"));
            }
            let bias = match &r.bias_deg {
                Some(b) => cx.finite(b, "bias_deg")?,
                None => 0.0,
            };
            let pd = match &r.detection_probability {
                Some(p) => {
                    let v = cx.finite(p, "detection_probability")?;
                    if !(0.0..=1.0).contains(&v) {
                        return Err(cx.err(p.span(), "detection_probability", "must be in [0, 1]"));
                    }
                    v
                }
                None => 1.0,
            };
            sensors.push(Sensor::from_degrees(id, x, y, sigma, Some(bias)));
            detection_probability.push(pd);
        }
        validate_sensors(&sensors, file)?;

        if self.targets.is_empty() {
            return Err(Error::input(
                file,
                None,
                Some("targets"),
                "is missing: a scenario needs at least one [[targets]] table",
            ));
        }
        let several = self.targets.len() > 1;
        let mut targets: Vec<Target> = Vec::with_capacity(self.targets.len());
        for t in &self.targets {
            let target = t.get_ref().to_target(&cx, t.span(), several)?;
            if let Some(j) = targets.iter().position(|o| o.id == target.id) {
                let span = t.get_ref().id.as_ref().map_or(t.span(), |s| s.span());
                return Err(cx.err(
                    span,
                    "id",
                    format!("\"{}\" repeats target {}", target.id, j + 1),
                ));
            }
            targets.push(target);
        }
        Ok(Scenario {
            name: self
                .name
                .map(|n| n.trim().to_owned())
                .filter(|n| !n.is_empty())
                .unwrap_or_else(|| default_name.to_owned()),
            description: self.description.unwrap_or_default().trim().to_owned(),
            sensors,
            detection_probability,
            epsilon_rad,
            targets,
        })
    }
}

impl RawTarget {
    fn to_target(&self, cx: &Ctx<'_>, span: Range<usize>, several: bool) -> Result<Target> {
        let id = self
            .id
            .as_ref()
            .map(|s| s.get_ref().trim().to_owned())
            .unwrap_or_default();
        if several && id.is_empty() {
            let sp = self.id.as_ref().map_or(span.clone(), |s| s.span());
            return Err(cx.err(
                sp,
                "id",
                "is required (and must be unique) when there are several targets",
            ));
        }
        let first_scan = self.first_scan.as_ref().map_or(1, |s| *s.get_ref());
        if let Some(s) = &self.first_scan
            && first_scan.unsigned_abs() > MAX_FIRST_SCAN
        {
            return Err(cx.err(
                s.span(),
                "first_scan",
                format!("{first_scan} is out of range (at most {MAX_FIRST_SCAN} in magnitude)"),
            ));
        }
        let scans = match &self.scans {
            Some(s) => {
                let n = *s.get_ref();
                if n < 1 {
                    return Err(cx.err(s.span(), "scans", format!("{n} must be at least 1")));
                }
                if n > MAX_SCANS as i64 {
                    return Err(cx.err(s.span(), "scans", format!("{n} is too many")));
                }
                Some(n as usize)
            }
            None => None,
        };
        let kind = self.kind.get_ref().as_str();
        let allowed: &[&str] = match kind {
            "parametric" => &["x", "y"],
            "waypoints" => &["waypoints", "speed"],
            "table" => &["positions"],
            other => {
                return Err(cx.err(
                    self.kind.span(),
                    "kind",
                    format!("\"{other}\" is not one of parametric, waypoints, table"),
                ));
            }
        };
        let present: [(&str, Option<Range<usize>>); 5] = [
            ("x", self.x.as_ref().map(|v| v.span())),
            ("y", self.y.as_ref().map(|v| v.span())),
            ("waypoints", self.waypoints.as_ref().map(|v| v.span())),
            ("speed", self.speed.as_ref().map(|v| v.span())),
            ("positions", self.positions.as_ref().map(|v| v.span())),
        ];
        for (key, sp) in present {
            if let Some(sp) = sp
                && !allowed.contains(&key)
            {
                return Err(cx.err(sp, key, format!("is not a key of kind = \"{kind}\"")));
            }
        }
        let missing = |key: &str| {
            cx.err(
                span.clone(),
                key,
                format!("is required by kind = \"{kind}\""),
            )
        };
        let (motion, positions) = match kind {
            "parametric" => {
                let x = self.x.as_ref().ok_or_else(|| missing("x"))?;
                let y = self.y.as_ref().ok_or_else(|| missing("y"))?;
                let n = scans.ok_or_else(|| missing("scans"))?;
                let (xa, ya) = (axis(cx, x, "x")?, axis(cx, y, "y")?);
                let positions = Motion::sample_parametric(&xa, &ya, first_scan, n);
                (Motion::Parametric { x: xa, y: ya }, positions)
            }
            "waypoints" => {
                let w = self
                    .waypoints
                    .as_ref()
                    .ok_or_else(|| missing("waypoints"))?;
                let sp = self.speed.as_ref().ok_or_else(|| missing("speed"))?;
                let waypoints = cx.points(w, "waypoints")?;
                if waypoints.len() < 2 {
                    return Err(cx.err(w.span(), "waypoints", "needs at least two points"));
                }
                let speed = cx.finite(sp, "speed")?;
                if speed <= 0.0 {
                    return Err(cx.err(sp.span(), "speed", "must be > 0"));
                }
                let positions =
                    Motion::sample_waypoints(&waypoints, speed, scans).map_err(|m| {
                        let s = self.scans.as_ref().map_or(span.clone(), |s| s.span());
                        cx.err(s, "scans", m)
                    })?;
                (Motion::Waypoints { waypoints, speed }, positions)
            }
            _ => {
                let p = self
                    .positions
                    .as_ref()
                    .ok_or_else(|| missing("positions"))?;
                let positions = cx.points(p, "positions")?;
                if positions.is_empty() {
                    return Err(cx.err(p.span(), "positions", "is empty"));
                }
                if let (Some(n), Some(s)) = (scans, &self.scans)
                    && n != positions.len()
                {
                    return Err(cx.err(
                        s.span(),
                        "scans",
                        format!("is {n} but positions has {} points", positions.len()),
                    ));
                }
                (Motion::Table, positions)
            }
        };
        if positions
            .iter()
            .any(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(cx.err(span, "kind", "the motion gives a non-finite position"));
        }
        Ok(Target {
            id,
            first_scan,
            motion,
            positions,
        })
    }
}

fn axis(cx: &Ctx<'_>, a: &Spanned<RawAxis>, key: &str) -> Result<Axis> {
    let r = a.get_ref();
    for (name, v) in [
        ("offset", r.offset),
        ("rate", r.rate),
        ("amplitude", r.amplitude),
        ("omega_rad", r.omega_rad),
        ("phase_rad", r.phase_rad),
    ] {
        if !v.is_finite() {
            return Err(cx.err(
                a.span(),
                &format!("{key}.{name}"),
                format!("{v} is not a finite number"),
            ));
        }
    }
    Ok(Axis {
        offset: r.offset,
        rate: r.rate,
        amplitude: r.amplitude,
        omega_rad: r.omega_rad,
        phase_rad: r.phase_rad,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_TOML: &str = include_str!("../../../scenarios/paper.toml");

    fn parse(text: &str) -> Result<Scenario> {
        Scenario::from_toml_str(text, "t.toml", "t")
    }

    fn input_line(e: &Error) -> (Option<u64>, Option<String>, String) {
        match e {
            Error::Input { location, message } => {
                (location.line, location.field.clone(), message.clone())
            }
            other => panic!("not an input error: {other}"),
        }
    }

    #[test]
    fn paper_file_equals_built_in() {
        let file = Scenario::from_toml_str(PAPER_TOML, "scenarios/paper.toml", "paper").unwrap();
        assert_eq!(file, Scenario::paper());
        // The formula of math.md §8 at k = 1 and k = 100.
        let p = &Scenario::paper().targets[0];
        assert_eq!(p.scans(), 1..101);
        assert!((p.positions[0].x - (130.0 + 150.0 * 0.06f64.sin())).abs() < 1e-12);
        assert!((p.positions[99].y - (30.0 - 500.0)).abs() < 1e-12);
        assert_eq!(load_scenario("paper").unwrap(), Scenario::paper());
    }

    #[test]
    fn built_in_examples_load() {
        let four = load_scenario("four_sensors").unwrap();
        assert!(four.sensors.len() >= 4);
        let linger = load_scenario("baseline_linger").unwrap();
        assert_eq!(linger.sensors, Scenario::paper().sensors);
        for name in BUILT_IN {
            let s = load_scenario(name).unwrap();
            assert_eq!(s.name, name);
            assert!(!s.description.is_empty());
        }
    }

    #[test]
    fn baseline_linger_is_in_the_a_b_blind_spot_for_many_scans() {
        use crate::geometry::{azimuth, classify_pair};
        let s = load_scenario("baseline_linger").unwrap();
        let (a, b) = (&s.sensors[0], &s.sensors[1]);
        let gamma_min = 10f64.to_radians();
        let mut blind_true = 0;
        let mut blind_biased = 0;
        for p in &s.targets[0].positions {
            let (ta, tb) = (azimuth(&a.position, p), azimuth(&b.position, p));
            if classify_pair(&a.position, ta, &b.position, tb, gamma_min).is_err() {
                blind_true += 1;
            }
            let (za, zb) = (ta + a.bias_rad.unwrap(), tb + b.bias_rad.unwrap());
            if classify_pair(&a.position, za, &b.position, zb, gamma_min).is_err() {
                blind_biased += 1;
            }
        }
        assert!(
            blind_true >= 30,
            "A-B in the blind spot at {blind_true} scans"
        );
        assert!(
            blind_biased >= 30,
            "biased A-B blind at {blind_biased} scans"
        );
        // The partner C sees the target well from A where A-B is blind.
        let c = &s.sensors[2];
        let usable_ac = s.targets[0]
            .positions
            .iter()
            .filter(|p| {
                let (ta, tc) = (azimuth(&a.position, p), azimuth(&c.position, p));
                classify_pair(&a.position, ta, &c.position, tc, gamma_min).is_ok()
            })
            .count();
        assert!(usable_ac >= 30, "A-C usable at {usable_ac} scans");
    }

    #[test]
    fn waypoints_move_at_constant_speed() {
        let w = [
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(10.0, 10.0),
        ];
        let p = Motion::sample_waypoints(&w, 4.0, None).unwrap();
        assert_eq!(p.len(), 6); // arc lengths 0, 4, …, 20
        assert_eq!(p[2], Point::new(8.0, 0.0));
        assert!((p[3] - Point::new(10.0, 2.0)).norm() < 1e-12);
        assert!((p[5] - Point::new(10.0, 10.0)).norm() < 1e-12);
        for q in p.windows(2).take(2) {
            assert!(((q[1] - q[0]).norm() - 4.0).abs() < 1e-12);
        }
        assert!(Motion::sample_waypoints(&w, 4.0, Some(7)).is_err());
        assert_eq!(Motion::sample_waypoints(&w, 4.0, Some(3)).unwrap().len(), 3);
        assert!(Motion::sample_waypoints(&w, 1e-9, None).is_err());
    }

    proptest::proptest! {
        /// Positions along waypoints: one per `speed` of arc length, on the path, ending
        /// within one step of the last waypoint; consecutive positions are never farther
        /// apart than `speed` (exactly `speed` within one segment).
        #[test]
        fn waypoint_samples_walk_the_path_at_constant_speed(
            pts in proptest::collection::vec((-100.0f64..100.0, -100.0f64..100.0), 2..6),
            speed in 0.5f64..20.0,
        ) {
            let w: Vec<Point> = pts.iter().map(|&(x, y)| Point::new(x, y)).collect();
            let length: f64 = w.windows(2).map(|s| (s[1] - s[0]).norm()).sum();
            let p = Motion::sample_waypoints(&w, speed, None).unwrap();
            proptest::prop_assert_eq!(p.len(), (length / speed * (1.0 + 1e-12)).floor() as usize + 1);
            proptest::prop_assert_eq!(p[0], w[0]);
            proptest::prop_assert!((p[p.len() - 1] - w[w.len() - 1]).norm() <= speed + 1e-9);
            for q in p.windows(2) {
                proptest::prop_assert!((q[1] - q[0]).norm() <= speed * (1.0 + 1e-9) + 1e-9);
            }
            // Every sample lies on some segment of the path.
            for q in &p {
                let on = w.windows(2).any(|s| {
                    let d = s[1] - s[0];
                    let l2 = d.norm_squared();
                    let t = if l2 > 0.0 { ((q - s[0]).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
                    (s[0] + d * t - q).norm() < 1e-7
                });
                proptest::prop_assert!(on, "{q:?} is off the path");
            }
            proptest::prop_assert!(Motion::sample_waypoints(&w, speed, Some(p.len() + 1)).is_err());
        }
    }

    const SENSORS: &str = r#"
[[sensors]]
id = "A"
x = 0.0
y = 0.0
sigma_deg = 1.0
[[sensors]]
id = "B"
x = 10.0
y = 0.0
sigma_deg = 1.0
bias_deg = 2.0
detection_probability = 0.5
"#;

    #[test]
    fn table_and_several_targets() {
        let text = format!(
            "{SENSORS}
[[targets]]
id = \"p\"
kind = \"table\"
first_scan = 5
positions = [[1.0, 2.0], [3.0, 4.0]]
[[targets]]
id = \"q\"
kind = \"waypoints\"
speed = 1.0
waypoints = [[0.0, 5.0], [3.0, 5.0]]
"
        );
        let s = parse(&text).unwrap();
        assert_eq!(s.targets[0].scans(), 5..7);
        assert_eq!(s.targets[1].positions.len(), 4);
        assert_eq!(s.detection_probability, vec![1.0, 0.5]);
        assert_eq!(s.sensors[0].bias_rad, Some(0.0));
        let truth = s.truth();
        assert_eq!(truth.len(), 6);
        assert_eq!(truth.position("q", 4), Some(Point::new(3.0, 5.0)));
        assert_eq!(s.name, "t");
    }

    #[test]
    fn errors_name_line_and_key() {
        let target = "\n[[targets]]\nkind = \"table\"\npositions = [[1.0, 2.0]]\n";
        // Syntax error.
        let e = parse("name = \n").unwrap_err();
        assert_eq!(input_line(&e).0, Some(1));
        assert!(e.to_string().starts_with("t.toml:1:"), "{e}");
        // Wrong type: the key is named.
        let text = SENSORS.replace("sigma_deg = 1.0\n[[", "sigma_deg = \"a\"\n[[") + target;
        let e = parse(&text).unwrap_err();
        let (line, key, _) = input_line(&e);
        assert_eq!(line, Some(6));
        assert_eq!(key.as_deref(), Some("sigma_deg"));
        // sigma <= 0.
        let text = SENSORS.replace("sigma_deg = 1.0\n[[", "sigma_deg = 0.0\n[[") + target;
        let e = parse(&text).unwrap_err();
        assert_eq!(input_line(&e).0, Some(6));
        assert!(e.to_string().contains("sigma_deg must be > 0"), "{e}");
        // Non-finite.
        let text = SENSORS.replace("x = 10.0", "x = nan") + target;
        let e = parse(&text).unwrap_err();
        assert_eq!(input_line(&e).0, Some(9));
        assert!(
            e.to_string().contains("x NaN is not a finite number"),
            "{e}"
        );
        // Duplicate ids.
        let text = SENSORS.replace("id = \"B\"", "id = \"A\"") + target;
        let e = parse(&text).unwrap_err();
        assert_eq!(input_line(&e).0, Some(8));
        assert!(e.to_string().contains("repeats sensor 1"), "{e}");
        // Unknown key.
        let text = SENSORS.replace("bias_deg", "bias_degrees") + target;
        let e = parse(&text).unwrap_err();
        assert_eq!(input_line(&e).0, Some(12));
        assert!(e.to_string().contains("bias_degrees"), "{e}");
        // Fewer than one scan.
        let text = format!(
            "{SENSORS}\n[[targets]]\nkind = \"parametric\"\nscans = 0\nx = {{ offset = 1.0 }}\ny = {{ rate = 1.0 }}\n"
        );
        let e = parse(&text).unwrap_err();
        assert_eq!(input_line(&e).1.as_deref(), Some("scans"));
        assert_eq!(input_line(&e).0, Some(17));
        // Wrong kind and misplaced keys.
        let e = parse(&(SENSORS.to_owned() + &target.replace("table", "spiral"))).unwrap_err();
        assert!(e.to_string().contains("\"spiral\" is not one of"), "{e}");
        let e = parse(&(SENSORS.to_owned() + target + "speed = 3.0\n")).unwrap_err();
        assert!(e.to_string().contains("speed is not a key of kind"), "{e}");
        // No targets / no sensors.
        assert!(parse(SENSORS).unwrap_err().to_string().contains("targets"));
        assert!(parse(target).unwrap_err().to_string().contains("sensors"));
        // Scan numbers out of range.
        let e = parse(&(SENSORS.to_owned() + target + "first_scan = 9223372036854775807\n"))
            .unwrap_err();
        assert!(e.to_string().contains("first_scan"), "{e}");
        // Detection probability out of range.
        let text = SENSORS.replace("= 0.5", "= 1.5") + target;
        assert!(parse(&text).unwrap_err().to_string().contains("[0, 1]"));
    }

    #[test]
    fn unknown_built_in_or_missing_file_is_an_input_error() {
        let e = load_scenario("papr").unwrap_err();
        assert!(e.is_input_error());
        assert!(e.to_string().contains("built-in"), "{e}");
        let e = load_scenario("/nonexistent/x.toml").unwrap_err();
        assert!(e.is_input_error());
    }
}

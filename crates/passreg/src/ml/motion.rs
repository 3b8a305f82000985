//! Exact ML with a motion model (math.md §11): the options ([`MotionConfig`]), the known
//! tracks, what a motion estimate reports beyond the biases ([`MotionDetails`]), and the
//! estimate itself, which builds the track blocks (`track.rs`, `track_ncv.rs`), starts them
//! (`motion_start.rs`) and runs the same Levenberg–Marquardt solver as the per-unit model.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use super::block::Row;
use super::evaluate::Evaluator;
use super::mat4::V4;
use super::track::{NO_OFFSET, TargetTrack, TrackKind, TrackState, Tracks};
use super::track_ncv::group_states;
use super::{MlConfig, MlEstimator, solver};
use crate::config::invalid;
use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, Method, MethodDetails, MlDetails, Termination};
use crate::geometry::Point;
use crate::information::{SensorTable, covariance_from_information};
use crate::measurements::Measurements;
use crate::sensor::{Sensor, validate_sensors};
use crate::time::Timestamp;

/// The target motion model of exact ML.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// A free position per unit (target, scan): math.md §6.
    #[default]
    None,
    /// Constant velocity: four unknowns per target.
    Cv,
    /// Near-constant velocity: a state per time with a white-noise-acceleration prior.
    Ncv,
}

impl Motion {
    /// The name on the command line and in JSON (`none`, `cv`, `ncv`).
    pub fn name(self) -> &'static str {
        match self {
            Motion::None => "none",
            Motion::Cv => "cv",
            Motion::Ncv => "ncv",
        }
    }
}

impl std::str::FromStr for Motion {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" => Ok(Motion::None),
            "cv" => Ok(Motion::Cv),
            "ncv" => Ok(Motion::Ncv),
            other => Err(format!(
                "unknown motion model \"{other}\" (expected none, cv or ncv)"
            )),
        }
    }
}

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

/// The motion options of exact ML (default: none, today's estimator).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct MotionConfig {
    /// The motion model of the targets that are not known.
    pub motion: Motion,
    /// NCV spectral density `q` of the white acceleration, length²/time³ (default 1).
    pub process_noise: f64,
    /// Seconds per scan when the measurements have scans (default 1).
    pub scan_period_s: f64,
    /// Also estimate each sensor's clock offset (CV and known tracks only).
    pub estimate_time_offsets: bool,
    /// The sensor whose clock is the reference (default the first).
    pub time_reference: Option<String>,
    /// Known tracks.
    pub known_tracks: Option<KnownTracks>,
    /// Also report the smoothed tracks with their standard deviations.
    pub tracks: bool,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig {
            motion: Motion::None,
            process_noise: 1.0,
            scan_period_s: 1.0,
            estimate_time_offsets: false,
            time_reference: None,
            known_tracks: None,
            tracks: false,
        }
    }
}

impl MotionConfig {
    /// True when the estimate goes through the track blocks (a motion model or known
    /// tracks).
    pub fn is_active(&self) -> bool {
        self.motion != Motion::None || self.known_tracks.is_some()
    }

    /// Checks every value; errors name the field (`process_noise`, `scan_period_s`,
    /// `estimate_time_offsets`, `known_tracks`).
    pub fn check(&self) -> Result<()> {
        if !(self.process_noise.is_finite() && self.process_noise > 0.0) {
            return Err(invalid("process_noise", "must be a finite number > 0"));
        }
        if !(self.scan_period_s.is_finite() && self.scan_period_s > 0.0) {
            return Err(invalid("scan_period_s", "must be a finite number > 0"));
        }
        if self.estimate_time_offsets && self.motion == Motion::Ncv {
            return Err(invalid(
                "estimate_time_offsets",
                "is implemented with motion cv (and known tracks) only: with ncv a row \
                 taken at t − δ falls between the states, whose times and prior would move \
                 with δ",
            ));
        }
        if self.estimate_time_offsets && self.motion == Motion::None && self.known_tracks.is_none()
        {
            return Err(invalid(
                "estimate_time_offsets",
                "needs a motion model (cv) or known tracks to tie the clocks together",
            ));
        }
        Ok(())
    }
}

/// The smoothed state of one target at one of its times.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackPoint {
    /// The unit (target, time) in the input.
    pub unit: usize,
    /// Seconds on the measurements' time axis ([`Measurements::unit_time_s`]).
    pub time_s: f64,
    /// `(x, vx, y, vy)`.
    pub state: [f64; 4],
    /// Standard deviations of `(x, vx, y, vy)` (the biases' and offsets' uncertainty
    /// included).
    pub std: [f64; 4],
}

/// What an estimate with a motion model reports beyond the biases.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionDetails {
    /// The model of the targets that are not known.
    pub motion: Motion,
    /// Clock offsets per sensor, seconds (`Some(0)` for the reference; `None` when not
    /// estimated).
    pub time_offset_s: Vec<Option<f64>>,
    /// Their standard deviations (`Some(0)` for the reference).
    pub time_offset_std_s: Vec<Option<f64>>,
    /// The covariance of every global unknown (biases in radians, then offsets in
    /// seconds, in sensor order without the reference).
    pub covariance_global: DMatrix<f64>,
    /// Unknowns of the targets (4 per CV target, 4 per NCV time beyond the prior's
    /// equations: 4 per NCV target).
    pub target_parameters: usize,
    /// Targets used, and targets left out with too little data (fewer than two times or
    /// five rows).
    pub targets_used: usize,
    /// See [`MotionDetails::targets_used`].
    pub targets_dropped: usize,
    /// The smoothed tracks, when asked for ([`MotionConfig::tracks`]).
    pub tracks: Vec<TrackPoint>,
    /// Per measurement row (in the order of the measurements): its residual at the
    /// estimate, `wrap(z − β_i − h_i(p(t − δ_i)))`, radians; `NaN` for rows of targets left
    /// out (`motion_residuals.rs`).
    pub residual_rad: Vec<f64>,
    /// Per NCV target used: the first unit of each of its states (units closer in time
    /// than the merge window share a state, `track_ncv.rs`); empty for the other targets.
    pub ncv_states: Vec<Vec<usize>>,
}

/// Most restarts of the solver from its own converged solution (see [`estimate`]).
const MAX_RESTARTS: usize = 3;

/// Fewest rows of a target with a motion model (four unknowns and one for the biases).
const MIN_TARGET_ROWS: usize = 5;

/// Linear interpolation of a known track (sorted by time) at `t`: `(x, y, vx, vy)`, or
/// `None` outside its span.
fn interpolate(track: &[(f64, f64, f64)], t: f64) -> Option<[f64; 4]> {
    let k = track.partition_point(|p| p.0 < t);
    if k < track.len() && track[k].0 == t {
        let (a, b) = if k + 1 < track.len() {
            (track[k], track[k + 1])
        } else if k > 0 {
            (track[k - 1], track[k])
        } else {
            return Some([track[k].1, track[k].2, 0.0, 0.0]);
        };
        let d = b.0 - a.0;
        return Some([track[k].1, track[k].2, (b.1 - a.1) / d, (b.2 - a.2) / d]);
    }
    if k == 0 || k == track.len() {
        return None;
    }
    let (a, b) = (track[k - 1], track[k]);
    let d = b.0 - a.0;
    let f = (t - a.0) / d;
    Some([
        a.1 + f * (b.1 - a.1),
        a.2 + f * (b.2 - a.2),
        (b.1 - a.1) / d,
        (b.2 - a.2) / d,
    ])
}

/// The blocks of `m` under `cfg` (targets with too little data left out), and the number
/// of targets dropped.
pub(crate) fn build_tracks<'a>(
    cfg: &MotionConfig,
    sensors: &[Sensor],
    m: &'a Measurements,
    offset_of: Vec<u32>,
) -> Result<(Tracks<'a>, usize)> {
    let n = sensors.len();
    let ng = n + offset_of.iter().filter(|&&o| o != NO_OFFSET).count();
    let times: Vec<f64> = (0..m.n_units())
        .map(|u| m.unit_time_s(u, cfg.scan_period_s))
        .collect();
    let axis = m.time_axis();
    // Known tracks by label: (time s, x, y) sorted.
    let mut known_by: std::collections::HashMap<&str, Vec<(f64, f64, f64)>> = Default::default();
    let mut std_by: std::collections::HashMap<&str, Vec<(f64, f64, f64)>> = Default::default();
    if let Some(k) = &cfg.known_tracks {
        for p in &k.points {
            let t = match (p.at, axis) {
                (TimeKey::Scan(s), None) => s as f64 * cfg.scan_period_s,
                (TimeKey::Time(ts), Some(a)) => a.seconds(ts),
                (TimeKey::Scan(_), Some(_)) => {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("scan"),
                        "has scans but the measurements have times",
                    ));
                }
                (TimeKey::Time(_), None) => {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("time"),
                        "has times but the measurements have scans",
                    ));
                }
            };
            known_by
                .entry(p.target.as_str())
                .or_default()
                .push((t, p.x, p.y));
            if let Some((sx, sy)) = p.std {
                if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0) {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("std_x"),
                        format!(
                            "std_x, std_y ({sx}, {sy}) of target \"{}\" must be > 0",
                            p.target
                        ),
                    ));
                }
                std_by
                    .entry(p.target.as_str())
                    .or_default()
                    .push((t, sx, sy));
            }
        }
        for (label, v) in known_by.iter_mut() {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v.dedup_by(|b, a| a.0 == b.0);
            if let Some(sv) = std_by.get_mut(label) {
                sv.sort_by(|a, b| a.0.total_cmp(&b.0));
                sv.dedup_by(|b, a| a.0 == b.0);
                if sv.len() != v.len() {
                    return Err(Error::input(
                        "known_tracks",
                        None,
                        Some("std_x"),
                        format!("target \"{label}\" has std_x, std_y on some points only"),
                    ));
                }
            }
        }
        if cfg.estimate_time_offsets && !std_by.is_empty() {
            return Err(invalid(
                "estimate_time_offsets",
                "is not implemented with uncertain known tracks (std_x, std_y)",
            ));
        }
    }
    let mut known = vec![[0.0; 4]; if known_by.is_empty() { 0 } else { m.n_units() }];
    let mut known_std = vec![[0.0; 2]; if std_by.is_empty() { 0 } else { m.n_units() }];
    let keys = m.unit_keys();
    let offsets = m.offsets();
    let mut targets = Vec::new();
    let mut dropped = 0;
    let mut u = 0;
    while u < keys.len() {
        let t = keys[u].target;
        let mut end = u;
        while end < keys.len() && keys[end].target == t {
            end += 1;
        }
        let label = m.targets()[t as usize].as_str();
        let (kind, units) = match known_by.get(label) {
            Some(track) => {
                // The units inside the known span (contiguous: units are in time order).
                let inside: Vec<usize> = (u..end)
                    .filter(|&k| match interpolate(track, times[k]) {
                        Some(p) => {
                            known[k] = p;
                            true
                        }
                        None => false,
                    })
                    .collect();
                let kind = match std_by.get(label) {
                    Some(sv) => {
                        for &k in &inside {
                            // The std interpolated like the position (x, y ← std_x, std_y).
                            if let Some(v) = interpolate(sv, times[k]) {
                                known_std[k] = [v[0], v[1]];
                            }
                        }
                        TrackKind::KnownStd
                    }
                    None => TrackKind::Known,
                };
                match (inside.first(), inside.last()) {
                    (Some(&a), Some(&b)) => (kind, a..b + 1),
                    _ => (kind, u..u),
                }
            }
            None => match cfg.motion {
                Motion::Cv => (TrackKind::Cv, u..end),
                Motion::Ncv => (
                    TrackKind::Ncv {
                        q: cfg.process_noise,
                    },
                    u..end,
                ),
                Motion::None => {
                    return Err(invalid(
                        "known_tracks",
                        format!(
                            "have no points of target \"{label}\": give a motion model (cv or \
                             ncv) for the targets that are not known"
                        ),
                    ));
                }
            },
        };
        let rows = offsets[units.end] - offsets[units.start];
        let enough = match kind {
            TrackKind::Known | TrackKind::KnownStd => rows > 0,
            _ => units.len() >= 2 && rows >= MIN_TARGET_ROWS,
        };
        if enough {
            let t0 = units.clone().map(|k| times[k]).sum::<f64>() / units.len() as f64;
            // NCV: one state per unit until the start merges close times (track_ncv.rs).
            let (state_first, state_time) = match kind {
                TrackKind::Ncv { .. } => group_states(&times[units.clone()], units.start, &[]),
                _ => (Vec::new(), Vec::new()),
            };
            targets.push(TargetTrack {
                kind,
                units,
                t0,
                state_first,
                state_time,
            });
        } else {
            dropped += 1;
        }
        u = end;
    }
    let azimuths = m.azimuths_rad();
    let trig = azimuths.iter().map(|&z| crate::angle::sin_cos(z)).collect();
    Ok((
        Tracks {
            table: SensorTable::new(sensors),
            n,
            ng,
            newton: ng == n,
            offset_of,
            offsets,
            sensors: m.sensor_indices(),
            trig,
            times,
            known,
            known_std,
            targets,
        },
        dropped,
    ))
}

/// The offset index of every sensor: none without offsets; else every sensor but the
/// reference (the first, or [`MotionConfig::time_reference`]) in order.
fn offsets_of(mc: &MotionConfig, sensors: &[Sensor]) -> Result<Vec<u32>> {
    let reference = match &mc.time_reference {
        Some(id) => sensors
            .iter()
            .position(|s| &s.id == id)
            .ok_or_else(|| invalid("time_reference", format!("no sensor has the id \"{id}\"")))?,
        None => 0,
    };
    let mut offset_of = vec![NO_OFFSET; sensors.len()];
    if mc.estimate_time_offsets {
        let mut o = 0;
        for (i, slot) in offset_of.iter_mut().enumerate() {
            if i != reference {
                *slot = o;
                o += 1;
            }
        }
    }
    Ok(offset_of)
}

/// The reduced information of every global unknown at the true positions `positions` (one
/// per unit of `m`), for the bound (math.md §11): CV states are the least-squares
/// constant-velocity fit of each target's positions, NCV states the positions themselves
/// (velocities do not enter the information). Returns the information, the offset index of
/// every sensor and the number of units used.
pub(crate) fn information_at_truth(
    sensors: &[Sensor],
    m: &Measurements,
    positions: &[Point],
    cfg: &MotionConfig,
) -> Result<(DMatrix<f64>, Vec<u32>, usize)> {
    let offset_of = offsets_of(cfg, sensors)?;
    let (mut tracks, _) = build_tracks(cfg, sensors, m, offset_of.clone())?;
    let (n, ng) = (tracks.n, tracks.ng);
    let mut sums = super::block::Sums::new(ng);
    let mut v = vec![0.0; n];
    let mut units = 0;
    for j in 0..tracks.targets.len() {
        let tr = tracks.targets[j].clone();
        units += tr.units.len();
        let s: Vec<V4> = match tr.kind {
            TrackKind::Known => Vec::new(),
            TrackKind::KnownStd => tr
                .units
                .clone()
                .map(|u| [positions[u].x, 0.0, positions[u].y, 0.0])
                .collect(),
            TrackKind::Ncv { q } => {
                super::motion_start::merge_ncv_states(&mut tracks, j, q, &|u| positions[u]);
                let tr = &tracks.targets[j];
                (0..tr.n_states())
                    .map(|k| {
                        let r = tr.state_units(k);
                        let (a, b) = (r.start, r.end - 1);
                        let p = positions[a];
                        let (vx, vy) = if b > a {
                            let d = tracks.times[b] - tracks.times[a];
                            ((positions[b].x - p.x) / d, (positions[b].y - p.y) / d)
                        } else {
                            // A state of one unit: its velocity does not enter.
                            (0.0, 0.0)
                        };
                        [p.x, vx, p.y, vy]
                    })
                    .collect()
            }
            TrackKind::Cv => {
                // Least squares of x = x0 + vx τ (and y) over the target's times.
                let k = tr.units.len() as f64;
                let (mut st, mut stt, mut sx, mut sxt, mut sy, mut syt) =
                    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for u in tr.units.clone() {
                    let tau = tracks.times[u] - tr.t0;
                    st += tau;
                    stt += tau * tau;
                    sx += positions[u].x;
                    sxt += positions[u].x * tau;
                    sy += positions[u].y;
                    syt += positions[u].y * tau;
                }
                let det = k * stt - st * st;
                let vx = (k * sxt - st * sx) / det;
                let vy = (k * syt - st * sy) / det;
                vec![[(sx - vx * st) / k, vx, (sy - vy * st) / k, vy]]
            }
        };
        let st = tracks.state(j, s, vec![0.0; ng - n]);
        for &i in super::block::NuisanceBlocks::sensors(&tracks, &st) {
            v[i as usize] += tracks.table.w[i as usize];
        }
        let mut work = super::block::NuisanceBlocks::work(&tracks, std::slice::from_ref(&st));
        super::block::NuisanceBlocks::information(&tracks, &st, &mut work, &mut sums);
    }
    let s = &sums.s;
    let mut info = DMatrix::from_fn(ng, ng, |a, b| s[a.min(b) * ng + a.max(b)]);
    for i in 0..n {
        info[(i, i)] += v[i];
    }
    Ok((info, offset_of, units))
}

/// Names of the global unknowns for the observability messages: the sensors, then
/// "time offset of …".
pub(crate) fn global_names(sensors: &[Sensor], offset_of: &[u32]) -> Vec<Sensor> {
    let mut names = sensors.to_vec();
    for (i, &o) in offset_of.iter().enumerate() {
        if o != NO_OFFSET {
            let mut s = sensors[i].clone();
            s.id = format!("time offset of {}", sensors[i].id);
            names.push(s);
        }
    }
    names
}

/// Exact ML with the motion options of `cfg` (see the module docs).
pub(crate) fn estimate(cfg: &MlConfig, sensors: &[Sensor], m: &Measurements) -> Result<Estimate> {
    let mc = &cfg.motion;
    mc.check()?;
    if m.n_sensors() != sensors.len() {
        return Err(invalid(
            "sensors",
            format!(
                "the measurements refer to {} sensors but {} were given",
                m.n_sensors(),
                sensors.len()
            ),
        ));
    }
    validate_sensors(sensors, "sensors")?;
    let n = sensors.len();
    let offset_of = offsets_of(mc, sensors)?;
    let (mut tracks, mut dropped) = build_tracks(mc, sensors, m, offset_of.clone())?;
    // The start (math.md §11): β₀, then every target fitted alone at β₀; a target whose
    // bearings do not determine its track is left out.
    let (mut beta0, mut start_positions) =
        super::motion_start::start_biases(cfg, sensors, m, &tracks);
    if mc.motion == Motion::Ncv && start_positions.is_none() {
        // No per-scan estimate: the CV estimate starts NCV (math.md §11, "Start").
        if let Some((b, p)) = cv_start(cfg, sensors, m) {
            beta0 = b;
            start_positions = Some(p);
        }
    }
    let mut starts = Vec::with_capacity(tracks.targets.len());
    let mut kept = Vec::with_capacity(tracks.targets.len());
    for j in 0..tracks.targets.len() {
        let from_positions = start_positions
            .as_deref()
            .and_then(|p| super::motion_start::start_from_positions(&mut tracks, j, p));
        // Starts from the pseudo-linear fit are refined at β₀ before the joint iteration;
        // those from an estimate's positions are already next to it.
        let refine = from_positions.is_none();
        let start =
            from_positions.or_else(|| super::motion_start::start_state(&mut tracks, j, &beta0));
        match start {
            Some(s) => {
                starts.push((s, refine));
                kept.push(tracks.targets[j].clone());
            }
            None => dropped += 1,
        }
    }
    tracks.targets = kept;
    if tracks.targets.is_empty() {
        return Err(Error::NotObservable {
            reason: "no target has enough data for the motion model (at least two times and \
                     five rows each)"
                .into(),
            condition_number: None,
        });
    }
    let ng = tracks.ng;
    let names = global_names(sensors, &offset_of);

    let refine: Vec<bool> = starts.iter().map(|s| s.1).collect();
    let states: Vec<TrackState> = starts
        .into_iter()
        .enumerate()
        .map(|(j, s)| tracks.state(j, s.0, vec![0.0; ng - n]))
        .collect();
    let mut global0 = beta0.clone();
    global0.resize(ng, 0.0);
    let mut rows: Vec<Row> = tracks.rows();
    for (r, b) in rows.iter_mut().zip(&beta0) {
        (r.sb, r.cb) = b.sin_cos();
    }
    let parallel = m.len() >= cfg.parallel_threshold_units && tracks.targets.len() > 1;
    let mut states = states;
    {
        use rayon::prelude::*;
        let go = |(st, &r): (&mut TrackState, &bool)| {
            if r {
                super::motion_start::refine_at_fixed_biases(&tracks, st, &rows)
            }
        };
        if parallel {
            states.par_iter_mut().zip(refine.par_iter()).for_each(go);
        } else {
            states.iter_mut().zip(refine.iter()).for_each(go);
        }
    }
    let mut ev = Evaluator::new(&tracks, &states, ng, parallel);
    let settings = solver::Settings {
        max_iterations: cfg.max_iterations,
        step_tolerance_rad: cfg.step_tolerance_rad,
        cost_tolerance: cfg.cost_tolerance,
        initial_damping: cfg.initial_damping,
        fast: !cfg.damp_positions,
    };
    let solver = solver::Solver::new(&mut ev, states, global0, rows, settings, Vec::new(), 0)
        .ok_or_else(|| Error::NotObservable {
            reason: "the start of the tracks gives a non-finite cost (a target's track is not \
                     determined by its bearings)"
                .into(),
            condition_number: None,
        })?;
    covariance_from_information(&solver.information(), &names, cfg.min_reciprocal_condition)?;
    let mut sol = solver.run();
    // Restart from a converged solution in the fast mode: in the damped mode a weakly
    // determined direction is damped by `λ·diag`, far above its curvature, and the step
    // test can pass while that direction is still off (seen on random NCV cases at
    // 1e-8°). The restart's first, undamped step checks the point; it converges at once
    // where the point is right.
    for _ in 0..MAX_RESTARTS {
        if sol.termination != Termination::Converged {
            break;
        }
        let before = sol.iterations;
        let mut rows = tracks.rows();
        for (r, b) in rows.iter_mut().zip(&sol.beta) {
            (r.sb, r.cb) = b.sin_cos();
        }
        let Some(again) = solver::Solver::new(
            &mut ev,
            sol.states,
            sol.beta,
            rows,
            settings,
            sol.history,
            sol.iterations,
        ) else {
            return Err(Error::NotObservable {
                reason: "the estimate's tracks give a non-finite cost".into(),
                condition_number: None,
            });
        };
        sol = again.run();
        if sol.iterations == before {
            break;
        }
    }
    let cov_g =
        covariance_from_information(&sol.information, &names, cfg.min_reciprocal_condition)?;
    let covariance_rad2 = cov_g.view((0, 0), (n, n)).into_owned();

    let mut time_offset_s = vec![None; n];
    let mut time_offset_std_s = vec![None; n];
    if mc.estimate_time_offsets {
        for i in 0..n {
            match offset_of[i] {
                NO_OFFSET => {
                    time_offset_s[i] = Some(0.0);
                    time_offset_std_s[i] = Some(0.0);
                }
                o => {
                    let g = n + o as usize;
                    time_offset_s[i] = Some(sol.beta[g]);
                    time_offset_std_s[i] = Some(cov_g[(g, g)].max(0.0).sqrt());
                }
            }
        }
    }
    let mut positions: Vec<Option<Point>> = vec![None; m.n_units()];
    let mut units_used = 0;
    let mut measurements_used = 0;
    let mut target_parameters = 0;
    for st in &sol.states {
        let tr = &tracks.targets[st.target as usize];
        units_used += tr.units.len();
        measurements_used += tracks.target_rows(st.target as usize).len();
        // A known target's uncertain positions add as many prior equations as unknowns.
        if !matches!(tr.kind, TrackKind::Known | TrackKind::KnownStd) {
            target_parameters += 4;
        }
        for (k, unit) in tr.units.clone().enumerate() {
            positions[unit] = Some(match tr.kind {
                TrackKind::Cv => {
                    let s = st.s[0];
                    let tau = tracks.times[unit] - tr.t0;
                    Point::new(s[0] + s[1] * tau, s[2] + s[3] * tau)
                }
                TrackKind::Ncv { .. } => {
                    let _ = k;
                    let (sk, tau) = ncv_state_of(tr, &tracks.times, &st.s, unit);
                    Point::new(sk[0] + tau * sk[1], sk[2] + tau * sk[3])
                }
                TrackKind::Known => Point::new(tracks.known[unit][0], tracks.known[unit][1]),
                TrackKind::KnownStd => Point::new(st.s[k][0], st.s[k][2]),
            });
        }
    }
    let track_points = if mc.tracks {
        super::motion_tracks::smoothed(&tracks, &sol.states, &cov_g)
    } else {
        Vec::new()
    };
    let residual_rad = super::motion_residuals::row_residuals(
        &tracks,
        &sol.states,
        sol.beta.as_slice(),
        sensors,
        m,
    );
    let bias: Vec<f64> = sol.beta[..n].to_vec();
    let mut warnings = Vec::new();
    if dropped > 0 {
        warnings.push(format!(
            "{dropped} target(s) left out: too little data for the motion model (at least two \
             times and five rows each) or bearings that do not determine the track"
        ));
    }
    Ok(Estimate {
        method: Method::Ml,
        bias_rad: DVector::from_vec(bias),
        covariance_rad2,
        termination: sol.termination,
        iterations: sol.iterations,
        units_used,
        measurements_used,
        positions,
        history_rad: sol
            .history
            .iter()
            .map(|h| h.rows(0, n).into_owned())
            .collect(),
        cost: Some(sol.cost),
        warnings,
        details: MethodDetails::Ml(MlDetails {
            two_stages: false,
            global_search: false,
            condition_number: crate::information::scaled_condition_number(&sol.information),
            downweighted: Vec::new(),
            motion: Some(Box::new(MotionDetails {
                motion: mc.motion,
                time_offset_s,
                time_offset_std_s,
                covariance_global: cov_g,
                target_parameters,
                targets_used: tracks.targets.len(),
                targets_dropped: dropped,
                tracks: track_points,
                residual_rad,
                ncv_states: sol
                    .states
                    .iter()
                    .map(|st| {
                        let f = &tracks.targets[st.target as usize].state_first;
                        f.iter()
                            .take(f.len().saturating_sub(1))
                            .map(|&u| u as usize)
                            .collect()
                    })
                    .collect(),
            })),
        }),
    })
}

/// The per-scan estimate that gives the start biases where scans exist.
pub(crate) fn per_scan_start(
    cfg: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
) -> Option<(Vec<f64>, Vec<Option<Point>>)> {
    let plain = MlEstimator::with_config(MlConfig {
        motion: MotionConfig::default(),
        ..cfg.clone()
    });
    plain
        .estimate(sensors, m)
        .ok()
        .filter(|e| e.converged())
        .map(|e| (e.bias_rad.as_slice().to_vec(), e.positions))
}

/// Largest `χ²/dof` of a CV estimate that starts an NCV one.
const CV_START_MAX_CHI2: f64 = 3.0;

/// The motion details of an estimate.
fn motion_details_of(e: &Estimate) -> Option<&MotionDetails> {
    match &e.details {
        MethodDetails::Ml(d) => d.motion.as_deref(),
        _ => None,
    }
}

/// The CV estimate that starts an NCV one on data without scans: its biases and positions.
fn cv_start(
    cfg: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
) -> Option<(Vec<f64>, Vec<Option<Point>>)> {
    let cv = MlConfig {
        motion: MotionConfig {
            motion: Motion::Cv,
            tracks: false,
            ..cfg.motion.clone()
        },
        ..cfg.clone()
    };
    // Only a CV fit that explains the bearings (χ²/dof ≤ CV_START_MAX_CHI2): on a
    // manoeuvring target it can fall into a false minimum (a track parked on a sensor).
    let e = estimate(&cv, sensors, m).ok()?;
    let dof = e.measurements_used as f64
        - motion_details_of(&e)?.target_parameters as f64
        - sensors.len() as f64;
    (dof > 0.0 && e.cost? <= CV_START_MAX_CHI2 * dof)
        .then(|| (e.bias_rad.as_slice().to_vec(), e.positions))
}

/// The NCV state holding `unit` and the unit's time after that state's.
pub(crate) fn ncv_state_of(tr: &TargetTrack, times: &[f64], s: &[V4], unit: usize) -> (V4, f64) {
    let k = tr.state_first.partition_point(|&f| f as usize <= unit) - 1;
    (s[k], times[unit] - tr.state_time[k])
}

/// `V4` of a CV state at `tau` seconds from its reference time: `(x, vx, y, vy)`.
pub(crate) fn cv_at(s: &V4, tau: f64) -> V4 {
    [s[0] + s[1] * tau, s[1], s[2] + s[3] * tau, s[3]]
}

//! Clock offsets with the NCV model (math.md §11, "Clock offsets with NCV"): the states
//! sit at the rows' times, so an offset moves rows between the states and changes the
//! prior's time steps. The estimate is the fixed point of
//!
//! ```text
//! δ ← δ + Δ(δ),   Δ = I_δδ·β⁻¹ g_δ   (the clock score test at the NCV estimate of the rows re-timed by δ)
//! ```
//!
//! from the CV estimate's offsets: each pass re-times every row to `t − δ_i` on the
//! reference clock, estimates NCV there without offsets, and takes the joint Gauss–Newton
//! step of the offsets from the score test (`score.rs`); Broyden's method on `Δ(δ) = 0`
//! speeds the passes up. At the fixed point every offset's score is zero. The states at the
//! rows' own times follow part of a clock's move, so the covariance is not the linearised
//! model's joint information (which `crlb` gives at the truth): it is taken from the
//! response `S = ∂Δ/∂δ` of the step, by one more estimate per offset
//! ([`response_covariance`]). The result is reported on the user's rows: every per-row
//! field of the re-timed estimate is mapped back to the measurements given, and a unit's
//! position and track point are at its stamped time on the reference clock (as with CV),
//! interpolated between the re-timed units of its target around it.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use crate::error::Result;
use crate::estimator::{Estimate, MethodDetails, Termination};
use crate::geometry::Point;
use crate::measurements::{Measurements, Record, RecordStations};
use crate::ml::MlConfig;
use crate::ml::motion::estimate::JointCovariance;
use crate::motion::{GlobalCovariance, Motion, MotionConfig, MotionDetails};
use crate::sensor::Sensor;
use crate::time::{TimeAxis, TimeFormat, Timestamp};
use crate::warning::{Warning, WarningCode};

/// Most passes of the fixed point.
const MAX_PASSES: usize = 30;

/// The largest Broyden step, in plain score steps.
const MAX_STEP_GROWTH: f64 = 4.0;

/// A pass ends the iteration when every offset's step is below this share of its
/// standard deviation.
const STEP_TOLERANCE_STD: f64 = 1e-2;

/// Measurements re-timed to the reference clock: every row of sensor `i` at `t − δ_i`
/// (scans at `t = scan · scan_period_s`, on a time axis of seconds from 0). Returns them
/// and, per row of the result, the row of `m` it came from.
pub(crate) fn retimed(
    m: &Measurements,
    delta_s: &[f64],
    scan_period_s: f64,
) -> (Measurements, Vec<usize>) {
    let axis = m.time_axis();
    let ns_per_key = if axis.is_some() {
        1
    } else {
        (scan_period_s * 1e9).round() as i64
    };
    let mut records = Vec::with_capacity(m.len());
    let mut stations = Vec::with_capacity(m.len());
    let mut source = HashMap::with_capacity(m.len());
    let mut row = 0;
    for u in m.units() {
        let label = &m.targets()[u.key.target as usize];
        for (k, (&s, &z)) in u.sensors.iter().zip(u.azimuth_rad).enumerate() {
            let scan = u.key.scan * ns_per_key - (delta_s[s as usize] * 1e9).round() as i64;
            source.insert((u.key.target, scan, s), row);
            records.push(Record {
                target: label.clone(),
                scan,
                sensor: s as usize,
                azimuth_rad: z,
            });
            stations.push(u.stations[k]);
            row += 1;
        }
    }
    let at = m.has_stations().then(|| RecordStations {
        index: stations,
        table: m.stations().to_vec(),
    });
    // One sensor's rows keep their order and distinct times: no duplicate can arise.
    let mt = Measurements::from_records_at(m.n_sensors(), &records, at.as_ref())
        .expect("re-timing keeps one sensor's rows apart")
        .with_time_axis(Some(axis.unwrap_or(TimeAxis {
            epoch: Timestamp(0),
            format: TimeFormat::Seconds,
        })));
    // The target indices of `mt` in `m`'s (both by label).
    let target_of: Vec<u32> = mt
        .targets()
        .iter()
        .map(|t| {
            m.targets()
                .iter()
                .position(|l| l == t)
                .expect("a target of m") as u32
        })
        .collect();
    let mut map = Vec::with_capacity(mt.len());
    for u in mt.units() {
        let target = target_of[u.key.target as usize];
        for &s in u.sensors {
            map.push(source[&(target, u.key.scan, s)]);
        }
    }
    (mt, map)
}

/// The clock offsets of the CV estimate with offsets where it fits (zero elsewhere).
fn cv_offsets(cfg: &MlConfig, sensors: &[Sensor], m: &Measurements) -> Vec<f64> {
    let cv = MlConfig {
        motion: MotionConfig {
            motion: Motion::Cv,
            tracks: false,
            leverages: false,
            ..cfg.motion.clone()
        },
        ..cfg.clone()
    };
    use crate::ml::motion::estimate::{CV_START_MAX_CHI2, estimate, motion_details_of};
    // Only a CV fit that explains the bearings (χ²/dof ≤ CV_START_MAX_CHI2, as the CV start
    // of NCV): a manoeuvring target's CV fit can put the clocks tens of seconds off.
    let offsets = estimate(&cv, sensors, m).ok().and_then(|e| {
        let md = motion_details_of(&e)?;
        let dof = e.measurements_used as f64
            - md.target_parameters as f64
            - sensors.len() as f64
            - md.time_offset_s.iter().flatten().count() as f64;
        let plausible = e.converged() && dof > 0.0 && e.cost? <= CV_START_MAX_CHI2 * dof;
        plausible.then(|| md.time_offset_s.clone())
    });
    match offsets {
        Some(o) => o.into_iter().map(|d| d.unwrap_or(0.0)).collect(),
        None => vec![0.0; sensors.len()],
    }
}

/// Exact ML with NCV and clock offsets (module docs).
pub(crate) fn estimate(cfg: &MlConfig, sensors: &[Sensor], m: &Measurements) -> Result<Estimate> {
    let n = sensors.len();
    let mut delta = cv_offsets(cfg, sensors, m);
    let plain = MlConfig {
        motion: MotionConfig {
            estimate_time_offsets: false,
            ..cfg.motion.clone()
        },
        ..cfg.clone()
    };
    let mut iterations = 0;
    let mut settled = false;
    let mut last = None;
    // The offsets the data determine (a score test each); the others stay at zero.
    let mut free: Vec<usize> = Vec::new();
    // Broyden's method on the score step s(δ) = 0 (its Jacobian starts at −I: the first
    // pass is the plain step).
    let mut jac: Option<DMatrix<f64>> = None;
    let mut previous: Option<(DVector<f64>, DVector<f64>)> = None;
    for pass in 0..MAX_PASSES {
        let (mt, map) = retimed(m, &delta, cfg.motion.scan_period_s);
        let (e, joint) = match crate::ml::motion::estimate::estimate_joint(&plain, sensors, &mt) {
            Ok(r) => r,
            // A step too far for the tracks: halve it, and start the Jacobian again.
            Err(_) if previous.is_some() => {
                let (x0, _) = previous.as_ref().expect("a previous pass");
                for (a, &i) in free.iter().enumerate() {
                    delta[i] = 0.5 * (delta[i] + x0[a]);
                }
                jac = None;
                continue;
            }
            Err(e) => return Err(e),
        };
        iterations += e.iterations;
        if pass == 0 {
            free = (0..n).filter(|&i| clock_tests(&e)[i].is_some()).collect();
        }
        let (step, done) = score_step(&e, &free);
        last = Some((e, joint, mt, map));
        if done {
            settled = true;
            break;
        }
        let x = DVector::from_iterator(free.len(), free.iter().map(|&i| delta[i]));
        let k = free.len();
        let j = jac.get_or_insert_with(|| -DMatrix::identity(k, k));
        if let Some((x0, s0)) = &previous {
            // J += (Δs − J Δx) Δxᵀ / (Δxᵀ Δx).
            let dx = &x - x0;
            let ds = &step - s0;
            let den = dx.dot(&dx);
            if den > 0.0 {
                *j += (&ds - &*j * &dx) * dx.transpose() / den;
            }
        }
        // A step at most MAX_STEP_GROWTH times the plain one: where the tracks follow a
        // clock's move, `S` is near singular and its secant estimate is rough.
        let mut dx = match j.clone().try_inverse() {
            Some(inv) => -(inv * &step),
            None => step.clone(),
        };
        let limit = MAX_STEP_GROWTH * step.norm();
        if dx.norm() > limit {
            dx *= limit / dx.norm();
        }
        previous = Some((x, step));
        for (a, &i) in free.iter().enumerate() {
            delta[i] += dx[a];
        }
    }
    let (e, joint, mt, map) = last.expect("at least one pass");
    // The covariance from the re-timed estimates' response; where that cannot be had
    // (not settled, or a response that is singular), the linearised model's, which
    // understates the offsets' spread: a warning says so.
    let response = match &joint {
        Some(j) if settled => {
            response_covariance(&plain, sensors, m, &delta, &free, &e, j.clone())?
        }
        _ => None,
    };
    let linearised = response.is_none();
    let mut e = on_the_rows_given(
        e,
        response.or(joint),
        &delta,
        &mt,
        &map,
        m,
        cfg.motion.scan_period_s,
        n,
        iterations,
        settled,
    );
    if linearised && settled {
        e.warnings.push(Warning::new(
            WarningCode::NotConverged,
            "the clock offsets' response to a move of the rows in time could not be \
             measured (math.md §11, \"Clock offsets with NCV\"): the standard deviations are \
             the linearised model's, which understates the offsets' spread",
        ));
    }
    Ok(e)
}

/// The clock score tests of a re-timed estimate.
fn clock_tests(e: &Estimate) -> Vec<Option<crate::motion::ScoreTest>> {
    match &e.details {
        MethodDetails::Ml(d) => d.motion.as_ref().map(|md| md.clock_offset_tests.clone()),
        _ => None,
    }
    .unwrap_or_default()
}

/// The score step `s = I_δδ·β⁻¹ g_δ` of the offsets `free` at a re-timed estimate, and
/// whether the estimate converged with every step below [`STEP_TOLERANCE_STD`] of its
/// standard deviation.
fn score_step(e: &Estimate, free: &[usize]) -> (DVector<f64>, bool) {
    let tests = clock_tests(e);
    let mut done = e.converged();
    let mut step = DVector::zeros(free.len());
    for (a, &i) in free.iter().enumerate() {
        match tests.get(i).copied().flatten() {
            Some(t) => {
                step[a] = t.size;
                done &= t.size.abs() <= STEP_TOLERANCE_STD * t.std;
            }
            None => done = false,
        }
    }
    (step, done)
}

/// The covariance of the biases and offsets at the fixed point (math.md §11, "Clock
/// offsets with NCV"). It takes the score `g` of the offsets as the score of the re-timed
/// profile likelihood, whose information is its own response `Â = −∂g/∂δ = −C_δ⁻¹ S`
/// (`S = ∂Δ/∂δ`, `C_δ` the offsets' block of `joint`, the linearised model's covariance at
/// the tracks): `Cov(δ̂) = −S⁻¹ C_δ`, symmetrised (measured over 60 seeds of `async_four`,
/// the offsets' stds are still about 1.37× too narrow). The biases are the re-timed estimate's,
/// `β̂ = β̂(δ̂)`, with `C_β` its covariance at fixed offsets: `Cov(β̂) = C_β + B Cov(δ̂) Bᵀ`
/// and `Cov(β̂, δ̂) = B Cov(δ̂)`, `B = ∂β̂/∂δ`. `S` and `B` are forward differences, one more
/// estimate per offset with a step of one standard deviation. Where the states followed
/// no part of a move of the rows, `S = −I` and this is `joint`. `None` where a moved
/// estimate does not converge or `S` is singular.
#[allow(clippy::too_many_arguments)]
fn response_covariance(
    plain: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
    delta: &[f64],
    free: &[usize],
    e: &Estimate,
    joint: JointCovariance,
) -> Result<Option<JointCovariance>> {
    let n = sensors.len();
    let (cov, offset_of) = joint;
    let k = free.len();
    let index: Vec<usize> = free.iter().map(|&i| n + offset_of[i] as usize).collect();
    let (s0, _) = score_step(e, free);
    let mut sj = DMatrix::zeros(k, k);
    let mut bj = DMatrix::zeros(n, k);
    for (a, &i) in free.iter().enumerate() {
        let h = cov[(index[a], index[a])].sqrt().max(1e-3);
        let mut moved = delta.to_vec();
        moved[i] += h;
        let (mt, _) = retimed(m, &moved, plain.motion.scan_period_s);
        let (e1, _) = crate::ml::motion::estimate::estimate_joint(plain, sensors, &mt)?;
        if !e1.converged() {
            return Ok(None);
        }
        let (s1, _) = score_step(&e1, free);
        sj.set_column(a, &((s1 - &s0) / h));
        bj.set_column(a, &((&e1.bias_rad - &e.bias_rad) / h));
    }
    let Some(si) = sj.try_inverse() else {
        return Ok(None);
    };
    let c_delta = DMatrix::from_fn(k, k, |a, b| cov[(index[a], index[b])]);
    let m_delta = -(&si * c_delta);
    let cov_delta = (&m_delta + m_delta.transpose()) * 0.5;
    let cov_beta = &e.covariance_rad2 + &bj * &cov_delta * bj.transpose();
    let cross = &bj * &cov_delta;
    let mut out = DMatrix::zeros(cov.nrows(), cov.ncols());
    for r in 0..n {
        for c in 0..n {
            out[(r, c)] = cov_beta[(r, c)];
        }
        for (a, &ia) in index.iter().enumerate() {
            out[(r, ia)] = cross[(r, a)];
            out[(ia, r)] = cross[(r, a)];
        }
    }
    for (a, &ia) in index.iter().enumerate() {
        for (b, &ib) in index.iter().enumerate() {
            out[(ia, ib)] = cov_delta[(a, b)];
        }
    }
    Ok(Some((out, offset_of)))
}

/// The re-timed estimate `e` reported on the rows of `m` (`map`: every row of `mt`'s row of
/// `m`), with the offsets `delta`, the joint covariance `joint` of biases and offsets, the
/// iterations of every pass, and a warning when the offsets did not settle.
#[allow(clippy::too_many_arguments)]
fn on_the_rows_given(
    mut e: Estimate,
    joint: Option<JointCovariance>,
    delta: &[f64],
    mt: &Measurements,
    map: &[usize],
    m: &Measurements,
    scan_period_s: f64,
    n: usize,
    iterations: usize,
    settled: bool,
) -> Estimate {
    e.iterations = iterations;
    if !settled && e.termination == Termination::Converged {
        e.termination = Termination::MaxIterations;
    }
    if !settled {
        e.warnings.push(Warning::new(
            WarningCode::NotConverged,
            format!(
                "the clock offsets did not settle in {MAX_PASSES} passes of the NCV estimate \
                 (math.md §11, \"Clock offsets with NCV\"): they and the biases may be off"
            ),
        ));
    }
    // The unit of `m` each unit of `mt` comes from (its first row's).
    let unit_of_row: Vec<usize> = (0..m.n_units())
        .flat_map(|u| std::iter::repeat_n(u, m.offsets()[u + 1] - m.offsets()[u]))
        .collect();
    let unit_of: Vec<usize> = (0..mt.n_units())
        .map(|u| unit_of_row[map[mt.offsets()[u]]])
        .collect();
    // A unit of `m` is at its stamped time on the reference clock (as CV with offsets puts
    // it): its position and track are interpolated there between the re-timed units of
    // its target around it.
    let time_m = |u: usize| m.unit_time_s(u, scan_period_s);
    let mut by_target: HashMap<&str, Vec<(f64, [f64; 2])>> = HashMap::new();
    for (u, p) in e.positions.iter().enumerate() {
        if let Some(p) = p {
            by_target
                .entry(mt.target_label(mt.unit_keys()[u]))
                .or_default()
                .push((mt.unit_time_s(u, 1.0), [p.x, p.y]));
        }
    }
    e.positions = (0..m.n_units())
        .map(|u| {
            let points = by_target.get(m.target_label(m.unit_keys()[u]))?;
            interpolate(points, time_m(u)).map(|p| Point::new(p[0], p[1]))
        })
        .collect();
    let per_row = |v: &[f64]| -> Vec<f64> {
        if v.is_empty() {
            return Vec::new();
        }
        let mut out = vec![f64::NAN; m.len()];
        for (j, &x) in v.iter().enumerate() {
            out[map[j]] = x;
        }
        out
    };
    if let MethodDetails::Ml(d) = &mut e.details {
        for w in &mut d.downweighted {
            w.unit = unit_of[w.unit];
        }
        if let Some(md) = d.motion.as_deref_mut() {
            md.residual_rad = per_row(&md.residual_rad);
            md.leverage = per_row(&md.leverage);
            let mut tracks: HashMap<&str, Vec<(f64, [f64; 8])>> = HashMap::new();
            for t in &md.tracks {
                let mut v = [0.0; 8];
                v[..4].copy_from_slice(&t.state);
                v[4..].copy_from_slice(&t.std);
                tracks
                    .entry(mt.target_label(mt.unit_keys()[t.unit]))
                    .or_default()
                    .push((t.time_s, v));
            }
            md.tracks = (0..m.n_units())
                .filter_map(|u| {
                    let points = tracks.get(m.target_label(m.unit_keys()[u]))?;
                    let v = interpolate(points, time_m(u))?;
                    Some(crate::motion::TrackPoint {
                        unit: u,
                        time_s: time_m(u),
                        state: [v[0], v[1], v[2], v[3]],
                        std: [v[4], v[5], v[6], v[7]],
                    })
                })
                .collect();
            for states in &mut md.ncv_states {
                for u in states.iter_mut() {
                    *u = unit_of[*u];
                }
            }
            md.clock_offset_tests = vec![None; n];
            offsets_into(md, &mut e.covariance_rad2, joint, delta, n);
        }
    }
    e
}

/// Linear interpolation at `t` between `(time, value)` points in time order (the end
/// values beyond them); `None` without points.
fn interpolate<const K: usize>(points: &[(f64, [f64; K])], t: f64) -> Option<[f64; K]> {
    let k = points.partition_point(|p| p.0 <= t);
    if k == 0 || k == points.len() {
        return points.get(k.saturating_sub(1)).map(|p| p.1);
    }
    let (a, b) = (&points[k - 1], &points[k]);
    let w = if b.0 > a.0 {
        (t - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(std::array::from_fn(|i| a.1[i] + w * (b.1[i] - a.1[i])))
}

/// The offsets and the joint covariance into the details and the biases' covariance.
fn offsets_into(
    md: &mut MotionDetails,
    bias_cov: &mut DMatrix<f64>,
    joint: Option<JointCovariance>,
    delta: &[f64],
    n: usize,
) {
    md.time_offset_s = delta.iter().map(|&d| Some(d)).collect();
    md.time_offset_std_s = vec![Some(0.0); n];
    let Some((cov, offset_of)) = joint else {
        md.time_offset_std_s = vec![None; n];
        return;
    };
    for (std, &o) in md.time_offset_std_s.iter_mut().zip(&offset_of) {
        if o != crate::nuisance::track::NO_OFFSET {
            let o = n + o as usize;
            *std = Some(cov[(o, o)].max(0.0).sqrt());
        }
    }
    *bias_cov = cov.view((0, 0), (n, n)).into_owned();
    md.covariance = GlobalCovariance::from_joint(&cov, n);
}

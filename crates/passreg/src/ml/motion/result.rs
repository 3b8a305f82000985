//! The [`Estimate`] of exact ML with a motion model from the solver's solution (math.md
//! §11): the biases and their covariance, the clock offsets with their standard deviations
//! ("Clock offsets"), every unit's position on its target's track, the smoothed tracks
//! ("Tracks out", `tracks.rs`), every row's residual (`residuals.rs`) and the
//! [`MotionDetails`]; and the position of a CV or NCV state at a time.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};

use crate::estimator::{Estimate, Method, MethodDetails, MlDetails};
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::ml::solver::Solution;
use crate::motion::{GlobalCovariance, MotionConfig, MotionDetails};
use crate::nuisance::mat4::V4;
use crate::nuisance::track::{NO_OFFSET, TargetTrack, TrackKind, TrackState, Tracks};
use crate::sensor::Sensor;
use crate::warning::{Warning, WarningCode};

/// The estimate at the solution `sol` of the blocks `tracks`, with `cov_g` the covariance of
/// every global unknown (biases, then offsets), `offset_of` the offset index of every
/// sensor, `dropped` the targets left out and `clock_offset_tests` the score tests of the
/// offsets not estimated (`score.rs`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn estimate_of(
    mc: &MotionConfig,
    sensors: &[Sensor],
    m: &Measurements,
    tracks: &Tracks<'_>,
    sol: Solution<TrackState>,
    cov_g: DMatrix<f64>,
    offset_of: &[u32],
    dropped: usize,
    clock_offset_tests: Vec<Option<crate::motion::ScoreTest>>,
) -> Estimate {
    let n = sensors.len();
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
            positions[unit] = Some(track_point(tracks, st, k, unit, 0.0).0);
        }
    }
    let track_points = if mc.tracks {
        crate::ml::motion::tracks::smoothed(tracks, &sol.states, &cov_g)
    } else {
        Vec::new()
    };
    let residual_rad =
        crate::ml::motion::residuals::row_residuals(tracks, &sol.states, sol.beta.as_slice(), m);
    let bias: Vec<f64> = sol.beta[..n].to_vec();
    let ncv = mc.motion == crate::motion::Motion::Ncv;
    let leverage = if mc.leverages || ncv {
        crate::ml::motion::leverage::row_leverages(
            tracks,
            &sol.states,
            sol.beta.as_slice(),
            &cov_g,
            m.len(),
        )
    } else {
        Vec::new()
    };
    let sigma_scale_tests = {
        let (mut chi2, mut rows) = (vec![0.0; n], vec![0usize; n]);
        for (&i, &r) in m.sensor_indices().iter().zip(&residual_rad) {
            if r.is_finite() {
                let i = i as usize;
                chi2[i] += r * r / (sensors[i].sigma_rad * sensors[i].sigma_rad);
                rows[i] += 1;
            }
        }
        // Each sensor's share of the residual degrees of freedom (score.rs): NCV's from the
        // leverages; CV's and known tracks' in proportion to the rows, `n_i (1 − p/N)`, the
        // same whether the leverages are computed or not.
        let nu = if ncv {
            crate::motion::residual_dof(&leverage, m.sensor_indices(), n)
        } else {
            let p = (target_parameters + sol.beta.len()) as f64;
            let total = rows.iter().sum::<usize>().max(1) as f64;
            rows.iter().map(|&k| k as f64 * (1.0 - p / total)).collect()
        };
        crate::ml::motion::score::sigma_scale_tests(&chi2, &nu, ncv)
    };
    let mut warnings = Vec::new();
    if dropped > 0 {
        warnings.push(Warning::new(
            WarningCode::TargetsLeftOut,
            format!(
                "{dropped} target(s) left out: too little data for the motion model (at least two \
             times and five rows each) or bearings that do not determine the track"
            ),
        ));
    }
    Estimate {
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
            curvature_rad2: None,
            motion: Some(Box::new(MotionDetails {
                motion: mc.motion,
                time_offset_s,
                time_offset_std_s,
                covariance: GlobalCovariance::from_joint(&cov_g, n),
                target_parameters,
                targets_used: tracks.targets.len(),
                targets_dropped: dropped,
                tracks: track_points,
                residual_rad,
                leverage,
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
                time_reference: mc
                    .time_reference
                    .as_ref()
                    .and_then(|id| sensors.iter().position(|s| &s.id == id))
                    .unwrap_or(0),
                clock_offset_tests,
                sigma_scale_tests,
            })),
        }),
    }
}

/// Where target state `st` puts the `k`-th unit of its track, `unit`, for a row whose
/// clock is `delta` seconds off (math.md §11: the row was taken at `t − δ`), and the
/// target's velocity there: CV at `t − δ`; NCV at its state's position and velocity (the
/// state times are the stamped ones); a known track its known point moved back by `δ v`;
/// an uncertain known position its estimate (no velocity: a nuisance per unit).
pub(crate) fn track_point(
    tracks: &Tracks<'_>,
    st: &TrackState,
    k: usize,
    unit: usize,
    delta: f64,
) -> (Point, Option<Point>) {
    let tr = &tracks.targets[st.target as usize];
    match tr.kind {
        TrackKind::Cv => {
            let s = st.s[0];
            let tau = tracks.times[unit] - delta - tr.t0;
            let v = Point::new(s[1], s[3]);
            (Point::new(s[0] + s[1] * tau, s[2] + s[3] * tau), Some(v))
        }
        TrackKind::Ncv { .. } => {
            let (s, tau) = ncv_state_of(tr, &tracks.times, &st.s, unit);
            let v = Point::new(s[1], s[3]);
            (Point::new(s[0] + tau * s[1], s[2] + tau * s[3]), Some(v))
        }
        TrackKind::Known => {
            let kn = tracks.known[unit];
            let v = Point::new(kn[2], kn[3]);
            (
                Point::new(kn[0] - delta * kn[2], kn[1] - delta * kn[3]),
                Some(v),
            )
        }
        TrackKind::KnownStd => (Point::new(st.s[k][0], st.s[k][2]), None),
    }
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

//! The estimate of exact ML with a motion model (math.md §11): the checks, the track blocks,
//! the start (β₀ from the per-scan estimate, or for NCV without scans from a CV estimate;
//! math.md §11 "Start"), the Levenberg–Marquardt solver over the track blocks with its
//! restarts, and the covariance of the global unknowns; `result.rs` turns the
//! solution into the [`Estimate`].

use crate::config::invalid;
use crate::error::{Error, Result};
use crate::estimator::{Estimate, Estimator, MethodDetails, Termination};
use crate::geometry::Point;
use crate::information::covariance_from_information;
use crate::measurements::Measurements;
use crate::ml::evaluate::Evaluator;
use crate::ml::globals::{AzimuthBiases, BiasPrior, ClockOffsets, Globals, MAX_BEARING_RATE};
use crate::ml::{MlConfig, MlEstimator, solver};
use crate::motion::{Motion, MotionConfig, MotionDetails};
use crate::nuisance::build::{build_tracks, global_names, offsets_of};
use crate::nuisance::track::TrackState;
use crate::sensor::{Sensor, validate_sensors};
use nalgebra::DMatrix;

/// Most restarts of the solver from its own converged solution (see [`estimate`]).
const MAX_RESTARTS: usize = 3;

/// Exact ML with the motion options of `cfg` (see the module docs); NCV with clock
/// offsets is `ncv_clocks.rs`'s fixed point over this estimate.
pub(crate) fn estimate(cfg: &MlConfig, sensors: &[Sensor], m: &Measurements) -> Result<Estimate> {
    cfg.motion.check()?;
    if cfg.motion.motion == Motion::Ncv && cfg.motion.estimate_time_offsets {
        return crate::ml::motion::ncv_clocks::estimate(cfg, sensors, m);
    }
    estimate_joint(cfg, sensors, m).map(|e| e.0)
}

/// The covariance of the biases and every clock offset from their joint information at an
/// estimate without offsets (the score tests' information, `score.rs`), and each sensor's
/// offset index in it.
pub(crate) type JointCovariance = (DMatrix<f64>, Vec<u32>);

/// [`estimate`] without its NCV branch; with the clock score tests (timestamped data
/// without offsets) also the covariance of the biases and every offset from their joint
/// information at the estimate (`None` where it is singular), with each sensor's offset
/// index.
pub(crate) fn estimate_joint(
    cfg: &MlConfig,
    sensors: &[Sensor],
    m: &Measurements,
) -> Result<(Estimate, Option<JointCovariance>)> {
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
        crate::ml::motion::start::start_biases(cfg, sensors, m, &tracks);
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
            .and_then(|p| crate::ml::motion::start::start_from_positions(&mut tracks, j, p));
        // Starts from the pseudo-linear fit are refined at β₀ before the joint iteration;
        // those from an estimate's positions are already next to it.
        let refine = from_positions.is_none();
        let start = from_positions
            .or_else(|| crate::ml::motion::start::start_state(&mut tracks, j, &beta0));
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
    let mut biases = AzimuthBiases::new(sensors, cfg.step_tolerance_rad);
    biases.prior = BiasPrior::of(sensors, cfg.bias_prior_std_rad);
    let clocks = ClockOffsets {
        names: names[n..].iter().map(|s| s.id.clone()).collect(),
        tolerance_s: cfg.step_tolerance_rad / MAX_BEARING_RATE,
    };
    let globals = Globals::new(vec![&biases, &clocks]);
    // The covariance's labels are the blocks' names.
    let mut names = names;
    for (s, name) in names.iter_mut().zip(globals.names()) {
        s.id = name;
    }
    let mut rows = tracks.rows();
    globals.apply(&global0, &mut rows);
    let parallel = m.len() >= cfg.parallel_threshold_units && tracks.targets.len() > 1;
    let mut states = states;
    {
        use rayon::prelude::*;
        let go = |(st, &r): (&mut TrackState, &bool)| {
            if r {
                crate::ml::motion::start::refine_at_fixed_biases(&tracks, st, &rows)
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
        cost_tolerance: cfg.cost_tolerance,
        initial_damping: cfg.initial_damping,
        fast: !cfg.damp_positions,
    };
    let solver = solver::Solver::new(
        &mut ev,
        &globals,
        states,
        global0,
        rows,
        settings,
        Vec::new(),
        0,
    )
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
        let rows = tracks.rows();
        let Some(again) = solver::Solver::new(
            &mut ev,
            &globals,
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
    // Was a clock offset left out? (math.md §11, "Score tests"; timestamped data only: rows
    // of one scan share their time by construction.)
    let (clock_tests, joint) = if !mc.estimate_time_offsets && m.time_axis().is_some() && n >= 2 {
        let all = MotionConfig {
            estimate_time_offsets: true,
            ..mc.clone()
        };
        let prior = biases.prior.as_ref().map(|p| p.weight.as_slice());
        let beta = &sol.beta.as_slice()[..n];
        let (tests, info, all_offsets) = crate::ml::motion::score::clock_offset_tests(
            &mut tracks,
            &sol.states,
            beta,
            offsets_of(&all, sensors)?,
            prior,
        );
        let names = global_names(sensors, &all_offsets);
        let joint = covariance_from_information(&info, &names, cfg.min_reciprocal_condition)
            .ok()
            .map(|c| (c, all_offsets));
        (tests, joint)
    } else {
        (vec![None; n], None)
    };
    let e = crate::ml::motion::result::estimate_of(
        mc,
        sensors,
        m,
        &tracks,
        sol,
        cov_g,
        &offset_of,
        dropped,
        clock_tests,
    );
    Ok((e, joint))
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
pub(crate) const CV_START_MAX_CHI2: f64 = 3.0;

/// The motion details of an estimate.
pub(crate) fn motion_details_of(e: &Estimate) -> Option<&MotionDetails> {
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

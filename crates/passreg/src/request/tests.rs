//! The command policy: the notices and errors in both spellings (the command line's texts
//! are those its tests and users see), and which option applies where.

use super::*;
use crate::estimator::Method;
use crate::motion::Motion;

const F: Spelling = Spelling::Flag;
const K: Spelling = Spelling::Keyword;

fn estimate_request(method: Method) -> EstimateRequest {
    EstimateRequest::new(method)
}

#[test]
fn options_the_method_does_not_use_give_notices_in_the_commands_order() {
    let mut r = estimate_request(Method::Ml);
    r.options.min_crossing_deg = Some(20.0);
    r.options.primary = Some(vec!["A".into(), "B".into()]);
    r.options.epsilon_deg = Some(0.01);
    r.options.max_iterations = Some(3);
    let plan = r.plan().unwrap();
    let ids: Vec<OptionId> = plan_notices(&plan).iter().map(|n| n.option).collect();
    assert_eq!(
        ids,
        [
            OptionId::EpsilonDeg,
            OptionId::Primary,
            OptionId::MinCrossingDeg
        ]
    );
    let n = &plan_notices(&plan)[0];
    assert_eq!(
        n.message(F),
        "--epsilon-deg does not apply to --method ml (exact ML); ignored"
    );
    assert_eq!(
        n.message(K),
        "epsilon_deg does not apply to method \"ml\" (exact ML); ignored"
    );
    assert_eq!(n.code().as_str(), "option_not_applicable");
    // The MLRs use them; the modified MLR alone γ_min.
    r.method = Method::Mlr;
    let plan = r.plan().unwrap();
    let ids: Vec<OptionId> = plan_notices(&plan).iter().map(|n| n.option).collect();
    assert_eq!(ids, [OptionId::MinCrossingDeg]);
    r.method = Method::Mmlr;
    assert!(plan_notices(&r.plan().unwrap()).is_empty());
    // Exact ML's motion options, for an MLR.
    let mut r = estimate_request(Method::Mmlr);
    r.options.motion.process_noise = Some(1.0);
    r.options.motion.estimate_time_offsets = true;
    let msgs: Vec<String> = plan_notices(&r.plan().unwrap())
        .iter()
        .map(|n| n.message(F))
        .collect();
    assert_eq!(
        msgs,
        [
            "--process-noise does not apply to --method mmlr (modified MLR); ignored",
            "--estimate-time-offsets does not apply to --method mmlr (modified MLR); ignored"
        ]
    );
}

fn plan_notices<'a>(plan: &'a estimate::EstimatePlan<'_>) -> &'a [Notice] {
    plan.notices()
}

#[test]
fn refused_combinations_name_the_options_in_each_spelling() {
    let mut r = estimate_request(Method::Mlr);
    r.options.motion.motion = Some(Motion::Cv);
    let e = r.plan().unwrap_err();
    assert_eq!(
        e.message(F),
        "--motion cv is implemented for --method ml only (exact ML over the tracks), not \
         --method mlr"
    );
    assert_eq!(
        e.message(K),
        "motion cv is implemented for method \"ml\" only (exact ML over the tracks), not \
         method \"mlr\""
    );
    assert_eq!(e.option(), Some(OptionId::Motion));
    assert!(e.is_input_error());
    let mut r = estimate_request(Method::Mmlr);
    r.known_tracks = true;
    assert!(
        r.plan()
            .unwrap_err()
            .message(F)
            .starts_with("--known-tracks is implemented")
    );
    let mut r = estimate_request(Method::Ml);
    r.known_tracks = true;
    r.positions = true;
    assert_eq!(
        r.plan().unwrap_err().message(F),
        "--positions does not apply with a motion model or known tracks (the positions are \
         the tracks: use --tracks)"
    );
    assert_eq!(
        r.plan().unwrap_err().message(K),
        "positions() does not apply with a motion model or known tracks (the positions are \
         the tracks: use tracks())"
    );
    r.positions = false;
    // The noise estimate reads the rows' leverages at the tracks (math.md §11).
    r.estimate_sigma = true;
    assert!(r.plan().is_ok());
    let mut r = estimate_request(Method::Ml);
    r.tracks = true;
    assert_eq!(
        r.plan().unwrap_err().message(F),
        "--tracks needs a motion model (--motion cv or ncv) or known tracks: without one \
         there are no tracks (--positions writes the per-unit positions)"
    );
    let mut r = estimate_request(Method::Ml);
    r.options.motion.motion = Some(Motion::Ncv);
    let e = r.plan().unwrap_err();
    assert!(
        e.message(F)
            .starts_with("--motion ncv needs --process-noise Q: ")
    );
    assert!(
        e.message(K)
            .starts_with("motion ncv needs process_noise Q: ")
    );
    assert_eq!(
        RequestError::RunsZero.message(F),
        "--runs must be at least 1"
    );
    assert_eq!(
        RequestError::OffsetsNeedMotion.message(K),
        "estimate_time_offsets needs a motion model (motion cv) to tie the clocks together"
    );
    let lib = RequestError::from(crate::Error::InvalidParameter {
        name: "epsilon_rad".into(),
        message: "must be positive".into(),
    });
    assert_eq!(
        lib.message(F),
        "invalid parameter --epsilon-deg: must be positive"
    );
    assert_eq!(
        lib.message(K),
        "invalid parameter epsilon_deg: must be positive"
    );
    assert_eq!(lib.option(), Some(OptionId::EpsilonDeg));
}

#[test]
fn motion_options_that_do_not_apply_are_ignored_with_a_notice() {
    let m = MotionOptions {
        motion: Some(Motion::Cv),
        process_noise: Some(2.0),
        scan_period: Some(3.0),
        estimate_time_offsets: false,
        time_reference: Some("B".into()),
    };
    let (config, notices) = m.resolve(true, false).unwrap();
    assert_eq!(config.process_noise, 1.0);
    assert_eq!(config.scan_period_s, 3.0);
    assert_eq!(config.time_reference, None);
    let msgs: Vec<String> = notices.iter().map(|n| n.message(F)).collect();
    assert_eq!(
        msgs,
        [
            "--process-noise applies to --motion ncv only (not --motion cv); ignored",
            "--scan-period applies to a scan column; the data have times; ignored",
            "--time-reference applies with --estimate-time-offsets; ignored"
        ]
    );
    let msgs: Vec<String> = notices.iter().map(|n| n.message(K)).collect();
    assert_eq!(
        msgs[0],
        "process_noise applies to motion ncv only (not motion cv); ignored"
    );
    let plain = MotionOptions {
        scan_period: Some(2.0),
        ..Default::default()
    };
    let (_, notices) = plain.resolve(false, false).unwrap();
    assert_eq!(
        notices[0].message(F),
        "--scan-period applies with a motion model (--motion cv or ncv) or known tracks; \
         ignored"
    );
    // Known tracks use the options as a motion model does.
    assert!(plain.resolve(false, true).unwrap().1.is_empty());
}

#[test]
fn a_monte_carlo_experiment_names_the_options_none_of_its_methods_uses() {
    let options = EstimatorOptions {
        epsilon_deg: Some(0.01),
        min_crossing_deg: Some(20.0),
        ..Default::default()
    };
    let msgs: Vec<String> = options
        .left_out_by(&[Method::Ml])
        .iter()
        .map(|n| n.message(F))
        .collect();
    assert_eq!(
        msgs,
        [
            "--epsilon-deg applies to mlr and mmlr only, which --methods leaves out; ignored",
            "--min-crossing-deg applies to mmlr only, which --methods leaves out; ignored"
        ]
    );
    assert_eq!(options.left_out_by(&[Method::Mlr]).len(), 1);
    assert!(options.left_out_by(&[Method::Mmlr]).is_empty());
    let scenario = crate::scenario::Scenario::paper();
    let request = MonteCarloRequest {
        runs: 2,
        seed: 1,
        methods: vec![Method::Mlr, Method::Ml, Method::Mlr],
        scan_step: 0,
        options: EstimatorOptions {
            motion: MotionOptions {
                motion: Some(Motion::Cv),
                ..Default::default()
            },
            ..options
        },
    };
    let e = request.resolve(&scenario).unwrap();
    assert_eq!(e.methods, [Method::Mlr, Method::Ml]);
    let msgs: Vec<String> = e.notices.iter().map(|n| n.message(K)).collect();
    assert_eq!(
        msgs,
        [
            "motion cv applies to ml only; mlr and mmlr estimate with a free position per scan",
            "min_crossing_deg applies to mmlr only, which methods leaves out; ignored"
        ]
    );
    assert_eq!(e.block.min_crossing_deg, 20.0);
    assert_eq!(e.settings.epsilon_rad, 0.01f64.to_radians());
    let none = MonteCarloRequest { runs: 0, ..request };
    assert_eq!(none.check().unwrap_err().option(), Some(OptionId::Runs));
}

#[test]
fn the_estimate_steps_resolve_the_settings_and_the_time_tolerance() {
    let scenario = crate::scenario::Scenario::paper();
    let sim = crate::simulation::simulate(&scenario, &mut crate::simulation::run_rng(1, 0));
    let mut r = estimate_request(Method::Mlr);
    r.options.primary = Some(vec!["B".into(), "C".into()]);
    r.options.epsilon_deg = Some(0.0107);
    r.time_tolerance = Some(0.5);
    let plan = r.plan().unwrap();
    assert_eq!(plan.read_options.time_tolerance_s, Some(0.5));
    let resolved = plan.resolve(&sim.sensors, &sim.measurements, None).unwrap();
    assert_eq!(resolved.settings.primary, Some((1, 2)));
    assert_eq!(resolved.settings.epsilon_rad, 0.0107f64.to_radians());
    // Scans: the tolerance does not apply.
    assert_eq!(resolved.time_tolerance_s, None);
    assert_eq!(
        resolved.notices[0].message(F),
        "--time-tolerance applies to a time column; the measurements have scans; ignored"
    );
    let out = resolved.run(&sim.sensors, &sim.measurements, 0.0).unwrap();
    assert_eq!(
        out.warnings(K)[0].message(),
        "time_tolerance applies to a time column; the measurements have scans; ignored"
    );
    let report = out.report(&sim.sensors, &sim.measurements, F);
    assert_eq!(report.diagnostics.warnings, out.warnings(F));
    assert_eq!(
        report.settings.unwrap().primary,
        Some(["B".into(), "C".into()])
    );
    // A bad value is the library's error, named by the option.
    r.options.primary = Some(vec!["B".into(), "B".into()]);
    let e = r
        .plan()
        .unwrap()
        .resolve(&sim.sensors, &sim.measurements, None)
        .unwrap_err();
    assert!(
        e.message(K).starts_with("invalid parameter primary: "),
        "{}",
        e.message(K)
    );
}

#[test]
fn simulate_warns_of_a_time_format_for_scans() {
    let scenario = crate::scenario::Scenario::paper();
    let s = simulate::simulation(&scenario, 1, crate::time::TimeFormat::Iso, F);
    assert_eq!(
        crate::warning::messages(&s.warnings),
        [
            "--time-format applies to scenarios in continuous time; scenario paper has scans; \
          ignored"
        ]
    );
    assert_eq!(s.warnings[0].code().as_str(), "option_not_applicable");
    let s = simulate::simulation(&scenario, 1, crate::time::TimeFormat::Seconds, K);
    assert!(s.warnings.is_empty());
}

#[test]
fn the_option_lists_are_those_of_each_command() {
    let names = |l: &[OptionId]| l.iter().map(|o| o.name()).collect::<Vec<_>>().join(" ");
    assert_eq!(
        names(EstimateRequest::OPTIONS),
        "epsilon_deg max_iterations min_crossing_deg primary motion process_noise \
         scan_period estimate_time_offsets time_reference time_tolerance known_tracks beacons \
         platforms estimate_sigma robust strict bias_prior_std_deg angle_unit bearing_convention \
         north date"
    );
    assert!(
        EstimatorOptions::OPTIONS
            .iter()
            .chain(&MotionOptions::OPTIONS)
            .all(|o| EstimateRequest::OPTIONS.contains(o))
    );
}

/// The policy reads the methods' capabilities, not their names: for every registered
/// method, and for a method only this test knows (with every capability off), each
/// method-specific option given yields a notice exactly when its capability is off, and a
/// motion model is refused exactly when the method has no motion capability.
#[test]
fn the_policy_follows_the_capabilities_of_the_description() {
    use crate::estimator::{Capabilities, MethodDescription};
    static NONE: MethodDescription = MethodDescription {
        name: "none",
        label: "a method that can do nothing",
        summary: "",
        math_section: "§0",
        default_max_iterations: 1,
        capabilities: Capabilities {
            uses_start: false,
            has_cost: false,
            stopping_threshold: false,
            primary_pair: false,
            min_crossing: false,
            motion: false,
            robust: false,
            bias_prior: false,
        },
    };
    let unregistered = Method::new(&NONE);
    let capability = |id: OptionId, c: &Capabilities| match id {
        OptionId::EpsilonDeg => c.stopping_threshold,
        OptionId::Primary => c.primary_pair,
        OptionId::MinCrossingDeg => c.min_crossing,
        _ => c.motion,
    };
    for method in Method::all().chain([unregistered]) {
        let mut r = estimate_request(method);
        r.options.epsilon_deg = Some(0.01);
        r.options.primary = Some(vec!["A".into(), "B".into()]);
        r.options.min_crossing_deg = Some(20.0);
        r.options.motion.process_noise = Some(1.0);
        r.options.motion.scan_period = Some(2.0);
        r.options.motion.estimate_time_offsets = true;
        r.options.motion.time_reference = Some("A".into());
        let c = method.capabilities();
        let want: Vec<OptionId> = [
            OptionId::EpsilonDeg,
            OptionId::Primary,
            OptionId::MinCrossingDeg,
            OptionId::ProcessNoise,
            OptionId::ScanPeriod,
            OptionId::EstimateTimeOffsets,
            OptionId::TimeReference,
        ]
        .into_iter()
        .filter(|&id| !capability(id, c))
        .collect();
        let notices = r.options.not_for_method(method);
        let got: Vec<OptionId> = notices.iter().map(|n| n.option).collect();
        assert_eq!(got, want, "{method}");
        for n in &notices {
            let d = method.description();
            assert!(
                n.message(F).ends_with(&format!(
                    "does not apply to --method {} ({}); ignored",
                    d.name, d.label
                )),
                "{}",
                n.message(F)
            );
        }
        let mut m = estimate_request(method);
        m.options.motion.motion = Some(Motion::Cv);
        assert_eq!(m.plan().is_err(), !c.motion, "{method}");
    }
    // Which registered methods an option applies to comes from the same flags.
    for id in OptionId::ALL {
        let users: Vec<Method> = Method::all().filter(|&m| id.applies_to(m)).collect();
        let all = users.len() == Method::all().len();
        assert_eq!(id.used_by(), (!all).then_some(users), "{id:?}");
    }
    assert_eq!(
        OptionId::EpsilonDeg.used_by(),
        Some(vec![Method::Mlr, Method::Mmlr])
    );
    assert_eq!(OptionId::MinCrossingDeg.used_by(), Some(vec![Method::Mmlr]));
    assert_eq!(OptionId::ScanPeriod.used_by(), Some(vec![Method::Ml]));
    assert_eq!(OptionId::MaxIterations.used_by(), None);
}

/// The χ² warning names the noise estimate as each front end spells it (issue 21); other
/// warnings stay as they are.
#[test]
fn chi2_warning_names_the_option_of_each_front_end() {
    use crate::warning::{Warning, WarningCode};
    let w = Warning::new(WarningCode::Chi2High, "too large");
    assert_eq!(
        spelled(&w, Spelling::Flag, true).message(),
        "too large (--estimate-sigma estimates each sensor's noise from the residuals)"
    );
    assert_eq!(
        spelled(&w, Spelling::Keyword, true).message(),
        "too large (estimate_sigma estimates each sensor's noise from the residuals)"
    );
    // With a motion model (or with the noise estimate made) it is not named.
    assert_eq!(spelled(&w, Spelling::Flag, false), w);
    let other = Warning::new(WarningCode::LargeStd, "large");
    assert_eq!(spelled(&other, Spelling::Keyword, true), other);
}

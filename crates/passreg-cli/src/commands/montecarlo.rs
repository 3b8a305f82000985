//! `passreg montecarlo`: Monte Carlo runs of a scenario with several estimators, as a
//! table or as JSON (the library's [`MonteCarloReport`] plus the settings used).

use clap::ArgMatches;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use passreg::montecarlo::{MonteCarloConfig, MonteCarloReport, run_monte_carlo};
use passreg::report::MonteCarloSettings;
use passreg::scenario::load_scenario;
use passreg::settings::{EstimatorSettings, build_estimators};

use super::estimate::given;
use crate::cli::{Format, MontecarloArgs};
use crate::output::{Ui, UsageError, emit};

/// Runs the command; returns the exit status.
pub fn run(args: MontecarloArgs, ui: &Ui, matches: Option<&ArgMatches>) -> anyhow::Result<i32> {
    if args.runs == 0 {
        return Err(UsageError("--runs must be at least 1".into()).into());
    }
    let mut methods: Vec<passreg::Method> = args.methods.iter().map(|&m| m.into()).collect();
    let mut seen = Vec::new();
    methods.retain(|m| {
        let new = !seen.contains(m);
        seen.push(*m);
        new
    });
    let scenario = load_scenario(&args.scenario)?;
    let mut settings = EstimatorSettings::for_scenario(&scenario);
    if let Some(e) = args.epsilon_deg {
        settings.epsilon_rad = e.to_radians();
    }
    settings.min_crossing_rad = args.min_crossing_deg.to_radians();
    settings.robust = args.robust;
    // The motion model of exact ML and of the bound (math.md §11).
    let timed = scenario.clocks.is_some();
    let (motion, motion_warnings) =
        crate::motion::motion_config(&args.motion, matches, timed, false)?;
    settings.motion = motion.clone();
    let epsilon_rad = settings.epsilon_rad;
    let estimators = build_estimators(&methods, &settings)?;
    let config = MonteCarloConfig {
        runs: args.runs,
        seed: args.seed,
        scan_step: (args.scan_step > 0).then_some(args.scan_step),
        iteration_curve: true,
        keep_runs: false,
        motion: motion.clone(),
    };

    let mut warnings = motion_warnings;
    if motion.motion != passreg::motion::Motion::None
        && methods.iter().any(|&m| m != passreg::Method::Ml)
    {
        warnings.push(format!(
            "--motion {} applies to ml only; mlr and mmlr estimate with a free position per \
             scan",
            motion.motion.name()
        ));
    }
    let has = |m: passreg::Method| methods.contains(&m);
    if given(matches, "epsilon_deg") && !has(passreg::Method::Mlr) && !has(passreg::Method::Mmlr) {
        warnings.push(
            "--epsilon-deg applies to mlr and mmlr only, which --methods leaves out; ignored"
                .to_string(),
        );
    }
    if given(matches, "min_crossing_deg") && !has(passreg::Method::Mmlr) {
        warnings.push(
            "--min-crossing-deg applies to mmlr only, which --methods leaves out; ignored"
                .to_string(),
        );
    }

    let bar = if ui.progress() {
        let b = ProgressBar::with_draw_target(Some(args.runs as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs ({eta})")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(format!("montecarlo {}", scenario.name));
        b
    } else {
        ProgressBar::hidden()
    };
    let tick = |_: usize| bar.inc(1);
    let report = run_monte_carlo(&scenario, &estimators, &config, Some(&tick));
    bar.finish_and_clear();
    let report = report?;
    if let Some(why) = report.every_estimate_failed() {
        return Err(UsageError(format!("every estimate of every run failed: {why}")).into());
    }
    warnings.extend(report.warnings(&methods));
    let text = match args.report.format {
        Format::Json => {
            let mut v = serde_json::to_value(&report)?;
            v["settings"] = serde_json::to_value(
                MonteCarloSettings::new(&methods, &settings, args.min_crossing_deg, args.scan_step)
                    .with_time(&settings, timed),
            )?;
            v["warnings"] = serde_json::json!(warnings);
            serde_json::to_string_pretty(&v)? + "\n"
        }
        Format::Text => text_report(&report, &methods, epsilon_rad.to_degrees()),
    };
    emit(&text, args.report.output.as_deref())?;
    for w in &warnings {
        ui.warn(w);
    }
    Ok(0)
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.decimals$}"),
        _ => "-".into(),
    }
}

/// The table: one row per method and sensor.
fn text_report(r: &MonteCarloReport, methods: &[passreg::Method], epsilon_deg: f64) -> String {
    let mut s = format!(
        "Monte Carlo: scenario {}, {} runs, seed {}, {} thread(s), {:.2} s (epsilon {} deg)\n",
        r.scenario, r.runs, r.seed, r.timings.threads, r.timings.total_s, epsilon_deg
    );
    if let Some(note) = &r.crlb.note {
        s.push_str(&format!("CRLB: {note}\n"));
    }
    s.push_str(&format!(
        "{:<6} {:<6} {:>9} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6} {:>6} {:>7} {:>9}\n",
        "method",
        "sensor",
        "mean_err",
        "std",
        "rmse",
        "sqrtCRB",
        "std/√CRLB",
        "nees",
        "conv%",
        "fail",
        "med_it",
        "us/est"
    ));
    s.push_str(&format!(
        "{:<6} {:<6} {:>9} {:>8} {:>8} {:>8}\n",
        "", "", "(deg)", "(deg)", "(deg)", "(deg)"
    ));
    for m in methods {
        let mr = &r.methods[m.name()];
        let t = &r.timings.methods[m.name()];
        for st in &mr.sensors {
            s.push_str(&format!(
                "{:<6} {:<6} {:>9} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6.1} {:>6} {:>7} {:>9.1}\n",
                m.name(),
                st.id,
                opt(st.mean_error_deg, 4),
                opt(st.std_deg, 4),
                opt(st.rmse_deg, 4),
                opt(st.crlb_std_deg, 4),
                opt(st.efficiency, 2),
                opt(st.nees, 2),
                100.0 * mr.convergence_rate,
                mr.failures,
                opt(mr.iterations.median, 1),
                t.mean_us
            ));
        }
    }
    s.push_str("NEES of the full vector (expected: the number of sensors):");
    for m in methods {
        s.push_str(&format!(
            " {} {}",
            m.name(),
            opt(r.methods[m.name()].nees, 2)
        ));
    }
    s.push('\n');
    s
}

//! `passreg montecarlo`: Monte Carlo runs of a scenario with several estimators, as a
//! table or as JSON (the library's [`MonteCarloReport`] plus the settings used).

use clap::ArgMatches;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use passreg::montecarlo::{MonteCarloReport, run_monte_carlo};
use passreg::scenario::load_scenario;

use crate::cli::{Format, MontecarloArgs};
use crate::output::{Ui, emit};
use crate::request::{SPELLING, montecarlo_request, refused};

/// Runs the command; returns the exit status.
pub fn run(args: MontecarloArgs, ui: &Ui, matches: &ArgMatches) -> anyhow::Result<i32> {
    let request = montecarlo_request(&args, matches);
    request.check().map_err(refused)?;
    let scenario = load_scenario(&args.scenario)?;
    let experiment = request.resolve(&scenario).map_err(refused)?;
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
    let e = &experiment;
    let report = run_monte_carlo(&scenario, &e.estimators, &e.config, Some(&tick));
    bar.finish_and_clear();
    let report = report?;
    // The JSON, or for the text its check that some estimate succeeded.
    let json = e.json(&report, SPELLING).map_err(refused)?;
    let warnings = e.warnings(&report, SPELLING);
    let text = match args.report.format {
        Format::Json => serde_json::to_string_pretty(&json)? + "\n",
        Format::Text => text_report(&report, &e.methods, e.settings.epsilon_rad.to_degrees()),
    };
    emit(&text, args.report.output.as_deref())?;
    for w in &warnings {
        ui.warn(w.message());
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

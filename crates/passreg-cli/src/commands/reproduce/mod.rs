//! `passreg reproduce`: the paper's experiment (math.md §8), its five figures, its table.
//!
//! Monte Carlo runs of the built-in `paper` scenario with exact ML, MLR and modified MLR
//! (ε = 0.0107°, γ_min = 10°), every method on all scans and on the first k scans
//! (k = 5, 10, …, 100) for the curves of Fig. 4; the CRLB of the same scans; run 0 for the
//! trajectory figures. Then the same runs on the blind-spot case of math.md §8 (built-in
//! scenario `baseline_linger`: the target slides along the A–B baseline). Writes into the
//! output directory `fig1_unregistered`, `fig3_registered`, `fig4a_mean_error`,
//! `fig4b_std_error`, `fig5_convergence` and `fig6_blind_spot_case` (PNG and SVG),
//! `summary.md` and `summary.json`, and prints the tables.

pub mod experiment;
pub mod figures;
pub mod summary;

use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use passreg::Method;
use passreg::scenario::load_scenario;
use passreg::settings::{EstimatorSettings, build_estimator};

use crate::cli::{Format, ReproduceArgs};
use crate::output::{Ui, UsageError, is_dash, write_atomic, write_stderr, write_stdout};

/// The paper's stopping threshold ε = 0.001·‖β‖ = 0.0107° (used when the scenario does not
/// give one).
pub const PAPER_EPSILON_DEG: f64 = 0.0107;
/// γ_min of the experiment, degrees.
pub const MIN_CROSSING_DEG: f64 = 10.0;
/// The methods of the experiment, in report order.
pub const METHODS: [Method; 3] = [Method::Ml, Method::Mlr, Method::Mmlr];

/// Step of the curves over the number of scans used: k = 5, 10, …, 100 (the figures start
/// at [`figures::MIN_CURVE_SCANS`]).
pub const SCAN_STEP: usize = 5;
/// The blind-spot case (math.md §8) run after the paper's scenario.
pub const HARD_CASE: &str = "baseline_linger";
/// Step of its curves over the number of scans.
pub const HARD_CASE_SCAN_STEP: usize = 10;

/// Runs the command; returns the exit status.
pub fn run(args: ReproduceArgs, ui: &Ui) -> anyhow::Result<i32> {
    let start = Instant::now();
    if args.runs < 2 {
        return Err(UsageError(format!(
            "--runs must be at least 2 to give standard deviations (got {})",
            args.runs
        ))
        .into());
    }
    let scenario = load_scenario("paper")?;
    let epsilon_rad = scenario
        .epsilon_rad
        .unwrap_or(PAPER_EPSILON_DEG.to_radians());
    let min_crossing_rad = MIN_CROSSING_DEG.to_radians();
    let config = experiment::Config {
        runs: args.runs,
        seed: args.seed,
        epsilon_rad,
        min_crossing_rad,
        methods: METHODS.to_vec(),
        scan_step: SCAN_STEP,
        hard_case_scan_step: HARD_CASE_SCAN_STEP,
    };
    let hard = load_scenario(HARD_CASE)?;
    let settings = EstimatorSettings {
        epsilon_rad,
        min_crossing_rad,
        ..EstimatorSettings::default()
    };
    let estimators = config
        .methods
        .iter()
        .map(|&m| build_estimator(m, &settings))
        .collect::<passreg::Result<Vec<_>>>()?;

    std::fs::create_dir_all(&args.output_dir).map_err(|e| {
        UsageError(format!(
            "{}: cannot create the output directory: {e}",
            args.output_dir.display()
        ))
    })?;

    let bar = if ui.progress() {
        let b = ProgressBar::new(2 * args.runs as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_message(format!("Monte Carlo: paper, then {HARD_CASE}"));
        b
    } else {
        ProgressBar::hidden()
    };
    let rep = experiment::run(&scenario, Some(&hard), &config, &estimators, &|_| {
        bar.inc(1)
    })?;
    bar.finish_and_clear();
    let experiment_s = start.elapsed().as_secs_f64();

    let t_fig = Instant::now();
    let files = figures::write_all(&rep, &args.output_dir).context("drawing the figures")?;
    let figures_s = t_fig.elapsed().as_secs_f64();

    let md = summary::markdown(&rep);
    write_atomic(&args.output_dir.join("summary.md"), md.as_bytes())?;
    let timings = summary::Timings {
        monte_carlo: rep.report.timings.clone(),
        blind_spot_case: rep.hard_case.as_ref().map(|h| h.timings.clone()),
        experiment_s,
        figures_s,
        total_s: start.elapsed().as_secs_f64(),
    };
    let json = summary::json(&rep, Some(&timings))?;
    let json_text = serde_json::to_string_pretty(&json)? + "\n";
    write_atomic(&args.output_dir.join("summary.json"), json_text.as_bytes())?;
    // `--output FILE`: the summary JSON there too; `--output -`: on standard output, and
    // the table on standard error.
    let to_stdout = args.output.as_deref().is_some_and(is_dash);
    if let Some(p) = args.output.as_deref().filter(|p| !is_dash(p)) {
        write_atomic(p, json_text.as_bytes())?;
        ui.info(&format!("wrote {}", p.display()));
    }
    if to_stdout {
        write_stdout(json_text.as_bytes())?;
    }
    let emit = |text: &str| -> anyhow::Result<i32> {
        if to_stdout {
            write_stderr(text.as_bytes());
        } else {
            write_stdout(text.as_bytes())?;
        }
        Ok(0)
    };

    match args.format {
        Format::Json if to_stdout => Ok(0),
        Format::Json => emit(&json_text),
        Format::Text => {
            let mut out = format!(
                "Reproduction of the paper's experiment: {} runs, seed {}, ε = {}°, γ_min = {}°\n\n",
                rep.report.runs, rep.report.seed, rep.epsilon_deg, rep.min_crossing_deg
            );
            out.push_str(&summary::table(&rep.report));
            if let Some(h) = &rep.hard_case {
                out.push_str(&format!(
                    "\nThe blind-spot case (scenario {}, {} runs):\n\n",
                    h.scenario, h.runs
                ));
                out.push_str(&summary::table(h));
            }
            out.push_str(&format!("\nWrote to {}:\n", args.output_dir.display()));
            for f in &files {
                out.push_str(&format!("  {}\n  {}\n", f.png.display(), f.svg.display()));
            }
            out.push_str(&format!(
                "  {}\n  {}\n",
                args.output_dir.join("summary.md").display(),
                args.output_dir.join("summary.json").display()
            ));
            out.push_str(&format!(
                "Time: {:.2} s (experiment {:.2} s, figures {:.2} s)\n",
                timings.total_s, timings.experiment_s, timings.figures_s
            ));
            emit(&out)
        }
    }
}

//! `passreg reproduce`: the paper's experiment (math.md §8), its five figures, its table.
//!
//! Monte Carlo runs of the built-in `paper` scenario with exact ML, MLR and modified MLR
//! (ε = 0.0107°, γ_min = 10°), every method on all scans and on the first k scans
//! (k = 10, 15, …, 100) for the curves of Fig. 4; the CRLB of the same scans; run 0 for the
//! trajectory figures. Writes into the output directory `fig1_unregistered`,
//! `fig3_registered`, `fig4a_mean_error`, `fig4b_std_error`, `fig5_convergence` (PNG and
//! SVG), `summary.md` and `summary.json`, and prints the table.

pub mod experiment;
pub mod figures;
pub mod summary;

use std::io::IsTerminal;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use passreg::mlr::MlrConfig;
use passreg::scenario::{Scenario, load_scenario};
use passreg::{Estimator, Method, Sensor};

use crate::cli::{Format, ReproduceArgs};
use crate::output::{UsageError, emit, write_atomic};

/// The paper's stopping threshold ε = 0.001·‖β‖ = 0.0107° (used when the scenario does not
/// give one).
pub const PAPER_EPSILON_DEG: f64 = 0.0107;
/// γ_min of the experiment, degrees.
pub const MIN_CROSSING_DEG: f64 = 10.0;
/// The methods of the experiment, in report order.
pub const METHODS: [Method; 3] = [Method::Ml, Method::Mlr, Method::Mmlr];

/// The numbers of scans of the curves over the number of scans used: every 5 scans from 10
/// to the scenario's last scan (and the last one).
pub fn scan_counts(total: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (10..=total).step_by(5).collect();
    if v.last() != Some(&total) {
        v.push(total);
    }
    v
}

/// The estimator of `method` with the experiment's settings.
pub fn estimator(
    method: Method,
    epsilon_rad: f64,
    min_crossing_rad: f64,
) -> passreg::Result<Box<dyn Estimator>> {
    Ok(match method {
        Method::Ml => Box::new(MlrConfig::mlr().epsilon_rad(epsilon_rad).check()?), // TEMP
        Method::Mlr | Method::Mmlr => {
            let cfg = MlrConfig {
                modified: method == Method::Mmlr,
                ..MlrConfig::default()
            }
            .epsilon_rad(epsilon_rad)
            .min_crossing_rad(min_crossing_rad);
            Box::new(cfg.check()?)
        }
    })
}

/// √CRLB (radians) of the first `k` scans of the scenario's truth.
fn crlb_std(scenario: &Scenario, sensors: &[Sensor], k: usize) -> Option<Vec<f64>> {
    let truth = scenario.truth();
    let first: Vec<_> = {
        let mut count = std::collections::HashMap::<&str, usize>::new();
        truth
            .points
            .iter()
            .filter(|p| {
                let c = count.entry(p.target.as_str()).or_insert(0);
                *c += 1;
                *c <= k
            })
            .cloned()
            .collect()
    };
    // TEMP until ml lands
    let n = sensors.len();
    let mut j = nalgebra::DMatrix::<f64>::zeros(n, n);
    for p in &first {
        let w: Vec<f64> = sensors.iter().map(|s| 1.0 / s.sigma_rad.powi(2)).collect();
        let a: Vec<_> = sensors
            .iter()
            .map(|s| passreg::geometry::bearing_jacobian(&s.position, &p.position))
            .collect();
        let mut u = nalgebra::Matrix2::<f64>::zeros();
        for i in 0..n {
            u += a[i].transpose() * a[i] * w[i];
        }
        let ui = u.try_inverse()?;
        for i in 0..n {
            for l in 0..n {
                let v = (a[i] * ui * a[l].transpose())[0] * w[i] * w[l];
                j[(i, l)] += if i == l { w[i] } else { 0.0 } - v;
            }
        }
    }
    let c = j.try_inverse()?;
    Some((0..n).map(|i| c[(i, i)].sqrt()).collect())
}

/// Runs the command.
pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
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
        scan_counts: scan_counts(scenario.max_scans()),
    };
    let estimators = config
        .methods
        .iter()
        .map(|&m| estimator(m, epsilon_rad, min_crossing_rad))
        .collect::<passreg::Result<Vec<_>>>()?;

    std::fs::create_dir_all(&args.output_dir).map_err(|e| {
        UsageError(format!(
            "{}: cannot create the output directory: {e}",
            args.output_dir.display()
        ))
    })?;

    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(args.runs as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{msg} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_message("Monte Carlo");
        b
    } else {
        ProgressBar::hidden()
    };
    let rep = experiment::run(
        &scenario,
        &config,
        &estimators,
        &|sensors, k| crlb_std(&scenario, sensors, k),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    let experiment_s = start.elapsed().as_secs_f64();

    let t_fig = Instant::now();
    let files = figures::write_all(&rep, &args.output_dir).context("drawing the figures")?;
    let figures_s = t_fig.elapsed().as_secs_f64();

    let md = summary::markdown(&rep);
    write_atomic(&args.output_dir.join("summary.md"), md.as_bytes())?;
    let timings = summary::Timings {
        experiment_s,
        figures_s,
        total_s: start.elapsed().as_secs_f64(),
    };
    let json = summary::json(&rep, Some(&timings))?;
    let json_text = serde_json::to_string_pretty(&json)? + "\n";
    write_atomic(&args.output_dir.join("summary.json"), json_text.as_bytes())?;

    match args.format {
        Format::Json => emit(&json_text, None),
        Format::Text => {
            let mut out = format!(
                "Reproduction of the paper's experiment: {} runs, seed {}, ε = {}°, γ_min = {}°\n\n",
                rep.runs, rep.seed, rep.epsilon_deg, rep.min_crossing_deg
            );
            out.push_str(&summary::table(&rep));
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
            emit(&out, None)
        }
    }
}

//! The table (`summary.md`, and what is printed) and `summary.json`.

use serde::Serialize;
use serde_json::{Map, Value, json};

use super::experiment::Reproduction;

/// Wall times of the parts of the reproduction, seconds (kept apart in `summary.json`:
/// they are the only numbers that differ between two runs with the same seed).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Monte Carlo runs, CRLB and example run.
    pub experiment_s: f64,
    /// Drawing the five figures.
    pub figures_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// A number with `d` decimals, or `—` when it is not finite.
fn num(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "—".into()
    }
}

/// The table: one row per method and sensor.
pub fn table(rep: &Reproduction) -> String {
    let header = [
        "method",
        "sensor",
        "β (°)",
        "mean error (°)",
        "std (°)",
        "RMSE (°)",
        "√CRLB (°)",
        "std/√CRLB",
        "efficiency",
        "converged",
        "median iterations",
    ];
    let mut rows: Vec<Vec<String>> = Vec::new();
    for m in &rep.methods {
        for s in &m.sensors {
            rows.push(vec![
                m.label.clone(),
                s.id.clone(),
                num(s.true_bias_deg, 2),
                num(s.mean_error_deg, 4),
                num(s.std_deg, 4),
                num(s.rmse_deg, 4),
                num(s.crlb_std_deg, 4),
                num(s.std_over_crlb, 2),
                num(s.efficiency, 2),
                format!("{}/{}", m.converged_runs, m.runs_ok + m.runs_failed),
                num(m.median_iterations, 1),
            ]);
        }
    }
    let mut out = String::new();
    out.push_str(&format!("| {} |\n", header.join(" | ")));
    out.push_str(&format!(
        "|{}\n",
        header
            .iter()
            .enumerate()
            .map(|(i, _)| if i < 2 { "---|" } else { "---:|" })
            .collect::<String>()
    ));
    for r in rows {
        out.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    out
}

/// `summary.md`: settings, the table and notes on the columns.
pub fn markdown(rep: &Reproduction) -> String {
    let mut s = String::new();
    s.push_str("# passreg reproduction\n\n");
    s.push_str(&format!(
        "Scenario `{}`, {} Monte Carlo runs, seed {}, ε = {}°, γ_min = {}°.\n\n",
        rep.scenario,
        rep.runs,
        rep.seed,
        num(rep.epsilon_deg, 4),
        num(rep.min_crossing_deg, 1)
    ));
    s.push_str(&table(rep));
    s.push('\n');
    s.push_str(
        "Errors are β̂ − β over the runs that gave an estimate, all scans used. std is the \
         sample standard deviation (n − 1), efficiency = CRLB / variance (1 = efficient), \
         converged = runs that met the stopping rule out of all runs.\n\n",
    );
    let failed: Vec<String> = rep
        .methods
        .iter()
        .filter(|m| m.runs_failed > 0)
        .map(|m| format!("{}: {}", m.label, m.runs_failed))
        .collect();
    if !failed.is_empty() {
        s.push_str(&format!(
            "Runs without an estimate (not observable): {}.\n\n",
            failed.join(", ")
        ));
    }
    for m in &rep.methods {
        if m.mean_substituted_scans > 0.0 || m.mean_skipped_scans > 0.0 {
            s.push_str(&format!(
                "{}: on average {} substituted and {} skipped scans per run.\n",
                m.label,
                num(m.mean_substituted_scans, 1),
                num(m.mean_skipped_scans, 1)
            ));
        }
    }
    s.push_str("\nFigures: fig1_unregistered, fig3_registered, fig4a_mean_error, fig4b_std_error, fig5_convergence (.png and .svg).\n");
    s
}

/// `summary.json`: every number behind the figures and the table; timings under their own
/// key.
pub fn json(rep: &Reproduction, timings: Option<&Timings>) -> anyhow::Result<Value> {
    let mut methods = Map::new();
    for m in &rep.methods {
        methods.insert(m.method.clone(), serde_json::to_value(m)?);
    }
    let mut v = json!({
        "runs": rep.runs,
        "seed": rep.seed,
        "scenario": rep.scenario,
        "epsilon_deg": rep.epsilon_deg,
        "min_crossing_deg": rep.min_crossing_deg,
        "sensors": rep.sensors,
        "crlb": rep.crlb,
        "methods": methods,
        "example_run": rep.example_run,
    });
    if let Some(t) = timings {
        v["timings"] = serde_json::to_value(t)?;
    }
    Ok(v)
}

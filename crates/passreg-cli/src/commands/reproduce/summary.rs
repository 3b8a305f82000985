//! The table (`summary.md`, and what is printed) and `summary.json`.

use serde::Serialize;
use serde_json::{Value, json};

use passreg::montecarlo::MonteCarloReport;

use super::experiment::Reproduction;

/// Wall times of the parts of the reproduction, seconds (kept apart in `summary.json`:
/// they are the only numbers that differ between two runs with the same seed).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Timings {
    /// The Monte Carlo engine's own timings.
    pub monte_carlo: passreg::montecarlo::Timings,
    /// The engine's timings of the blind-spot case.
    pub blind_spot_case: Option<passreg::montecarlo::Timings>,
    /// Monte Carlo runs, CRLB and example run.
    pub experiment_s: f64,
    /// Drawing the five figures.
    pub figures_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// A number with `d` decimals, or `—` when it is missing or not finite.
fn num(v: Option<f64>, d: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.d$}").replace('-', "−"),
        _ => "—".into(),
    }
}

/// The table of a Monte Carlo report: one row per method and sensor.
pub fn table(r: &MonteCarloReport) -> String {
    let header = [
        "method",
        "sensor",
        "β (°)",
        "mean error (°)",
        "std (°)",
        "RMSE (°)",
        "√CRLB (°)",
        "efficiency std/√CRLB",
        "converged",
        "median iterations",
    ];
    let mut out = String::new();
    out.push_str(&format!("| {} |\n", header.join(" | ")));
    out.push('|');
    for i in 0..header.len() {
        out.push_str(if i < 2 { "---|" } else { "---:|" });
    }
    out.push('\n');
    for m in r.methods.values() {
        for s in &m.sensors {
            let row = [
                m.label.clone(),
                s.id.clone(),
                num(Some(s.true_bias_deg), 2),
                num(s.mean_error_deg, 4),
                num(s.std_deg, 4),
                num(s.rmse_deg, 4),
                num(s.crlb_std_deg, 4),
                num(s.efficiency, 2),
                format!("{}/{}", m.converged, r.runs),
                num(m.iterations.median, 1),
            ];
            out.push_str(&format!("| {} |\n", row.join(" | ")));
        }
    }
    out
}

/// `summary.md`: settings, the table and notes on the columns.
pub fn markdown(rep: &Reproduction) -> String {
    let r = &rep.report;
    let mut s = String::new();
    s.push_str("# passreg reproduction\n\n");
    s.push_str(&format!(
        "Scenario `{}`, {} Monte Carlo runs, seed {}, ε = {}°, γ_min = {}°.\n\n",
        r.scenario,
        r.runs,
        r.seed,
        num(Some(rep.epsilon_deg), 4),
        num(Some(rep.min_crossing_deg), 1)
    ));
    s.push_str(&table(r));
    s.push('\n');
    s.push_str(
        "Errors are β̂ − β over the runs that gave an estimate, all scans used. std is the \
         sample standard deviation (divisor M − 1), efficiency = std / √CRLB (1 = on the \
         bound), converged = runs that met the stopping rule out of all runs.\n\n",
    );
    notes(&mut s, r);
    if let Some(h) = &rep.hard_case {
        s.push_str(&format!(
            "\n## The blind-spot case\n\nScenario `{}` (the target slides along the A–B \
             baseline, math.md §8), the same {} runs and seed:\n\n",
            h.scenario, h.runs
        ));
        s.push_str(&table(h));
        s.push('\n');
        notes(&mut s, h);
    }
    s.push_str(
        "\nFigures: fig1_unregistered, fig3_registered, fig4a_mean_error, fig4b_std_error, \
         fig5_convergence, fig6_blind_spot_case (.png and .svg). Every number is in \
         summary.json.\n",
    );
    s
}

/// Failures and substitutions of each method, one line each.
fn notes(s: &mut String, r: &MonteCarloReport) {
    for m in r.methods.values() {
        if m.failures > 0 {
            s.push_str(&format!(
                "{}: {} run(s) without an estimate ({}).\n",
                m.label,
                m.failures,
                m.failure_reasons
                    .iter()
                    .map(|f| format!("{} ×{}", f.message, f.count))
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
        }
        if let (Some(sub), Some(skip)) = (m.mean_substituted_units, m.mean_skipped_units)
            && (sub > 0.0 || skip > 0.0)
        {
            s.push_str(&format!(
                "{}: on average {} substituted and {} skipped scans per run.\n",
                m.label,
                num(Some(sub), 1),
                num(Some(skip), 1)
            ));
        }
    }
}

/// `summary.json`: the Monte Carlo report (every number behind the figures and the
/// table), the settings, the example run and the blind-spot case's report
/// (`blind_spot_case`); all timings under `timings`.
pub fn json(rep: &Reproduction, timings: Option<&Timings>) -> anyhow::Result<Value> {
    let mut v = serde_json::to_value(&rep.report)?;
    let obj = v
        .as_object_mut()
        .ok_or_else(|| anyhow::anyhow!("the Monte Carlo report is not a JSON object"))?;
    obj.remove("timings");
    obj.insert("epsilon_deg".into(), json!(rep.epsilon_deg));
    obj.insert("min_crossing_deg".into(), json!(rep.min_crossing_deg));
    obj.insert(
        "example_run".into(),
        serde_json::to_value(&rep.example_run)?,
    );
    if let Some(h) = &rep.hard_case {
        let mut hv = serde_json::to_value(h)?;
        if let Some(o) = hv.as_object_mut() {
            o.remove("timings");
        }
        obj.insert("blind_spot_case".into(), hv);
    }
    if let Some(t) = timings {
        obj.insert("timings".into(), serde_json::to_value(t)?);
    }
    Ok(v)
}

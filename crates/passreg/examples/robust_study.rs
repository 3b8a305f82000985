//! The robustness study of issue 10: the paper scenario with a fraction of its azimuths
//! replaced by uniform random values, every method with and without `robust`, RMSE per
//! sensor over the runs against √CRLB (ML) or the method's own clean RMSE (the MLRs).
//!
//! ```text
//! cargo run --release -p passreg --example robust_study -- [RUNS] [SEED]
//! ```

use passreg::bound::bound;
use passreg::scenario::Scenario;
use passreg::settings::{EstimatorSettings, build_estimator};
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Measurements, Method, Record};
use rand::RngExt;
use rayon::prelude::*;

/// The measurements of run `r` with a fraction `p` of the azimuths replaced by uniform
/// random values (a separate stream, so that the clean data are the same for every `p`).
fn contaminated(scenario: &Scenario, seed: u64, r: u64, p: f64) -> Measurements {
    let m = simulate_measurements(scenario, &mut run_rng(seed, r));
    let mut rng = run_rng(seed ^ 0x0a11_5eed, r);
    let mut records = Vec::with_capacity(m.len());
    for unit in m.units() {
        for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
            let wild: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let replace = rng.random_bool(p);
            records.push(Record {
                target: m.target_label(unit.key).to_owned(),
                scan: unit.key.scan,
                sensor: i as usize,
                azimuth_rad: if replace { wild } else { z },
            });
        }
    }
    Measurements::from_records(m.n_sensors(), &records).unwrap()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(100);
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let scenario = Scenario::paper();
    let truth: Vec<f64> = scenario.true_biases_rad();
    let bound = bound(&scenario.sensors, &scenario.truth(), &Default::default()).unwrap();
    let root_crlb: Vec<f64> = bound.crlb.std_rad.iter().map(|v| v.to_degrees()).collect();
    println!(
        "paper scenario, {runs} runs, seed {seed}; √CRLB {:.4} {:.4} {:.4}°",
        root_crlb[0], root_crlb[1], root_crlb[2]
    );
    let mut clean_rmse: std::collections::BTreeMap<(Method, bool), Vec<f64>> = Default::default();
    for p in [0.0, 0.02, 0.05] {
        for method in Method::all() {
            for robust in [false, true] {
                let settings = EstimatorSettings {
                    robust,
                    ..EstimatorSettings::for_scenario(&scenario)
                };
                let estimator = build_estimator(method, &settings).unwrap();
                let errors: Vec<Option<Vec<f64>>> = (0..runs)
                    .into_par_iter()
                    .map(|r| {
                        let m = contaminated(&scenario, seed, r, p);
                        estimator.estimate(&scenario.sensors, &m).ok().map(|e| {
                            e.bias_rad
                                .iter()
                                .zip(&truth)
                                .map(|(b, t)| passreg::angle::wrap_pi(b - t).to_degrees())
                                .collect()
                        })
                    })
                    .collect();
                let ok: Vec<&Vec<f64>> = errors.iter().flatten().collect();
                let rmse: Vec<f64> = (0..3)
                    .map(|i| (ok.iter().map(|e| e[i] * e[i]).sum::<f64>() / ok.len() as f64).sqrt())
                    .collect();
                if p == 0.0 {
                    clean_rmse.insert((method, robust), rmse.clone());
                }
                let reference = if method == Method::Ml {
                    root_crlb.clone()
                } else {
                    clean_rmse[&(method, false)].clone()
                };
                let ratio: Vec<String> = rmse
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| format!("{:.2}", a / b))
                    .collect();
                println!(
                    "{:>4.0} % outliers  {:<13} {:<7} RMSE {:.4} {:.4} {:.4}°  ×{} {}  ({} of {runs} estimates)",
                    p * 100.0,
                    method.label(),
                    if robust { "robust" } else { "plain" },
                    rmse[0],
                    rmse[1],
                    rmse[2],
                    if method == Method::Ml {
                        "√CRLB"
                    } else {
                        "clean RMSE"
                    },
                    ratio.join(" "),
                    ok.len()
                );
            }
        }
    }
}

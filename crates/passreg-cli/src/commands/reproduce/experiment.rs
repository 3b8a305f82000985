//! The paper's experiment as numbers: Monte Carlo runs of a scenario with every method, on
//! all scans and on the first k scans, the CRLB, and one example run for the trajectory
//! figures. Everything here is in degrees and km, ready for figures and tables.

use nalgebra::DVector;
use passreg::geometry::{classify_pair, triangulate};
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Estimate, Estimator, Measurements, Method, Sensor};
use rayon::prelude::*;
use serde::Serialize;

/// The settings of the experiment.
#[derive(Clone, Debug)]
pub struct Config {
    /// Number of Monte Carlo runs.
    pub runs: usize,
    /// Seed: run r uses ChaCha8 stream r of it.
    pub seed: u64,
    /// MLR stopping threshold ε, radians.
    pub epsilon_rad: f64,
    /// Smallest crossing angle γ_min, radians.
    pub min_crossing_rad: f64,
    /// The methods, in report order.
    pub methods: Vec<Method>,
    /// The numbers of scans of the curves over the number of scans used.
    pub scan_counts: Vec<usize>,
}

/// Statistics of one sensor's bias error `β̂ − β` over the runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Sensor id.
    pub id: String,
    /// The true bias β, degrees.
    pub true_bias_deg: f64,
    /// Mean of β̂ over the runs, degrees.
    pub mean_bias_deg: f64,
    /// Mean error, degrees.
    pub mean_error_deg: f64,
    /// Sample standard deviation of the error (n − 1), degrees.
    pub std_deg: f64,
    /// Root mean square error, degrees.
    pub rmse_deg: f64,
    /// √CRLB of the sensor, degrees.
    pub crlb_std_deg: f64,
    /// `std / √CRLB` (1 = on the bound).
    pub std_over_crlb: f64,
    /// Efficiency `CRLB / variance` (1 = efficient).
    pub efficiency: f64,
}

/// One method on every run, with all scans.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodSummary {
    /// Short name (`ml`, `mlr`, `mmlr`).
    pub method: String,
    /// Label for tables and legends.
    pub label: String,
    /// Runs that gave an estimate.
    pub runs_ok: usize,
    /// Runs whose estimation failed (not observable): left out of the statistics.
    pub runs_failed: usize,
    /// Runs that met the stopping rule.
    pub converged_runs: usize,
    /// Median number of iterations over the runs that gave an estimate.
    pub median_iterations: f64,
    /// Mean number of iterations.
    pub mean_iterations: f64,
    /// Largest number of iterations of any run.
    pub max_iterations: usize,
    /// Mean number of scans whose reference point came from a substitute pair.
    pub mean_substituted_scans: f64,
    /// Mean number of scans skipped.
    pub mean_skipped_scans: f64,
    /// Error statistics per sensor (all scans).
    pub sensors: Vec<ErrorStats>,
    /// Error statistics over the number of scans used.
    pub by_scans: ScanCurves,
    /// Mean β̂ per iteration (runs that stopped early keep their last value).
    pub convergence: Convergence,
}

/// Curves over the number of scans used.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScanCurves {
    /// The numbers of scans.
    pub scans: Vec<usize>,
    /// Runs that gave an estimate at each number of scans.
    pub runs_ok: Vec<usize>,
    /// Per sensor.
    pub sensors: Vec<SensorCurves>,
}

/// One sensor's curves over the number of scans used (degrees; `None` where no run gave
/// an estimate).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorCurves {
    /// Sensor id.
    pub id: String,
    /// Mean error.
    pub mean_error_deg: Vec<Option<f64>>,
    /// Standard deviation of the error.
    pub std_deg: Vec<Option<f64>>,
    /// RMSE.
    pub rmse_deg: Vec<Option<f64>>,
}

/// Mean bias estimate per iteration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Convergence {
    /// Iteration numbers 0 (the start, β̂ = 0 for MLR) …
    pub iterations: Vec<usize>,
    /// Per sensor.
    pub sensors: Vec<SensorConvergence>,
}

/// One sensor's mean β̂ over the iterations.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorConvergence {
    /// Sensor id.
    pub id: String,
    /// The true bias, degrees.
    pub true_bias_deg: f64,
    /// Mean β̂ after each iteration, degrees.
    pub mean_bias_deg: Vec<f64>,
}

/// The CRLB of the scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrlbSummary {
    /// √CRLB per sensor with all scans, degrees.
    pub sensors: Vec<CrlbSensor>,
    /// The numbers of scans of `by_scans`.
    pub scans: Vec<usize>,
}

/// One sensor's bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CrlbSensor {
    /// Sensor id.
    pub id: String,
    /// √CRLB with all scans, degrees.
    pub crlb_std_deg: f64,
    /// √CRLB with the first k scans, for each k of [`CrlbSummary::scans`] (`None` when
    /// the first k scans cannot determine the biases).
    pub by_scans: Vec<Option<f64>>,
}

/// One run shown in the trajectory figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExampleRun {
    /// Which run.
    pub run: usize,
    /// Scan numbers, one per unit.
    pub scans: Vec<i64>,
    /// True positions, km.
    pub truth_km: Vec<[f64; 2]>,
    /// The primary pair, as sensor ids.
    pub primary: [String; 2],
    /// Triangulation of the biased bearings of the primary pair at every scan, km (`None`
    /// when the lines are parallel or a sensor did not report).
    pub unregistered_km: Vec<Option<[f64; 2]>>,
    /// Scans where the primary pair is in the blind spot (lines meet behind a sensor or
    /// cross at less than γ_min) with the biased bearings.
    pub blind_spot_scans: Vec<i64>,
    /// Registered positions of each method, km.
    pub registered_km: Vec<RegisteredTrack>,
}

/// The registered positions of one method in the example run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RegisteredTrack {
    /// Method name.
    pub method: String,
    /// Position per scan, km (`None` for skipped scans).
    pub positions_km: Vec<Option<[f64; 2]>>,
    /// Scans whose reference point came from a substitute pair.
    pub substituted_scans: Vec<i64>,
    /// Scans skipped.
    pub skipped_scans: Vec<i64>,
    /// Estimated biases, degrees.
    pub bias_deg: Vec<f64>,
}

/// Everything the figures and tables show.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reproduction {
    /// Number of runs.
    pub runs: usize,
    /// Seed.
    pub seed: u64,
    /// Scenario name.
    pub scenario: String,
    /// ε, degrees.
    pub epsilon_deg: f64,
    /// γ_min, degrees.
    pub min_crossing_deg: f64,
    /// The sensors.
    pub sensors: Vec<SensorInfo>,
    /// The bound.
    pub crlb: CrlbSummary,
    /// Per method, in report order.
    pub methods: Vec<MethodSummary>,
    /// The example run.
    pub example_run: ExampleRun,
}

/// A sensor of the scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorInfo {
    /// Id.
    pub id: String,
    /// Position x, km.
    pub x_km: f64,
    /// Position y, km.
    pub y_km: f64,
    /// Noise σ, degrees.
    pub sigma_deg: f64,
    /// True bias β, degrees.
    pub bias_deg: f64,
}

/// What one method gave on one run.
struct MethodRun {
    /// Full-data estimate (biases, iterations, …), or `None` when it failed.
    full: Option<RunEstimate>,
    /// β̂ (radians) on the first k scans, per k.
    by_scans: Vec<Option<DVector<f64>>>,
}

struct RunEstimate {
    bias_rad: DVector<f64>,
    converged: bool,
    iterations: usize,
    history_rad: Vec<DVector<f64>>,
    substituted: usize,
    skipped: usize,
}

impl From<&Estimate> for RunEstimate {
    fn from(e: &Estimate) -> Self {
        RunEstimate {
            bias_rad: e.bias_rad.clone(),
            converged: e.converged,
            iterations: e.iterations,
            history_rad: e.history_rad.clone(),
            substituted: e.substituted_units.len(),
            skipped: e.skipped_units.len(),
        }
    }
}

/// The √CRLB (radians) of the first `k` scans of the scenario's truth, per sensor, or
/// `None` when they cannot determine the biases.
pub type CrlbFn<'a> = dyn Fn(&[Sensor], usize) -> Option<Vec<f64>> + Sync + 'a;

/// Runs the experiment. `estimators` are in the order of `config.methods`; `crlb_std`
/// gives the bound of the first k scans; `progress` is called once per finished run.
pub fn run(
    scenario: &Scenario,
    config: &Config,
    estimators: &[Box<dyn Estimator>],
    crlb_std: &CrlbFn<'_>,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<Reproduction> {
    let sensors = &scenario.sensors;
    let n = sensors.len();
    let truth_bias: Vec<f64> = scenario.true_biases_rad();
    let total_scans = scenario.max_scans();

    // Monte Carlo: per run, every method on all scans and on the first k scans. Collected
    // in run order, so every sum below is the same on any number of threads.
    let per_run: Vec<Vec<MethodRun>> = (0..config.runs)
        .into_par_iter()
        .map(|r| {
            let mut rng = run_rng(config.seed, r as u64);
            let m = simulate_measurements(scenario, &mut rng);
            let subsets: Vec<Measurements> = config
                .scan_counts
                .iter()
                .map(|&k| m.first_scans(k))
                .collect();
            let out = estimators
                .iter()
                .map(|est| MethodRun {
                    full: est
                        .estimate(sensors, &m)
                        .ok()
                        .map(|e| RunEstimate::from(&e)),
                    by_scans: subsets
                        .iter()
                        .map(|mk| est.estimate(sensors, mk).ok().map(|e| e.bias_rad))
                        .collect(),
                })
                .collect();
            progress();
            out
        })
        .collect();

    let crlb_full = crlb_std(sensors, total_scans).ok_or_else(|| {
        anyhow::anyhow!(
            "the scenario `{}` cannot determine the biases (singular CRLB)",
            scenario.name
        )
    })?;
    let crlb_by_scans: Vec<Option<Vec<f64>>> = config
        .scan_counts
        .iter()
        .map(|&k| crlb_std(sensors, k))
        .collect();

    let methods = config
        .methods
        .iter()
        .enumerate()
        .map(|(mi, &method)| {
            summarise_method(
                method,
                per_run.iter().map(|runs| &runs[mi]),
                sensors,
                &truth_bias,
                &crlb_full,
                &config.scan_counts,
            )
        })
        .collect();

    let example_run = example(scenario, config, estimators)?;

    Ok(Reproduction {
        runs: config.runs,
        seed: config.seed,
        scenario: scenario.name.clone(),
        epsilon_deg: config.epsilon_rad.to_degrees(),
        min_crossing_deg: config.min_crossing_rad.to_degrees(),
        sensors: sensors
            .iter()
            .map(|s| SensorInfo {
                id: s.id.clone(),
                x_km: s.position.x,
                y_km: s.position.y,
                sigma_deg: s.sigma_rad.to_degrees(),
                bias_deg: s.bias_rad.unwrap_or(0.0).to_degrees(),
            })
            .collect(),
        crlb: CrlbSummary {
            sensors: (0..n)
                .map(|i| CrlbSensor {
                    id: sensors[i].id.clone(),
                    crlb_std_deg: crlb_full[i].to_degrees(),
                    by_scans: crlb_by_scans
                        .iter()
                        .map(|c| c.as_ref().map(|c| c[i].to_degrees()))
                        .collect(),
                })
                .collect(),
            scans: config.scan_counts.clone(),
        },
        methods,
        example_run,
    })
}

/// Mean, sample standard deviation (n − 1) and RMSE of `errors`; `None` for an empty
/// slice (the standard deviation of one value is 0).
pub fn error_moments(errors: &[f64]) -> Option<(f64, f64, f64)> {
    if errors.is_empty() {
        return None;
    }
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let var = if errors.len() > 1 {
        errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    Some((mean, var.sqrt(), rmse))
}

/// The median of `v` (mean of the two middle values for an even count); 0 when empty.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        (v[m - 1] + v[m]) / 2.0
    }
}

fn summarise_method<'a>(
    method: Method,
    runs: impl Iterator<Item = &'a MethodRun> + Clone,
    sensors: &[Sensor],
    truth_bias: &[f64],
    crlb_full: &[f64],
    scan_counts: &[usize],
) -> MethodSummary {
    let n = sensors.len();
    let full: Vec<&RunEstimate> = runs.clone().filter_map(|r| r.full.as_ref()).collect();
    let total = runs.clone().count();

    let stats = (0..n)
        .map(|i| {
            let errs: Vec<f64> = full
                .iter()
                .map(|e| (e.bias_rad[i] - truth_bias[i]).to_degrees())
                .collect();
            let (mean, std, rmse) = error_moments(&errs).unwrap_or((f64::NAN, 0.0, f64::NAN));
            let crlb = crlb_full[i].to_degrees();
            ErrorStats {
                id: sensors[i].id.clone(),
                true_bias_deg: truth_bias[i].to_degrees(),
                mean_bias_deg: truth_bias[i].to_degrees() + mean,
                mean_error_deg: mean,
                std_deg: std,
                rmse_deg: rmse,
                crlb_std_deg: crlb,
                std_over_crlb: std / crlb,
                efficiency: (crlb / std).powi(2),
            }
        })
        .collect();

    let mut iters: Vec<f64> = full.iter().map(|e| e.iterations as f64).collect();
    let mean_iterations = if iters.is_empty() {
        0.0
    } else {
        iters.iter().sum::<f64>() / iters.len() as f64
    };
    let max_iterations = full.iter().map(|e| e.iterations).max().unwrap_or(0);
    let mean_of = |f: &dyn Fn(&RunEstimate) -> usize| {
        if full.is_empty() {
            0.0
        } else {
            full.iter().map(|e| f(e) as f64).sum::<f64>() / full.len() as f64
        }
    };

    // Curves over the number of scans.
    let mut runs_ok = Vec::with_capacity(scan_counts.len());
    let mut curves: Vec<SensorCurves> = sensors
        .iter()
        .map(|s| SensorCurves {
            id: s.id.clone(),
            mean_error_deg: Vec::new(),
            std_deg: Vec::new(),
            rmse_deg: Vec::new(),
        })
        .collect();
    for ki in 0..scan_counts.len() {
        let ests: Vec<&DVector<f64>> = runs
            .clone()
            .filter_map(|r| r.by_scans[ki].as_ref())
            .collect();
        runs_ok.push(ests.len());
        for (i, c) in curves.iter_mut().enumerate() {
            let errs: Vec<f64> = ests
                .iter()
                .map(|b| (b[i] - truth_bias[i]).to_degrees())
                .collect();
            let m = error_moments(&errs);
            c.mean_error_deg.push(m.map(|m| m.0));
            c.std_deg.push(m.map(|m| m.1));
            c.rmse_deg.push(m.map(|m| m.2));
        }
    }

    // Convergence: mean β̂ after each iteration, each run holding its last value.
    let longest = full.iter().map(|e| e.history_rad.len()).max().unwrap_or(0);
    let convergence = Convergence {
        iterations: (0..longest).collect(),
        sensors: (0..n)
            .map(|i| SensorConvergence {
                id: sensors[i].id.clone(),
                true_bias_deg: truth_bias[i].to_degrees(),
                mean_bias_deg: (0..longest)
                    .map(|j| {
                        let s: f64 = full
                            .iter()
                            .map(|e| {
                                let h = &e.history_rad;
                                h[j.min(h.len() - 1)][i]
                            })
                            .sum();
                        (s / full.len() as f64).to_degrees()
                    })
                    .collect(),
            })
            .collect(),
    };

    MethodSummary {
        method: method.name().into(),
        label: method.label().into(),
        runs_ok: full.len(),
        runs_failed: total - full.len(),
        converged_runs: full.iter().filter(|e| e.converged).count(),
        median_iterations: median(&mut iters),
        mean_iterations,
        max_iterations,
        mean_substituted_scans: mean_of(&|e| e.substituted),
        mean_skipped_scans: mean_of(&|e| e.skipped),
        sensors: stats,
        by_scans: ScanCurves {
            scans: scan_counts.to_vec(),
            runs_ok,
            sensors: curves,
        },
        convergence,
    }
}

/// Run 0: the unregistered plots of the primary pair and every method's registered track.
fn example(
    scenario: &Scenario,
    config: &Config,
    estimators: &[Box<dyn Estimator>],
) -> anyhow::Result<ExampleRun> {
    let sensors = &scenario.sensors;
    let mut rng = run_rng(config.seed, 0);
    let m = simulate_measurements(scenario, &mut rng);
    let truth = scenario.truth();
    let truth_at = truth.index();
    let (a, b) = (0usize, 1usize);
    let mut scans = Vec::with_capacity(m.n_units());
    let mut truth_km = Vec::with_capacity(m.n_units());
    let mut unregistered = Vec::with_capacity(m.n_units());
    let mut blind = Vec::new();
    for u in m.units() {
        scans.push(u.key.scan);
        let label = m.target_label(u.key);
        let p = truth_at
            .get(&(label, u.key.scan))
            .copied()
            .unwrap_or_else(|| passreg::Point::new(f64::NAN, f64::NAN));
        truth_km.push([p.x, p.y]);
        let (Some(za), Some(zb)) = (u.azimuth_of(a), u.azimuth_of(b)) else {
            unregistered.push(None);
            continue;
        };
        let (sa, sb) = (&sensors[a].position, &sensors[b].position);
        unregistered.push(triangulate(sa, za, sb, zb).map(|t| [t.point.x, t.point.y]));
        if classify_pair(sa, za, sb, zb, config.min_crossing_rad).is_err() {
            blind.push(u.key.scan);
        }
    }
    let scan_of =
        |units: &[usize]| -> Vec<i64> { units.iter().map(|&u| m.unit_keys()[u].scan).collect() };
    let mut registered = Vec::new();
    for (method, est) in config.methods.iter().zip(estimators) {
        if *method == Method::Ml {
            continue;
        }
        let e = est.estimate(sensors, &m)?;
        registered.push(RegisteredTrack {
            method: method.name().into(),
            positions_km: e.positions.iter().map(|p| p.map(|p| [p.x, p.y])).collect(),
            substituted_scans: scan_of(&e.substituted_units),
            skipped_scans: scan_of(&e.skipped_units),
            bias_deg: e.bias_rad.iter().map(|b| b.to_degrees()).collect(),
        });
    }
    Ok(ExampleRun {
        run: 0,
        scans,
        truth_km,
        primary: [sensors[a].id.clone(), sensors[b].id.clone()],
        unregistered_km: unregistered,
        blind_spot_scans: blind,
        registered_km: registered,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_known_values() {
        let (m, s, r) = error_moments(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!((m - 2.5).abs() < 1e-15);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((r - 7.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(error_moments(&[]), None);
        assert_eq!(error_moments(&[2.0]), Some((2.0, 0.0, 2.0)));
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut []), 0.0);
    }
}

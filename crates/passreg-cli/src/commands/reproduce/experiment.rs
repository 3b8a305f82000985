//! The paper's experiment as numbers: the Monte Carlo engine
//! ([`passreg::montecarlo::run_monte_carlo`]: every method on all scans, on the first k
//! scans, over the iterations, and the CRLB), plus one example run for the trajectory
//! figures (the unregistered plots of the primary pair and the registered positions).
//! Degrees and km throughout, ready for figures and tables.

use passreg::geometry::{classify_pair, triangulate};
use passreg::montecarlo::{MonteCarloConfig, MonteCarloReport, run_monte_carlo};
use passreg::scenario::Scenario;
use passreg::simulation::{run_rng, simulate_measurements};
use passreg::{Estimator, Method};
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
    /// The methods, in the order of `estimators`.
    pub methods: Vec<Method>,
    /// Step of the curves over the number of scans used (k = step, 2·step, …, N).
    pub scan_step: usize,
    /// Step of the curves of the blind-spot case.
    pub hard_case_scan_step: usize,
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
#[derive(Clone, Debug, PartialEq)]
pub struct Reproduction {
    /// ε, degrees.
    pub epsilon_deg: f64,
    /// γ_min, degrees.
    pub min_crossing_deg: f64,
    /// The Monte Carlo report (statistics per method and sensor, curves, bound).
    pub report: MonteCarloReport,
    /// The example run.
    pub example_run: ExampleRun,
    /// The same methods on the blind-spot case (math.md §8, "a harder case"), when run.
    pub hard_case: Option<MonteCarloReport>,
}

/// Runs the experiment on `scenario` and, when given, on the blind-spot case `hard` (same
/// runs, seed and estimators, no iteration curve). `estimators` are in the order of
/// `config.methods`; `progress` is called once per finished Monte Carlo run (of either).
pub fn run(
    scenario: &Scenario,
    hard: Option<&Scenario>,
    config: &Config,
    estimators: &[Box<dyn Estimator>],
    progress: &(dyn Fn(usize) + Sync),
) -> anyhow::Result<Reproduction> {
    let mc = MonteCarloConfig {
        runs: config.runs,
        seed: config.seed,
        scan_step: Some(config.scan_step),
        iteration_curve: true,
        keep_runs: false,
        ..MonteCarloConfig::default()
    };
    let report = run_monte_carlo(scenario, estimators, &mc, Some(progress))?;
    let example_run = example(scenario, config, estimators)?;
    let hard_case = match hard {
        Some(h) => {
            let mc = MonteCarloConfig {
                scan_step: Some(config.hard_case_scan_step),
                iteration_curve: false,
                ..mc
            };
            Some(run_monte_carlo(h, estimators, &mc, Some(progress))?)
        }
        None => None,
    };
    Ok(Reproduction {
        epsilon_deg: config.epsilon_rad.to_degrees(),
        min_crossing_deg: config.min_crossing_rad.to_degrees(),
        report,
        example_run,
        hard_case,
    })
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
        if !method.capabilities().primary_pair {
            continue;
        }
        let e = est.estimate(sensors, &m)?;
        registered.push(RegisteredTrack {
            method: method.name().into(),
            positions_km: e.positions.iter().map(|p| p.map(|p| [p.x, p.y])).collect(),
            substituted_scans: scan_of(e.substituted_units()),
            skipped_scans: scan_of(e.skipped_units()),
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

//! Command-line arguments (clap derive). Angles on the command line are **degrees**.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Registration of passive bearing-only sensors: exact ML, MLR and modified MLR.
#[derive(Debug, Parser)]
#[command(name = "passreg", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands of interface.md.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a scenario and write sensors.csv, measurements.csv and trajectory.csv.
    Simulate(SimulateArgs),
    /// Estimate the sensor biases from measurement files.
    Estimate(EstimateArgs),
    /// Cramér–Rao lower bound of the biases for a true trajectory.
    Crlb(CrlbArgs),
    /// Monte Carlo runs of a scenario with several estimators.
    Montecarlo(MontecarloArgs),
    /// Reproduce the paper's experiment: figures and table.
    Reproduce(ReproduceArgs),
}

/// Report format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A table a person can read.
    #[default]
    Text,
    /// JSON, as interface.md specifies.
    Json,
}

/// Where and how a report is written.
#[derive(Clone, Debug, Args)]
pub struct ReportArgs {
    /// Report format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write the report to FILE (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Arguments of `passreg simulate`.
#[derive(Clone, Debug, Args)]
pub struct SimulateArgs {
    /// Built-in scenario name (`paper`) or a TOML scenario file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Seed of the ChaCha8 random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory that receives sensors.csv, measurements.csv and trajectory.csv.
    #[arg(long, value_name = "DIR")]
    pub output_dir: PathBuf,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg estimate`.
#[derive(Clone, Debug, Args)]
pub struct EstimateArgs {
    /// Sensor file (id, x, y, sigma_deg[, bias_deg]).
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// Measurement file (scan, sensor, azimuth_deg[, target]).
    #[arg(long, value_name = "M.csv")]
    pub measurements: PathBuf,
    /// Estimation method.
    #[arg(long, default_value = "ml")]
    pub method: passreg::Method,
    /// MLR stopping threshold ε on ‖β̂_new − β̂‖, degrees.
    #[arg(long, default_value_t = 1e-3)]
    pub epsilon_deg: f64,
    /// Maximum number of iterations.
    #[arg(long)]
    pub max_iterations: Option<usize>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR), degrees.
    #[arg(long, default_value_t = 10.0)]
    pub min_crossing_deg: f64,
    /// The primary pair of MLR as two sensor ids, e.g. `A,B` (default: the first two sensors).
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    pub primary: Option<Vec<String>>,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg crlb`.
#[derive(Clone, Debug, Args)]
pub struct CrlbArgs {
    /// Sensor file.
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// True trajectory file (scan, x, y[, target]).
    #[arg(long, value_name = "T.csv")]
    pub trajectory: PathBuf,
    /// Use only the (unit, sensor) pairs present in this measurement file.
    #[arg(long, value_name = "M.csv")]
    pub measurements: Option<PathBuf>,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg montecarlo`.
#[derive(Clone, Debug, Args)]
pub struct MontecarloArgs {
    /// Built-in scenario name (`paper`) or a TOML scenario file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Number of runs.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Seed; run r uses ChaCha8 stream r of this seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Estimators to run on every run's measurements.
    #[arg(long, value_delimiter = ',', default_value = "ml,mlr,mmlr")]
    pub methods: Vec<passreg::Method>,
    /// MLR stopping threshold ε, degrees (default: the scenario's, else 1e-3).
    #[arg(long)]
    pub epsilon_deg: Option<f64>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR), degrees.
    #[arg(long, default_value_t = 10.0)]
    pub min_crossing_deg: f64,
    /// Step of the curves over the number of scans used (k = step, 2·step, …, N) in the
    /// JSON report, e.g. 10; 0 (the default) leaves them out: each point re-runs every
    /// estimator on the shorter data, which costs about ten times the plain experiment.
    #[arg(long, default_value_t = 0)]
    pub scan_step: usize,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg reproduce`.
#[derive(Clone, Debug, Args)]
pub struct ReproduceArgs {
    /// Number of Monte Carlo runs.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Seed of the experiment.
    #[arg(long, default_value_t = 2007)]
    pub seed: u64,
    /// Directory that receives the figures and summary files.
    #[arg(long, value_name = "DIR", default_value = "reproduction")]
    pub output_dir: PathBuf,
    /// Report format of what is printed.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

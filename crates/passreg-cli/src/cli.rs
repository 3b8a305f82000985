//! Command-line arguments (clap derive). Angles on the command line are **degrees**.
//! Defaults come from the library (`passreg::mlr::DEFAULT_*`, each method's config), never
//! typed here a second time.

use std::path::PathBuf;
use std::sync::LazyLock;

use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};

/// Registration of passive bearing-only sensors: exact ML, MLR and modified MLR.
///
/// Exit status: 0 success, 1 a failure that is not the input's fault, 2 bad input or
/// biases the data cannot determine, 3 with --fail-on-warning an estimate that did not
/// converge or carries a warning (see docs/exit-status.md).
#[derive(Debug, Parser)]
#[command(name = "passreg", version, about, long_about)]
pub struct Cli {
    /// Print no warnings and no progress on standard error (they stay in the JSON
    /// report's `warnings`); errors are still printed.
    #[arg(long, short, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print what is being done (files read and written, timings) on standard error.
    #[arg(long, short, global = true)]
    pub verbose: bool,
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
    /// Figures of your own data: the scene before and after registration, the residuals
    /// of each sensor over the scans, a histogram of the normalised residuals.
    Plot(PlotArgs),
    /// Maps of a sensor field before any data: where the bearing lines cross badly (the
    /// blind spots), how well a target is located, where a calibration target or one more
    /// sensor helps the biases most.
    Map(MapArgs),
    /// Read the files a direction-finding system writes (KrakenSDR, df-aggregator, AIS,
    /// ADS-B) and write passreg's own: sensors.csv, measurements.csv, known_tracks.csv and
    /// import.json (what was read, skipped and assumed).
    Import(ImportArgs),
    /// Print a shell completion script (e.g. `passreg completions bash > ~/.local/share/bash-completion/completions/passreg`).
    Completions(CompletionsArgs),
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

/// An estimation method on the command line: a registered method by its name, with its
/// description's summary as its line of `--help`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MethodArg(pub passreg::Method);

impl MethodArg {
    /// Exact ML, the default.
    pub const ML: MethodArg = MethodArg(passreg::Method::Ml);
}

/// Every registered method, in report order (clap's possible values).
static METHOD_ARGS: LazyLock<Vec<MethodArg>> =
    LazyLock::new(|| passreg::Method::all().map(MethodArg).collect());

impl ValueEnum for MethodArg {
    fn value_variants<'a>() -> &'a [Self] {
        &METHOD_ARGS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()).help(self.0.description().summary))
    }
}

impl From<MethodArg> for passreg::Method {
    fn from(m: MethodArg) -> Self {
        m.0
    }
}

/// Target motion models of exact ML (math.md §11), with one line each for `--help`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum MotionArg {
    /// a free position per unit (target, scan or time): today's estimator
    #[default]
    None,
    /// constant velocity: four unknowns per target
    Cv,
    /// near-constant velocity: a state per time with a white-acceleration prior (--process-noise)
    Ncv,
}

impl From<MotionArg> for passreg::motion::Motion {
    fn from(m: MotionArg) -> Self {
        match m {
            MotionArg::None => passreg::motion::Motion::None,
            MotionArg::Cv => passreg::motion::Motion::Cv,
            MotionArg::Ncv => passreg::motion::Motion::Ncv,
        }
    }
}

/// How `simulate` writes times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum TimeFormatArg {
    /// seconds as a real number (1765000000.125)
    #[default]
    Seconds,
    /// ISO 8601 UTC (2026-12-15T10:00:00.125Z)
    Iso,
}

impl From<TimeFormatArg> for passreg::time::TimeFormat {
    fn from(f: TimeFormatArg) -> Self {
        match f {
            TimeFormatArg::Seconds => passreg::time::TimeFormat::Seconds,
            TimeFormatArg::Iso => passreg::time::TimeFormat::Iso,
        }
    }
}

/// The motion options of `estimate`, `crlb` and `montecarlo` (math.md §11).
#[derive(Clone, Debug, Args)]
pub struct MotionArgs {
    /// Target motion model of exact ML.
    #[arg(long, value_enum, ignore_case = true, default_value_t = MotionArg::None)]
    pub motion: MotionArg,
    /// NCV white-acceleration spectral density q, length²/time³ (scene units: km²/s³ for
    /// positions in km); required with --motion ncv [no default]
    #[arg(long, value_name = "Q")]
    pub process_noise: Option<f64>,
    /// With a `scan` column and a motion model: seconds per scan [default: 1]
    #[arg(long, value_name = "S")]
    pub scan_period: Option<f64>,
    /// Also estimate each sensor's clock offset (--motion cv or ncv, or known tracks; JSON
    /// time_offset_s, time_offset_std_s per sensor)
    #[arg(long)]
    pub estimate_time_offsets: bool,
    /// With --estimate-time-offsets: the sensor whose clock is the reference (offset 0)
    /// [default: the first sensor]
    #[arg(long, value_name = "ID")]
    pub time_reference: Option<String>,
}

/// Units of a measurement file's angles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AngleUnitArg {
    /// degrees
    Deg,
    /// radians
    Rad,
}

impl From<AngleUnitArg> for passreg::convention::AngleUnit {
    fn from(u: AngleUnitArg) -> Self {
        match u {
            AngleUnitArg::Deg => passreg::convention::AngleUnit::Deg,
            AngleUnitArg::Rad => passreg::convention::AngleUnit::Rad,
        }
    }
}

/// How a measurement file's absolute bearings are measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BearingConventionArg {
    /// clockwise from north (compass bearings)
    CwNorth,
    /// counter-clockwise from east (mathematical angles)
    CcwEast,
}

impl From<BearingConventionArg> for passreg::convention::BearingConvention {
    fn from(b: BearingConventionArg) -> Self {
        match b {
            BearingConventionArg::CwNorth => passreg::convention::BearingConvention::CwNorth,
            BearingConventionArg::CcwEast => passreg::convention::BearingConvention::CcwEast,
        }
    }
}

/// Which north the azimuths point to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NorthArg {
    /// true (geographic) north
    True,
    /// magnetic north: the World Magnetic Model's declination at each sensor and date is added
    Magnetic,
}

impl From<NorthArg> for passreg::convention::North {
    fn from(n: NorthArg) -> Self {
        match n {
            NorthArg::True => passreg::convention::North::True,
            NorthArg::Magnetic => passreg::convention::North::Magnetic,
        }
    }
}

/// How the measurement file measures its azimuths (math.md §14); reports stay degrees
/// clockwise from true north.
#[derive(Clone, Debug, Args)]
pub struct ConventionArgs {
    /// Unit of the measurement file's azimuth_deg column (sigma_deg stays degrees)
    /// [default: deg]
    #[arg(long, value_enum, ignore_case = true, value_name = "UNIT")]
    pub angle_unit: Option<AngleUnitArg>,
    /// How the file's azimuths are measured [default: cw-north]
    #[arg(long, value_enum, ignore_case = true, value_name = "C")]
    pub bearing_convention: Option<BearingConventionArg>,
    /// The north of the azimuths; magnetic needs lat/lon sensors (JSON declination_deg per
    /// sensor) [default: true]
    #[arg(long, value_enum, ignore_case = true, value_name = "N")]
    pub north: Option<NorthArg>,
    /// With --north magnetic and a scan column: the date of the declination
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub date: Option<String>,
}

/// Shells of `passreg completions`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shell {
    /// Bash.
    Bash,
    /// Zsh.
    Zsh,
    /// Fish.
    Fish,
    /// PowerShell.
    Powershell,
}

/// Where and how a report is written.
#[derive(Clone, Debug, Args)]
pub struct ReportArgs {
    /// Report format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write the report to FILE (atomically) instead of standard output; `-` is standard
    /// output.
    #[arg(long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// The help of `--scenario`: the built-in names come from the library.
fn scenario_help() -> String {
    format!(
        "Built-in scenario ({}) or a TOML scenario file",
        passreg::scenario::BUILT_IN.join(", ")
    )
}

/// The help of the estimators' `--epsilon-deg`.
fn epsilon_help() -> String {
    "MLR / modified MLR stopping threshold ε on ‖β̂_new − β̂‖, degrees (the paper's scenario \
     uses 0.0107°)"
        .to_string()
}

/// The help of `montecarlo`'s `--epsilon-deg`: the library's default as its value.
fn montecarlo_epsilon_help() -> String {
    format!(
        "MLR / modified MLR stopping threshold ε, degrees [default: the scenario's epsilon_deg \
         (the paper's 0.0107), else {}]",
        passreg::mlr::DEFAULT_EPSILON_DEG
    )
}

/// An output directory: `-` (standard output) cannot receive several files, so it is
/// refused (exit status 2) rather than taken as a directory named `-`.
fn output_dir(s: &str) -> Result<PathBuf, String> {
    if s == "-" {
        Err("`-` (standard output) cannot receive several files: give a directory".into())
    } else {
        Ok(PathBuf::from(s))
    }
}

/// The help of `--max-iterations`, with each method's own limit.
fn max_iterations_help() -> String {
    let s = passreg::settings::EstimatorSettings::default();
    format!(
        "Maximum number of iterations [default: each method's own: ml {}, mlr and mmlr {}]",
        s.ml_config().max_iterations,
        s.mlr_config(passreg::mlr::MlrVariant::Plain).max_iterations
    )
}

/// Arguments of `passreg simulate`.
#[derive(Clone, Debug, Args)]
pub struct SimulateArgs {
    #[arg(long, default_value = "paper", help = scenario_help())]
    pub scenario: String,
    /// Seed of the ChaCha8 random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory that receives sensors.csv, measurements.csv and trajectory.csv.
    #[arg(long, value_name = "DIR", value_parser = output_dir)]
    pub output_dir: PathBuf,
    /// How times are written, for scenarios in continuous time (asynchronous sensors)
    #[arg(long, value_enum, default_value_t = TimeFormatArg::Seconds)]
    pub time_format: TimeFormatArg,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg estimate`.
#[derive(Clone, Debug, Args)]
pub struct EstimateArgs {
    /// Sensor file (id, x, y, sigma_deg[, bias_deg]); `-` reads standard input.
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// Measurement file (scan or time, sensor, azimuth_deg[, target]); `-` reads standard
    /// input; FORMAT:FILE reads a DF system's file (krakensdr, df-aggregator, …; the prefix
    /// counts only when it is a format name).
    #[arg(long, value_name = "M.csv")]
    pub measurements: PathBuf,
    /// Estimation method.
    #[arg(long, value_enum, ignore_case = true, default_value_t = MethodArg::ML)]
    pub method: MethodArg,
    #[arg(long, default_value_t = passreg::mlr::DEFAULT_EPSILON_DEG, help = epsilon_help())]
    pub epsilon_deg: f64,
    #[arg(long, help = max_iterations_help())]
    pub max_iterations: Option<usize>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR only), degrees.
    #[arg(long, default_value_t = passreg::mlr::DEFAULT_MIN_CROSSING_DEG)]
    pub min_crossing_deg: f64,
    /// The primary pair of MLR / modified MLR as two sensor ids, e.g. `A,B` (default: the
    /// first two sensors with usable data).
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    pub primary: Option<Vec<String>>,
    /// Write every measurement row with azimuth_registered_deg, residual_deg,
    /// normalized_residual, used and note to FILE (CSV; `-` is standard output).
    #[arg(long, value_name = "FILE")]
    pub registered: Option<PathBuf>,
    /// Write --registered FILE in the input's own format instead (krakensdr, debrief-rep):
    /// the file of --measurements FORMAT:FILE with each bearing of a sensor whose bias is
    /// estimated corrected, every other byte kept.
    #[arg(long, value_name = "FORMAT", requires = "registered")]
    pub registered_format: Option<FormatArg>,
    /// Write one line per sensor to FILE (CSV: sensor, bias_deg, std_deg, correction_deg,
    /// applies_to): the correction to add to the DF system's own bearings, in its sign
    /// convention (that of --measurements FORMAT:FILE; passreg's without a format).
    #[arg(long, value_name = "FILE")]
    pub biases_out: Option<PathBuf>,
    /// Write every unit's estimated position and its 2×2 covariance to FILE (CSV: target,
    /// scan, x, y, var_x, cov_xy, var_y, measurements, used; `-` is standard output).
    #[arg(long, value_name = "FILE")]
    pub positions: Option<PathBuf>,
    /// Motion options.
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Without a motion model: rows of one target within S seconds of a unit's first row
    /// form that unit (a `time` column) [default: equal times only]
    #[arg(long, value_name = "S")]
    pub time_tolerance: Option<f64>,
    /// Targets with known positions: CSV target, scan or time, x, y[, std_x, std_y] or
    /// lat, lon[, alt_m, std_m] (the sensors' kind; `-` reads standard input)
    #[arg(long, value_name = "FILE.csv")]
    pub known_tracks: Option<PathBuf>,
    /// Fixed transmitters at known places: CSV id, x, y[, std] or id, lat, lon[, alt_m,
    /// std_m]; their bearings (target = the beacon's id) calibrate the sensors that took them
    /// (`-` reads standard input)
    #[arg(long, value_name = "FILE.csv")]
    pub beacons: Option<PathBuf>,
    /// Moving sensors: CSV sensor, time or scan, x, y or lat, lon[, alt_m][, heading_deg];
    /// each measurement of a sensor named takes its position (and heading, for
    /// relative_bearing_deg rows) from the sensor's fixes, interpolated at the row's time
    /// (`-` reads standard input)
    #[arg(long, value_name = "FILE.csv")]
    pub platforms: Option<PathBuf>,
    /// With a motion model: write the smoothed tracks to FILE (CSV: target, time, x, y,
    /// vx, vy, std_x, std_y, std_vx, std_vy; `-` is standard output)
    #[arg(long, value_name = "FILE")]
    pub tracks: Option<PathBuf>,
    /// Also estimate each sensor's noise from the residuals (JSON `sigma_deg_estimated`).
    #[arg(long)]
    pub estimate_sigma: bool,
    /// Outlier-resistant estimation, any method: units whose bearings do not fit are left
    /// out (or their worst bearing) and the estimate is made again; what was left out is
    /// listed with the outliers (weight 0).
    #[arg(long)]
    pub robust: bool,
    /// A sensor without usable data is an error (default: a warning, its bias not
    /// estimated).
    #[arg(long)]
    pub strict: bool,
    /// Exact ML: a Gaussian prior N(0, S²) on every bias, degrees (a MAP estimate; the
    /// sensor file's columns bias_prior_std_deg, bias_prior_mean_deg override it per sensor).
    #[arg(long, value_name = "S")]
    pub bias_prior_std_deg: Option<f64>,
    /// The measurement file's conventions.
    #[command(flatten)]
    pub conventions: ConventionArgs,
    /// Write the full report, then exit with status 3 when the estimate did not converge or
    /// carries a warning.
    #[arg(long)]
    pub fail_on_warning: bool,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// A format of `passreg import --from`: its name and its `--help` line come from the
/// library ([`passreg::io::formats::Format`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FormatArg(pub passreg::io::formats::Format);

impl ValueEnum for FormatArg {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: LazyLock<Vec<FormatArg>> = LazyLock::new(|| {
            passreg::io::formats::Format::ALL
                .into_iter()
                .map(FormatArg)
                .collect()
        });
        &ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()).help(self.0.summary()))
    }
}

/// Arguments of `passreg import`.
#[derive(Clone, Debug, Args)]
pub struct ImportArgs {
    /// The format of the input files.
    #[arg(long, value_enum)]
    pub from: FormatArg,
    /// The input files (KrakenSDR CSV lines, Debrief replay or BRT files, df-aggregator
    /// databases, AIS CSV, aircraft.json snapshots).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Directory that receives sensors.csv, measurements.csv, platforms.csv,
    /// known_tracks.csv and import.json.
    #[arg(long, value_name = "DIR", value_parser = output_dir)]
    pub output_dir: PathBuf,
    /// Noise of every station's bearings, degrees (`S`), or of one station (`ID=S`);
    /// repeatable. Required for formats with bearings: no format gives one.
    #[arg(long, value_name = "S|ID=S")]
    pub sigma_deg: Vec<String>,
    /// A fixed station's position, degrees (used for all its rows, e.g. without GPS);
    /// repeatable.
    #[arg(long, value_name = "ID=LAT,LON")]
    pub station: Vec<String>,
    /// The frequency whose rows are read, Hz (one frequency per run).
    #[arg(long, value_name = "HZ")]
    pub frequency: Option<f64>,
    /// The target's name (default: the frequency where the format has one).
    #[arg(long, value_name = "NAME")]
    pub target: Option<String>,
    /// brt: the platform carrying the sensor, a track of a Debrief replay file (FILE) by
    /// its name (NAME, without quotes).
    #[arg(long, value_name = "FILE:NAME")]
    pub platform_track: Option<String>,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg crlb`.
#[derive(Clone, Debug, Args)]
pub struct CrlbArgs {
    /// Sensor file; `-` reads standard input.
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// True trajectory file (scan or time, x, y[, target]); `-` reads standard input.
    #[arg(long, value_name = "T.csv")]
    pub trajectory: PathBuf,
    /// Use only the (unit, sensor) pairs present in this measurement file (without it every
    /// sensor sees every trajectory point; for sensors that report at their own times give
    /// it; with clock offsets the sensor file's clock_offset_s puts its times on the
    /// trajectory's).
    #[arg(long, value_name = "M.csv")]
    pub measurements: Option<PathBuf>,
    /// Motion options: the bound of the motion model (the trajectory's times, or its scans
    /// times --scan-period).
    #[command(flatten)]
    pub motion: MotionArgs,
    /// A Gaussian prior N(0, S²) on every bias, degrees: the Bayesian bound (J + P⁻¹)⁻¹
    /// (the sensor file's columns bias_prior_std_deg, bias_prior_mean_deg override it).
    #[arg(long, value_name = "S")]
    pub bias_prior_std_deg: Option<f64>,
    /// Fixed transmitters at known places (as `estimate`'s); with --measurements, their
    /// bearings add their information to the biases of the sensors that took them.
    #[arg(long, value_name = "FILE.csv")]
    pub beacons: Option<PathBuf>,
    /// Moving sensors (as `estimate`'s), with --measurements: each measurement counts from
    /// its sensor's position at the row's time.
    #[arg(long, value_name = "FILE.csv")]
    pub platforms: Option<PathBuf>,
    /// Exit with status 3 after the report when it carries a warning.
    #[arg(long)]
    pub fail_on_warning: bool,
    /// Report options.
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg montecarlo`.
#[derive(Clone, Debug, Args)]
pub struct MontecarloArgs {
    #[arg(long, default_value = "paper", help = scenario_help())]
    pub scenario: String,
    /// Number of runs.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Seed; run r uses ChaCha8 stream r of this seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Estimators to run on every run's measurements.
    #[arg(
        long,
        value_enum,
        ignore_case = true,
        value_delimiter = ',',
        default_value = "ml,mlr,mmlr"
    )]
    pub methods: Vec<MethodArg>,
    #[arg(long, help = montecarlo_epsilon_help())]
    pub epsilon_deg: Option<f64>,
    /// Smallest crossing angle γ_min of a usable pair (modified MLR), degrees.
    #[arg(long, default_value_t = passreg::mlr::DEFAULT_MIN_CROSSING_DEG)]
    pub min_crossing_deg: f64,
    /// Step of the curves over the number of scans used (k = step, 2·step, …, N) in the
    /// JSON report, e.g. 10; 0 (the default) leaves them out: each point re-runs every
    /// estimator on the shorter data, which costs about ten times the plain experiment.
    #[arg(long, default_value_t = 0)]
    pub scan_step: usize,
    /// Outlier-resistant estimation for every method (see `estimate --help`).
    #[arg(long)]
    pub robust: bool,
    /// Motion options of exact ML and of the bound.
    #[command(flatten)]
    pub motion: MotionArgs,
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
    #[arg(long, value_name = "DIR", default_value = "reproduction", value_parser = output_dir)]
    pub output_dir: PathBuf,
    /// Report format of what is printed.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Also write the summary JSON (as `summary.json`) to FILE; `-` is standard output.
    #[arg(long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Arguments of `passreg plot`.
#[derive(Clone, Debug, Args)]
pub struct PlotArgs {
    /// Sensor file; `-` reads standard input.
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// Measurement file; `-` reads standard input; FORMAT:FILE reads a DF system's file.
    #[arg(long, value_name = "M.csv")]
    pub measurements: PathBuf,
    /// An estimate's JSON report (`passreg estimate --format json`) whose biases to use;
    /// without it, the data are estimated first with --method.
    #[arg(long, value_name = "EST.json")]
    pub estimate: Option<PathBuf>,
    /// Method of the estimate made without --estimate.
    #[arg(long, value_enum, ignore_case = true, default_value_t = MethodArg::ML)]
    pub method: MethodArg,
    /// The primary pair of MLR / modified MLR as two sensor ids, e.g. `A,B`.
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    pub primary: Option<Vec<String>>,
    /// Motion options of the estimate made without --estimate (as `estimate`'s): the scene
    /// then shows the smoothed tracks with their 1σ bands.
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Without a motion model: rows of one target within S seconds of a unit's first row
    /// form that unit (a `time` column) [default: equal times only]
    #[arg(long, value_name = "S")]
    pub time_tolerance: Option<f64>,
    /// Targets with known positions (as `estimate`'s): used by the estimate and marked in
    /// the scene
    #[arg(long, value_name = "FILE.csv")]
    pub known_tracks: Option<PathBuf>,
    /// Fixed transmitters at known places (as `estimate`'s): used by the estimate and
    /// marked in the scene
    #[arg(long, value_name = "FILE.csv")]
    pub beacons: Option<PathBuf>,
    /// Moving sensors (as `estimate`'s): the estimate measures from their positions at
    /// each row's time.
    #[arg(long, value_name = "FILE.csv")]
    pub platforms: Option<PathBuf>,
    /// Outlier-resistant estimation (as `estimate`'s); what it left out is marked.
    #[arg(long)]
    pub robust: bool,
    /// Exact ML: a Gaussian prior N(0, S²) on every bias, degrees (as `estimate`'s).
    #[arg(long, value_name = "S")]
    pub bias_prior_std_deg: Option<f64>,
    /// Directory that receives scene, residuals and residual_histogram (PNG and SVG).
    #[arg(long, value_name = "DIR", value_parser = output_dir)]
    pub output_dir: PathBuf,
    /// The measurement file's conventions.
    #[command(flatten)]
    pub conventions: ConventionArgs,
    /// Report options: the list of the files written (JSON: `output_dir`, `files`,
    /// `warnings`, `warning_codes`).
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg map`.
#[derive(Clone, Debug, Args)]
pub struct MapArgs {
    /// Sensor file (id, x, y or lat, lon, sigma_deg[, bias_prior_std_deg]); `-` reads
    /// standard input.
    #[arg(long, value_name = "S.csv")]
    pub sensors: PathBuf,
    /// A true trajectory (scan or time, x, y or lat, lon[, target]), every point seen by
    /// every sensor: adds the calibration and placement layers.
    #[arg(long, value_name = "T.csv")]
    pub trajectory: Option<PathBuf>,
    /// The area mapped, in the sensors' length unit (km east and north of the field's
    /// centre for lat/lon sensors) [default: the square framing the sensors and the
    /// trajectory, with a margin of a quarter of their span]
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "XMIN,XMAX,YMIN,YMAX"
    )]
    pub area: Option<Vec<f64>>,
    /// Grid points along each axis.
    #[arg(long, value_name = "N", default_value_t = passreg::map::DEFAULT_GRID)]
    pub grid: usize,
    /// The noise σ of the candidate sensor of the placement layer, degrees [default: the
    /// median σ of the sensors]
    #[arg(long, value_name = "S")]
    pub sigma_deg: Option<f64>,
    /// A Gaussian prior N(0, S²) on every bias, degrees: the position layer's second panel
    /// and the prior of the calibration and placement layers (the sensor file's
    /// bias_prior_std_deg column overrides it).
    #[arg(long, value_name = "S")]
    pub bias_prior_std_deg: Option<f64>,
    /// The smallest crossing angle γ_min, degrees: the primary pair's blind-spot band is
    /// where its lines cross at less.
    #[arg(long, value_name = "G", default_value_t = passreg::mlr::DEFAULT_MIN_CROSSING_DEG)]
    pub min_crossing_deg: f64,
    /// The primary pair as two sensor ids, e.g. `A,B` (default: the first two sensors).
    #[arg(long, value_delimiter = ',', value_name = "A,B")]
    pub primary: Option<Vec<String>>,
    /// Directory that receives each layer's PNG, SVG and CSV and map.json.
    #[arg(long, value_name = "DIR", value_parser = output_dir)]
    pub output_dir: PathBuf,
    /// Report options (the summary: text, or the JSON of map.json).
    #[command(flatten)]
    pub report: ReportArgs,
}

/// Arguments of `passreg completions`.
#[derive(Clone, Debug, Args)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum, ignore_case = true)]
    pub shell: Shell,
    /// Report options: text is the script itself; JSON is `{"shell": …, "script": …}`.
    #[command(flatten)]
    pub report: ReportArgs,
}

//! The options of the estimators ([`EstimatorOptions`], shared by `estimate` and
//! `montecarlo`) and the `estimate` request ([`EstimateRequest`]), resolved in the steps
//! of the command so that the first error is the same at every front end:
//!
//! 1. [`EstimateRequest::plan`], before any file is read: a motion model or known tracks
//!    with a method other than exact ML, the outputs that do not apply with (or without)
//!    one, the options the method does not use, the time tolerance with a motion model,
//!    NCV without its process noise; the result says how to read the measurements;
//! 2. [`EstimatePlan::resolve`], once the sensors and the measurements are read: the time
//!    tolerance on scans, the motion options that do not apply to the data, the primary
//!    pair by sensor ids, and the settings checked by the method's configuration;
//! 3. [`ResolvedEstimate::run`]: the estimate over the sensors with usable data and its
//!    analysis; its report has the notices first in the diagnostics' warnings.

use std::time::Instant;

use crate::angle::deg_to_rad;
use crate::beacon::{Beacon, BeaconPriors};
use crate::coverage::CoveredEstimate;
use crate::diagnostics::{Analysis, DiagnosticsOptions, analyse};
use crate::error::Result;
use crate::estimator::Method;
use crate::io::ReadOptions;
use crate::measurements::Measurements;
use crate::mlr::MlrConfig;
use crate::motion::{KnownTracks, Motion, MotionConfig};
use crate::report::{EstimateReport, EstimateTimings};
use crate::sensor::Sensor;
use crate::settings::estimate_covered;
use crate::settings::{EstimatorSettings, build_estimator};

use super::conventions::{ConventionOptions, Hint, ReadContext};
use super::motion::MotionOptions;
use crate::magnetic::DeclinationSummary;
use crate::warning::Warning;

use super::notice::{Notice, NoticeKind, RequestError, spelled, warnings};
use super::option::{OptionId, Spelling};

/// The estimator options as given (`None` / `false`: not given).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EstimatorOptions {
    /// The MLRs' stopping threshold ε, degrees.
    pub epsilon_deg: Option<f64>,
    /// The iteration limit.
    pub max_iterations: Option<usize>,
    /// The modified MLR's γ_min, degrees.
    pub min_crossing_deg: Option<f64>,
    /// The MLRs' primary pair as two sensor ids.
    pub primary: Option<Vec<String>>,
    /// Outlier-resistant estimation.
    pub robust: bool,
    /// The motion options of exact ML.
    pub motion: MotionOptions,
    /// The std of a Gaussian prior on every bias, degrees (exact ML, math.md §15).
    pub bias_prior_std_deg: Option<f64>,
}

/// The options that apply to some methods only, in the order of the notices of `estimate`
/// (`--epsilon-deg`, `--primary`, `--min-crossing-deg`, then exact ML's motion options).
const METHOD_OPTIONS: [OptionId; 8] = [
    OptionId::EpsilonDeg,
    OptionId::Primary,
    OptionId::MinCrossingDeg,
    OptionId::ProcessNoise,
    OptionId::ScanPeriod,
    OptionId::EstimateTimeOffsets,
    OptionId::TimeReference,
    OptionId::BiasPriorStdDeg,
];

/// The options of which a Monte Carlo experiment says that none of its methods uses them,
/// in its order (the motion options apply to exact ML and to the bound: never ignored).
const EXPERIMENT_OPTIONS: [OptionId; 3] = [
    OptionId::EpsilonDeg,
    OptionId::Primary,
    OptionId::MinCrossingDeg,
];

impl EstimatorOptions {
    /// The options of `montecarlo`: the estimator settings and the motion options, in the
    /// order of `passreg estimate --help`.
    pub const OPTIONS: [OptionId; 10] = [
        OptionId::EpsilonDeg,
        OptionId::MaxIterations,
        OptionId::MinCrossingDeg,
        OptionId::Primary,
        OptionId::Motion,
        OptionId::ProcessNoise,
        OptionId::ScanPeriod,
        OptionId::EstimateTimeOffsets,
        OptionId::TimeReference,
        OptionId::Robust,
    ];

    /// Whether the option `id` was given.
    pub fn given(&self, id: OptionId) -> bool {
        match id {
            OptionId::EpsilonDeg => self.epsilon_deg.is_some(),
            OptionId::MaxIterations => self.max_iterations.is_some(),
            OptionId::MinCrossingDeg => self.min_crossing_deg.is_some(),
            OptionId::Primary => self.primary.is_some(),
            OptionId::Robust => self.robust,
            OptionId::BiasPriorStdDeg => self.bias_prior_std_deg.is_some(),
            other => self.motion.given(other),
        }
    }

    /// The notices for the options given that `method` does not use.
    pub fn not_for_method(&self, method: Method) -> Vec<Notice> {
        METHOD_OPTIONS
            .into_iter()
            .filter(|&id| self.given(id) && !id.applies_to(method))
            .map(|id| Notice::new(id, NoticeKind::NotForMethod(method)))
            .collect()
    }

    /// The notices for the options given that none of `methods` uses (a Monte Carlo
    /// experiment).
    pub fn left_out_by(&self, methods: &[Method]) -> Vec<Notice> {
        EXPERIMENT_OPTIONS
            .into_iter()
            .filter(|&id| self.given(id) && !methods.iter().any(|&m| id.applies_to(m)))
            .map(|id| Notice::new(id, NoticeKind::LeftOutByMethods))
            .collect()
    }

    /// `base` with the options applied and `motion` the motion configuration; `sensors`
    /// resolve the primary pair's ids (an error names `primary`). The values are checked
    /// by the methods' configurations ([`build_estimator`]), not here.
    pub fn settings(
        &self,
        mut base: EstimatorSettings,
        sensors: &[Sensor],
        motion: MotionConfig,
    ) -> Result<EstimatorSettings> {
        if let Some(e) = self.epsilon_deg {
            base.epsilon_rad = deg_to_rad(e);
        }
        if let Some(n) = self.max_iterations {
            base.max_iterations = Some(n);
        }
        if let Some(g) = self.min_crossing_deg {
            base.min_crossing_rad = deg_to_rad(g);
        }
        if let Some(ids) = &self.primary {
            base.primary = MlrConfig::default().primary_ids(sensors, ids)?.primary;
        }
        base.robust = self.robust;
        base.motion = motion;
        base.bias_prior_std_rad = self.bias_prior_std_deg.map(deg_to_rad);
        Ok(base)
    }
}

/// The `estimate` request as given.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateRequest {
    /// The method.
    pub method: Method,
    /// The estimator options.
    pub options: EstimatorOptions,
    /// Without a motion model: rows of one target within this many seconds of a unit's
    /// first row form that unit.
    pub time_tolerance: Option<f64>,
    /// Whether known tracks are given (read by the front end).
    pub known_tracks: bool,
    /// Whether beacons are given (read by the front end, math.md §18).
    pub beacons: bool,
    /// Whether platform tracks are given (read by the front end with the measurements,
    /// math.md §19; every method uses the stations they give).
    pub platforms: bool,
    /// Whether the per-unit positions are asked for (the command line's `--positions`).
    pub positions: bool,
    /// Whether the smoothed tracks are asked for (the command line's `--tracks`).
    pub tracks: bool,
    /// Also estimate each sensor's noise from the residuals.
    pub estimate_sigma: bool,
    /// A sensor without usable data is an error.
    pub strict: bool,
    /// How the measurement file measures its azimuths (math.md §14).
    pub conventions: ConventionOptions,
}

impl EstimateRequest {
    /// The options of `estimate` that are not an output or about the process, in the
    /// order of `passreg estimate --help` (Python's keywords): those of [`OptionId::ALL`]
    /// from `epsilon_deg` to `date`.
    pub const OPTIONS: &'static [OptionId] = OptionId::ALL.split_at(2).1.split_at(21).0;

    /// The request of `method` with every option at its default.
    pub fn new(method: Method) -> Self {
        EstimateRequest {
            method,
            options: EstimatorOptions::default(),
            time_tolerance: None,
            known_tracks: false,
            beacons: false,
            platforms: false,
            positions: false,
            tracks: false,
            estimate_sigma: false,
            strict: false,
            conventions: ConventionOptions::default(),
        }
    }

    /// Step 1 (module docs): what the options refuse whatever the data, and how to read
    /// the measurements.
    pub fn plan(&self) -> std::result::Result<EstimatePlan<'_>, RequestError> {
        let method = self.method;
        let model = self.options.motion.model();
        let active = model != Motion::None || self.known_tracks;
        if active && !method.capabilities().motion {
            return Err(RequestError::MlOnly {
                option: if model != Motion::None {
                    OptionId::Motion
                } else {
                    OptionId::KnownTracks
                },
                motion: model,
                method,
            });
        }
        if active {
            if self.positions {
                return Err(RequestError::NotWithMotion(OptionId::Positions));
            }
        } else if self.tracks {
            return Err(RequestError::TracksNeedMotion);
        }
        let mut notices = self.options.not_for_method(method);
        if self.beacons && !OptionId::Beacons.applies_to(method) {
            notices.push(Notice::new(
                OptionId::Beacons,
                NoticeKind::NotForMethod(method),
            ));
        }
        // Units of rows within a tolerance: only without a motion model (a motion model
        // keeps every row at its own time).
        let tolerance = match self.time_tolerance {
            Some(_) if active => {
                notices.push(Notice::new(
                    OptionId::TimeTolerance,
                    NoticeKind::NotWithMotion,
                ));
                None
            }
            t => t,
        };
        let (conventions, date) = self.conventions.read()?;
        let read_options = ReadOptions {
            time_tolerance_s: tolerance,
            conventions,
            date,
        };
        read_options.check()?;
        self.options.motion.check()?;
        Ok(EstimatePlan {
            request: self,
            read_options,
            notices,
        })
    }
}

/// An `estimate` request past step 1: how to read the measurements.
#[derive(Clone, Debug)]
pub struct EstimatePlan<'a> {
    request: &'a EstimateRequest,
    /// How to read the measurements (the time tolerance, when it applies).
    pub read_options: ReadOptions,
    notices: Vec<Notice>,
}

impl EstimatePlan<'_> {
    /// The notices so far (options the method does not use, the time tolerance with a
    /// motion model).
    pub fn notices(&self) -> &[Notice] {
        &self.notices
    }

    /// Step 2 (module docs): the settings for the `sensors` and `measurements` read, with
    /// the known tracks (when given), and every notice.
    pub fn resolve(
        self,
        sensors: &[Sensor],
        measurements: &Measurements,
        known_tracks: Option<KnownTracks>,
    ) -> std::result::Result<ResolvedEstimate, RequestError> {
        let r = self.request;
        let mut notices = self.notices;
        let timed = measurements.time_axis().is_some();
        let tolerance = self.read_options.time_tolerance_s;
        if tolerance.is_some() && !timed {
            notices.push(Notice::new(OptionId::TimeTolerance, NoticeKind::NeedsTimes));
        }
        notices.extend(r.conventions.notices(timed));
        let (mut motion, motion_notices) = r.options.motion.resolve(timed, r.known_tracks)?;
        // For another method the motion options are ignored as options it does not use.
        if r.method.capabilities().motion {
            notices.extend(motion_notices);
        }
        motion.known_tracks = known_tracks;
        motion.tracks = r.tracks;
        // The noise estimate reads the rows' leverages (math.md §11).
        motion.leverages = r.estimate_sigma;
        // The sensor file's prior columns, for a method without a prior.
        if !r.method.capabilities().bias_prior && sensors.iter().any(Sensor::has_prior_columns) {
            notices.push(Notice::new(
                OptionId::BiasPriorStdDeg,
                NoticeKind::ColumnsNotForMethod(r.method),
            ));
        }
        let settings = r
            .options
            .settings(EstimatorSettings::default(), sensors, motion)?;
        build_estimator(r.method, &settings)?;
        Ok(ResolvedEstimate {
            method: r.method,
            settings,
            strict: r.strict,
            estimate_sigma: r.estimate_sigma,
            time_tolerance_s: tolerance.filter(|_| timed),
            notices,
            conventions: r.conventions.clone(),
            read: ReadContext::default(),
            beacons: None,
        })
    }
}

/// An `estimate` request resolved: what to run.
#[derive(Clone, Debug)]
pub struct ResolvedEstimate {
    /// The method.
    pub method: Method,
    /// The settings, checked.
    pub settings: EstimatorSettings,
    /// A sensor without usable data is an error.
    pub strict: bool,
    /// Also estimate each sensor's noise.
    pub estimate_sigma: bool,
    /// The time tolerance that grouped timestamped rows into units (the report's
    /// `settings.time_tolerance_s`).
    pub time_tolerance_s: Option<f64>,
    /// The options given that do not apply.
    pub notices: Vec<Notice>,
    /// The convention options given.
    pub conventions: ConventionOptions,
    /// What the readers noted (see [`ResolvedEstimate::noting`]).
    pub read: ReadContext,
    /// The beacons (see [`ResolvedEstimate::with_beacons`]).
    pub beacons: Option<Vec<Beacon>>,
}

impl ResolvedEstimate {
    /// Whether the targets' tracks are NCV (its χ² holds the prior's terms).
    fn ncv(&self) -> bool {
        self.settings.motion.motion == crate::motion::Motion::Ncv
    }

    /// The request with what the readers noted about the tables (the conventions'
    /// warnings, the declinations of the report).
    pub fn noting(mut self, read: ReadContext) -> Self {
        self.read = read;
        self
    }

    /// The request with the beacons read by the front end (math.md §18), for a method
    /// with a bias prior (for another, the plan's notice says they are not used). A beacon
    /// that is also a known track's target is an error.
    pub fn with_beacons(mut self, beacons: Option<Vec<Beacon>>) -> Result<Self> {
        if !OptionId::Beacons.applies_to(self.method) {
            return Ok(self);
        }
        if let (Some(b), Some(k)) = (&beacons, &self.settings.motion.known_tracks) {
            let targets: Vec<&str> = k.points.iter().map(|p| p.target.as_str()).collect();
            crate::beacon::check_known_targets(b, &targets)?;
        }
        self.beacons = beacons;
        Ok(self)
    }

    /// Step 3 (module docs): the estimate and its analysis. `read_s`: the seconds taken by
    /// the inputs. With beacons (math.md §18) their bearings become priors on the biases of
    /// the sensors that took them; the estimate and its analysis are of the other
    /// measurements ([`Outcome::measurements`]), and the report has the beacons' fit.
    pub fn run(
        mut self,
        sensors: &[Sensor],
        measurements: &Measurements,
        read_s: f64,
    ) -> Result<Outcome> {
        let Some(beacons) = self.beacons.take() else {
            return self.run_on(sensors, measurements, read_s, None);
        };
        let priors = BeaconPriors::new(sensors, measurements, &beacons);
        let with = priors.apply(sensors, self.settings.bias_prior_std_rad);
        let ncv = self.ncv();
        let mut out = self.run_on(&with, &priors.others, read_s, Some(&priors))?;
        let beta = out.covered.estimate.bias_rad.as_slice().to_vec();
        let information: Vec<f64> = out
            .covered
            .estimate
            .covariance_rad2
            .diagonal()
            .iter()
            .map(|v| 1.0 / v)
            .collect();
        let fits: Vec<_> = priors
            .seen
            .iter()
            .map(|seen| {
                crate::beacon::fit(
                    sensors,
                    measurements,
                    &priors,
                    &beacons,
                    seen,
                    &beta,
                    &information,
                )
            })
            .collect();
        // The overall fit is of every bearing: the beacons' χ² and rows added (the
        // others' dof already counts every bias, so the leverages cancel: math.md §18).
        let d = &mut out.analysis.diagnostics;
        d.cost += fits.iter().map(|f| f.chi2).sum::<f64>();
        d.dof += priors.rows() as i64;
        d.chi2_p_value = crate::stats::chi_square_p_value(d.cost, d.dof as f64);
        // The χ² test's findings are those of that fit.
        let high = crate::diagnostics::chi2_high_warning(d.cost, d.dof, d.chi2_p_value);
        let code = crate::warning::WarningCode::Chi2High;
        match (d.warnings.iter().position(|w| w.code() == code), high) {
            (Some(k), Some(w)) => d.warnings[k] = w,
            (Some(k), None) => drop(d.warnings.remove(k)),
            (None, Some(w)) => d.warnings.push(w),
            (None, None) => {}
        }
        out.hints.retain(|h| !matches!(h, Hint::Chi2Low { .. }));
        if out.covered.estimate.converged() {
            out.hints
                .extend(super::conventions::chi2_low_hint(&out.analysis, ncv));
        }
        let reports = crate::report::beacons::beacon_reports(sensors, &beacons, &priors, &fits);
        out.beacon_warnings = crate::report::beacons::beacon_warnings(&beacons, &priors, &reports);
        out.beacons = Some(BeaconOutcome {
            beacons,
            priors,
            reports,
        });
        Ok(out)
    }

    /// [`Self::run`] on `measurements` (without the beacons' bearings, whose `priors` the
    /// sensors carry, when given).
    fn run_on(
        self,
        sensors: &[Sensor],
        measurements: &Measurements,
        read_s: f64,
        priors: Option<&BeaconPriors>,
    ) -> Result<Outcome> {
        let t = Instant::now();
        let covered = self.covered(sensors, measurements, priors).map_err(|e| {
            // Radians read as degrees explain a refusal better than another convention.
            let radians = super::conventions::read_hints(&self.conventions, &self.read)
                .iter()
                .any(|h| matches!(h, Hint::Radians { .. }));
            let e = super::conventions::with_read_hints(e, &self.conventions, &self.read);
            // Bearings relative to a platform have no bearing convention (math.md §14.4).
            if radians || self.read.notes.relative {
                return e;
            }
            super::conventions::with_other_convention_hint(
                e,
                &self.conventions,
                self.method,
                &self.settings,
                sensors,
                measurements,
            )
        })?;
        let solve_s = t.elapsed().as_secs_f64();
        let options = DiagnosticsOptions {
            estimate_sigma: self.estimate_sigma,
            ..Default::default()
        };
        let analysis = analyse(sensors, measurements, &covered.estimate, &options);
        let mut hints = super::conventions::read_hints(&self.conventions, &self.read);
        // The fit's hints speak of the data only at an optimum.
        let radians = hints.iter().any(|h| matches!(h, Hint::Radians { .. }));
        if covered.estimate.converged() {
            hints.extend(super::conventions::chi2_low_hint(&analysis, self.ncv()));
        }
        // Radians read as degrees explain a misfit better than another convention.
        // Bearings relative to a platform have no bearing convention (math.md §14.4).
        if covered.estimate.converged() && !radians && !self.read.notes.relative {
            hints.extend(super::conventions::other_convention_hint(
                &self.conventions,
                self.method,
                &self.settings,
                sensors,
                measurements,
                &analysis,
            ));
        }
        Ok(Outcome {
            covered,
            analysis,
            settings: self.settings,
            time_tolerance_s: self.time_tolerance_s,
            timings: EstimateTimings { read_s, solve_s },
            notices: self.notices,
            hints,
            declinations: self.read.notes.declinations,
            beacons: None,
            beacon_warnings: Vec::new(),
        })
    }

    /// The estimate over the sensors with usable data; with beacons' `priors`, a sensor
    /// whose only data are beacons' bearings takes its bias from them, and without three
    /// sensors of usable target data the biases are the beacons' alone (`strict`: a sensor
    /// with neither is an error; with a motion model, the estimate's own, math.md §11).
    fn covered(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        priors: Option<&BeaconPriors>,
    ) -> Result<CoveredEstimate> {
        let Some(p) = priors else {
            return estimate_covered(
                self.method,
                &self.settings,
                sensors,
                measurements,
                self.strict,
            );
        };
        let usable = crate::coverage::sensors_with_data(measurements);
        let motion = self.settings.motion.is_active();
        let usable = usable.iter().filter(|&&u| u).count() >= 3;
        let covered = if !measurements.is_empty() && (motion || usable) {
            // With a motion model a beacon's prior makes its sensor take part
            // (`coverage/motion.rs`): `strict` is the estimate's, naming what each lacks.
            let strict = self.strict && motion;
            let c = estimate_covered(self.method, &self.settings, sensors, measurements, strict)?;
            crate::coverage::with_beacon_priors(c, &p.per_sensor)
        } else {
            crate::coverage::from_beacon_priors(
                self.method,
                sensors,
                measurements.n_units(),
                &p.per_sensor,
            )?
        };
        if self.strict && !covered.without_data.is_empty() {
            return Err(crate::error::Error::NotObservable {
                reason: format!(
                    "sensor(s) {} have no measurement in a scan seen by three or more sensors \
                     and no bearing of a beacon (strict: every sensor must have usable data)",
                    crate::coverage::sensor_names(sensors, &covered.without_data)
                ),
                condition_number: None,
            });
        }
        Ok(covered)
    }
}

/// What the beacons gave an estimate (math.md §18).
#[derive(Clone, Debug)]
pub struct BeaconOutcome {
    /// The beacons.
    pub beacons: Vec<Beacon>,
    /// Their bearings split from the measurements and turned into priors.
    pub priors: BeaconPriors,
    /// The report of each.
    pub reports: Vec<crate::report::beacons::BeaconReport>,
}

/// An estimate and its analysis, with the settings it was made with.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The estimate over all sensors.
    pub covered: CoveredEstimate,
    /// Its analysis.
    pub analysis: Analysis,
    /// The settings used.
    pub settings: EstimatorSettings,
    /// The time tolerance that grouped timestamped rows.
    pub time_tolerance_s: Option<f64>,
    /// Seconds reading and estimating.
    pub timings: EstimateTimings,
    /// The options given that do not apply.
    pub notices: Vec<Notice>,
    /// The findings of the conventions' checks (math.md §14).
    pub hints: Vec<Hint>,
    /// With a magnetic north: per sensor, the declinations applied.
    pub declinations: Option<Vec<Option<DeclinationSummary>>>,
    /// With beacons: their priors and fit.
    pub beacons: Option<BeaconOutcome>,
    /// The beacons' warnings.
    pub beacon_warnings: Vec<Warning>,
}

impl Outcome {
    /// Every warning: the notices spelled as `s` spells them, then the analysis's, then
    /// the conventions' hints.
    pub fn warnings(&self, s: Spelling) -> Vec<Warning> {
        // The noise estimate is suggested where it was not asked for.
        let suggest = self.analysis.sigma_rad_estimated.is_none();
        let mut w = warnings(&self.notices, s);
        w.extend(
            self.analysis
                .diagnostics
                .warnings
                .iter()
                .map(|x| spelled(x, s, suggest)),
        );
        w.extend(self.hints.iter().map(|h| h.warning(s)));
        w.extend(self.beacon_warnings.iter().cloned());
        w
    }

    /// The registered rows of `measurements` (as read, `sensors` as given): those of
    /// [`Outcome::measurements`], then the beacons' bearings with their residuals at the
    /// beacons' positions (note `beacon`).
    pub fn registered_rows(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
    ) -> Vec<crate::report::tables::RegisteredRow> {
        let est = &self.covered.estimate;
        let mut rows = crate::report::tables::registered_rows(
            sensors,
            self.measurements(measurements),
            est,
            &self.analysis,
        );
        if let Some(b) = &self.beacons {
            rows.extend(crate::report::beacons::beacon_registered_rows(
                sensors,
                measurements,
                &b.beacons,
                &b.priors,
                est.bias_rad.as_slice(),
            ));
        }
        rows
    }

    /// The measurements the estimate and its analysis are of: `given` without the
    /// beacons' bearings when there are beacons (the units of [`Estimate::positions`] and
    /// of the analysis).
    ///
    /// [`Estimate::positions`]: crate::estimator::Estimate::positions
    pub fn measurements<'a>(&'a self, given: &'a Measurements) -> &'a Measurements {
        match &self.beacons {
            Some(b) => &b.priors.others,
            None => given,
        }
    }

    /// The report of the estimate (interface.md, "JSON of estimate"), its warnings
    /// [`Outcome::warnings`].
    pub fn report(
        &self,
        sensors: &[Sensor],
        measurements: &Measurements,
        s: Spelling,
    ) -> EstimateReport {
        let mut r = EstimateReport::with_analysis(
            &self.covered.estimate,
            sensors,
            self.measurements(measurements),
            self.timings.clone(),
            &self.analysis,
            Some(&self.settings),
        );
        if let Some(settings) = r.settings.as_mut() {
            settings.time_tolerance_s = self.time_tolerance_s;
        }
        r.diagnostics.warnings = self.warnings(s);
        if let Some(b) = &self.beacons {
            r.beacons = b.reports.clone();
        }
        if let Some(d) = &self.declinations {
            for (e, d) in r.sensors.iter_mut().zip(d) {
                if let Some(d) = d {
                    e.declination_deg = Some(d.mean_deg);
                    if d.varies() {
                        e.declination_min_deg = Some(d.min_deg);
                        e.declination_max_deg = Some(d.max_deg);
                    }
                }
            }
        }
        r
    }
}

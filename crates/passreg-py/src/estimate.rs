//! `passreg.estimate` (the native part): the steps of `passreg estimate`, in its order, so
//! that the first error is the same: the keywords and the types of their values, the
//! method, what a motion model (or known tracks) refuses, the time tolerance, the sensor
//! table, the measurement table, the motion configuration, the known tracks, the settings
//! (checked by the library); then the estimate over the sensors with usable data
//! ([`passreg::settings::estimate_covered`]) and its analysis
//! ([`passreg::diagnostics::analyse`]), with the command line's warnings (keywords the
//! method does not use, motion keywords that do not apply) first in the diagnostics'
//! warnings. The result keeps the estimate, its analysis and the tables, so that the
//! report, the registered measurements, the positions and the tracks are built when asked
//! for. With a motion model the smoothed tracks are always computed (the command line
//! computes them for `--tracks` only; they change nothing else).

use std::sync::OnceLock;
use std::time::Instant;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use passreg::coverage::CoveredEstimate;
use passreg::diagnostics::{Analysis, DiagnosticsOptions, analyse};
use passreg::io::ReadOptions;
use passreg::motion::Motion;
use passreg::report::tables::{TrackRow, position_rows, registered_rows, track_rows};
use passreg::report::{EstimateReport, EstimateTimings, matrix_deg2, wrap_deg};
use passreg::settings::{EstimatorSettings, build_estimator, estimate_covered};
use passreg::{Measurements, Method, Sensor, UnitAt};

use crate::errors::{input, to_py};
use crate::options::{Options, known_tracks_table};
use crate::tables::{self, Table};
use crate::{method, runtime};

/// Estimates the biases; see the module docs.
#[pyfunction]
#[pyo3(signature = (sensors, measurements, method_name, options = None))]
pub fn estimate(
    py: Python<'_>,
    sensors: Table<'_>,
    measurements: Table<'_>,
    method_name: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyEstimate> {
    let t0 = Instant::now();
    let parsed = Options::parse("estimate", options)?;
    let known = known_tracks_table(options)?;
    let options = parsed;
    let method = method(method_name)?;
    let model = options.motion_model();
    let active = model != Motion::None || known.is_some();
    if active && method != Method::Ml {
        return Err(input(format!(
            "{} is implemented for method \"ml\" only (exact ML over the tracks), not method \"{}\"",
            if model != Motion::None {
                format!("motion {}", model.name())
            } else {
                "known_tracks".to_string()
            },
            method.name()
        )));
    }
    if active && options.estimate_sigma {
        return Err(input(
            "estimate_sigma does not apply with a motion model or known tracks (the noise \
             estimate is implemented for the per-unit model only)",
        ));
    }
    let mut warnings = options.inapplicable(method);
    // Units of rows within a tolerance: only without a motion model (a motion model keeps
    // every row at its own time).
    let tolerance = match options.time_tolerance {
        Some(_) if active => {
            warnings.push(
                "time_tolerance applies without a motion model (with one every row keeps its \
                 own time); ignored"
                    .into(),
            );
            None
        }
        t => t,
    };
    let read_options = ReadOptions {
        time_tolerance_s: tolerance,
    };
    read_options.check().map_err(to_py)?;
    let sensors = tables::sensors(&sensors)?;
    let measurements = tables::measurements(&measurements, &sensors, &read_options)?;
    let timed = measurements.time_axis().is_some();
    if tolerance.is_some() && !timed {
        warnings.push(
            "time_tolerance applies to a time column; the measurements have scans; ignored".into(),
        );
    }
    let (mut motion, motion_warnings) = options.motion_config(timed, known.is_some())?;
    if method == Method::Ml {
        warnings.extend(motion_warnings);
    }
    if let Some(k) = &known {
        motion.known_tracks = Some(tables::known_tracks(k)?);
    }
    motion.tracks = motion.is_active();
    let settings = options.settings(EstimatorSettings::default(), &sensors, motion)?;
    build_estimator(method, &settings).map_err(to_py)?;
    let read_s = t0.elapsed().as_secs_f64();
    let (covered, analysis, solve_s) = py
        .detach(|| {
            let t = Instant::now();
            let covered =
                estimate_covered(method, &settings, &sensors, &measurements, options.strict)?;
            let solve_s = t.elapsed().as_secs_f64();
            let diagnostics = DiagnosticsOptions {
                estimate_sigma: options.estimate_sigma,
                ..Default::default()
            };
            let mut analysis = analyse(&sensors, &measurements, &covered.estimate, &diagnostics);
            analysis.diagnostics.warnings.splice(0..0, warnings);
            Ok::<_, passreg::Error>((covered, analysis, solve_s))
        })
        .map_err(to_py)?;
    Ok(PyEstimate {
        sensors,
        measurements,
        covered,
        analysis,
        settings,
        time_tolerance_s: tolerance.filter(|_| timed),
        timings: EstimateTimings { read_s, solve_s },
        report: OnceLock::new(),
    })
}

/// The result of `passreg.estimate` (the native part; `passreg.EstimateResult` wraps it).
#[pyclass(module = "passreg._passreg", frozen, name = "Estimate")]
pub struct PyEstimate {
    sensors: Vec<Sensor>,
    measurements: Measurements,
    covered: CoveredEstimate,
    analysis: Analysis,
    settings: EstimatorSettings,
    /// The time tolerance that grouped timestamped rows (the report's
    /// `settings.time_tolerance_s`).
    time_tolerance_s: Option<f64>,
    timings: EstimateTimings,
    /// The report, built on first use.
    report: OnceLock<EstimateReport>,
}

impl PyEstimate {
    /// The command line's report of this estimate.
    fn report(&self) -> &EstimateReport {
        self.report.get_or_init(|| {
            let mut r = EstimateReport::with_analysis(
                &self.covered.estimate,
                &self.sensors,
                &self.measurements,
                self.timings.clone(),
                &self.analysis,
                Some(&self.settings),
            );
            if let Some(s) = r.settings.as_mut() {
                s.time_tolerance_s = self.time_tolerance_s;
            }
            r
        })
    }

    /// Whether the estimate went through the track blocks (a motion model or known tracks).
    fn tracked(&self) -> bool {
        self.settings.motion.is_active()
    }

    /// Sensor id → `f(i)`, in sensor order.
    fn per_sensor<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(usize) -> f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (i, s) in self.sensors.iter().enumerate() {
            d.set_item(&s.id, f(i))?;
        }
        Ok(d)
    }
}

#[pymethods]
impl PyEstimate {
    /// The report as JSON text: the command line's `estimate --format json`.
    fn json(&self) -> PyResult<String> {
        serde_json::to_string(self.report()).map_err(runtime)
    }

    /// Sensor id → estimated bias, degrees wrapped to (−180°, 180°] (the report's
    /// `bias_deg`), in sensor order; NaN for a sensor without usable data.
    fn bias_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = &self.covered.estimate.bias_rad;
        self.per_sensor(py, |i| wrap_deg(b[i].to_degrees()))
    }

    /// Sensor id → standard deviation of the bias, degrees (the report's `std_deg`);
    /// NaN for a sensor without usable data.
    fn std_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.report();
        let d = PyDict::new(py);
        for s in &r.sensors {
            d.set_item(&s.id, s.std_deg.unwrap_or(f64::NAN))?;
        }
        Ok(d)
    }

    /// The covariance of the biases, degrees², an n × n array in sensor order (NaN in the
    /// row and column of a sensor without usable data, `null` in the JSON).
    fn covariance_deg2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = matrix_deg2(&self.covered.estimate.covariance_rad2);
        let n = rows.len();
        let flat: Vec<f64> = rows
            .into_iter()
            .flatten()
            .map(|v| if v.is_finite() { v } else { f64::NAN })
            .collect();
        PyArray1::from_vec(py, flat).reshape([n, n])
    }

    /// The ids of the sensors without usable data (not estimated), in sensor order.
    #[getter]
    fn sensors_without_data(&self) -> Vec<String> {
        self.covered
            .without_data
            .iter()
            .map(|&i| self.sensors[i].id.clone())
            .collect()
    }

    /// The method's name (`ml`, `mlr`, `mmlr`).
    #[getter]
    fn method(&self) -> &'static str {
        self.covered.estimate.method.name()
    }

    /// Iterations performed.
    #[getter]
    fn iterations(&self) -> usize {
        self.covered.estimate.iterations
    }

    /// Whether the stopping rule was met.
    #[getter]
    fn converged(&self) -> bool {
        self.covered.estimate.converged()
    }

    /// The warnings of the estimate (the report's `diagnostics.warnings`: what the
    /// command line prints on standard error).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.analysis.diagnostics.warnings.clone()
    }

    /// `(read_s, solve_s)`: the time taken by the inputs (reading files, or taking the
    /// columns) and by the estimation alone, seconds.
    #[getter]
    fn timings(&self) -> (f64, f64) {
        (self.timings.read_s, self.timings.solve_s)
    }

    /// Every measurement with its registration, as columns: the command line's
    /// `--registered` table (`target` first when the measurements name targets; empty
    /// fields there are NaN here).
    fn registered_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = registered_rows(
            &self.sensors,
            &self.measurements,
            &self.covered.estimate,
            &self.analysis,
        );
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        if rows.iter().any(|r| !r.target.is_empty()) {
            d.set_item(
                "target",
                PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
            )?;
        }
        key_column(py, &d, rows.iter().map(|r| (&r.at, r.scan)))?;
        d.set_item(
            "sensor",
            PyList::new(py, rows.iter().map(|r| r.sensor.as_str()))?,
        )?;
        d.set_item("azimuth_deg", array(py, rows.iter().map(|r| r.azimuth_deg)))?;
        d.set_item(
            "azimuth_registered_deg",
            array(py, rows.iter().map(|r| nan(r.azimuth_registered_deg))),
        )?;
        d.set_item(
            "residual_deg",
            array(py, rows.iter().map(|r| nan(r.residual_deg))),
        )?;
        d.set_item(
            "normalized_residual",
            array(py, rows.iter().map(|r| nan(r.normalized_residual))),
        )?;
        d.set_item("used", array(py, rows.iter().map(|r| r.used)))?;
        d.set_item(
            "note",
            PyList::new(py, rows.iter().map(|r| r.note.as_str()))?,
        )?;
        Ok(d)
    }

    /// Every unit's position at the estimate and its covariance, as columns: the command
    /// line's `--positions` table (empty fields there are NaN here). With a motion model
    /// or known tracks an `InputError`, as `--positions` is at the command line: the
    /// positions are the tracks ([`PyEstimate::track_columns`]).
    fn position_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if self.tracked() {
            return Err(input(
                "positions() does not apply with a motion model or known tracks (the \
                 positions are the tracks: use tracks())",
            ));
        }
        let rows = position_rows(
            &self.sensors,
            &self.measurements,
            &self.covered.estimate,
            &self.analysis,
        );
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        d.set_item(
            "target",
            PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
        )?;
        key_column(py, &d, rows.iter().map(|r| (&r.at, r.scan)))?;
        d.set_item("x", array(py, rows.iter().map(|r| nan(r.x))))?;
        d.set_item("y", array(py, rows.iter().map(|r| nan(r.y))))?;
        d.set_item("var_x", array(py, rows.iter().map(|r| nan(r.var_x))))?;
        d.set_item("cov_xy", array(py, rows.iter().map(|r| nan(r.cov_xy))))?;
        d.set_item("var_y", array(py, rows.iter().map(|r| nan(r.var_y))))?;
        d.set_item(
            "measurements",
            array(py, rows.iter().map(|r| r.measurements as i64)),
        )?;
        d.set_item("used", array(py, rows.iter().map(|r| r.used)))?;
        Ok(d)
    }

    /// The smoothed tracks, as columns: the command line's `--tracks` table (`target`,
    /// `time` as text, `x`, `y`, `vx`, `vy`, `std_x`, `std_y`, `std_vx`, `std_vy`; for
    /// scans `time` is `scan · scan_period` seconds). Without a motion model or known
    /// tracks an `InputError`, as `--tracks` is at the command line.
    fn track_columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if !self.tracked() {
            return Err(input(
                "tracks() needs a motion model (motion \"cv\" or \"ncv\") or known tracks: \
                 without one there are no tracks (positions() gives the per-unit positions)",
            ));
        }
        let rows = track_rows(&self.measurements, &self.covered.estimate);
        let d = PyDict::new(py);
        d.set_item(
            "target",
            PyList::new(py, rows.iter().map(|r| r.target.as_str()))?,
        )?;
        d.set_item(
            "time",
            PyList::new(py, rows.iter().map(|r| r.time.as_str()))?,
        )?;
        let columns: [(&str, TrackField); 8] = [
            ("x", |r| r.x),
            ("y", |r| r.y),
            ("vx", |r| r.vx),
            ("vy", |r| r.vy),
            ("std_x", |r| r.std_x),
            ("std_y", |r| r.std_y),
            ("std_vx", |r| r.std_vx),
            ("std_vy", |r| r.std_vy),
        ];
        for (name, f) in columns {
            d.set_item(name, array(py, rows.iter().map(f)))?;
        }
        Ok(d)
    }
}

/// A number of a row of the tracks.
type TrackField = fn(&TrackRow) -> f64;

/// The unit key column of a table of rows (`at`, `scan`): `scan` (integers) or, for
/// timestamped data, `time` (the text the command line writes).
fn key_column<'a, 'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    rows: impl ExactSizeIterator<Item = (&'a UnitAt, i64)> + Clone,
) -> PyResult<()> {
    let timed = rows
        .clone()
        .next()
        .is_some_and(|(at, _)| matches!(at, UnitAt::Time(_)));
    if timed {
        let text = rows.map(|(at, _)| match at {
            UnitAt::Time(t) => t.as_str(),
            UnitAt::Scan(_) => "",
        });
        d.set_item("time", PyList::new(py, text)?)
    } else {
        d.set_item("scan", array(py, rows.map(|(_, scan)| scan)))
    }
}

/// A NumPy array of the values (`f64`, `i64` or `bool`).
fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    values: impl Iterator<Item = T>,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, values.collect())
}

//! `passreg.map` (the native part): the layers of `passreg map` over a grid as arrays, and
//! its summary (`map.json` without the files), from the library's request
//! ([`passreg::request::map`]).

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use passreg::request::map::{MapRequest, map_report};

use crate::errors::{SPELLING, refused};
use crate::runtime;
use crate::tables::{self, Table};

/// What [`map`] returns: `(x, y, layers, summary_json)`.
type MapArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyDict>,
    String,
);

/// The layers of `sensors` (and of the true `trajectory`: the calibration and placement
/// layers) over a grid. Returns `(x, y, layers, summary_json)`: the cell centres along
/// each axis, a dict of layer name → `len(y) × len(x)` array (NaN where a layer has no
/// value), and the summary as JSON text.
#[pyfunction]
#[pyo3(signature = (sensors, trajectory = None, area = None, grid = None, sigma_deg = None,
    bias_prior_std_deg = None, min_crossing_deg = None, primary = None))]
#[allow(clippy::too_many_arguments)]
pub fn map<'py>(
    py: Python<'py>,
    sensors: Table<'py>,
    trajectory: Option<Table<'py>>,
    area: Option<Vec<f64>>,
    grid: Option<usize>,
    sigma_deg: Option<f64>,
    bias_prior_std_deg: Option<f64>,
    min_crossing_deg: Option<f64>,
    primary: Option<Vec<String>>,
) -> PyResult<MapArrays<'py>> {
    let sensors = tables::sensors(&sensors)?;
    let truth = match &trajectory {
        Some(t) => Some(tables::trajectory_in(t, &sensors)?.0),
        None => None,
    };
    let request = MapRequest {
        area,
        grid,
        sigma_deg,
        bias_prior_std_deg,
        min_crossing_deg,
        primary,
    };
    let out = py
        .detach(|| map_report(&sensors, truth.as_ref(), &request))
        .map_err(refused)?;
    let g = out.grid;
    let n = g.n;
    let layers = PyDict::new(py);
    let put = |name: &str, v: Vec<f64>| -> PyResult<()> {
        layers.set_item(name, PyArray1::from_vec(py, v).reshape([n, n])?)
    };
    let c = &out.crossing;
    put("widest_crossing_deg", c.widest_deg.clone())?;
    put("primary_crossing_deg", c.primary_deg.clone())?;
    put(
        "blind_spot",
        (0..g.len())
            .map(|k| if c.in_blind_spot(k) { 1.0 } else { 0.0 })
            .collect(),
    )?;
    put("semi_major_known", out.position.known.clone())?;
    if let Some(w) = &out.position.with_prior {
        put("semi_major_with_prior", w.clone())?;
    }
    let per_deg2 = (std::f64::consts::PI / 180.0).powi(2);
    if let Some(cal) = &out.calibration {
        put(
            "gain_per_deg2",
            cal.gain_per_rad2.iter().map(|v| v * per_deg2).collect(),
        )?;
    }
    if let Some(p) = &out.placement {
        put(
            "worst_bias_crlb_std_deg",
            p.worst_std_rad.iter().map(|v| v.to_degrees()).collect(),
        )?;
    }
    let xs = PyArray1::from_vec(py, (0..n).map(|i| g.x(i)).collect());
    let ys = PyArray1::from_vec(py, (0..n).map(|i| g.y(i)).collect());
    let summary = serde_json::to_string(&out.summary(SPELLING)).map_err(runtime)?;
    Ok((xs, ys, layers, summary))
}

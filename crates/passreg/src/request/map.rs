//! The `map` request: the layers of [`crate::map`] over a grid, with the command's defaults
//! and checks, and the summary that `map.json` (and Python's result) carries.
//!
//! Defaults: the area is the square framing the sensors and the trajectory with a margin
//! ([`Area::around`]), the grid [`DEFAULT_GRID`] points a side, the primary pair the first
//! two sensors (as in the MLRs), `γ_min` the modified MLR's default, and the candidate
//! sensor's σ the median of the sensors' σ.

use std::time::Instant;

use serde::Serialize;

use crate::angle::deg_to_rad;
use crate::error::Error;
use crate::map::{
    Area, CalibrationLayer, CrossingLayer, DEFAULT_GRID, Grid, PlacementLayer, PositionLayer,
    calibration, crossing, placement, position,
};
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;
use crate::warning::{Warning, WarningCode};

use super::notice::{Notice, NoticeKind, RequestError, warnings};
use super::option::{OptionId, Spelling};

/// The options of a map, as a front end parses them (`None`: not given).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapRequest {
    /// `xmin, xmax, ymin, ymax` of the area (the sensors' length unit; km east and north of
    /// the field's centre for geodetic sensors).
    pub area: Option<Vec<f64>>,
    /// Grid points along each axis.
    pub grid: Option<usize>,
    /// The candidate sensor's σ, degrees (the placement layer).
    pub sigma_deg: Option<f64>,
    /// The std of a Gaussian prior on every bias, degrees.
    pub bias_prior_std_deg: Option<f64>,
    /// `γ_min`, degrees: the primary pair's blind-spot band.
    pub min_crossing_deg: Option<f64>,
    /// The primary pair, two sensor ids.
    pub primary: Option<Vec<String>>,
}

/// Every layer of a map, and its summary.
#[derive(Clone, Debug)]
pub struct MapOutcome {
    /// The grid.
    pub grid: Grid,
    /// The crossing layer.
    pub crossing: CrossingLayer,
    /// The position layer.
    pub position: PositionLayer,
    /// The calibration layer (with a trajectory).
    pub calibration: Option<CalibrationLayer>,
    /// The placement layer (with a trajectory).
    pub placement: Option<PlacementLayer>,
    /// The summary (`map.json`).
    pub summary: MapSummary,
    /// The options given that do not apply.
    pub notices: Vec<Notice>,
}

/// What `map.json` says (interface.md, "New commands"); angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapSummary {
    /// The area, `{x_min, x_max, y_min, y_max}`.
    pub area: AreaSummary,
    /// Grid points along each axis.
    pub grid: usize,
    /// The sensors' ids.
    pub sensors: Vec<String>,
    /// The centre of the field's frame, `{lat, lon}`, for geodetic sensors.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre: Option<LatLon>,
    /// The settings used.
    pub settings: MapSettings,
    /// The crossing layer's figures.
    pub crossing: CrossingSummary,
    /// The position layer's figures (the sensors' length unit).
    pub position: PositionSummary,
    /// The calibration layer's figures (with a trajectory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<CalibrationSummary>,
    /// The placement layer's figures (with a trajectory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placement: Option<PlacementSummary>,
    /// The best point of the placement layer: `{x, y}`, and `{lat, lon}` for geodetic sensors.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_placement: Option<BestPlacement>,
    /// Seconds each layer took.
    pub timings: MapTimings,
    /// The warnings (notices first). In the JSON the messages are `warnings` and their
    /// codes `warning_codes`, in the same order.
    #[serde(flatten, with = "crate::warning::messages_and_codes")]
    pub warnings: Vec<Warning>,
    /// The files written, for a front end that writes them (the command line: every
    /// layer's PNG, SVG and CSV, then `map.json`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<String>,
}

/// An area in a report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AreaSummary {
    /// Smallest x.
    pub x_min: f64,
    /// Largest x.
    pub x_max: f64,
    /// Smallest y.
    pub y_min: f64,
    /// Largest y.
    pub y_max: f64,
}

/// A latitude and longitude, degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LatLon {
    /// Latitude.
    pub lat: f64,
    /// Longitude.
    pub lon: f64,
}

/// The settings of a map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapSettings {
    /// The primary pair (two sensor ids).
    pub primary: [String; 2],
    /// `γ_min`, degrees.
    pub min_crossing_deg: f64,
    /// The candidate sensor's σ, degrees (with a trajectory).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_deg: Option<f64>,
    /// The prior std of every bias, degrees, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bias_prior_std_deg: Option<f64>,
}

/// The crossing layer in a report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CrossingSummary {
    /// The fraction of the grid's points in the primary pair's blind-spot band.
    pub blind_spot_fraction: f64,
    /// The fraction of points where no pair crosses at `γ_min` or more.
    pub no_pair_fraction: f64,
}

/// The position layer in a report: the median and the smallest semi-major axis over the
/// grid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PositionSummary {
    /// With the biases known: the median.
    pub known_median: f64,
    /// With the biases known: the smallest.
    pub known_min: f64,
    /// With the prior: the median.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub with_prior_median: Option<f64>,
}

/// The calibration layer in a report (per degree²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationSummary {
    /// `λ_min` of the trajectory's bias information, deg⁻².
    pub base_min_eigenvalue_per_deg2: f64,
    /// The largest gain over the grid, deg⁻².
    pub max_gain_per_deg2: f64,
    /// Where it is, `{x, y}`.
    pub best: Xy,
}

/// A point of the plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Xy {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
}

/// The placement layer in a report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlacementSummary {
    /// The worst bias √CRLB of the existing sensors without a new one, degrees (`null`:
    /// the trajectory alone does not determine the biases).
    pub without_deg: Option<f64>,
    /// The fraction of the grid where the biases are determined.
    pub determined_fraction: f64,
}

/// The best placement point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BestPlacement {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// Latitude, degrees (geodetic sensors).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// Longitude, degrees (geodetic sensors).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// The worst √CRLB of the existing sensors' biases there, degrees.
    pub worst_bias_crlb_std_deg: f64,
    /// Every sensor's √CRLB there, degrees, the candidate's (`"candidate"`) last.
    pub crlb_std_deg: Vec<SensorStd>,
}

/// A sensor's figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorStd {
    /// The sensor's id.
    pub sensor: String,
    /// Degrees.
    pub std_deg: f64,
}

/// Seconds per layer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MapTimings {
    /// The crossing layer.
    pub crossing_s: f64,
    /// The position layer.
    pub position_s: f64,
    /// The calibration layer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration_s: Option<f64>,
    /// The placement layer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placement_s: Option<f64>,
}

impl MapOutcome {
    /// The summary with the notices, spelled as `s` spells them, first in its warnings.
    pub fn summary(&self, s: Spelling) -> MapSummary {
        let mut r = self.summary.clone();
        r.warnings.splice(0..0, warnings(&self.notices, s));
        r
    }
}

/// The median of the finite values (NaN without any).
fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The primary pair of `ids` (two distinct sensor ids) as indices.
fn primary_pair(sensors: &[Sensor], ids: Option<&[String]>) -> Result<(usize, usize), Error> {
    let Some(ids) = ids else {
        return Ok((0, 1));
    };
    let find = |id: &str| {
        sensors.iter().position(|s| s.id == id).ok_or_else(|| {
            crate::config::invalid(
                "primary",
                format!("names sensor \"{id}\", which is not in the sensor file"),
            )
        })
    };
    match ids {
        [a, b] => {
            let (a, b) = (find(a)?, find(b)?);
            if a == b {
                return Err(crate::config::invalid(
                    "primary",
                    "the two sensors of the primary pair must differ",
                ));
            }
            Ok((a, b))
        }
        _ => Err(crate::config::invalid("primary", "must be two sensor ids")),
    }
}

/// The map of `sensors` (and of the trajectory `truth`, for the calibration and placement
/// layers) for the options `req`.
pub fn map_report(
    sensors: &[Sensor],
    truth: Option<&Trajectory>,
    req: &MapRequest,
) -> Result<MapOutcome, RequestError> {
    let mut notices = Vec::new();
    if truth.is_none() && req.sigma_deg.is_some() {
        notices.push(Notice::new(
            OptionId::SigmaDeg,
            NoticeKind::Needs(OptionId::Trajectory),
        ));
    }
    let positive = |v: Option<f64>, field: &str| match v {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            Err(crate::config::invalid(field, "must be a finite number > 0"))
        }
        _ => Ok(()),
    };
    positive(req.sigma_deg, "sigma_deg")?;
    positive(req.bias_prior_std_deg, "bias_prior_std_rad")?;
    if let Some(g) = req.min_crossing_deg
        && !(g.is_finite() && (0.0..90.0).contains(&g))
    {
        return Err(
            crate::config::invalid("min_crossing_rad", "must be in [0, 90) degrees").into(),
        );
    }
    crate::map::check_sensors(sensors)?;
    let primary = primary_pair(sensors, req.primary.as_deref())?;
    let area = match req.area.as_deref() {
        Some(&[a, b, c, d]) => Area::new(a, b, c, d)?,
        Some(_) => {
            return Err(
                crate::config::invalid("area", "must be four numbers xmin,xmax,ymin,ymax").into(),
            );
        }
        None => Area::around(
            sensors.iter().map(|s| s.position).chain(
                truth
                    .into_iter()
                    .flat_map(|t| t.points.iter().map(|p| p.position)),
            ),
        )
        .expect("at least two sensors, checked"),
    };
    let grid = Grid::new(area, req.grid.unwrap_or(DEFAULT_GRID))?;
    let min_crossing_deg = req
        .min_crossing_deg
        .unwrap_or(crate::mlr::DEFAULT_MIN_CROSSING_DEG);
    let prior_rad = req.bias_prior_std_deg.map(deg_to_rad);
    let sigma_deg = req.sigma_deg.unwrap_or_else(|| {
        median(
            &sensors
                .iter()
                .map(|s| s.sigma_rad.to_degrees())
                .collect::<Vec<_>>(),
        )
    });

    let t = Instant::now();
    let crossing = crossing(sensors, &grid, primary, min_crossing_deg)?;
    let crossing_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let position = position(sensors, &grid, prior_rad)?;
    let position_s = t.elapsed().as_secs_f64();
    let (mut calibration_layer, mut placement_layer, mut timings) = (
        None,
        None,
        MapTimings {
            crossing_s,
            position_s,
            ..MapTimings::default()
        },
    );
    if let Some(truth) = truth {
        let t = Instant::now();
        calibration_layer = Some(calibration(sensors, truth, &grid, prior_rad)?);
        timings.calibration_s = Some(t.elapsed().as_secs_f64());
        let t = Instant::now();
        placement_layer = Some(placement(
            sensors,
            truth,
            &grid,
            deg_to_rad(sigma_deg),
            prior_rad,
        )?);
        timings.placement_s = Some(t.elapsed().as_secs_f64());
    }

    let summary = summarise(
        sensors,
        &grid,
        &crossing,
        &position,
        calibration_layer.as_ref(),
        placement_layer.as_ref(),
        MapSettings {
            primary: [sensors[primary.0].id.clone(), sensors[primary.1].id.clone()],
            min_crossing_deg,
            sigma_deg: truth.is_some().then_some(sigma_deg),
            bias_prior_std_deg: req.bias_prior_std_deg,
        },
        timings,
    );
    Ok(MapOutcome {
        grid,
        crossing,
        position,
        calibration: calibration_layer,
        placement: placement_layer,
        summary,
        notices,
    })
}

/// The summary of the layers.
#[allow(clippy::too_many_arguments)]
fn summarise(
    sensors: &[Sensor],
    grid: &Grid,
    crossing: &CrossingLayer,
    position: &PositionLayer,
    calibration: Option<&CalibrationLayer>,
    placement: Option<&PlacementLayer>,
    settings: MapSettings,
    timings: MapTimings,
) -> MapSummary {
    let n = grid.len() as f64;
    let frac = |f: &dyn Fn(usize) -> bool| (0..grid.len()).filter(|&k| f(k)).count() as f64 / n;
    let per_deg2 = (std::f64::consts::PI / 180.0).powi(2);
    let g_min = crossing.min_crossing_deg;
    let mut warnings = Vec::new();
    let calibration = calibration.map(|c| {
        let (k, g) = c
            .gain_per_rad2
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::NAN));
        let p = grid.point(k);
        CalibrationSummary {
            base_min_eigenvalue_per_deg2: c.base_min_eigenvalue_per_rad2 * per_deg2,
            max_gain_per_deg2: g * per_deg2,
            best: Xy { x: p.x, y: p.y },
        }
    });
    let best_placement = placement.and_then(|p| {
        if p.without_rad.is_none() {
            warnings.push(Warning::new(
                WarningCode::BiasesNotDetermined,
                "the trajectory alone does not determine the biases of these sensors: the \
                 placement layer shows where one more sensor makes them determined",
            ));
        }
        let b = p.best.as_ref()?;
        let std: Vec<SensorStd> = sensors
            .iter()
            .map(|s| s.id.clone())
            .chain(["candidate".to_string()])
            .zip(&b.std_rad)
            .map(|(sensor, v)| SensorStd {
                sensor,
                std_deg: v.to_degrees(),
            })
            .collect();
        Some(BestPlacement {
            x: b.point.x,
            y: b.point.y,
            lat: b.lat_lon_deg.map(|l| l.0),
            lon: b.lat_lon_deg.map(|l| l.1),
            worst_bias_crlb_std_deg: p.worst_std_rad[b.index].to_degrees(),
            crlb_std_deg: std,
        })
    });
    let a = grid.area;
    MapSummary {
        area: AreaSummary {
            x_min: a.x_min,
            x_max: a.x_max,
            y_min: a.y_min,
            y_max: a.y_max,
        },
        grid: grid.n,
        sensors: sensors.iter().map(|s| s.id.clone()).collect(),
        centre: sensors.iter().find_map(|s| s.geodetic).map(|g| {
            let (lat, lon) = g.frame.to_geodetic(&crate::geometry::Point::zeros());
            LatLon { lat, lon }
        }),
        settings,
        crossing: CrossingSummary {
            blind_spot_fraction: frac(&|k| crossing.in_blind_spot(k)),
            no_pair_fraction: frac(&|k| {
                crossing.widest_deg[k].is_nan() || crossing.widest_deg[k] < g_min
            }),
        },
        position: PositionSummary {
            known_median: median(&position.known),
            known_min: position
                .known
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min),
            with_prior_median: position.with_prior.as_deref().map(median),
        },
        calibration,
        placement: placement.map(|p| PlacementSummary {
            without_deg: p.without_rad.map(f64::to_degrees),
            determined_fraction: frac(&|k| p.worst_std_rad[k].is_finite()),
        }),
        best_placement,
        timings,
        warnings,
        files: Vec::new(),
    }
}

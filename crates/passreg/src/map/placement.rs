//! The placement layer: where one more sensor would register the existing ones best.
//!
//! For a candidate sensor `c` at `p` with noise `σ_c` and an unknown bias of its own, the
//! trajectory's bias information over the `n + 1` sensors (math.md §7; every sensor sees
//! every point, the prior's `P⁻¹` added for the sensors that have one) is
//!
//! ```text
//! J(p) = Σ_k ( W_k − W_k A_k(p) U_k(p)⁻¹ A_k(p)ᵀ W_k ),   U_k(p) = U_k⁰ + H_c,kᵀ H_c,k / σ_c²
//! ```
//!
//! and the layer is `max_{i < n} √[J(p)⁻¹]_ii`, the worst √CRLB of the existing biases. Only
//! the candidate's row `H_c,k` changes with `p`: the existing sensors' `w_i H_i,kᵀ` and
//! `U_k⁰` are formed once, so a point costs one pass over the trajectory of
//! `O((n + 1)²)` flops per trajectory point and nothing allocated, then one inversion of
//! `J(p)` with the check of [`crate::information::covariance_with_condition`] (a
//! point whose `J(p)` does not determine the biases is NaN). The result is the bound of
//! [`crate::bound::bound`] for the sensors with the candidate appended (the tests check it
//! to 1e-9).

use nalgebra::{DMatrix, Vector2};

use super::{Grid, check_sensors, reporting};
use crate::bound::prior_information;
use crate::error::{Error, Result};
use crate::geodesy::{EnuRow, GeoPoint};
use crate::geometry::Point;
use crate::information::{MIN_RECIPROCAL_CONDITION, covariance_with_condition, inverse_psd};
use crate::measurement_model::PlanarAzimuth;
use crate::sensor::Sensor;
use crate::trajectory::Trajectory;

/// The placement layer.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacementLayer {
    /// At each point the worst √CRLB of the existing sensors' biases with a sensor there,
    /// radians (NaN where the biases are not determined).
    pub worst_std_rad: Vec<f64>,
    /// The candidate's noise σ_c, radians.
    pub sigma_rad: f64,
    /// The best point (the smallest worst √CRLB), when some point determines the biases.
    pub best: Option<Placement>,
    /// The worst √CRLB of the existing sensors without the candidate, radians (`None` when
    /// the trajectory alone does not determine their biases).
    pub without_rad: Option<f64>,
}

/// One point of the placement layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Index of the grid point.
    pub index: usize,
    /// The point, in the frame of the sensors.
    pub point: Point,
    /// Latitude and longitude (degrees) of the point, for geodetic sensors.
    pub lat_lon_deg: Option<(f64, f64)>,
    /// √CRLB of every existing sensor's bias with the candidate there, radians, and the
    /// candidate's own last.
    pub std_rad: Vec<f64>,
}

/// The candidate sensor at `p` (id `candidate`): placed on the ellipsoid for a geodetic
/// field, its prior the flag's.
pub fn candidate_sensor(sensors: &[Sensor], p: &Point, sigma_rad: f64) -> Sensor {
    let mut c = Sensor {
        id: "candidate".into(),
        position: *p,
        sigma_rad,
        bias_rad: None,
        geodetic: None,
        bias_prior_std_rad: None,
        bias_prior_mean_rad: None,
        clock_offset_s: None,
    };
    if let Some(frame) = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame)) {
        let (lat, lon) = frame.to_geodetic(p);
        c = c.placed(GeoPoint::new(lat, lon), &frame);
    }
    c
}

/// What the existing sensors contribute at one trajectory point, formed once.
struct Unit {
    /// The point.
    x: Vector2<f64>,
    /// `U⁰ = Σ_i w_i H_iᵀ H_i` over the existing reporting sensors, as `[a, b, c]`.
    u0: [f64; 3],
    /// The existing reporting sensors and their `p_i = w_i H_iᵀ`.
    p: Vec<(usize, Vector2<f64>)>,
}

/// The trajectory's units for the existing sensors.
fn units_of(sensors: &[Sensor], truth: &Trajectory) -> Vec<Unit> {
    let mut idx = Vec::new();
    truth
        .points
        .iter()
        .map(|pt| {
            let x = pt.position;
            reporting(sensors, &x, &mut idx);
            let mut u0 = [0.0; 3];
            let p = idx
                .iter()
                .map(|&i| {
                    let s = &sensors[i as usize];
                    let h = s.bearing_jacobian(&x);
                    let w = 1.0 / (s.sigma_rad * s.sigma_rad);
                    u0[0] += w * h[0] * h[0];
                    u0[1] += w * h[0] * h[1];
                    u0[2] += w * h[1] * h[1];
                    (i as usize, Vector2::new(w * h[0], w * h[1]))
                })
                .collect();
            Unit { x, u0, p }
        })
        .collect()
}

/// Scratch of one grid row: the information, its diagonal `V` and the unit's
/// `(sensor, p_i, U⁻¹ p_i)`.
struct Scratch {
    info: DMatrix<f64>,
    diag: Vec<f64>,
    t: Vec<(usize, Vector2<f64>, Vector2<f64>)>,
}

/// Writes into `info` (`(n + 1)²`) the information `J(p)` of the module docs for the
/// candidate at `pos` (`row`: its east-north-up row in a geodetic field) of weight `wc`,
/// with `w[i] = 1/σ_i²` and `prior[i]` the prior's `P⁻¹_ii` of the `n + 1` sensors (the
/// candidate last). The sums run in the order of [`crate::information::bias_information`]
/// and [`crate::bound`] for the sensors with the candidate appended.
fn information_with(
    units: &[Unit],
    pos: &Point,
    row: Option<&EnuRow>,
    w: &[f64],
    prior: &[f64],
    s: &mut Scratch,
) {
    let n = w.len() - 1;
    let wc = w[n];
    let info = &mut s.info;
    info.fill(0.0);
    s.diag.fill(0.0);
    for u in units {
        let at_candidate = crate::geometry::at_position(pos, &u.x);
        let [mut a, mut b, mut c] = u.u0;
        let mut pc = None;
        if !at_candidate {
            let (hx, hy) = match row {
                Some(r) => r.jacobian(u.x.x, u.x.y),
                None => PlanarAzimuth::offset_jacobian::<false>(u.x.x - pos.x, u.x.y - pos.y),
            };
            a += wc * hx * hx;
            b += wc * hx * hy;
            c += wc * hy * hy;
            pc = Some(Vector2::new(wc * hx, wc * hy));
        }
        if u.p.len() + usize::from(pc.is_some()) < 2 {
            continue;
        }
        for &(i, _) in &u.p {
            s.diag[i] += w[i];
        }
        if pc.is_some() {
            s.diag[n] += wc;
        }
        let u_inv = inverse_psd([a, b, c]);
        s.t.clear();
        s.t.extend(u.p.iter().map(|&(i, p)| (i, p, u_inv * p)));
        if let Some(p) = pc {
            s.t.push((n, p, u_inv * p));
        }
        for (k, &(ia, _, ta)) in s.t.iter().enumerate() {
            for &(ib, pb, _) in &s.t[k..] {
                info[(ia, ib)] -= ta.dot(&pb);
            }
        }
    }
    for i in 0..=n {
        for j in 0..i {
            info[(i, j)] = info[(j, i)];
        }
    }
    for i in 0..=n {
        info[(i, i)] += s.diag[i];
    }
    for i in 0..=n {
        info[(i, i)] += prior[i];
    }
}

/// The placement layer of `sensors` for the trajectory `truth` over `grid`: a candidate
/// sensor of noise `sigma_rad` at each point; `default_prior_std_rad` the prior of every
/// sensor without its own, the candidate's too.
pub fn placement(
    sensors: &[Sensor],
    truth: &Trajectory,
    grid: &Grid,
    sigma_rad: f64,
    default_prior_std_rad: Option<f64>,
) -> Result<PlacementLayer> {
    check_sensors(sensors)?;
    if !(sigma_rad.is_finite() && sigma_rad > 0.0) {
        return Err(crate::config::invalid(
            "sigma_deg",
            "must be a finite number > 0",
        ));
    }
    if truth.is_empty() {
        return Err(Error::NotObservable {
            reason: "the trajectory has no point".into(),
            condition_number: None,
        });
    }
    let n = sensors.len();
    let units = units_of(sensors, truth);
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    let mut with_c: Vec<Sensor> = sensors.to_vec();
    with_c.push(candidate_sensor(sensors, &Point::zeros(), sigma_rad));
    let w: Vec<f64> = with_c
        .iter()
        .map(|s| 1.0 / (s.sigma_rad * s.sigma_rad))
        .collect();
    let prior =
        prior_information(&with_c, default_prior_std_rad).unwrap_or_else(|| vec![0.0; n + 1]);
    let stds = |s: &mut Scratch, p: Point| -> Option<Vec<f64>> {
        let row = frame.map(|f| {
            let (lat, lon) = f.to_geodetic(&p);
            f.enu_row(&GeoPoint::new(lat, lon))
        });
        information_with(&units, &p, row.as_ref(), &w, &prior, s);
        let (cov, _) =
            covariance_with_condition(&s.info, &with_c, MIN_RECIPROCAL_CONDITION).ok()?;
        Some(cov.diagonal().iter().map(|v| v.max(0.0).sqrt()).collect())
    };
    let scratch = || Scratch {
        info: DMatrix::zeros(n + 1, n + 1),
        diag: vec![0.0; n + 1],
        t: Vec::with_capacity(n + 1),
    };
    let worst_std_rad = grid.evaluate(scratch, |s, p| {
        stds(s, p).map_or(f64::NAN, |v| v[..n].iter().copied().fold(0.0, f64::max))
    });
    let best = worst_std_rad
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(index, _)| {
            let point = grid.point(index);
            Placement {
                index,
                point,
                lat_lon_deg: frame.map(|f| f.to_geodetic(&point)),
                std_rad: stds(&mut scratch(), point).unwrap_or_default(),
            }
        });
    let without_rad = crate::information::covariance_from_information(
        &super::calibration::trajectory_information(sensors, truth, default_prior_std_rad),
        sensors,
        MIN_RECIPROCAL_CONDITION,
    )
    .ok()
    .map(|c| {
        c.diagonal()
            .iter()
            .map(|v| v.max(0.0).sqrt())
            .fold(0.0, f64::max)
    });
    Ok(PlacementLayer {
        worst_std_rad,
        sigma_rad,
        best,
        without_rad,
    })
}

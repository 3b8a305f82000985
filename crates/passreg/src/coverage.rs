//! Sensors with and without usable data, and estimating with those that have it.
//!
//! A sensor's measurement is *usable* when its unit (target, scan) holds at least three
//! bearings of sensors that are themselves usable: a unit of fewer than three bearings
//! carries no information on the biases (math.md §7: rank `|S(k)| − 2`). Usable sensors are
//! found as a fixed point: start from every sensor, drop those without a unit of three or
//! more bearings among the remaining sensors, repeat until none is dropped.
//!
//! [`estimate_usable`] runs an estimate on the usable sensors alone and reports the others
//! as not estimated, instead of failing on a sensor file that lists a sensor the
//! measurements never (usefully) mention; fewer than three usable sensors stays an
//! [`Error::NotObservable`], and `strict` makes any sensor without usable data one. It
//! takes the estimate as a function and builds no estimator: the settings factory composes
//! it with a method ([`crate::settings::estimate_covered`]). With a motion model (exact ML,
//! math.md §11) units need not have three bearings, and which sensors have data is
//! [`motion`]'s: [`estimate_motion_usable`] leaves out the others the same way. Both
//! estimate the subset ([`subset_of`]) and map it back ([`SubsetIndices`]).

mod motion;

pub use motion::estimate_motion_usable;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::estimator::{Estimate, Method, MethodDetails, Termination};
use crate::measurements::{Measurements, Record};
use crate::sensor::Sensor;
pub(crate) use crate::subset::SubsetIndices;

/// For each sensor, whether it has usable data (see the module docs).
pub fn sensors_with_data(measurements: &Measurements) -> Vec<bool> {
    let n = measurements.n_sensors();
    let mut keep = vec![true; n];
    loop {
        let mut has = vec![false; n];
        for u in measurements.units() {
            if u.sensors.iter().filter(|&&i| keep[i as usize]).count() >= 3 {
                for &i in u.sensors {
                    if keep[i as usize] {
                        has[i as usize] = true;
                    }
                }
            }
        }
        if has == keep {
            return keep;
        }
        keep = has;
    }
}

/// An estimate in which some sensors may have no usable data.
#[derive(Clone, Debug, PartialEq)]
pub struct CoveredEstimate {
    /// The estimate over **all** sensors, in sensor order. The entries of a sensor without
    /// usable data are `NaN`: its bias, and its row and column of the covariance (it took
    /// no part in the estimate; see [`CoveredEstimate::without_data`]). Unit indices
    /// (`positions`, substituted and skipped units) refer to the full measurements.
    pub estimate: Estimate,
    /// The sensors without usable data, ascending.
    pub without_data: Vec<usize>,
}

/// The ids of the sensors at `indices`, joined by ", ".
pub fn sensor_names(sensors: &[Sensor], indices: &[usize]) -> String {
    indices
        .iter()
        .map(|&i| sensors[i].id.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Estimates the biases with `estimate` from the usable sensors (module docs).
/// `estimate(sensors, measurements, primary)` is the method's estimate, `primary` its
/// primary pair (MLR) as indices into the sensors it is given. When every sensor has usable
/// data this is exactly `estimate(sensors, measurements, primary)`. Otherwise the usable
/// sensors and their measurements are estimated alone (`primary` refers to the full sensor
/// list and must be usable; it is passed on as indices into the usable sensors) and the
/// result is spread back over all sensors. Errors: fewer than three usable sensors, or
/// `strict` and any sensor without usable data ([`Error::NotObservable`]); a primary sensor
/// without usable data ([`Error::InvalidParameter`] `primary`); and whatever the estimate
/// returns.
pub fn estimate_usable(
    sensors: &[Sensor],
    measurements: &Measurements,
    strict: bool,
    primary: Option<(usize, usize)>,
    estimate: impl FnOnce(&[Sensor], &Measurements, Option<(usize, usize)>) -> Result<Estimate>,
) -> Result<CoveredEstimate> {
    let keep = sensors_with_data(measurements);
    let without: Vec<usize> = (0..keep.len()).filter(|&i| !keep[i]).collect();
    if without.is_empty() || measurements.n_sensors() != sensors.len() {
        let estimate = estimate(sensors, measurements, primary)?;
        return Ok(CoveredEstimate {
            estimate,
            without_data: Vec::new(),
        });
    }
    let why = "no measurement in a scan seen by three or more sensors";
    let kept: Vec<usize> = (0..keep.len()).filter(|&i| keep[i]).collect();
    if kept.len() < 3 {
        return Err(Error::NotObservable {
            reason: format!(
                "{} sensor(s) with usable data{}; at least three are needed (sensor(s) {} have {why})",
                kept.len(),
                if kept.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", sensor_names(sensors, &kept))
                },
                sensor_names(sensors, &without)
            ),
            condition_number: None,
        });
    }
    if strict {
        return Err(Error::NotObservable {
            reason: format!(
                "sensor(s) {} have {why} (strict: every sensor must have usable data)",
                sensor_names(sensors, &without)
            ),
            condition_number: None,
        });
    }
    // Full index → subset index.
    let mut index = vec![None; sensors.len()];
    for (j, &i) in kept.iter().enumerate() {
        index[i] = Some(j);
    }
    let mut sub_primary = None;
    if let Some((a, b)) = primary {
        match (
            index.get(a).copied().flatten(),
            index.get(b).copied().flatten(),
        ) {
            (Some(a), Some(b)) => sub_primary = Some((a, b)),
            _ => {
                let bad: Vec<usize> = [a, b].into_iter().filter(|&i| !keep[i]).collect();
                return Err(Error::InvalidParameter {
                    name: "primary".into(),
                    message: format!(
                        "sensor(s) {} of the primary pair have {why}",
                        sensor_names(sensors, &bad)
                    ),
                });
            }
        }
    }
    let (sub_sensors, sub, map) = subset_of(sensors, measurements, &kept);
    let est = estimate(&sub_sensors, &sub, sub_primary)?;
    Ok(CoveredEstimate {
        estimate: map.estimate_to_full(est),
        without_data: without,
    })
}

/// The sensors `kept` (ascending indices into `sensors`) and their rows of
/// `measurements`, as sensors and measurements of their own (sensor indices into the
/// subset, a moving sensor's stations re-indexed with it, the time axis kept; units left
/// without rows dropped), and the map of the subset's indices to the full ones.
pub(crate) fn subset_of(
    sensors: &[Sensor],
    measurements: &Measurements,
    kept: &[usize],
) -> (Vec<Sensor>, Measurements, SubsetIndices) {
    let n_all = sensors.len();
    // Full index → subset index.
    let mut index = vec![None; n_all];
    for (j, &i) in kept.iter().enumerate() {
        index[i] = Some(j);
    }
    let sub_sensors: Vec<Sensor> = kept.iter().map(|&i| sensors[i].clone()).collect();
    // The kept rows, unit by unit; units left without rows are dropped, so keep the map
    // from subset units (and rows) back to full ones.
    let mut records = Vec::new();
    let mut unit_of_sub = Vec::new();
    let mut row_of_sub = Vec::new();
    // A moving sensor's stations (math.md §19) follow it to its new index.
    let mut stations = crate::measurements::RecordStations::default();
    let mut station_index = vec![None; measurements.stations().len()];
    for (k, st) in measurements.stations().iter().enumerate() {
        if let Some(j) = index[st.sensor as usize] {
            station_index[k] = Some((kept.len() + stations.table.len()) as u32);
            stations.table.push(crate::measurements::Station {
                sensor: j as u32,
                ..st.clone()
            });
        }
    }
    for (u, &first) in measurements.offsets()[..measurements.n_units()]
        .iter()
        .enumerate()
    {
        let unit = measurements.unit(u);
        let before = records.len();
        for (k, ((&i, &z), &st)) in unit
            .sensors
            .iter()
            .zip(unit.azimuth_rad)
            .zip(unit.stations)
            .enumerate()
        {
            if let Some(j) = index[i as usize] {
                records.push(Record {
                    target: measurements.target_label(unit.key).to_owned(),
                    scan: unit.key.scan,
                    sensor: j,
                    azimuth_rad: z,
                });
                row_of_sub.push(first + k);
                stations.index.push(match (st as usize).checked_sub(n_all) {
                    None => j as u32,
                    Some(k) => station_index[k].expect("a kept sensor's station is kept"),
                });
            }
        }
        if records.len() > before {
            unit_of_sub.push(u);
        }
    }
    // The subset's units and rows come in the full order: targets are numbered in order of
    // first appearance, units sorted by (target, time), rows by sensor, and the kept
    // sensors' indices ascend with the full ones.
    let sub = Measurements::from_records_at(
        kept.len(),
        &records,
        measurements.has_stations().then_some(&stations),
    )
    .expect("a subset of unique (target, scan, sensor) rows is unique")
    .with_time_axis(measurements.time_axis());
    debug_assert_eq!(sub.n_units(), unit_of_sub.len());
    debug_assert!(unit_of_sub.iter().enumerate().all(|(s, &u)| {
        let (a, b) = (sub.unit_keys()[s], measurements.unit_keys()[u]);
        a.scan == b.scan && sub.target_label(a) == measurements.target_label(b)
    }));
    debug_assert!(
        sub.sensor_indices()
            .iter()
            .zip(&row_of_sub)
            .all(|(&j, &r)| kept[j as usize] == measurements.sensor_indices()[r] as usize)
    );
    let map = SubsetIndices {
        sensor: kept.to_vec(),
        unit: unit_of_sub,
        row: row_of_sub,
        n_sensors: n_all,
        n_units: measurements.n_units(),
        n_rows: measurements.len(),
    };
    (sub_sensors, sub, map)
}

/// `covered` with the sensors it did not estimate but whose bias a prior of beacons
/// determines (`beacon_prior[i]`, `(μ, s)` radians, math.md §18): their bias is `μ` and
/// their variance `s²`, uncorrelated with the rest (their only data are the beacons'
/// bearings, folded into the prior); `without_data` keeps the others.
pub fn with_beacon_priors(
    mut covered: CoveredEstimate,
    beacon_prior: &[Option<(f64, f64)>],
) -> CoveredEstimate {
    let e = &mut covered.estimate;
    covered.without_data.retain(|&i| match beacon_prior[i] {
        Some((mu, s)) => {
            e.bias_rad[i] = mu;
            let n = e.covariance_rad2.nrows();
            for j in 0..n {
                e.covariance_rad2[(i, j)] = 0.0;
                e.covariance_rad2[(j, i)] = 0.0;
            }
            e.covariance_rad2[(i, i)] = s * s;
            if let Some(last) = e.history_rad.last_mut() {
                last[i] = mu;
            }
            false
        }
        None => true,
    });
    covered
}

/// The estimate of `method` when no sensor has usable target data and the biases are the
/// beacons' priors alone (math.md §18): `μ_i` with variance `s_i²` for each sensor with a
/// prior, the others not estimated (`NaN`); converged, in no iteration, with no unit used
/// (`n_units` positions, all `None`). An error when no sensor has a prior.
pub fn from_beacon_priors(
    method: Method,
    sensors: &[Sensor],
    n_units: usize,
    beacon_prior: &[Option<(f64, f64)>],
) -> Result<CoveredEstimate> {
    let n = sensors.len();
    if beacon_prior.iter().all(Option::is_none) {
        return Err(Error::NotObservable {
            reason: "no sensor has bearings of a beacon, and no scan is seen by three or more \
                     sensors"
                .into(),
            condition_number: None,
        });
    }
    let mut bias = DVector::from_element(n, f64::NAN);
    let mut cov = DMatrix::from_element(n, n, f64::NAN);
    for (i, p) in beacon_prior.iter().enumerate() {
        if let Some((mu, s)) = p {
            bias[i] = *mu;
            for j in 0..n {
                if beacon_prior[j].is_some() {
                    cov[(i, j)] = 0.0;
                }
            }
            cov[(i, i)] = s * s;
        }
    }
    let without_data = (0..n).filter(|&i| beacon_prior[i].is_none()).collect();
    Ok(CoveredEstimate {
        estimate: Estimate {
            method,
            bias_rad: bias.clone(),
            covariance_rad2: cov,
            termination: Termination::Converged,
            iterations: 0,
            units_used: 0,
            measurements_used: 0,
            positions: vec![None; n_units],
            history_rad: vec![bias],
            cost: Some(0.0),
            // The information is the priors' diagonal: scaled to a unit diagonal it is
            // the identity, of condition number 1.
            details: MethodDetails::Ml(crate::estimator::MlDetails {
                condition_number: 1.0,
                ..Default::default()
            }),
            warnings: Vec::new(),
        },
        without_data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::Method;
    use crate::geometry::{Point, azimuth};
    use crate::motion::MotionDetails;
    use crate::settings::{EstimatorSettings, estimate_covered};

    /// The paper's three sensors plus D, which reports only in units of two bearings, and
    /// E, which never reports.
    fn data() -> (Vec<Sensor>, Measurements) {
        let sensors = vec![
            Sensor::from_degrees("A", 300.0, -200.0, 0.5, Some(-4.0)),
            Sensor::from_degrees("B", 80.0, 75.0, 1.0, Some(7.0)),
            Sensor::from_degrees("C", 0.0, -200.0, 1.0, Some(-7.0)),
            Sensor::from_degrees("D", 200.0, 200.0, 1.0, Some(2.0)),
            Sensor::from_degrees("E", -100.0, 0.0, 1.0, Some(1.0)),
        ];
        let mut records = Vec::new();
        for k in 1..=60i64 {
            let x = Point::new(
                130.0 + 150.0 * (0.06 * k as f64).sin(),
                30.0 - 5.0 * k as f64,
            );
            for (i, s) in sensors.iter().enumerate().take(3) {
                records.push(Record {
                    target: String::new(),
                    scan: k,
                    sensor: i,
                    azimuth_rad: azimuth(&s.position, &x) + s.bias_rad.unwrap(),
                });
            }
            // D pairs with A on a second target.
            for i in [0, 3] {
                let y = x + Point::new(10.0, 10.0);
                records.push(Record {
                    target: "other".into(),
                    scan: k,
                    sensor: i,
                    azimuth_rad: azimuth(&sensors[i].position, &y),
                });
            }
        }
        let m = Measurements::from_records(5, &records).unwrap();
        (sensors, m)
    }

    #[test]
    fn finds_sensors_without_usable_data() {
        let (_, m) = data();
        assert_eq!(sensors_with_data(&m), vec![true, true, true, false, false]);
    }

    #[test]
    fn estimates_the_others_and_leaves_the_rest_nan() {
        let (sensors, m) = data();
        for method in Method::all() {
            let c = estimate_covered(method, &EstimatorSettings::default(), &sensors, &m, false)
                .unwrap();
            assert_eq!(c.without_data, vec![3, 4]);
            let e = &c.estimate;
            for (i, sensor) in sensors.iter().enumerate().take(3) {
                let want = sensor.bias_rad.unwrap();
                assert!(
                    (e.bias_rad[i] - want).abs() < 1e-4,
                    "{method}: {}",
                    e.bias_rad[i]
                );
                assert!(e.covariance_rad2[(i, i)] > 0.0);
            }
            for i in 3..5 {
                assert!(e.bias_rad[i].is_nan());
                assert!((0..5).all(|j| e.covariance_rad2[(i, j)].is_nan()));
                assert!((0..5).all(|j| e.covariance_rad2[(j, i)].is_nan()));
            }
            assert_eq!(e.positions.len(), m.n_units());
            // The units of the paper target are the used ones.
            for u in 0..m.n_units() {
                let named = m.target_label(m.unit(u).key) == "other";
                if !named {
                    assert!(e.positions[u].is_some(), "{method} unit {u}");
                }
            }
            assert_eq!(e.units_used, 60);
            assert_eq!(e.measurements_used, 180);
        }
    }

    #[test]
    fn strict_too_few_and_a_bad_primary_are_errors() {
        let (sensors, m) = data();
        let s = EstimatorSettings::default();
        let e = estimate_covered(Method::Ml, &s, &sensors, &m, true).unwrap_err();
        assert!(matches!(e, Error::NotObservable { .. }));
        assert!(e.to_string().contains("D, E"), "{e}");
        let primary = EstimatorSettings {
            primary: Some((0, 3)),
            ..s.clone()
        };
        match estimate_covered(Method::Mlr, &primary, &sensors, &m, false) {
            Err(Error::InvalidParameter { name, message }) => {
                assert_eq!(name, "primary");
                assert!(message.contains('D'), "{message}");
            }
            other => panic!("{other:?}"),
        }
        // A primary pair of usable sensors is remapped: (1, 2) stays B, C.
        let bc = EstimatorSettings {
            primary: Some((1, 2)),
            ..s.clone()
        };
        assert!(estimate_covered(Method::Mlr, &bc, &sensors, &m, false).is_ok());
        // Only A and D, E: two sensors with data are not enough.
        let two = m.subset(&(0..m.n_units() as u32).collect::<Vec<_>>());
        let keep: Vec<Record> = two
            .units()
            .flat_map(|u| {
                let label = two.target_label(u.key).to_owned();
                u.sensors
                    .iter()
                    .zip(u.azimuth_rad)
                    .filter(|(i, _)| **i != 2)
                    .map(move |(&i, &z)| Record {
                        target: label.clone(),
                        scan: u.key.scan,
                        sensor: i as usize,
                        azimuth_rad: z,
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let m2 = Measurements::from_records(5, &keep).unwrap();
        let e = estimate_covered(Method::Ml, &s, &sensors, &m2, false).unwrap_err();
        assert!(e.to_string().contains("at least three"), "{e}");
    }

    #[test]
    fn full_coverage_is_the_plain_estimate() {
        let (sensors, m) = data();
        let sub = m.subset(
            &(0..m.n_units() as u32)
                .filter(|&u| m.target_label(m.unit(u as usize).key) != "other")
                .collect::<Vec<_>>(),
        );
        let c = estimate_covered(
            Method::Ml,
            &EstimatorSettings::default(),
            &sensors[..3],
            &{
                let recs: Vec<Record> = sub
                    .units()
                    .flat_map(|u| {
                        u.sensors
                            .iter()
                            .zip(u.azimuth_rad)
                            .map(move |(&i, &z)| Record {
                                target: String::new(),
                                scan: u.key.scan,
                                sensor: i as usize,
                                azimuth_rad: z,
                            })
                    })
                    .collect();
                Measurements::from_records(3, &recs).unwrap()
            },
            false,
        )
        .unwrap();
        assert!(c.without_data.is_empty());
        assert!(c.estimate.bias_rad.iter().all(|b| b.is_finite()));
    }
    /// With a motion model D, which sees a target with A only, has data; E, which never
    /// reports, is left out, and the others are the estimate without it.
    #[test]
    fn a_motion_model_leaves_out_only_the_sensors_it_cannot_use() {
        let (sensors, m) = data();
        let settings = EstimatorSettings {
            motion: crate::motion::MotionConfig {
                motion: crate::motion::Motion::Cv,
                ..Default::default()
            },
            ..Default::default()
        };
        let c = estimate_covered(Method::Ml, &settings, &sensors, &m, false).unwrap();
        assert_eq!(c.without_data, vec![4]);
        let codes: Vec<_> = c.estimate.warnings.iter().map(|w| w.code()).collect();
        assert!(codes.contains(&crate::warning::WarningCode::SensorWithoutData));
        let records: Vec<Record> = m
            .units()
            .flat_map(|u| {
                let label = m.target_label(u.key).to_owned();
                u.sensors
                    .iter()
                    .zip(u.azimuth_rad)
                    .map(move |(&i, &z)| Record {
                        target: label.clone(),
                        scan: u.key.scan,
                        sensor: i as usize,
                        azimuth_rad: z,
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let m4 = Measurements::from_records(4, &records).unwrap();
        let alone = estimate_covered(Method::Ml, &settings, &sensors[..4], &m4, false).unwrap();
        assert!(alone.without_data.is_empty());
        let (e, a) = (&c.estimate, &alone.estimate);
        for i in 0..4 {
            assert!((e.bias_rad[i] - a.bias_rad[i]).abs() < 1e-12, "{i}");
            for j in 0..4 {
                assert_eq!(e.covariance_rad2[(i, j)], a.covariance_rad2[(i, j)]);
            }
            assert!(e.covariance_rad2[(4, i)].is_nan() && e.covariance_rad2[(i, 4)].is_nan());
        }
        assert!(e.bias_rad[4].is_nan());
        assert_eq!(e.positions, a.positions);
        let (md, ma) = (motion_of(e), motion_of(a));
        assert_eq!(md.residual_rad, ma.residual_rad);
        assert_eq!(md.sigma_scale_tests[..4], ma.sigma_scale_tests[..]);
        assert_eq!(md.sigma_scale_tests[4], None);
    }

    fn motion_of(e: &Estimate) -> &MotionDetails {
        match &e.details {
            MethodDetails::Ml(d) => d.motion.as_deref().unwrap(),
            _ => panic!("not exact ML"),
        }
    }

    /// Every index of a subset's motion details lands on its full index: sensors 0, 2, 4 of
    /// five, the reference the subset's second (full 2), units 1, 3 of four, rows 0, 2, 5 of
    /// six; with clock offsets the offset block of full sensors 0, 1, 3, 4.
    #[test]
    fn motion_details_map_to_the_full_indices() {
        use crate::motion::{GlobalCovariance, Motion, ScoreTest, TrackPoint};
        let map = SubsetIndices {
            sensor: vec![0, 2, 4],
            unit: vec![1, 3],
            row: vec![0, 2, 5],
            n_sensors: 5,
            n_units: 4,
            n_rows: 6,
        };
        // Joint (β₀ β₁ β₂ δ₀ δ₂): entry (a, b) = 10a + b.
        let joint = DMatrix::from_fn(5, 5, |a, b| (10 * a.min(b) + a.max(b)) as f64);
        let test = ScoreTest {
            score: 1.0,
            information: 2.0,
            statistic: 0.5,
            p_value: 0.4,
            size: 0.1,
            std: 0.7,
        };
        let d = MotionDetails {
            motion: Motion::Ncv,
            time_offset_s: vec![Some(1.0), Some(0.0), Some(3.0)],
            time_offset_std_s: vec![Some(0.1), Some(0.0), Some(0.3)],
            covariance: GlobalCovariance::from_joint(&joint, 3),
            target_parameters: 8,
            targets_used: 2,
            targets_dropped: 1,
            tracks: vec![TrackPoint {
                unit: 1,
                time_s: 5.0,
                state: [1.0; 4],
                std: [0.1; 4],
            }],
            residual_rad: vec![0.5, 0.25, 0.125],
            leverage: vec![0.1, 0.2, 0.3],
            ncv_states: vec![vec![0, 1]],
            time_reference: 1,
            clock_offset_tests: vec![None, None, Some(test)],
            sigma_scale_tests: vec![Some(test), None, None],
        };
        let f = map.motion_details_to_full(d);
        assert_eq!(f.time_reference, 2);
        assert_eq!(
            f.time_offset_s,
            vec![Some(1.0), None, Some(0.0), None, Some(3.0)]
        );
        assert_eq!(f.time_offset_std_s[4], Some(0.3));
        assert_eq!(
            f.clock_offset_tests,
            vec![None, None, None, None, Some(test)]
        );
        assert_eq!(f.sigma_scale_tests[0], Some(test));
        assert_eq!(f.tracks[0].unit, 3);
        assert_eq!(f.ncv_states, vec![vec![1, 3]]);
        let r = &f.residual_rad;
        assert_eq!((r.len(), r[0], r[2], r[5]), (6, 0.5, 0.25, 0.125));
        assert!([1, 3, 4].iter().all(|&k| r[k].is_nan()));
        let h = &f.leverage;
        assert_eq!((h.len(), h[0], h[2], h[5]), (6, 0.1, 0.2, 0.3));
        assert!(h[1].is_nan());
        let c = &f.covariance;
        assert_eq!(c.bias_rad2.shape(), (5, 5));
        assert_eq!(c.bias_rad2[(2, 4)], 12.0);
        assert!(c.bias_rad2[(1, 2)].is_nan());
        // Offsets of full sensors 0, 1, 3, 4 (all but the reference 2): subset 0 → slot 0,
        // subset 2 (full 4) → slot 3.
        assert_eq!(c.offset_s2.shape(), (4, 4));
        assert_eq!(
            (
                c.offset_s2[(0, 0)],
                c.offset_s2[(0, 3)],
                c.offset_s2[(3, 3)]
            ),
            (33.0, 34.0, 44.0)
        );
        assert!(c.offset_s2[(1, 1)].is_nan() && c.offset_s2[(2, 0)].is_nan());
        assert_eq!(c.bias_offset_rad_s.shape(), (5, 4));
        assert_eq!(c.bias_offset_rad_s[(2, 3)], 14.0);
        assert_eq!(c.bias_offset_rad_s[(4, 0)], 23.0);
        assert!(c.bias_offset_rad_s[(1, 0)].is_nan());
        // Without offsets the block stays empty.
        let none = map.motion_details_to_full(MotionDetails {
            covariance: GlobalCovariance::from_joint(&joint.view((0, 0), (3, 3)).into_owned(), 3),
            ..f_small()
        });
        assert_eq!(none.covariance.offset_s2.shape(), (0, 0));
        assert_eq!(none.covariance.bias_offset_rad_s.shape(), (5, 0));
    }

    /// Motion details of three sensors, two units and three rows, without offsets.
    fn f_small() -> MotionDetails {
        MotionDetails {
            motion: crate::motion::Motion::Cv,
            time_offset_s: vec![None; 3],
            time_offset_std_s: vec![None; 3],
            covariance: crate::motion::GlobalCovariance::from_joint(&DMatrix::identity(3, 3), 3),
            target_parameters: 4,
            targets_used: 1,
            targets_dropped: 0,
            tracks: Vec::new(),
            residual_rad: vec![0.0; 3],
            leverage: vec![0.0; 3],
            ncv_states: Vec::new(),
            time_reference: 0,
            clock_offset_tests: vec![None; 3],
            sigma_scale_tests: vec![None; 3],
        }
    }
}

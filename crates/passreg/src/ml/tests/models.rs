//! The measurement-model seam: an estimate with the test-only azimuth in a rotated frame
//! (`measurement_model/rotated.rs`) on azimuths turned into that frame equals the planar
//! one, so the per-unit estimator reaches the measurements through the model alone.

use super::*;
use crate::measurement_model::rotated::RotatedAzimuth;

/// `m` with every azimuth turned by `−α` (measured in the frame turned clockwise by `α`).
fn turned(m: &Measurements, alpha: f64) -> Measurements {
    let mut records = Vec::with_capacity(m.len());
    for u in m.units() {
        for (&i, &z) in u.sensors.iter().zip(u.azimuth_rad) {
            records.push(Record {
                target: m.target_label(u.key).to_string(),
                scan: u.key.scan,
                sensor: i as usize,
                azimuth_rad: z - alpha,
            });
        }
    }
    Measurements::from_records(m.n_sensors(), &records).unwrap()
}

/// On the paper's scenario (three seeds) and on four sensors with dropped measurements, the
/// rotated model on turned azimuths gives the planar estimate: biases to 1e-9°, positions
/// to 1e-9 of their range, the same iterations and termination.
#[test]
fn rotated_model_on_turned_data_equals_the_planar_estimate() {
    let ml = MlEstimator::new();
    for case in 0..4 {
        let (s, m) = super::estimates::golden_case(case);
        let planar = ml.iterate(&s, &m, None).unwrap();
        for alpha in [0.3f64, -2.5] {
            let model = RotatedAzimuth { alpha_rad: alpha };
            let e = ml
                .iterate_with(model, &s, &turned(&m, alpha), None, None)
                .unwrap();
            assert_eq!(e.termination, planar.termination, "case {case}");
            for (i, (a, b)) in e.bias_rad.iter().zip(planar.bias_rad.iter()).enumerate() {
                assert!(
                    (wrap_pi(a - b)).abs() < 1e-9f64.to_radians(),
                    "case {case}, α {alpha}, sensor {i}: {a} vs {b}"
                );
            }
            for (p, q) in e.positions.iter().zip(&planar.positions) {
                match (p, q) {
                    (Some(p), Some(q)) => assert!((p - q).norm() < 1e-9 * q.norm().max(1.0)),
                    (None, None) => {}
                    _ => panic!("case {case}: a position only one model has"),
                }
            }
            let (c1, c2) = (e.cost.unwrap(), planar.cost.unwrap());
            assert!(
                (c1 - c2).abs() < 1e-9 * c2,
                "case {case}: cost {c1} vs {c2}"
            );
            assert_eq!(e.units_used, planar.units_used);
        }
    }
}

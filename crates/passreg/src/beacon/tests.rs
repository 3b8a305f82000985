//! The beacons' priors (math.md §18) against direct computations: the exact fold is the
//! weighted mean of the bearings' residuals; an uncertain beacon's variance and the
//! correlation it leaves out are those of the joint Gaussian of (biases, position) with the
//! position marginalised, formed densely.

use super::*;
use crate::measurements::Record;

/// SplitMix64 (the tests' own random numbers).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn normal(&mut self) -> f64 {
        let u = self.uniform(f64::MIN_POSITIVE, 1.0);
        let v = self.uniform(0.0, 1.0);
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// `k` sensors at random, each taking `n` bearings (σ 0.5°, bias ±10°, noise unless
/// `noise` is 0) of a beacon at (50, 50) named "T", and one unit of an unknown target "x".
fn field(seed: u64, k: usize, n: i64, noise: f64) -> (Vec<Sensor>, Measurements, Vec<f64>) {
    let mut r = Rng(seed);
    let p = Point::new(50.0, 50.0);
    let sensors: Vec<Sensor> = (0..k)
        .map(|i| {
            Sensor::from_degrees(
                format!("S{i}"),
                r.uniform(0.0, 100.0),
                r.uniform(0.0, 100.0),
                0.5,
                None,
            )
        })
        .collect();
    let bias: Vec<f64> = (0..k)
        .map(|_| r.uniform(-10.0, 10.0).to_radians())
        .collect();
    let mut records = Vec::new();
    for scan in 0..n {
        for (i, s) in sensors.iter().enumerate() {
            let z = crate::geometry::azimuth(&s.position, &p)
                + bias[i]
                + noise * s.sigma_rad * r.normal();
            records.push(Record {
                target: "T".into(),
                scan,
                sensor: i,
                azimuth_rad: z,
            });
        }
    }
    for (i, s) in sensors.iter().enumerate() {
        records.push(Record {
            target: "x".into(),
            scan: 0,
            sensor: i,
            azimuth_rad: crate::geometry::azimuth(&s.position, &Point::new(10.0, 90.0)),
        });
    }
    let m = Measurements::from_records(k, &records).unwrap();
    (sensors, m, bias)
}

fn beacon(std: Option<f64>) -> Vec<Beacon> {
    vec![Beacon {
        id: "T".into(),
        position: Point::new(50.0, 50.0),
        geodetic: None,
        std,
    }]
}

#[test]
fn an_exact_beacon_gives_each_sensor_the_mean_residual_and_sigma_over_root_n() {
    let (s, m, bias) = field(1, 3, 40, 0.0);
    let p = BeaconPriors::new(&s, &m, &beacon(None));
    assert_eq!(p.rows(), 120);
    assert_eq!(p.kept, [40]);
    assert_eq!(p.others.n_units(), 1);
    assert_eq!(p.max_correlation, 0.0);
    for (i, prior) in p.per_sensor.iter().enumerate() {
        let (mu, std) = prior.unwrap();
        assert!((mu - bias[i]).abs() < 1e-12, "{mu} {}", bias[i]);
        assert!((std - s[i].sigma_rad / 40f64.sqrt()).abs() < 1e-15);
    }
    // With noise: the mean of the residuals, computed directly.
    let (s, m, _) = field(2, 3, 40, 1.0);
    let p = BeaconPriors::new(&s, &m, &beacon(None));
    for (i, prior) in p.per_sensor.iter().enumerate() {
        let direct: f64 = (0..40)
            .map(|u| {
                let unit = m.unit(u);
                let z = unit.azimuth_of(i).unwrap();
                wrap_pi(z - crate::geometry::azimuth(&s[i].position, &Point::new(50.0, 50.0)))
            })
            .sum::<f64>()
            / 40.0;
        assert!((prior.unwrap().0 - direct).abs() < 1e-13);
    }
}

/// Randomized: an uncertain beacon's per-sensor variance is the diagonal of the dense
/// marginal covariance of the biases, `(J_ββ − J_βp J_pp⁻¹ J_pβ)⁻¹` with `J_pp` including the
/// prior `I/std²`, and `max_correlation` is that covariance's largest off-diagonal
/// correlation.
#[test]
fn an_uncertain_beacons_variance_and_correlation_are_the_dense_marginals() {
    for seed in 0..20 {
        let mut r = Rng(100 + seed);
        let k = 1 + (r.next() % 4) as usize;
        let n = 1 + (r.next() % 30) as i64;
        let std = r.uniform(0.01, 3.0);
        let (s, m, _) = field(seed, k, n, 1.0);
        let p = BeaconPriors::new(&s, &m, &beacon(Some(std)));
        // The information of the beacon's bearings alone in (β, p): for a sensor,
        // n w [1, H; Hᵀ, HᵀH].
        let dim = k + 2;
        let mut j = nalgebra::DMatrix::<f64>::zeros(dim, dim);
        for (i, sensor) in s.iter().enumerate() {
            let w = n as f64 / (sensor.sigma_rad * sensor.sigma_rad);
            let h = sensor.bearing_jacobian(&Point::new(50.0, 50.0));
            let mut g = nalgebra::DVector::<f64>::zeros(dim);
            g[i] = 1.0;
            g[k] = h[0];
            g[k + 1] = h[1];
            j += w * &g * g.transpose();
        }
        j[(k, k)] += 1.0 / (std * std);
        j[(k + 1, k + 1)] += 1.0 / (std * std);
        let cov = j.try_inverse().unwrap();
        let mut rho = 0.0_f64;
        for a in 0..k {
            let want = cov[(a, a)];
            let got = p.per_sensor[a].unwrap().1.powi(2);
            assert!(
                (got - want).abs() < 1e-9 * want,
                "seed {seed}: {got} {want}"
            );
            for b in a + 1..k {
                rho = rho.max((cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt()).abs());
            }
        }
        assert!(
            (p.max_correlation - rho).abs() < 1e-9,
            "{} {rho}",
            p.max_correlation
        );
    }
}

#[test]
fn beacon_priors_combine_with_the_sensors_own() {
    let (s, m, _) = field(3, 3, 10, 1.0);
    let p = BeaconPriors::new(&s, &m, &beacon(None));
    let mut own = s.clone();
    own[0].bias_prior_std_rad = Some(0.02);
    own[0].bias_prior_mean_rad = Some(0.1);
    let with = p.apply(&own, Some(0.05));
    for (i, w) in with.iter().enumerate() {
        let (mb, sb) = p.per_sensor[i].unwrap();
        let (mo, so) = if i == 0 { (0.1, 0.02) } else { (0.0, 0.05) };
        let (wb, wo) = (1.0 / (sb * sb), 1.0 / (so * so));
        let mean = (mb * wb + mo * wo) / (wb + wo);
        let (m_got, s_got) = w.bias_prior_rad(None).unwrap();
        assert!((m_got - mean).abs() < 1e-12);
        assert!((s_got - (wb + wo).sqrt().recip()).abs() < 1e-15);
    }
    // A sensor without beacon bearings keeps its own prior (here: none).
    assert!(p.apply(&s, None)[0].bias_prior_std_rad.is_some());
}

#[test]
fn the_fit_of_a_beacon_is_its_chi_square_with_the_leverage_removed() {
    let (s, m, bias) = field(4, 3, 25, 1.0);
    let b = beacon(None);
    let p = BeaconPriors::new(&s, &m, &b);
    let beta: Vec<f64> = p.per_sensor.iter().map(|x| x.unwrap().0).collect();
    let info: Vec<f64> = p.per_sensor.iter().map(|x| x.unwrap().1.powi(-2)).collect();
    let f = fit(&s, &m, &p, &b, &p.seen[0], &beta, &info);
    // Every bias from this beacon alone: each sensor's leverage is 1.
    assert!((f.dof - 72.0).abs() < 1e-12);
    let direct: f64 = (0..25)
        .flat_map(|u| (0..3).map(move |i| (u, i)))
        .map(|(u, i)| {
            let z = m.unit(u).azimuth_of(i).unwrap();
            let h = crate::geometry::azimuth(&s[i].position, &Point::new(50.0, 50.0));
            (wrap_pi(z - beta[i] - h) / s[i].sigma_rad).powi(2)
        })
        .sum();
    assert!((f.chi2 - direct).abs() < 1e-9 * direct);
    assert!(f.mean_residual_rad.iter().all(|r| r.abs() < 1e-12));
    // At the true biases instead, the mean residuals are the fold's errors.
    let f = fit(&s, &m, &p, &b, &p.seen[0], &bias, &info);
    for (k, r) in f.mean_residual_rad.iter().enumerate() {
        assert!((r - (beta[k] - bias[k])).abs() < 1e-12);
    }
}

/// The false-alarm rate of the misfit test on right beacons: two exact beacons seen by
/// 1–3 sensors whose biases they alone determine; over 2000 fields the fit's p-values are
/// uniform (mean 0.5 ± 0.02) and below 1e-3 about 0.1 % of the time (at most 12 of 4000,
/// Poisson of mean 4).
#[test]
fn the_misfit_test_has_its_nominal_false_alarm_rate() {
    let mut r = Rng(77);
    let (mut alarms, mut sum_p, mut count) = (0usize, 0.0, 0usize);
    for trial in 0..2000u64 {
        let k = 1 + (r.next() % 3) as usize;
        let n = 2 + (r.next() % 20) as i64;
        let (s, m, _) = field(1000 + trial, k, n, 1.0);
        // A second beacon at (−40, 20), seen with the field's true biases.
        let mut records = Vec::new();
        let mut rr = Rng(5000 + trial);
        for u in 0..m.n_units() {
            let unit = m.unit(u);
            for (&i, &z) in unit.sensors.iter().zip(unit.azimuth_rad) {
                records.push(Record {
                    target: m.target_label(unit.key).to_owned(),
                    scan: unit.key.scan,
                    sensor: i as usize,
                    azimuth_rad: z,
                });
            }
        }
        let (_, _, truth) = field(1000 + trial, k, n, 0.0);
        for scan in 0..n {
            for (i, sensor) in s.iter().enumerate() {
                let z = crate::geometry::azimuth(&sensor.position, &Point::new(-40.0, 20.0))
                    + truth[i]
                    + sensor.sigma_rad * rr.normal();
                records.push(Record {
                    target: "W".into(),
                    scan,
                    sensor: i,
                    azimuth_rad: z,
                });
            }
        }
        let m = Measurements::from_records(k, &records).unwrap();
        let mut b = beacon(None);
        b.push(Beacon {
            id: "W".into(),
            position: Point::new(-40.0, 20.0),
            geodetic: None,
            std: None,
        });
        let p = BeaconPriors::new(&s, &m, &b);
        let beta: Vec<f64> = p.per_sensor.iter().map(|x| x.unwrap().0).collect();
        let info: Vec<f64> = p.per_sensor.iter().map(|x| x.unwrap().1.powi(-2)).collect();
        for seen in &p.seen {
            let f = fit(&s, &m, &p, &b, seen, &beta, &info);
            let pv = f.p_value.unwrap();
            sum_p += pv;
            count += 1;
            alarms += usize::from(pv < 1e-3);
        }
    }
    let mean = sum_p / count as f64;
    println!("misfit false alarms: {alarms} of {count}; mean p-value {mean:.4}");
    assert!(alarms <= 12, "{alarms} of {count}");
    assert!((mean - 0.5).abs() < 0.02, "{mean}");
}

//! From information to covariance: the check that an information matrix determines the
//! biases, its scaled condition number, and its inverse.
//!
//! Every test here is made on `D^{-1/2} J D^{-1/2}` with `D = diag J`, the information
//! scaled to unit diagonal: that makes it independent of the σ's and of the units of the
//! biases, and it is the one condition number passreg reports (estimators, `crlb`,
//! diagnostics).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::sensor::Sensor;

/// Default threshold on the reciprocal condition number of a (diagonally scaled)
/// information matrix at or below which the biases count as not observable.
pub const MIN_RECIPROCAL_CONDITION: f64 = 1e-12;

/// Scaled condition number above which the biases are named as barely determined: a
/// warning that carries the figure, the estimate still being returned. The information of
/// ordinary geometries is far below (the paper's scenario: about 5); a target 2000 km from
/// three nearly collinear sensors gives 1.6e10; at [`MIN_RECIPROCAL_CONDITION`] (1e12) the
/// biases count as not observable at all.
pub const ILL_CONDITIONED: f64 = 1e8;

/// [`covariance_from_information`] and the scaled condition number of the information
/// ([`scaled_condition_number`]), from one eigen-decomposition.
///
/// Inverts a bias information matrix after checking that it determines the biases:
/// every diagonal entry must be positive, and the reciprocal condition number of
/// `D^{-1/2} J D^{-1/2}` (`D = diag J`, which makes the test independent of the σ's) must
/// exceed `min_reciprocal_condition`. Otherwise [`Error::NotObservable`] with the condition
/// number (infinite when a sensor has no information at all).
pub fn covariance_with_condition(
    info: &DMatrix<f64>,
    sensors: &[Sensor],
    min_reciprocal_condition: f64,
) -> Result<(DMatrix<f64>, f64)> {
    let n = info.nrows();
    if n == 0 {
        return Err(Error::NotObservable {
            reason: "no sensors".into(),
            condition_number: None,
        });
    }
    if !info.iter().all(|v| v.is_finite()) {
        return Err(Error::NotObservable {
            reason: "the information matrix is not finite".into(),
            condition_number: None,
        });
    }
    let name = |i: usize| {
        sensors
            .get(i)
            .map_or_else(|| format!("#{}", i + 1), |s| s.id.clone())
    };
    let blind: Vec<String> = (0..n)
        .filter(|&i| info[(i, i)].is_nan() || info[(i, i)] <= 0.0)
        .map(name)
        .collect();
    if !blind.is_empty() {
        return Err(Error::NotObservable {
            reason: format!(
                "no information on sensor(s) {} (no unit is seen by three or more sensors including it)",
                blind.join(", ")
            ),
            condition_number: Some(f64::INFINITY),
        });
    }
    let (scaled, d) = scale_to_unit_diagonal(info);
    let (min, max) = extreme_eigenvalues(&scaled);
    let rcond = if max > 0.0 { min / max } else { 0.0 };
    if rcond.is_nan() || rcond <= min_reciprocal_condition {
        let cond = condition_from(min, max);
        return Err(Error::NotObservable {
            reason: "the bias information is singular or ill-conditioned (too few sensors share \
                     scans, the target does not move enough, or the sensors and target are \
                     aligned)"
                .into(),
            condition_number: Some(cond),
        });
    }
    let inv = scaled
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| Error::NotObservable {
            reason: "the bias information is not positive definite".into(),
            condition_number: Some(condition_from(min, max)),
        })?;
    let mut cov = DMatrix::from_fn(n, n, |i, j| inv[(i, j)] * d[i] * d[j]);
    // Symmetrise exactly.
    let t = cov.transpose();
    cov = (cov + t) * 0.5;
    Ok((cov, condition_from(min, max)))
}

/// Inverts a bias information matrix after checking that it determines the biases (see
/// [`covariance_with_condition`], which also returns the scaled condition number).
pub fn covariance_from_information(
    info: &DMatrix<f64>,
    sensors: &[Sensor],
    min_reciprocal_condition: f64,
) -> Result<DMatrix<f64>> {
    covariance_with_condition(info, sensors, min_reciprocal_condition).map(|(c, _)| c)
}

/// The condition number of `D^{-1/2} J D^{-1/2}` (`D = diag J`): the ratio of its extreme
/// eigenvalues, infinite when it is singular, indefinite, or a diagonal entry of `J` is not
/// positive.
pub fn scaled_condition_number(info: &DMatrix<f64>) -> f64 {
    if (0..info.nrows()).any(|i| info[(i, i)].is_nan() || info[(i, i)] <= 0.0) {
        return f64::INFINITY;
    }
    let (scaled, _) = scale_to_unit_diagonal(info);
    let (min, max) = extreme_eigenvalues(&scaled);
    condition_from(min, max)
}

/// `D^{-1/2} J D^{-1/2}` and `D^{-1/2}` (as a vector) for `J` with a positive diagonal.
fn scale_to_unit_diagonal(info: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = info.nrows();
    let d: Vec<f64> = (0..n).map(|i| 1.0 / info[(i, i)].sqrt()).collect();
    (DMatrix::from_fn(n, n, |i, j| info[(i, j)] * d[i] * d[j]), d)
}

/// The smallest and largest eigenvalue of a symmetric matrix.
fn extreme_eigenvalues(m: &DMatrix<f64>) -> (f64, f64) {
    let eig = m.symmetric_eigenvalues();
    (eig.min(), eig.max())
}

/// `max / min`, infinite unless `min > 0`.
fn condition_from(min: f64, max: f64) -> f64 {
    if min > 0.0 { max / min } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn condition_number_is_scale_free() {
        let j = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 2.0, 0.5, 0.0, 0.5, 9.0]);
        let c = scaled_condition_number(&j);
        // Rescaling a bias (its unit, its σ) leaves the scaled matrix unchanged.
        let s = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e3, 1.0, 1e-2]));
        let js = &s * &j * &s;
        assert!((scaled_condition_number(&js) / c - 1.0).abs() < 1e-12);
        let e = j.clone().symmetric_eigenvalues();
        assert!(c > 1.0 && c < e.max() / e.min() * 10.0);
        let mut singular = j.clone();
        singular[(2, 2)] = 0.0;
        assert_eq!(scaled_condition_number(&singular), f64::INFINITY);
    }

    #[test]
    fn ill_conditioned_information_is_rejected_with_its_condition_number() {
        let sensors: Vec<Sensor> = ["A", "B"]
            .iter()
            .map(|id| Sensor::from_degrees(*id, 0.0, 0.0, 1.0, None))
            .collect();
        let j = DMatrix::from_row_slice(2, 2, &[1.0, 1.0 - 1e-14, 1.0 - 1e-14, 1.0]);
        match covariance_from_information(&j, &sensors, MIN_RECIPROCAL_CONDITION) {
            Err(Error::NotObservable {
                condition_number: Some(c),
                ..
            }) => assert!(c > 1e13, "{c}"),
            other => panic!("{other:?}"),
        }
        let ok = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let p = covariance_from_information(&ok, &sensors, MIN_RECIPROCAL_CONDITION).unwrap();
        assert!((&p * &ok - DMatrix::identity(2, 2)).norm() < 1e-12);
    }
}

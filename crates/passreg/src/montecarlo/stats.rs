//! The statistics of the report, from the per-run outcomes (radians in, degrees out); see
//! the formulas in the module docs of [`super`]. Sums run in run order, so the figures do
//! not depend on how the runs were computed.

use nalgebra::DMatrix;

use super::report::{CrlbSummary, IterationCurvePoint, IterationStats, SensorStats};
use super::run::{Fit, Outcome};

/// Averages the bounds that exist (radians²) into a summary in degrees; `runs` is the
/// number of runs the bounds come from (a note says in how many of them the bound is
/// missing).
pub(super) fn summarise_bound<'a>(
    scans: usize,
    bounds: impl Iterator<Item = Option<&'a DMatrix<f64>>>,
    runs: usize,
) -> CrlbSummary {
    let mut sum: Option<DMatrix<f64>> = None;
    let mut used = 0usize;
    for b in bounds.flatten() {
        used += 1;
        match sum.as_mut() {
            Some(s) => *s += b,
            None => sum = Some(b.clone()),
        }
    }
    match sum {
        Some(s) => {
            let c = s / used as f64;
            let deg2 = (180.0 / std::f64::consts::PI).powi(2);
            CrlbSummary {
                scans,
                std_deg: Some(
                    c.diagonal()
                        .iter()
                        .map(|v| v.max(0.0).sqrt().to_degrees())
                        .collect(),
                ),
                covariance_deg2: Some(
                    (0..c.nrows())
                        .map(|i| (0..c.ncols()).map(|j| c[(i, j)] * deg2).collect())
                        .collect(),
                ),
                runs_used: used,
                note: (used < runs)
                    .then(|| format!("not observable in {} of {runs} runs", runs - used)),
            }
        }
        None => CrlbSummary {
            scans,
            std_deg: None,
            covariance_deg2: None,
            runs_used: 0,
            note: Some("the biases are not observable from these data".into()),
        },
    }
}

/// The successful fits among `outs`, in order.
pub(super) fn fits<'a>(outs: &[&'a Outcome]) -> Vec<&'a Fit> {
    outs.iter().filter_map(|o| o.result.as_ref().ok()).collect()
}

/// Per-sensor statistics of the successful outcomes; also the mean NEES and its count.
pub(super) fn summarise(
    outs: &[&Outcome],
    ids: &[&str],
    truth_rad: &[f64],
    crlb_std_deg: Option<&[f64]>,
) -> (Vec<SensorStats>, Option<f64>, usize) {
    let kept = fits(outs);
    let errors: Vec<&[f64]> = kept.iter().map(|k| k.error_rad.as_slice()).collect();
    let mut stats = error_stats(&errors, ids, truth_rad);
    for (i, s) in stats.iter_mut().enumerate() {
        s.crlb_std_deg = crlb_std_deg.map(|c| c[i]);
        s.efficiency = match (s.std_deg, s.crlb_std_deg) {
            (Some(sd), Some(c)) if c > 0.0 => Some(sd / c),
            _ => None,
        };
        if !kept.is_empty() {
            let ratios: Vec<f64> = kept
                .iter()
                .filter(|k| k.var_rad2[i] > 0.0)
                .map(|k| k.error_rad[i].powi(2) / k.var_rad2[i])
                .collect();
            s.nees = mean(&ratios);
            let sum: f64 = kept.iter().map(|k| k.var_rad2[i].max(0.0).sqrt()).sum();
            s.mean_reported_std_deg = Some((sum / kept.len() as f64).to_degrees());
        }
    }
    let nees: Vec<f64> = kept.iter().filter_map(|k| k.nees).collect();
    (stats, mean(&nees), nees.len())
}

/// Mean, std (M − 1), RMSE of error vectors (radians) per sensor, in degrees.
pub(super) fn error_stats(errors: &[&[f64]], ids: &[&str], truth_rad: &[f64]) -> Vec<SensorStats> {
    let m = errors.len();
    ids.iter()
        .enumerate()
        .map(|(i, id)| {
            let (mut sum, mut sum2) = (0.0, 0.0);
            for e in errors {
                sum += e[i];
                sum2 += e[i] * e[i];
            }
            let mean = (m > 0).then(|| sum / m as f64);
            let std = (m > 1).then(|| {
                let mu = sum / m as f64;
                let ss: f64 = errors.iter().map(|e| (e[i] - mu).powi(2)).sum();
                (ss / (m - 1) as f64).sqrt()
            });
            SensorStats {
                id: (*id).to_owned(),
                true_bias_deg: truth_rad[i].to_degrees(),
                mean_estimate_deg: mean.map(|e| (e + truth_rad[i]).to_degrees()),
                mean_error_deg: mean.map(f64::to_degrees),
                std_deg: std.map(f64::to_degrees),
                rmse_deg: (m > 0).then(|| (sum2 / m as f64).sqrt().to_degrees()),
                crlb_std_deg: None,
                efficiency: None,
                nees: None,
                mean_reported_std_deg: None,
            }
        })
        .collect()
}

/// The error after each iteration, runs that stopped earlier padded with their final value.
pub(super) fn iteration_curve(
    kept: &[&Fit],
    ids: &[&str],
    truth_rad: &[f64],
) -> Vec<IterationCurvePoint> {
    let len = kept
        .iter()
        .map(|k| k.history_error_rad.len())
        .max()
        .unwrap_or(0);
    (0..len)
        .map(|j| {
            let errors: Vec<&[f64]> = kept
                .iter()
                .filter_map(|k| k.history_error_rad.get(j).or(k.history_error_rad.last()))
                .map(Vec::as_slice)
                .collect();
            IterationCurvePoint {
                iteration: j,
                active_runs: kept
                    .iter()
                    .filter(|k| k.history_error_rad.len() > j)
                    .count(),
                sensors: error_stats(&errors, ids, truth_rad),
            }
        })
        .collect()
}

/// The mean of `v`, `None` when empty.
pub(super) fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Median of sorted values (the mean of the two middle values for an even count).
pub(super) fn median(sorted: &[f64]) -> Option<f64> {
    let n = sorted.len();
    (n > 0).then(|| {
        if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        }
    })
}

/// Mean, median, smallest and largest iteration count.
pub(super) fn iteration_stats(mut it: Vec<usize>) -> IterationStats {
    it.sort_unstable();
    let f: Vec<f64> = it.iter().map(|&i| i as f64).collect();
    IterationStats {
        mean: mean(&f),
        median: median(&f),
        min: it.first().copied(),
        max: it.last().copied(),
    }
}

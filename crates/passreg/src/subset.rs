//! How the estimate of a subset of the sensors (or of the rows) of some measurements maps
//! back onto the full ones: [`SubsetIndices`], used where an estimate is made without the
//! sensors that have no data (`crate::coverage`) or without rows left out (the robust
//! gate's, `crate::at_sensor`'s).

use nalgebra::{DMatrix, DVector};

use crate::estimator::{Estimate, MethodDetails};
use crate::motion::MotionDetails;

/// How a subset of the sensors of some measurements, and the subset's measurements (the
/// rows of those sensors), map onto the full ones: every sensor, unit and row index of the
/// subset to the full index ([`crate::coverage::subset_of`] builds it). The estimate on the subset maps
/// back with [`SubsetIndices::estimate_to_full`], its motion details with
/// [`SubsetIndices::motion_details_to_full`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SubsetIndices {
    /// Subset sensor → full sensor (ascending).
    pub sensor: Vec<usize>,
    /// Subset unit → full unit (ascending).
    pub unit: Vec<usize>,
    /// Subset row → full row (ascending; rows in the measurements' order).
    pub row: Vec<usize>,
    /// The full sensors, units and rows.
    pub n_sensors: usize,
    /// See [`SubsetIndices::n_sensors`].
    pub n_units: usize,
    /// See [`SubsetIndices::n_sensors`].
    pub n_rows: usize,
}

impl SubsetIndices {
    /// `v` (one entry per subset sensor) over the full sensors, `NaN` for the others.
    fn sensor_vector(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::from_element(self.n_sensors, f64::NAN);
        for (a, &i) in self.sensor.iter().enumerate() {
            out[i] = v[a];
        }
        out
    }

    /// `v` (one entry per subset sensor) over the full sensors, `fill` for the others.
    fn per_sensor<T: Clone>(&self, v: Vec<T>, fill: T) -> Vec<T> {
        let mut out = vec![fill; self.n_sensors];
        for (a, x) in v.into_iter().enumerate() {
            out[self.sensor[a]] = x;
        }
        out
    }

    /// A matrix over subset indices `rows × cols` over the full ones, `NaN` elsewhere:
    /// `row_of[a]`, `col_of[b]` the full indices, `n × m` the full shape.
    fn matrix(
        v: &DMatrix<f64>,
        row_of: &[usize],
        col_of: &[usize],
        (n, m): (usize, usize),
    ) -> DMatrix<f64> {
        let mut out = DMatrix::from_element(n, m, f64::NAN);
        for (a, &i) in row_of.iter().enumerate() {
            for (b, &j) in col_of.iter().enumerate() {
                out[(i, j)] = v[(a, b)];
            }
        }
        out
    }

    /// The estimate `est` of the subset over the full sensors and units (module docs,
    /// [`CoveredEstimate::estimate`]): `NaN` biases and covariance of the sensors not in
    /// the subset, `None` positions of the units not in it, the method's details (units,
    /// sensors, rows; [`SubsetIndices::motion_details_to_full`]) on the full indices.
    pub(crate) fn estimate_to_full(&self, est: Estimate) -> Estimate {
        let n = self.n_sensors;
        let mut positions = vec![None; self.n_units];
        for (s, &u) in self.unit.iter().enumerate() {
            positions[u] = est.positions[s];
        }
        let unit_of_sub = &self.unit;
        let kept = &self.sensor;
        let details = match est.details {
            MethodDetails::Mlr(mut d) => {
                for u in d
                    .substituted_units
                    .iter_mut()
                    .chain(d.skipped_units.iter_mut())
                {
                    *u = unit_of_sub[*u];
                }
                for w in d.downweighted.iter_mut() {
                    w.unit = unit_of_sub[w.unit];
                    w.sensor = kept[w.sensor as usize] as u32;
                }
                MethodDetails::Mlr(d)
            }
            MethodDetails::Ml(mut d) => {
                for w in d.downweighted.iter_mut() {
                    w.unit = unit_of_sub[w.unit];
                    w.sensor = kept[w.sensor as usize] as u32;
                }
                d.motion = d
                    .motion
                    .map(|md| Box::new(self.motion_details_to_full(*md)));
                MethodDetails::Ml(d)
            }
        };
        Estimate {
            method: est.method,
            bias_rad: self.sensor_vector(&est.bias_rad),
            covariance_rad2: Self::matrix(&est.covariance_rad2, kept, kept, (n, n)),
            termination: est.termination,
            iterations: est.iterations,
            units_used: est.units_used,
            measurements_used: est.measurements_used,
            positions,
            history_rad: est
                .history_rad
                .iter()
                .map(|h| self.sensor_vector(h))
                .collect(),
            cost: est.cost,
            details,
            warnings: est.warnings,
        }
    }

    /// The motion details `d` of an estimate on the subset over the full sensors, units and
    /// rows: a sensor not in the subset has no clock offset, std or score test (`None`) and
    /// `NaN` rows and columns of the covariance; a row not in the subset a `NaN` residual
    /// and leverage;
    /// track points, NCV states and the reference sensor on the full indices. With clock
    /// offsets the covariance's offset block has a row and column for every full sensor
    /// but the reference, in sensor order (as [`crate::motion::GlobalCovariance`] says).
    pub(crate) fn motion_details_to_full(&self, d: MotionDetails) -> MotionDetails {
        let n = self.n_sensors;
        let time_reference = self.sensor[d.time_reference];
        // The sensors of the offset block, subset and full: all but the reference.
        let with_offsets = d.covariance.offset_s2.nrows() > 0;
        let offset_of_sub: Vec<usize> = if with_offsets {
            let full_slot = |i: usize| i - usize::from(i > time_reference);
            self.sensor
                .iter()
                .filter(|&&i| i != time_reference)
                .map(|&i| full_slot(i))
                .collect()
        } else {
            Vec::new()
        };
        debug_assert_eq!(offset_of_sub.len(), d.covariance.offset_s2.nrows());
        let m = if with_offsets { n - 1 } else { 0 };
        let c = &d.covariance;
        let covariance = crate::motion::GlobalCovariance {
            bias_rad2: Self::matrix(&c.bias_rad2, &self.sensor, &self.sensor, (n, n)),
            offset_s2: Self::matrix(&c.offset_s2, &offset_of_sub, &offset_of_sub, (m, m)),
            bias_offset_rad_s: Self::matrix(
                &c.bias_offset_rad_s,
                &self.sensor,
                &offset_of_sub,
                (n, m),
            ),
        };
        let rows = |v: Vec<f64>| {
            if v.is_empty() {
                return v;
            }
            let mut out = vec![f64::NAN; self.n_rows];
            for (r, x) in v.into_iter().enumerate() {
                out[self.row[r]] = x;
            }
            out
        };
        let residual_rad = rows(d.residual_rad);
        let leverage = rows(d.leverage);
        MotionDetails {
            motion: d.motion,
            time_offset_s: self.per_sensor(d.time_offset_s, None),
            time_offset_std_s: self.per_sensor(d.time_offset_std_s, None),
            covariance,
            target_parameters: d.target_parameters,
            targets_used: d.targets_used,
            targets_dropped: d.targets_dropped,
            tracks: d
                .tracks
                .into_iter()
                .map(|p| crate::motion::TrackPoint {
                    unit: self.unit[p.unit],
                    ..p
                })
                .collect(),
            residual_rad,
            leverage,
            ncv_states: d
                .ncv_states
                .into_iter()
                .map(|s| s.into_iter().map(|u| self.unit[u]).collect())
                .collect(),
            time_reference,
            clock_offset_tests: self.per_sensor(d.clock_offset_tests, None),
            sigma_scale_tests: self.per_sensor(d.sigma_scale_tests, None),
        }
    }
}

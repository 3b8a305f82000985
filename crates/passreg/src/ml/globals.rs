//! The global unknowns that the solver steps (math.md §12), as blocks: the sensors' azimuth
//! biases, the clock offsets of a motion model, and whatever comes next (elevation or range
//! biases, sensor positions), each a [`GlobalBlock`] that touches no other.
//!
//! The solver sees the globals as one vector, the blocks laid end to end in the order of
//! [`Globals::new`]; the nuisance blocks couple to them through the reduced system they
//! form ([`crate::nuisance::block::NuisanceBlocks`]). A global block says
//!
//! * its dimension and the names of its components;
//! * the step tolerance of each component in its own unit (the solver has converged when
//!   every component's step is within its own tolerance) and a scale, radians of bearing
//!   per unit, which turns a step into the solver's one step size for its heuristics
//!   (Newton blocks, variable projection, the Fisher guess);
//! * how its values reach the kernels ([`GlobalBlock::apply`]: the biases write their
//!   sines and cosines into the rows; the clock offsets are read by the track blocks from
//!   the step);
//! * the part of the reduced matrix that does not depend on the point (the biases'
//!   `V = diag(Σ w)`);
//! * an optional prior: a quadratic term added to the cost and the reduced system.

use std::ops::Range;

use crate::measurement_model::MeasurementModel;

/// A quadratic prior term of a block at its current values: the cost `c`, and its half
/// gradient and half Hessian, added as `g_β − ½∇c` and `A + ½∇²c` (the sign convention of
/// the reduced system, whose right-hand side is `Σ w r ∂h/∂β`-like: minus half the gradient
/// of the cost).
pub(crate) struct PriorTerm<'a> {
    /// `−½ ∂c/∂θ` of the block's components (added to).
    pub gradient: &'a mut [f64],
    /// `½ ∂²c/∂θ²` of the block's components, row-major `dim × dim` (added to).
    pub hessian: &'a mut [f64],
}

/// One kind of global unknown (see the [module](self) docs).
pub(crate) trait GlobalBlock<M: MeasurementModel>: Sync {
    /// Number of components.
    fn dim(&self) -> usize;

    /// The name of component `k` (the covariance's labels).
    fn name(&self, k: usize) -> String;

    /// Radians of bearing per unit of component `k`, for the solver's step size.
    fn scale(&self, k: usize) -> f64;

    /// The step tolerance of component `k`, in the block's unit.
    fn tolerance(&self, k: usize) -> f64;

    /// Writes the block's `values` into the rows the kernels read (default: nothing).
    fn apply(&self, _values: &[f64], _rows: &mut [M::Row]) {}

    /// Adds the block's point-independent diagonal of the reduced matrix to `diag` (its
    /// components), given how many measurements of each sensor the nuisance blocks hold
    /// (`counts[i]`) and the rows (default: nothing).
    fn constant_diagonal(&self, _counts: &[u32], _rows: &[M::Row], _diag: &mut [f64]) {}

    /// The prior at `values`: adds its terms to `term` and returns its cost, or `None` for
    /// no prior (the default).
    fn prior(&self, _values: &[f64], _term: PriorTerm<'_>) -> Option<f64> {
        None
    }
}

/// A diagonal Gaussian prior on the biases, `c = Σ_i (β_i − μ_i)² / s_i²`.
#[derive(Clone, Debug)]
pub(crate) struct BiasPrior {
    /// `μ_i`, radians.
    pub mean: Vec<f64>,
    /// `1 / s_i²`, radians⁻² (0: no prior on that sensor).
    pub weight: Vec<f64>,
}

impl BiasPrior {
    /// The prior of `sensors` (math.md §15): each sensor's own std and mean
    /// ([`crate::sensor::Sensor::bias_prior_rad`]), else `default_std_rad` and mean 0;
    /// `None` when no sensor has one.
    pub fn of(sensors: &[crate::sensor::Sensor], default_std_rad: Option<f64>) -> Option<Self> {
        let each: Vec<Option<(f64, f64)>> = sensors
            .iter()
            .map(|s| s.bias_prior_rad(default_std_rad))
            .collect();
        if each.iter().all(Option::is_none) {
            return None;
        }
        Some(BiasPrior {
            mean: each.iter().map(|p| p.map_or(0.0, |p| p.0)).collect(),
            weight: each
                .iter()
                .map(|p| p.map_or(0.0, |(_, s)| 1.0 / (s * s)))
                .collect(),
        })
    }

    /// The prior's cost at `beta`, `Σ_i w_i (β_i − μ_i)²` (as the solver adds it).
    pub fn cost(&self, beta: &[f64]) -> f64 {
        beta.iter()
            .zip(&self.mean)
            .zip(&self.weight)
            .map(|((&b, &mu), &w)| w * (b - mu) * (b - mu))
            .sum()
    }

    /// Whether `beta` lies within the search window `μ_i ± 4 s_i` of every sensor with a
    /// prior (math.md §15; the difference wrapped to ±π).
    pub fn within_window(&self, beta: &[f64]) -> bool {
        beta.iter()
            .zip(&self.mean)
            .zip(&self.weight)
            .all(|((&b, &mu), &w)| {
                w == 0.0 || crate::angle::wrap_pi(b - mu).abs() * w.sqrt() <= PRIOR_WINDOW
            })
    }
}

/// Half-width of the global search's window, in prior standard deviations (math.md §15).
pub(crate) const PRIOR_WINDOW: f64 = 4.0;

/// The sensors' azimuth biases `β` (radians): one component per sensor.
pub(crate) struct AzimuthBiases<'s> {
    /// The sensors' ids.
    pub ids: Vec<&'s str>,
    /// The step tolerance, radians.
    pub tolerance_rad: f64,
    /// The prior, if any.
    pub prior: Option<BiasPrior>,
    /// The sensor of every row beyond the sensors' own: a moving sensor's stations
    /// (math.md §19), which take its bias.
    pub moved: Vec<u32>,
}

impl<'s> AzimuthBiases<'s> {
    /// The biases of `sensors` with step tolerance `tolerance_rad`, no prior and no moving
    /// station.
    pub fn new(sensors: &'s [crate::sensor::Sensor], tolerance_rad: f64) -> Self {
        AzimuthBiases {
            ids: sensors.iter().map(|s| s.id.as_str()).collect(),
            tolerance_rad,
            prior: None,
            moved: Vec::new(),
        }
    }
}

impl<M: MeasurementModel> GlobalBlock<M> for AzimuthBiases<'_> {
    fn dim(&self) -> usize {
        self.ids.len()
    }

    fn name(&self, k: usize) -> String {
        self.ids[k].to_string()
    }

    fn scale(&self, _k: usize) -> f64 {
        1.0
    }

    fn tolerance(&self, _k: usize) -> f64 {
        self.tolerance_rad
    }

    /// `(cos β_i, sin β_i)` into row `i` ([`MeasurementModel::set_bias`]), and into the
    /// rows of sensor `i`'s moving stations.
    fn apply(&self, values: &[f64], rows: &mut [M::Row]) {
        crate::ml::per_unit::position::set_biases::<M>(rows, values, &self.moved);
    }

    /// `V = diag(Σ w_i)` over the measurements (the residuals are linear in β with
    /// `∂r/∂β_i = −1`, so this block of the information does not depend on the point).
    /// `w_i` is added `counts[i]` times, not multiplied, so that `V` is the sum a pass over
    /// the measurements gives, to the last bit.
    fn constant_diagonal(&self, counts: &[u32], rows: &[M::Row], diag: &mut [f64]) {
        for ((d, &c), row) in diag.iter_mut().zip(counts).zip(rows) {
            let w = M::weight(row);
            for _ in 0..c {
                *d += w;
            }
        }
    }

    fn prior(&self, values: &[f64], term: PriorTerm<'_>) -> Option<f64> {
        let p = self.prior.as_ref()?;
        let n = values.len();
        let mut cost = 0.0;
        for (i, ((&b, &mu), &w)) in values.iter().zip(&p.mean).zip(&p.weight).enumerate() {
            let d = b - mu;
            cost += w * d * d;
            term.gradient[i] -= w * d;
            term.hessian[i * n + i] += w;
        }
        Some(cost)
    }
}

/// Largest angular rate of a target seen from a sensor, rad/s, that the clock offsets'
/// step tolerance and scale assume: an offset error `δ` moves a bearing by `|H·v| δ`,
/// at most this times `δ`.
pub(crate) const MAX_BEARING_RATE: f64 = 1.0;

/// The clock offsets `δ` (seconds) of the sensors other than the reference.
pub(crate) struct ClockOffsets {
    /// The names of the offsets ("time offset of <id>").
    pub names: Vec<String>,
    /// The step tolerance, seconds: the biases' tolerance (radians) divided by
    /// [`MAX_BEARING_RATE`], so that an offset within it moves no bearing by more than the
    /// biases' tolerance (with the default 1e-11 rad, 1e-11 s; the same numbers as when the
    /// offsets were checked against the biases' tolerance, so estimates are unchanged).
    pub tolerance_s: f64,
}

impl<M: MeasurementModel> GlobalBlock<M> for ClockOffsets {
    fn dim(&self) -> usize {
        self.names.len()
    }

    fn name(&self, k: usize) -> String {
        self.names[k].clone()
    }

    /// [`MAX_BEARING_RATE`]: the most a bearing moves per second of offset.
    fn scale(&self, _k: usize) -> f64 {
        MAX_BEARING_RATE
    }

    fn tolerance(&self, _k: usize) -> f64 {
        self.tolerance_s
    }
}

/// The global blocks of one estimate laid end to end.
pub(crate) struct Globals<'g, M: MeasurementModel> {
    blocks: Vec<&'g dyn GlobalBlock<M>>,
    ranges: Vec<Range<usize>>,
    dim: usize,
}

impl<'g, M: MeasurementModel> Globals<'g, M> {
    /// The blocks in the order of the global vector.
    pub fn new(blocks: Vec<&'g dyn GlobalBlock<M>>) -> Self {
        let mut ranges = Vec::with_capacity(blocks.len());
        let mut dim = 0;
        for b in &blocks {
            ranges.push(dim..dim + b.dim());
            dim += b.dim();
        }
        Globals {
            blocks,
            ranges,
            dim,
        }
    }

    /// Number of global unknowns.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The names of every component, in order.
    pub fn names(&self) -> Vec<String> {
        self.each()
            .flat_map(|(b, r)| (0..r.len()).map(move |k| b.name(k)))
            .collect()
    }

    fn each(&self) -> impl Iterator<Item = (&'g dyn GlobalBlock<M>, Range<usize>)> + '_ {
        self.blocks.iter().copied().zip(self.ranges.iter().cloned())
    }

    /// Writes `values` into `rows` ([`GlobalBlock::apply`] of every block).
    pub fn apply(&self, values: &[f64], rows: &mut [M::Row]) {
        for (b, r) in self.each() {
            b.apply(&values[r], rows);
        }
    }

    /// Whether every component of `step` is within its block's tolerance.
    pub fn within_tolerance(&self, step: &[f64]) -> bool {
        self.each().all(|(b, r)| {
            step[r]
                .iter()
                .enumerate()
                .all(|(k, d)| d.abs() <= b.tolerance(k))
        })
    }

    /// The step size `max_k |Δ_k| · scale_k` (radians of bearing).
    pub fn scaled_step(&self, step: &[f64]) -> f64 {
        let mut m = 0.0f64;
        for (b, r) in self.each() {
            for (k, d) in step[r].iter().enumerate() {
                m = m.max(d.abs() * b.scale(k));
            }
        }
        m
    }

    /// The smallest tolerance in radians of bearing, `min_k tolerance_k · scale_k`.
    pub fn scaled_tolerance(&self) -> f64 {
        let mut m = f64::INFINITY;
        for (b, r) in self.each() {
            for k in 0..r.len() {
                m = m.min(b.tolerance(k) * b.scale(k));
            }
        }
        m
    }

    /// The point-independent diagonal of the reduced matrix, given how many measurements
    /// of each sensor the nuisance blocks hold (`counts[i]`; counting them once, the
    /// solver's nested loop, costs a few instructions per measurement; an iterator handed to
    /// every block cost 1.9 % of the paper scenario's estimate).
    pub fn constant_diagonal(&self, counts: &[u32], rows: &[M::Row]) -> Vec<f64> {
        let mut v = vec![0.0; self.dim];
        for (b, r) in self.each() {
            b.constant_diagonal(counts, rows, &mut v[r]);
        }
        v
    }

    /// Whether any block has a prior.
    pub fn has_prior(&self, values: &[f64]) -> bool {
        let n = self.dim;
        let (mut g, mut h) = (vec![0.0; n], vec![0.0; n * n]);
        self.prior(values, &mut g, &mut h).is_some()
    }

    /// The priors at `values`: their terms added to `gradient` (length `dim`) and `hessian`
    /// (`dim × dim`, row-major), and their summed cost; `None` when no block has one.
    pub fn prior(&self, values: &[f64], gradient: &mut [f64], hessian: &mut [f64]) -> Option<f64> {
        let n = self.dim;
        let mut total = None;
        for (b, r) in self.each() {
            let d = r.len();
            let mut h = vec![0.0; d * d];
            let term = PriorTerm {
                gradient: &mut gradient[r.clone()],
                hessian: &mut h,
            };
            if let Some(c) = b.prior(&values[r.clone()], term) {
                *total.get_or_insert(0.0) += c;
                for a in 0..d {
                    for k in 0..d {
                        hessian[(r.start + a) * n + r.start + k] += h[a * d + k];
                    }
                }
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement_model::PlanarAzimuth;
    use crate::sensor::Sensor;

    fn sensors() -> Vec<Sensor> {
        ["A", "B"]
            .iter()
            .map(|&id| Sensor::from_degrees(id, 0.0, 0.0, 1.0, None))
            .collect()
    }

    /// Each block's step is judged against its own tolerance, in its own unit, and the
    /// layout puts the blocks end to end.
    #[test]
    fn each_block_has_its_own_tolerance() {
        let s = sensors();
        let biases = AzimuthBiases::new(&s, 1e-9);
        let clocks = ClockOffsets {
            names: vec!["time offset of B".into()],
            tolerance_s: 1e-3,
        };
        let g = Globals::<PlanarAzimuth>::new(vec![&biases, &clocks]);
        assert_eq!(g.dim(), 3);
        assert_eq!(g.names(), ["A", "B", "time offset of B"]);
        assert!(g.within_tolerance(&[1e-9, -1e-9, 1e-3]));
        assert!(!g.within_tolerance(&[1e-9, -2e-9, 0.0]));
        assert!(!g.within_tolerance(&[0.0, 0.0, 2e-3]));
        assert_eq!(g.scaled_step(&[1e-9, -3e-9, 2e-9]), 3e-9);
        assert_eq!(g.scaled_tolerance(), 1e-9);
        assert!(!g.has_prior(&[0.0; 3]));
    }

    /// The biases write their sines and cosines into the rows and give `V = diag(Σ w)`.
    #[test]
    fn biases_set_rows_and_their_diagonal() {
        let s = sensors();
        let biases = AzimuthBiases::new(&s, 1e-9);
        let g = Globals::<PlanarAzimuth>::new(vec![&biases]);
        let mut rows: Vec<_> = s.iter().map(|x| PlanarAzimuth.row(x)).collect();
        g.apply(&[0.5, -0.25], &mut rows);
        assert_eq!((rows[0].sb, rows[0].cb), 0.5f64.sin_cos());
        assert_eq!((rows[1].sb, rows[1].cb), (-0.25f64).sin_cos());
        let w = rows[0].w;
        let v = g.constant_diagonal(&[2, 1], &rows);
        assert_eq!(v, vec![w + w, w]);
    }

    /// A bias prior adds its quadratic term: cost, half gradient and half Hessian.
    #[test]
    fn bias_prior_terms() {
        let s = sensors();
        let mut biases = AzimuthBiases::new(&s, 1e-9);
        biases.prior = Some(BiasPrior {
            mean: vec![0.1, 0.0],
            weight: vec![4.0, 0.0],
        });
        let g = Globals::<PlanarAzimuth>::new(vec![&biases]);
        let (mut gr, mut h) = (vec![0.0; 2], vec![0.0; 4]);
        let c = g.prior(&[0.3, 1.0], &mut gr, &mut h).unwrap();
        assert!((c - 4.0 * 0.04).abs() < 1e-15);
        assert!((gr[0] + 4.0 * 0.2).abs() < 1e-15 && gr[1] == 0.0);
        assert_eq!(h, vec![4.0, 0.0, 0.0, 0.0]);
    }
}

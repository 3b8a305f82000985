//! What an estimate with a motion model reports beyond the biases.

use nalgebra::DMatrix;

use super::Motion;
#[cfg(doc)]
use super::MotionConfig;
#[cfg(doc)]
use crate::measurements::Measurements;

/// The smoothed state of one target at one of its times.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackPoint {
    /// The unit (target, time) in the input.
    pub unit: usize,
    /// Seconds on the measurements' time axis ([`Measurements::unit_time_s`]).
    pub time_s: f64,
    /// `(x, vx, y, vy)`.
    pub state: [f64; 4],
    /// Standard deviations of `(x, vx, y, vy)` (the biases' and offsets' uncertainty
    /// included).
    pub std: [f64; 4],
}

/// The covariance of the global unknowns of a motion estimate, cut into blocks of one
/// unit each: the biases `β` (radians, `n` in sensor order) and the clock offsets `δ`
/// (seconds, `m` in sensor order without the reference; `m = 0` without offsets).
///
/// ```text
/// Cov(β, δ) = [ bias_rad2              bias_offset_rad_s ]
///             [ bias_offset_rad_sᵀ     offset_s2         ]
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalCovariance {
    /// `Cov(β)`, radians² (`n×n`).
    pub bias_rad2: DMatrix<f64>,
    /// `Cov(δ)`, seconds² (`m×m`).
    pub offset_s2: DMatrix<f64>,
    /// `Cov(β, δ)`, radian·seconds (`n×m`).
    pub bias_offset_rad_s: DMatrix<f64>,
}

impl GlobalCovariance {
    /// The blocks of the joint covariance `joint` (`(n+m)×(n+m)`, the `n` biases first).
    pub fn from_joint(joint: &DMatrix<f64>, n: usize) -> Self {
        let m = joint.nrows() - n;
        GlobalCovariance {
            bias_rad2: joint.view((0, 0), (n, n)).into_owned(),
            offset_s2: joint.view((n, n), (m, m)).into_owned(),
            bias_offset_rad_s: joint.view((0, n), (n, m)).into_owned(),
        }
    }

    /// The joint covariance, the biases first (the inverse of [`GlobalCovariance::from_joint`]).
    pub fn joint(&self) -> DMatrix<f64> {
        let (n, m) = (self.bias_rad2.nrows(), self.offset_s2.nrows());
        DMatrix::from_fn(n + m, n + m, |a, b| match (a < n, b < n) {
            (true, true) => self.bias_rad2[(a, b)],
            (false, false) => self.offset_s2[(a - n, b - n)],
            (true, false) => self.bias_offset_rad_s[(a, b - n)],
            (false, true) => self.bias_offset_rad_s[(b, a - n)],
        })
    }
}

/// A score (Lagrange-multiplier) test of a parameter an estimate held at zero (math.md §11,
/// "Score tests"): with the score `g` and the parameter's efficient information `I`,
/// `T = g²/I` is χ²(1) when the zero is right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScoreTest {
    /// The score `g = ∂ℓ/∂θ` at `θ = 0` (half the cost's downhill slope).
    pub score: f64,
    /// The parameter's efficient information `I`, alone (every other left-out parameter
    /// at zero).
    pub information: f64,
    /// `T = g²/I`.
    pub statistic: f64,
    /// Its χ²(1) tail probability.
    pub p_value: f64,
    /// The size of what was left out: for a clock offset the Gauss–Newton step from zero
    /// of every offset at once (seconds); for a σ scale its maximum-likelihood log,
    /// `½ ln(χ²_i/ν_i)`.
    pub size: f64,
    /// The step's standard deviation `1/√I`.
    pub std: f64,
}

/// What an estimate with a motion model reports beyond the biases.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionDetails {
    /// The model of the targets that are not known.
    pub motion: Motion,
    /// Clock offsets per sensor, seconds (`Some(0)` for the reference; `None` when not
    /// estimated).
    pub time_offset_s: Vec<Option<f64>>,
    /// Their standard deviations (`Some(0)` for the reference).
    pub time_offset_std_s: Vec<Option<f64>>,
    /// The covariance of every global unknown, in blocks of one unit each (biases in
    /// radians, offsets in seconds).
    pub covariance: GlobalCovariance,
    /// Unknowns of the targets (4 per CV target, 4 per NCV time beyond the prior's
    /// equations: 4 per NCV target).
    pub target_parameters: usize,
    /// Targets used, and targets left out with too little data (fewer than two times or
    /// five rows).
    pub targets_used: usize,
    /// See [`MotionDetails::targets_used`].
    pub targets_dropped: usize,
    /// The smoothed tracks, when asked for ([`MotionConfig::tracks`]).
    pub tracks: Vec<TrackPoint>,
    /// Per measurement row (in the order of the measurements): its residual at the
    /// estimate, `wrap(z − β_i − h_i(p(t − δ_i)))`, radians; `NaN` for rows of targets left
    /// out (`ml/motion/residuals.rs`).
    pub residual_rad: Vec<f64>,
    /// Per measurement row: its leverage `h_j` at the estimate (math.md §11,
    /// "Leverages"), the share of its own bearing its fitted value follows; its normalised
    /// residual `r/σ` has variance `1 − h_j`. `NaN` for rows of targets left out; empty
    /// when not computed ([`MotionConfig::leverages`]).
    pub leverage: Vec<f64>,
    /// Per NCV target used: the first unit of each of its states (units closer in time
    /// than the merge window share a state, `nuisance/ncv.rs`); empty for the other targets.
    pub ncv_states: Vec<Vec<usize>>,
    /// The sensor whose clock is the reference of the offsets and their tests.
    pub time_reference: usize,
    /// Per sensor, the score test of its clock offset against the reference clock when
    /// offsets were not estimated, on timestamped data (`None` for the reference, and
    /// otherwise).
    pub clock_offset_tests: Vec<Option<ScoreTest>>,
    /// Per sensor, the score test of a scale of its σ (`None` without rows).
    pub sigma_scale_tests: Vec<Option<ScoreTest>>,
}

/// Per sensor (`n` of them, `sensor_of` every row's): its share of the residual degrees
/// of freedom from the rows' leverages (math.md §11, "Leverages"),
/// `ν_i = Σ_{j∈i} (1 − h_j)` over the rows with a finite leverage (those left out, of
/// targets left out or of sensors not estimated have none).
pub fn residual_dof(leverage: &[f64], sensor_of: &[u32], n: usize) -> Vec<f64> {
    let mut nu = vec![0.0; n];
    for (&h, &i) in leverage.iter().zip(sensor_of) {
        if h.is_finite() {
            nu[i as usize] += 1.0 - h;
        }
    }
    nu
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocks are the joint matrix's, each in its place, and `joint` puts them back.
    #[test]
    fn global_covariance_blocks_round_trip() {
        let joint = DMatrix::from_fn(5, 5, |a, b| (1 + a.min(b)) as f64 * 10.0 + a.max(b) as f64);
        let c = GlobalCovariance::from_joint(&joint, 3);
        assert_eq!(c.bias_rad2.shape(), (3, 3));
        assert_eq!(c.offset_s2.shape(), (2, 2));
        assert_eq!(c.bias_offset_rad_s.shape(), (3, 2));
        assert_eq!(c.bias_offset_rad_s[(2, 1)], joint[(2, 4)]);
        assert_eq!(c.offset_s2[(0, 1)], joint[(3, 4)]);
        assert_eq!(c.joint(), joint);
        let none = GlobalCovariance::from_joint(&joint.view((0, 0), (3, 3)).into_owned(), 3);
        assert_eq!(none.offset_s2.shape(), (0, 0));
        assert_eq!(none.joint(), joint.view((0, 0), (3, 3)).into_owned());
    }
}

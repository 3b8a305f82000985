//! Score (Lagrange-multiplier) tests of what an estimate with a motion model did not model
//! (math.md §11, "Score tests"): each sensor's clock offset, and each sensor's scale of σ.
//!
//! A score test asks whether one more parameter `θ`, held at 0 by the estimate, would move
//! it: with the score `g = ∂ℓ/∂θ` and the information `I` of `θ` given every unknown the
//! estimate has (the efficient information, the Schur complement of the others), the
//! statistic `T = g²/I` is χ²(1) when `θ = 0` is right, and `g/I` is one Gauss–Newton step
//! of `θ` from 0: the size of what was left out. It costs one pass over the rows at the
//! estimate, and no second estimate.
//!
//! * **Clock offset** `δ_o` of sensor `o` against the reference clock: a row taken at
//!   `t − δ_o` sees the target at `p(t) − δ_o v(t)`, so `∂h/∂δ_o = −H·v` (CV: the target's
//!   velocity; NCV: its state's; a known track: the known one). The track blocks eliminate
//!   the targets' unknowns as in the estimate with offsets (`nuisance/track.rs`, `ncv.rs`),
//!   which gives the information of `(β, δ)` reduced over the tracks; `I` is then the
//!   complement of `β` (with the bias prior, when there is one) for `δ_o` alone. The size
//!   reported is the joint step of every offset, `δ̂ = I_δδ·β⁻¹ g_δ` with its standard
//!   deviations: offsets left out together bias each one's own step.
//! * **σ scale** `σ_i → σ_i e^{λ_i}`: `∂ℓ/∂λ_i = Σ (r²/σ_i² − 1) = χ²_i − n_i`, information
//!   `2 n_i`, uncorrelated with the other unknowns (odd moments of the residuals vanish).
//!   The fit takes part of the rows' degrees of freedom. With CV and known tracks the fit
//!   takes `p` (the targets' and global unknowns); each sensor's share is taken in
//!   proportion to its rows, `ν_i = n_i (1 − p/N)`. With NCV the states take a share that
//!   depends on each time's information and the process noise (a sensor reporting alone
//!   at its times has most of its residual absorbed): proportional and relative shares both
//!   gave false alarms in most runs of `async_four`, so NCV's share is `ν_i = Σ_{j∈i} (1 −
//!   h_j)` from the rows' leverages (`leverage.rs`: `E[r²] = σ² (1 − h_j)`), which it always
//!   computes. The score is `χ²_i − ν_i` and `T = (χ²_i − ν_i)²/(2 ν_i)`; the size is
//!   `λ̂ = ½ ln(χ²_i/ν_i)`, the maximum-likelihood log scale: σ_i is about `e^{λ̂}` × the
//!   file's. `E[r²] = σ²(1 − h)` holds for NCV only when the process noise is the targets'
//!   own: a larger `q` than the targets need (straight targets with `q = 1`) makes every
//!   residual smaller, so with NCV the test is one-sided, a sensor noisier than its σ says
//!   (measured: a two-sided test fired on 65 of 300 right runs of `async_four` at `q = 1`).

// Matrix kernels read best with explicit indices (rows, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use crate::ml::motion::result::track_point;
use crate::motion::ScoreTest;
use crate::nuisance::block::{NuisanceBlocks, Sums};
use crate::nuisance::track::{NO_OFFSET, TrackState, Tracks, bearing};

/// The score test of a parameter with score `g` and efficient information `info`.
fn test(g: f64, info: f64) -> Option<ScoreTest> {
    (info.is_finite() && info > 0.0 && g.is_finite()).then(|| {
        let statistic = g * g / info;
        ScoreTest {
            score: g,
            information: info,
            statistic,
            p_value: crate::stats::chi_square_sf(statistic, 1.0),
            size: g / info,
            std: 1.0 / info.sqrt(),
        }
    })
}

/// The clock-offset score test of every sensor but the reference (`offset_of`: its offset
/// index, [`NO_OFFSET`] for the reference) at the estimate `states`, `beta` of `tracks`
/// (an estimate without offsets); `prior_weight`: the bias prior's `1/σ²` per sensor.
/// `None` for the reference, and where the data say nothing about an offset. Also returns
/// the joint information of the biases and every offset (biases first, then the offsets by
/// offset index) with that offset index, the covariance of an estimate at the offsets where
/// every score is zero (`ncv_clocks.rs`).
pub(crate) fn clock_offset_tests(
    tracks: &mut Tracks<'_>,
    states: &[TrackState],
    beta: &[f64],
    offset_of: Vec<u32>,
    prior_weight: Option<&[f64]>,
) -> (Vec<Option<ScoreTest>>, DMatrix<f64>, Vec<u32>) {
    let n = tracks.n;
    let m = offset_of.iter().filter(|&&o| o != NO_OFFSET).count();
    let saved = (
        std::mem::replace(&mut tracks.offset_of, offset_of),
        tracks.ng,
        tracks.newton,
    );
    tracks.ng = n + m;
    tracks.newton = false;
    let ng = tracks.ng;
    let rot: Vec<(f64, f64)> = beta.iter().map(|b| (b.cos(), b.sin())).collect();
    let mut sums = Sums::new(ng);
    let mut g = vec![0.0; ng];
    let mut v = vec![0.0; n];
    for st in states {
        let j = st.target as usize;
        let mut s = tracks.state(j, st.s.clone(), vec![0.0; m]);
        s.rot.clone_from(&rot);
        let mut work = tracks.work(std::slice::from_ref(&s));
        tracks.information(&s, &mut work, &mut sums);
        score_rows(tracks, &s, &mut g, &mut v);
    }
    let tracks_offset_of = tracks.offset_of.clone();
    (tracks.offset_of, tracks.ng, tracks.newton) = saved;
    let mut info = DMatrix::from_fn(ng, ng, |a, b| sums.s[a.min(b) * ng + a.max(b)]);
    for i in 0..n {
        info[(i, i)] += v[i] + prior_weight.map_or(0.0, |p| p[i]);
    }
    let Some(bias_inverse) = info.view((0, 0), (n, n)).into_owned().try_inverse() else {
        return (vec![None; n], info, tracks_offset_of);
    };
    // The offsets' efficient information given the biases, jointly: its diagonal tests
    // each offset alone, its inverse gives the joint step (every offset left out at once
    // biases each one's own step).
    let c = info.view((n, 0), (m, n));
    let eff = info.view((n, n), (m, m)) - c * &bias_inverse * c.transpose();
    let joint = eff.clone().try_inverse();
    let gd = nalgebra::DVector::from_column_slice(&g[n..]);
    let step = joint.as_ref().map(|j| j * &gd);
    let tests = (0..n)
        .map(|i| {
            let o = tracks_offset_of[i];
            if o == NO_OFFSET {
                return None;
            }
            let o = o as usize;
            let mut t = test(g[n + o], eff[(o, o)])?;
            if let (Some(j), Some(step)) = (&joint, &step)
                && j[(o, o)] > 0.0
            {
                (t.size, t.std) = (step[o], j[(o, o)].sqrt());
            }
            Some(t)
        })
        .collect();
    (tests, info, tracks_offset_of)
}

/// Adds, over the rows of target state `st`, `w r ∂h/∂δ` to the offsets' scores `g` and
/// the rows' weights to `v` (the biases' diagonal, which the solver adds to the blocks').
fn score_rows(tracks: &Tracks<'_>, st: &TrackState, g: &mut [f64], v: &mut [f64]) {
    let n = tracks.n;
    let tr = &tracks.targets[st.target as usize];
    for (k, unit) in tr.units.clone().enumerate() {
        // Position and velocity at the row's time (offsets at zero).
        let (p, vel) = track_point(tracks, st, k, unit, 0.0);
        for row in tracks.rows_of(unit) {
            let i = tracks.sensors[row] as usize;
            let si = tracks.stations[row] as usize;
            let w = tracks.table.w[si];
            v[i] += w;
            // An uncertain known position is a nuisance per unit: no offset column there.
            let (o, Some(vel)) = (tracks.offset_of[i], vel) else {
                continue;
            };
            if o == NO_OFFSET {
                continue;
            }
            let (r, hx, hy) =
                bearing::<false>(&tracks.table, si, tracks.trig[row], st.rot[i], p.x, p.y);
            g[n + o as usize] += w * r * -(hx * vel.x + hy * vel.y);
        }
    }
}

/// The σ-scale score test of every sensor from its rows' `χ²_i = Σ r²/σ_i²` and residual
/// degrees of freedom `ν_i = Σ (1 − h_j)` (module docs, `leverage.rs`); `None` for a
/// sensor without them. `one_sided`: only residuals larger than `ν_i` count against the
/// zero (NCV: a process noise larger than the targets' makes every residual smaller, which
/// says nothing about σ); `p_value` is then the upper tail of the score, `½ P(χ²(1) > T)`
/// when `χ²_i > ν_i` and `1 − ½ P(χ²(1) > T)` otherwise.
pub(crate) fn sigma_scale_tests(
    chi2: &[f64],
    nu: &[f64],
    one_sided: bool,
) -> Vec<Option<ScoreTest>> {
    chi2.iter()
        .zip(nu)
        .map(|(&c, &nu)| {
            let mut t = (nu > 0.0 && c > 0.0)
                .then(|| test(c - nu, 2.0 * nu))
                .flatten()?;
            if one_sided {
                let half = 0.5 * t.p_value;
                t.p_value = if c > nu { half } else { 1.0 - half };
            }
            t.size = 0.5 * (c / nu).ln();
            Some(t)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `T = g²/I`, `p` its χ²(1) tail, `size = g/I`, `std = 1/√I`.
    #[test]
    fn a_score_test_is_the_squared_step_over_its_variance() {
        let t = test(3.0, 4.0).unwrap();
        assert!((t.statistic - 2.25).abs() < 1e-15);
        assert!((t.size - 0.75).abs() < 1e-15 && (t.std - 0.5).abs() < 1e-15);
        // χ²(1) tail at 2.25: 2 (1 − Φ(1.5)) = 0.133614.
        assert!((t.p_value - 0.133614).abs() < 1e-6, "{}", t.p_value);
        assert!(test(1.0, 0.0).is_none());
    }

    /// The σ-scale test: `T = (χ² − ν)²/(2ν)`, `λ̂ = ½ ln(χ²/ν)`.
    #[test]
    fn sigma_scale_counts_each_sensors_share_of_the_fit() {
        let t = sigma_scale_tests(&[160.0, 90.0], &[90.0, 90.0], false);
        let nu = 90.0;
        let a = t[0].unwrap();
        assert!((a.statistic - (70.0f64).powi(2) / (2.0 * nu)).abs() < 1e-12);
        assert!((a.size - 0.5 * (160.0f64 / 90.0).ln()).abs() < 1e-15);
        assert!((t[1].unwrap().statistic).abs() < 1e-12);
        assert!(sigma_scale_tests(&[0.0], &[0.0], false)[0].is_none());
        // One-sided: half the tail above ν, the rest below.
        let up = sigma_scale_tests(&[160.0, 20.0], &[90.0, 90.0], true);
        assert!((up[0].unwrap().p_value - 0.5 * a.p_value).abs() < 1e-15);
        assert!(up[1].unwrap().p_value > 0.5);
    }
}

//! The residual of every measurement row at an estimate with a motion model (math.md
//! §11): `r = wrap(z − β_i − h_i(p_j(t − δ_i)))`, the row's bearing against the target's
//! position at the row's true time (stamped time `t` less the sensor's clock offset `δ_i`),
//! as the solver evaluates it. The diagnostics (outliers, per-sensor residuals,
//! `--registered`) read these instead of re-fitting a position per unit.

use crate::angle::wrap_pi;
use crate::measurements::Measurements;
use crate::ml::motion::result::track_point;
use crate::nuisance::track::{NO_OFFSET, TrackState, Tracks};

/// Per measurement row of `m` (in the order of the measurements): its residual at the
/// states `states` and the global unknowns `global` (biases, then offsets), radians;
/// `NaN` for rows of targets left out.
pub(crate) fn row_residuals(
    tracks: &Tracks<'_>,
    states: &[TrackState],
    global: &[f64],
    m: &Measurements,
) -> Vec<f64> {
    let n = tracks.n;
    let z = m.azimuths_rad();
    let mut out = vec![f64::NAN; m.len()];
    let delta = |i: usize| match tracks.offset_of[i] {
        NO_OFFSET => 0.0,
        o => global[n + o as usize],
    };
    for st in states {
        let tr = &tracks.targets[st.target as usize];
        for (k, unit) in tr.units.clone().enumerate() {
            for row in tracks.rows_of(unit) {
                let i = tracks.sensors[row] as usize;
                let (p, _) = track_point(tracks, st, k, unit, delta(i));
                let si = tracks.stations[row] as usize;
                out[row] = wrap_pi(z[row] - global[i] - tracks.table.azimuth(si, p.x, p.y));
            }
        }
    }
    out
}

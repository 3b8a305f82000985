//! The residual of every measurement row at an estimate with a motion model (math.md
//! §11): `r = wrap(z − β_i − h_i(p_j(t − δ_i)))`, the row's bearing against the target's
//! position at the row's true time (stamped time `t` less the sensor's clock offset `δ_i`),
//! as the solver evaluates it. The diagnostics (outliers, per-sensor residuals,
//! `--registered`) read these instead of re-fitting a position per unit.

use crate::angle::wrap_pi;
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::ml::motion::result::ncv_state_of;
use crate::nuisance::track::{NO_OFFSET, TrackKind, TrackState, Tracks};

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
            let t = tracks.times[unit];
            for row in tracks.rows_of(unit) {
                let i = tracks.sensors[row] as usize;
                let d = delta(i);
                let p = match tr.kind {
                    TrackKind::Cv => {
                        let s = st.s[0];
                        let tau = t - d - tr.t0;
                        Point::new(s[0] + s[1] * tau, s[2] + s[3] * tau)
                    }
                    TrackKind::Ncv { .. } => {
                        let (sk, tau) = ncv_state_of(tr, &tracks.times, &st.s, unit);
                        Point::new(sk[0] + tau * sk[1], sk[2] + tau * sk[3])
                    }
                    TrackKind::Known => {
                        let kn = tracks.known[unit];
                        Point::new(kn[0] - d * kn[2], kn[1] - d * kn[3])
                    }
                    TrackKind::KnownStd => Point::new(st.s[k][0], st.s[k][2]),
                };
                let si = tracks.stations[row] as usize;
                out[row] = wrap_pi(z[row] - global[i] - tracks.table.azimuth(si, p.x, p.y));
            }
        }
    }
    out
}

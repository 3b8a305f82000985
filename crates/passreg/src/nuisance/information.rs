//! The reduced information of the global unknowns at the truth, for the bound of a motion
//! model (math.md §11, "The bound"): the same track blocks as the estimate, at states fitted
//! to the true positions.

// Matrix kernels read best with explicit indices (rows, columns, sensors).
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use crate::error::Result;
use crate::geometry::Point;
use crate::measurements::Measurements;
use crate::motion::MotionConfig;
use crate::nuisance::build::{build_tracks, offsets_of};
use crate::nuisance::mat4::V4;
use crate::nuisance::track::TrackKind;
use crate::sensor::Sensor;

/// The reduced information of every global unknown at the true positions `positions` (one
/// per unit of `m`), for the bound (math.md §11): CV states are the least-squares
/// constant-velocity fit of each target's positions, NCV states the positions themselves
/// (velocities do not enter the information). Returns the information, the offset index of
/// every sensor and the number of units used.
pub(crate) fn information_at_truth(
    sensors: &[Sensor],
    m: &Measurements,
    positions: &[Point],
    cfg: &MotionConfig,
) -> Result<(DMatrix<f64>, Vec<u32>, usize)> {
    let offset_of = offsets_of(cfg, sensors)?;
    let (mut tracks, _) = build_tracks(cfg, sensors, m, offset_of.clone())?;
    let (n, ng) = (tracks.n, tracks.ng);
    let mut sums = crate::nuisance::block::Sums::new(ng);
    let mut v = vec![0.0; n];
    let mut units = 0;
    for j in 0..tracks.targets.len() {
        let tr = tracks.targets[j].clone();
        units += tr.units.len();
        let s: Vec<V4> = match tr.kind {
            TrackKind::Known => Vec::new(),
            TrackKind::KnownStd => tr
                .units
                .clone()
                .map(|u| [positions[u].x, 0.0, positions[u].y, 0.0])
                .collect(),
            TrackKind::Ncv { q } => {
                crate::nuisance::ncv::merge_ncv_states(&mut tracks, j, q, &|u| positions[u]);
                let tr = &tracks.targets[j];
                (0..tr.n_states())
                    .map(|k| {
                        let r = tr.state_units(k);
                        let p = positions[r.start];
                        // The velocity by central differences of the target's units
                        // around the state (one-sided at the ends): it enters through the
                        // rows of a merged state and the clock offsets' columns.
                        let (a, b) = (
                            r.start.saturating_sub(1).max(tr.units.start),
                            r.start
                                .max(r.end - 1)
                                .max(r.start + 1)
                                .min(tr.units.end - 1),
                        );
                        let d = tracks.times[b] - tracks.times[a];
                        let (vx, vy) = if b > a && d > 0.0 {
                            (
                                (positions[b].x - positions[a].x) / d,
                                (positions[b].y - positions[a].y) / d,
                            )
                        } else {
                            (0.0, 0.0)
                        };
                        [p.x, vx, p.y, vy]
                    })
                    .collect()
            }
            TrackKind::Cv => {
                // Least squares of x = x0 + vx τ (and y) over the target's times.
                let k = tr.units.len() as f64;
                let (mut st, mut stt, mut sx, mut sxt, mut sy, mut syt) =
                    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for u in tr.units.clone() {
                    let tau = tracks.times[u] - tr.t0;
                    st += tau;
                    stt += tau * tau;
                    sx += positions[u].x;
                    sxt += positions[u].x * tau;
                    sy += positions[u].y;
                    syt += positions[u].y * tau;
                }
                let det = k * stt - st * st;
                let vx = (k * sxt - st * sx) / det;
                let vy = (k * syt - st * sy) / det;
                vec![[(sx - vx * st) / k, vx, (sy - vy * st) / k, vy]]
            }
        };
        let st = tracks.state(j, s, vec![0.0; ng - n]);
        for &i in crate::nuisance::block::NuisanceBlocks::sensors(&tracks, &st) {
            v[i as usize] += tracks.table.w[i as usize];
        }
        let mut work =
            crate::nuisance::block::NuisanceBlocks::work(&tracks, std::slice::from_ref(&st));
        crate::nuisance::block::NuisanceBlocks::information(&tracks, &st, &mut work, &mut sums);
    }
    let s = &sums.s;
    let mut info = DMatrix::from_fn(ng, ng, |a, b| s[a.min(b) * ng + a.max(b)]);
    for i in 0..n {
        info[(i, i)] += v[i];
    }
    Ok((info, offset_of, units))
}

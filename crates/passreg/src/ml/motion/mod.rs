//! Exact ML with a motion model (math.md §11): each target's track a nuisance block, the
//! clock offsets a global block.
//!
//! | file | what |
//! |---|---|
//! | `build.rs` | the track blocks from the measurements: known tracks interpolated, targets with too little data left out, the clock-offset index |
//! | `estimate.rs` | the estimate with a motion model: starts, the solver and its restarts, the covariance |
//! | `result.rs` | the estimate's result from the solution: offsets, positions, [`MotionDetails`](crate::motion::MotionDetails) |
//! | `information.rs` | the information at the truth, for the bound with a motion model |
//! | `track.rs`, `ncv.rs`, `known.rs`, `mat4.rs` | a target's track as a nuisance block: CV, known, NCV (O(T) elimination), uncertain known positions, 4×4 kernels |
//! | `residuals.rs` | every row's residual at a motion estimate (for the diagnostics) |
//! | `start.rs`, `tracks.rs` | the start of the tracks, the smoothed tracks with their stds |

pub(super) mod build;
pub(super) mod estimate;
pub(super) mod information;
pub(super) mod known;
pub(super) mod mat4;
pub(super) mod ncv;
pub(super) mod residuals;
pub(super) mod result;
pub(super) mod start;
pub(super) mod track;
pub(super) mod tracks;

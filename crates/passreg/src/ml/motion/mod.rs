//! Exact ML with a motion model (math.md §11): each target's track a nuisance block (the
//! blocks, their building and the information at the truth are [`crate::nuisance`]'s), the
//! clock offsets a global block.
//!
//! | file | what |
//! |---|---|
//! | `estimate.rs` | the estimate with a motion model: starts, the solver and its restarts, the covariance |
//! | `result.rs` | the estimate's result from the solution: offsets, positions, [`MotionDetails`](crate::motion::MotionDetails) |
//! | `leverage.rs` | every row's leverage at a motion estimate (its share of the fit; the σ-scale test and noise estimate) |
//! | `ncv_clocks.rs` | NCV with clock offsets: the fixed point of the offsets over NCV estimates of the re-timed rows |
//! | `residuals.rs` | every row's residual at a motion estimate (for the diagnostics) |
//! | `score.rs` | the score tests of a clock offset and a σ scale per sensor at the estimate |
//! | `start.rs`, `tracks.rs` | the start of the tracks, the smoothed tracks with their stds |

pub(super) mod estimate;
pub(super) mod leverage;
pub(super) mod ncv_clocks;
pub(super) mod residuals;
pub(super) mod result;
pub(super) mod score;
pub(super) mod start;
pub(super) mod tracks;

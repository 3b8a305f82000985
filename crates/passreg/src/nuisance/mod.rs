//! The nuisance unknowns of the likelihood as blocks (math.md §6 and §11): what the exact-ML
//! solver, and the bound at the truth, need of a kind of nuisance unknown, and the motion
//! models' track blocks. They sit below the estimators, so the bound with a motion model
//! forms its information with the same blocks as exact ML its covariance, without
//! importing an estimator.
//!
//! | file | what |
//! |---|---|
//! | `block.rs` | the `NuisanceBlocks` trait: the sums, trial steps and information of one kind of nuisance unknown |
//! | `track.rs`, `ncv.rs`, `known.rs`, `mat4.rs` | a target's track as a nuisance block: CV, NCV (O(T) elimination), known and uncertain known positions, 4×4 kernels |
//! | `build.rs` | the track blocks from the measurements: known tracks interpolated, targets with too little data left out, the clock-offset index |
//! | `information.rs` | the information of every global unknown at the truth (the bound with a motion model) |

pub(crate) mod block;
pub(crate) mod build;
pub(crate) mod information;
pub(crate) mod known;
pub(crate) mod mat4;
pub(crate) mod ncv;
pub(crate) mod track;

//! The per-unit position blocks of exact ML without a motion model: each unit (target,
//! scan) a 2-D position eliminated by its 2×2 Schur complement.
//!
//! | file | what |
//! |---|---|
//! | `position.rs` | the per-unit position block and its kernels (fixed-size for 3–5 measurements, one code) |
//! | `start.rs` | start positions and the two-stage decision |
//! | `projection.rs` | variable projection of units near a sensor, and their polish after convergence |

pub(super) mod position;
pub(super) mod projection;
pub(super) mod start;

//! Fused multiply–add in exact ML: the run-time detection of the instruction (the
//! dispatch is `evaluate::run_fused`); `mul_add` itself is the measurement models'
//! ([`crate::measurement_model::fma`]).

pub(super) use crate::measurement_model::fma::cpu_has_fma;

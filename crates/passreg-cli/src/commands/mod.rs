//! One module per command.

pub mod crlb;
pub mod estimate;
pub mod montecarlo;
pub mod reproduce;
pub mod simulate;

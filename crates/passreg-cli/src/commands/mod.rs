//! One module per command.

pub mod completions;
pub mod crlb;
pub mod estimate;
pub mod import;
pub mod map;
pub mod montecarlo;
pub mod plot;
pub mod reproduce;
pub mod simulate;

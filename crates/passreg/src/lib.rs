//! # passreg: registration of passive bearing-only sensors
//!
//! passreg estimates the constant azimuth biases `β` of passive sensors from their bearing
//! measurements of common targets, so that the tracks of a multi-sensor system line up.
//!
//! The measurement model (math.md §2) is
//!
//! ```text
//! z_i(k) = atan2(x(k) − s_x,i, y(k) − s_y,i) + β_i + w_i(k),   w_i(k) ~ N(0, σ_i²)
//! ```
//!
//! with azimuths clockwise from north. Angles are **radians** everywhere inside the library
//! (names end in `_rad`) and degrees only at the edges (files, flags, reports: `_deg`).
//!
//! Three estimators share the [`Estimator`] trait: exact maximum likelihood, the MLR of
//! Okello and Ristic, and the modified MLR of Qi, Jing and Hu that survives the blind spot.
//!
//! # Example
//!
//! Simulate the paper's scenario, estimate the biases by exact maximum likelihood and
//! compare them with the truth:
//!
//! ```
//! use passreg::ml::MlConfig;
//! use passreg::scenario::load_scenario;
//! use passreg::simulation::{run_rng, simulate};
//! use passreg::{Config, Estimator};
//!
//! # fn main() -> passreg::Result<()> {
//! let scenario = load_scenario("paper")?;
//! let simulated = simulate(&scenario, &mut run_rng(1, 0)); // seed 1, run 0
//! let ml = MlConfig::default().check()?;
//! let estimate = ml.estimate(&simulated.sensors, &simulated.measurements)?;
//! assert!(estimate.converged());
//! let std = estimate.std_rad();
//! for (i, sensor) in simulated.sensors.iter().enumerate() {
//!     let (bias, truth) = (estimate.bias_rad[i].to_degrees(), sensor.bias_rad.unwrap().to_degrees());
//!     println!("{}: {bias:+.3}° ± {:.3}° (true {truth:+.3}°)", sensor.id, std[i].to_degrees());
//!     assert!((bias - truth).abs() < 5.0 * std[i].to_degrees()); // within five standard deviations
//! }
//! # Ok(())
//! # }
//! ```
// `unsafe` is denied everywhere but in `ml`'s two calls of its kernels compiled for fused
// multiply–add, made only after run-time detection of the instruction (see `measurement_model::fma`).
#![deny(unsafe_code)]
#![warn(missing_docs)]
#![warn(unnameable_types)]

pub mod angle;
pub mod at_sensor;
pub mod beacon;
pub mod bound;
pub(crate) mod config;
pub mod convention;
pub(crate) mod coverage;
pub mod diagnostics;
pub mod error;
pub mod estimator;
pub mod fit;
pub mod geodesy;
pub mod geometry;
pub(crate) mod information;
pub mod io;
pub mod magnetic;
pub mod map;
pub mod measurement_model;
pub mod measurements;
pub mod ml;
pub mod mlr;
pub mod montecarlo;
pub mod motion;
pub(crate) mod nuisance;
pub(crate) mod observability;
pub mod platform;
mod registry;
pub mod report;
pub mod request;
pub mod robust;
pub mod scenario;
pub mod sensor;
pub mod settings;
pub mod simulation;
pub(crate) mod stats;
pub(crate) mod subset;
pub mod time;
pub mod trajectory;
pub mod warning;

pub use config::Config;
pub use error::{Error, Result};
pub use estimator::{
    Capabilities, Downweighted, Estimate, Estimator, Method, MethodDescription, MethodDetails,
    Termination,
};
pub use geometry::Point;
pub use measurements::{Measurements, Record, Unit, UnitAt, UnitKey};
pub use sensor::Sensor;
pub use trajectory::{Trajectory, TrajectoryPoint};
pub use warning::{Warning, WarningCode};

// The Rust examples of the README and the guide, compiled and run as doc tests (the
// command-line examples are run by `crates/passreg-cli/tests/docs.rs`).
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeExamples;
#[cfg(doctest)]
#[doc = include_str!("../../../docs/guide.md")]
struct GuideExamples;

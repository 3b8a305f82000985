//! Passive sensors: position, azimuth noise and (for simulation) the true bias.

use crate::error::{Error, Result};
use crate::geometry::Point;

/// One passive, bearing-only sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Non-empty, unique identifier (the `id` column).
    pub id: String,
    /// Position, in the scene's length unit.
    pub position: Point,
    /// Azimuth noise standard deviation σ, **radians**, > 0.
    pub sigma_rad: f64,
    /// The true bias β in **radians**, when known (simulation, error reports).
    pub bias_rad: Option<f64>,
}

impl Sensor {
    /// A sensor from degrees at the edge: `sigma_deg` and `bias_deg` are converted to radians.
    pub fn from_degrees(
        id: impl Into<String>,
        x: f64,
        y: f64,
        sigma_deg: f64,
        bias_deg: Option<f64>,
    ) -> Self {
        Sensor {
            id: id.into(),
            position: Point::new(x, y),
            sigma_rad: sigma_deg.to_radians(),
            bias_rad: bias_deg.map(f64::to_radians),
        }
    }
}

/// Checks a list of sensors once, before any work: unique non-empty ids, finite
/// positions, finite σ > 0 and finite biases. `source` names the input in messages.
pub fn validate_sensors(sensors: &[Sensor], source: &str) -> Result<()> {
    let mut seen = std::collections::HashMap::new();
    for (i, s) in sensors.iter().enumerate() {
        let at = format!("{source} sensor {}", i + 1);
        if s.id.trim().is_empty() {
            return Err(Error::input(&at, None, Some("id"), "is empty"));
        }
        if let Some(j) = seen.insert(s.id.as_str(), i) {
            return Err(Error::input(
                &at,
                None,
                Some("id"),
                format!("\"{}\" repeats sensor {}", s.id, j + 1),
            ));
        }
        if !(s.position.x.is_finite() && s.position.y.is_finite()) {
            return Err(Error::input(&at, None, Some("x/y"), "is not finite"));
        }
        if !(s.sigma_rad.is_finite() && s.sigma_rad > 0.0) {
            return Err(Error::input(
                &at,
                None,
                Some("sigma_deg"),
                "must be a finite number > 0",
            ));
        }
        if let Some(b) = s.bias_rad
            && !b.is_finite()
        {
            return Err(Error::input(&at, None, Some("bias_deg"), "is not finite"));
        }
    }
    Ok(())
}

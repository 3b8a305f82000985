//! Warnings: what a result carries that a user must know to trust it.
//!
//! A [`Warning`] is a stable [`WarningCode`] (lower snake case, e.g. `chi2_high`) and a
//! message in words. Programs match the code; people read the message, which may be
//! reworded between versions. Every code, what it means and what to do about it is listed
//! in `docs/warnings.md` (a test keeps that table equal to [`WarningCode::ALL`]).
//!
//! Reports keep the messages where they always were (`diagnostics.warnings`, a list of
//! strings) and add the codes beside them, in the same order (`diagnostics.warning_codes`):
//! see [`messages_and_codes`].
//!
//! ```
//! use passreg::warning::{Warning, WarningCode};
//!
//! let w = Warning::new(WarningCode::Chi2High, "the residuals are larger than the noise explains");
//! assert_eq!(w.code().as_str(), "chi2_high");
//! assert_eq!(w.to_string(), "the residuals are larger than the noise explains");
//! ```

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Declares [`WarningCode`] from one table: variant, code, meaning, what to do.
macro_rules! warning_codes {
    ($( $variant:ident = $code:literal { meaning: $meaning:literal, action: $action:literal } )*) => {
        /// The stable code of a [`Warning`]: what kind of warning it is, whatever its
        /// message says. Its text ([`WarningCode::as_str`]) is lower snake case and never
        /// changes; new codes may be added.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum WarningCode {
            $(
                #[doc = $meaning]
                $variant,
            )*
        }

        impl WarningCode {
            /// Every code, in the order of the table in `docs/warnings.md`.
            pub const ALL: &'static [WarningCode] = &[$(WarningCode::$variant),*];

            /// The code as text, lower snake case (`chi2_high`): what the reports'
            /// `warning_codes` hold.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(WarningCode::$variant => $code,)*
                }
            }

            /// What a warning of this code means, in one sentence.
            pub const fn meaning(self) -> &'static str {
                match self {
                    $(WarningCode::$variant => $meaning,)*
                }
            }

            /// What to do about a warning of this code.
            pub const fn action(self) -> &'static str {
                match self {
                    $(WarningCode::$variant => $action,)*
                }
            }
        }
    };
}

warning_codes! {
    NotConverged = "not_converged" {
        meaning: "The estimator stopped before its stopping rule was met (the iteration limit, or no step that lowers the cost); the estimate is reported as it stands. In a Monte Carlo summary: some runs' estimates did not converge.",
        action: "Raise the iteration limit (`--max-iterations`); if it still does not converge, the geometry or the data are at fault: see the other warnings."
    }
    SensorWithoutData = "sensor_without_data" {
        meaning: "A listed sensor has no usable measurement (none in a unit seen by three or more sensors; with a motion model or known tracks, none of a target the estimate uses that is known or that another sensor also sees): it is left out and its bias is not estimated (`null` in the report).",
        action: "Check the sensor's id in the measurement file and that its targets are seen by two other sensors at the same scans or times (with a motion model: by one other sensor, or known; the warning says what each sensor lacks); `--strict` makes this an error."
    }
    Chi2High = "chi2_high" {
        meaning: "The residuals are larger than the noise in the sensor file explains: the χ² test of the fit rejects the model (p below 10⁻³).",
        action: "Look for outliers (`--robust`), a wrong `sigma_deg` (`--estimate-sigma` estimates it), a moving sensor, a manoeuvring target (with a motion model: `ncv` or a larger process noise) or clock offsets."
    }
    PoorGeometry = "poor_geometry" {
        meaning: "The geometry barely determines the biases: the scaled condition number of their information is beyond 10⁸ (or infinite); the standard deviations and the biases (or the bound) may be far off.",
        action: "Add targets in other directions, or sensors spread wider; with few sensors, a target track that crosses between them."
    }
    LargeStd = "large_std" {
        meaning: "The data barely determine the biases: the standard deviation of some sensor's bias is beyond 10°; the estimate says little about the biases.",
        action: "More data or a better geometry (more targets, crossing bearings); compare with the bound (`passreg crlb`)."
    }
    NearSensor = "near_sensor" {
        meaning: "Units (or track positions) lie very near a sensor that reports them, where the bearing of a target is undefined.",
        action: "Check whether the target is the sensor's own platform; leave such measurements out."
    }
    BearingsAtSensor = "bearings_at_sensor" {
        meaning: "The fit put units at a sensor that reports them (within 10⁻³ of the largest distance between sensors), where a bearing is undefined and fits any value: those bearings are left out (listed with the measurements dropped) and the estimate is made without them.",
        action: "Nothing is needed for the estimate; if targets really pass that close to a sensor (its own platform?), leave those measurements out of the file."
    }
    SeveralSolutions = "several_solutions" {
        meaning: "The global search found another set of biases that explains the data nearly as well (a cost less than 9 χ² units higher): the geometry barely determines the biases.",
        action: "Do not trust the biases until more data settle it: more targets, or sensors spread wider."
    }
    PoorlyDetermined = "poorly_determined" {
        meaning: "The global search found no other solution, but the biases are poorly determined (scaled condition number beyond 100) and the cost profile along their least determined combination comes back within 9 χ² units of the minimum beyond 5 standard deviations, or falls again outwards (a flat valley or another basin), or the condition number is beyond 3·10⁴: another optimum may exist.",
        action: "More targets, or sensors spread wider, would settle it; compare the standard deviations with the bound."
    }
    UnresolvedUnits = "unresolved_units" {
        meaning: "Some units have no resolved position: their bearing lines are nearly parallel and the estimate puts them far outside the sensor field; the fit may have other optima.",
        action: "Check those units' measurements (nearly parallel bearings carry almost no information); consider leaving them out."
    }
    TargetsLeftOut = "targets_left_out" {
        meaning: "With a motion model, some targets are left out: too little data for the model (at least two times and five rows each) or bearings that do not determine the track.",
        action: "Give those targets more scans or times, or estimate without a motion model."
    }
    TruthAtSensor = "truth_at_sensor" {
        meaning: "For the bound (or a simulation: no bearing is written), (scan, sensor) pairs are left out because the true position is at the sensor, where its bearing is undefined.",
        action: "Check the trajectory: a target at a sensor's position is usually the sensor's own platform."
    }
    RunsFailed = "runs_failed" {
        meaning: "In a Monte Carlo experiment, some runs of a method gave no estimate; the message gives the first reason.",
        action: "Read the reason; the summary is over the runs that succeeded, which may bias it."
    }
    LooksLikeRadians = "looks_like_radians" {
        meaning: "Every `|azimuth_deg|` (or `|relative_bearing_deg|` and `|heading_deg|`) of a measurement file of at least 20 rows is within 2π: the azimuths look like radians read as degrees.",
        action: "If they are radians, say so (`--angle-unit rad`, Python `angle_unit=\"rad\"`); `sigma_deg` stays degrees."
    }
    Chi2Low = "chi2_low" {
        meaning: "The residuals are far smaller than the noise in the sensor file explains: the χ² p-value is above 0.999 (0.1 % of right fits by construction); a fit that is exact but for rounding (χ²/dof below 1e-4, residuals under 1 % of σ: noise-free, simulated data) is not flagged.",
        action: "Check `sigma_deg` (too large?) and the unit of the azimuths (radians read as degrees shrink every residual: `--angle-unit rad`). With `--motion ncv` the χ² holds the prior's terms, which a process noise larger than the targets need leaves small too: the message then names `--process-noise` (targets that fly straight: `--motion cv`)."
    }
    OtherBearingConvention = "other_bearing_convention" {
        meaning: "The fit is rejected (χ² p below 10⁻³) but the same estimate on the azimuths read in the other bearing convention (counter-clockwise from east instead of clockwise from north, or the reverse) fits.",
        action: "Give the file's convention (`--bearing-convention ccw-east`, Python `bearing_convention=\"ccw-east\"`); the reported biases are then clockwise from north."
    }
    UnusedPositionColumn = "unused_position_column" {
        meaning: "A sensor or measurement file has a column that looks like a position or a heading (`sensor_*` other than the per-row positions `sensor_x`, `sensor_y`, `sensor_lat`, `sensor_lon`, `sensor_alt_m`, which are read; `heading*`; `lat`/`lon` in a measurement file) that the command does not read: the data may mean more than is estimated.",
        action: "Give the positions where they are read (the sensor file's `x`, `y` or `lat`, `lon`), or leave the column out; `--verbose` names every column not used."
    }
    BeaconMisfit = "beacon_misfit" {
        meaning: "The bearings of a beacon do not fit its known position at the estimated biases: their χ² p-value is below 10⁻³ (0.1 % of right beacons by construction).",
        action: "Check the beacon's position (and `std_m`), and that its bearings are all of that transmitter; the report's `beacons` gives each sensor's mean residual on it."
    }
    BeaconCorrelation = "beacon_correlation" {
        meaning: "A beacon whose position is uncertain (`std_m`) is seen by several sensors, and its one position error correlates their bias observations by more than 0.2, which the estimate leaves out: the biases' standard deviations may be off by about 10 % or more.",
        action: "Give the beacon's position more precisely, or read the standard deviations as approximate."
    }
    BeaconUnseen = "beacon_unseen" {
        meaning: "A beacon of `--beacons` has no bearings in the measurements (no row names it as its `target`).",
        action: "Check the beacon's id against the measurements' `target` column."
    }
    ClockOffset = "clock_offset" {
        meaning: "With a motion model on timestamped data: the score test of a sensor's clock offset against the reference clock is significant (p below 10⁻³): its bearings fit the tracks better a few seconds earlier or later. The message gives the sensor, the size and the flag.",
        action: "Estimate the offsets (`--estimate-time-offsets` with `--motion cv` or `ncv`, or with known tracks), or correct the sensor's time stamps."
    }
    SigmaScale = "sigma_scale" {
        meaning: "With a motion model: the score test of a scale of one sensor's `sigma_deg` is significant (p below 10⁻³): its residuals are larger (or smaller) than its σ explains, by the factor the message gives.",
        action: "Check that sensor's `sigma_deg`, its outliers and its time stamps; correct `sigma_deg` by the factor given when the sensor is noisier than stated."
    }
    BiasesNotDetermined = "biases_not_determined" {
        meaning: "For `map`: the trajectory alone does not determine the sensors' biases (its bias information is singular), so the placement layer has no reference to improve on.",
        action: "Read the placement layer as where one more sensor makes the biases determined; or give a trajectory that crosses between the sensors."
    }
    OptionNotApplicable = "option_not_applicable" {
        meaning: "An option was given that does not apply to the method, the motion model or the data; it is ignored.",
        action: "Leave the option out, or choose the method, motion model or data it applies to."
    }
    Unclassified = "unclassified" {
        meaning: "A warning read from a report written before warnings had codes.",
        action: "Read its message."
    }
}

impl fmt::Display for WarningCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The text of a code that is not one of [`WarningCode::ALL`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownWarningCode(pub String);

impl fmt::Display for UnknownWarningCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown warning code \"{}\"", self.0)
    }
}

impl std::error::Error for UnknownWarningCode {}

impl FromStr for WarningCode {
    type Err = UnknownWarningCode;

    /// The code of its text ([`WarningCode::as_str`]).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        WarningCode::ALL
            .iter()
            .copied()
            .find(|c| c.as_str() == s)
            .ok_or_else(|| UnknownWarningCode(s.to_string()))
    }
}

impl Serialize for WarningCode {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for WarningCode {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// A warning: its stable code and its message. `Display` prints the message.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Warning {
    code: WarningCode,
    message: String,
}

impl Warning {
    /// A warning of `code` saying `message`.
    pub fn new(code: WarningCode, message: impl Into<String>) -> Self {
        Warning {
            code,
            message: message.into(),
        }
    }

    /// Its code.
    pub fn code(&self) -> WarningCode {
        self.code
    }

    /// Its message, in words (may be reworded between versions; match the code).
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// The codes of `warnings`, in order.
pub fn codes(warnings: &[Warning]) -> Vec<WarningCode> {
    warnings.iter().map(Warning::code).collect()
}

/// The messages of `warnings`, in order.
pub fn messages(warnings: &[Warning]) -> Vec<&str> {
    warnings.iter().map(Warning::message).collect()
}

/// Serde of a `Vec<Warning>` as two fields of the enclosing struct: `warnings` (the
/// messages) and `warning_codes` (the codes, in the same order). Use it on a flattened
/// field:
///
/// ```
/// # use passreg::warning::{Warning, WarningCode};
/// #[derive(serde::Serialize, serde::Deserialize)]
/// struct Report {
///     #[serde(flatten, with = "passreg::warning::messages_and_codes")]
///     warnings: Vec<Warning>,
/// }
/// let r = Report { warnings: vec![Warning::new(WarningCode::LargeStd, "σ is large")] };
/// assert_eq!(
///     serde_json::to_string(&r).unwrap(),
///     r#"{"warnings":["σ is large"],"warning_codes":["large_std"]}"#
/// );
/// ```
///
/// Reading, `warning_codes` may be absent (a report written before warnings had codes):
/// every warning is then [`WarningCode::Unclassified`]. Lists of different lengths are an
/// error.
pub mod messages_and_codes {
    use super::{Warning, WarningCode};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize)]
    struct Out<'a> {
        warnings: Vec<&'a str>,
        warning_codes: Vec<WarningCode>,
    }

    #[derive(Deserialize)]
    struct In {
        warnings: Vec<String>,
        #[serde(default)]
        warning_codes: Option<Vec<WarningCode>>,
    }

    /// Writes `warnings` and `warning_codes`.
    pub fn serialize<S: Serializer>(w: &[Warning], serializer: S) -> Result<S::Ok, S::Error> {
        Out {
            warnings: super::messages(w),
            warning_codes: super::codes(w),
        }
        .serialize(serializer)
    }

    /// Reads `warnings` and, when present, `warning_codes`.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Vec<Warning>, D::Error> {
        let In {
            warnings,
            warning_codes,
        } = In::deserialize(deserializer)?;
        let codes =
            warning_codes.unwrap_or_else(|| vec![WarningCode::Unclassified; warnings.len()]);
        if codes.len() != warnings.len() {
            return Err(serde::de::Error::custom(format!(
                "{} warnings but {} warning_codes",
                warnings.len(),
                codes.len()
            )));
        }
        Ok(codes
            .into_iter()
            .zip(warnings)
            .map(|(c, m)| Warning::new(c, m))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_lower_snake_case_unique_and_round_trip() {
        let mut seen = std::collections::HashSet::new();
        for &c in WarningCode::ALL {
            let s = c.as_str();
            assert!(
                !s.is_empty()
                    && s.starts_with(|ch: char| ch.is_ascii_lowercase())
                    && s.chars()
                        .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_')
                    && !s.contains("__")
                    && !s.ends_with('_'),
                "{s} is not lower snake case"
            );
            assert!(seen.insert(s), "{s} twice");
            assert_eq!(s.parse::<WarningCode>(), Ok(c));
            assert_eq!(serde_json::to_string(&c).unwrap(), format!("\"{s}\""));
            assert!(!c.meaning().is_empty() && !c.action().is_empty());
        }
        assert!("chi2_higher".parse::<WarningCode>().is_err());
    }

    #[test]
    fn split_serde_round_trips_and_reads_reports_without_codes() {
        #[derive(Serialize, Deserialize, Debug, PartialEq)]
        struct R {
            a: u8,
            #[serde(flatten, with = "messages_and_codes")]
            w: Vec<Warning>,
        }
        let r = R {
            a: 1,
            w: vec![
                Warning::new(WarningCode::Chi2High, "x"),
                Warning::new(WarningCode::NotConverged, "y"),
            ],
        };
        let text = serde_json::to_string(&r).unwrap();
        assert_eq!(
            text,
            r#"{"a":1,"warnings":["x","y"],"warning_codes":["chi2_high","not_converged"]}"#
        );
        assert_eq!(serde_json::from_str::<R>(&text).unwrap(), r);
        let old: R = serde_json::from_str(r#"{"a":1,"warnings":["x"]}"#).unwrap();
        assert_eq!(old.w, vec![Warning::new(WarningCode::Unclassified, "x")]);
        assert!(
            serde_json::from_str::<R>(r#"{"a":1,"warnings":["x"],"warning_codes":[]}"#).is_err()
        );
    }

    /// The table of `docs/warnings.md`, as the codes describe themselves.
    fn table() -> String {
        let mut t = String::from("| code | meaning | what to do |\n|---|---|---|\n");
        for c in WarningCode::ALL {
            t += &format!("| `{}` | {} | {} |\n", c.as_str(), c.meaning(), c.action());
        }
        t
    }

    #[test]
    fn docs_table_lists_every_code() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/warnings.md");
        let doc = std::fs::read_to_string(path).expect("docs/warnings.md");
        let expected = table();
        assert!(
            doc.contains(&expected),
            "docs/warnings.md lacks the table of the codes (or it is stale); it must contain:\n\n{expected}"
        );
        // And no row of a code that does not exist.
        for line in doc.lines().filter(|l| l.starts_with("| `")) {
            let code = line[3..].split('`').next().unwrap_or("");
            assert!(
                code.parse::<WarningCode>().is_ok(),
                "docs/warnings.md lists {code}, which is no warning code"
            );
        }
    }
}

//! The convention options of the commands that read measurements (`--angle-unit`,
//! `--bearing-convention`, `--north`, `--date`; math.md §14) and the warnings for data
//! that look like another convention, each with its hint:
//!
//! - every `|azimuth|` within 2π on a file of at least [`RADIANS_MIN_ROWS`] rows: radians
//!   (unless the unit given is radians);
//! - a χ² p-value above [`CHI2_LOW_P`]: residuals smaller than the noise explains (a
//!   `sigma_deg` too large, or radians read as degrees). By construction 0.1 % of right
//!   fits have such a p-value (their false alarms); an exact fit (noise-free data,
//!   [`CHI2_EXACT`]) is not flagged;
//! - a misfit (p below 1e-3, the diagnostics' `P_VALUE_WARNING`) whose estimate under the
//!   other bearing convention fits: the alternative is estimated only then, once;
//! - columns that look like a position or a heading where none is read.

use std::f64::consts::FRAC_PI_2;

use crate::config::invalid;
use crate::convention::columns::{TableKind, UnusedColumns};
use crate::convention::{AngleUnit, BearingConvention, Conventions, North};
use crate::diagnostics::{Analysis, DiagnosticsOptions, P_VALUE_WARNING, analyse};
use crate::error::{Error, Result};
use crate::estimator::Method;
use crate::io::ReadNotes;
use crate::magnetic::Date;
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::settings::{EstimatorSettings, estimate_covered};
use crate::warning::{Warning, WarningCode};

use super::notice::{Notice, NoticeKind};
use super::option::{OptionId, Spelling};

/// Fewest rows for the radians warning.
pub const RADIANS_MIN_ROWS: usize = 20;
/// The χ² p-value above which residuals may be too small.
pub const CHI2_LOW_P: f64 = 0.999;
/// The `χ²/dof` below which a fit is taken as exact (residuals under 1 % of σ on average:
/// noise-free, simulated data, where MLR's approximation leaves `χ²/dof ≈ 5e-6`) and the
/// too-small warning is not given.
pub const CHI2_EXACT: f64 = 1e-4;
/// How much smaller `χ²/dof` must be under the other bearing convention for its warning,
/// when that fit is itself rejected too.
const OTHER_CONVENTION_RATIO: f64 = 0.25;

/// The convention options as given (`None`: not given).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConventionOptions {
    /// The unit of the measurement file's angles.
    pub angle_unit: Option<AngleUnit>,
    /// How the absolute bearings are measured.
    pub bearing_convention: Option<BearingConvention>,
    /// Which north the azimuths point to.
    pub north: Option<North>,
    /// The date of the declination (`YYYY-MM-DD`), for measurements with scans.
    pub date: Option<String>,
}

impl ConventionOptions {
    /// The options, in the order of `--help`.
    pub const OPTIONS: [OptionId; 4] = [
        OptionId::AngleUnit,
        OptionId::BearingConvention,
        OptionId::North,
        OptionId::Date,
    ];

    /// Whether the option `id` was given.
    pub fn given(&self, id: OptionId) -> bool {
        match id {
            OptionId::AngleUnit => self.angle_unit.is_some(),
            OptionId::BearingConvention => self.bearing_convention.is_some(),
            OptionId::North => self.north.is_some(),
            OptionId::Date => self.date.is_some(),
            _ => false,
        }
    }

    /// The conventions to read with, and the date: a date that is not `YYYY-MM-DD`, or
    /// one the World Magnetic Model does not cover, is an error naming `date`.
    pub fn read(&self) -> Result<(Conventions, Option<Date>)> {
        let date = match &self.date {
            Some(text) => {
                let d: Date = text.parse().map_err(|m: String| invalid("date", m))?;
                if !d.is_covered() {
                    let (first, last) = crate::magnetic::YEARS;
                    return Err(invalid(
                        "date",
                        format!(
                            "{d} is outside the dates of the World Magnetic Model \
                             ({first}-01-01 to {last}-12-31)"
                        ),
                    ));
                }
                Some(d)
            }
            None => None,
        };
        let conventions = Conventions {
            angle_unit: self.angle_unit.unwrap_or_default(),
            bearing: self.bearing_convention.unwrap_or_default(),
            north: self.north.unwrap_or_default(),
        };
        Ok((conventions, date))
    }

    /// The notices once the measurements are read (`timed`: they have times): the date
    /// applies with a magnetic north, to measurements with scans.
    pub fn notices(&self, timed: bool) -> Vec<Notice> {
        if self.date.is_none() {
            return Vec::new();
        }
        if self.north != Some(North::Magnetic) {
            vec![Notice::new(
                OptionId::Date,
                NoticeKind::Needs(OptionId::North),
            )]
        } else if timed {
            vec![Notice::new(OptionId::Date, NoticeKind::NeedsScans)]
        } else {
            Vec::new()
        }
    }
}

/// What the conventions' warnings look at, besides the estimate's analysis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadContext {
    /// What the measurement reader noted.
    pub notes: ReadNotes,
    /// The sensor table's columns not used.
    pub sensor_columns: UnusedColumns,
}

/// The message naming the columns of a table that the command does not use (for
/// `--verbose`), when there are some.
pub fn unused_columns_message(kind: TableKind, unused: &UnusedColumns) -> Option<String> {
    (!unused.unused.is_empty()).then(|| {
        format!(
            "the {} file's column(s) {} are not used",
            kind.name(),
            unused.unused.join(", ")
        )
    })
}

/// A finding of the conventions' checks, rendered as a warning for a front end's spelling
/// ([`Hint::warning`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Hint {
    /// Every `|azimuth|` within 2π.
    Radians {
        /// Rows read.
        rows: usize,
        /// The largest `|azimuth|` as written.
        max_abs: f64,
        /// Whether the file's bearings are relative to a platform (its angles are then
        /// `relative_bearing_deg` and `heading_deg`).
        relative: bool,
    },
    /// Residuals far smaller than the noise.
    Chi2Low {
        /// χ².
        cost: f64,
        /// Its degrees of freedom.
        dof: i64,
        /// Its p-value.
        p: f64,
        /// The estimate had NCV tracks, whose prior takes part of χ²: a process noise
        /// larger than the targets need makes it small too.
        ncv: bool,
    },
    /// A misfit that the other bearing convention explains.
    OtherConvention {
        /// The convention the file was read with.
        given: BearingConvention,
        /// χ², dof and p-value as read.
        fit: (f64, i64, f64),
        /// The same under the other convention.
        other: (f64, i64, f64),
        /// Units the estimate as read left bearings out of because it put them at their
        /// own sensor (math.md §17; 0: none); none under the other convention.
        left_out: usize,
    },
    /// Columns that look like a position or a heading, not read.
    PositionColumns {
        /// The table.
        kind: TableKind,
        /// The columns.
        columns: Vec<String>,
    },
}

/// The p-value as the warnings print it.
fn p_text(p: f64) -> String {
    if p > 0.0 {
        format!("p = {p:.4}")
    } else {
        "p < 1e-300".into()
    }
}

impl Hint {
    /// The warning, naming the options as `s` spells them.
    pub fn warning(&self, s: Spelling) -> Warning {
        match self {
            Hint::Radians {
                rows,
                max_abs,
                relative,
            } => Warning::new(
                WarningCode::LooksLikeRadians,
                format!(
                    "every {} of the {rows} rows is at most 2π (the largest is {max_abs:.4}): \
                     these look like radians: see {}",
                    angle_columns(*relative),
                    s.option(OptionId::AngleUnit)
                ),
            ),
            Hint::Chi2Low { cost, dof, p, ncv } => {
                // NCV's χ² holds its prior's terms: straight targets leave them small.
                let process_noise = if *ncv {
                    format!(
                        " the process noise larger than the targets need (see {}; targets \
                         that fly straight: {}),",
                        s.option(OptionId::ProcessNoise),
                        s.with_value(OptionId::Motion, "cv")
                    )
                } else {
                    String::new()
                };
                Warning::new(
                    WarningCode::Chi2Low,
                    format!(
                        "the residuals are smaller than the noise in the sensor file explains \
                         (χ² = {cost:.3} for {dof} degrees of freedom, {}): is sigma_deg too \
                         large,{process_noise} or are these radians (see {})?",
                        p_text(*p),
                        s.option(OptionId::AngleUnit)
                    ),
                )
            }
            Hint::OtherConvention {
                given,
                fit,
                other,
                left_out,
            } => {
                let looks = match given.other() {
                    BearingConvention::CcwEast => "counter-clockwise-from-east",
                    BearingConvention::CwNorth => "clockwise-from-north",
                };
                Warning::new(
                    WarningCode::OtherBearingConvention,
                    format!(
                        "these look like {looks} bearings: see {} (read as {given}, the fit has \
                         χ² = {:.1} for {} degrees of freedom, {}{}; as {}, χ² = {:.1} for {}, {})",
                        s.option(OptionId::BearingConvention),
                        fit.0,
                        fit.1,
                        p_text(fit.2),
                        if *left_out > 0 {
                            format!(
                                " after leaving out bearings of {left_out} unit(s) that it put \
                                 at their own sensor"
                            )
                        } else {
                            String::new()
                        },
                        given.other(),
                        other.0,
                        other.1,
                        p_text(other.2)
                    ),
                )
            }
            Hint::PositionColumns { kind, columns } => {
                let why = match kind {
                    TableKind::Sensors => {
                        "a sensor's position is its x, y or lat, lon (and alt_m); headings and \
                         per-measurement positions are not read"
                    }
                    TableKind::Measurements => {
                        "a sensor's position comes from the sensor file (x, y or lat, lon), the \
                         same for all its measurements, and azimuth_deg is an absolute azimuth"
                    }
                };
                Warning::new(
                    WarningCode::UnusedPositionColumn,
                    format!(
                        "the {} file's column(s) {} look like a position or a heading but are \
                         not read: {why}",
                        kind.name(),
                        columns.join(", ")
                    ),
                )
            }
        }
    }
}

/// The hints of the data read alone: radians, columns that look like positions.
pub fn read_hints(c: &ConventionOptions, read: &ReadContext) -> Vec<Hint> {
    let mut h = Vec::new();
    let notes = &read.notes;
    if c.angle_unit != Some(AngleUnit::Rad)
        && notes.rows >= RADIANS_MIN_ROWS
        && notes.max_abs_azimuth <= std::f64::consts::TAU
    {
        h.push(Hint::Radians {
            rows: notes.rows,
            max_abs: notes.max_abs_azimuth,
            relative: notes.relative,
        });
    }
    for (kind, unused) in [
        (TableKind::Sensors, &read.sensor_columns),
        (TableKind::Measurements, &notes.unused_columns),
    ] {
        if !unused.position_like.is_empty() {
            h.push(Hint::PositionColumns {
                kind,
                columns: unused.position_like.clone(),
            });
        }
    }
    h
}

/// The angle columns of the radians hint, as its message names them.
fn angle_columns(relative: bool) -> &'static str {
    if relative {
        "|relative_bearing_deg| and |heading_deg|"
    } else {
        "|azimuth_deg|"
    }
}

/// An estimate's failure `e` with the hint of the data read when they look like radians
/// (a file of radians read as degrees often gives no estimate at all: every azimuth within
/// a few "degrees" looks like a target that does not move).
pub fn with_read_hints(e: Error, c: &ConventionOptions, read: &ReadContext) -> Error {
    let radians = read_hints(c, read)
        .into_iter()
        .find(|h| matches!(h, Hint::Radians { .. }));
    match (e, radians) {
        (
            Error::NotObservable {
                reason,
                condition_number,
            },
            Some(Hint::Radians {
                rows,
                max_abs,
                relative,
            }),
        ) => Error::NotObservable {
            reason: format!(
                "{reason}; every {} of the {rows} rows is at most 2π (the largest is \
                 {max_abs:.4}): these look like radians: see --angle-unit (Python angle_unit)",
                angle_columns(relative)
            ),
            condition_number,
        },
        (e, _) => e,
    }
}

/// The analysis of the same estimate on the azimuths turned to the other bearing
/// convention (`π/2 − a`, one pass over the data), or `None` when it gives no estimate.
fn other_reading(
    method: Method,
    settings: &EstimatorSettings,
    sensors: &[Sensor],
    measurements: &Measurements,
) -> Option<Analysis> {
    let turned = measurements.mapped(|_, _, a| FRAC_PI_2 - a);
    let other = estimate_covered(method, settings, sensors, &turned, false).ok()?;
    Some(analyse(
        sensors,
        &turned,
        &other.estimate,
        &DiagnosticsOptions::default(),
    ))
}

/// An estimate's refusal because its fit kept putting units at their own sensors (math.md
/// §17), with the hint of the other bearing convention when the same estimate on the
/// azimuths turned to it (`π/2 − a`) fits (χ² p-value at least `P_VALUE_WARNING`): a file
/// in the other convention fits the model nowhere but at the sensors.
pub fn with_other_convention_hint(
    e: Error,
    c: &ConventionOptions,
    method: Method,
    settings: &EstimatorSettings,
    sensors: &[Sensor],
    measurements: &Measurements,
) -> Error {
    if !crate::at_sensor::is_unsettled(&e) {
        return e;
    }
    let Some(a) = other_reading(method, settings, sensors, measurements) else {
        return e;
    };
    let o = &a.diagnostics;
    let (
        Some(p),
        Error::NotObservable {
            reason,
            condition_number,
        },
    ) = (o.chi2_p_value, &e)
    else {
        return e;
    };
    if p < P_VALUE_WARNING || o.dof <= 0 {
        return e;
    }
    let given = c.bearing_convention.unwrap_or_default();
    let looks = match given.other() {
        BearingConvention::CcwEast => "counter-clockwise-from-east",
        BearingConvention::CwNorth => "clockwise-from-north",
    };
    Error::NotObservable {
        reason: format!(
            "{reason}; read as {}, the same estimate fits (χ² = {:.1} for {} degrees of \
             freedom, {}): these look like {looks} bearings: see --bearing-convention (Python \
             bearing_convention)",
            given.other(),
            o.cost,
            o.dof,
            p_text(p)
        ),
        condition_number: *condition_number,
    }
}

/// The too-small residuals hint of an analysis ([`CHI2_LOW_P`]); an exact fit
/// ([`CHI2_EXACT`]: noise-free data, a simulation's) is not one.
pub fn chi2_low_hint(analysis: &Analysis, ncv: bool) -> Option<Hint> {
    let d = &analysis.diagnostics;
    let p = d.chi2_p_value?;
    (d.dof > 0 && p > CHI2_LOW_P && d.cost > CHI2_EXACT * d.dof as f64).then_some(Hint::Chi2Low {
        cost: d.cost,
        dof: d.dof,
        p,
        ncv,
    })
}

/// The hint for a misfit that the other bearing convention explains: with a χ² p-value
/// below `P_VALUE_WARNING` (1e-3), the estimate is made again (same method and settings) on
/// the azimuths turned to the other convention (`π/2 − a`; a per-sensor declination
/// turns with the bias), and a fit accepted there, or one with a `χ²/dof` four times
/// smaller, is the hint.
pub fn other_convention_hint(
    c: &ConventionOptions,
    method: Method,
    settings: &EstimatorSettings,
    sensors: &[Sensor],
    measurements: &Measurements,
    analysis: &Analysis,
) -> Option<Hint> {
    let d = &analysis.diagnostics;
    let p = d.chi2_p_value?;
    // Bearings left out because the fit put their unit at their own sensor (math.md §17):
    // where the bearings fit nowhere else, the fit of the rest can pass the test.
    let at_sensor = |warnings: &[crate::warning::Warning]| {
        warnings
            .iter()
            .any(|w| w.code() == crate::warning::WarningCode::BearingsAtSensor)
    };
    // (The warning comes only when they are many: a target passing over a sensor loses a
    // bearing or two, and is not worth a second estimate.)
    let left_out = if at_sensor(&d.warnings) {
        left_out_count(analysis)
    } else {
        0
    };
    if (p >= P_VALUE_WARNING && left_out == 0) || d.dof <= 0 {
        return None;
    }
    let a = other_reading(method, settings, sensors, measurements)?;
    let o = &a.diagnostics;
    let p_other = o.chi2_p_value?;
    let better =
        o.dof > 0 && o.cost / o.dof as f64 <= OTHER_CONVENTION_RATIO * d.cost / d.dof as f64;
    let found = if left_out > 0 && p >= P_VALUE_WARNING {
        // The fit as read passed only without those bearings: the other reading must fit
        // all of them.
        p_other >= P_VALUE_WARNING && !at_sensor(&o.warnings)
    } else {
        p_other >= P_VALUE_WARNING || better
    };
    found.then(|| Hint::OtherConvention {
        given: c.bearing_convention.unwrap_or_default(),
        fit: (d.cost, d.dof, p),
        other: (o.cost, o.dof, p_other),
        left_out,
    })
}

/// The number of units the estimate left out or left bearings out of (the diagnostics'
/// group of [`DropReason::Downweighted`](crate::diagnostics::DropReason)), at least 1.
fn left_out_count(analysis: &Analysis) -> usize {
    let reason = crate::diagnostics::DropReason::Downweighted.text();
    analysis
        .diagnostics
        .dropped
        .details
        .iter()
        .filter(|g| g.reason == reason)
        .map(|g| g.units.max(1))
        .sum::<usize>()
        .max(1)
}
#[cfg(test)]
mod tests {
    use super::*;

    /// What a reader of `rows` rows, the largest `|azimuth|` `max_abs`, noted.
    fn read(rows: usize, max_abs: f64) -> ReadContext {
        ReadContext {
            notes: ReadNotes {
                rows,
                max_abs_azimuth: max_abs,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    #[test]
    fn the_options_read_a_date_of_the_model_only() {
        let none = ConventionOptions::default();
        assert_eq!(none.read().unwrap(), (Conventions::default(), None));
        let c = ConventionOptions {
            angle_unit: Some(AngleUnit::Rad),
            bearing_convention: Some(BearingConvention::CcwEast),
            north: Some(North::Magnetic),
            date: Some("2026-03-01".into()),
        };
        let (conv, date) = c.read().unwrap();
        assert_eq!(conv.angle_unit, AngleUnit::Rad);
        assert_eq!(conv.bearing, BearingConvention::CcwEast);
        assert_eq!(date.unwrap().to_string(), "2026-03-01");
        for (text, needle) in [("2030-01-01", "outside"), ("1 March 2026", "YYYY-MM-DD")] {
            let e = ConventionOptions {
                date: Some(text.into()),
                ..c.clone()
            }
            .read()
            .unwrap_err()
            .to_string();
            assert!(e.contains("date") && e.contains(needle), "{e}");
        }
        // The date applies with a magnetic north, to scans only.
        let d = |north| ConventionOptions {
            north,
            date: Some("2026-03-01".into()),
            ..Default::default()
        };
        assert_eq!(
            d(None).notices(false),
            [Notice::new(
                OptionId::Date,
                NoticeKind::Needs(OptionId::North)
            )]
        );
        assert_eq!(
            d(Some(North::Magnetic)).notices(true),
            [Notice::new(OptionId::Date, NoticeKind::NeedsScans)]
        );
        assert!(d(Some(North::Magnetic)).notices(false).is_empty());
    }

    #[test]
    fn the_radians_hint_needs_twenty_rows_within_two_pi_read_as_degrees() {
        let deg = ConventionOptions::default();
        let h = read_hints(&deg, &read(20, std::f64::consts::TAU));
        assert_eq!(
            h,
            [Hint::Radians {
                rows: 20,
                max_abs: std::f64::consts::TAU,
                relative: false,
            }]
        );
        let w = h[0].warning(Spelling::Flag);
        assert_eq!(w.code(), WarningCode::LooksLikeRadians);
        assert!(
            w.message()
                .ends_with("these look like radians: see --angle-unit")
        );
        assert!(
            h[0].warning(Spelling::Keyword)
                .message()
                .ends_with("see angle_unit")
        );
        assert!(read_hints(&deg, &read(19, 1.0)).is_empty());
        assert!(read_hints(&deg, &read(300, 6.3)).is_empty());
        let rad = ConventionOptions {
            angle_unit: Some(AngleUnit::Rad),
            ..Default::default()
        };
        assert!(read_hints(&rad, &read(300, 3.0)).is_empty());
        // A failure is told the hint too.
        let e = Error::NotObservable {
            reason: "the target does not move measurably".into(),
            condition_number: None,
        };
        let e = with_read_hints(e, &deg, &read(300, 3.0)).to_string();
        assert!(
            e.contains("these look like radians: see --angle-unit"),
            "{e}"
        );
    }

    #[test]
    fn position_like_columns_are_a_hint_per_table() {
        let mut r = read(5, 100.0);
        r.notes.unused_columns = crate::convention::columns::unused_columns(
            TableKind::Measurements,
            ["scan", "sensor", "azimuth_deg", "sensor_heading", "snr"],
        );
        r.sensor_columns = crate::convention::columns::unused_columns(
            TableKind::Sensors,
            ["id", "x", "y", "sigma_deg", "heading_deg"],
        );
        let h = read_hints(&ConventionOptions::default(), &r);
        assert_eq!(h.len(), 2);
        let w: Vec<String> = h
            .iter()
            .map(|h| h.warning(Spelling::Flag).message().to_string())
            .collect();
        assert!(
            w[0].starts_with("the sensor file's column(s) heading_deg"),
            "{w:?}"
        );
        assert!(
            w[1].starts_with("the measurement file's column(s) sensor_heading"),
            "{w:?}"
        );
        assert_eq!(
            unused_columns_message(TableKind::Measurements, &r.notes.unused_columns).unwrap(),
            "the measurement file's column(s) sensor_heading, snr are not used"
        );
    }

    #[test]
    fn the_fit_hints_name_the_options_as_each_front_end_spells_them() {
        let chi2_low = |ncv| Hint::Chi2Low {
            cost: 52.3,
            dof: 97,
            p: 0.99994,
            ncv,
        };
        let low = chi2_low(false);
        let m = low.warning(Spelling::Keyword).message().to_string();
        assert!(
            m.starts_with("the residuals are smaller than the noise in the sensor file explains")
                && m.contains("is sigma_deg too large, or are these radians (see angle_unit)?"),
            "{m}"
        );
        // With NCV a process noise too large for the targets is the other reading.
        let ncv = chi2_low(true);
        let m = ncv.warning(Spelling::Flag).message().to_string();
        assert!(
            m.contains(
                "is sigma_deg too large, the process noise larger than the targets need (see \
                 --process-noise; targets that fly straight: --motion cv), or are these \
                 radians (see --angle-unit)?"
            ),
            "{m}"
        );
        let other = Hint::OtherConvention {
            given: BearingConvention::CwNorth,
            fit: (17943.7, 97, 0.0),
            other: (113.3, 97, 0.1237),
            left_out: 0,
        };
        let w = other.warning(Spelling::Flag);
        assert_eq!(w.code(), WarningCode::OtherBearingConvention);
        assert!(
            w.message().starts_with(
                "these look like counter-clockwise-from-east bearings: see --bearing-convention"
            ),
            "{}",
            w.message()
        );
    }
}

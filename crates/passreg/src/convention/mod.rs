//! How a measurement file measures its angles (math.md §14), said once and converted once,
//! when the file is read: the unit of its angle columns ([`AngleUnit`]), where its absolute
//! bearings start and which way they turn ([`BearingConvention`]), and which north they
//! point to ([`North`], the magnetic declination of [`crate::magnetic`]). Inside, every
//! azimuth is radians clockwise from true north; the reports stay degrees clockwise from
//! true north.
//!
//! The conversion of a file's value `v` of an absolute azimuth column (`azimuth_deg`):
//!
//! 1. the unit: `a = v·π/180` for [`AngleUnit::Deg`], `a = v` for [`AngleUnit::Rad`];
//! 2. the convention: `a` as it is for [`BearingConvention::CwNorth`], `π/2 − a` for
//!    [`BearingConvention::CcwEast`] (a counter-clockwise angle from east `θ` is the
//!    clockwise azimuth from north `90° − θ`);
//! 3. the north: with [`North::Magnetic`], `+ D` where `D` is the declination at the
//!    sensor and the measurement's date (east positive).
//!
//! Steps 1 and 2 are [`Conventions::azimuth_rad`]. A bearing relative to a platform
//! (`relative_bearing_deg`, clockwise from the heading) and the platform's heading
//! (`heading_deg`, clockwise from north) take step 1 alone ([`Conventions::angle_rad`]),
//! and their sum, the absolute azimuth `heading + relative`, takes step 3: the bearing
//! convention is the `azimuth_deg` column's only. `sigma_deg` and `bias_deg` stay degrees
//! whatever the options.
//!
//! [`columns`] says which columns of a table a command does not use, and which of those
//! look like positions or headings (a warning: the data may not mean what the command
//! reads).

pub mod columns;

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::str::FromStr;

/// The unit of a measurement file's angle columns (`azimuth_deg`; `relative_bearing_deg`
/// and `heading_deg` once they exist). `sigma_deg` is always degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AngleUnit {
    /// Degrees (the default: what the column names say).
    #[default]
    Deg,
    /// Radians.
    Rad,
}

/// How a measurement file's absolute bearings are measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BearingConvention {
    /// Clockwise from north (the default; the compass and passreg's reports).
    #[default]
    CwNorth,
    /// Counter-clockwise from east (the mathematical angle of `atan2(north, east)`).
    CcwEast,
}

/// Which north a measurement file's absolute azimuths point to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum North {
    /// True (geographic) north (the default).
    #[default]
    True,
    /// Magnetic north: converted to true with the World Magnetic Model's declination at
    /// each sensor's position and each measurement's date ([`crate::magnetic`]).
    Magnetic,
}

/// Implements `name()`, `Display` and `FromStr` (case-insensitive) of a unit-only enum.
macro_rules! named {
    ($t:ty, $what:literal, $( $v:path = $name:literal ),+) => {
        impl $t {
            /// Every value, in the order of the options' help.
            pub const ALL: &'static [$t] = &[$($v),+];

            /// The value as the options spell it.
            pub fn name(self) -> &'static str {
                match self {
                    $($v => $name,)+
                }
            }
        }

        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl FromStr for $t {
            type Err = String;

            fn from_str(s: &str) -> Result<Self, String> {
                let t = s.trim().to_ascii_lowercase();
                <$t>::ALL.iter().copied().find(|v| v.name() == t).ok_or_else(|| {
                    let names: Vec<&str> = <$t>::ALL.iter().map(|v| v.name()).collect();
                    format!("unknown {} \"{s}\" (expected {})", $what, names.join(" or "))
                })
            }
        }
    };
}

named!(
    AngleUnit,
    "angle unit",
    AngleUnit::Deg = "deg",
    AngleUnit::Rad = "rad"
);
named!(
    BearingConvention,
    "bearing convention",
    BearingConvention::CwNorth = "cw-north",
    BearingConvention::CcwEast = "ccw-east"
);
named!(
    North,
    "north",
    North::True = "true",
    North::Magnetic = "magnetic"
);

impl AngleUnit {
    /// A file's value in this unit, in radians.
    #[inline]
    pub fn to_rad(self, v: f64) -> f64 {
        match self {
            AngleUnit::Deg => v.to_radians(),
            AngleUnit::Rad => v,
        }
    }
}

impl BearingConvention {
    /// An absolute bearing `a` (radians) of this convention as the azimuth clockwise from
    /// north, radians: `a` itself, or `π/2 − a` for counter-clockwise from east. The map
    /// is its own inverse: applied twice it gives `a` back (to rounding).
    #[inline]
    pub fn to_cw_north(self, a: f64) -> f64 {
        match self {
            BearingConvention::CwNorth => a,
            BearingConvention::CcwEast => FRAC_PI_2 - a,
        }
    }

    /// The other convention (the alternative the misfit hint tries).
    pub fn other(self) -> BearingConvention {
        match self {
            BearingConvention::CwNorth => BearingConvention::CcwEast,
            BearingConvention::CcwEast => BearingConvention::CwNorth,
        }
    }
}

/// The conventions of a measurement file: its angle unit, bearing convention and north.
/// The default (degrees, clockwise from true north) reads a file as interface.md defines
/// it, value for value (`v.to_radians()`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Conventions {
    /// The unit of the angle columns.
    pub angle_unit: AngleUnit,
    /// How the absolute bearings are measured.
    pub bearing: BearingConvention,
    /// Which north the absolute azimuths point to.
    pub north: North,
}

impl Conventions {
    /// A relative angle of the file (a relative bearing, a heading's unit), radians: the
    /// unit alone.
    #[inline]
    pub fn angle_rad(&self, v: f64) -> f64 {
        self.angle_unit.to_rad(v)
    }

    /// An absolute azimuth of the file (`azimuth_deg`), radians clockwise from the file's
    /// north: the unit, then the convention (steps 1 and 2 of the module docs; the
    /// declination of a magnetic north is added by the reader, which knows the sensor
    /// and the date).
    #[inline]
    pub fn azimuth_rad(&self, v: f64) -> f64 {
        self.bearing.to_cw_north(self.angle_unit.to_rad(v))
    }

    /// Whether these are the defaults (degrees, clockwise from true north).
    pub fn is_default(&self) -> bool {
        *self == Conventions::default()
    }
}

#[cfg(test)]
mod tests;

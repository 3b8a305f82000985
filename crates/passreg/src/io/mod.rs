//! Reading and writing the CSV files of interface.md (sensors, measurements, trajectory),
//! with validation once, at the edge, and errors that name file, line and field; reading
//! the same tables from in-memory columns ([`Columns`]: a DataFrame, NumPy arrays) with the
//! same checks and messages, located by row.
//!
//! Files hold **degrees** (`sigma_deg`, `bias_deg`, `azimuth_deg`); the types hold radians.
//! All files have a header row; columns may come in any order, extra columns are ignored,
//! blank lines and lines starting with `#` are skipped, and a UTF-8 byte-order mark, CRLF
//! line endings, blanks around fields and quoted fields (`"a,b"`) are accepted. Such
//! awkward but valid files give exactly the values of the clean file.
//!
//! Every problem in a file is an [`Error::Input`] displayed as
//! `file:line: field message`, with the 1-based physical line of the file, e.g.
//! `measurements.csv:17: azimuth_deg "abc" is not a number`. A file that cannot be read
//! is an [`Error::Io`].
//!
//! In-memory tables ([`sensors_from_columns`], [`measurements_from_columns`],
//! [`trajectory_from_columns`]) take the same column names and give the same values and
//! messages, located as `table row N` with N counted from 1 over the data rows, e.g.
//! `measurements row 3: azimuth_deg "NaN" is not a finite number`.
//!
//! Writers write numbers so that the readers give back the same `f64` (see
//! [`degrees_exact`]).
//!
//! Layout: `source` is a table of rows and cells, implemented by the CSV lexer (`table`)
//! and by `columns`; `field` checks one cell (the one place of every field's rules and
//! messages); `read` reads the three tables from any source; `known` the known tracks;
//! `group` groups measurement rows into units; `stations` reads the measurements of moving
//! sensors (per-row positions, platform tracks, math.md §19) and `platforms` the file of
//! `--platforms`.

mod beacons;
mod columns;
mod convert;
mod field;
pub mod formats;
mod group;
mod known;
mod platforms;
mod read;
mod source;
mod stations;
mod table;
mod write;

use std::path::Path;

pub use beacons::parse_beacons;
pub use columns::{Column, Columns};
pub use convert::ReadNotes;
pub use known::{parse_known_tracks, parse_known_tracks_in};
pub use platforms::{Platforms, parse_platforms};
pub use read::{
    ReadOptions, SensorField, parse_measurements, parse_sensors, parse_trajectory,
    parse_trajectory_in, parse_trajectory_timed,
};
pub use write::{
    degrees_exact, write_beacons, write_measurements, write_sensors, write_trajectory,
    write_trajectory_in, write_trajectory_timed,
};

use columns::ColumnSource;
use source::Origin;

use crate::convention::columns::{TableKind, UnusedColumns, unused_columns};
use crate::error::{Error, Result};
use crate::measurements::Measurements;
use crate::sensor::Sensor;
use crate::time::TimeAxis;
use crate::trajectory::Trajectory;

/// Largest accepted `|x|`, `|y|` of a sensor or trajectory point: beyond it the bearing
/// geometry has no precision left.
pub(crate) const MAX_ABS_POSITION: f64 = 1e12;
/// Largest accepted `|azimuth_deg|` and `|bias_deg|`: beyond it a degree value has lost its
/// fractional precision (the spacing of `f64` near 1e9 is 1.2e-7°).
pub(crate) const MAX_ABS_ANGLE_DEG: f64 = 1e9;
/// Smallest accepted `sigma_deg`: `1/σ²` of smaller values overflows the weights.
pub(crate) const MIN_SIGMA_DEG: f64 = 1e-12;
/// Largest accepted `sigma_deg`: a wider azimuth noise carries no information.
pub(crate) const MAX_SIGMA_DEG: f64 = 180.0;

fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads and checks a sensor file; see [`parse_sensors`].
pub fn read_sensors(path: &Path) -> Result<Vec<Sensor>> {
    parse_sensors(&read_file(path)?, &path.display().to_string())
}

/// Reads and checks a measurement file against the sensor list; see [`parse_measurements`].
/// The file's bytes are freed once its rows are read, before they are grouped into units.
pub fn read_measurements(path: &Path, sensors: &[Sensor]) -> Result<Measurements> {
    read_measurements_with(path, sensors, &ReadOptions::default())
}

/// [`read_measurements`] with options (the grouping of timestamped rows).
pub fn read_measurements_with(
    path: &Path,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<Measurements> {
    read_measurements_noted(path, sensors, options).map(|(m, _)| m)
}

/// [`read_measurements_with`] with what the reader noted ([`ReadNotes`]: the conventions'
/// warnings, the declinations applied, the columns not used). Per-row sensor positions
/// are measured from in the sensors' frame (see [`parse_field`]).
pub fn read_measurements_noted(
    path: &Path,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<(Measurements, ReadNotes)> {
    let name = path.display().to_string();
    let bytes = read_file(path)?;
    let text = table::comma_separated(&bytes);
    let mut t = table::Table::new(&text, &name)?;
    let field = SensorField::of_sensors(sensors);
    if stations::moves(&mut t, &field, false) {
        return stations::moving_measurements(&mut t, &field, options, None)
            .map(|(_, m, n)| (m, n));
    }
    let mut rows = read::measurement_rows(&mut t, sensors, options)?;
    drop(t);
    drop(text);
    drop(bytes);
    let notes = std::mem::take(&mut rows.notes);
    Ok((
        read::group_measurements(rows, Origin::File(&name), sensors)?,
        notes,
    ))
}

/// [`parse_measurements_with`] with what the reader noted ([`ReadNotes`]).
pub fn parse_measurements_noted(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<(Measurements, ReadNotes)> {
    let field = SensorField::of_sensors(sensors);
    parse_field(bytes, file_name, &field, options, None).map(|(_, m, n)| (m, n))
}

/// [`parse_measurements`] with options (the grouping of timestamped rows, the
/// conventions).
pub fn parse_measurements_with(
    bytes: &[u8],
    file_name: &str,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<Measurements> {
    parse_measurements_noted(bytes, file_name, sensors, options).map(|(m, _)| m)
}

/// Parses a sensor file whose positions may be empty for sensors whose measurements give
/// their own (math.md §19); see [`parse_field`] and [`SensorField::into_sensors`].
pub fn parse_sensor_field(bytes: &[u8], file_name: &str) -> Result<SensorField> {
    read::sensor_field(&mut table::Table::new(
        &table::comma_separated(bytes),
        file_name,
    )?)
}

/// [`parse_sensor_field`] of in-memory columns.
pub fn sensor_field_from_columns(table: &Columns<'_>) -> Result<SensorField> {
    read::sensor_field(&mut ColumnSource::new(table)?)
}

/// Reads and checks platforms from in-memory columns for the field of `sensors`: the
/// checks and messages of [`parse_platforms`], located by row.
pub fn platforms_from_columns(
    table: &Columns<'_>,
    sensors: &SensorField,
    conventions: &crate::convention::Conventions,
) -> Result<Platforms> {
    platforms::platforms(&mut ColumnSource::new(table)?, sensors, conventions)
}

/// Parses a measurement file of the field `sensors` (math.md §19): the rows measured from
/// the sensors' positions, or from their own (`sensor_x`, `sensor_y` or `sensor_lat`,
/// `sensor_lon`[, `sensor_alt_m`]), or from their platform's track (`platforms`,
/// interpolated at the row's time); precedence: the row's, the platform's, the sensor
/// file's. Gives the sensors with their positions completed (a sensor whose position is
/// empty stands at its first station) and, for a geodetic field with moving sensors,
/// placed in the frame of every position; the measurements with their stations; and what
/// the reader noted. Without moving sensors it is [`parse_measurements_noted`].
pub fn parse_field(
    bytes: &[u8],
    file_name: &str,
    sensors: &SensorField,
    options: &ReadOptions,
    platforms: Option<&Platforms>,
) -> Result<(Vec<Sensor>, Measurements, ReadNotes)> {
    let text = table::comma_separated(bytes);
    let mut t = table::Table::new(&text, file_name)?;
    field_of(&mut t, Origin::File(file_name), sensors, options, platforms)
}

/// [`parse_field`] of in-memory columns, located by row.
pub fn field_from_columns(
    table: &Columns<'_>,
    sensors: &SensorField,
    options: &ReadOptions,
    platforms: Option<&Platforms>,
) -> Result<(Vec<Sensor>, Measurements, ReadNotes)> {
    let mut t = ColumnSource::new(table)?;
    field_of(
        &mut t,
        Origin::Table(table.name()),
        sensors,
        options,
        platforms,
    )
}

/// The measurements of `t` (see [`parse_field`]).
fn field_of(
    t: &mut impl source::Source,
    origin: Origin<'_>,
    field: &SensorField,
    options: &ReadOptions,
    platforms: Option<&Platforms>,
) -> Result<(Vec<Sensor>, Measurements, ReadNotes)> {
    if stations::moves(t, field, platforms.is_some()) {
        return stations::moving_measurements(t, field, options, platforms);
    }
    let sensors = field.clone().into_sensors()?;
    let mut rows = read::measurement_rows(t, &sensors, options)?;
    let notes = std::mem::take(&mut rows.notes);
    let m = read::group_measurements(rows, origin, &sensors)?;
    Ok((sensors, m, notes))
}

/// The columns of a sensor file that the readers do not use (its header alone is read).
pub fn sensor_file_columns(bytes: &[u8], file_name: &str) -> Result<UnusedColumns> {
    let bytes = table::comma_separated(bytes);
    let t = table::Table::new(&bytes, file_name)?;
    Ok(unused_columns(
        TableKind::Sensors,
        source::Source::names(&t),
    ))
}

/// The columns of an in-memory sensor table that the readers do not use.
pub fn sensor_table_columns(table: &Columns<'_>) -> UnusedColumns {
    unused_columns(
        TableKind::Sensors,
        table.columns().iter().map(|(name, _)| *name),
    )
}

/// Reads and checks a beacon file for the field of `sensors`; see [`parse_beacons`].
pub fn read_beacons(path: &Path, sensors: &[Sensor]) -> Result<Vec<crate::beacon::Beacon>> {
    parse_beacons(&read_file(path)?, &path.display().to_string(), sensors)
}

/// Reads and checks a known-track file for the field of `sensors` (`lat`, `lon` with
/// geodetic sensors, placed in their frame); see [`parse_known_tracks_in`].
pub fn read_known_tracks_in(path: &Path, sensors: &[Sensor]) -> Result<crate::motion::KnownTracks> {
    parse_known_tracks_in(&read_file(path)?, &path.display().to_string(), sensors)
}

/// Reads and checks a trajectory file; see [`parse_trajectory`].
pub fn read_trajectory(path: &Path) -> Result<Trajectory> {
    parse_trajectory(&read_file(path)?, &path.display().to_string())
}

/// Reads and checks a trajectory file with its time axis; see [`parse_trajectory_timed`].
pub fn read_trajectory_timed(path: &Path) -> Result<(Trajectory, Option<TimeAxis>)> {
    parse_trajectory_timed(&read_file(path)?, &path.display().to_string())
}

/// Reads and checks a trajectory file for the field of `sensors` (`lat`, `lon` with
/// geodetic sensors); see [`parse_trajectory_in`].
pub fn read_trajectory_in(
    path: &Path,
    sensors: &[Sensor],
) -> Result<(Trajectory, Option<TimeAxis>)> {
    parse_trajectory_in(&read_file(path)?, &path.display().to_string(), sensors)
}

/// Reads and checks sensors from in-memory columns `id`, `x`, `y`, `sigma_deg`, optional
/// `bias_deg`: the checks and messages of [`parse_sensors`], located by row.
pub fn sensors_from_columns(table: &Columns<'_>) -> Result<Vec<Sensor>> {
    read::sensors(&mut ColumnSource::new(table)?)
}

/// Reads and checks measurements from in-memory columns `scan`, `sensor`, `azimuth_deg`,
/// optional `target`, against the sensor list: the checks, grouping and messages of
/// [`parse_measurements`], located by row (a repeat names both rows).
pub fn measurements_from_columns(table: &Columns<'_>, sensors: &[Sensor]) -> Result<Measurements> {
    measurements_from_columns_with(table, sensors, &ReadOptions::default())
}

/// [`measurements_from_columns`] with options (the grouping of timestamped rows).
pub fn measurements_from_columns_with(
    table: &Columns<'_>,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<Measurements> {
    measurements_from_columns_noted(table, sensors, options).map(|(m, _)| m)
}

/// [`measurements_from_columns_with`] with what the reader noted ([`ReadNotes`]).
pub fn measurements_from_columns_noted(
    table: &Columns<'_>,
    sensors: &[Sensor],
    options: &ReadOptions,
) -> Result<(Measurements, ReadNotes)> {
    let field = SensorField::of_sensors(sensors);
    field_from_columns(table, &field, options, None).map(|(_, m, n)| (m, n))
}

/// Reads and checks a trajectory from in-memory columns `scan`, `x`, `y`, optional
/// `target`: the checks, order and messages of [`parse_trajectory`], located by row.
pub fn trajectory_from_columns(table: &Columns<'_>) -> Result<Trajectory> {
    read::trajectory(&mut ColumnSource::new(table)?, None).map(|t| t.0)
}

/// Reads and checks beacons from in-memory columns for the field of `sensors`: the
/// checks and messages of [`parse_beacons`], located by row.
pub fn beacons_from_columns(
    table: &Columns<'_>,
    sensors: &[Sensor],
) -> Result<Vec<crate::beacon::Beacon>> {
    beacons::beacons(&mut ColumnSource::new(table)?, sensors)
}

/// [`trajectory_from_columns`] for the field of `sensors`: `lat`, `lon` (placed in their
/// frame, math.md §13) with geodetic sensors, `x`, `y` otherwise (see
/// [`parse_trajectory_in`]).
pub fn trajectory_from_columns_in(table: &Columns<'_>, sensors: &[Sensor]) -> Result<Trajectory> {
    let frame = sensors.iter().find_map(|s| s.geodetic.map(|g| g.frame));
    read::trajectory(&mut ColumnSource::new(table)?, Some(frame.as_ref())).map(|t| t.0)
}

#[cfg(test)]
mod columns_tests;
#[cfg(test)]
mod reference;
#[cfg(test)]
mod tests;

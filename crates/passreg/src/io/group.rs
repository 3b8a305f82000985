//! Grouping the measurement rows of one target into units: compressed rows sorted by scan,
//! each unit's measurements sorted by sensor index, with the first repeated (scan, sensor)
//! found and reported with its lines (a file's lines, or a table's rows: "line" below).
//!
//! Rows that come sorted by (scan, sensor), as written files do, go directly into the
//! compressed rows. As soon as one row does not, the grouper keeps every row as it comes
//! (flat arrays: scan, sensor, line, azimuth) and groups them at the end:
//!
//! - a **counting sort on the cell (scan, sensor)** when the grid of scans × sensors is
//!   dense (at most about four cells a row, as when most sensors see most scans): one
//!   histogram pass, one scatter pass of the azimuths, O(rows + cells), nothing left to
//!   sort, and a cell counted twice is a repeat;
//! - else a **counting sort by scan** when the scans are dense (their range is at most
//!   about twice the number of rows), then an insertion sort of each unit's few
//!   measurements by sensor;
//! - otherwise a sort of compact `(scan, row)` keys (16 bytes each) instead of whole rows,
//!   then the same insertion sort.
//!
//! All keep the rows of one (scan, sensor) in file order, so the repeat reported is the one
//! a sort of all rows by (scan, sensor, line) finds first: the smallest repeated
//! (scan, sensor), its second row and the line of its first.

use crate::measurements::UnitKey;

/// One measurement row of one target.
#[derive(Clone, Copy, Debug)]
pub(super) struct Row {
    /// Scan number.
    pub scan: i64,
    /// Sensor index.
    pub sensor: u32,
    /// The row's line in a file, or its row in a table.
    pub at: u32,
    /// Azimuth, radians.
    pub azimuth_rad: f64,
}

/// Compressed rows of one or more targets: unit keys, offsets, sensors, azimuths.
pub(super) type Parts = (Vec<UnitKey>, Vec<usize>, Vec<u32>, Vec<f64>);

/// The rows of one target, grouped into units as they come (see the module docs).
#[derive(Default)]
pub(super) struct Grouper {
    /// Line of the first row, if any.
    pub first_at: Option<u32>,
    unsorted: bool,
    /// Sorted mode: the units so far (their target is set by the caller at the end).
    units: Vec<UnitKey>,
    /// Sorted mode: the first measurement of each unit (the final end is added at the end).
    offsets: Vec<usize>,
    /// Unsorted mode: the scan of every row.
    scans: Vec<i64>,
    sensor: Vec<u32>,
    azimuth_rad: Vec<f64>,
    lines: Vec<u32>,
}

/// Largest unit sorted by insertion; larger ones (a file with many sensors, or many
/// repeats) go through the standard sort.
const INSERTION_MAX: usize = 24;

impl Grouper {
    /// Reserves room for `n` more rows.
    pub fn reserve(&mut self, n: usize) {
        self.units.reserve(n / 3);
        self.offsets.reserve(n / 3 + 1);
        self.sensor.reserve(n);
        self.azimuth_rad.reserve(n);
        self.lines.reserve(n);
    }

    /// Adds a row; in sorted mode a repeat of the previous (scan, sensor) is an error
    /// carrying the earlier line.
    #[inline(always)]
    pub fn push(&mut self, r: Row) -> std::result::Result<(), u32> {
        self.first_at.get_or_insert(r.at);
        if self.unsorted {
            self.scans.push(r.scan);
            self.push_measurement(r);
            return Ok(());
        }
        if let (Some(u), Some(&s)) = (self.units.last(), self.sensor.last()) {
            let prev = (u.scan, s);
            let key = (r.scan, r.sensor);
            if key == prev {
                return Err(*self.lines.last().unwrap_or(&0));
            }
            if key < prev {
                self.unsort();
                self.scans.push(r.scan);
                self.push_measurement(r);
                return Ok(());
            }
            if u.scan == r.scan {
                self.push_measurement(r);
                return Ok(());
            }
        }
        self.units.push(UnitKey {
            target: 0,
            scan: r.scan,
        });
        self.offsets.push(self.sensor.len());
        self.push_measurement(r);
        Ok(())
    }

    #[inline]
    fn push_measurement(&mut self, r: Row) {
        self.sensor.push(r.sensor);
        self.azimuth_rad.push(r.azimuth_rad);
        self.lines.push(r.at);
    }

    /// Leaves sorted mode: the scans of the units so far are spelled out row by row (the
    /// sensors, azimuths and lines stay where they are).
    fn unsort(&mut self) {
        self.unsorted = true;
        let n = self.sensor.len();
        let mut scans = Vec::with_capacity(self.sensor.capacity());
        for (u, key) in self.units.iter().enumerate() {
            let end = self.offsets.get(u + 1).copied().unwrap_or(n);
            scans.resize(end, key.scan);
        }
        self.scans = scans;
        self.units = Vec::new();
        self.offsets = Vec::new();
    }

    /// The compressed rows; a repeated (scan, sensor) among unsorted rows is an error
    /// carrying the later row and the earlier line.
    pub fn finish(mut self) -> std::result::Result<Parts, (Row, u32)> {
        if self.unsorted {
            return self.group_unsorted();
        }
        self.offsets.push(self.sensor.len());
        Ok((self.units, self.offsets, self.sensor, self.azimuth_rad))
    }

    /// Groups the rows of unsorted mode (see the module docs).
    fn group_unsorted(self) -> std::result::Result<Parts, (Row, u32)> {
        let n = self.scans.len();
        let lo = self.scans.iter().copied().min().unwrap_or(0);
        let hi = self.scans.iter().copied().max().unwrap_or(0);
        let span = hi.abs_diff(lo);
        let n_sensors = self
            .sensor
            .iter()
            .copied()
            .max()
            .map_or(0, |s| u64::from(s) + 1);
        let cells = span.checked_add(1).and_then(|s| s.checked_mul(n_sensors));
        if cells.is_some_and(|c| c <= 4 * n as u64 + 4096) && n < u32::MAX as usize {
            return self.group_by_cells(lo, span as usize + 1, n_sensors as usize);
        }
        let mut units: Vec<UnitKey> = Vec::new();
        let mut offsets: Vec<usize> = Vec::new();
        // Measurements in unit order, as one 16-byte slot each (one cache line touched per
        // row by the scatter).
        let mut slots = vec![Slot::default(); n];
        if span <= 2 * n as u64 + 1024 && n < u32::MAX as usize {
            // Counting sort by scan: counts, then their exclusive prefix sums as cursors.
            let bucket = |s: i64| s.abs_diff(lo) as usize;
            let mut cursor = vec![0u32; span as usize + 1];
            for &s in &self.scans {
                cursor[bucket(s)] += 1;
            }
            units.reserve(n / 3);
            offsets.reserve(n / 3 + 1);
            let mut total = 0u32;
            for (b, c) in cursor.iter_mut().enumerate() {
                let count = *c;
                if count > 0 {
                    units.push(UnitKey {
                        target: 0,
                        scan: lo + b as i64,
                    });
                    offsets.push(total as usize);
                }
                *c = total;
                total += count;
            }
            for (i, &s) in self.scans.iter().enumerate() {
                let c = &mut cursor[bucket(s)];
                slots[*c as usize] = Slot {
                    sensor: self.sensor[i],
                    row: i as u32,
                    azimuth_rad: self.azimuth_rad[i],
                };
                *c += 1;
            }
        } else {
            let mut keyed: Vec<(i64, usize)> = self
                .scans
                .iter()
                .enumerate()
                .map(|(i, &s)| (s, i))
                .collect();
            keyed.sort_unstable();
            for (p, &(s, i)) in keyed.iter().enumerate() {
                if p == 0 || keyed[p - 1].0 != s {
                    units.push(UnitKey { target: 0, scan: s });
                    offsets.push(p);
                }
                slots[p] = Slot {
                    sensor: self.sensor[i],
                    row: i as u32,
                    azimuth_rad: self.azimuth_rad[i],
                };
            }
        }
        offsets.push(n);
        drop(self.scans);
        let mut sensor = self.sensor;
        let mut azimuth_rad = self.azimuth_rad;
        sensor.clear();
        azimuth_rad.clear();
        for (u, key) in units.iter().enumerate() {
            let unit = &mut slots[offsets[u]..offsets[u + 1]];
            sort_unit(unit);
            for j in 1..unit.len() {
                if unit[j].sensor == unit[j - 1].sensor {
                    let later = Row {
                        scan: key.scan,
                        sensor: unit[j].sensor,
                        at: self.lines[unit[j].row as usize],
                        azimuth_rad: unit[j].azimuth_rad,
                    };
                    return Err((later, self.lines[unit[j - 1].row as usize]));
                }
            }
            for m in unit.iter() {
                sensor.push(m.sensor);
                azimuth_rad.push(m.azimuth_rad);
            }
        }
        Ok((units, offsets, sensor, azimuth_rad))
    }
}

impl Grouper {
    /// Unsorted mode on a dense grid of `scans × n_sensors` cells (scans from `lo`): a
    /// counting sort on the cell (scan, sensor) itself, which leaves nothing to sort within
    /// units. A cell counted twice is a repeat; the first such cell is the smallest
    /// repeated (scan, sensor).
    fn group_by_cells(
        self,
        lo: i64,
        scans: usize,
        n_sensors: usize,
    ) -> std::result::Result<Parts, (Row, u32)> {
        let n = self.scans.len();
        let cell = |s: i64, k: u32| s.abs_diff(lo) as usize * n_sensors + k as usize;
        // The outputs first and the cursors last: freed, the cursors are the last block of
        // the heap, where the next requests (the estimate's arrays) are served from,
        // rather than a resident hole below the measurements.
        let mut units: Vec<UnitKey> = Vec::with_capacity(n / 3 + 1);
        let mut offsets: Vec<usize> = Vec::with_capacity(n / 3 + 2);
        let mut sensor: Vec<u32> = Vec::with_capacity(n);
        let mut azimuth_rad: Vec<f64> = Vec::with_capacity(n);
        let mut cursor = vec![0u32; scans * n_sensors];
        for (&s, &k) in self.scans.iter().zip(&self.sensor) {
            cursor[cell(s, k)] += 1;
        }
        let mut repeat = None;
        let mut total = 0u32;
        for (b, grid_row) in cursor.chunks_exact_mut(n_sensors).enumerate() {
            let start = total;
            for (k, c) in grid_row.iter_mut().enumerate() {
                let count = *c;
                if count > 0 {
                    sensor.push(k as u32);
                    if count > 1 && repeat.is_none() {
                        repeat = Some(b * n_sensors + k);
                    }
                }
                *c = total;
                total += count;
            }
            if total > start {
                units.push(UnitKey {
                    target: 0,
                    scan: lo + b as i64,
                });
                offsets.push(start as usize);
            }
        }
        offsets.push(n);
        if let Some(c) = repeat {
            // The first two rows of the cell, in file order.
            let mut rows = (0..n).filter(|&i| cell(self.scans[i], self.sensor[i]) == c);
            let (first, second) = (rows.next(), rows.next());
            if let (Some(first), Some(second)) = (first, second) {
                let later = Row {
                    scan: self.scans[second],
                    sensor: self.sensor[second],
                    at: self.lines[second],
                    azimuth_rad: self.azimuth_rad[second],
                };
                return Err((later, self.lines[first]));
            }
        }
        // No repeat: the lines are not needed any more.
        drop(self.lines);
        azimuth_rad.resize(n, 0.0);
        for ((&s, &k), &a) in self.scans.iter().zip(&self.sensor).zip(&self.azimuth_rad) {
            let c = &mut cursor[cell(s, k)];
            azimuth_rad[*c as usize] = a;
            *c += 1;
        }
        Ok((units, offsets, sensor, azimuth_rad))
    }
}

/// One measurement of unsorted mode on its way to its unit: its row index gives its line.
#[derive(Clone, Copy, Default)]
struct Slot {
    sensor: u32,
    row: u32,
    azimuth_rad: f64,
}

/// Sorts one unit's measurements by (sensor, row): rows of one sensor stay in file order.
fn sort_unit(unit: &mut [Slot]) {
    if unit.len() > INSERTION_MAX {
        unit.sort_unstable_by_key(|m| (m.sensor, m.row));
        return;
    }
    for i in 1..unit.len() {
        let m = unit[i];
        let mut j = i;
        while j > 0 && (unit[j - 1].sensor, unit[j - 1].row) > (m.sensor, m.row) {
            unit[j] = unit[j - 1];
            j -= 1;
        }
        unit[j] = m;
    }
}

//! EXPERIMENT (measured, then removed): the CSV source on top of the `csv` crate, for the
//! files without a quote (the benchmark's): `csv` splits the lines at commas (quoting off,
//! `#` comments, lines ended by `\n`), the header and the UTF-8 check are those of
//! [`Table::new`]; blank lines and comments after blanks are skipped here. A file with a
//! quote would need the quote rules of [`Table`] on its quoted lines (not measured: the
//! benchmark has none), so this is a lower bound of the cost of a `csv`-based reader.

use super::field::Cell;
use super::source::{Col, Kind, Origin, Source};
use super::table::Table;
use crate::error::{Error, Result};

pub(crate) struct CsvTable<'a> {
    header: Table<'a>,
    file: &'a str,
    text: &'a str,
    rdr: csv::Reader<&'a [u8]>,
    /// Byte offset of the csv reader's input in `text`, line number before it.
    base: usize,
    base_line: u64,
    /// Where the next record starts (before empty lines) and its line.
    next: usize,
    next_line: u64,
    rec: csv::ByteRecord,
    spans: Vec<(usize, usize)>,
    width: usize,
    line_no: u64,
    row_start: usize,
    row_len: usize,
}

impl<'a> CsvTable<'a> {
    pub fn new(bytes: &'a [u8], file: &'a str) -> Result<Self> {
        let header = Table::new(bytes, file)?;
        let (text, base, base_line, width) = header.rest();
        Ok(CsvTable {
            header,
            file,
            text,
            rdr: csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .quoting(false)
                .terminator(csv::Terminator::Any(b'\n'))
                .from_reader(&text.as_bytes()[base..]),
            base,
            base_line,
            next: base,
            next_line: base_line,
            rec: csv::ByteRecord::new(),
            spans: Vec::new(),
            width,
            line_no: 0,
            row_start: 0,
            row_len: 0,
        })
    }
}

impl Source for CsvTable<'_> {
    fn origin(&self) -> Origin<'_> {
        Origin::File(self.file)
    }
    fn optional_column(&mut self, name: &'static str, kind: Kind) -> Option<Col> {
        self.header.optional_column(name, kind)
    }
    fn missing_column(&self, name: &'static str) -> Error {
        self.header.missing_column(name)
    }
    fn next_row(&mut self) -> Result<bool> {
        let tb = self.text.as_bytes();
        loop {
            let more = self
                .rdr
                .read_byte_record(&mut self.rec)
                .map_err(|e| Error::input(self.file, None, None, e.to_string()))?;
            if !more {
                return Ok(false);
            }
            // csv's record positions count from before the empty lines it skips: find the
            // start from the end of the previous record instead.
            let mut start = self.next;
            while tb.get(start) == Some(&b'\n') {
                start += 1;
            }
            let line = self.next_line + (start - self.next) as u64;
            self.next = self.base + self.rdr.position().byte() as usize;
            self.next_line = line + 1;
            self.spans.clear();
            for k in 0..self.rec.len() {
                if let Some(r) = self.rec.range(k) {
                    let (mut a, mut e) = (start + r.start + k, start + r.end + k);
                    while a < e && tb[a].is_ascii_whitespace() {
                        a += 1;
                    }
                    while e > a && tb[e - 1].is_ascii_whitespace() {
                        e -= 1;
                    }
                    self.spans.push((a, e));
                }
            }
            let (a, e) = self.spans[0];
            if (self.spans.len() == 1 && a == e) || tb.get(a) == Some(&b'#') {
                continue;
            }
            self.line_no = line;
            if self.row_len == 0 {
                self.row_len = self.next - start;
            }
            self.row_start = start;
            if self.spans.len() != self.width {
                return Err(self.error(
                    None,
                    format!(
                        "row has {} fields but the header (line {}) has {}",
                        self.spans.len(),
                        self.base_line - 1,
                        self.width
                    ),
                ));
            }
            return Ok(true);
        }
    }
    #[inline]
    fn cell(&self, c: Col) -> Cell<'_> {
        let (a, b) = self.spans[c.index];
        Cell::Text(&self.text[a..b])
    }
    fn at(&self) -> u64 {
        self.line_no
    }
    fn rows_left_estimate(&self) -> usize {
        (self.text.len() - self.row_start) / self.row_len.max(20) + 1
    }
}

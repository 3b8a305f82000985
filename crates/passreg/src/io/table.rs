//! A small, fast CSV lexer for the files of interface.md: one header row, then rows of
//! fields separated by `,`. Blank lines and lines whose first non-blank character is `#`
//! are skipped; a UTF-8 byte-order mark, CRLF endings and blanks around fields are
//! accepted; a field may be quoted (`"a,b"`, `""` for a quote inside), but not across lines.
//!
//! The whole file is checked as UTF-8 once; rows are then split into spans of the line
//! (no allocation per field) unless a line contains a quote, when the unquoted fields are
//! copied into one reused buffer. Numbers are read by the standard library's parser.
//!
//! Why this lexer and not the `csv` crate, and why std's `f64::from_str` and no longer our
//! own number parser (Clinger's fast path with a 128-bit fallback, 400 lines): each
//! measured against its library replacement on `benches/read.rs` (200,000 × 4 rows), with
//! everything else equal, on the 2-core machine while other builds ran (so wall times are
//! noisy, instruction counts are not). Rule: keep our own only where it is at least 1.5
//! times as fast.
//!
//! | `parse_measurements` | one target | two targets | shuffled |
//! |---|---|---|---|
//! | instructions (callgrind, 20,000 × 4 rows): own lexer, own parser (before) | 82.2M | 98.6M | 91.8M |
//! | own lexer, std parser: ours is 1.04× (parser deleted) | 85.6M | 101.9M | 95.4M |
//! | own lexer, std parser, with the columnar `Source` (this reader) | 91.4M | 108.1M | 100.7M |
//! | `csv` lexer (quoting off, our quote rules kept), std parser, `Source` | 136.3M (1.49×) | 160.0M (1.48×) | 145.3M (1.44×) |
//! | fastest of 32 parses (`read_speed 200000 8`, 4 alternating rounds, load 4–5): this reader | 55.7 ms | 67.0 ms | 89.2 ms |
//! | the same with the `csv` lexer | 85.2 ms (1.53×) | 101.1 ms (1.51×) | 122.1 ms (1.37×) |
//! | criterion medians, best of two alternating runs at load 5, MiB/s: this reader / `csv` | 335 / 187 (1.79×) | 360 / 156 (2.31×) | 236 / 171 (1.38×) |
//!
//! So the lexer stays: at least 1.5 times as fast on the two cases of rows in file order
//! (as files are written), 1.4 times on shuffled rows, and with the `csv` lexer two
//! targets read at about 150 MB/s, the README's floor. The `csv` version (commit 826e9df
//! of this branch; its outcomes were identical to this reader's on 100,000 fuzzed files ×
//! 3 readers) is one revert away. Commands: `valgrind --tool=callgrind
//! target/release/examples/read_speed 20000 1 CASE` (inclusive count of
//! `parse_measurements`), `cargo run --release -p passreg --example read_speed -- 200000
//! 8`, `cargo bench -p passreg --bench read`.

use super::field::Cell;
use super::source::{Col, Kind, Origin, Source};
use crate::error::{Error, Result};

/// The rows of one CSV text, read one at a time.
pub(crate) struct Table<'a> {
    file: &'a str,
    text: &'a str,
    pos: usize,
    lines_seen: u64,
    header: Vec<String>,
    header_line: u64,
    line: &'a str,
    line_start: usize,
    line_no: u64,
    spans: Vec<(usize, usize)>,
    scratch: String,
    in_scratch: bool,
}

/// The text of a file separated by `;` or by tabs as the lexer reads it, comma-separated:
/// when the header (the first line that is neither blank nor a comment) has no comma but
/// a `;` (else a tab), that separator becomes `,` outside quoted fields, and in a `;` file a
/// comma between two digits outside quotes becomes a decimal point (the decimal comma that
/// goes with `;` in many locales). Quoted fields and comment lines are left as they are, and
/// any other comma stays a comma (so unquoted text with a comma is a field too many, an
/// error, never silently changed). Byte for byte, so lines and fields keep their numbers in
/// the messages; a text whose header has a comma is returned as it is.
pub(crate) fn comma_separated(bytes: &[u8]) -> std::borrow::Cow<'_, [u8]> {
    let header = bytes
        .split(|&b| b == b'\n')
        .map(|l| l.trim_ascii())
        .find(|l| !l.is_empty() && !l.starts_with(b"#"))
        .unwrap_or_default();
    let separator = if header.contains(&b',') {
        None
    } else if header.contains(&b';') {
        Some(b';')
    } else if header.contains(&b'\t') {
        Some(b'\t')
    } else {
        None
    };
    let Some(d) = separator else {
        return std::borrow::Cow::Borrowed(bytes);
    };
    let mut out = bytes.to_vec();
    let (mut quoted, mut comment, mut line_start) = (false, false, true);
    for i in 0..bytes.len() {
        let b = bytes[i];
        if line_start && !quoted {
            comment = bytes[i..]
                .iter()
                .find(|c| !matches!(c, b' ' | b'\t' | b'\r'))
                .is_some_and(|&c| c == b'#');
        }
        line_start = b == b'\n';
        if comment {
            continue;
        }
        match b {
            b'"' => quoted = !quoted,
            _ if quoted => {}
            _ if b == d => out[i] = b',',
            b',' if d == b';'
                && i > 0
                && bytes[i - 1].is_ascii_digit()
                && bytes.get(i + 1).is_some_and(u8::is_ascii_digit) =>
            {
                out[i] = b'.'
            }
            _ => {}
        }
    }
    std::borrow::Cow::Owned(out)
}

/// Physical line (1-based) of byte `offset` in `bytes`.
fn line_of(bytes: &[u8], offset: usize) -> u64 {
    bytes[..offset].iter().filter(|&&b| b == b'\n').count() as u64 + 1
}

/// The high bit of every byte of `w` below `-` (0x2d): the bytes the lexer looks at
/// (`,`, `"`, newline) are among them; digits, letters, `-`, `.` and UTF-8 bytes are not.
/// The borrow of a marked byte can also mark a `-` just after it (a false candidate,
/// skipped when the byte is looked at); no byte below `-` is ever missed.
#[inline]
fn below_minus(w: u64) -> u64 {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    w.wrapping_sub(ONES * 0x2d) & !w & HIGH
}

/// The span `a..e` of `b` without ASCII blanks at either end.
#[inline]
fn trim(b: &[u8], mut a: usize, mut e: usize) -> (usize, usize) {
    while a < e && b[a].is_ascii_whitespace() {
        a += 1;
    }
    while e > a && b[e - 1].is_ascii_whitespace() {
        e -= 1;
    }
    (a, e)
}

impl<'a> Table<'a> {
    /// Checks the text, finds the header and reads the column names. Errors: not UTF-8
    /// (naming the line), no header, an empty or repeated column name.
    pub fn new(bytes: &'a [u8], file: &'a str) -> Result<Self> {
        let text = match std::str::from_utf8(bytes) {
            Ok(t) => t,
            Err(e) => {
                let at = e.valid_up_to();
                let start = bytes[..at]
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |p| p + 1);
                // Name the column when the header is above the bad line.
                let col = bytes[start..at].iter().filter(|&&b| b == b',').count();
                let field = Table::new(&bytes[..start], file)
                    .ok()
                    .and_then(|t| t.header.get(col).cloned())
                    .filter(|h| !h.is_empty());
                return Err(Error::input(
                    file,
                    Some(line_of(bytes, at)),
                    field.as_deref(),
                    format!(
                        "is not valid UTF-8 text (byte {} of the line); save the file as UTF-8",
                        at - start + 1
                    ),
                ));
            }
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut t = Table {
            file,
            text,
            pos: 0,
            lines_seen: 0,
            header: Vec::new(),
            header_line: 0,
            line: "",
            line_start: 0,
            line_no: 0,
            spans: Vec::new(),
            scratch: String::new(),
            in_scratch: false,
        };
        if !t.advance()? {
            return Err(Error::input(
                file,
                None,
                None,
                "is empty: expected a header line with the column names",
            ));
        }
        t.header_line = t.line_no;
        let n = t.spans.len();
        for i in 0..n {
            let name = t.field(i).to_owned();
            if let Some(j) = t.header.iter().position(|h| !name.is_empty() && *h == name) {
                return Err(Error::input(
                    file,
                    Some(t.line_no),
                    Some(&name),
                    format!(
                        "column appears twice in the header (columns {} and {})",
                        j + 1,
                        i + 1
                    ),
                ));
            }
            t.header.push(name);
        }
        Ok(t)
    }

    /// Line number of the header.
    #[cfg(test)]
    pub fn header_line(&self) -> u64 {
        self.header_line
    }

    /// The text of field `i` of the current row, without surrounding blanks or quotes.
    #[inline]
    pub fn field(&self, i: usize) -> &str {
        let (a, b) = self.spans[i];
        if self.in_scratch {
            &self.scratch[a..b]
        } else {
            &self.text[a..b]
        }
    }

    /// Reads the next non-blank, non-comment line and splits it: one pass over the bytes,
    /// eight at a time (only the bytes below `-` are looked at one by one), finds the end of
    /// the line and the commas; a line with a quote is
    /// split again by [`Self::split_quoted`].
    fn advance(&mut self) -> Result<bool> {
        let b = self.text.as_bytes();
        let n = b.len();
        while self.pos < n {
            let start = self.pos;
            self.lines_seen += 1;
            let mut i = start;
            while i < n && matches!(b[i], b' ' | b'\t' | b'\r') {
                i += 1;
            }
            if i == n || b[i] == b'\n' || b[i] == b'#' {
                self.pos = b[i..]
                    .iter()
                    .position(|&c| c == b'\n')
                    .map_or(n, |k| i + k + 1);
                continue;
            }
            self.spans.clear();
            self.in_scratch = false;
            let mut field = start;
            let mut quoted = false;
            let mut end = n;
            'line: {
                while let Some(word) = b.get(i..i + 8) {
                    let w = u64::from_le_bytes(word.try_into().unwrap_or([0; 8]));
                    let mut special = below_minus(w);
                    while special != 0 {
                        let at = i + (special.trailing_zeros() / 8) as usize;
                        match b[at] {
                            b',' => {
                                self.spans.push(trim(b, field, at));
                                field = at + 1;
                            }
                            b'\n' => {
                                end = at;
                                break 'line;
                            }
                            b'"' => quoted = true,
                            _ => {}
                        }
                        special &= special - 1;
                    }
                    i += 8;
                }
                while i < n {
                    match b[i] {
                        b',' => {
                            self.spans.push(trim(b, field, i));
                            field = i + 1;
                        }
                        b'\n' => {
                            end = i;
                            break;
                        }
                        b'"' => quoted = true,
                        _ => {}
                    }
                    i += 1;
                }
            }
            self.spans.push(trim(b, field, end));
            self.pos = if end < n { end + 1 } else { n };
            let line = &self.text[start..end];
            self.line = line.strip_suffix('\r').unwrap_or(line);
            self.line_start = start;
            self.line_no = self.lines_seen;
            if quoted {
                self.split_quoted()?;
            }
            return Ok(true);
        }
        Ok(false)
    }

    fn split_quoted(&mut self) -> Result<()> {
        self.spans.clear();
        let line = self.line;
        self.in_scratch = true;
        self.scratch.clear();
        let b = line.as_bytes();
        let n = b.len();
        let mut i = 0;
        loop {
            while i < n && (b[i] == b' ' || b[i] == b'\t') {
                i += 1;
            }
            let start = self.scratch.len();
            let field_no = self.spans.len() + 1;
            if i < n && b[i] == b'"' {
                i += 1;
                loop {
                    match b[i..].iter().position(|&c| c == b'"') {
                        None => {
                            return Err(self.error(
                                None,
                                format!(
                                    "field {field_no} opens a quote (\") that is not closed on this line"
                                ),
                            ));
                        }
                        Some(k) => {
                            let j = i + k;
                            self.scratch.push_str(&line[i..j]);
                            if j + 1 < n && b[j + 1] == b'"' {
                                self.scratch.push('"');
                                i = j + 2;
                            } else {
                                i = j + 1;
                                break;
                            }
                        }
                    }
                }
                while i < n && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                if i < n && b[i] != b',' {
                    return Err(self.error(
                        None,
                        format!("field {field_no} has text after its closing quote"),
                    ));
                }
            } else {
                let j = b[i..].iter().position(|&c| c == b',').map_or(n, |k| i + k);
                let part = line[i..j].trim_ascii();
                if part.contains('"') {
                    return Err(self.error(
                        None,
                        format!(
                            "field {field_no} has a quote (\") inside; quote the whole field and double inner quotes"
                        ),
                    ));
                }
                self.scratch.push_str(part);
                i = j;
            }
            self.spans.push((start, self.scratch.len()));
            if i >= n {
                break;
            }
            i += 1;
        }
        Ok(())
    }
}

impl Source for Table<'_> {
    fn origin(&self) -> Origin<'_> {
        Origin::File(self.file)
    }

    fn names(&self) -> Vec<&str> {
        self.header.iter().map(String::as_str).collect()
    }

    fn optional_column(&mut self, name: &'static str, _kind: Kind) -> Option<Col> {
        self.header
            .iter()
            .position(|h| h == name)
            .map(|index| Col { index, name })
    }

    fn header_error(&self, name: &str, message: String) -> Error {
        Error::input(self.file, Some(self.header_line), Some(name), message)
    }

    fn missing_column(&self, name: &'static str) -> Error {
        Error::input(
            self.file,
            Some(self.header_line),
            Some(name),
            format!(
                "column is missing from the header (found: {})",
                self.header.join(", ")
            ),
        )
    }

    /// Moves to the next data row; `Ok(false)` at the end of the file. A row whose number
    /// of fields differs from the header's is an error.
    fn next_row(&mut self) -> Result<bool> {
        if !self.advance()? {
            return Ok(false);
        }
        if self.spans.len() != self.header.len() {
            return Err(self.error(
                None,
                format!(
                    "row has {} fields but the header (line {}) has {}",
                    self.spans.len(),
                    self.header_line,
                    self.header.len()
                ),
            ));
        }
        Ok(true)
    }

    #[inline]
    fn cell(&self, c: Col) -> Cell<'_> {
        Cell::Text(self.field(c.index))
    }

    /// The physical line of the current row.
    fn at(&self) -> u64 {
        self.line_no
    }

    /// Estimated from the length of the current row (files write later rows with longer
    /// scan numbers, not shorter), taken as at least 20 bytes so that a very short first
    /// row cannot reserve several times the file's size.
    fn rows_left_estimate(&self) -> usize {
        (self.text.len() - self.line_start) / (self.pos - self.line_start).max(20) + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str) -> Vec<(u64, Vec<String>)> {
        let mut t = Table::new(text.as_bytes(), "t.csv").unwrap();
        let mut out = vec![(
            t.header_line(),
            (0..t.header.len()).map(|i| t.header[i].clone()).collect(),
        )];
        while t.next_row().unwrap() {
            out.push((
                t.at(),
                (0..t.header.len()).map(|i| t.field(i).to_owned()).collect(),
            ));
        }
        out
    }

    fn err(text: &[u8]) -> String {
        let r = Table::new(text, "t.csv").and_then(|mut t| {
            while t.next_row()? {}
            Ok(())
        });
        r.unwrap_err().to_string()
    }

    #[test]
    fn splits_trims_and_counts_physical_lines() {
        let r = rows("\u{feff}# c\r\na , b\r\n\r\n  # x\n1, \"q,\"\"x\"\" \" \n\t2 ,3\n");
        assert_eq!(r[0], (2, vec!["a".into(), "b".into()]));
        assert_eq!(r[1], (5, vec!["1".into(), "q,\"x\" ".into()]));
        assert_eq!(r[2], (6, vec!["2".into(), "3".into()]));
        assert_eq!(r.len(), 3);
    }

    /// Lines of every length (across the eight-byte words of the lexer): the fields are
    /// those of splitting each line at its commas and trimming blanks.
    #[test]
    fn long_and_short_lines_split_like_a_plain_split() {
        use proptest::prelude::*;
        let line = proptest::collection::vec(
            prop_oneof![
                Just('a'),
                Just('7'),
                Just(','),
                Just(' '),
                Just('\t'),
                Just('\r'),
                Just('\x0c'),
                Just('#')
            ],
            0..40,
        )
        .prop_map(|c| c.into_iter().collect::<String>());
        let config = ProptestConfig {
            cases: 500,
            failure_persistence: None,
            ..ProptestConfig::default()
        };
        proptest!(config, |(lines in proptest::collection::vec(line, 1..12), final_newline in any::<bool>())| {
            let mut text = lines.join("\n");
            if final_newline {
                text.push('\n');
            }
            let expected: Vec<(u64, Vec<String>)> = text
                .split('\n')
                .enumerate()
                .filter(|(_, l)| {
                    let l = l.trim_start_matches([' ', '\t', '\r']);
                    !l.is_empty() && !l.starts_with('#')
                })
                .map(|(i, l)| (i as u64 + 1, l.split(',').map(|f| f.trim_ascii().to_string()).collect()))
                .collect();
            let mut t = match Table::new(text.as_bytes(), "t.csv") {
                Ok(t) => t,
                Err(_) => {
                    // No header, or a name repeated in it.
                    let repeated = expected.first().is_some_and(|h| {
                        h.1.iter().enumerate().any(|(i, a)| !a.is_empty() && h.1[..i].contains(a))
                    });
                    prop_assert!(expected.is_empty() || repeated);
                    return Ok(());
                }
            };
            let mut got = vec![(t.header_line(), t.header.clone())];
            let width = t.header.len();
            loop {
                match t.next_row() {
                    Ok(true) => got.push((t.at(), (0..width).map(|i| t.field(i).to_owned()).collect())),
                    Ok(false) => break,
                    Err(e) => {
                        // A row of another width: the first such expected row.
                        let bad = expected.iter().skip(1).find(|r| r.1.len() != width).unwrap();
                        let prefix = format!("t.csv:{}: row has", bad.0);
                        prop_assert!(e.to_string().starts_with(&prefix), "{}", e);
                        let upto = expected.iter().position(|r| r.0 == bad.0).unwrap();
                        prop_assert_eq!(&got[..], &expected[..upto]);
                        return Ok(());
                    }
                }
            }
            // A repeated header name stops Table::new; otherwise all rows are read.
            prop_assert_eq!(got, expected);
        });
    }

    #[test]
    fn a_quote_belongs_to_its_own_line_only() {
        // Quotes just after a newline inside the same eight bytes, and just before one.
        for text in [
            "a,b\n1,2\n\"x\",3\n",
            "a,b\n12,3\n\"4\",5\n6,7\n",
            "ab,c\n1234567,8\n\"9\",\"0\"\n",
            "a,b\n1,\"234567\"\n8,9\n",
        ] {
            let r = rows(text);
            let plain: Vec<Vec<String>> = text
                .lines()
                .map(|l| {
                    l.split(',')
                        .map(|f| f.trim_matches('"').to_string())
                        .collect()
                })
                .collect();
            assert_eq!(
                r.iter().map(|x| x.1.clone()).collect::<Vec<_>>(),
                plain,
                "{text:?}"
            );
        }
    }

    #[test]
    fn semicolons_and_tabs_become_commas() {
        let semi = comma_separated(b"# note, with a comma\nscan;azimuth_deg\n1;-39,5\n");
        assert_eq!(&*semi, b"# note, with a comma\nscan,azimuth_deg\n1,-39.5\n");
        let tab = comma_separated(b"scan\tazimuth_deg\n1\t2.5\n");
        assert_eq!(&*tab, b"scan,azimuth_deg\n1,2.5\n");
        // Quoted text keeps its commas and semicolons; an unquoted comma in text stays a
        // comma (a field too many: an error, not a silent change); a tab file keeps commas.
        let quoted = comma_separated(b"id;x;note\n\"North, 2;b\";1,5;a,b\n");
        assert_eq!(&*quoted, b"id,x,note\n\"North, 2;b\",1.5,a,b\n");
        let tab = comma_separated(b"id\tx\nA\t1,5\n");
        assert_eq!(&*tab, b"id,x\nA,1,5\n");
        // A comma-separated header leaves the text as it is, `;` in a field too.
        let comma = b"id,note\nA,x;y\n";
        assert!(matches!(
            comma_separated(comma),
            std::borrow::Cow::Borrowed(_)
        ));
    }

    #[test]
    fn trailing_comma_is_an_empty_field() {
        let r = rows("a,b,\n1,2,\n");
        assert_eq!(r[1].1, vec!["1", "2", ""]);
    }

    #[test]
    fn reports_bad_text() {
        assert_eq!(
            err(b""),
            "t.csv: is empty: expected a header line with the column names"
        );
        assert_eq!(
            err(b"a,b\n1,2\n1\n"),
            "t.csv:3: row has 1 fields but the header (line 1) has 2"
        );
        assert_eq!(
            err(b"a,b\n1,2\n1,\xff\n"),
            "t.csv:3: b is not valid UTF-8 text (byte 3 of the line); save the file as UTF-8"
        );
        assert_eq!(
            err(b"a,\xc3\n1,2\n"),
            "t.csv:1: is not valid UTF-8 text (byte 3 of the line); save the file as UTF-8"
        );
        assert_eq!(
            err(b"a,a\n"),
            "t.csv:1: a column appears twice in the header (columns 1 and 2)"
        );
        assert_eq!(
            err(b"a,b\n\"1,2\n"),
            "t.csv:2: field 1 opens a quote (\") that is not closed on this line"
        );
        assert_eq!(
            err(b"a,b\n\"1\"x,2\n"),
            "t.csv:2: field 1 has text after its closing quote"
        );
        assert!(err(b"a,b\n1,x\"y\n").starts_with("t.csv:2: field 2 has a quote"));
    }
}

//! Generic parser of LAMMPS text dumps (`dump atom/custom/local`), one frame at a time.
//!
//! A frame is a block of `ITEM:` sections:
//!
//! ```text
//! ITEM: TIMESTEP                      (optionally preceded by ITEM: UNITS and ITEM: TIME)
//! <step>
//! ITEM: NUMBER OF ATOMS               ("NUMBER OF ENTRIES" for dump local)
//! <n>
//! ITEM: BOX BOUNDS ff ff ff           (triclinic: ITEM: BOX BOUNDS xy xz yz ff ff ff)
//! <xlo> <xhi>                         (triclinic: a third number, the tilt factor)
//! <ylo> <yhi>
//! <zlo> <zhi>
//! ITEM: ATOMS <column names...>       ("ITEM: ENTRIES ..." for dump local; trailing space allowed)
//! <n rows of numbers>
//! ```
//!
//! [`DumpReader::next_header`] reads the header of the next frame, then
//! [`DumpReader::for_each_row`] hands each row's selected values to a callback, in file order
//! (split on ASCII whitespace, `str::parse`, buffers reused: no allocation per row). The rows
//! are read in blocks and parsed in parallel (`lammps/row_block.rs`), with the errors of a
//! line-by-line parser. Line numbers are 1-based and tracked throughout so that every error
//! names its line.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::row_block::{RowBlock, BLOCK_ROWS};
use crate::error::IoError;
use crate::mercury::text::shorten;

/// Which kind of dump a frame comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DumpKind {
    /// Per-atom rows (`ITEM: NUMBER OF ATOMS`, `ITEM: ATOMS`).
    Atoms,
    /// Per-entry rows of `dump local` (`ITEM: NUMBER OF ENTRIES`, `ITEM: ENTRIES`).
    Entries,
}

/// The `ITEM: BOX BOUNDS` section.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxBounds {
    /// Lower bounds (x, y, z). For a triclinic box these are LAMMPS's bounding-box values.
    pub lo: [f64; 3],
    /// Upper bounds (x, y, z).
    pub hi: [f64; 3],
    /// The 2-letter boundary flags per axis (lower, upper), e.g. `pp`, `fs`; `ff` when the
    /// header gives none (very old LAMMPS).
    pub flags: [[u8; 2]; 3],
    /// Tilt factors (xy, xz, yz) of a triclinic box, `None` for an orthogonal box.
    pub tilt: Option<[f64; 3]>,
}

impl BoxBounds {
    /// Periodic flag per axis: both boundary flags are `p`.
    pub fn periodic(&self) -> [bool; 3] {
        self.flags.map(|f| f == [b'p', b'p'])
    }

    /// True for a triclinic box with a non-zero tilt factor.
    pub fn is_tilted(&self) -> bool {
        self.tilt.is_some_and(|t| t.iter().any(|&v| v != 0.0))
    }
}

/// The header of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct DumpHeader {
    /// The step (`ITEM: TIMESTEP`).
    pub step: i64,
    /// Line of the step value.
    pub step_line: usize,
    /// `ITEM: TIME`, when the dump has it (`dump_modify time yes`).
    pub time: Option<f64>,
    /// `ITEM: UNITS`, when the dump has it (`dump_modify units yes`).
    pub units: Option<String>,
    /// Atoms or entries.
    pub kind: DumpKind,
    /// Number of rows (`NUMBER OF ATOMS|ENTRIES`), as the header says.
    pub rows: usize,
    /// How many rows to reserve room for: `rows`, but never more than the rest of the file
    /// can hold (a row of c columns takes at least 2c bytes: c one-character numbers, c − 1
    /// separators and a newline), so a count like `1e12` cannot reserve memory the file
    /// does not back. Input of unknown length reserves at most [`UNKNOWN_LENGTH_ROWS`].
    pub capacity: usize,
    /// Box bounds.
    pub bounds: BoxBounds,
    /// Column names from `ITEM: ATOMS|ENTRIES`.
    pub columns: Vec<String>,
    /// Line of the `ITEM: ATOMS|ENTRIES` line.
    pub columns_line: usize,
}

impl DumpHeader {
    /// Index of the column named `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Line of row `k` (0-based) of this frame.
    pub fn row_line(&self, k: usize) -> usize {
        self.columns_line + 1 + k
    }
}

/// The most rows reserved ahead for input of unknown length (vectors grow past it as rows
/// arrive).
pub const UNKNOWN_LENGTH_ROWS: usize = 4096;

/// How a selected column is parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    /// A finite `f64` (NaN and infinities are errors).
    Float,
    /// A non-negative integer id (`u64`).
    Int,
}

/// Which columns of a header to parse, and into which slot of a row.
///
/// Float columns fill [`Row::floats`] in the order they were selected, integer columns
/// [`Row::ints`]; the other columns are only counted. A column may be selected both as a float
/// and as an integer.
#[derive(Clone, Debug, Default)]
pub struct RowSelection {
    /// Per header column: the float slot and the integer slot, if selected.
    slots: Vec<(Option<usize>, Option<usize>)>,
    n_float: usize,
    n_int: usize,
}

impl RowSelection {
    /// A selection over `n_columns` header columns that parses none of them.
    pub fn new(n_columns: usize) -> Self {
        RowSelection {
            slots: vec![(None, None); n_columns],
            n_float: 0,
            n_int: 0,
        }
    }

    /// Selects header column `column` as `kind`; returns its slot in [`Row::floats`] or
    /// [`Row::ints`]. Selecting a column again with the same kind returns its existing slot.
    ///
    /// # Panics
    /// If `column` is not below the `n_columns` given to [`RowSelection::new`] (a caller bug,
    /// never input-dependent: column indices come from the header).
    pub fn select(&mut self, column: usize, kind: ValueKind) -> usize {
        assert!(column < self.slots.len(), "column index {column} outside the header");
        let (fs, is) = &mut self.slots[column];
        match kind {
            ValueKind::Float => *fs.get_or_insert_with(|| {
                self.n_float += 1;
                self.n_float - 1
            }),
            ValueKind::Int => *is.get_or_insert_with(|| {
                self.n_int += 1;
                self.n_int - 1
            }),
        }
    }

    /// Number of header columns.
    pub fn n_columns(&self) -> usize {
        self.slots.len()
    }

    /// The float and integer slots of header column `column`.
    pub(super) fn slot(&self, column: usize) -> (Option<usize>, Option<usize>) {
        self.slots[column]
    }

    /// Number of selected float columns.
    pub(super) fn n_float(&self) -> usize {
        self.n_float
    }

    /// Number of selected integer columns.
    pub(super) fn n_int(&self) -> usize {
        self.n_int
    }
}

/// The parsed values of one row, handed to the callback of [`DumpReader::for_each_row`].
#[derive(Debug)]
pub struct Row<'a> {
    /// 0-based row index within the frame.
    pub index: usize,
    /// 1-based line number.
    pub line: usize,
    /// Selected float columns, in selection order.
    pub floats: &'a [f64],
    /// Selected integer columns, in selection order.
    pub ints: &'a [u64],
}

/// Streams the frames of one LAMMPS text dump.
pub struct DumpReader<R> {
    path: PathBuf,
    input: R,
    buf: String,
    line_no: usize,
    frames: usize,
    /// Rows of the last header not consumed yet (skipped by the next `next_header`).
    pending: Option<DumpHeader>,
    /// The row block's buffers, reused from frame to frame.
    block: RowBlock,
    /// Bytes not read yet, when the input's length is known.
    remaining: Option<u64>,
}

impl DumpReader<BufReader<File>> {
    /// Opens `path` for reading.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let file = File::open(path).map_err(|e| IoError::io(path, None, e))?;
        let len = file.metadata().map_err(|e| IoError::io(path, None, e))?.len();
        let mut r = DumpReader::new(path, BufReader::with_capacity(1 << 16, file));
        r.remaining = Some(len);
        Ok(r)
    }
}

impl<R: BufRead> DumpReader<R> {
    /// A reader of `input`; `path` is the name used in error messages.
    pub fn new(path: &Path, input: R) -> Self {
        DumpReader {
            path: path.to_path_buf(),
            input,
            buf: String::with_capacity(256),
            line_no: 0,
            frames: 0,
            pending: None,
            block: RowBlock::default(),
            remaining: None,
        }
    }

    /// A reader of `input` that holds `len` bytes (for [`DumpHeader::capacity`]).
    pub fn with_len(path: &Path, input: R, len: u64) -> Self {
        let mut r = DumpReader::new(path, input);
        r.remaining = Some(len);
        r
    }

    /// The file name used in error messages.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of frame headers read so far.
    pub fn frames_read(&self) -> usize {
        self.frames
    }

    /// Reads the next line into `self.buf`; false at end of file.
    fn read_line(&mut self) -> Result<bool, IoError> {
        self.buf.clear();
        let n = self
            .input
            .read_line(&mut self.buf)
            .map_err(|e| IoError::io(&self.path, Some(self.line_no + 1), e))?;
        if n == 0 {
            return Ok(false);
        }
        if let Some(r) = self.remaining.as_mut() {
            *r = r.saturating_sub(n as u64);
        }
        self.line_no += 1;
        Ok(true)
    }

    fn truncated(&self, step: Option<i64>, expected: impl Into<String>) -> IoError {
        IoError::TruncatedFrame {
            file: self.path.clone(),
            line: self.line_no,
            step,
            expected: expected.into(),
        }
    }

    fn malformed(&self, message: String) -> IoError {
        IoError::Malformed {
            file: self.path.clone(),
            line: self.line_no,
            message,
        }
    }

    fn missing_item(&self, item: &str) -> IoError {
        IoError::MissingItem {
            file: self.path.clone(),
            line: self.line_no,
            item: item.to_string(),
            found: shorten(self.buf.trim()),
        }
    }

    /// Reads a line that must exist (inside a frame).
    fn require_line(&mut self, step: Option<i64>, expected: &str) -> Result<(), IoError> {
        if self.read_line()? {
            Ok(())
        } else {
            Err(self.truncated(step, expected))
        }
    }

    /// Reads an `ITEM: <tag>...` line; returns the rest after the tag.
    fn require_item(&mut self, step: Option<i64>, tag: &str) -> Result<String, IoError> {
        self.require_line(step, format!("'ITEM: {tag}'").as_str())?;
        match item_rest(&self.buf, tag) {
            Some(rest) => Ok(rest.to_string()),
            None => Err(self.missing_item(tag)),
        }
    }

    /// Reads the header of the next frame; `Ok(None)` at the end of the file.
    ///
    /// Rows of the previous frame that were not read are skipped (and counted). Blank lines
    /// between frames and at the end are allowed. A file without any frame is
    /// [`IoError::EmptyFile`].
    pub fn next_header(&mut self) -> Result<Option<DumpHeader>, IoError> {
        if let Some(h) = self.pending.take() {
            self.skip_rows(&h)?;
        }
        // Skip blank lines before the frame.
        loop {
            if !self.read_line()? {
                if self.frames == 0 {
                    return Err(IoError::EmptyFile {
                        file: self.path.clone(),
                    });
                }
                return Ok(None);
            }
            if !self.buf.trim().is_empty() {
                break;
            }
        }
        let mut units = None;
        let mut time = None;
        // Optional UNITS and TIME items, then TIMESTEP.
        loop {
            if let Some(rest) = item_rest(&self.buf, "UNITS") {
                let _ = rest;
                self.require_line(None, "the units after 'ITEM: UNITS'")?;
                units = Some(self.buf.trim().to_string());
            } else if let Some(rest) = item_rest(&self.buf, "TIMESTEP") {
                let _ = rest;
                break;
            } else if item_rest(&self.buf, "TIME").is_some() {
                self.require_line(None, "the time after 'ITEM: TIME'")?;
                let v = self.buf.trim();
                time =
                    Some(v.parse::<f64>().map_err(|_| {
                        self.malformed(format!("ITEM: TIME: expected a number, found '{}'", shorten(v)))
                    })?);
            } else {
                return Err(self.missing_item("TIMESTEP"));
            }
            self.require_line(None, "'ITEM: TIMESTEP'")?;
        }
        self.require_line(None, "the step after 'ITEM: TIMESTEP'")?;
        let step_line = self.line_no;
        let step = {
            let v = self.buf.trim();
            v.parse::<i64>().map_err(|_| {
                self.malformed(format!(
                    "ITEM: TIMESTEP: expected an integer step, found '{}'",
                    shorten(v)
                ))
            })?
        };
        let s = Some(step);

        // NUMBER OF ATOMS | ENTRIES
        self.require_line(s, "'ITEM: NUMBER OF ATOMS' or 'ITEM: NUMBER OF ENTRIES'")?;
        let kind = if item_rest(&self.buf, "NUMBER OF ATOMS").is_some() {
            DumpKind::Atoms
        } else if item_rest(&self.buf, "NUMBER OF ENTRIES").is_some() {
            DumpKind::Entries
        } else {
            let what = if self.buf.contains("ENTRIES") {
                "NUMBER OF ENTRIES"
            } else {
                "NUMBER OF ATOMS"
            };
            return Err(self.missing_item(what));
        };
        let count_item = match kind {
            DumpKind::Atoms => "NUMBER OF ATOMS",
            DumpKind::Entries => "NUMBER OF ENTRIES",
        };
        self.require_line(s, format!("the row count after 'ITEM: {count_item}'").as_str())?;
        let rows = {
            let v = self.buf.trim();
            v.parse::<usize>().map_err(|_| {
                self.malformed(format!(
                    "ITEM: {count_item}: expected a non-negative integer, found '{}'",
                    shorten(v)
                ))
            })?
        };

        // BOX BOUNDS
        let flags_text = self.require_item(s, "BOX BOUNDS")?;
        let bounds = self.read_bounds(s, &flags_text)?;

        // ATOMS | ENTRIES
        let cols_item = match kind {
            DumpKind::Atoms => "ATOMS",
            DumpKind::Entries => "ENTRIES",
        };
        self.require_line(s, format!("'ITEM: {cols_item} <column names>'").as_str())?;
        let names = match item_rest(&self.buf, "ATOMS").or_else(|| item_rest(&self.buf, "ENTRIES")) {
            Some(rest) => rest,
            None => return Err(self.missing_item(cols_item)),
        };
        let columns: Vec<String> = names.split_ascii_whitespace().map(str::to_string).collect();
        if columns.is_empty() {
            return Err(self.malformed(format!("ITEM: {cols_item}: no column names")));
        }
        let fit = match self.remaining {
            Some(left) => usize::try_from((left + 1) / (2 * columns.len() as u64)).unwrap_or(usize::MAX),
            None => UNKNOWN_LENGTH_ROWS,
        };
        let header = DumpHeader {
            step,
            step_line,
            time,
            units,
            kind,
            rows,
            capacity: rows.min(fit),
            bounds,
            columns,
            columns_line: self.line_no,
        };
        self.frames += 1;
        self.pending = Some(header.clone());
        Ok(Some(header))
    }

    fn read_bounds(&mut self, step: Option<i64>, flags_text: &str) -> Result<BoxBounds, IoError> {
        let words: Vec<&str> = flags_text.split_ascii_whitespace().collect();
        let (triclinic, flag_words) = match words.as_slice() {
            ["xy", "xz", "yz", rest @ ..] => (true, rest.to_vec()),
            rest => (false, rest.to_vec()),
        };
        let mut flags = [[b'f', b'f']; 3];
        if !flag_words.is_empty() {
            if flag_words.len() != 3 || flag_words.iter().any(|w| w.len() != 2) {
                return Err(self.malformed(format!(
                    "ITEM: BOX BOUNDS: expected three 2-letter boundary flags (e.g. 'pp ff fs'), found '{}'",
                    shorten(flags_text.trim())
                )));
            }
            for (a, w) in flag_words.iter().enumerate() {
                let b = w.as_bytes();
                for (k, &c) in b.iter().enumerate() {
                    if !matches!(c, b'p' | b'f' | b's' | b'm') {
                        return Err(self.malformed(format!(
                            "ITEM: BOX BOUNDS: boundary flag '{w}' is not made of p, f, s, m"
                        )));
                    }
                    flags[a][k] = c;
                }
            }
        }
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        let mut tilt = [0.0; 3];
        let want = if triclinic { 3 } else { 2 };
        for a in 0..3 {
            self.require_line(step, "three lines of box bounds after 'ITEM: BOX BOUNDS'")?;
            let mut vals = [0.0; 3];
            let mut n = 0;
            for tok in self.buf.split_ascii_whitespace() {
                if n < 3 {
                    vals[n] = match tok.parse::<f64>() {
                        Ok(v) if v.is_finite() => v,
                        _ => {
                            return Err(self.malformed(format!(
                                "ITEM: BOX BOUNDS: expected a finite number, found '{}'",
                                shorten(tok)
                            )))
                        }
                    };
                }
                n += 1;
            }
            if n != want {
                let what = if triclinic { "lo hi tilt" } else { "lo hi" };
                return Err(self.malformed(format!(
                    "ITEM: BOX BOUNDS: expected {want} numbers ({what}) for axis {}, found {n}",
                    ["x", "y", "z"][a]
                )));
            }
            lo[a] = vals[0];
            hi[a] = vals[1];
            tilt[a] = vals[2];
        }
        Ok(BoxBounds {
            lo,
            hi,
            flags,
            tilt: triclinic.then_some(tilt),
        })
    }

    fn skip_rows(&mut self, header: &DumpHeader) -> Result<(), IoError> {
        for k in 0..header.rows {
            if !self.read_line()? {
                return Err(self.truncated(Some(header.step), format!("{} rows, found {k}", header.rows)));
            }
        }
        Ok(())
    }

    /// Reads the rows of the frame whose header was just returned by [`Self::next_header`],
    /// parsing the columns of `selection` and calling `f` once per row.
    ///
    /// Errors: [`IoError::TruncatedFrame`], [`IoError::ColumnCount`],
    /// [`IoError::InvalidNumber`], [`IoError::NotANumber`], [`IoError::Infinite`], and any
    /// error `f` returns.
    ///
    /// # Panics
    /// If `selection` was not built for this header's number of columns.
    pub fn for_each_row<F>(&mut self, header: &DumpHeader, selection: &RowSelection, mut f: F) -> Result<(), IoError>
    where
        F: FnMut(Row<'_>) -> Result<(), IoError>,
    {
        assert_eq!(
            selection.n_columns(),
            header.columns.len(),
            "row selection built for another header"
        );
        match &self.pending {
            Some(p) if p.step_line == header.step_line => {}
            _ => {
                return Err(self.malformed(format!(
                    "rows of the frame at step {} were already read (reader misuse)",
                    header.step
                )))
            }
        }
        self.pending = None;
        let mut block = std::mem::take(&mut self.block);
        let result = self.rows_in_blocks(header, selection, &mut block, &mut f);
        self.block = block;
        result
    }

    /// The body of [`Self::for_each_row`]: block after block (`row_block.rs`), the rows
    /// handed to `f` in file order up to the first error.
    fn rows_in_blocks<F>(
        &mut self,
        header: &DumpHeader,
        selection: &RowSelection,
        block: &mut RowBlock,
        f: &mut F,
    ) -> Result<(), IoError>
    where
        F: FnMut(Row<'_>) -> Result<(), IoError>,
    {
        let mut k = 0;
        while k < header.rows {
            let read = block.read(&mut self.input, (header.rows - k).min(BLOCK_ROWS));
            if let Some(r) = self.remaining.as_mut() {
                *r = r.saturating_sub(read.bytes);
            }
            let first_line = self.line_no + 1;
            let (good, parse_error) = block.parse(&self.path, first_line, header, selection);
            for r in 0..good {
                let (floats, ints) = block.values(r);
                f(Row {
                    index: k + r,
                    line: first_line + r,
                    floats,
                    ints,
                })?;
            }
            if let Some(e) = parse_error {
                self.line_no += good + 1;
                return Err(e);
            }
            self.line_no += read.lines;
            k += read.lines;
            if let Some(e) = read.error {
                return Err(IoError::io(&self.path, Some(self.line_no + 1), e));
            }
            if read.end_of_input && k < header.rows {
                return Err(self.truncated(Some(header.step), format!("{} rows, found {k}", header.rows)));
            }
        }
        Ok(())
    }
}

/// The text after `ITEM: <tag>` when `line` is that item (the tag followed by whitespace or
/// the end of the line); `None` otherwise.
fn item_rest<'a>(line: &'a str, tag: &str) -> Option<&'a str> {
    let rest = line.trim_start().strip_prefix("ITEM:")?.trim_start();
    let rest = rest.strip_prefix(tag)?;
    if rest.is_empty() || rest.starts_with(|c: char| c.is_ascii_whitespace()) {
        Some(rest)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::super::row_block::TASK_ROWS;
    use super::*;

    const FRAME: &str = "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp ff fs\n0 1\n0 2\n0 3\nITEM: ENTRIES a b c \n1 2.5 3\n4 5.5 6\n";

    fn reader(text: &str) -> DumpReader<&[u8]> {
        DumpReader::new(Path::new("t.dump"), text.as_bytes())
    }

    // Proves: the generic parser reads a header (trailing space after the column names, flags,
    // entries kind), the selected columns of each row with their line numbers, and stops
    // cleanly at the end of the file.
    #[test]
    fn parses_header_and_rows() {
        let text = format!("{FRAME}\n{FRAME}");
        let mut r = reader(&text);
        for frame in 0..2 {
            let h = r.next_header().unwrap().unwrap();
            assert_eq!(h.step, 7);
            assert_eq!(h.kind, DumpKind::Entries);
            assert_eq!(h.columns, ["a", "b", "c"]);
            assert_eq!(h.bounds.periodic(), [true, false, false]);
            assert_eq!(h.bounds.hi, [1.0, 2.0, 3.0]);
            let mut sel = RowSelection::new(3);
            let c = sel.select(2, ValueKind::Float);
            let a = sel.select(0, ValueKind::Int);
            let mut got = Vec::new();
            r.for_each_row(&h, &sel, |row| {
                got.push((row.line, row.ints[a], row.floats[c]));
                Ok(())
            })
            .unwrap();
            let base = if frame == 0 { 0 } else { 12 };
            assert_eq!(got, [(base + 10, 1, 3.0), (base + 11, 4, 6.0)]);
        }
        assert!(r.next_header().unwrap().is_none());
    }

    // Proves: unread rows are skipped by next_header, and a triclinic header is read with its
    // tilt factors.
    #[test]
    fn skips_rows_and_reads_tilt() {
        let tri = "ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 1 0.5\n0 1 0\n0 1 0\nITEM: ATOMS id\n1\n";
        let text = format!("{tri}{tri}");
        let mut r = reader(&text);
        let h = r.next_header().unwrap().unwrap();
        assert_eq!(h.bounds.tilt, Some([0.5, 0.0, 0.0]));
        assert!(h.bounds.is_tilted());
        let h2 = r.next_header().unwrap().unwrap();
        assert_eq!(h2.step_line, 12);
        assert!(r.next_header().unwrap().is_none());
    }

    // Proves: NaN written as "nan" / "-nan" and infinities are recognised as such, not as
    // "non-numeric", so the message says what is wrong.
    #[test]
    fn nan_and_inf_tokens() {
        for (tok, want) in [
            ("nan", "NaN"),
            ("-nan", "NaN"),
            ("inf", "infinite"),
            ("-inf", "infinite"),
            ("x1", "expected a number"),
        ] {
            let text = FRAME.replace("2.5", tok);
            let mut r = reader(&text);
            let h = r.next_header().unwrap().unwrap();
            let mut sel = RowSelection::new(3);
            sel.select(1, ValueKind::Float);
            let err = r.for_each_row(&h, &sel, |_| Ok(())).unwrap_err().to_string();
            assert!(
                err.contains(want) && err.contains("t.dump:10:") && err.contains("'b'"),
                "{tok}: {err}"
            );
        }
    }

    /// A dump of `rows` rows `id x y` (id = k + 1, x = k / 4, y = 1) with `bad` replacing the
    /// x of the given rows; row k is on line 10 + k.
    fn big_dump(rows: usize, header_rows: usize, bad: &[(usize, &str)]) -> String {
        let mut text = format!(
            "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n{header_rows}\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y\n"
        );
        for k in 0..rows {
            match bad.iter().find(|(row, _)| *row == k) {
                Some((_, line)) => text.push_str(line),
                None => text.push_str(&format!("{} {} 1", k + 1, k as f64 / 4.0)),
            }
            text.push('\n');
        }
        text
    }

    /// Reads every row of `text`'s one frame on a two-thread pool (the blocks' tasks in
    /// parallel) and on a one-thread pool (in order, on the calling thread); checks that both
    /// see the same; returns the rows seen (line, id, x) and the error, if any. `stop_at`
    /// makes the callback fail at that row index.
    fn read_all(text: &str, stop_at: Option<usize>) -> (Vec<(usize, u64, f64)>, Option<String>) {
        let two = read_all_on(2, text, stop_at);
        assert_eq!(read_all_on(1, text, stop_at), two, "one thread against two");
        two
    }

    fn read_all_on(threads: usize, text: &str, stop_at: Option<usize>) -> (Vec<(usize, u64, f64)>, Option<String>) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut r = reader(text);
            let h = r.next_header().unwrap().unwrap();
            let mut sel = RowSelection::new(3);
            let id = sel.select(0, ValueKind::Int);
            let x = sel.select(1, ValueKind::Float);
            let mut seen = Vec::new();
            let result = r.for_each_row(&h, &sel, |row| {
                if Some(row.index) == stop_at {
                    return Err(IoError::Malformed {
                        file: "callback".into(),
                        line: row.line,
                        message: "stopped by the callback".into(),
                    });
                }
                seen.push((row.line, row.ints[id], row.floats[x]));
                Ok(())
            });
            (seen, result.err().map(|e| e.to_string()))
        })
    }

    // Proves: rows parsed in parallel blocks reach the callback in file order with their own
    // lines and values, across tasks and blocks (15 424 rows: four blocks, 31 tasks, the last
    // block and its last task short).
    #[test]
    fn parallel_blocks_keep_file_order() {
        let rows = 3 * BLOCK_ROWS + 6 * TASK_ROWS + 64;
        let (seen, err) = read_all(&big_dump(rows, rows, &[]), None);
        assert_eq!(err, None);
        assert_eq!(seen.len(), rows);
        for (k, &(line, id, x)) in seen.iter().enumerate() {
            assert_eq!((line, id, x), (10 + k, k as u64 + 1, k as f64 / 4.0), "row {k}");
        }
    }

    // Proves: with bad rows in a middle task and in a later one (and in a later block), the
    // error is the first bad row in file order, named by its line and column, and exactly the
    // rows before it reached the callback; an error the callback returns for an earlier row
    // wins over a parse error further on, as when rows were parsed one after the other.
    #[test]
    fn parallel_blocks_report_the_first_bad_row() {
        let rows = 3 * BLOCK_ROWS + 6 * TASK_ROWS + 64;
        // The first block: task 3 (a bad number) and task 6 (a short row); the second (NaN).
        let first = 3 * TASK_ROWS + 100;
        let bad = [
            (first, "1637 x1 1"),
            (6 * TASK_ROWS + 5, "3078 2"),
            (BLOCK_ROWS + 2 * TASK_ROWS + 9, "5130 nan 1"),
        ];
        let (seen, err) = read_all(&big_dump(rows, rows, &bad), None);
        let err = err.expect("a bad row is an error");
        assert!(
            err.contains(&format!("t.dump:{}:", 10 + first)) && err.contains("'x'") && err.contains("'x1'"),
            "{err}"
        );
        assert_eq!(seen.len(), first);
        assert_eq!(seen.last().map(|s| s.0), Some(9 + first));

        // Only the later two: the short row, in its task's middle.
        let (seen, err) = read_all(&big_dump(rows, rows, &bad[1..]), None);
        let err = err.expect("a short row is an error");
        let line = 10 + bad[1].0;
        assert!(
            err.contains(&format!("t.dump:{line}:")) && err.contains("expected 3 columns"),
            "{err}"
        );
        assert_eq!(seen.len(), bad[1].0);

        // Only the last, in the second block.
        let (seen, err) = read_all(&big_dump(rows, rows, &bad[2..]), None);
        let err = err.expect("NaN is an error");
        assert!(
            err.contains(&format!("t.dump:{}:", 10 + bad[2].0)) && err.contains("NaN"),
            "{err}"
        );
        assert_eq!(seen.len(), bad[2].0);

        // The callback's error at an earlier row wins.
        let (seen, err) = read_all(&big_dump(rows, rows, &bad), Some(1_000));
        let err = err.expect("the callback's error");
        assert!(
            err.contains("callback:1010:") && err.contains("stopped by the callback"),
            "{err}"
        );
        assert_eq!(seen.len(), 1_000);
    }

    // Proves: a header that promises more rows than the file holds is a truncated frame that
    // counts the rows actually there, after every one of them was handed over; a bad row
    // before the end is reported instead; a count of 10^12 rows reserves nothing (the blocks
    // hold what was read).
    #[test]
    fn parallel_blocks_count_the_rows_present() {
        let rows = BLOCK_ROWS + 300;
        let (seen, err) = read_all(&big_dump(rows, rows + 5, &[]), None);
        let err = err.expect("missing rows are an error");
        assert!(err.contains(&format!("{} rows, found {rows}", rows + 5)), "{err}");
        assert_eq!(seen.len(), rows);
        let (_, err) = read_all(&big_dump(rows, rows + 5, &[(rows - 2, "1 y 2")]), None);
        let err = err.expect("a bad row is an error");
        assert!(
            err.contains(&format!("t.dump:{}:", 8 + rows)) && err.contains("'y'") && err.contains("'x'"),
            "{err}"
        );
        let (seen, err) = read_all(&big_dump(3, 1_000_000_000_000, &[]), None);
        assert!(err.expect("truncated").contains("1000000000000 rows, found 3"));
        assert_eq!(seen.len(), 3);
    }
}

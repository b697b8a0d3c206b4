//! `fields.csv`: `#` comment lines (kernel, parameters, units, stress convention), one header
//! line of column names, then one row per (time, probe). [`write_fields_csv`] writes it,
//! [`read_fields_csv`] reads it back (and any table of that layout, such as `discharge.csv`).
//!
//! Files are written to a temporary file beside the target and renamed into place, so an
//! interrupted run never leaves a half-written table under the final name.
//!
//! The values are written at the chosen [`TextPrecision`] in `{:e}`'s layout
//! ([`crate::float_text`]; `double`, the default, is `format!("{v:e}")`'s text but for exact
//! decimal ties, `nan` for NaN). Rows are formatted in parallel, [`ROWS_PER_CHUNK`] to a task,
//! and written in order in groups of [`CHUNKS_IN_FLIGHT`] chunks, one group written while the
//! next is formatted, so the text in memory stays bounded (two groups) whatever the table's
//! size.

use crate::error::IoError;
use crate::float_text::{write_number, TextPrecision, MAX_NUMBER_LEN, NUMBER_SLOT};
use grainfield_core::FieldTable;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Rows one task formats: large enough that the task overhead (a few µs) is below 1 % of the
/// formatting (≈ 1 µs a row of 40 values), small enough that two cores get many tasks.
pub const ROWS_PER_CHUNK: usize = 512;

/// Chunks formatted before they are written: bounds the text held in memory to about
/// `2 × CHUNKS_IN_FLIGHT × ROWS_PER_CHUNK` rows (two groups, ≈ 5 MB at 46 columns). Small
/// enough that the buffers are reused from group to group (no fresh pages to fault in) and
/// that writing one group overlaps formatting the next for most of the table.
pub const CHUNKS_IN_FLIGHT: usize = 8;

/// Writes `table` with the given comment lines (without the leading `# `), every value at full
/// (shortest round-trip) precision.
pub fn write_fields_csv(path: &Path, table: &FieldTable, comments: &[String]) -> Result<(), IoError> {
    write_fields_csv_at(path, table, comments, TextPrecision::Double)
}

/// Writes `table` with the given comment lines, each value at `precision`.
pub fn write_fields_csv_at(
    path: &Path,
    table: &FieldTable,
    comments: &[String],
    precision: TextPrecision,
) -> Result<(), IoError> {
    write_atomically(path, |w| {
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        writeln!(w, "{}", table.columns.join(","))?;
        write_rows(w, &table.rows, precision)
    })
}

/// Writes `rows` as CSV lines (comma-separated values at `precision`, each line ended by
/// `\n`) to `w`: formatted in parallel chunks, written in order (module head). With more
/// than one rayon thread, the calling thread writes a group while the pool formats the next.
pub fn write_rows(w: &mut dyn std::io::Write, rows: &[Vec<f64>], precision: TextPrecision) -> std::io::Result<()> {
    let overlap = rayon::current_num_threads() > 1;
    let mut groups = rows.chunks(ROWS_PER_CHUNK * CHUNKS_IN_FLIGHT);
    let Some(first) = groups.next() else {
        return Ok(());
    };
    let mut current = TextGroup::default();
    let mut next = TextGroup::default();
    current.format(first, precision);
    for group in groups {
        if overlap {
            let mut written = Ok(());
            rayon::in_place_scope(|s| {
                s.spawn(|_| next.format(group, precision));
                written = current.write(w);
            });
            written?;
        } else {
            current.write(w)?;
            next.format(group, precision);
        }
        std::mem::swap(&mut current, &mut next);
    }
    current.write(w)
}

/// The text of one group of rows: one buffer per chunk, kept from group to group.
#[derive(Default)]
struct TextGroup {
    /// Per chunk: its buffer and the length of its text.
    chunks: Vec<(Vec<u8>, usize)>,
}

impl TextGroup {
    /// Formats `rows`, [`ROWS_PER_CHUNK`] to a parallel task.
    fn format(&mut self, rows: &[Vec<f64>], precision: TextPrecision) {
        let n = rows.len().div_ceil(ROWS_PER_CHUNK);
        self.chunks.resize_with(n.max(self.chunks.len()), Default::default);
        self.chunks[..n]
            .par_iter_mut()
            .zip(rows.par_chunks(ROWS_PER_CHUNK))
            .for_each(|((buffer, len), chunk)| *len = rows_text(chunk, precision, buffer));
        self.chunks.truncate(n);
    }

    fn write(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        for (buffer, len) in &self.chunks {
            w.write_all(&buffer[..*len])?;
        }
        Ok(())
    }
}

/// Writes the lines of `rows`, comma-separated, each ended by `\n`, to the start of `out`
/// (grown when too short, never shrunk); returns their length. Each value is written as a
/// whole [`NUMBER_SLOT`] and the next one starts after its text, so no copy depends on a
/// value's length.
fn rows_text(rows: &[Vec<f64>], precision: TextPrecision, out: &mut Vec<u8>) -> usize {
    let values: usize = rows.iter().map(Vec::len).sum();
    // A value and its separator take at most MAX_NUMBER_LEN + 1 bytes; an empty row its `\n`.
    let bound = values * (MAX_NUMBER_LEN + 1) + rows.len() + NUMBER_SLOT;
    if out.len() < bound {
        out.resize(bound, 0);
    }
    let mut buffer = zmij::Buffer::new();
    let mut pos = 0;
    for row in rows {
        if row.is_empty() {
            out[pos] = b'\n';
            pos += 1;
            continue;
        }
        for &v in row {
            let slot: &mut [u8; NUMBER_SLOT] = (&mut out[pos..pos + NUMBER_SLOT]).try_into().expect("slot");
            let n = write_number(slot, v, precision, &mut buffer);
            slot[n] = b',';
            pos += n + 1;
        }
        out[pos - 1] = b'\n';
    }
    pos
}

/// A table read back from a file of the `fields.csv` layout: the `#` comment lines (without
/// the leading `# `) and the table of columns and rows (`nan` for NaN). The file does not say
/// which columns form a field, so `table.fields` is empty; look columns up by name.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    /// The comment lines, in file order, without the leading `# ` (or `#`).
    pub comments: Vec<String>,
    /// The header's column names (trimmed) and the rows, each as long as the header.
    pub table: FieldTable,
}

/// Reads a table of the layout [`write_fields_csv`] writes: `#` comment lines, one header line
/// of comma-separated column names, then rows of numbers. Blank lines are skipped. Every row
/// must have as many values as the header has names; errors name the file and the 1-based line.
pub fn read_fields_csv(path: &Path) -> Result<CsvTable, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, None, e))?;
    let file = || PathBuf::from(path);
    let mut comments = Vec::new();
    let mut table = FieldTable {
        columns: Vec::new(),
        rows: Vec::new(),
        fields: Vec::new(),
    };
    let mut header_line = None;
    let mut last_line = 0;
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        last_line = n;
        if let Some(c) = line.strip_prefix('#') {
            comments.push(c.strip_prefix(' ').unwrap_or(c).to_string());
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        let Some(header) = header_line else {
            table.columns = line.split(',').map(|c| c.trim().to_string()).collect();
            header_line = Some(n);
            continue;
        };
        let values: Vec<&str> = line.split(',').collect();
        if values.len() != table.columns.len() {
            return Err(IoError::ColumnCount {
                file: file(),
                line: n,
                header_line: header,
                expected: table.columns.len(),
                found: values.len(),
            });
        }
        let row = values
            .iter()
            .zip(&table.columns)
            .map(|(v, column)| {
                v.trim().parse::<f64>().map_err(|_| IoError::InvalidNumber {
                    file: file(),
                    line: n,
                    column: column.clone(),
                    expected: "a number",
                    found: v.trim().to_string(),
                })
            })
            .collect::<Result<Vec<f64>, IoError>>()?;
        table.rows.push(row);
    }
    if header_line.is_none() {
        return Err(IoError::Malformed {
            file: file(),
            line: last_line.max(1),
            message: "no header line of column names: the file holds only comments or blank lines".into(),
        });
    }
    Ok(CsvTable { comments, table })
}

/// The one atomic writer, here too because callers of the `fields.csv` writer use it for
/// their own tables.
pub use crate::atomic::write_atomically;

#[cfg(test)]
mod tests {
    use super::*;
    use grainfield_core::FieldColumns;

    /// What `write_fields_csv` writes, `read_fields_csv` reads back: comments, columns and
    /// every value (NaN as NaN, the rest to the last bit, since `{:e}` is round-trip exact).
    #[test]
    fn fields_csv_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fields.csv");
        let table = FieldTable {
            columns: ["t", "x", "rho", "phi"].map(String::from).to_vec(),
            rows: vec![
                vec![0.5, -1.25, 1.0 / 3.0, 0.625],
                vec![0.5, 2.0e-300, 0.0, f64::NAN],
                vec![1.0e5, 7.0, 123456.789, -0.1],
            ],
            fields: [("rho", 2), ("phi", 3)]
                .map(|(name, start)| FieldColumns {
                    name: name.into(),
                    start,
                    width: 1,
                })
                .to_vec(),
        };
        let comments = vec!["kernel: johnson-sb L = 4".to_string(), "units: paper".to_string()];
        write_fields_csv(&path, &table, &comments).unwrap();
        let back = read_fields_csv(&path).unwrap();
        assert_eq!(back.comments, comments);
        assert_eq!(back.table.columns, table.columns);
        assert_eq!(back.table.rows.len(), table.rows.len());
        for (a, b) in back.table.rows.iter().zip(&table.rows) {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b) {
                assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{x} vs {y}");
            }
        }
        assert_eq!(back.table.values("rho").unwrap()[0], 1.0 / 3.0);
        assert_eq!(back.table.values("T"), None);
    }

    /// Bad rows are errors that name the file and the line, never panics.
    #[test]
    fn fields_csv_errors_name_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.csv");
        let read_back = |text: &str| {
            std::fs::write(&path, text).unwrap();
            read_fields_csv(&path).unwrap_err().to_string()
        };
        let e = read_back("# c\nt,x\n1,2\n3\n");
        assert!(e.contains("bad.csv:4") && e.contains("expected 2 columns"), "{e}");
        let e = read_back("t,x\n1,abc\n");
        assert!(
            e.contains("bad.csv:2") && e.contains("column 'x'") && e.contains("'abc'"),
            "{e}"
        );
        let e = read_back("# only a comment\n");
        assert!(e.contains("bad.csv:1") && e.contains("no header"), "{e}");
        let e = read_fields_csv(&dir.path().join("missing.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.csv"), "{e}");
    }

    /// Proves: rows written in groups (more than two, the last one short), with one thread
    /// and with the writing overlapping the formatting on two, are std's `{:e}` text joined
    /// by commas, line for line: the chunk buffers reused from group to group keep no stale
    /// bytes, empty rows are empty lines, and non-finite values are `inf`, `-inf`, `nan`.
    #[test]
    fn rows_in_groups_are_std_text_in_order() {
        let mut rng = grainfield_testkit::Rng::new(21);
        let n_rows = 2 * ROWS_PER_CHUNK * CHUNKS_IN_FLIGHT + 3 * ROWS_PER_CHUNK + 17;
        let rows: Vec<Vec<f64>> = (0..n_rows)
            .map(|k| match k % 997 {
                // Rows of other lengths: empty, one value, non-finite and signed zeros.
                5 => Vec::new(),
                6 => vec![1.0],
                7 => vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0, 1e20, -1.5e300],
                // Field-like values (10^-20 … 10^6: no exact decimal ties, float_text's head).
                _ => (0..(k % 7 + 2))
                    .map(|_| rng.normal() * 10f64.powi((rng.next_u64() % 27) as i32 - 20))
                    .collect(),
            })
            .collect();
        let mut expected = String::new();
        for row in &rows {
            let texts: Vec<String> = row
                .iter()
                .map(|v| {
                    if v.is_nan() {
                        "nan".to_string()
                    } else {
                        format!("{v:e}")
                    }
                })
                .collect();
            expected.push_str(&texts.join(","));
            expected.push('\n');
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut out = Vec::new();
            pool.install(|| write_rows(&mut out, &rows, TextPrecision::Double))
                .unwrap();
            let got = String::from_utf8(out).unwrap();
            for (k, (a, b)) in got.lines().zip(expected.lines()).enumerate() {
                assert_eq!(a, b, "{threads} threads, row {k}");
            }
            assert_eq!(got.len(), expected.len(), "{threads} threads");
        }
    }
}

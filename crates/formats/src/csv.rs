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
//! and written in order, at most [`CHUNKS_IN_FLIGHT`] chunks at a time, so the text in memory
//! stays bounded whatever the table's size.

use crate::error::IoError;
use crate::float_text::{push_number, TextPrecision};
use grainfield_core::FieldTable;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Rows one task formats: large enough that the task overhead (a few µs) is below 1 % of the
/// formatting (≈ 1 µs a row of 40 values), small enough that two cores get many tasks.
pub const ROWS_PER_CHUNK: usize = 512;

/// Chunks formatted before they are written: bounds the text held in memory to about
/// `CHUNKS_IN_FLIGHT × ROWS_PER_CHUNK` rows (≈ 30 MB at 64 columns).
pub const CHUNKS_IN_FLIGHT: usize = 64;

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
/// `\n`) to `w`: formatted in parallel chunks, written in order (module head).
pub fn write_rows(w: &mut dyn std::io::Write, rows: &[Vec<f64>], precision: TextPrecision) -> std::io::Result<()> {
    for group in rows.chunks(ROWS_PER_CHUNK * CHUNKS_IN_FLIGHT) {
        let texts: Vec<Vec<u8>> = group
            .par_chunks(ROWS_PER_CHUNK)
            .map(|chunk| rows_text(chunk, precision))
            .collect();
        for text in &texts {
            w.write_all(text)?;
        }
    }
    Ok(())
}

/// The lines of `rows`, comma-separated, each ended by `\n`.
fn rows_text(rows: &[Vec<f64>], precision: TextPrecision) -> Vec<u8> {
    let values: usize = rows.iter().map(Vec::len).sum();
    let mut out = Vec::with_capacity(24 * values + rows.len());
    let mut buffer = zmij::Buffer::new();
    for row in rows {
        for (k, &v) in row.iter().enumerate() {
            if k > 0 {
                out.push(b',');
            }
            push_number(&mut out, v, precision, &mut buffer);
        }
        out.push(b'\n');
    }
    out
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
}

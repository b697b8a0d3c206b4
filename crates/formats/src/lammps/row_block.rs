//! The rows of a dump frame read in blocks and parsed in parallel.
//!
//! [`DumpReader::for_each_row`](super::DumpReader::for_each_row) reads at most
//! [`BLOCK_ROWS`] lines (or a little over [`BLOCK_BYTES`]) of the frame into one buffer, cuts
//! them into tasks of [`TASK_ROWS`] lines, parses the tasks on rayon's pool and then hands the
//! rows to its callback in file order, block after block. So the memory held is one block,
//! whatever the header's row count says, and the text is never trusted beyond the bytes read.
//!
//! Errors are the serial parser's, exactly: each task stops at its first bad line, and the
//! block's error is the one of the first task in file order that has one
//! ([`rayon::iter::ParallelIterator::find_first`]). The rows before it still reach the callback
//! first, so an error the callback returns for an earlier row wins, as it did when rows were
//! parsed one after the other.

use std::io::BufRead;
use std::path::Path;

use rayon::prelude::*;

use super::dump::{DumpHeader, RowSelection};
use crate::error::IoError;
use crate::mercury::text::{parse_f64, parse_whole};

/// Lines read before they are parsed: ≈ 1 MB of a 20-column dump, eight tasks; large enough
/// that starting the parallel tasks (≈ 10 µs a block) is below 1 % of parsing them, small
/// enough that the block adds no measurable peak memory (16 384 rows added 6 MB on two
/// threads on the real frame).
pub(super) const BLOCK_ROWS: usize = 4_096;

/// A block ends after the line that takes its text past this many bytes, so that a dump of
/// very long lines holds no more than about this much text (plus one line) at a time.
pub(super) const BLOCK_BYTES: usize = 1 << 20;

/// Lines one parallel task parses (≈ 50 µs of work at 24 columns).
pub(super) const TASK_ROWS: usize = 512;

/// How the reading of a block ended.
pub(super) struct BlockRead {
    /// Lines read into the block.
    pub lines: usize,
    /// Bytes read (for the reader's count of bytes left).
    pub bytes: u64,
    /// True when the input ended before the lines asked for.
    pub end_of_input: bool,
    /// An I/O error met after the block's lines (the serial reader would have met it there,
    /// after parsing them).
    pub error: Option<std::io::Error>,
}

/// One block of row text and the values parsed from it, buffers reused from block to block.
#[derive(Debug, Default)]
pub(super) struct RowBlock {
    text: Vec<u8>,
    /// End (exclusive) of each line in `text`, newline included.
    ends: Vec<usize>,
    /// `n_float` values per line, in line order.
    floats: Vec<f64>,
    /// `n_int` values per line, in line order.
    ints: Vec<u64>,
    n_float: usize,
    n_int: usize,
}

/// What a parallel task parses: its first line's index in the block and its rows' slots.
struct Task<'a> {
    first: usize,
    lines: usize,
    floats: &'a mut [f64],
    ints: &'a mut [u64],
}

/// The values of one line handed to a task's parser.
struct LineSlots<'a> {
    floats: &'a mut [f64],
    ints: &'a mut [u64],
}

impl RowBlock {
    /// Reads up to `want` lines from `input` (fewer when the block's text passes
    /// [`BLOCK_BYTES`] or the input ends).
    pub fn read<R: BufRead>(&mut self, input: &mut R, want: usize) -> BlockRead {
        self.text.clear();
        self.ends.clear();
        let mut read = BlockRead {
            lines: 0,
            bytes: 0,
            end_of_input: false,
            error: None,
        };
        while read.lines < want && self.text.len() < BLOCK_BYTES {
            match input.read_until(b'\n', &mut self.text) {
                Ok(0) => {
                    read.end_of_input = true;
                    break;
                }
                Ok(n) => {
                    read.bytes += n as u64;
                    read.lines += 1;
                    self.ends.push(self.text.len());
                }
                Err(e) => {
                    // Keep only the complete lines before the failure.
                    self.text.truncate(self.ends.last().copied().unwrap_or(0));
                    read.error = Some(e);
                    break;
                }
            }
        }
        read
    }

    /// Parses the block's lines (the first of them is line `first_line` of `path`) with
    /// `selection`, in parallel; returns the number of lines parsed before the first bad one
    /// and its error, or all lines and `None`.
    pub fn parse(
        &mut self,
        path: &Path,
        first_line: usize,
        header: &DumpHeader,
        selection: &RowSelection,
    ) -> (usize, Option<IoError>) {
        let lines = self.ends.len();
        let (n_float, n_int) = (selection.n_float(), selection.n_int());
        self.n_float = n_float;
        self.n_int = n_int;
        self.floats.clear();
        self.floats.resize(lines * n_float, 0.0);
        self.ints.clear();
        self.ints.resize(lines * n_int, 0);
        let mut tasks = Vec::with_capacity(lines.div_ceil(TASK_ROWS));
        let (mut floats, mut ints) = (&mut self.floats[..], &mut self.ints[..]);
        for first in (0..lines).step_by(TASK_ROWS) {
            let n = TASK_ROWS.min(lines - first);
            let (f, rest_f) = floats.split_at_mut(n * n_float);
            let (i, rest_i) = ints.split_at_mut(n * n_int);
            floats = rest_f;
            ints = rest_i;
            tasks.push(Task {
                first,
                lines: n,
                floats: f,
                ints: i,
            });
        }
        let (text, ends) = (&self.text[..], &self.ends[..]);
        let parse_task = |task: Task<'_>| {
            let Task {
                first,
                lines,
                floats,
                ints,
            } = task;
            (0..lines).find_map(|r| {
                let k = first + r;
                let start = if k == 0 { 0 } else { ends[k - 1] };
                let slots = LineSlots {
                    floats: &mut floats[r * n_float..(r + 1) * n_float],
                    ints: &mut ints[r * n_int..(r + 1) * n_int],
                };
                parse_line(&text[start..ends[k]], path, first_line + k, header, selection, slots)
                    .err()
                    .map(|e| (k, e))
            })
        };
        // On one thread the tasks run here, in order: handing each block to the pool's one
        // worker and waiting for it made the real frame's reading stage 4 % slower.
        let first_error = if rayon::current_num_threads() > 1 {
            tasks.into_par_iter().filter_map(parse_task).find_first(|_| true)
        } else {
            tasks.into_iter().find_map(parse_task)
        };
        match first_error {
            Some((k, e)) => (k, Some(e)),
            None => (lines, None),
        }
    }

    /// The selected float and integer values of line `k` of the block.
    pub fn values(&self, k: usize) -> (&[f64], &[u64]) {
        (
            &self.floats[k * self.n_float..(k + 1) * self.n_float],
            &self.ints[k * self.n_int..(k + 1) * self.n_int],
        )
    }
}

/// Parses one line (newline included) into its selected slots: the tokens in order, the
/// first bad token's error, then the column count.
fn parse_line(
    bytes: &[u8],
    path: &Path,
    line: usize,
    header: &DumpHeader,
    selection: &RowSelection,
    slots: LineSlots<'_>,
) -> Result<(), IoError> {
    let text = std::str::from_utf8(bytes).map_err(|_| {
        // The error `BufRead::read_line` gives, which the line-by-line reader reported.
        let e = std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8");
        IoError::io(path, Some(line), e)
    })?;
    let ncol = header.columns.len();
    let mut n = 0;
    for tok in text.split_ascii_whitespace() {
        if n < ncol {
            let (fs, is) = selection.slot(n);
            if let Some(slot) = fs {
                slots.floats[slot] = parse_f64(tok, path, line, &header.columns[n])?;
            }
            if let Some(slot) = is {
                slots.ints[slot] = parse_id(tok, &header.columns[n], path, line)?;
            }
        }
        n += 1;
    }
    if n != ncol {
        return Err(IoError::ColumnCount {
            file: path.to_path_buf(),
            line,
            header_line: header.columns_line,
            expected: ncol,
            found: n,
        });
    }
    Ok(())
}

/// An id: an unsigned integer, or a float with an integral value written without an
/// exponent (e.g. `16.0`, as `dump local` may print). `1.23457e+06` (LAMMPS's default `%g`
/// for large ids) is refused: its digits are lost.
#[inline]
fn parse_id(tok: &str, column: &str, path: &Path, line: usize) -> Result<u64, IoError> {
    let hint = "an integer id (large ids need dump_modify format float %.10g or wider)";
    parse_whole(tok, path, line, column, hint)
}

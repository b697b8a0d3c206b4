//! Line-by-line reading and token parsing shared by the whitespace- and comma-separated
//! readers (MercuryDPM `.data`/`.fstat`, CSV frames): 1-based line numbers, one-line push-back,
//! and number parsers whose errors name the file, the line and the column (the LAMMPS dump
//! reader's rows and headers use the number parser and `shorten` too).

use std::io::BufRead;
use std::path::{Path, PathBuf};

use crate::error::IoError;

/// Reads lines with their 1-based numbers; one line can be pushed back.
pub(crate) struct LineSource<R> {
    path: PathBuf,
    input: R,
    buf: String,
    line: usize,
    held: bool,
    eof: bool,
}

impl<R: BufRead> LineSource<R> {
    /// A source reading `input`; `path` is the name used in error messages.
    pub(crate) fn new(path: &Path, input: R) -> Self {
        LineSource {
            path: path.to_path_buf(),
            input,
            buf: String::with_capacity(256),
            line: 0,
            held: false,
            eof: false,
        }
    }

    /// The file name used in error messages.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Number of the line last returned (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// The next line without its line end; `None` at the end of the input. Invalid UTF-8 is an
    /// error naming the line.
    pub(crate) fn next_line(&mut self) -> Result<Option<&str>, IoError> {
        if self.held {
            self.held = false;
            return Ok(Some(trim_eol(&self.buf)));
        }
        if self.eof {
            return Ok(None);
        }
        self.buf.clear();
        let n = self.input.read_line(&mut self.buf).map_err(|e| {
            if e.kind() == std::io::ErrorKind::InvalidData {
                IoError::Malformed {
                    file: self.path.clone(),
                    line: self.line + 1,
                    message: "the line is not valid UTF-8 text".into(),
                }
            } else {
                IoError::io(&self.path, Some(self.line + 1), e)
            }
        })?;
        if n == 0 {
            self.eof = true;
            return Ok(None);
        }
        self.line += 1;
        Ok(Some(trim_eol(&self.buf)))
    }

    /// The next line that is not blank (only whitespace).
    pub(crate) fn next_nonblank(&mut self) -> Result<Option<&str>, IoError> {
        loop {
            match self.next_line()? {
                None => return Ok(None),
                Some(l) if l.trim().is_empty() => continue,
                Some(_) => return Ok(Some(trim_eol(&self.buf))),
            }
        }
    }

    /// Makes the next [`Self::next_line`] return the line just returned again.
    pub(crate) fn unread(&mut self) {
        self.held = true;
    }

    /// A [`IoError::Malformed`] at the current line.
    pub(crate) fn malformed(&self, message: impl Into<String>) -> IoError {
        IoError::Malformed {
            file: self.path.clone(),
            line: self.line,
            message: message.into(),
        }
    }
}

fn trim_eol(s: &str) -> &str {
    s.trim_end_matches(['\n', '\r'])
}

/// A finite number from `tok`; NaN, infinities and non-numbers are errors naming the column.
pub(crate) fn parse_f64(tok: &str, file: &Path, line: usize, column: &str) -> Result<f64, IoError> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) if v.is_nan() => Err(IoError::NotANumber {
            file: file.to_path_buf(),
            line,
            column: column.to_string(),
            found: shorten(tok),
        }),
        Ok(_) => Err(IoError::Infinite {
            file: file.to_path_buf(),
            line,
            column: column.to_string(),
            found: shorten(tok),
        }),
        Err(_) => Err(IoError::InvalidNumber {
            file: file.to_path_buf(),
            line,
            column: column.to_string(),
            expected: "a number",
            found: shorten(tok),
        }),
    }
}

/// A non-negative integer (an index or id): digits, or a float with an integral value written
/// without an exponent (`16.0`).
pub(crate) fn parse_u64(tok: &str, file: &Path, line: usize, column: &str) -> Result<u64, IoError> {
    parse_whole(tok, file, line, column, "a non-negative integer")
}

/// [`parse_u64`] with the error's `expected` text given (a reader's own hint).
pub(crate) fn parse_whole(
    tok: &str,
    file: &Path,
    line: usize,
    column: &str,
    expected: &'static str,
) -> Result<u64, IoError> {
    if let Ok(v) = tok.parse::<u64>() {
        return Ok(v);
    }
    if !tok.contains(['e', 'E']) {
        if let Ok(v) = tok.parse::<f64>() {
            if v >= 0.0 && v.fract() == 0.0 && v < 9.007_199_254_740_992e15 {
                return Ok(v as u64);
            }
        }
    }
    Err(IoError::InvalidNumber {
        file: file.to_path_buf(),
        line,
        column: column.to_string(),
        expected,
        found: shorten(tok),
    })
}

/// A signed integer (digits with an optional sign, or an integral float without exponent).
pub(crate) fn parse_i64(tok: &str, file: &Path, line: usize, column: &str) -> Result<i64, IoError> {
    if let Ok(v) = tok.parse::<i64>() {
        return Ok(v);
    }
    if !tok.contains(['e', 'E']) {
        if let Ok(v) = tok.parse::<f64>() {
            if v.fract() == 0.0 && v.abs() < 9.007_199_254_740_992e15 {
                return Ok(v as i64);
            }
        }
    }
    Err(IoError::InvalidNumber {
        file: file.to_path_buf(),
        line,
        column: column.to_string(),
        expected: "an integer",
        found: shorten(tok),
    })
}

/// Splits `line` on ASCII whitespace into exactly `N` tokens; another count is
/// [`IoError::ColumnCount`] (with `header_line` as the line that defines the columns).
pub(crate) fn split_exact<'a, const N: usize>(
    line: &'a str,
    file: &Path,
    line_no: usize,
    header_line: usize,
) -> Result<[&'a str; N], IoError> {
    let mut out = [""; N];
    let mut n = 0;
    for tok in line.split_ascii_whitespace() {
        if n < N {
            out[n] = tok;
        }
        n += 1;
    }
    if n != N {
        return Err(IoError::ColumnCount {
            file: file.to_path_buf(),
            line: line_no,
            header_line,
            expected: N,
            found: n,
        });
    }
    Ok(out)
}

/// Parses every token of `toks` as a finite number, column `k` named `names[k]`.
pub(crate) fn parse_all<const N: usize>(
    toks: &[&str; N],
    names: &[&str; N],
    file: &Path,
    line: usize,
) -> Result<[f64; N], IoError> {
    let mut out = [0.0; N];
    for k in 0..N {
        out[k] = parse_f64(toks[k], file, line, names[k])?;
    }
    Ok(out)
}

/// A token or line for an error message, cut to 60 characters.
pub(crate) fn shorten(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        let cut: String = s.chars().take(MAX).collect();
        format!("{cut}...")
    }
}

/// Shortest text that parses back to exactly `v` (Rust's round-trip formatting; exponent form
/// for very small or large magnitudes), e.g. `0.1`, `-2.5`, `1e-7`, `3.0`.
pub(crate) fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

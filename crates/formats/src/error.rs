//! Typed I/O errors that say where: every message names the file and, where it applies, the
//! 1-based line number and the column name or config key, then what was expected and what was found.
//!
//! Example: `particles.dump:113: column 'vx': expected a number, found 'abc'`.

use std::fmt;
use std::path::{Path, PathBuf};

/// Every error the readers and configs of grainfield-io report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// The operating system failed to open or read a file.
    #[error("{}: {source}", Loc(path, *line))]
    Io {
        /// The file.
        path: PathBuf,
        /// The line being read when the failure happened, if reading had started.
        line: Option<usize>,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// The file ended in the middle of a frame.
    #[error("{}: truncated frame{}: expected {expected}, but the file ends here", Loc(file, Some(*line)), StepNote(*step))]
    TruncatedFrame {
        /// The file.
        file: PathBuf,
        /// The last line of the file (where it ended).
        line: usize,
        /// Step of the frame being read, when its TIMESTEP had been read.
        step: Option<i64>,
        /// What the reader still expected (e.g. "100 rows, found 37").
        expected: String,
    },

    /// A header item is missing or out of order.
    #[error("{}: missing header item 'ITEM: {item}', found '{found}'", Loc(file, Some(*line)))]
    MissingItem {
        /// The file.
        file: PathBuf,
        /// The line holding what was found instead.
        line: usize,
        /// The item that was expected, without `ITEM: ` (e.g. `NUMBER OF ATOMS`).
        item: String,
        /// The line found instead (trimmed, shortened).
        found: String,
    },

    /// A data row has a different number of fields than the header has column names.
    #[error("{}: wrong column count: expected {expected} columns (header on line {header_line}), found {found}", Loc(file, Some(*line)))]
    ColumnCount {
        /// The file.
        file: PathBuf,
        /// The row's line.
        line: usize,
        /// Line of the `ITEM: ATOMS`/`ITEM: ENTRIES` header that names the columns.
        header_line: usize,
        /// Number of columns in the header.
        expected: usize,
        /// Number of fields on the row.
        found: usize,
    },

    /// A token that should be a number (or an integer id) is not one.
    #[error("{}: column '{column}': expected {expected}, found '{found}'", Loc(file, Some(*line)))]
    InvalidNumber {
        /// The file.
        file: PathBuf,
        /// The row's line.
        line: usize,
        /// The column name as written in the dump header.
        column: String,
        /// What was expected ("a number", "an integer id").
        expected: &'static str,
        /// The token found.
        found: String,
    },

    /// A value is NaN.
    #[error("{}: column '{column}': value is NaN ('{found}')", Loc(file, Some(*line)))]
    NotANumber {
        /// The file.
        file: PathBuf,
        /// The row's line.
        line: usize,
        /// The column name as written in the dump header.
        column: String,
        /// The token found.
        found: String,
    },

    /// A value is infinite.
    #[error("{}: column '{column}': value is infinite ('{found}')", Loc(file, Some(*line)))]
    Infinite {
        /// The file.
        file: PathBuf,
        /// The row's line.
        line: usize,
        /// The column name as written in the dump header.
        column: String,
        /// The token found.
        found: String,
    },

    /// A value that must be positive (radius, mass, density) is not.
    #[error("{}: column '{column}': expected a positive value, found {value}", Loc(file, Some(*line)))]
    NotPositive {
        /// The file.
        file: PathBuf,
        /// The row's line.
        line: usize,
        /// The column name as written in the dump header.
        column: String,
        /// The value found.
        value: f64,
    },

    /// The same particle id appears twice in one frame.
    #[error("{}: duplicate particle id {id} in the frame at step {step} (first on line {first_line})", Loc(file, Some(*line)))]
    DuplicateId {
        /// The file.
        file: PathBuf,
        /// The line of the second occurrence.
        line: usize,
        /// The first occurrence.
        first_line: usize,
        /// The id.
        id: u64,
        /// The frame's step.
        step: i64,
    },

    /// A contact (pair or wall) names a particle id that is not in the particle frame.
    #[error("{}: unknown particle id {id} at step {step}: not in the particle frame of {}", Loc(file, Some(*line)), particles.display())]
    UnknownParticle {
        /// The contact file.
        file: PathBuf,
        /// The contact row's line.
        line: usize,
        /// The id.
        id: u64,
        /// The frame's step.
        step: i64,
        /// The particle file of that frame.
        particles: PathBuf,
    },

    /// Frames read together from two files have different steps.
    #[error("steps disagree: {} has step {step_a} but {} has step {step_b}", Loc(file_a, Some(*line_a)), Loc(file_b, Some(*line_b)))]
    StepMismatch {
        /// The particle file.
        file_a: PathBuf,
        /// Line of its TIMESTEP value.
        line_a: usize,
        /// Its step.
        step_a: i64,
        /// The other file (contacts or walls).
        file_b: PathBuf,
        /// Line of its TIMESTEP value.
        line_b: usize,
        /// Its step.
        step_b: i64,
    },

    /// One input has a frame while another input (given by its last file) has ended.
    #[error("{}: frame at step {step} has no counterpart: the {other_role} input {} has no more frames", Loc(file, Some(*line)), other.display())]
    UnmatchedFrame {
        /// The file that has the frame.
        file: PathBuf,
        /// Line of its TIMESTEP value.
        line: usize,
        /// Its step.
        step: i64,
        /// Which input ended ("particle", "contact", "wall 0", ...).
        other_role: String,
        /// The last file of the input that ended.
        other: PathBuf,
    },

    /// A file holds no frame at all.
    #[error("{}: empty file: no frame found", file.display())]
    EmptyFile {
        /// The file.
        file: PathBuf,
    },

    /// The column mapping asks for a column that the dump header does not have.
    #[error("{}: column '{column}' (for '{key}') is not in the header; the header has: {available}", Loc(file, Some(*line)))]
    ColumnMissing {
        /// The file.
        file: PathBuf,
        /// Line of the `ITEM: ATOMS`/`ITEM: ENTRIES` header.
        line: usize,
        /// The internal quantity (mapping key), e.g. `vx` or `id1`.
        key: String,
        /// The column name the mapping asked for.
        column: String,
        /// The header's columns, space separated.
        available: String,
    },

    /// A glob pattern matched no file.
    #[error("{pattern}: glob matches no file")]
    GlobNoMatch {
        /// The pattern, joined to its base directory.
        pattern: String,
    },

    /// A glob pattern is not valid.
    #[error("{pattern}: invalid glob pattern: {message}")]
    GlobPattern {
        /// The pattern, joined to its base directory.
        pattern: String,
        /// What is wrong with it.
        message: String,
    },

    /// Any other malformed content (a header value that is not an integer, bad box bounds,
    /// a zero-length branch vector, ...).
    #[error("{}: {message}", Loc(file, Some(*line)))]
    Malformed {
        /// The file.
        file: PathBuf,
        /// The line.
        line: usize,
        /// What is wrong, with what was expected and found.
        message: String,
    },

    /// A config value is wrong (or the config cannot be read: then the key is empty and left
    /// out of the message).
    #[error("{}: {}{message}", file.display(), KeyNote(key))]
    Config {
        /// The config file (or, when not known, the folder it was read from).
        file: PathBuf,
        /// The key, dotted (e.g. `input.contact_columns.fx`).
        key: String,
        /// What is wrong, with what was expected and found.
        message: String,
    },

    /// A frame's values fail the check every reader applies ([`grainfield_core::Frame::validate`]):
    /// a NaN or infinite value, a radius, mass or inertia ≤ 0, a repeated particle id, a
    /// contact of a particle with itself, a pair listed twice, ...
    #[error("{}: {}step {step}: {what}: {message}", Loc(file, *line), FrameNote(*frame))]
    InvalidFrame {
        /// The file that holds the bad value.
        file: PathBuf,
        /// Its line, when the reader knows it (text formats).
        line: Option<usize>,
        /// The 0-based frame number in the file, when the format counts frames (binary).
        frame: Option<usize>,
        /// The frame's step.
        step: i64,
        /// Which row: `particle id 7`, `contact row 3 (ids 4 and 9)`, `box`, ...
        what: String,
        /// What is wrong, with what was expected.
        message: String,
    },

    /// Corrupt or truncated binary frame data (`.gfb`, [`crate::binary`]).
    #[error("{}: {}byte {offset}: {field}: {message}", file.display(), FrameNote(*frame))]
    Binary {
        /// The file.
        file: PathBuf,
        /// The 0-based frame number, when the error is inside a frame.
        frame: Option<usize>,
        /// Byte offset in the file where the bad data starts.
        offset: u64,
        /// The field (header item or array) that is bad.
        field: String,
        /// What is wrong, with what was expected and found.
        message: String,
    },
}

/// `frame K, ` when the frame is known.
/// `key: `, or nothing for an empty key.
struct KeyNote<'a>(&'a str);

impl fmt::Display for KeyNote<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            Ok(())
        } else {
            write!(f, "{}: ", self.0)
        }
    }
}

struct FrameNote(Option<usize>);

impl fmt::Display for FrameNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "frame {k}, "),
            None => Ok(()),
        }
    }
}

impl IoError {
    /// An [`IoError::Io`] for `path`, optionally at `line`.
    pub fn io(path: &Path, line: Option<usize>, source: std::io::Error) -> Self {
        IoError::Io {
            path: path.to_path_buf(),
            line,
            source,
        }
    }
}

/// `file:line` (or `file` alone).
struct Loc<'a>(&'a Path, Option<usize>);

impl fmt::Display for Loc<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(line) => write!(f, "{}:{}", self.0.display(), line),
            None => write!(f, "{}", self.0.display()),
        }
    }
}

/// ` (step N)` when the step is known.
struct StepNote(Option<i64>);

impl fmt::Display for StepNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(s) => write!(f, " (step {s})"),
            None => Ok(()),
        }
    }
}

/// The `next` of a frame iterator that ends after its first error: the flag `done(state)` is
/// set when `step` reports the end or fails, and `step` is not called again after that.
pub(crate) fn fused_next<S, T>(
    state: &mut S,
    done: fn(&mut S) -> &mut bool,
    step: fn(&mut S) -> Result<Option<T>, IoError>,
) -> Option<Result<T, IoError>> {
    if *done(state) {
        return None;
    }
    let result = step(state);
    if !matches!(result, Ok(Some(_))) {
        *done(state) = true;
    }
    result.transpose()
}

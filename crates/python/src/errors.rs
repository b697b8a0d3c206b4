//! The `grainfield.Error` hierarchy and the one mapping from engine errors to it.
//!
//! Every message is the engine's own `Display` text, the very line the CLI prints after
//! `error: ` (file, line, key, what was expected and found), so a message seen in Python can be
//! searched for in the CLI docs and the other way round.
//!
//! ```text
//! Error (Exception)
//! ├── ConfigError     a config key or keyword argument was refused (IoError::Config)
//! ├── FormatError     a frame file could not be read or written (every other IoError)
//! ├── AveragingError  the averaging refused its input (CgError, e.g. a field's missing data)
//! ├── ArrayError      an array argument of the wrong shape, dtype or values (named)
//! └── SimulationError the `grainfield simulate` run failed
//! ```

use grainfield_cg::averager::RunError;
use grainfield_cg::CgError;
use grainfield_formats::IoError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::PyErr;

create_exception!(
    grainfield,
    Error,
    PyException,
    "Base class of every error grainfield raises; the message is the CLI's."
);
create_exception!(
    grainfield,
    ConfigError,
    Error,
    "A config key or keyword argument was refused; the message names the file (or the function) and the key."
);
create_exception!(
    grainfield,
    FormatError,
    Error,
    "A frame or field file could not be read or written; the message names the file and line."
);
create_exception!(
    grainfield,
    AveragingError,
    Error,
    "The averaging refused its input (e.g. a field needs data the frames do not have)."
);
create_exception!(
    grainfield,
    ArrayError,
    Error,
    "An array argument has the wrong shape, dtype or values; the message names the argument."
);
create_exception!(
    grainfield,
    SimulationError,
    Error,
    "A `grainfield simulate` run failed."
);

/// The exception of a reader's or config's error. A config built from a function's arguments
/// (its "file" is `average()`, `read_frames()`) loses toml's excerpt of the text it generated,
/// which would point at lines the user never wrote: the key path says where instead.
pub fn io_error(e: IoError) -> PyErr {
    match e {
        IoError::Config { file, key, message } if file.to_string_lossy().ends_with("()") => {
            let last = message
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("")
                .to_string();
            let e = IoError::Config {
                file,
                key,
                message: last,
            };
            ConfigError::new_err(e.to_string())
        }
        IoError::Config { .. } => ConfigError::new_err(e.to_string()),
        _ => FormatError::new_err(e.to_string()),
    }
}

/// The exception of an averaging error.
pub fn cg_error(e: CgError) -> PyErr {
    match e {
        CgError::UnknownField { .. } => ConfigError::new_err(e.to_string()),
        _ => AveragingError::new_err(e.to_string()),
    }
}

/// An `ArrayError` naming the argument: `"{argument}: {message}"`.
pub fn array_error(argument: &str, message: impl std::fmt::Display) -> PyErr {
    ArrayError::new_err(format!("{argument}: {message}"))
}

/// A `ConfigError` of a keyword argument, in the form of the config's errors
/// (`"{function}: {key}: {message}"`).
pub fn argument_error(function: &str, key: &str, message: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(format!("{function}: {key}: {message}"))
}

/// Where a frame stream handed to the averager failed.
#[derive(Debug)]
pub enum SourceError {
    /// A reader's error.
    Io(IoError),
    /// A Python exception (raised by a frame iterator, or a non-`Frame` item).
    Python(PyErr),
    /// The run was stopped (Ctrl-C, or the progress callback raised).
    Stopped,
}

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SourceError::Io(e) => write!(f, "{e}"),
            SourceError::Python(e) => write!(f, "{e}"),
            SourceError::Stopped => write!(f, "stopped"),
        }
    }
}

/// The exception of an averaging run's error (a `Stopped` source is handled by the runner).
pub fn run_error(e: RunError<SourceError>) -> PyErr {
    match e {
        RunError::Average(e) => cg_error(e),
        RunError::Source(SourceError::Io(e)) => io_error(e),
        RunError::Source(SourceError::Python(e)) => e,
        RunError::Source(SourceError::Stopped) => pyo3::exceptions::PyKeyboardInterrupt::new_err("stopped"),
    }
}

//! Errors of the averaging engine. Each says what was expected and what was found.

use thiserror::Error;

/// An error of the averaging engine.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CgError {
    /// A kernel parameter was refused.
    #[error("kernel: {0}")]
    Kernel(#[from] crate::kernel::KernelError),
    /// A probe set could not be built.
    #[error("probes: {0}")]
    Probes(String),
    /// The frames do not cover a time window.
    #[error("time window: {0}")]
    TimeWindow(String),
    /// A field needs data the input does not have.
    #[error("field '{field}' needs {needs}, which the input frames do not have")]
    MissingData {
        /// The requested field.
        field: String,
        /// What is missing.
        needs: String,
    },
    /// An unknown field name.
    #[error("unknown field '{name}'; valid fields: {valid}")]
    UnknownField {
        /// The name given.
        name: String,
        /// Comma-separated list of valid names.
        valid: String,
    },
    /// Frames arrived out of time order or were otherwise inconsistent.
    #[error("frames: {0}")]
    Frames(String),
}

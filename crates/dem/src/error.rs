//! Errors of the DEM engine, each saying what was expected and what was found.

use grainfield_core::Real;

/// What can go wrong when setting up or restarting a simulation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DemError {
    /// A parameter is out of its range.
    #[error("{name}: {message}")]
    Parameter {
        /// The parameter, e.g. `dt` or `materials[1].poisson_ratio`.
        name: String,
        /// What is wrong, with the value found.
        message: String,
    },
    /// Random insertion could not place every particle without overlap.
    #[error("insertion placed only {placed} of {requested} particles after {attempts} attempts: the region is too small for that count (packing fraction requested {fraction:.3}; random insertion jams near 0.38)")]
    InsertionFailed {
        /// Particles placed.
        placed: usize,
        /// Particles requested.
        requested: usize,
        /// Attempts made.
        attempts: u64,
        /// Requested solid volume / region volume.
        fraction: Real,
    },
    /// A checkpoint file is not what it should be.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl DemError {
    /// `Ok` for a finite `v > 0`, else a [`DemError::Parameter`] naming `name`.
    pub(crate) fn check_positive(name: impl Into<String>, v: Real) -> Result<(), DemError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(DemError::parameter(
                name,
                format!("expected a positive number, found {v}"),
            ))
        }
    }

    /// A [`DemError::Parameter`].
    pub fn parameter(name: impl Into<String>, message: impl Into<String>) -> Self {
        DemError::Parameter {
            name: name.into(),
            message: message.into(),
        }
    }
}

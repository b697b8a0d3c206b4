//! The one error type of the crate.

use std::path::{Path, PathBuf};

/// Why a figure could not be written; every variant names the target file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The data handed in is inconsistent (lengths differ, a zero image size, …).
    #[error("{}: invalid plot data: {message}", .path.display())]
    InvalidData {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the data.
        message: String,
    },
    /// Drawing failed inside the plotting backend.
    #[error("{}: drawing failed: {message}", .path.display())]
    Render {
        /// The file that was to be written.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// The PNG encoder failed.
    #[error("{}: PNG encoding failed: {message}", .path.display())]
    Encode {
        /// The file that was to be written.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// Creating, writing or renaming the file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file that was to be written.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}

impl PlotError {
    /// The file this error is about.
    pub fn path(&self) -> &Path {
        match self {
            PlotError::InvalidData { path, .. }
            | PlotError::Render { path, .. }
            | PlotError::Encode { path, .. }
            | PlotError::Io { path, .. } => path,
        }
    }
}

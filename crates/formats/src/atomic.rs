//! Every writer's file handling: [`grainfield_core::atomic`] (temporary file in the target's
//! folder, flushed, synced, renamed into place), with the target's folder created when missing
//! and I/O errors turned into [`IoError`]s that name the target.

use std::io::Write;
use std::path::Path;

use grainfield_core::atomic::AtomicFile;

use crate::error::IoError;

/// Starts an [`AtomicFile`] for `path` with a buffer of `capacity` bytes, creating the folder.
pub(crate) fn create(path: &Path, capacity: usize) -> Result<AtomicFile, IoError> {
    let io = |e| IoError::io(path, None, e);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    AtomicFile::with_capacity(path, capacity).map_err(io)
}

/// Writes `path` atomically with what `body` writes (the folder is created when missing).
pub fn write_atomically(path: &Path, body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), IoError> {
    let mut f = create(path, 1 << 16)?;
    body(&mut f)
        .and_then(|()| f.commit())
        .map_err(|e| IoError::io(path, None, e))
}

/// A writer's [`AtomicFile`] with errors that name the target: for writers that stream several
/// files at once.
#[derive(Debug)]
pub(crate) struct TextFile(AtomicFile);

impl TextFile {
    /// Starts writing `path`.
    pub(crate) fn create(path: &Path) -> Result<Self, IoError> {
        create(path, 1 << 16).map(TextFile)
    }

    /// Writes `s`.
    pub(crate) fn write_str(&mut self, s: &str) -> Result<(), IoError> {
        self.0
            .write_all(s.as_bytes())
            .map_err(|e| IoError::io(self.0.path(), None, e))
    }

    /// Writes `bytes`.
    pub(crate) fn write_bytes(&mut self, bytes: &[u8]) -> Result<(), IoError> {
        self.0.write_all(bytes).map_err(|e| IoError::io(self.0.path(), None, e))
    }

    /// The final path (for messages).
    pub(crate) fn path(&self) -> &Path {
        self.0.path()
    }

    /// Flushes, syncs and renames the file into place.
    pub(crate) fn commit(self) -> Result<(), IoError> {
        let path = self.0.path().to_path_buf();
        self.0.commit().map_err(|e| IoError::io(&path, None, e))
    }
}

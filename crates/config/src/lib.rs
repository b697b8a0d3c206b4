//! grainfield-config: the TOML configs of the two engines. Each config is read with serde
//! (unknown keys rejected, `version = 1`), validated with errors that name the file and the
//! key, and turned into the engine's own objects.
//!
//! - [`average`]: the `grainfield average` config → kernels, probes, boundary options, the
//!   frame source of `grainfield_formats`.
//! - [`simulate`]: the `grainfield simulate` config → the DEM engine's parameters, and the
//!   restart fingerprint of its physics.
//! - [`walls`]: the `[[walls]]` tables shared by both configs.
//! - [`vessel_checks`]: a `simulate` geometry that cannot be meant (region outside the
//!   vessel, below the floor or the sink, a hole wider than the floor).
//!
//! Errors are `grainfield_formats::IoError::Config` (file, key, message), the type every
//! reader and config of grainfield reports.
#![warn(missing_docs)]

pub mod average;
pub mod simulate;
pub mod vessel_checks;
pub mod walls;

pub use grainfield_formats::IoError;

use std::path::Path;

/// The most worker threads a config or `--threads` may ask for. More threads than this
/// are not a real machine's, and asking the OS for them fails late with an OS message.
pub const MAX_THREADS: usize = 1024;

/// Checks a worker-thread count: from 1 to [`MAX_THREADS`]. The message names the range;
/// the caller adds the key or flag.
pub fn check_threads(n: usize) -> Result<(), String> {
    if (1..=MAX_THREADS).contains(&n) {
        Ok(())
    } else {
        Err(format!("expected 1 to {MAX_THREADS} worker threads, found {n}"))
    }
}

/// Reads config text into `T`; a serde error names the key path where it happened
/// (`serde_path_to_error`, e.g. `time.dt`, `walls[1]`; an unknown key is named itself) and
/// keeps toml's message with its line and column.
pub fn from_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, IoError> {
    serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { String::new() } else { key };
        IoError::Config {
            file: path.to_path_buf(),
            key,
            message: e.into_inner().to_string().trim_end().to_string(),
        }
    })
}

/// The TOML block of a module head (`//! ```toml` … `//! ````), as the tests read the
/// documented examples.
#[cfg(test)]
pub(crate) fn doc_toml(source: &str) -> String {
    let start = source.find("//! ```toml").unwrap();
    let end = start + source[start..].find("//! ```\n").unwrap();
    source[start..end]
        .lines()
        .skip(1)
        .map(|l| l.strip_prefix("//!").unwrap_or(l).strip_prefix(' ').unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

//! grainfield-config: the TOML configs of the two engines. Each config is read with serde
//! (unknown keys rejected, `version = 1`), validated with errors that name the file and the
//! key, and turned into the engine's own objects.
//!
//! - [`average`]: the `grainfield average` config → kernels, probes, boundary options, the
//!   frame source of `grainfield_formats`.
//! - [`simulate`]: the `grainfield simulate` config → the DEM engine's parameters, and the
//!   restart fingerprint of its physics.
//! - [`walls`]: the `[[walls]]` tables shared by both configs.
//!
//! Errors are `grainfield_formats::IoError::Config` (file, key, message), the type every
//! reader and config of grainfield reports.
#![warn(missing_docs)]

pub mod average;
pub mod simulate;
pub mod walls;

pub use grainfield_formats::IoError;

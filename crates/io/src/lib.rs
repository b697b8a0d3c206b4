//! grainfield-io: readers and writers of DEM frames and continuum fields, and the TOML configs.
//!
//! - [`lammps`]: LAMMPS text dumps (`dump custom` particles, `dump local` contacts, per-particle
//!   wall-contact dumps), column mappings and presets, frames matched by step.
//! - [`error`]: typed errors that name the file, the line and the column or key.
//! - [`config`]: the `grainfield average` TOML config (`version = 1`, unknown keys rejected).
//! - [`csv`]: the `fields.csv` writer (atomic: temporary file, then rename).
//! - [`walls_config`]: the `[[walls]]` tables shared by the DEM and averaging configs.
#![warn(missing_docs)]

pub mod config;
pub mod csv;
pub mod error;
pub mod lammps;
pub mod walls_config;

pub use error::IoError;

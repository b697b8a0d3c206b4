//! grainfield-io: readers and writers of DEM frames and continuum fields, and the TOML configs.
//!
//! - [`lammps`]: LAMMPS text dumps (`dump custom` particles, `dump local` contacts, per-particle
//!   wall-contact dumps), column mappings and presets, frames matched by step.
//! - [`error`]: typed errors that name the file, the line and the column or key.
//! - [`config`]: the `grainfield average` TOML config (`version = 1`, unknown keys rejected).
//! - [`csv`]: the `fields.csv` writer (atomic: temporary file, then rename).
//! - [`walls_config`]: the `[[walls]]` tables shared by the DEM and averaging configs.
//! - [`mercury`]: MercuryDPM `.data`/`.fstat` readers and writers, MercuryCG `.stat` output.
//! - [`vtk`]: VTK XML output for ParaView (`.vti`, `.vts`, `.vtu`, `.pvd`; binary base64 arrays).
//! - [`csv_frames`]: DEM frames as CSV tables (particles, contacts, walls) with documented columns.
//! - [`convert`]: frame format detection and conversion (LAMMPS, MercuryDPM, CSV, VTU).
//! - [`liggghts`]: LIGGGHTS `compute pair/gran/local` and `wall/gran/local` dumps joined to particle frames.
//! - [`binary`]: the compact binary frame format `.gfb` (little-endian columns, frame index for O(1) seeks).
//! - [`dem_config`]: the `grainfield simulate` TOML config; [`lammps_writer`]: LAMMPS-style dumps of DEM frames.
#![warn(missing_docs)]

pub mod binary;
pub mod config;
pub mod convert;
pub mod csv;
pub mod csv_frames;
pub mod dem_config;
pub mod error;
pub mod lammps;
pub mod lammps_writer;
pub mod liggghts;
pub mod mercury;
pub mod vtk;
pub mod walls_config;

pub use error::IoError;

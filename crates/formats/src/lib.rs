//! grainfield-formats: readers and writers of DEM frames and continuum fields.
//!
//! - [`lammps`]: LAMMPS text dumps (`dump custom` particles, `dump local` contacts, per-particle
//!   wall-contact dumps), column mappings and presets, frames matched by step.
//! - [`error`]: typed errors that name the file, the line and the column or key.
//! - [`atomic`]: the atomic writer every writer here uses (temporary file, sync, rename).
//! - [`csv`]: the `fields.csv` writer and reader.
//! - [`float_text`]: numbers as text at `[output] precision` (shortest round trip, single, digits).
//! - [`field_output`]: the field writers by name (`csv`, `vtk`, `mercury-stat`, `npz`), as
//!   `[output] formats` selects them.
//! - [`npz`]: `fields.npz`, one NumPy array per column of the field table.
//! - [`mercury`]: MercuryDPM `.data`/`.fstat` readers and writers, MercuryCG `.stat` output.
//! - [`vtk`]: VTK XML output for ParaView (`.vti`, `.vts`, `.vtu`, `.pvd`; binary base64 arrays).
//! - [`csv_frames`]: DEM frames as CSV tables (particles, contacts, walls) with documented columns.
//! - [`registry`]: every frame format in one place: names, detection, [`open_frames`],
//!   [`create_writer`] and the [`FrameWriter`] trait.
//! - [`input`]: the `[input]` table ([`InputConfig`]) that says where frames are and how to
//!   read them, in any format.
//! - [`convert`]: conversion between any two formats.
//! - [`liggghts`]: LIGGGHTS `compute pair/gran/local` and `wall/gran/local` dumps joined to particle frames.
//! - [`binary`]: the compact binary frame format `.gfb` (little-endian columns, frame index for O(1) seeks).
//! - [`lammps_writer`]: LAMMPS-style dumps of DEM frames.
#![warn(missing_docs)]

pub mod atomic;
pub mod binary;
pub mod convert;
pub mod csv;
pub mod csv_frames;
pub mod error;
pub mod field_output;
pub mod float_text;
mod frame_check;
pub mod input;
pub mod lammps;
pub mod lammps_writer;
pub mod liggghts;
pub mod mercury;
pub mod npz;
pub mod registry;
pub mod species;
pub mod vtk;

pub use error::IoError;
pub use input::InputConfig;
pub use registry::{
    create_writer, detect_format, open_frames, open_frames_between, open_path, open_shared_frames_between, FrameFormat,
    FrameIter, FrameWriter, RangeShare, ReadOptions, SharedFrameIter, WriteOptions,
};

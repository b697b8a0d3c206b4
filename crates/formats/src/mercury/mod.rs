//! MercuryDPM text formats: `.data` (3-D and 2-D) and `.fstat` readers mapped onto
//! [`grainfield_core::Frame`]s, writers of both, and the MercuryCG-compatible `.stat` writer.
//!
//! - [`data`]: [`DataReader`], the XBalls formats 14 (3-D) and 8 (2-D) that MercuryDPM writes.
//! - [`fstat`]: [`FstatReader`], contact rows with their sign conventions.
//! - [`frames`]: [`MercuryFrames`], the two read in lockstep, matched by time, converted to the
//!   frame conventions (f_ij on i from j; wall normals from the particle into the wall; wall force
//!   on the particle = −(fn n + ft t)).
//! - [`writer`]: [`MercuryWriter`], frames back to `.data`/`.fstat`.
//! - [`stat`]: [`write_stat`], a [`grainfield_core::FieldTable`] as a MercuryCG `.stat` file
//!   (compression-positive stress −Tᵀ, MercuryCG's header lines and column order).
//!
//! The conventions were taken from MercuryDPM's source (`DPMBase::outputXBallsData`,
//! `DPMBase::readNextDataFile`, `DPMBase::writeFstatHeader`, `DPMBase::readNextFStatFile`,
//! `BaseInteraction::writeToFStat`, `BaseInteraction::setFStatData`, `CG::write`,
//! `StandardFields::writeNames`); `docs/formats.md` quotes what each one does.

pub mod data;
pub mod frames;
pub mod fstat;
pub mod stat;
pub(crate) mod text;
pub mod writer;

pub use data::{DataDimension, DataHeader, DataReader, DataRow, DataSnapshot};
pub use frames::{MercuryFrameStream, MercuryFrames, MercuryOptions, ParticleShape};
pub use fstat::{FstatHeader, FstatReader, FstatRow, FstatSnapshot};
pub use stat::{write_stat, StatGrid};
pub use writer::MercuryWriter;

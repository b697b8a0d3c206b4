//! LAMMPS text dumps: a generic frame parser, column mappings with presets, and frames matched
//! by step across the particle, contact and wall dumps.
//!
//! - [`dump`]: the `ITEM:` block parser ([`DumpReader`]), streaming one frame at a time with
//!   line numbers; its rows parsed in parallel blocks (`row_block`).
//! - [`columns`]: internal quantity → dump column ([`ColumnMap`]), layouts `vector`,
//!   `lammps-pair-local` (contacts) and `vector`, `lammps-wall-gran` (walls).
//! - [`frames`]: [`FrameStream`], the [`grainfield_core::Frame`] iterator, and its builder.
//! - [`pieces`]: dumps written in pieces, one per writing processor (`dump … file.*.%`).
//! - [`by_time`]: the files of a one-file-per-step series that can hold a time range.
//!
//! Sign conventions (docs/method.md §1–§2): pair force f_ij on i (`id1`) from j (`id2`); torques
//! m_ij about the centre of i, m_ji about the centre of j; wall normals from the particle centre
//! into the wall.

pub mod by_time;
pub mod columns;
pub mod dump;
pub mod frames;
pub mod pieces;
mod row_block;

pub use columns::{ColumnKeyError, ColumnMap, ColumnTable, ContactLayout, WallLayout};
pub use dump::{BoxBounds, DumpHeader, DumpKind, DumpReader, Row, RowSelection, ValueKind};
pub use frames::{expand_paths, natural_cmp, FrameStream, FrameStreamBuilder, FramesBetween};
pub use pieces::expand_pieces;

//! grainfield-core: the types every grainfield engine shares.
//!
//! - [`atomic`]: the atomic file writer every writer uses (temporary file, sync, rename).
//! - [`math`]: the scalar and vector types (f64, [`glam::DVec3`]) and the tensor helpers.
//! - [`frame`]: one DEM snapshot stored as structure-of-arrays: particles, pair contacts and
//!   wall contacts, with the sign conventions of docs/method.md §1–§2 stated once.
//! - [`field_table`]: the table of averaged fields (named columns, one row per time and probe)
//!   that the averaging engine fills and the field writers read.
//! - [`units`]: the reduced unit system used inside the code and the conversions at the edges.
//! - [`wall`]: wall shapes (plane, plate with a hole, cylinder, cone) for the DEM and the
//!   averaging: distances, closest points, normals, contacts, mirror images.
#![warn(missing_docs)]

pub mod atomic;
pub mod field_table;
pub mod frame;
pub mod math;
pub mod units;
pub mod wall;

pub use field_table::{FieldColumns, FieldTable};
pub use frame::{Frame, PairContacts, Particles, SimBox, WallContacts};
pub use math::{Real, Tensor3, Vec3};

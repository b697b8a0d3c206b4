//! grainfield-core: the types every grainfield engine shares.
//!
//! - [`math`]: the scalar and vector types (f64, [`glam::DVec3`]) and the tensor helpers.
//! - [`frame`]: one DEM snapshot stored as structure-of-arrays: particles, pair contacts and
//!   wall contacts, with the sign conventions of METHOD.md §1–§2 stated once.
//! - [`units`]: the reduced unit system used inside the code and the conversions at the edges.
//! - [`wall`]: wall shapes (plane, plate with a hole, cylinder, cone) for the DEM and the
//!   averaging: distances, closest points, normals, contacts, mirror images.
#![warn(missing_docs)]

pub mod frame;
pub mod math;
pub mod units;
pub mod wall;

pub use frame::{Frame, PairContacts, Particles, SimBox, WallContacts};
pub use math::{Real, Tensor3, Vec3};

//! grainfield-dem: the DEM engine (the paper's "modified DEM", docs/method.md §10–§11).
//!
//! Spheres with Hertz normal forces, simplified Mindlin–Deresiewicz tangential forces and
//! rolling friction; walls from `grainfield_core::wall` (plane, plate with an orifice and its
//! rim, cylinder, cone) switched on and off in time; a sink that removes and counts particles;
//! cell lists with a Verlet skin and spatial re-sorting; velocity-Verlet integration; rayon
//! parallelism with results bit-identical to the serial path; optionally periodic along any
//! of x, y, z ([`periodic`]).
//!
//! Folders follow the time step ([`pipeline::Simulation::step`]):
//! [`integrate`] (kick, drift) → [`wall`] (sink, switching) → [`neighbor`] (rebuild when a
//! particle moved more than half the skin) → [`contact`] (pairs, then walls) → [`integrate`]
//! (kick). [`insert`] places particles at random without overlap; [`output`] turns the state
//! into `grainfield_core::Frame`s; [`checkpoint`] saves and restores the exact state;
//! [`periodic`] holds the periodic box (wrapping, minimum image).
//!
//! Units: reduced, d = m = g = 1 (docs/method.md §1): the reference particle has diameter 1 and
//! mass 1, so its density is 6/π; time is in √(d/g), forces in mg, moduli in mg/d².
//!
//! ```
//! use grainfield_core::{Vec3, wall::{WallShape, plane::Plane}};
//! use grainfield_dem::prelude::*;
//! let model = ContactModel::single(
//!     Material { youngs_modulus: 5e4, poisson_ratio: 0.3 },
//!     Interaction { friction: 0.6, rolling_friction: 0.001, normal_damping: 0.1, tangential_damping: 0.3 },
//!     Interaction { friction: 0.3, rolling_friction: 0.001, normal_damping: 0.1, tangential_damping: 0.3 },
//!     ContactOptions::default(),
//! );
//! let floor = Wall::new(WallShape::Plane(Plane::new(Vec3::ZERO, Vec3::Z).unwrap()));
//! let ball = ParticleSpec { id: 1, position: Vec3::new(0.0, 0.0, 2.0), velocity: Vec3::ZERO,
//!     spin: Vec3::ZERO, radius: 0.5, mass: 1.0, material: 0 };
//! let mut sim = Simulation::new(vec![ball], vec![floor], model, SimulationParams::default(), None).unwrap();
//! sim.run_until(1.0);
//! assert!((sim.particles().position[0].z - 1.5).abs() < 1e-9);
//! ```
#![warn(missing_docs)]

pub mod checkpoint;
pub mod contact;
pub mod counters;
pub mod error;
pub mod insert;
pub mod integrate;
pub mod neighbor;
pub mod output;
pub mod particles;
pub mod periodic;
pub mod pipeline;
pub mod wall;

pub use error::DemError;

/// The types most programs need.
pub mod prelude {
    pub use crate::contact::{ContactModel, ContactOptions, Interaction, Material, RollingMode};
    pub use crate::error::DemError;
    pub use crate::insert::{Insertion, InsertionRegion, RadiusDistribution};
    pub use crate::particles::{ParticleSet, ParticleSpec};
    pub use crate::periodic::PeriodicBox;
    pub use crate::pipeline::{Energies, Simulation, SimulationParams};
    pub use crate::wall::{Sink, Wall};
}

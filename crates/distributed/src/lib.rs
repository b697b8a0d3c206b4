//! grainfield-distributed: the pure logic of an averaging run spread over ranks (MPI in the
//! binary's `mpi` feature; docs/mpi.md), testable without MPI.
//!
//! A run over N ranks is a grid of time groups × probe parts ([`plan`]): the output times,
//! sorted, are cut into contiguous groups, the probes (in output order) into contiguous
//! parts, and rank r holds time group r / parts and probe part r % parts. One reader prepares
//! each whole frame once (its checks, its cell-list grids) and sends each rank that needs it
//! the part of it within the reach of the rank's probes ([`part`]), as bytes ([`wire`]). The
//! rank averages its part on the whole frame's grids, so each of its probes sums the same
//! items in the same order as the serial run, and rank 0 puts the rows back in the serial
//! order ([`plan::Plan::assemble`]): the output equals the serial one bit for bit.
#![warn(missing_docs)]

pub mod part;
pub mod plan;
pub mod wire;

pub use part::PartReach;
pub use plan::{Plan, RankWork};

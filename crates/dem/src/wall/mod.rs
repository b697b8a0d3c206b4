//! Walls of the simulation: the shared geometry of `grainfield_core::wall` with a material
//! (this file), their switching on and off in time ([`switching`]) and the sink that removes
//! particles below a height ([`sink`]); in the time step both run after the drift and before
//! the neighbour update.
//!
//! Particle–wall contacts use [`WallShape::contact`]: contact point on the surface, unit normal
//! from the particle centre into the wall, overlap. Walls are at rest.

pub mod sink;
pub mod switching;

pub use sink::Sink;

use grainfield_core::wall::WallShape;
use grainfield_core::Real;

/// One wall.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    /// The shape.
    pub shape: WallShape,
    /// Material index into the contact model.
    pub material: u16,
    /// The wall exists from this time on (`None`: from the start).
    pub active_from: Option<Real>,
    /// The wall is removed at this time (`None`: never).
    pub active_until: Option<Real>,
    /// Optional name for messages and outputs.
    pub name: Option<String>,
}

impl Wall {
    /// An always-active wall of material 0.
    pub fn new(shape: WallShape) -> Self {
        Wall {
            shape,
            material: 0,
            active_from: None,
            active_until: None,
            name: None,
        }
    }

    /// With a material.
    pub fn with_material(mut self, material: u16) -> Self {
        self.material = material;
        self
    }

    /// The shape used to find candidate contacts at neighbour-list rebuilds: finite axial
    /// extents are widened by `margin` so that a particle entering the extent between rebuilds
    /// is not missed.
    pub(crate) fn candidate_shape(&self, margin: Real) -> WallShape {
        let mut s = self.shape.clone();
        match &mut s {
            WallShape::Cylinder(c) => {
                if let Some((a, b)) = c.extent.as_mut() {
                    *a -= margin;
                    *b += margin;
                }
            }
            WallShape::Cone(c) => {
                if let Some((a, b)) = c.extent.as_mut() {
                    *a -= margin;
                    *b += margin;
                }
            }
            _ => {}
        }
        s
    }
}

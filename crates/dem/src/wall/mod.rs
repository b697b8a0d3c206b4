//! Walls of the simulation (the shared geometry of `grainfield_core::wall`, switched on and off
//! in time) and the sink that removes particles below a height.
//!
//! A wall is active for t in [active_from, active_until) (either end open). Particle–wall
//! contacts use [`WallShape::contact`]: contact point on the surface, unit normal from the
//! particle centre into the wall, overlap. Walls are at rest.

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

    /// With an activity window [from, until).
    pub fn active(mut self, from: Option<Real>, until: Option<Real>) -> Self {
        self.active_from = from;
        self.active_until = until;
        self
    }

    /// True when the wall exists at time `t`.
    pub fn is_active(&self, t: Real) -> bool {
        self.active_from.is_none_or(|a| t >= a) && self.active_until.is_none_or(|b| t < b)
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

/// Removes particles whose centre falls below `z` (the discharge of a hopper), counting them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sink {
    /// Height (z coordinate) below which particles are removed.
    pub z: Real,
}

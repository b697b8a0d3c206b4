//! The sink: particles whose centre falls below a height (the discharge of a hopper, below
//! the orifice) are removed and counted.
//!
//! A removed particle is flagged and parked far below everything, at rest and apart from the
//! other parked ones, so that it has no contact; it stays in the arrays until the next
//! neighbour-list rebuild drops it (removal changes no other particle's index until then).

use grainfield_core::{Real, Vec3};

use crate::particles::ParticleSet;

/// Removes particles whose centre falls below `z` (the discharge of a hopper), counting them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sink {
    /// Height (z coordinate) below which particles are removed.
    pub z: Real,
}

impl Sink {
    /// Removes (parks) the particles below the sink that are not removed yet; returns how
    /// many.
    pub(crate) fn apply(&self, p: &mut ParticleSet) -> u64 {
        let mut removed = 0;
        for i in 0..p.len() {
            if !p.removed[i] && p.position[i].z < self.z {
                p.removed[i] = true;
                let parked = Vec3::new(0.0, 0.0, -1e9 - 4.0 * p.id[i] as Real);
                p.position[i] = parked;
                p.position_at_rebuild[i] = parked;
                p.velocity[i] = Vec3::ZERO;
                p.spin[i] = Vec3::ZERO;
                p.force[i] = Vec3::ZERO;
                p.torque[i] = Vec3::ZERO;
                removed += 1;
            }
        }
        removed
    }
}

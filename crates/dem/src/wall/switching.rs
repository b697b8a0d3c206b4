//! Wall switching: each wall exists for t in [active_from, active_until) (either end open),
//! e.g. the plate that closes an orifice until the discharge starts.
//!
//! The active state is evaluated after each drift, at the new time; a wall that switched on or
//! off changes the wall candidate lists, so it forces a neighbour-list rebuild.

use grainfield_core::Real;

use super::Wall;

impl Wall {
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
}

/// Sets `active[w]` to whether wall `w` exists at time `t`; true when any wall switched.
pub(crate) fn switch_walls(walls: &[Wall], active: &mut [bool], t: Real) -> bool {
    let mut switched = false;
    for (w, wall) in walls.iter().enumerate() {
        let a = wall.is_active(t);
        if a != active[w] {
            active[w] = a;
            switched = true;
        }
    }
    switched
}

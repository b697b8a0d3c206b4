//! Infinite plane through `point` with unit `normal` pointing into the material.

use crate::math::Vec3;

/// An infinite plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3,
    /// Unit normal into the material.
    pub normal: Vec3,
}

impl Plane {
    /// A plane; `normal` is normalised. `None` for a zero normal.
    pub fn new(point: Vec3, normal: Vec3) -> Option<Self> {
        Some(Plane {
            point,
            normal: normal.try_normalize()?,
        })
    }

    /// Distance to the plane, positive on the material side.
    pub fn signed_distance(&self, x: Vec3) -> f64 {
        (x - self.point).dot(self.normal)
    }

    /// Foot of the perpendicular from `x`.
    pub fn closest_point(&self, x: Vec3) -> Vec3 {
        x - self.signed_distance(x) * self.normal
    }

    /// Reflection of `x` across the plane.
    pub fn mirror(&self, x: Vec3) -> Vec3 {
        x - 2.0 * self.signed_distance(x) * self.normal
    }
}

//! A flat plate: the plane through `point` with unit `normal` (into the material), minus a
//! circular hole of `hole_radius` centred at `point` (the hopper bottom with its orifice).
//!
//! The plate is two-sided for contacts (a particle below it is pushed down). Over the hole the
//! closest surface point is on the rim circle, so a sphere touching the rim edge gets the rim
//! normal (from its centre to the rim point). No image exists across the hole.

use crate::math::Vec3;
use crate::wall::WallContactGeometry;

/// A plane with a circular hole.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    /// Centre of the hole, on the plane.
    pub point: Vec3,
    /// Unit normal into the material.
    pub normal: Vec3,
    /// Radius of the hole (0 for a closed plate).
    pub hole_radius: f64,
}

impl Plate {
    /// A plate; `None` for a zero normal or a negative radius.
    pub fn new(point: Vec3, normal: Vec3, hole_radius: f64) -> Option<Self> {
        if hole_radius.is_nan() || hole_radius < 0.0 {
            return None;
        }
        Some(Plate {
            point,
            normal: normal.try_normalize()?,
            hole_radius,
        })
    }

    /// (height above the plane, in-plane offset from the hole centre).
    fn split(&self, x: Vec3) -> (f64, Vec3) {
        let rel = x - self.point;
        let h = rel.dot(self.normal);
        (h, rel - h * self.normal)
    }

    /// True when the foot of `x` lies on the plate (not over the hole).
    pub fn over_plate(&self, x: Vec3) -> bool {
        self.split(x).1.length() >= self.hole_radius
    }

    /// The closest point of the plate: the foot of the perpendicular, or the nearest rim
    /// point when the foot is over the hole.
    pub fn closest_point(&self, x: Vec3) -> Vec3 {
        let (h, q) = self.split(x);
        let r = q.length();
        if r >= self.hole_radius {
            x - h * self.normal
        } else {
            let dir = if r > 0.0 {
                q / r
            } else {
                crate::math::basis_from_axis(self.normal)
                    .map(|b| b.0)
                    .unwrap_or(Vec3::X)
            };
            self.point + dir * self.hole_radius
        }
    }

    /// Distance to the plate surface, signed by the side of the plane (positive on the
    /// material side).
    pub fn signed_distance(&self, x: Vec3) -> f64 {
        let (h, _) = self.split(x);
        let d = (x - self.closest_point(x)).length();
        if h >= 0.0 {
            d
        } else {
            -d
        }
    }

    /// The surface normal into the material at the closest point: the plane normal over the
    /// plate, the direction from the rim point to `x` over the hole.
    pub fn surface_normal(&self, x: Vec3) -> Vec3 {
        if self.over_plate(x) {
            self.normal
        } else {
            (x - self.closest_point(x)).try_normalize().unwrap_or(self.normal)
        }
    }

    /// Sphere contact: face contact over the plate (either side), rim contact over the hole.
    pub fn contact(&self, x: Vec3, radius: f64) -> Option<WallContactGeometry> {
        let c = self.closest_point(x);
        let gap = x - c;
        let dist = gap.length();
        if dist >= radius {
            return None;
        }
        let normal = if dist > 0.0 { -gap / dist } else { -self.normal };
        Some(WallContactGeometry {
            point: c,
            normal,
            overlap: radius - dist,
        })
    }

    /// Reflection across the plane where the plate is there; `None` over the hole.
    pub fn mirror(&self, x: Vec3) -> Option<Vec3> {
        let (h, q) = self.split(x);
        (q.length() >= self.hole_radius).then(|| x - 2.0 * h * self.normal)
    }
}

//! Wall geometry shared by the DEM and the averaging: one implementation for both.
//!
//! Conventions, for every shape:
//! - The **material side** is where particles live. A plane's `normal` points into the
//!   material; a cylinder and a cone hold the material inside.
//! - [`WallShape::signed_distance`] is the distance from a point to the wall surface, positive
//!   on the material side.
//! - [`WallShape::contact`] of a sphere returns the contact point on the surface and the unit
//!   normal **from the particle centre into the wall** (the `WallContacts::normal` convention
//!   of `frame`), with the overlap δ = R − distance > 0.
//! - [`WallShape::mirror`] maps a point to its image behind the wall (docs/method.md §6), or `None`
//!   where there is no wall to mirror across (the orifice of a plate).
//!
//! Shapes: [`plane`] (infinite), [`plate`] (a plane with a circular hole, including the rim
//! edge), [`cylinder`] (inner surface, finite or infinite), [`cone`] (inner surface).

pub mod cone;
pub mod cylinder;
pub mod plane;
pub mod plate;

use crate::math::Vec3;

/// How images are placed behind curved walls (docs/method.md §6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MirrorMode {
    /// Volume-preserving radial image ρ″ = √(2R² − ρ²) for a cylinder (exact weight).
    #[default]
    VolumePreserving,
    /// Naive reflection ρ″ = 2R − ρ (under-counts by 7.4 % on a cylinder wall of R = 15).
    Naive,
}

/// A sphere–wall contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContactGeometry {
    /// Contact point on the wall surface.
    pub point: Vec3,
    /// Unit normal from the particle centre into the wall.
    pub normal: Vec3,
    /// Overlap δ = R − (distance from the centre to the surface), > 0.
    pub overlap: f64,
}

/// A wall shape.
#[derive(Clone, Debug, PartialEq)]
pub enum WallShape {
    /// Infinite plane.
    Plane(plane::Plane),
    /// Plane with a circular hole.
    Plate(plate::Plate),
    /// Inner surface of a cylinder.
    Cylinder(cylinder::Cylinder),
    /// Inner surface of a cone.
    Cone(cone::Cone),
}

impl WallShape {
    /// Distance to the surface, positive on the material side.
    pub fn signed_distance(&self, x: Vec3) -> f64 {
        match self {
            WallShape::Plane(w) => w.signed_distance(x),
            WallShape::Plate(w) => w.signed_distance(x),
            WallShape::Cylinder(w) => w.signed_distance(x),
            WallShape::Cone(w) => w.signed_distance(x),
        }
    }

    /// The closest point of the surface to `x`.
    pub fn closest_point(&self, x: Vec3) -> Vec3 {
        match self {
            WallShape::Plane(w) => w.closest_point(x),
            WallShape::Plate(w) => w.closest_point(x),
            WallShape::Cylinder(w) => w.closest_point(x),
            WallShape::Cone(w) => w.closest_point(x),
        }
    }

    /// Unit surface normal at the point of the surface closest to `x`, pointing into the
    /// material.
    pub fn normal(&self, x: Vec3) -> Vec3 {
        match self {
            WallShape::Plane(w) => w.normal,
            WallShape::Plate(w) => w.surface_normal(x),
            WallShape::Cylinder(w) => w.surface_normal(x),
            WallShape::Cone(w) => w.surface_normal(x),
        }
    }

    /// The contact of a sphere of radius `radius` centred at `x`, if it overlaps the wall.
    pub fn contact(&self, x: Vec3, radius: f64) -> Option<WallContactGeometry> {
        match self {
            WallShape::Plate(w) => w.contact(x, radius),
            _ => {
                let sd = self.signed_distance(x);
                // Beyond a finite extent there is no wall (sd = +∞).
                if !sd.is_finite() || sd <= -radius {
                    return None;
                }
                let c = self.closest_point(x);
                let gap = x - c;
                let dist = gap.length();
                if sd >= 0.0 && dist >= radius {
                    return None;
                }
                // On the material side the normal into the wall is −gap/|gap|; behind the wall
                // surface (a centre already past it) it is the other way.
                let normal = if dist > 1e-12 * radius.max(1.0) {
                    -gap / dist
                } else {
                    -self.normal(x)
                };
                let (normal, overlap) = if sd >= 0.0 {
                    (normal, radius - dist)
                } else {
                    (-normal, radius + dist)
                };
                Some(WallContactGeometry {
                    point: c,
                    normal,
                    overlap,
                })
            }
        }
    }

    /// The image of `x` behind the wall, if the wall is there to mirror across.
    pub fn mirror(&self, x: Vec3, mode: MirrorMode) -> Option<Vec3> {
        match self {
            WallShape::Plane(w) => Some(w.mirror(x)),
            WallShape::Plate(w) => w.mirror(x),
            WallShape::Cylinder(w) => w.mirror(x, mode),
            WallShape::Cone(w) => w.mirror(x),
        }
    }

    /// Maps a velocity at `x` to the velocity of its image (reflected normal component).
    pub fn mirror_velocity(&self, x: Vec3, v: Vec3) -> Vec3 {
        let n = self.normal(x);
        v - 2.0 * v.dot(n) * n
    }
}

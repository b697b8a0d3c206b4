//! Inner surface of a cone (conical hopper): axis through `origin` along unit `axis`; the
//! radius is `radius` at the origin and grows as radius + z·tan(half_angle) with the axial
//! coordinate z; material inside; optional axial extent.
//!
//! In a meridional plane the wall is the line ρ = R₀ + z tan α; closest points, normals and
//! images are those of that line (the image is the reflection across it).

use crate::math::Vec3;

/// A cone holding the material inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Cone {
    /// A point on the axis where the radius is `radius`.
    pub origin: Vec3,
    /// Unit axis direction (the radius grows along it for a positive half-angle).
    pub axis: Vec3,
    /// Radius at the origin.
    pub radius: f64,
    /// Half-angle α in radians, |α| < π/2.
    pub half_angle: f64,
    /// Axial range, if finite.
    pub extent: Option<(f64, f64)>,
}

impl Cone {
    /// A cone; `None` for a zero axis, a negative radius or |α| ≥ π/2.
    pub fn new(origin: Vec3, axis: Vec3, radius: f64, half_angle: f64, extent: Option<(f64, f64)>) -> Option<Self> {
        if !(radius >= 0.0 && half_angle.abs() < std::f64::consts::FRAC_PI_2) {
            return None;
        }
        Some(Cone {
            origin,
            axis: axis.try_normalize()?,
            radius,
            half_angle,
            extent,
        })
    }

    /// (z, ρ, e_ρ).
    fn split(&self, x: Vec3) -> (f64, f64, Vec3) {
        let rel = x - self.origin;
        let z = rel.dot(self.axis);
        let q = rel - z * self.axis;
        let rho = q.length();
        let dir = q
            .try_normalize()
            .unwrap_or_else(|| crate::math::basis_from_axis(self.axis).map(|b| b.0).unwrap_or(Vec3::X));
        (z, rho, dir)
    }

    fn in_extent(&self, z: f64) -> bool {
        self.extent.is_none_or(|(a, b)| z >= a && z <= b)
    }

    /// Outward unit normal of the wall line in the meridional plane, as (ρ, z) components.
    fn outward(&self) -> (f64, f64) {
        (self.half_angle.cos(), -self.half_angle.sin())
    }

    /// Distance to the wall line, positive inside; +∞ beyond a finite extent.
    pub fn signed_distance(&self, x: Vec3) -> f64 {
        let (z, rho, _) = self.split(x);
        if !self.in_extent(z) {
            return f64::INFINITY;
        }
        let (nr, nz) = self.outward();
        // Point on the line at z = 0 is (R₀, 0); distance along the outward normal, negated.
        -((rho - self.radius) * nr + z * nz)
    }

    /// Closest point of the wall (in the meridional plane of `x`).
    pub fn closest_point(&self, x: Vec3) -> Vec3 {
        let (z, rho, dir) = self.split(x);
        let (nr, nz) = self.outward();
        let s = -((rho - self.radius) * nr + z * nz);
        let (rc, zc) = (rho + s * nr, z + s * nz);
        self.origin + zc * self.axis + dir * rc
    }

    /// Inward surface normal.
    pub fn surface_normal(&self, x: Vec3) -> Vec3 {
        let (_, _, dir) = self.split(x);
        let (nr, nz) = self.outward();
        -(dir * nr + self.axis * nz)
    }

    /// Reflection across the wall line in the meridional plane.
    pub fn mirror(&self, x: Vec3) -> Option<Vec3> {
        let (z, _, _) = self.split(x);
        if !self.in_extent(z) {
            return None;
        }
        let d = self.signed_distance(x);
        Some(x - 2.0 * d * self.surface_normal(x))
    }
}

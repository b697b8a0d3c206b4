//! Inner surface of a circular cylinder: axis through `origin` along unit `axis`, `radius`,
//! material inside; optionally finite over axial coordinates [z_min, z_max] (open ends: no
//! contact and no image beyond them).

use crate::math::Vec3;
use crate::wall::MirrorMode;

/// A cylinder holding the material inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Cylinder {
    /// A point on the axis.
    pub origin: Vec3,
    /// Unit axis direction.
    pub axis: Vec3,
    /// Radius.
    pub radius: f64,
    /// Axial range (coordinate along `axis` from `origin`), if finite.
    pub extent: Option<(f64, f64)>,
}

impl Cylinder {
    /// A cylinder; `None` for a zero axis or a non-positive radius.
    pub fn new(origin: Vec3, axis: Vec3, radius: f64, extent: Option<(f64, f64)>) -> Option<Self> {
        if radius.is_nan() || radius <= 0.0 {
            return None;
        }
        Some(Cylinder {
            origin,
            axis: axis.try_normalize()?,
            radius,
            extent,
        })
    }

    /// (axial coordinate, radial offset vector from the axis).
    fn split(&self, x: Vec3) -> (f64, Vec3) {
        let rel = x - self.origin;
        let z = rel.dot(self.axis);
        (z, rel - z * self.axis)
    }

    fn in_extent(&self, z: f64) -> bool {
        self.extent.is_none_or(|(a, b)| z >= a && z <= b)
    }

    fn radial_dir(&self, q: Vec3) -> Vec3 {
        q.try_normalize()
            .unwrap_or_else(|| crate::math::basis_from_axis(self.axis).map(|b| b.0).unwrap_or(Vec3::X))
    }

    /// R − ρ (positive inside); beyond a finite extent, +∞ (no wall there).
    pub fn signed_distance(&self, x: Vec3) -> f64 {
        let (z, q) = self.split(x);
        if !self.in_extent(z) {
            return f64::INFINITY;
        }
        self.radius - q.length()
    }

    /// The surface point at the same axial coordinate and azimuth.
    pub fn closest_point(&self, x: Vec3) -> Vec3 {
        let (z, q) = self.split(x);
        self.origin + z * self.axis + self.radial_dir(q) * self.radius
    }

    /// Inward normal −e_ρ.
    pub fn surface_normal(&self, x: Vec3) -> Vec3 {
        -self.radial_dir(self.split(x).1)
    }

    /// The radial image: √(2R² − ρ²) (volume-preserving) or 2R − ρ (naive), same θ and z.
    /// `None` beyond a finite extent or where 2R² − ρ² < 0 (never for points inside).
    pub fn mirror(&self, x: Vec3, mode: MirrorMode) -> Option<Vec3> {
        let (z, q) = self.split(x);
        if !self.in_extent(z) {
            return None;
        }
        let rho = q.length();
        let image = match mode {
            MirrorMode::VolumePreserving => {
                let s = 2.0 * self.radius * self.radius - rho * rho;
                if s < 0.0 {
                    return None;
                }
                s.sqrt()
            }
            MirrorMode::Naive => 2.0 * self.radius - rho,
        };
        Some(self.origin + z * self.axis + self.radial_dir(q) * image)
    }
}

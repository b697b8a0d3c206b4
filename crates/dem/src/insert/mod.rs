//! Insertion: random positions without overlap in a region, seeded and reproducible.
//!
//! Random sequential addition: candidate centres are drawn uniformly in the region shrunk by
//! the particle's radius (so the sphere lies inside), and accepted when they overlap neither
//! the particles already placed nor `existing` ones. A hash grid makes each test O(1). The
//! same seed and inputs give the same particles. Settling is then just running the simulation
//! under gravity. Random sequential addition jams near a packing fraction of 0.38: ask for a
//! region large enough for about 0.3. A request above [`JAMMING_FRACTION`] cannot succeed and
//! is refused before anything is allocated (a count of 10⁹ would otherwise allocate its
//! particles first and abort).

pub mod rng;

use grainfield_core::{Real, Vec3};

use crate::error::DemError;
use crate::particles::ParticleSpec;
pub use rng::Rng;

/// The jamming limit of random sequential addition of equal spheres (0.3841, Torquato,
/// Uche & Stillinger, Phys. Rev. E 74, 061308 (2006)), rounded up: no insertion in this
/// module can place a larger packing fraction of the region, so a request above it is refused
/// at once.
pub const JAMMING_FRACTION: Real = 0.385;

/// Where centres may go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InsertionRegion {
    /// Axis-aligned box.
    Box {
        /// Lower corner.
        lo: Vec3,
        /// Upper corner.
        hi: Vec3,
    },
    /// Vertical cylinder (axis along z) through `center` (x, y), radius, z range.
    Cylinder {
        /// Axis position (x, y).
        center: [Real; 2],
        /// Radius.
        radius: Real,
        /// Lowest z.
        z_min: Real,
        /// Highest z.
        z_max: Real,
    },
}

impl InsertionRegion {
    /// Volume of the region.
    pub fn volume(&self) -> Real {
        match *self {
            InsertionRegion::Box { lo, hi } => {
                let e = (hi - lo).max(Vec3::ZERO);
                e.x * e.y * e.z
            }
            InsertionRegion::Cylinder {
                radius, z_min, z_max, ..
            } => std::f64::consts::PI * radius * radius * (z_max - z_min).max(0.0),
        }
    }

    /// Bounding box.
    fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            InsertionRegion::Box { lo, hi } => (lo, hi),
            InsertionRegion::Cylinder {
                center,
                radius,
                z_min,
                z_max,
            } => (
                Vec3::new(center[0] - radius, center[1] - radius, z_min),
                Vec3::new(center[0] + radius, center[1] + radius, z_max),
            ),
        }
    }

    /// A uniform random centre for a sphere of radius `r` inside the region, or `None` if the
    /// sphere does not fit.
    fn sample(&self, r: Real, rng: &mut Rng) -> Option<Vec3> {
        match *self {
            InsertionRegion::Box { lo, hi } => {
                let (a, b) = (lo + Vec3::splat(r), hi - Vec3::splat(r));
                if a.cmpgt(b).any() {
                    return None;
                }
                Some(Vec3::new(rng.range(a.x, b.x), rng.range(a.y, b.y), rng.range(a.z, b.z)))
            }
            InsertionRegion::Cylinder {
                center,
                radius,
                z_min,
                z_max,
            } => {
                let rr = radius - r;
                if rr < 0.0 || z_max - r < z_min + r {
                    return None;
                }
                // Uniform in the disc: ρ = rr √u.
                let rho = rr * rng.uniform().sqrt();
                let th = 2.0 * std::f64::consts::PI * rng.uniform();
                Some(Vec3::new(
                    center[0] + rho * th.cos(),
                    center[1] + rho * th.sin(),
                    rng.range(z_min + r, z_max - r),
                ))
            }
        }
    }
}

/// Particle radii.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RadiusDistribution {
    /// All the same radius.
    Monodisperse(Real),
    /// Uniform in [min, max].
    Uniform {
        /// Smallest radius.
        min: Real,
        /// Largest radius.
        max: Real,
    },
}

impl RadiusDistribution {
    /// The largest radius.
    pub fn max(&self) -> Real {
        match *self {
            RadiusDistribution::Monodisperse(r) => r,
            RadiusDistribution::Uniform { max, .. } => max,
        }
    }

    /// Mean of R³ (for the solid volume).
    pub fn mean_cube(&self) -> Real {
        match *self {
            RadiusDistribution::Monodisperse(r) => r * r * r,
            RadiusDistribution::Uniform { min, max } => {
                if max > min {
                    (max.powi(4) - min.powi(4)) / (4.0 * (max - min))
                } else {
                    min * min * min
                }
            }
        }
    }

    fn sample(&self, rng: &mut Rng) -> Real {
        match *self {
            RadiusDistribution::Monodisperse(r) => r,
            RadiusDistribution::Uniform { min, max } => rng.range(min, max),
        }
    }
}

/// What to insert.
#[derive(Clone, Debug, PartialEq)]
pub struct Insertion {
    /// Region for the centres.
    pub region: InsertionRegion,
    /// Number of particles.
    pub count: usize,
    /// Radii.
    pub radius: RadiusDistribution,
    /// Particle density (reduced units: 6/π gives m = 1 for d = 1).
    pub density: Real,
    /// Material index.
    pub material: u16,
    /// Seed of the random stream.
    pub seed: u64,
    /// Initial velocity of every particle.
    pub velocity: Vec3,
    /// Id of the first particle; the others follow.
    pub first_id: u64,
    /// Attempts allowed per particle before giving up. Default 10 000.
    pub max_attempts: u64,
}

impl Insertion {
    /// `count` particles of `radius` and `density` in `region`, material 0, at rest, ids from 1.
    pub fn new(region: InsertionRegion, count: usize, radius: RadiusDistribution, density: Real, seed: u64) -> Self {
        Insertion {
            region,
            count,
            radius,
            density,
            material: 0,
            seed,
            velocity: Vec3::ZERO,
            first_id: 1,
            max_attempts: 10_000,
        }
    }

    /// Draws the particles, avoiding overlaps with each other and with `existing`
    /// (centre, radius) spheres.
    pub fn generate(&self, existing: &[(Vec3, Real)]) -> Result<Vec<ParticleSpec>, DemError> {
        if self.max_attempts == 0 {
            return Err(DemError::parameter(
                "insertion.max_attempts",
                "expected at least 1 attempt per particle, found 0",
            ));
        }
        let solid = self.count as Real * 4.0 / 3.0 * std::f64::consts::PI * self.radius.mean_cube();
        let fraction = solid / self.region.volume().max(Real::MIN_POSITIVE);
        if fraction.is_nan() || fraction > JAMMING_FRACTION {
            return Err(DemError::parameter(
                "insertion.count",
                format!(
                    "{} particles fill {fraction:.3e} of the region's volume {:.6e}, above the jamming limit {JAMMING_FRACTION} of random insertion: use fewer particles or a larger region (about 0.3 works)",
                    self.count,
                    self.region.volume()
                ),
            ));
        }
        let mut rng = Rng::new(self.seed);
        let (lo, hi) = self.region.bounds();
        let rmax = self.radius.max().max(existing.iter().map(|e| e.1).fold(0.0, Real::max));
        if rmax.is_nan() || rmax <= 0.0 {
            return Err(DemError::parameter("radius", "particle radii must be positive"));
        }
        let cell = 2.0 * rmax;
        let dims = ((hi - lo) / cell).ceil().max(Vec3::ONE);
        let dims = [dims.x as usize, dims.y as usize, dims.z as usize];
        let ncell = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
        if ncell > 50_000_000 {
            return Err(DemError::parameter(
                "insertion.region",
                "region too large for the particle size",
            ));
        }
        let cell_of = |x: Vec3| -> Option<[usize; 3]> {
            let q = ((x - lo) / cell).floor();
            if q.x < 0.0 || q.y < 0.0 || q.z < 0.0 {
                return None;
            }
            let q = [q.x as usize, q.y as usize, q.z as usize];
            (q[0] < dims[0] && q[1] < dims[1] && q[2] < dims[2]).then_some(q)
        };
        let index = |q: [usize; 3]| (q[2] * dims[1] + q[1]) * dims[0] + q[0];
        // Head-of-list per cell and next pointers (a linked-cell list).
        let mut head = vec![u32::MAX; ncell];
        let mut next: Vec<u32> = Vec::new();
        let mut spheres: Vec<(Vec3, Real)> = Vec::new();
        let add = |x: Vec3, r: Real, head: &mut Vec<u32>, next: &mut Vec<u32>, spheres: &mut Vec<(Vec3, Real)>| {
            let k = spheres.len() as u32;
            spheres.push((x, r));
            match cell_of(x) {
                Some(q) => {
                    let c = index(q);
                    next.push(head[c]);
                    head[c] = k;
                }
                None => next.push(u32::MAX),
            }
        };
        let mut outside: Vec<(Vec3, Real)> = Vec::new();
        for &(x, r) in existing {
            if cell_of(x).is_some() {
                add(x, r, &mut head, &mut next, &mut spheres);
            } else {
                outside.push((x, r));
            }
        }
        let first_new = spheres.len();
        let mut attempts = 0u64;
        let mut out = Vec::with_capacity(self.count);
        for k in 0..self.count {
            let r = self.radius.sample(&mut rng);
            let mut placed = false;
            for _ in 0..self.max_attempts {
                attempts += 1;
                let Some(x) = self.region.sample(r, &mut rng) else {
                    break;
                };
                let q = cell_of(x).expect("samples lie in the bounding box");
                let mut ok = outside
                    .iter()
                    .all(|&(y, ry)| (x - y).length_squared() >= (r + ry) * (r + ry));
                if ok {
                    'cells: for dz in -1i64..=1 {
                        for dy in -1i64..=1 {
                            for dx in -1i64..=1 {
                                let c = [q[0] as i64 + dx, q[1] as i64 + dy, q[2] as i64 + dz];
                                if c.iter().zip(dims).any(|(&v, d)| v < 0 || v >= d as i64) {
                                    continue;
                                }
                                let mut s = head[index([c[0] as usize, c[1] as usize, c[2] as usize])];
                                while s != u32::MAX {
                                    let (y, ry) = spheres[s as usize];
                                    if (x - y).length_squared() < (r + ry) * (r + ry) {
                                        ok = false;
                                        break 'cells;
                                    }
                                    s = next[s as usize];
                                }
                            }
                        }
                    }
                }
                if ok {
                    add(x, r, &mut head, &mut next, &mut spheres);
                    let mass = self.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                    out.push(ParticleSpec {
                        id: self.first_id + k as u64,
                        position: x,
                        velocity: self.velocity,
                        spin: Vec3::ZERO,
                        radius: r,
                        mass,
                        material: self.material,
                    });
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(DemError::InsertionFailed {
                    placed: spheres.len() - first_new,
                    requested: self.count,
                    attempts,
                    fraction,
                });
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: insertion is reproducible for a seed and places spheres without overlap inside
    /// the region.
    #[test]
    fn reproducible_without_overlap() {
        let region = InsertionRegion::Cylinder {
            center: [0.0, 0.0],
            radius: 5.0,
            z_min: 0.0,
            z_max: 10.0,
        };
        let ins = Insertion::new(
            region,
            300,
            RadiusDistribution::Uniform { min: 0.4, max: 0.5 },
            6.0 / std::f64::consts::PI,
            42,
        );
        let a = ins.generate(&[]).unwrap();
        let b = ins.generate(&[]).unwrap();
        assert_eq!(a, b);
        for (k, p) in a.iter().enumerate() {
            let rho = (p.position.x.powi(2) + p.position.y.powi(2)).sqrt();
            assert!(rho + p.radius <= 5.0 + 1e-12);
            assert!(p.position.z - p.radius >= 0.0 && p.position.z + p.radius <= 10.0);
            for q in &a[..k] {
                assert!((p.position - q.position).length() >= p.radius + q.radius);
            }
        }
        // Packing fraction 0.38 (570 spheres of volume π/6 in 250π): below the jamming limit,
        // so the attempts run out instead.
        let mut crowded = Insertion::new(region, 570, RadiusDistribution::Monodisperse(0.5), 1.0, 1);
        crowded.max_attempts = 100;
        let e = crowded.generate(&[]).unwrap_err().to_string();
        assert!(e.contains("of 570 particles"), "{e}");
    }

    /// Proves: a count that cannot fit (10⁹ spheres, fraction 6.7e5 of the region) and
    /// `max_attempts = 0` are refused before anything is allocated, naming the parameter;
    /// without the up-front check the first would allocate 10⁹ particles and abort.
    #[test]
    fn impossible_requests_are_refused_before_allocating() {
        let region = InsertionRegion::Cylinder {
            center: [0.0, 0.0],
            radius: 5.0,
            z_min: 0.0,
            z_max: 10.0,
        };
        let huge = Insertion::new(region, 1_000_000_000, RadiusDistribution::Monodisperse(0.5), 1.0, 1);
        let e = huge.generate(&[]).unwrap_err().to_string();
        assert!(
            e.starts_with("insertion.count: 1000000000 particles fill 6.667e5 of the region's volume")
                && e.contains("above the jamming limit 0.385"),
            "{e}"
        );
        let mut none = Insertion::new(region, 10, RadiusDistribution::Monodisperse(0.5), 1.0, 1);
        none.max_attempts = 0;
        let e = none.generate(&[]).unwrap_err().to_string();
        assert_eq!(
            e,
            "insertion.max_attempts: expected at least 1 attempt per particle, found 0"
        );
    }
}

//! grainfield-testkit: what tests and benches share, one of each (dev-only, never published).
//!
//! - [`Rng`]: the one seeded generator, the DEM's insertion RNG itself (xoshiro256** seeded by
//!   SplitMix64, reference outputs pinned in `grainfield_dem::insert`), with [`RngExt`] for the
//!   draws scenes are made of (vectors, directions, points in a ball, indices).
//! - [`digest`]: the one hash of results (FNV-1a, 64 bits, from the `fnv` crate) over the bits of
//!   a sequence of floats, for telling whether two builds computed the same numbers.
//! - [`bed`]: synthetic lattice beds (periodic, walled, in a cylinder) of any size.
//! - [`dump_pieces`]: a LAMMPS dump cut into the per-processor pieces of `dump … file.*.%`.
//! - [`dump_edit`]: one value of a text dump spoilt, for the tests of a reader's errors.
//! - [`frame_text`]: an exact text form of frames, for the frames committed binary fixtures
//!   must decode to.
#![warn(missing_docs)]

pub mod bed;
pub mod dump_edit;
pub mod dump_pieces;
pub mod frame_text;

use std::hash::Hasher;

use grainfield_core::Vec3;

pub use grainfield_dem::insert::Rng;

/// Draws built on [`Rng::uniform`] and [`Rng::normal`].
pub trait RngExt {
    /// Uniform in `0..n` (`n > 0`; the modulo bias is below 2⁻⁴⁰ for the sizes tests use).
    fn below(&mut self, n: u64) -> u64;
    /// Three independent normal deviates times `scale`.
    fn normal_vec(&mut self, scale: f64) -> Vec3;
    /// Uniform in the cube `[-half, half)³`.
    fn cube_vec(&mut self, half: f64) -> Vec3;
    /// A uniformly distributed unit vector (rejection from the cube).
    fn unit_vec(&mut self) -> Vec3;
    /// Uniform in the ball of radius `r` about the origin.
    fn in_ball(&mut self, r: f64) -> Vec3;
}

impl RngExt for Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }

    fn normal_vec(&mut self, scale: f64) -> Vec3 {
        Vec3::new(self.normal(), self.normal(), self.normal()) * scale
    }

    fn cube_vec(&mut self, half: f64) -> Vec3 {
        Vec3::new(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }

    fn unit_vec(&mut self) -> Vec3 {
        loop {
            let v = self.cube_vec(1.0);
            let l2 = v.length_squared();
            if l2 > 1e-4 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }

    fn in_ball(&mut self, r: f64) -> Vec3 {
        self.unit_vec() * (r * self.uniform().cbrt())
    }
}

/// FNV-1a (64 bits) over the little-endian bytes of each value's bits: equal for two runs
/// exactly when they computed the same numbers (up to a 2⁻⁶⁴ chance).
pub fn digest(values: impl IntoIterator<Item = f64>) -> u64 {
    let mut h = fnv::FnvHasher::default();
    for v in values {
        h.write(&v.to_bits().to_le_bytes());
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the digest is FNV-1a 64 (offset basis 0xcbf29ce484222325 for no input; the
    /// published vector for the one byte "a" is 0xaf63dc4c8601ec8c).
    #[test]
    fn digest_is_fnv1a_64() {
        assert_eq!(digest([]), 0xcbf2_9ce4_8422_2325);
        let mut h = fnv::FnvHasher::default();
        h.write(b"a");
        assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
        assert_ne!(digest([0.0]), digest([-0.0]));
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut r = Rng::new(3);
        for _ in 0..1000 {
            assert!(r.below(7) < 7);
            let c = r.cube_vec(2.0);
            assert!(c.abs().max_element() <= 2.0);
            assert!((r.unit_vec().length() - 1.0).abs() < 1e-12);
            assert!(r.in_ball(0.5).length() <= 0.5 + 1e-12);
        }
    }
}

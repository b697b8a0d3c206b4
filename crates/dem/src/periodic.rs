//! The periodic box: bounds, which axes are periodic, wrapping and the minimum image.
//!
//! Along a periodic axis a the box spans [lo_a, hi_a) with length L_a = hi_a − lo_a. Centres
//! are wrapped into [lo_a, hi_a) after every drift ([`crate::integrate::kick_drift`]) and at
//! every neighbour-list rebuild; wrapping changes no particle's id, so contacts and their
//! tangential histories survive it. A pair's branch vector d = r_j − r_i is the minimum image:
//! with both centres in the box, |d_a| < L_a, and one shift of ±L_a brings d_a into
//! [−L_a/2, L_a/2] ([`PeriodicBox::minimum_image`]).
//!
//! Every periodic length must be at least 2 (2 R_max + skin), twice the neighbour list's
//! cutoff, so that each listed pair has exactly one image within the cutoff (checked when a
//! simulation is set up or restored, naming the axis). Components of `lo` and `hi` along
//! axes that are not periodic are not used by the engine (frames span the particles there).
//! Walls are not wrapped: a wall contact sees the wrapped centre.
//!
//! The box has the fields of `grainfield_core::SimBox` (frames carry that one), but not its
//! minimum image: `SimBox::minimum_image` computes d − L round(d/L), which takes any d but
//! costs a division per axis in the pair loop and rounds the other way at |d_a| = L_a/2 (and
//! wherever d_a/L_a rounds to ½). Here both centres are wrapped, so one compare-and-shift with
//! L and L/2 precomputed (`MinimumImage`, the one implementation; [`PeriodicBox::minimum_image`]
//! delegates to it) suffices.

use grainfield_core::{Real, Vec3};

use crate::error::DemError;

/// Axis names, for messages.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// A box with periodic axes (lengths in d).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicBox {
    /// Lower corner.
    pub lo: Vec3,
    /// Upper corner.
    pub hi: Vec3,
    /// Which axes are periodic (x, y, z).
    pub periodic: [bool; 3],
}

impl PeriodicBox {
    /// A box from `lo` to `hi`, periodic along the axes flagged.
    pub fn new(lo: Vec3, hi: Vec3, periodic: [bool; 3]) -> Self {
        PeriodicBox { lo, hi, periodic }
    }

    /// True when at least one axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// Periodic lengths L_a (0 along axes that are not periodic).
    pub fn lengths(&self) -> Vec3 {
        let l = self.hi - self.lo;
        Vec3::new(
            if self.periodic[0] { l.x } else { 0.0 },
            if self.periodic[1] { l.y } else { 0.0 },
            if self.periodic[2] { l.z } else { 0.0 },
        )
    }

    /// `x` wrapped into [lo_a, hi_a) along the periodic axes; unchanged (bit for bit) when it
    /// is inside already.
    #[inline]
    pub fn wrap(&self, mut x: Vec3) -> Vec3 {
        for a in 0..3 {
            if self.periodic[a] {
                let (lo, hi) = (self.lo[a], self.hi[a]);
                let v = x[a];
                if v < lo || v >= hi {
                    let l = hi - lo;
                    let w = v - l * ((v - lo) / l).floor();
                    // Rounding can land a value just outside; it then belongs at lo.
                    x[a] = if (lo..hi).contains(&w) { w } else { lo };
                }
            }
        }
        x
    }

    /// The minimum-image form of a displacement between two wrapped centres (|d_a| < L_a):
    /// one shift of ±L_a along each periodic axis where |d_a| > L_a/2.
    #[inline(always)]
    pub fn minimum_image(&self, d: Vec3) -> Vec3 {
        MinimumImage::new(self).apply(d)
    }

    /// Checks the bounds and that every periodic length is at least `min_length`.
    pub(crate) fn check(&self, min_length: Real) -> Result<(), DemError> {
        for (a, name) in AXES.iter().enumerate() {
            if !self.periodic[a] {
                continue;
            }
            let (lo, hi) = (self.lo[a], self.hi[a]);
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(DemError::parameter(
                    format!("periodic box, axis {name}"),
                    format!("expected finite bounds with hi > lo, found lo = {lo}, hi = {hi}"),
                ));
            }
            if hi - lo < min_length {
                return Err(DemError::parameter(
                    format!("periodic box, axis {name}"),
                    format!(
                        "the periodic length {} is below {min_length} = 2 (2 R_max + skin), twice the neighbour cutoff: make the box wider or the skin smaller",
                        hi - lo
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The minimum image as the pair loop uses it: per axis the length L and L/2 (0 and ∞ along
/// axes that are not periodic, which then pass unchanged).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MinimumImage {
    len: [Real; 3],
    half: [Real; 3],
}

impl MinimumImage {
    /// No periodic axis: every displacement passes unchanged.
    pub(crate) const NONE: MinimumImage = MinimumImage {
        len: [0.0; 3],
        half: [Real::INFINITY; 3],
    };

    pub(crate) fn new(b: &PeriodicBox) -> Self {
        let l = b.lengths();
        let mut m = MinimumImage {
            len: [0.0; 3],
            half: [Real::INFINITY; 3],
        };
        for a in 0..3 {
            if b.periodic[a] {
                m.len[a] = l[a];
                m.half[a] = 0.5 * l[a];
            }
        }
        m
    }

    #[inline(always)]
    pub(crate) fn apply(&self, d: Vec3) -> Vec3 {
        #[inline(always)]
        fn one(d: Real, l: Real, h: Real) -> Real {
            if d > h {
                d - l
            } else if d < -h {
                d + l
            } else {
                d
            }
        }
        Vec3::new(
            one(d.x, self.len[0], self.half[0]),
            one(d.y, self.len[1], self.half[1]),
            one(d.z, self.len[2], self.half[2]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: wrapping lands in [lo, hi), leaves inside points alone bit for bit, and the
    /// minimum image of two wrapped centres is the shortest displacement.
    #[test]
    fn wrap_and_minimum_image() {
        let b = PeriodicBox::new(Vec3::new(-1.0, 0.0, 0.0), Vec3::new(3.0, 5.0, 1.0), [true, true, false]);
        let x = Vec3::new(3.25, -0.5, 7.0);
        assert_eq!(b.wrap(x), Vec3::new(-0.75, 4.5, 7.0));
        let inside = Vec3::new(0.123456789, 4.999999, -3.0);
        assert_eq!(b.wrap(inside), inside);
        assert_eq!(b.wrap(Vec3::new(11.0, 12.0, 0.0)), Vec3::new(-1.0, 2.0, 0.0));
        assert_eq!(b.wrap(Vec3::new(-1.0 - 1e-17, 0.0, 0.0)).x, -1.0);
        let (p, q) = (Vec3::new(-0.9, 0.1, 0.5), Vec3::new(2.9, 4.8, 0.2));
        let d = b.minimum_image(q - p);
        assert!((d - Vec3::new(-0.2, -0.3, -0.3)).length() < 1e-12, "{d}");
        assert_eq!(b.minimum_image(Vec3::new(1.5, -2.0, 9.0)), Vec3::new(1.5, -2.0, 9.0));
        assert!(b.check(4.0).is_ok());
        let e = b.check(4.5).unwrap_err().to_string();
        assert!(
            e.starts_with("periodic box, axis x: the periodic length 4 is below 4.5"),
            "{e}"
        );
    }
}

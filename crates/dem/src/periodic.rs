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
//! The box is `grainfield_core::SimBox` (frames carry the same type), and the pair loop's
//! minimum image is its `MinimumImage`: both centres are wrapped, so one compare-and-shift
//! with L and L/2 precomputed suffices (the type's head says how it differs from
//! `SimBox::minimum_image`, which takes any displacement).

pub use grainfield_core::frame::MinimumImage;
use grainfield_core::{Real, SimBox};

use crate::error::DemError;

/// Axis names, for messages.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// A box with periodic axes (lengths in d): the one box type of grainfield.
pub type PeriodicBox = SimBox;

/// Checks `b`'s bounds and that every periodic length is at least `min_length`.
pub(crate) fn check(b: &PeriodicBox, min_length: Real) -> Result<(), DemError> {
    for (a, name) in AXES.iter().enumerate() {
        if !b.periodic[a] {
            continue;
        }
        let (lo, hi) = (b.lo[a], b.hi[a]);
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

#[cfg(test)]
mod tests {
    use super::*;
    use grainfield_core::Vec3;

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
        let d = MinimumImage::new(&b).apply(q - p);
        assert!((d - Vec3::new(-0.2, -0.3, -0.3)).length() < 1e-12, "{d}");
        assert_eq!(
            MinimumImage::new(&b).apply(Vec3::new(1.5, -2.0, 9.0)),
            Vec3::new(1.5, -2.0, 9.0)
        );
        assert!(check(&b, 4.0).is_ok());
        let e = check(&b, 4.5).unwrap_err().to_string();
        assert!(
            e.starts_with("periodic box, axis x: the periodic length 4 is below 4.5"),
            "{e}"
        );
    }
}

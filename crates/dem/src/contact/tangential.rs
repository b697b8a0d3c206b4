//! Tangential displacement history δ_t.
//!
//! δ_t accumulates v_t Δt over the life of a contact (it is stored per neighbour-list entry, so
//! reading it costs nothing in the force loop). Each step, before the increment, it is rotated
//! into the current tangent plane with its magnitude kept: δ_t ← (δ_t − (δ_t·n)n) |δ_t|/|…|.
//! It is reset to zero when the contact opens.
//!
//! Across neighbour-list rebuilds (where particles are also re-sorted) the history follows the
//! particle ids: the new entry (i, j) takes the value of the old entry of the same two
//! particles, negated when their order in the entry swapped (δ_t is the displacement of i
//! relative to j). Wall histories are keyed by (particle, wall index).

use grainfield_core::{Real, Vec3};

/// δ_t rotated into the plane normal to `n` (unit), magnitude kept; zero stays zero.
#[inline(always)]
pub fn rotate_into_plane(h: Vec3, n: Vec3) -> Vec3 {
    // Branch-free (it runs in the vectorised pair loop): zero and degenerate inputs give zero.
    let h2 = h.length_squared();
    let p = h - h.dot(n) * n;
    let p2 = p.length_squared();
    let ok = p2 > 0.0;
    // Guarded by `max`, not by selecting 1.0 (LLVM splits that division into two).
    let s = (h2 / p2.max(Real::MIN_POSITIVE)).sqrt();
    p * if ok { s } else { 0.0 }
}

/// The old history of the entry linking old particles `a` and `b` in the CSR list
/// (`start`, `nbr`, `history`), oriented as "a relative to b"; zero when absent.
#[inline]
pub(crate) fn find_pair_history(start: &[u32], nbr: &[u32], history: &[Vec3], a: u32, b: u32) -> Vec3 {
    let (lo, hi, sign) = if a < b { (a, b, 1.0) } else { (b, a, -1.0) };
    let lo = lo as usize;
    if lo + 1 >= start.len() {
        return Vec3::ZERO;
    }
    let (s, e) = (start[lo] as usize, start[lo + 1] as usize);
    for k in s..e {
        if nbr[k] == hi {
            return history[k] * sign;
        }
    }
    Vec3::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the rotation keeps the magnitude and removes the normal component.
    #[test]
    fn rotation_keeps_magnitude() {
        let h = Vec3::new(0.3, -0.1, 0.2);
        let n = Vec3::new(1.0, 1.0, 0.5).normalize();
        let r = rotate_into_plane(h, n);
        assert!((r.length() - h.length()).abs() < 1e-15);
        assert!(r.dot(n).abs() < 1e-15);
        assert_eq!(rotate_into_plane(Vec3::ZERO, n), Vec3::ZERO);
    }
}

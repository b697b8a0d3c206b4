//! MercuryCG's contact weight for the Gaussian kernel (docs/method.md §4, "Contact weights:
//! grainfield and MercuryCG"), offered so that a MercuryCG user can reproduce an old `.stat`
//! file before moving to grainfield's own weight.
//!
//! MercuryCG integrates the **uncut** Gaussian of width w along the contact from r_I to r_P
//! and applies the cut-off c = 3w as a flat-capped cylinder around the contact: with the unit
//! normal n = (r_P − r_I)/d, i = (r_I − r)·n, p = (r_P − r)·n and t² = |r_P − r|² − p²,
//!
//! ψ(r) = A(d) [erf(p/(√2 w)) − erf(i/(√2 w))] exp(−t²/(2w²))  for i ≤ c, p ≥ −c, t² ≤ c²,
//!
//! A(d) = [1/(2πw²(1 − e^{−c²/(2w²)}))] · ½/(F(c + d) − F(c)),
//! F(x) = x erf(x/(√2 w)) + (√2 w/√π) e^{−x²/(2w²)} (F is even, so F(−c) = F(c)),
//!
//! which integrates to 1 over the cylinder: the cross-section integral of the exponential is
//! the first factor's inverse, and the axial integral of the erf difference over the
//! cylinder's length is 2(F(c + d) − F(c)). MercuryCG also skips every grid point outside the
//! contact's axis-aligned bounding box grown by c, on the low side strictly; that rule is kept,
//! in coordinates relative to r_I (the digits MercuryCG prints do not see the difference).
//! The weight is symmetric in I and P (n → −n swaps and negates i and p).
//!
//! The cylinder's corners lie up to √2 c from the contact segment, outside the capsule of
//! radius c that grainfield's own weight needs: [`MercuryCgWeight::reach`] is the radius the
//! traversal must search.

use grainfield_core::Vec3;
use std::f64::consts::PI;

/// MercuryCG's contact weight for a Gaussian of width w cut at c = 3w.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MercuryCgWeight {
    w: f64,
    c: f64,
    /// 1/(√2 w).
    inv_sqrt2_w: f64,
    /// −1/(2w²).
    neg_inv_2w2: f64,
    /// 1/(2πw²(1 − e^{−c²/(2w²)})): the cross-section normalisation.
    cross: f64,
}

impl MercuryCgWeight {
    /// The weight of a Gaussian of width `w` (positive, finite), cut at 3w.
    pub fn new(w: f64) -> Self {
        let c = 3.0 * w;
        MercuryCgWeight {
            w,
            c,
            inv_sqrt2_w: 1.0 / (std::f64::consts::SQRT_2 * w),
            neg_inv_2w2: -0.5 / (w * w),
            cross: 1.0 / (2.0 * PI * w * w * (1.0 - (-0.5 * (c / w).powi(2)).exp())),
        }
    }

    /// The cut-off radius c = 3w.
    pub fn cutoff(&self) -> f64 {
        self.c
    }

    /// The distance from the contact segment within which a sample can have a nonzero weight:
    /// √2 c, the distance of the cylinder's rim at its caps.
    pub fn reach(&self) -> f64 {
        std::f64::consts::SQRT_2 * self.c
    }

    /// F(x) = x erf(x/(√2 w)) + (√2 w/√π) e^{−x²/(2w²)}.
    fn big_f(&self, x: f64) -> f64 {
        x * libm::erf(x * self.inv_sqrt2_w)
            + (std::f64::consts::SQRT_2 * self.w / PI.sqrt()) * (x * x * self.neg_inv_2w2).exp()
    }

    /// A(d) for a contact of length `d` > 0; the limit d → 0 is handled by
    /// [`MercuryCgWeight::weight`].
    pub fn normalisation(&self, d: f64) -> f64 {
        self.cross * 0.5 / (self.big_f(self.c + d) - self.big_f(self.c))
    }

    /// ψ at the sample r of the contact from r_I to r_P, given a = r_I − r and the branch
    /// b = r_P − r_I, with its normalisation `norm` = A(|b|) from
    /// [`MercuryCgWeight::normalisation`] (computed once per contact).
    #[inline]
    pub fn weight_with(&self, a: Vec3, b: Vec3, norm: f64) -> f64 {
        let c = self.c;
        // The bounding box of the contact grown by c, relative to r_I: the sample r − r_I = −a
        // must satisfy min(0, b) − c < −a ≤ max(0, b) + c on every axis.
        let x = -a;
        let lo = b.min(Vec3::ZERO) - Vec3::splat(c);
        let hi = b.max(Vec3::ZERO) + Vec3::splat(c);
        if !(x.cmpgt(lo).all() && x.cmple(hi).all()) {
            return 0.0;
        }
        let d = b.length();
        if d == 0.0 {
            // The limit d → 0 (F′(x) = erf(x/(√2 w))): ψ = cross e^{−|a|²/(2w²)} /
            // (√(2π) w erf(c/(√2 w))) within |a| ≤ c, the direction of n no longer defined.
            let r2 = a.length_squared();
            if r2 > c * c {
                return 0.0;
            }
            let line = self.inv_sqrt2_w / PI.sqrt() / libm::erf(c * self.inv_sqrt2_w);
            return self.cross * line * (r2 * self.neg_inv_2w2).exp();
        }
        let n = b / d;
        let i = a.dot(n);
        let rp = a + b;
        let p = rp.dot(n);
        let t2 = rp.length_squared() - p * p;
        if i > c || p < -c || t2 > c * c {
            return 0.0;
        }
        norm * (libm::erf(p * self.inv_sqrt2_w) - libm::erf(i * self.inv_sqrt2_w)) * (t2 * self.neg_inv_2w2).exp()
    }

    /// ψ at the sample r of the contact from r_I to r_P (a = r_I − r, b = r_P − r_I).
    pub fn weight(&self, a: Vec3, b: Vec3) -> f64 {
        let d = b.length();
        let norm = if d > 0.0 { self.normalisation(d) } else { 0.0 };
        self.weight_with(a, b, norm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weight is a density: its integral over space is 1 for any contact (docs/method.md
    /// §4). Midpoint rule on a grid of spacing h = w/10 over the cylinder's box: the integrand
    /// is smooth inside the cylinder and jumps at its surface, so the rule's error is of the
    /// order of the surface's share of cells times the jump, ~ h/c · e^{−4.5} ≈ 4e-4; the
    /// tolerance 2e-3 is five times that. A wrong A(d) (for example F(−c) replaced by 0, or
    /// the cross-section normalised by the uncut 2πw²) misses by more than 1 %.
    #[test]
    fn weight_integrates_to_one_over_its_cylinder() {
        let w = 0.5;
        let k = MercuryCgWeight::new(w);
        for b in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.6, -0.5, 0.3),
            Vec3::new(0.0, 0.0, 0.05),
        ] {
            let h = w / 10.0;
            let r_i = Vec3::new(0.013, -0.021, 0.007);
            let lo = r_i + b.min(Vec3::ZERO) - Vec3::splat(k.cutoff());
            let hi = r_i + b.max(Vec3::ZERO) + Vec3::splat(k.cutoff());
            let n = ((hi - lo) / h).ceil();
            let norm = k.normalisation(b.length());
            let mut sum = 0.0;
            for ix in 0..n.x as usize {
                for iy in 0..n.y as usize {
                    for iz in 0..n.z as usize {
                        let r = lo + h * Vec3::new(ix as f64 + 0.5, iy as f64 + 0.5, iz as f64 + 0.5);
                        sum += k.weight_with(r_i - r, b, norm);
                    }
                }
            }
            let total = sum * h * h * h;
            assert!((total - 1.0).abs() < 2e-3, "branch {b}: integral {total}");
        }
    }

    /// Inside the cylinder the weight is the line integral of the uncut 3-D Gaussian from r_I
    /// to r_P, ∫₀^d φ(r_I + s n − r) ds = (1/(2πw²)) e^{−t²/(2w²)} · ½[erf(p/√2w) − erf(i/√2w)],
    /// times 4πw² A(d): checked against adaptive Gauss–Kronrod quadrature of that line integral
    /// (relative tolerance 1e-14), so the closed form's erf
    /// difference and the t² of the probe are the MercuryCG formula's, not only its integral.
    #[test]
    fn weight_is_the_uncut_line_integral_inside_the_cylinder() {
        let w = 0.5;
        let k = MercuryCgWeight::new(w);
        let b = Vec3::new(0.7, 0.4, -0.2);
        let d = b.length();
        let phi = |r: Vec3| (2.0 * PI * w * w).powf(-1.5) * (-r.length_squared() / (2.0 * w * w)).exp();
        let scale = 2.0 * PI * w * w * k.normalisation(d) * 2.0;
        for a in [
            Vec3::new(0.1, -0.2, 0.05),
            Vec3::new(-0.5, 0.3, 0.6),
            Vec3::new(0.9, 0.0, -0.4),
        ] {
            let line = crate::quadrature::integrate(|s| phi(a + s * b) * d, 0.0, 1.0, 1e-14, 0.0);
            let psi = k.weight(a, b);
            assert!(psi > 0.0);
            assert!(
                (psi - scale * line).abs() < 1e-12 * psi.abs(),
                "a = {a}: {psi} vs {}",
                scale * line
            );
        }
    }

    /// The three cuts and the box: a sample just inside each limit has a weight, just outside
    /// none; the cylinder's cap rim (distance √2 c from the segment's end) is inside, and a
    /// sample inside the cylinder but outside the grown bounding box (a diagonal contact) gets
    /// none, as MercuryCG skips it.
    #[test]
    fn cylinder_and_box_limits() {
        let w = 0.5;
        let k = MercuryCgWeight::new(w);
        let c = k.cutoff();
        let b = Vec3::new(1.0, 0.0, 0.0);
        let eps = 1e-9;
        // r_I at the origin; sample r, a = −r.
        let at = |r: Vec3| k.weight(-r, b);
        assert!(at(Vec3::new(-c + eps, 0.0, 0.0)) > 0.0);
        assert_eq!(at(Vec3::new(-c - eps, 0.0, 0.0)), 0.0);
        assert!(at(Vec3::new(1.0 + c - eps, 0.0, 0.0)) > 0.0);
        assert_eq!(at(Vec3::new(1.0 + c + eps, 0.0, 0.0)), 0.0);
        assert!(at(Vec3::new(0.5, c - eps, 0.0)) > 0.0);
        assert_eq!(at(Vec3::new(0.5, c + eps, 0.0)), 0.0);
        let rim = Vec3::new(1.0 + c - eps, (c - eps) / 2f64.sqrt(), (c - eps) / 2f64.sqrt());
        assert!(at(rim) > 0.0 && (rim - Vec3::new(1.0, 0.0, 0.0)).length() > c);
        assert!(rim.length() - 1.0 < k.reach());
        // The low side of the box is strict: exactly at min − c the sample is skipped.
        assert_eq!(at(Vec3::new(-c, 0.0, 0.0)), 0.0);
        // Diagonal contact: a point in the cylinder beyond the box in x.
        let b = Vec3::new(1.0, 1.0, 0.0) / 2f64.sqrt();
        let n = b;
        let side = Vec3::new(1.0, -1.0, 0.0) / 2f64.sqrt();
        let r = b + 0.9 * c * n + 0.9 * c * side;
        assert!(r.x > b.x + c, "outside the box in x");
        assert_eq!(k.weight(-r, b), 0.0);
        let r = b + 0.2 * c * n + 0.2 * c * side;
        assert!(k.weight(-r, b) > 0.0);
    }
}

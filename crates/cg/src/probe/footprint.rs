//! Probe footprints: directions a probe integrates out instead of sampling.
//!
//! A Cartesian grid with `n = 1` in a direction averages its fields over the grid's whole
//! extent in that direction (docs/method.md §8: "integrated out over a given extent, not sampled").
//! The probe at p then has the averaged kernel
//!
//! W(x) = Π_k (1/2a_k) ∫_{−a_k}^{a_k} ds_k · φ(x − Σ_k s_k e_k),   x = r_i − p,
//!
//! i.e. φ convolved with the box B = {Σ s_k e_k : |s_k| ≤ a_k}; W is C^∞ and vanishes where
//! dist(x, B) ≥ c (the support radius).
//! - Point weights: the innermost average is a line integral of φ, done by the kernel's own
//!   segment weight (closed form or clipped Gauss–Legendre); each further averaged direction
//!   adds a tanh–sinh quadrature over exactly the interval where the integrand is non-zero, so
//!   the only non-analytic points are the interval's ends, where the double-exponential rule
//!   keeps converging exponentially (Gauss–Legendre stalls at ~1e-5 there).
//! - Contact (segment) and wall (ray) weights: ∫ W(a + ρd) dρ by the same tanh–sinh rule over
//!   exactly the ρ-interval where dist(a + ρd, B) < c (a convex function of ρ, so the set is
//!   one interval, found by golden-section and bisection); W is C^∞, and the interval's ends
//!   are the only non-analytic points (a 16-point Gauss–Legendre rule there errs by ~1e-6 on a
//!   long wall ray).
//!
//! Cost: a point weight costs 1 (one averaged axis), 55 (two) or 55² (three) kernel line
//! integrals; a contact or ray weight 55 point weights. Averaged directions must be
//! orthonormal.

use crate::kernel::SpaceKernel;
use crate::quadrature::TanhSinh;
use grainfield_core::Vec3;

/// Step and half-count of the tanh–sinh rule of each outer (second and third) averaged
/// direction and along contact segments and wall rays: 55 points. With h = 1/8 a laterally
/// averaged periodic bed reproduces its exact stress to 1.5e-7 (h = 1/6: 1e-6; h = 1/12: < 1e-7
/// at 2.2× the cost).
const OUTER_STEP: f64 = 1.0 / 8.0;
const OUTER_HALF_COUNT: usize = 27;

/// The set of directions a probe averages over.
#[derive(Clone, Debug)]
pub struct Footprint {
    /// Averaged directions: unit vector and half-length a_k of the averaging interval.
    axes: Vec<(Vec3, f64)>,
    outer: TanhSinh,
}

impl Default for Footprint {
    fn default() -> Self {
        Footprint::point()
    }
}

impl Footprint {
    /// A plain point probe: W = φ.
    pub fn point() -> Self {
        Self::averaged(Vec::new())
    }

    /// A probe averaged along the given (orthonormal) axes over ±half-length each.
    pub fn averaged(axes: Vec<(Vec3, f64)>) -> Self {
        Footprint {
            axes,
            outer: TanhSinh::new(OUTER_STEP, OUTER_HALF_COUNT),
        }
    }

    /// True when both footprints average over the same directions and extents.
    pub fn same_as(&self, other: &Footprint) -> bool {
        self.axes == other.axes
    }

    /// True for a plain point probe.
    pub fn is_point(&self) -> bool {
        self.axes.is_empty()
    }

    /// Half-extent per Cartesian component of the region where W can be non-zero.
    pub fn reach(&self, kernel: &SpaceKernel) -> Vec3 {
        let mut ext = Vec3::splat(kernel.support_radius());
        for (e, a) in &self.axes {
            ext += e.abs() * *a;
        }
        ext
    }

    /// W(x), x = r_i − p: the probe's weight of a particle at r_i.
    #[inline]
    pub fn point_weight(&self, kernel: &SpaceKernel, x: Vec3) -> f64 {
        self.point_weight_axes(kernel, x, &self.axes)
    }

    fn point_weight_axes(&self, kernel: &SpaceKernel, x: Vec3, axes: &[(Vec3, f64)]) -> f64 {
        match axes.split_last() {
            None => kernel.value(x),
            Some((&(e, a), [])) => kernel.segment_weight(x + e * a, e * (-2.0 * a)),
            Some((&(e, a), rest)) => {
                // Non-zero where (x·e − s)² < c² − D², D the distance of x to the box of the
                // remaining axes measured across e.
                let c = kernel.support_radius();
                let xe = x.dot(e);
                let r2 = c * c - box_distance2(x - e * xe, rest);
                if r2 <= 0.0 {
                    return 0.0;
                }
                let r = r2.sqrt();
                self.outer_average(a, xe - r, xe + r, |s| self.point_weight_axes(kernel, x - e * s, rest))
            }
        }
    }

    /// The averaged pair weight ∫₀¹ W(a + ρd) dρ of a contact segment starting at a = r_i − p.
    #[inline]
    pub fn segment_weight(&self, kernel: &SpaceKernel, a: Vec3, d: Vec3) -> f64 {
        if self.axes.is_empty() {
            return kernel.segment_weight(a, d);
        }
        self.along_weight(kernel, a, d, 1.0)
    }

    /// The averaged ray weight ∫₀^∞ W(a + λn) dλ of a ray from a = r_i − p along unit n.
    pub fn ray_weight(&self, kernel: &SpaceKernel, a: Vec3, n: Vec3) -> f64 {
        if self.axes.is_empty() {
            return kernel.ray_weight(a, n);
        }
        // Beyond this λ the ray is farther than c from the box.
        let reach: f64 = a.length() + self.axes.iter().map(|(_, h)| h).sum::<f64>() + kernel.support_radius();
        self.along_weight(kernel, a, n, reach)
    }

    /// ∫₀^λmax W(a + λ t) dλ over the interval where W ≠ 0.
    fn along_weight(&self, kernel: &SpaceKernel, a: Vec3, t: Vec3, lambda_max: f64) -> f64 {
        let c2 = kernel.support_radius().powi(2);
        let g = |l: f64| box_distance2(a + l * t, &self.axes);
        // g is convex in λ: golden-section search for its minimum, then bisect each side.
        let (mut lo, mut hi) = (0.0, lambda_max);
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        let (mut g1, mut g2) = (g(x1), g(x2));
        for _ in 0..80 {
            if g1 <= g2 {
                hi = x2;
                x2 = x1;
                g2 = g1;
                x1 = hi - phi * (hi - lo);
                g1 = g(x1);
            } else {
                lo = x1;
                x1 = x2;
                g1 = g2;
                x2 = lo + phi * (hi - lo);
                g2 = g(x2);
            }
            if hi - lo < 1e-15 * lambda_max {
                break;
            }
        }
        let best = 0.5 * (lo + hi);
        if g(best) >= c2 {
            return 0.0;
        }
        let edge = |mut inside: f64, mut outside: f64| {
            if g(outside) < c2 {
                return outside;
            }
            for _ in 0..80 {
                let mid = 0.5 * (inside + outside);
                if g(mid) < c2 {
                    inside = mid;
                } else {
                    outside = mid;
                }
                if (outside - inside).abs() < 1e-15 * lambda_max {
                    break;
                }
            }
            0.5 * (inside + outside)
        };
        let (l0, l1) = (edge(best, 0.0), edge(best, lambda_max));
        self.outer.integrate(l0, l1, |l| self.point_weight(kernel, a + l * t))
    }

    /// (1/2h) ∫ g(s) ds over [−h, h] ∩ [lo, hi] by tanh–sinh quadrature.
    #[inline]
    fn outer_average(&self, h: f64, lo: f64, hi: f64, g: impl Fn(f64) -> f64) -> f64 {
        let (lo, hi) = (lo.max(-h), hi.min(h));
        if hi <= lo {
            return 0.0;
        }
        self.outer.integrate(lo, hi, g) / (2.0 * h)
    }
}

/// Squared distance from x to the box {Σ s_k e_k : |s_k| ≤ a_k} (axes orthonormal).
#[inline]
fn box_distance2(x: Vec3, axes: &[(Vec3, f64)]) -> f64 {
    let mut perp = x;
    let mut d2 = 0.0;
    for (e, a) in axes {
        let xe = x.dot(*e);
        perp -= *e * xe;
        let over = xe.abs() - a;
        if over > 0.0 {
            d2 += over * over;
        }
    }
    d2 + perp.length_squared()
}

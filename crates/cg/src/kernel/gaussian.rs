//! Truncated Gaussian kernels (docs/method.md §4): cut off at 3w and renormalised by the mass inside
//! the cut, in 3-D M₃ = erf(3/√2) − √(2/π)·3·e^{−9/2} = 0.97070911..., in 1-D
//! M₁ = erf(3/√2) = 0.99730020....
//!
//! Variances of the truncated, renormalised kernels (not w²; exact):
//! - space, per component: w² [1 − √(2/π)·9 e^{−9/2}/M₃] (std = 0.958029 w);
//! - time: w² [1 − 6 e^{−9/2}/(√(2π) M₁)] (std = 0.986578 w).

use super::line::{jump_terms, Chord, Line, LineKernel};
use super::taylor_tables;
use super::KernelError;
use grainfield_core::Vec3;
use std::f64::consts::{PI, SQRT_2};

/// Cut-off radius in units of w.
const CUTOFF: f64 = 3.0;

/// Below this δ = (chord length)/(√2 w) the line integral uses the mid-point Taylor series
/// instead of the difference of two erf values. The series' first omitted term is
/// H₁₀ δ¹⁰/(2¹⁰·11!) ≤ 30240·1e-10/4.1e10 ≈ 1e-16 relative; the erf difference loses
/// ≈ 2.5e-16 w/|d| relative to φ(0), 2e-15 at the switch.
pub(super) const SERIES_DELTA: f64 = 0.1;

/// The fraction of a 3-D standard normal inside radius k: erf(k/√2) − √(2/π) k e^{−k²/2}.
fn mass_3d(k: f64) -> f64 {
    libm::erf(k / SQRT_2) - (2.0 / PI).sqrt() * k * (-0.5 * k * k).exp()
}

/// erf(y₁) − erf(y₀) for y₁ ≥ y₀, through erfc (tabulated, [`super::taylor_tables`]) on each
/// side: erfc(y₀) − erfc(y₁) when both are ≥ 0 (no cancellation in the tails), its mirror when
/// both are ≤ 0, and 2 − erfc(y₁) − erfc(−y₀) across 0.
#[inline]
fn erf_diff(y1: f64, y0: f64) -> f64 {
    use super::taylor_tables::erfc;
    if y0 >= 0.0 {
        erfc(y0) - erfc(y1)
    } else if y1 <= 0.0 {
        erfc(-y1) - erfc(-y0)
    } else {
        (2.0 - erfc(y1)) - erfc(-y0)
    }
}

/// The spatial Gaussian kernel (2πw²)^{-3/2} e^{−r²/2w²}/M₃ for r < 3w.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianKernel {
    w: f64,
    pub(super) r2max: f64,
    /// (2πw²)^{-3/2}/M₃ = φ(0).
    pub(super) n0: f64,
    /// −1/(2w²).
    pub(super) neg_inv_2w2: f64,
    /// 1/w².
    inv_w2: f64,
    /// 1/(√2 w).
    pub(super) inv_sqrt2_w: f64,
    /// φ(0) w √(π/2) = 1/(4π w² M₃).
    pub(super) line_pref: f64,
    /// φ just inside the cut, φ(0) e^{−9/2}.
    phi_cut: f64,
    mass: f64,
    std: f64,
}

impl GaussianKernel {
    /// Builds the kernel for w finite and > 0.
    pub fn new(w: f64) -> Result<Self, KernelError> {
        if !(w.is_finite() && w > 0.0) {
            return Err(KernelError(format!(
                "Gaussian kernel: the width w must be finite and > 0, got w = {w}"
            )));
        }
        let mass = mass_3d(CUTOFF);
        let n0 = (2.0 * PI * w * w).powf(-1.5) / mass;
        let k = CUTOFF;
        let var = 1.0 - (2.0 / PI).sqrt() * k * k * k * (-0.5 * k * k).exp() / (3.0 * mass);
        Ok(GaussianKernel {
            w,
            r2max: (k * w) * (k * w),
            n0,
            neg_inv_2w2: -0.5 / (w * w),
            inv_w2: 1.0 / (w * w),
            inv_sqrt2_w: 1.0 / (SQRT_2 * w),
            line_pref: 1.0 / (4.0 * PI * w * w * mass),
            phi_cut: n0 * (-0.5 * k * k).exp(),
            mass,
            std: w * var.sqrt(),
        })
    }

    /// The width parameter w (the standard deviation before truncation).
    #[inline]
    pub fn w(&self) -> f64 {
        self.w
    }

    /// The 3-D mass M₃ inside the cut that the kernel is divided by.
    #[inline]
    pub fn mass_inside_cutoff(&self) -> f64 {
        self.mass
    }

    /// Support radius 3w.
    #[inline]
    pub fn support_radius(&self) -> f64 {
        CUTOFF * self.w
    }

    /// Per-component standard deviation of the truncated kernel, w √(1 − √(2/π)·9e^{−9/2}/M₃).
    #[inline]
    pub fn std_dev(&self) -> f64 {
        self.std
    }

    /// φ at squared distance r² (0 for r ≥ 3w).
    #[inline]
    pub fn value_r2(&self, r2: f64) -> f64 {
        if r2 < self.r2max {
            self.n0 * taylor_tables::exp(r2 * self.neg_inv_2w2)
        } else {
            0.0
        }
    }

    /// ∇φ = −x φ/w² inside the cut, 0 outside (the jump at 3w is a surface delta, not returned).
    #[inline]
    pub fn gradient(&self, x: Vec3) -> Vec3 {
        x * (-self.inv_w2 * self.value_r2(x.length_squared()))
    }

    /// Short description.
    pub fn describe(&self) -> String {
        format!(
            "gaussian w={} cutoff=3w mass3d={:.10} std={:.10}",
            self.w, self.mass, self.std
        )
    }
}

impl GaussianKernel {
    /// ∫φ dp over the chord as e^{−b²/2w²}/(4πw²M₃) · [erf(hi/√2w) − erf(lo/√2w)].
    #[inline]
    fn erf_integral(&self, b2: f64, chord: &Chord) -> f64 {
        let d = erf_diff(chord.hi * self.inv_sqrt2_w, chord.lo * self.inv_sqrt2_w);
        self.line_pref * taylor_tables::exp(b2 * self.neg_inv_2w2) * d
    }

    /// ∫φ dp over the chord by the mid-point Taylor series
    /// φ(mid) · len · [1 + H₂δ²/24 + H₄δ⁴/1920 + H₆δ⁶/322560 + H₈δ⁸/92897280]
    /// (H_k the Hermite polynomials at y_m = mid/√2w, δ = len/√2w; the k-th term is
    /// H_k δ^k/(2^k (k+1)!)), free of cancellation for short chords.
    #[inline]
    fn series_integral(&self, b2: f64, chord: &Chord) -> f64 {
        let delta = chord.len * self.inv_sqrt2_w;
        let pm = chord.mid();
        let y = pm * self.inv_sqrt2_w;
        let y2 = y * y;
        let h2 = 4.0 * y2 - 2.0;
        let h4 = (16.0 * y2 - 48.0) * y2 + 12.0;
        let h6 = ((64.0 * y2 - 480.0) * y2 + 720.0) * y2 - 120.0;
        let h8 = (((256.0 * y2 - 3584.0) * y2 + 13440.0) * y2 - 13440.0) * y2 + 1680.0;
        let d2 = delta * delta;
        let series = 1.0 + d2 * (h2 / 24.0 + d2 * (h4 / 1920.0 + d2 * (h6 / 322_560.0 + d2 * h8 / 92_897_280.0)));
        self.n0 * taylor_tables::exp((b2 + pm * pm) * self.neg_inv_2w2) * chord.len * series
    }
}

impl LineKernel for GaussianKernel {
    #[inline]
    fn support2(&self) -> f64 {
        self.r2max
    }

    #[inline]
    fn point(&self, r2: f64) -> f64 {
        self.value_r2(r2)
    }

    #[inline]
    fn point_gradient(&self, x: Vec3) -> Vec3 {
        self.gradient(x)
    }

    /// e^{−b²/2w²}/(4πw²M₃) · [erf(hi/√2w) − erf(lo/√2w)], or for short chords (δ < 0.1)
    /// the mid-point series of [`GaussianKernel::series_integral`].
    #[inline]
    fn chord_integral(&self, b2: f64, chord: &Chord) -> f64 {
        if chord.len * self.inv_sqrt2_w < SERIES_DELTA {
            self.series_integral(b2, chord)
        } else {
            self.erf_integral(b2, chord)
        }
    }

    /// The exact gradient of the truncated line integral: the smooth part
    /// ∫ ∇φ dp = −(b/w²) ∫φ dp − n̂ [φ(lo) − φ(hi)] (using ∫ p e^{−p²/2w²} dp = −w² e^{−p²/2w²};
    /// φ(lo) − φ(hi) = 2φ(0) e^{−(b²+p_m²+len²/4)/2w²} sinh(p_m len/2w²) has no cancellation)
    /// plus the jump terms −φ(3w⁻) x*/h at each end where the chord crosses the cut sphere.
    #[inline]
    fn chord_gradient(&self, line: &Line, chord: &Chord) -> Vec3 {
        let integral = self.chord_integral(line.b2, chord);
        let pm = chord.mid();
        let e = (line.b2 + pm * pm + 0.25 * chord.len * chord.len) * self.neg_inv_2w2;
        let diff = 2.0 * self.n0 * e.exp() * (0.5 * pm * chord.len * self.inv_w2).sinh();
        line.bvec * (-self.inv_w2 * integral) - line.n * diff + jump_terms(self.phi_cut, line, chord)
    }
}

/// The time Gaussian e^{−t²/2w²}/(√(2π) w M₁) for |t| < 3w.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianTimeKernel {
    w: f64,
    tmax: f64,
    n0: f64,
    neg_inv_2w2: f64,
    inv_w2: f64,
    std: f64,
}

impl GaussianTimeKernel {
    /// Builds the kernel for w finite and > 0.
    pub fn new(w: f64) -> Result<Self, KernelError> {
        if !(w.is_finite() && w > 0.0) {
            return Err(KernelError(format!(
                "Gaussian time kernel: the width w must be finite and > 0, got w = {w}"
            )));
        }
        let k = CUTOFF;
        let mass = libm::erf(k / SQRT_2);
        let var = 1.0 - 2.0 * k * (-0.5 * k * k).exp() / ((2.0 * PI).sqrt() * mass);
        Ok(GaussianTimeKernel {
            w,
            tmax: k * w,
            n0: 1.0 / ((2.0 * PI).sqrt() * w * mass),
            neg_inv_2w2: -0.5 / (w * w),
            inv_w2: 1.0 / (w * w),
            std: w * var.sqrt(),
        })
    }

    /// The width parameter w.
    #[inline]
    pub fn w(&self) -> f64 {
        self.w
    }

    /// Half-width 3w.
    #[inline]
    pub fn half_width(&self) -> f64 {
        self.tmax
    }

    /// Standard deviation of the truncated kernel, w √(1 − 6e^{−9/2}/(√(2π) M₁)).
    #[inline]
    pub fn std_dev(&self) -> f64 {
        self.std
    }

    /// f(t), 0 for |t| ≥ 3w.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        if t.abs() < self.tmax {
            self.n0 * (t * t * self.neg_inv_2w2).exp()
        } else {
            0.0
        }
    }

    /// f'(t) = −t f/w² (0 outside; the jump at ±3w is not returned).
    #[inline]
    pub fn derivative(&self, t: f64) -> f64 {
        -t * self.inv_w2 * self.value(t)
    }

    /// Short description.
    pub fn describe(&self) -> String {
        format!("gaussian w={} cutoff=3w", self.w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/method.md §4: the mass of a 3-D standard normal inside 3 is 0.9707091 (7 digits printed).
    #[test]
    fn mass_inside_three_sigma() {
        assert!((mass_3d(3.0) - 0.9707091).abs() < 5e-8, "{}", mass_3d(3.0));
    }

    /// The small-δ series and the erf difference agree where both are accurate: at δ = 0.1
    /// both are good to ~2e-15 of φ(0)·len; at δ = 0.3 the series' first omitted term is
    /// ~3e-11 (H₁₀(0)·0.3¹⁰/(2¹⁰·11!)), so the tolerance there is 1e-10.
    #[test]
    fn series_and_erf_forms_agree_at_the_switch() {
        let k = GaussianKernel::new(1.3).unwrap();
        for (delta, tol) in [(0.02, 1e-13), (SERIES_DELTA, 1e-14), (0.3, 1e-10)] {
            let len = delta * SQRT_2 * 1.3;
            for i in 0..=40 {
                let lo = -3.8 + 0.18 * i as f64;
                let chord = Chord {
                    lo,
                    hi: lo + len,
                    len,
                    lo_clipped: false,
                    hi_clipped: false,
                    h2: 3.9 * 3.9,
                };
                for b2 in [0.0, 0.7, 4.0] {
                    let (e, s) = (k.erf_integral(b2, &chord), k.series_integral(b2, &chord));
                    assert!(
                        (e - s).abs() < tol * k.n0 * len,
                        "delta={delta} lo={lo} b2={b2}: {e} vs {s}"
                    );
                }
            }
        }
    }
}

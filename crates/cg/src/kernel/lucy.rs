//! The Lucy kernel φ = 105/(16πc³) (1 + 3q)(1 − q)³, q = r/c < 1 (docs/method.md §4).
//!
//! Expanded, (1 + 3q)(1 − q)³ = 1 − 6q² + 8q³ − 3q⁴, so along a line (r² = b² + p²) only the
//! q³ = r³/c³ term is not a polynomial in p; its antiderivative is
//! ∫ r³ dp = p(2p² + 5b²) r/8 + (3b⁴/8) asinh(p/b). Every chord integral is written as
//! len × (mean over the chord), with the means formed from lo, hi without subtracting nearly
//! equal antiderivative values (hi³ − lo³ = len (hi² + hi lo + lo²), r_h − r_l =
//! len (hi + lo)/(r_h + r_l), asinh x − asinh y = asinh((x² − y²)/(x√(1+y²) + y√(1+x²)))),
//! so the closed form keeps full relative precision for arbitrarily short segments.
//!
//! Per-component variance: ⟨r²⟩/3 = c²/12 exactly (∫₀¹ q⁴(1 − 6q² + 8q³ − 3q⁴) dq = 1/105),
//! so std = c/(2√3) and c = 2√3 w matches a Gaussian of std w.
//! ∇φ = −12 (K/c²) (1 − q)² x, K = 105/(16πc³): φ and ∇φ vanish at r = c, so moving chord ends
//! contribute nothing to the gradients of the line integrals.

use super::line::{Chord, Line, LineKernel};
use super::KernelError;
use grainfield_core::Vec3;
use std::f64::consts::PI;

/// The Lucy kernel with support radius c.
#[derive(Clone, Debug, PartialEq)]
pub struct LucyKernel {
    c: f64,
    c2: f64,
    inv_c: f64,
    inv_c2: f64,
    /// K = 105/(16πc³) = φ(0).
    k: f64,
}

/// Means over a chord of the line functions the Lucy integrals need.
struct ChordMeans {
    /// ⟨p⟩.
    p1: f64,
    /// ⟨p²⟩.
    p2: f64,
    /// r at hi and lo.
    rh: f64,
    rl: f64,
    /// (asinh(hi/b) − asinh(lo/b))/len, 0 when b = 0.
    asinh: f64,
}

impl ChordMeans {
    #[inline]
    fn new(b2: f64, ch: &Chord) -> Self {
        let (lo, hi, len) = (ch.lo, ch.hi, ch.len);
        let same_sign = lo * hi >= 0.0;
        let p2 = if same_sign {
            (hi * hi + hi * lo + lo * lo) / 3.0
        } else {
            (hi * hi * hi - lo * lo * lo) / (3.0 * len)
        };
        let rh = (b2 + hi * hi).sqrt();
        let rl = (b2 + lo * lo).sqrt();
        let asinh = if b2 == 0.0 {
            0.0
        } else if same_sign {
            // asinh(hi/b) − asinh(lo/b) = asinh(len (hi + lo)/(hi r_l + lo r_h)).
            (len * (hi + lo) / (hi * rl + lo * rh)).asinh() / len
        } else {
            let b = b2.sqrt();
            ((hi / b).asinh() - (lo / b).asinh()) / len
        };
        ChordMeans {
            p1: 0.5 * (hi + lo),
            p2,
            rh,
            rl,
            asinh,
        }
    }
}

impl LucyKernel {
    /// Builds the kernel for c finite and > 0.
    pub fn new(c: f64) -> Result<Self, KernelError> {
        if !(c.is_finite() && c > 0.0) {
            return Err(KernelError(format!(
                "Lucy kernel: the support c must be finite and > 0, got c = {c}"
            )));
        }
        Ok(LucyKernel {
            c,
            c2: c * c,
            inv_c: 1.0 / c,
            inv_c2: 1.0 / (c * c),
            k: 105.0 / (16.0 * PI * c * c * c),
        })
    }

    /// Support radius c.
    #[inline]
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Per-component standard deviation c/(2√3).
    #[inline]
    pub fn std_dev(&self) -> f64 {
        self.c / 12f64.sqrt()
    }

    /// φ at squared distance r².
    #[inline]
    pub fn value_r2(&self, r2: f64) -> f64 {
        if r2 >= self.c2 || r2.is_nan() {
            return 0.0;
        }
        let q = r2.sqrt() * self.inv_c;
        let m = 1.0 - q;
        self.k * (1.0 + 3.0 * q) * m * m * m
    }

    /// ∇φ = −12 (K/c²) (1 − q)² x.
    #[inline]
    pub fn gradient(&self, x: Vec3) -> Vec3 {
        let r2 = x.length_squared();
        if r2 >= self.c2 || r2.is_nan() {
            return Vec3::ZERO;
        }
        let m = 1.0 - r2.sqrt() * self.inv_c;
        x * (-12.0 * self.k * self.inv_c2 * m * m)
    }

    /// Short description.
    pub fn describe(&self) -> String {
        format!("lucy c={} (std c/(2*sqrt3)={:.10})", self.c, self.std_dev())
    }
}

impl LineKernel for LucyKernel {
    #[inline]
    fn support2(&self) -> f64 {
        self.c2
    }

    #[inline]
    fn point(&self, r2: f64) -> f64 {
        self.value_r2(r2)
    }

    #[inline]
    fn point_gradient(&self, x: Vec3) -> Vec3 {
        self.gradient(x)
    }

    /// K len [1 − 6⟨r²⟩/c² + 8⟨r³⟩/c³ − 3⟨r⁴⟩/c⁴] with ⟨·⟩ the chord means.
    #[inline]
    fn chord_integral(&self, b2: f64, ch: &Chord) -> f64 {
        let (lo, hi) = (ch.lo, ch.hi);
        let m = ChordMeans::new(b2, ch);
        let p4 = if lo * hi >= 0.0 {
            let (h2, l2) = (hi * hi, lo * lo);
            (h2 * h2 + h2 * hi * lo + h2 * l2 + hi * lo * l2 + l2 * l2) / 5.0
        } else {
            (hi.powi(5) - lo.powi(5)) / (5.0 * ch.len)
        };
        let r2m = b2 + m.p2;
        let r4m = b2 * b2 + 2.0 * b2 * m.p2 + p4;
        // ⟨r³⟩ = ([p(2p² + 5b²) r]_lo^hi + 3b⁴ [asinh(p/b)]_lo^hi)/(8 len), the first bracket as
        // (u_h − u_l) r_h + u_l (r_h − r_l) with u = p(2p² + 5b²).
        let du = 2.0 * (hi * hi + hi * lo + lo * lo) + 5.0 * b2;
        let ul = lo * (2.0 * lo * lo + 5.0 * b2);
        let r3m = (du * m.rh + ul * (hi + lo) / (m.rh + m.rl) + 3.0 * b2 * b2 * m.asinh) / 8.0;
        let q = self.inv_c;
        let bracket = 1.0 - 6.0 * r2m * q * q + 8.0 * r3m * q * q * q - 3.0 * r4m * q * q * q * q;
        self.k * ch.len * bracket
    }

    /// ∫ ∇φ dp = −12(K/c²) [b ∫(1−q)² dp + n̂ ∫ p(1−q)² dp], (1−q)² = 1 − 2r/c + r²/c², with
    /// ∫ r dp = (p r + b² asinh(p/b))/2, ∫ p r dp = r³/3, ∫ p r² dp = b²p²/2 + p⁴/4.
    #[inline]
    fn chord_gradient(&self, line: &Line, ch: &Chord) -> Vec3 {
        let (lo, hi) = (ch.lo, ch.hi);
        let b2 = line.b2;
        let m = ChordMeans::new(b2, ch);
        let sum_r = m.rh + m.rl;
        // ⟨r⟩ = ([p r]_lo^hi/len + b² ⟨asinh⟩)/2, [p r] = len (r_h + lo (hi + lo)/(r_h + r_l)).
        let r1m = 0.5 * (m.rh + lo * (hi + lo) / sum_r + b2 * m.asinh);
        // ⟨p r⟩ = (r_h³ − r_l³)/(3 len) = (hi + lo)(r_h² + r_h r_l + r_l²)/(3 (r_h + r_l)).
        let pr1m = (hi + lo) * (m.rh * m.rh + m.rh * m.rl + m.rl * m.rl) / (3.0 * sum_r);
        // ⟨p r²⟩ = b² ⟨p⟩ + (hi + lo)(hi² + lo²)/4.
        let pr2m = b2 * m.p1 + 0.25 * (hi + lo) * (hi * hi + lo * lo);
        let m0 = 1.0 - 2.0 * r1m * self.inv_c + (b2 + m.p2) * self.inv_c2;
        let m1 = m.p1 - 2.0 * pr1m * self.inv_c + pr2m * self.inv_c2;
        (line.bvec * m0 + line.n * m1) * (-12.0 * self.k * self.inv_c2 * ch.len)
    }
}

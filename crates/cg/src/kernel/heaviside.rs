//! The uniform-ball (Heaviside) kernel φ = 3/(4πc³) for r < c (docs/method.md §4).
//!
//! Per-component variance c²/5 (⟨r²⟩ = 3c²/5), std c/√5. A line integral is the constant times
//! the chord length inside the ball; its gradient consists of the jump terms at the sphere only
//! (∇φ = 0 almost everywhere).

use super::line::{jump_terms, Chord, Line, LineKernel};
use super::KernelError;
use grainfield_core::Vec3;
use std::f64::consts::PI;

/// The uniform ball of radius c.
#[derive(Clone, Debug, PartialEq)]
pub struct HeavisideKernel {
    c: f64,
    c2: f64,
    /// 3/(4πc³).
    k: f64,
}

impl HeavisideKernel {
    /// Builds the kernel for c finite and > 0.
    pub fn new(c: f64) -> Result<Self, KernelError> {
        if !(c.is_finite() && c > 0.0) {
            return Err(KernelError(format!(
                "Heaviside kernel: the radius c must be finite and > 0, got c = {c}"
            )));
        }
        Ok(HeavisideKernel {
            c,
            c2: c * c,
            k: 3.0 / (4.0 * PI * c * c * c),
        })
    }

    /// Radius c.
    #[inline]
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Per-component standard deviation c/√5.
    #[inline]
    pub fn std_dev(&self) -> f64 {
        self.c / 5f64.sqrt()
    }

    /// 3/(4πc³) for r < c, else 0.
    #[inline]
    pub fn value_r2(&self, r2: f64) -> f64 {
        if r2 < self.c2 {
            self.k
        } else {
            0.0
        }
    }

    /// Short description.
    pub fn describe(&self) -> String {
        format!("heaviside c={} (std c/sqrt5={:.10})", self.c, self.std_dev())
    }
}

impl LineKernel for HeavisideKernel {
    #[inline]
    fn support2(&self) -> f64 {
        self.c2
    }

    #[inline]
    fn point(&self, r2: f64) -> f64 {
        self.value_r2(r2)
    }

    #[inline]
    fn point_gradient(&self, _x: Vec3) -> Vec3 {
        Vec3::ZERO
    }

    #[inline]
    fn chord_integral(&self, _b2: f64, chord: &Chord) -> f64 {
        self.k * chord.len
    }

    #[inline]
    fn chord_gradient(&self, line: &Line, chord: &Chord) -> Vec3 {
        jump_terms(self.k, line, chord)
    }
}

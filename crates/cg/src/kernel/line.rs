//! Line geometry shared by the segment and ray integrals of docs/method.md §5.
//!
//! A segment a + ρ d (ρ ∈ [0, 1]) or a ray a + λ n (λ ≥ 0) is written as x(p) = b + p n̂ with
//! n̂ the unit direction, b ⊥ n̂ the closest-approach vector and p the coordinate along n̂
//! measured from the closest-approach point, so |x|² = b² + p². The start of the segment is at
//! p₀ = a·n̂. The support ball |x| < R meets the line in |p| < h = √(R² − b²); the [`Chord`] is
//! the part of the segment or ray inside it. Each kernel integrates over the chord in p
//! (`∫ φ dp`); a segment weight is that divided by |d| (dρ = dp/|d|).

use grainfield_core::Vec3;

/// The line through a segment or ray, decomposed about the kernel centre.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Line {
    /// Unit direction n̂.
    pub n: Vec3,
    /// Closest-approach vector b = a − (a·n̂) n̂ (perpendicular to n̂).
    pub bvec: Vec3,
    /// b².
    pub b2: f64,
    /// Line coordinate of the start point, p₀ = a·n̂.
    pub p0: f64,
}

impl Line {
    /// The line through `a` with unit direction `n`.
    #[inline]
    pub fn new(a: Vec3, n: Vec3) -> Self {
        let p0 = a.dot(n);
        let bvec = a - n * p0;
        Line {
            n,
            bvec,
            b2: bvec.length_squared(),
            p0,
        }
    }

    /// The point at line coordinate p.
    #[inline]
    pub fn at(&self, p: f64) -> Vec3 {
        self.bvec + self.n * p
    }
}

/// The part lo < p < hi of a segment or ray inside the support ball (|p| < h).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chord {
    /// Lower end (line coordinate).
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// hi − lo; exactly |d| when the segment lies entirely inside the ball (no rounding).
    pub len: f64,
    /// The lower end is the entry point into the ball (p = −h), not the segment start.
    pub lo_clipped: bool,
    /// The upper end is the exit point from the ball (p = +h), not the segment end.
    pub hi_clipped: bool,
    /// Squared half-length of the line's chord through the ball, h² = R² − b².
    pub h2: f64,
}

impl Chord {
    /// The segment p ∈ [p0, p0 + len] clipped to |p| < h (given h² > 0); `None` when it misses
    /// the ball. The square root is taken only for an end that is clipped.
    #[inline]
    pub fn segment(p0: f64, len: f64, h2: f64) -> Option<Chord> {
        let pe = p0 + len;
        let (lo, lo_clipped) = if p0 < 0.0 && p0 * p0 >= h2 {
            (-h2.sqrt(), true)
        } else {
            (p0, false)
        };
        let (hi, hi_clipped) = if pe > 0.0 && pe * pe >= h2 {
            (h2.sqrt(), true)
        } else {
            (pe, false)
        };
        if hi <= lo || hi.is_nan() || lo.is_nan() {
            return None;
        }
        let len = if lo_clipped || hi_clipped { hi - lo } else { len };
        Some(Chord {
            lo,
            hi,
            len,
            lo_clipped,
            hi_clipped,
            h2,
        })
    }

    /// The ray p ∈ [p0, ∞) clipped to |p| < h (given h² > 0); `None` when it misses the ball.
    #[inline]
    pub fn ray(p0: f64, h2: f64) -> Option<Chord> {
        let h = h2.sqrt();
        let (lo, lo_clipped) = if p0 < -h { (-h, true) } else { (p0, false) };
        if h <= lo || h.is_nan() || lo.is_nan() {
            return None;
        }
        Some(Chord {
            lo,
            hi: h,
            len: h - lo,
            lo_clipped,
            hi_clipped: true,
            h2,
        })
    }

    /// Half-length h of the line's chord through the ball.
    #[inline]
    pub fn h(&self) -> f64 {
        self.h2.sqrt()
    }

    /// Mid-point coordinate.
    #[inline]
    pub fn mid(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// What a radial kernel must provide for the generic segment and ray weights.
pub(crate) trait LineKernel {
    /// R², the squared support radius.
    fn support2(&self) -> f64;
    /// φ at squared distance r².
    fn point(&self, r2: f64) -> f64;
    /// ∇φ at x.
    fn point_gradient(&self, x: Vec3) -> Vec3;
    /// ∫_{lo}^{hi} φ(√(b² + p²)) dp over the chord.
    fn chord_integral(&self, b2: f64, chord: &Chord) -> f64;
    /// The gradient of [`LineKernel::chord_integral`] with respect to the start point a
    /// (the line moves rigidly with a), including the terms from moving chord ends.
    fn chord_gradient(&self, line: &Line, chord: &Chord) -> Vec3;
}

/// The chord of a line with a ball of radius² `r2max`, or `None`.
#[inline]
fn chord_of<K: LineKernel>(k: &K, line: &Line, seg_len: Option<f64>) -> Option<Chord> {
    let h2 = k.support2() - line.b2;
    if h2 <= 0.0 || h2.is_nan() {
        return None;
    }
    match seg_len {
        Some(len) => Chord::segment(line.p0, len, h2),
        None => Chord::ray(line.p0, h2),
    }
}

/// ∫₀¹ φ(|a + ρ d|) dρ.
#[inline]
pub(crate) fn segment<K: LineKernel>(k: &K, a: Vec3, d: Vec3) -> f64 {
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return k.point(a.length_squared());
    }
    let len = len2.sqrt();
    let line = Line::new(a, d / len);
    match chord_of(k, &line, Some(len)) {
        Some(c) => k.chord_integral(line.b2, &c) / len,
        None => 0.0,
    }
}

/// ∫₀¹ φ(|a + ρ d|) dρ for d = len · n with n = d/|d| and len = |d| computed by the caller
/// (once per contact): the same arithmetic as [`segment`], so the same bits.
#[inline]
pub(crate) fn segment_unit<K: LineKernel>(k: &K, a: Vec3, n: Vec3, len: f64) -> f64 {
    if len == 0.0 {
        return k.point(a.length_squared());
    }
    let line = Line::new(a, n);
    match chord_of(k, &line, Some(len)) {
        Some(c) => k.chord_integral(line.b2, &c) / len,
        None => 0.0,
    }
}

/// ∫₀^∞ φ(|a + λ n|) dλ (= (1/|n|) × the unit-direction integral; 0 for n = 0).
#[inline]
pub(crate) fn ray<K: LineKernel>(k: &K, a: Vec3, n: Vec3) -> f64 {
    let len2 = n.length_squared();
    if len2 == 0.0 {
        return 0.0;
    }
    let len = len2.sqrt();
    let line = Line::new(a, n / len);
    match chord_of(k, &line, None) {
        Some(c) => k.chord_integral(line.b2, &c) / len,
        None => 0.0,
    }
}

/// ∇_a ∫₀¹ φ(|a + ρ d|) dρ.
#[inline]
pub(crate) fn segment_gradient<K: LineKernel>(k: &K, a: Vec3, d: Vec3) -> Vec3 {
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return k.point_gradient(a);
    }
    let len = len2.sqrt();
    let line = Line::new(a, d / len);
    match chord_of(k, &line, Some(len)) {
        Some(c) => k.chord_gradient(&line, &c) / len,
        None => Vec3::ZERO,
    }
}

/// ∇_a ∫₀^∞ φ(|a + λ n|) dλ.
#[inline]
pub(crate) fn ray_gradient<K: LineKernel>(k: &K, a: Vec3, n: Vec3) -> Vec3 {
    let len2 = n.length_squared();
    if len2 == 0.0 {
        return Vec3::ZERO;
    }
    let len = len2.sqrt();
    let line = Line::new(a, n / len);
    match chord_of(k, &line, None) {
        Some(c) => k.chord_gradient(&line, &c) / len,
        None => Vec3::ZERO,
    }
}

/// The boundary terms of ∇_a ∫ φ dp for a kernel that jumps from `phi_r` (inside) to 0 at the
/// support sphere: −φ_R x*/h for each chord end that is a sphere crossing x* (exit x* = b + h n̂,
/// entry x* = b − h n̂). They follow from ∂ρ*/∂a = −x*/(x*·d) at a crossing ρ*.
#[inline]
pub(crate) fn jump_terms(phi_r: f64, line: &Line, chord: &Chord) -> Vec3 {
    let h = chord.h();
    let mut s = Vec3::ZERO;
    if chord.hi_clipped {
        s += line.at(h);
    }
    if chord.lo_clipped {
        s += line.at(-h);
    }
    s * (-phi_r / h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Chord clipping: a segment inside the ball keeps its exact length and unclipped ends; one
    /// crossing the sphere is clipped at ±h; one beyond it, or a line missing the ball, gives
    /// no chord; a ray always ends at +h. Exact comparisons (no arithmetic beyond one add).
    #[test]
    fn chords_are_clipped_to_the_ball() {
        let c = Chord::segment(-0.3, 0.7, 4.0).unwrap();
        assert_eq!((c.lo, c.len, c.lo_clipped, c.hi_clipped), (-0.3, 0.7, false, false));
        let c = Chord::segment(-3.0, 4.0, 4.0).unwrap();
        assert_eq!(
            (c.lo, c.hi, c.len, c.lo_clipped, c.hi_clipped),
            (-2.0, 1.0, 3.0, true, false)
        );
        let c = Chord::segment(1.0, 4.0, 4.0).unwrap();
        assert_eq!((c.hi, c.len, c.hi_clipped), (2.0, 1.0, true));
        assert!(Chord::segment(2.5, 1.0, 4.0).is_none());
        assert!(Chord::segment(-4.0, 1.0, 4.0).is_none());
        let r = Chord::ray(-5.0, 4.0).unwrap();
        assert_eq!(
            (r.lo, r.hi, r.len, r.lo_clipped, r.hi_clipped),
            (-2.0, 2.0, 4.0, true, true)
        );
        assert!(Chord::ray(2.0, 2.0).is_none());
        let line = Line::new(Vec3::new(1.0, 2.0, 3.0), Vec3::X);
        assert_eq!((line.p0, line.b2, line.bvec), (1.0, 13.0, Vec3::new(0.0, 2.0, 3.0)));
        assert_eq!(line.at(-1.0), Vec3::new(-1.0, 2.0, 3.0));
    }
}

//! The truncated Gaussian's point values and segment weights for a run of samples at once,
//! eight lanes at a time with AVX-512 or four with AVX2 when the CPU has them (`crate::simd`).
//!
//! The item-major traversal (`averager/scatter.rs`) asks, for one particle or contact, for
//! its weights at the samples of a cell row, whose coordinates lie contiguously in memory.
//! These functions return **exactly the bits** of the scalar [`GaussianKernel::value_r2`] and
//! `line::segment_unit` at each sample: the lanes perform the same IEEE 754 binary64
//! operations in the same order (no fused multiply-add, no reassociation), the clipping and
//! the erfc/exp tables are evaluated branch-free with both outcomes computed and the right
//! one selected (the short-chord series only in the groups of four that need it). So results
//! do not depend on whether the vector path runs (tested bit for bit below).
//!
//! Lanes whose sample is outside the kernel's reach compute garbage that is masked to 0; the
//! table indices are clamped first, so no lane reads outside a table.

use super::gaussian::{GaussianKernel, SERIES_DELTA};
use super::line;
use crate::simd::Isa;
use grainfield_core::Vec3;

impl GaussianKernel {
    /// φ(|centre − p_s|) (0 at and beyond the cut) for the points p_s = (xs[s], ys[s], zs[s])
    /// of the slots s in each run `lo..hi` of `runs`, one after another into `out` (as long as
    /// the runs together): the bits of [`GaussianKernel::value_r2`] of
    /// (centre − p_s).length_squared().
    pub(crate) fn values_at_runs(
        &self,
        centre: Vec3,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        self.values_at_runs_with(Isa::best(), centre, runs, xs, ys, zs, out)
    }

    /// [`GaussianKernel::values_at_runs`] with the given instruction set (one the CPU has).
    #[allow(clippy::too_many_arguments)]
    fn values_at_runs_with(
        &self,
        isa: Isa,
        centre: Vec3,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        assert_eq!(
            out.len(),
            runs.iter().map(|r| r.1 - r.0).sum::<usize>(),
            "output length"
        );
        // SAFETY (both vector paths): the instruction set is one the CPU has (`Isa`); every
        // run is sliced (bounds-checked) before use and the output length matches the runs.
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { avx512::values_at_runs(self, centre, runs, xs, ys, zs, out) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { avx2::values_at_runs(self, centre, runs, xs, ys, zs, out) },
            Isa::Scalar => {
                let mut k = 0;
                for &(lo, hi) in runs {
                    for s in lo..hi {
                        out[k] = self.value_r2((centre - Vec3::new(xs[s], ys[s], zs[s])).length_squared());
                        k += 1;
                    }
                }
            }
        }
    }

    /// `out[i]` = ∫₀¹ φ(|a_i + ρ len n̂|) dρ with a_i = start − p_i, for a unit n̂ and len > 0:
    /// the bits of `line::segment_unit(self, a_i, n̂, len)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn segment_weights_unit(
        &self,
        start: Vec3,
        n: Vec3,
        len: f64,
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        self.segment_weights_unit_with(Isa::best(), start, n, len, xs, ys, zs, out)
    }

    /// [`GaussianKernel::segment_weights_unit`] with the given instruction set (one the CPU
    /// has).
    #[allow(clippy::too_many_arguments)]
    fn segment_weights_unit_with(
        &self,
        isa: Isa,
        start: Vec3,
        n: Vec3,
        len: f64,
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        let m = out.len();
        let (xs, ys, zs) = (&xs[..m], &ys[..m], &zs[..m]);
        let isa = if len > 0.0 { isa } else { Isa::Scalar };
        // SAFETY (both vector paths): the instruction set is one the CPU has (`Isa`); the
        // slices have equal lengths.
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { avx512::segment_weights_unit(self, start, n, len, xs, ys, zs, out) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { avx2::segment_weights_unit(self, start, n, len, xs, ys, zs, out) },
            Isa::Scalar => {
                for i in 0..m {
                    out[i] = line::segment_unit(self, start - Vec3::new(xs[i], ys[i], zs[i]), n, len);
                }
            }
        }
    }
}

/// The lane arithmetic of the vector paths, written once: each path's module defines the
/// vector type `V`, its mask type `M`, and the operations (`splat`, `add`, `sub`, `mul`,
/// `div`, `sqrt`, `abs`, `neg`, the ordered comparisons `lt`/`gt`/`ge`/`le` giving masks,
/// `and`/`or` of masks, `select(m, a, b)` = b where m else a, `keep(v, m)` = v where m else
/// 0, `any(m)`, and `table` for the Taylor tables); this macro then defines, in that module,
/// the scalar code's formulas lane by lane in the scalar code's order.
macro_rules! lane_math {
    () => {
        #[inline(always)]
        unsafe fn splat3(v: Vec3) -> [V; 3] {
            [splat(v.x), splat(v.y), splat(v.z)]
        }

        /// (u_x v_x + u_y v_y) + u_z v_z, glam's order.
        #[inline(always)]
        unsafe fn dot(u: &[V; 3], v: &[V; 3]) -> V {
            add(add(mul(u[0], v[0]), mul(u[1], v[1])), mul(u[2], v[2]))
        }

        /// `GaussianKernel::value_r2` of |c − p|² at the lanes' points p.
        #[inline(always)]
        unsafe fn value_lanes(k: &GaussianKernel, exp_t: &TableParts, c: &[V; 3], p: [V; 3]) -> V {
            let d = [sub(c[0], p[0]), sub(c[1], p[1]), sub(c[2], p[2])];
            let r2 = dot(&d, &d);
            let h = mul(splat(k.n0), table(exp_t, mul(r2, splat(k.neg_inv_2w2))));
            keep(h, lt(r2, splat(k.r2max)))
        }

        /// `line::segment_unit` of a = s − p at the lanes' points p, for the unit direction n
        /// and the length `len` (> 0).
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn segment_lanes(
            k: &GaussianKernel,
            erfc_t: &TableParts,
            exp_t: &TableParts,
            s: &[V; 3],
            n: &[V; 3],
            len: V,
            p: [V; 3],
        ) -> V {
            let zero = splat(0.0);
            // Line::new: p0 = a·n̂, b = a − n̂ p0, b².
            let a = [sub(s[0], p[0]), sub(s[1], p[1]), sub(s[2], p[2])];
            let p0 = dot(&a, n);
            let b = [
                sub(a[0], mul(n[0], p0)),
                sub(a[1], mul(n[1], p0)),
                sub(a[2], mul(n[2], p0)),
            ];
            let b2 = dot(&b, &b);
            // chord_of and Chord::segment.
            let h2 = sub(splat(k.r2max), b2);
            let meets = gt(h2, zero);
            let pe = add(p0, len);
            let lo_clip = and(lt(p0, zero), ge(mul(p0, p0), h2));
            let hi_clip = and(gt(pe, zero), ge(mul(pe, pe), h2));
            let h = sqrt(h2);
            let lo = select(lo_clip, p0, neg(h));
            let hi = select(hi_clip, pe, h);
            let valid = and(meets, gt(hi, lo));
            let clen = select(or(lo_clip, hi_clip), len, sub(hi, lo));
            // GaussianKernel::chord_integral: short chords take the series.
            let inv = splat(k.inv_sqrt2_w);
            let series = and(valid, lt(mul(clen, inv), splat(SERIES_DELTA)));
            // erf_diff(y1, y0) with erfc of |y| on each side.
            let (y1, y0) = (mul(hi, inv), mul(lo, inv));
            let (e1, e0) = (table(erfc_t, abs(y1)), table(erfc_t, abs(y0)));
            let across = sub(sub(splat(2.0), e1), e0);
            let (below, above) = (sub(e1, e0), sub(e0, e1));
            let diff = select(ge(y0, zero), select(le(y1, zero), across, below), above);
            // erf_integral, then / len.
            let e = table(exp_t, mul(b2, splat(k.neg_inv_2w2)));
            let mut integral = mul(mul(splat(k.line_pref), e), diff);
            if any(series) {
                integral = select(series, integral, series_integral(k, exp_t, b2, lo, hi, clen));
            }
            keep(div(integral, len), valid)
        }

        /// `GaussianKernel::series_integral` lane by lane (the divisions by the series'
        /// constants are divisions there too, so they stay divisions here).
        #[inline(always)]
        unsafe fn series_integral(k: &GaussianKernel, exp_t: &TableParts, b2: V, lo: V, hi: V, clen: V) -> V {
            let c = |v: f64| splat(v);
            let inv = c(k.inv_sqrt2_w);
            let delta = mul(clen, inv);
            let pm = mul(c(0.5), add(lo, hi));
            let y = mul(pm, inv);
            let y2 = mul(y, y);
            let h2 = sub(mul(c(4.0), y2), c(2.0));
            let h4 = add(mul(sub(mul(c(16.0), y2), c(48.0)), y2), c(12.0));
            let h6 = sub(
                mul(add(mul(sub(mul(c(64.0), y2), c(480.0)), y2), c(720.0)), y2),
                c(120.0),
            );
            let h8 = add(
                mul(
                    sub(
                        mul(add(mul(sub(mul(c(256.0), y2), c(3584.0)), y2), c(13440.0)), y2),
                        c(13440.0),
                    ),
                    y2,
                ),
                c(1680.0),
            );
            let d2 = mul(delta, delta);
            let inner = add(div(h6, c(322_560.0)), div(mul(d2, h8), c(92_897_280.0)));
            let inner = add(div(h4, c(1920.0)), mul(d2, inner));
            let series = add(c(1.0), mul(d2, add(div(h2, c(24.0)), mul(d2, inner))));
            let e = table(exp_t, mul(add(b2, mul(pm, pm)), c(k.neg_inv_2w2)));
            mul(mul(mul(c(k.n0), e), clen), series)
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::super::taylor_tables::{erfc_parts, exp_parts, TableParts, TABLE_INTERVALS};
    use super::{GaussianKernel, SERIES_DELTA};
    use grainfield_core::Vec3;
    use std::arch::x86_64::*;

    type V = __m256d;
    /// A lane mask: all bits set in the lanes where it holds.
    type M = __m256d;

    #[inline(always)]
    unsafe fn splat(v: f64) -> V {
        _mm256_set1_pd(v)
    }
    #[inline(always)]
    unsafe fn add(a: V, b: V) -> V {
        _mm256_add_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sub(a: V, b: V) -> V {
        _mm256_sub_pd(a, b)
    }
    #[inline(always)]
    unsafe fn mul(a: V, b: V) -> V {
        _mm256_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn div(a: V, b: V) -> V {
        _mm256_div_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sqrt(a: V) -> V {
        _mm256_sqrt_pd(a)
    }
    /// |a| (the sign bit cleared).
    #[inline(always)]
    unsafe fn abs(a: V) -> V {
        _mm256_andnot_pd(_mm256_set1_pd(-0.0), a)
    }
    /// −a (the sign bit flipped, as the scalar `-a`).
    #[inline(always)]
    unsafe fn neg(a: V) -> V {
        _mm256_xor_pd(a, _mm256_set1_pd(-0.0))
    }
    #[inline(always)]
    unsafe fn lt(a: V, b: V) -> M {
        _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn gt(a: V, b: V) -> M {
        _mm256_cmp_pd::<_CMP_GT_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn ge(a: V, b: V) -> M {
        _mm256_cmp_pd::<_CMP_GE_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn le(a: V, b: V) -> M {
        _mm256_cmp_pd::<_CMP_LE_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn and(a: M, b: M) -> M {
        _mm256_and_pd(a, b)
    }
    #[inline(always)]
    unsafe fn or(a: M, b: M) -> M {
        _mm256_or_pd(a, b)
    }
    #[inline(always)]
    unsafe fn select(m: M, a: V, b: V) -> V {
        _mm256_blendv_pd(a, b, m)
    }
    #[inline(always)]
    unsafe fn keep(v: V, m: M) -> V {
        _mm256_and_pd(v, m)
    }
    #[inline(always)]
    unsafe fn any(m: M) -> bool {
        _mm256_movemask_pd(m) != 0
    }

    /// Four coordinates from `v[i..]`, the last one repeated past the end of `v`.
    #[inline(always)]
    unsafe fn load4(v: &[f64], i: usize) -> __m256d {
        if i + 4 <= v.len() {
            _mm256_loadu_pd(v.as_ptr().add(i))
        } else {
            let last = v[v.len() - 1];
            let pick = |j: usize| v.get(i + j).copied().unwrap_or(last);
            _mm256_setr_pd(pick(0), pick(1), pick(2), pick(3))
        }
    }

    /// Stores the lanes of `x` that fall inside `out[i..]`.
    #[inline(always)]
    unsafe fn store4(out: &mut [f64], i: usize, x: __m256d) {
        if i + 4 <= out.len() {
            _mm256_storeu_pd(out.as_mut_ptr().add(i), x);
        } else {
            let mut lanes = [0.0; 4];
            _mm256_storeu_pd(lanes.as_mut_ptr(), x);
            let rest = out.len() - i;
            out[i..].copy_from_slice(&lanes[..rest]);
        }
    }

    /// `TaylorTable::eval` lane by lane: the interval index (clamped to the table), the exact
    /// offset from its mid-point and the degree-5 polynomial in the scalar code's order.
    #[inline(always)]
    unsafe fn table(t: &TableParts, x: __m256d) -> __m256d {
        let lo = _mm256_set1_pd(t.lo);
        let k = _mm256_cvttpd_epi32(_mm256_mul_pd(_mm256_sub_pd(x, lo), _mm256_set1_pd(t.inv_h)));
        let k = _mm_min_epi32(
            _mm_max_epi32(k, _mm_setzero_si128()),
            _mm_set1_epi32(TABLE_INTERVALS as i32 - 1),
        );
        let mid = _mm256_add_pd(
            lo,
            _mm256_mul_pd(
                _mm256_add_pd(_mm256_cvtepi32_pd(k), _mm256_set1_pd(0.5)),
                _mm256_set1_pd(t.h),
            ),
        );
        let dt = _mm256_sub_pd(x, mid);
        // The four lanes' coefficient rows, loaded whole and transposed (cheaper than six
        // gathers): c0..c3 as 4 × 4, c4, c5 as 4 × 2.
        let mut ks = [0i32; 4];
        _mm_storeu_si128(ks.as_mut_ptr() as *mut __m128i, k);
        let row = |j: usize| t.coef.as_ptr().add(ks[j] as usize) as *const f64;
        let (ra, rb, rc, rd) = (row(0), row(1), row(2), row(3));
        let (a, b, c, d) = (
            _mm256_loadu_pd(ra),
            _mm256_loadu_pd(rb),
            _mm256_loadu_pd(rc),
            _mm256_loadu_pd(rd),
        );
        let (ab_even, ab_odd) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (cd_even, cd_odd) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        let c0 = _mm256_permute2f128_pd::<0x20>(ab_even, cd_even);
        let c2 = _mm256_permute2f128_pd::<0x31>(ab_even, cd_even);
        let c1 = _mm256_permute2f128_pd::<0x20>(ab_odd, cd_odd);
        let c3 = _mm256_permute2f128_pd::<0x31>(ab_odd, cd_odd);
        let (a, b, c, d) = (
            _mm_loadu_pd(ra.add(4)),
            _mm_loadu_pd(rb.add(4)),
            _mm_loadu_pd(rc.add(4)),
            _mm_loadu_pd(rd.add(4)),
        );
        let c4 = _mm256_set_m128d(_mm_unpacklo_pd(c, d), _mm_unpacklo_pd(a, b));
        let c5 = _mm256_set_m128d(_mm_unpackhi_pd(c, d), _mm_unpackhi_pd(a, b));
        let t2 = _mm256_mul_pd(dt, dt);
        let p01 = _mm256_add_pd(c0, _mm256_mul_pd(c1, dt));
        let p23 = _mm256_add_pd(c2, _mm256_mul_pd(c3, dt));
        let p45 = _mm256_add_pd(c4, _mm256_mul_pd(c5, dt));
        _mm256_add_pd(p01, _mm256_mul_pd(t2, _mm256_add_pd(p23, _mm256_mul_pd(t2, p45))))
    }

    lane_math!();

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn values_at_runs(
        k: &GaussianKernel,
        centre: Vec3,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        let exp_t = exp_parts();
        let c = splat3(centre);
        let mut at = 0;
        for &(lo, hi) in runs {
            let (xs, ys, zs) = (&xs[lo..hi], &ys[lo..hi], &zs[lo..hi]);
            let out = &mut out[at..at + (hi - lo)];
            at += hi - lo;
            for i in (0..out.len()).step_by(4) {
                let p = [load4(xs, i), load4(ys, i), load4(zs, i)];
                store4(out, i, value_lanes(k, &exp_t, &c, p));
            }
        }
    }

    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn segment_weights_unit(
        k: &GaussianKernel,
        start: Vec3,
        n: Vec3,
        len: f64,
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        let (erfc_t, exp_t) = (erfc_parts(), exp_parts());
        let (s, nv, lenv) = (splat3(start), splat3(n), splat(len));
        for i in (0..out.len()).step_by(4) {
            let p = [load4(xs, i), load4(ys, i), load4(zs, i)];
            store4(out, i, segment_lanes(k, &erfc_t, &exp_t, &s, &nv, lenv, p));
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::super::taylor_tables::{erfc_parts, exp_parts, TableParts, TABLE_INTERVALS};
    use super::{GaussianKernel, SERIES_DELTA};
    use grainfield_core::Vec3;
    use std::arch::x86_64::*;

    type V = __m512d;
    type M = __mmask8;

    #[inline(always)]
    unsafe fn splat(v: f64) -> V {
        _mm512_set1_pd(v)
    }
    #[inline(always)]
    unsafe fn add(a: V, b: V) -> V {
        _mm512_add_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sub(a: V, b: V) -> V {
        _mm512_sub_pd(a, b)
    }
    #[inline(always)]
    unsafe fn mul(a: V, b: V) -> V {
        _mm512_mul_pd(a, b)
    }
    #[inline(always)]
    unsafe fn div(a: V, b: V) -> V {
        _mm512_div_pd(a, b)
    }
    #[inline(always)]
    unsafe fn sqrt(a: V) -> V {
        _mm512_sqrt_pd(a)
    }
    #[inline(always)]
    unsafe fn abs(a: V) -> V {
        _mm512_abs_pd(a)
    }
    /// −a as 0 − a: the scalar `-a` except for a = ±0 (only ever applied to h > 0).
    #[inline(always)]
    unsafe fn neg(a: V) -> V {
        _mm512_sub_pd(_mm512_setzero_pd(), a)
    }
    #[inline(always)]
    unsafe fn lt(a: V, b: V) -> M {
        _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn gt(a: V, b: V) -> M {
        _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn ge(a: V, b: V) -> M {
        _mm512_cmp_pd_mask::<_CMP_GE_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn le(a: V, b: V) -> M {
        _mm512_cmp_pd_mask::<_CMP_LE_OQ>(a, b)
    }
    #[inline(always)]
    unsafe fn and(a: M, b: M) -> M {
        a & b
    }
    #[inline(always)]
    unsafe fn or(a: M, b: M) -> M {
        a | b
    }
    #[inline(always)]
    unsafe fn select(m: M, a: V, b: V) -> V {
        _mm512_mask_blend_pd(m, a, b)
    }
    #[inline(always)]
    unsafe fn keep(v: V, m: M) -> V {
        _mm512_maskz_mov_pd(m, v)
    }
    #[inline(always)]
    unsafe fn any(m: M) -> bool {
        m != 0
    }

    /// Lanes `i..i + 8` of `v` (those inside it; the others 0) and their mask.
    #[inline(always)]
    unsafe fn load8(v: &[f64], i: usize, mask: __mmask8) -> __m512d {
        _mm512_maskz_loadu_pd(mask, v.as_ptr().add(i))
    }

    /// The mask of the lanes of `i..i + 8` inside a slice of length `m`.
    #[inline(always)]
    fn lanes(i: usize, m: usize) -> __mmask8 {
        if i + 8 <= m {
            0xff
        } else {
            ((1u32 << (m - i)) - 1) as __mmask8
        }
    }

    #[inline(always)]
    unsafe fn idx(v: [i64; 8]) -> __m512i {
        _mm512_loadu_si512(v.as_ptr() as *const _)
    }

    /// `TaylorTable::eval` lane by lane (see the AVX2 version): eight coefficient rows loaded
    /// whole and transposed.
    #[inline(always)]
    unsafe fn table(t: &TableParts, x: __m512d) -> __m512d {
        let lo = _mm512_set1_pd(t.lo);
        let k = _mm512_cvttpd_epi32(_mm512_mul_pd(_mm512_sub_pd(x, lo), _mm512_set1_pd(t.inv_h)));
        let k = _mm256_min_epi32(
            _mm256_max_epi32(k, _mm256_setzero_si256()),
            _mm256_set1_epi32(TABLE_INTERVALS as i32 - 1),
        );
        let mid = _mm512_add_pd(
            lo,
            _mm512_mul_pd(
                _mm512_add_pd(_mm512_cvtepi32_pd(k), _mm512_set1_pd(0.5)),
                _mm512_set1_pd(t.h),
            ),
        );
        let dt = _mm512_sub_pd(x, mid);
        let mut ks = [0i32; 8];
        _mm256_storeu_si256(ks.as_mut_ptr() as *mut __m256i, k);
        let r = ks.map(|k| t.coef.as_ptr().add(k as usize) as *const f64);
        // c0..c3: rows j and j + 4 in one register, then 4 × 4 transposes in each half.
        let pair = |a: usize| {
            _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(_mm256_loadu_pd(r[a])), _mm256_loadu_pd(r[a + 4]))
        };
        let (za, zb, zc, zd) = (pair(0), pair(1), pair(2), pair(3));
        let (ab_e, ab_o) = (_mm512_unpacklo_pd(za, zb), _mm512_unpackhi_pd(za, zb));
        let (cd_e, cd_o) = (_mm512_unpacklo_pd(zc, zd), _mm512_unpackhi_pd(zc, zd));
        let (first, second) = (idx([0, 1, 8, 9, 4, 5, 12, 13]), idx([2, 3, 10, 11, 6, 7, 14, 15]));
        let c0 = _mm512_permutex2var_pd(ab_e, first, cd_e);
        let c2 = _mm512_permutex2var_pd(ab_e, second, cd_e);
        let c1 = _mm512_permutex2var_pd(ab_o, first, cd_o);
        let c3 = _mm512_permutex2var_pd(ab_o, second, cd_o);
        // c4, c5: (c4, c5) of rows 0..3 and 4..7 in two registers, then even and odd lanes.
        let quad = |a: usize| {
            let x = |j: usize| _mm_loadu_pd(r[j].add(4));
            let low = _mm256_set_m128d(x(a + 1), x(a));
            let high = _mm256_set_m128d(x(a + 3), x(a + 2));
            _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(low), high)
        };
        let (q0, q1) = (quad(0), quad(4));
        let c4 = _mm512_permutex2var_pd(q0, idx([0, 2, 4, 6, 8, 10, 12, 14]), q1);
        let c5 = _mm512_permutex2var_pd(q0, idx([1, 3, 5, 7, 9, 11, 13, 15]), q1);
        let t2 = _mm512_mul_pd(dt, dt);
        let p01 = _mm512_add_pd(c0, _mm512_mul_pd(c1, dt));
        let p23 = _mm512_add_pd(c2, _mm512_mul_pd(c3, dt));
        let p45 = _mm512_add_pd(c4, _mm512_mul_pd(c5, dt));
        _mm512_add_pd(p01, _mm512_mul_pd(t2, _mm512_add_pd(p23, _mm512_mul_pd(t2, p45))))
    }

    lane_math!();

    #[target_feature(enable = "avx512f,avx512vl,avx2")]
    pub(super) unsafe fn values_at_runs(
        k: &GaussianKernel,
        centre: Vec3,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        let exp_t = exp_parts();
        let c = splat3(centre);
        let mut at = 0;
        for &(lo, hi) in runs {
            let (xs, ys, zs) = (&xs[lo..hi], &ys[lo..hi], &zs[lo..hi]);
            let m = hi - lo;
            let out = &mut out[at..at + m];
            at += m;
            let mut i = 0;
            while i < m {
                let mask = lanes(i, m);
                let p = [load8(xs, i, mask), load8(ys, i, mask), load8(zs, i, mask)];
                _mm512_mask_storeu_pd(out.as_mut_ptr().add(i), mask, value_lanes(k, &exp_t, &c, p));
                i += 8;
            }
        }
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn segment_weights_unit(
        k: &GaussianKernel,
        start: Vec3,
        n: Vec3,
        len: f64,
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
        out: &mut [f64],
    ) {
        let (erfc_t, exp_t) = (erfc_parts(), exp_parts());
        let (s, nv, lenv) = (splat3(start), splat3(n), splat(len));
        let m = out.len();
        let mut i = 0;
        while i < m {
            let mask = lanes(i, m);
            let p = [load8(xs, i, mask), load8(ys, i, mask), load8(zs, i, mask)];
            let psi = segment_lanes(k, &erfc_t, &exp_t, &s, &nv, lenv, p);
            _mm512_mask_storeu_pd(out.as_mut_ptr().add(i), mask, psi);
            i += 8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::line;
    use super::GaussianKernel;
    use crate::simd::Isa;
    use grainfield_core::Vec3;

    /// A small deterministic generator (no rand crate).
    struct Lcg(u64);
    impl Lcg {
        fn uniform(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn vec(&mut self, half: f64) -> Vec3 {
            Vec3::new(self.uniform() - 0.5, self.uniform() - 0.5, self.uniform() - 0.5) * (2.0 * half)
        }
    }

    /// Sample rows of every length 1..=11 (full chunks and tails) scattered over and beyond the
    /// support of segments of every kind: inside the ball, clipped at one or both ends, missing
    /// it, short enough for the series, axis-aligned with samples on the line itself; and
    /// points at exactly the cut radius. Each weight must equal the scalar code's bit for bit,
    /// on every instruction set the machine has.
    #[test]
    fn batches_equal_the_scalar_weights_bit_for_bit() {
        let mut rng = Lcg(0x5eed);
        let mut checked = [0usize; 3];
        for w in [0.5, 0.13, 2.0] {
            let k = GaussianKernel::new(w).unwrap();
            let reach = 3.0 * w;
            for case in 0..3000 {
                let m = 1 + case % 11;
                let len = match case % 5 {
                    0 => 0.004 * w,
                    1 => 0.1 * w,
                    2 => 2.5 * reach,
                    _ => 2.0 * w * rng.uniform(),
                };
                let n = if case % 7 == 0 {
                    Vec3::X
                } else {
                    rng.vec(1.0).normalize_or(Vec3::Z)
                };
                let start = rng.vec(reach);
                let mut pts: Vec<Vec3> = (0..m).map(|_| rng.vec(1.6 * reach)).collect();
                if case % 7 == 0 {
                    // On the line, with the segment's start at the sample.
                    pts[0] = start;
                    pts[m - 1] = start + n * (0.5 * len);
                }
                if case % 13 == 0 {
                    // At the cut radius of the start point.
                    pts[0] = start - Vec3::new(reach, 0.0, 0.0);
                }
                let xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
                let ys: Vec<f64> = pts.iter().map(|p| p.y).collect();
                let zs: Vec<f64> = pts.iter().map(|p| p.z).collect();
                for isa in Isa::available() {
                    let mut psi = vec![f64::NAN; m];
                    k.segment_weights_unit_with(isa, start, n, len, &xs, &ys, &zs, &mut psi);
                    let mut h = vec![f64::NAN; m];
                    // As two runs (the second possibly empty), to test the run bookkeeping.
                    let runs = [(0, m / 2), (m / 2, m)];
                    k.values_at_runs_with(isa, start, &runs, &xs, &ys, &zs, &mut h);
                    for (j, p) in pts.iter().enumerate() {
                        let want = line::segment_unit(&k, start - *p, n, len);
                        assert_eq!(
                            psi[j].to_bits(),
                            want.to_bits(),
                            "{isa:?} w {w} case {case} lane {j}: {} vs {want}",
                            psi[j]
                        );
                        let want_h = k.value_r2((start - *p).length_squared());
                        assert_eq!(h[j].to_bits(), want_h.to_bits(), "{isa:?} w {w} case {case} lane {j}");
                        checked[0] += 1;
                        if want != 0.0 {
                            checked[1] += 1;
                        }
                        if want != 0.0 && len * k.inv_sqrt2_w < 0.1 {
                            checked[2] += 1;
                        }
                    }
                }
            }
        }
        // The cases exercised both the weights and the series lanes, not just zeros.
        assert!(
            checked[1] > checked[0] / 10 && checked[2] > 1000,
            "too few nonzero or series lanes: {checked:?}"
        );
    }
}

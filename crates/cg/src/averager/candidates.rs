//! The samples that a contact segment can reach, gathered densely before its weights are
//! computed.
//!
//! The item-major traversal visits the sample cells in a segment's bounding box; for a
//! segment of length ≈ d and a support radius c ≈ 1.5 d, only about one sample in 2.6 of them
//! lies within c of the segment (the capsule). Testing that distance first (a dozen
//! operations) and computing the segment weights (a square root, a division and three table
//! polynomials) only for the samples that pass, packed contiguously so the batched weights run
//! on full vector lanes, does the expensive part 2.6 times less often.
//!
//! The test is conservative: it keeps every sample whose squared distance to the segment is
//! below c² (1 + 1e-9), a margin far above the rounding of either computation, so no sample
//! with a nonzero weight is dropped and the sums are the bits of an unfiltered run (samples
//! keep their visiting order). Lanes beyond the margin's edge get their exact zero from the
//! weight code. AVX2 when the CPU has it, otherwise the same test in scalar code.

use crate::simd::Isa;
use grainfield_core::Vec3;

/// Relative margin on c² of the distance test.
const MARGIN: f64 = 1e-9;

/// Slots and coordinates of the samples that passed the test, in visiting order (`len` of
/// them; the arrays are longer: the vector code writes up to 3 entries past `len`).
#[derive(Default)]
pub(super) struct Candidates {
    pub slot: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub len: usize,
}

impl Candidates {
    /// Empties the buffer and makes room for `n` samples.
    #[inline]
    fn reset(&mut self, n: usize) {
        self.len = 0;
        if self.x.len() < n + 4 {
            let n = (n + 4).next_power_of_two();
            self.slot.resize(n, 0);
            self.x.resize(n, 0.0);
            self.y.resize(n, 0.0);
            self.z.resize(n, 0.0);
        }
    }

    #[inline]
    fn push(&mut self, slot: usize, x: f64, y: f64, z: f64) {
        let k = self.len;
        self.slot[k] = slot as u32;
        self.x[k] = x;
        self.y[k] = y;
        self.z[k] = z;
        self.len = k + 1;
    }

    /// Replaces the contents with the samples s of the runs `lo..hi` of `runs`, at
    /// (xs[s], ys[s], zs[s]), whose squared distance to the segment start + λ n̂, λ ∈ [0, len]
    /// (n̂ a unit vector) is below c2 (1 + 1e-9), in run order.
    #[allow(clippy::too_many_arguments)]
    pub fn near_segment(
        &mut self,
        start: Vec3,
        n: Vec3,
        len: f64,
        c2: f64,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
    ) {
        let total: usize = runs.iter().map(|r| r.1 - r.0).sum();
        self.reset(total);
        assert!(xs.len() <= i32::MAX as usize, "sample slots beyond i32");
        let c2 = c2 * (1.0 + MARGIN);
        self.near_segment_with(Isa::best(), start, n, len, c2, runs, xs, ys, zs);
    }

    /// The test of [`Candidates::near_segment`] (margin applied) with the given instruction
    /// set (one the CPU has), after the buffer was reset for the runs.
    #[allow(clippy::too_many_arguments)]
    fn near_segment_with(
        &mut self,
        isa: Isa,
        start: Vec3,
        n: Vec3,
        len: f64,
        c2: f64,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
    ) {
        // SAFETY (both vector paths): the instruction set is one the CPU has (`Isa`); room
        // for every sample of the runs plus 4 was made by `reset`; every run is sliced
        // (bounds-checked) before use.
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { avx512::near_segment(self, start, n, len, c2, runs, xs, ys, zs) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { avx2::near_segment(self, start, n, len, c2, runs, xs, ys, zs) },
            Isa::Scalar => {
                for &(lo, hi) in runs {
                    for s in lo..hi {
                        if distance2(start - Vec3::new(xs[s], ys[s], zs[s]), n, len) < c2 {
                            self.push(s, xs[s], ys[s], zs[s]);
                        }
                    }
                }
            }
        }
    }
}

/// Squared distance from the origin to the segment a + λ n̂, λ ∈ [0, len].
#[inline]
fn distance2(a: Vec3, n: Vec3, len: f64) -> f64 {
    let t = (-a.dot(n)).min(len).max(0.0);
    (a + n * t).length_squared()
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Candidates;
    use grainfield_core::Vec3;
    use std::arch::x86_64::*;

    /// For each 4-bit lane mask, the 32-bit lane permutation that moves the kept f64 lanes
    /// (two 32-bit halves each) to the front in order.
    const COMPRESS: [[i32; 8]; 16] = {
        let mut t = [[0; 8]; 16];
        let mut mask = 0;
        while mask < 16 {
            let (mut out, mut lane): (usize, i32) = (0, 0);
            while lane < 4 {
                if mask & (1 << lane) != 0 {
                    t[mask][2 * out] = 2 * lane;
                    t[mask][2 * out + 1] = 2 * lane + 1;
                    out += 1;
                }
                lane += 1;
            }
            mask += 1;
        }
        t
    };

    /// The same for the four 32-bit slot numbers.
    const SLOT_COMPRESS: [[i32; 4]; 16] = {
        let mut t = [[0; 4]; 16];
        let mut mask = 0;
        while mask < 16 {
            let (mut out, mut lane): (usize, i32) = (0, 0);
            while lane < 4 {
                if mask & (1 << lane) != 0 {
                    t[mask][out] = lane;
                    out += 1;
                }
                lane += 1;
            }
            mask += 1;
        }
        t
    };

    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn near_segment(
        c: &mut Candidates,
        start: Vec3,
        n: Vec3,
        len: f64,
        c2: f64,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
    ) {
        let (sx, sy, sz) = (
            _mm256_set1_pd(start.x),
            _mm256_set1_pd(start.y),
            _mm256_set1_pd(start.z),
        );
        let (nx, ny, nz) = (_mm256_set1_pd(n.x), _mm256_set1_pd(n.y), _mm256_set1_pd(n.z));
        let (lenv, c2v, zero, sign) = (
            _mm256_set1_pd(len),
            _mm256_set1_pd(c2),
            _mm256_setzero_pd(),
            _mm256_set1_pd(-0.0),
        );
        let (cx, cy, cz, cs) = (
            c.x.as_mut_ptr(),
            c.y.as_mut_ptr(),
            c.z.as_mut_ptr(),
            c.slot.as_mut_ptr(),
        );
        let mut k = c.len;
        for &(lo, hi) in runs {
            let (xs, ys, zs) = (&xs[lo..hi], &ys[lo..hi], &zs[lo..hi]);
            let m = hi - lo;
            let mut i = 0;
            while i < m {
                let full = i + 4 <= m;
                let load = |v: &[f64]| {
                    if full {
                        _mm256_loadu_pd(v.as_ptr().add(i))
                    } else {
                        let pick = |j: usize| v.get(i + j).copied().unwrap_or(v[m - 1]);
                        _mm256_setr_pd(pick(0), pick(1), pick(2), pick(3))
                    }
                };
                let (px, py, pz) = (load(xs), load(ys), load(zs));
                let (ax, ay, az) = (_mm256_sub_pd(sx, px), _mm256_sub_pd(sy, py), _mm256_sub_pd(sz, pz));
                let p0 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(ax, nx), _mm256_mul_pd(ay, ny)),
                    _mm256_mul_pd(az, nz),
                );
                let t = _mm256_max_pd(_mm256_min_pd(_mm256_xor_pd(p0, sign), lenv), zero);
                let (ex, ey, ez) = (
                    _mm256_add_pd(ax, _mm256_mul_pd(nx, t)),
                    _mm256_add_pd(ay, _mm256_mul_pd(ny, t)),
                    _mm256_add_pd(az, _mm256_mul_pd(nz, t)),
                );
                let d2 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey)),
                    _mm256_mul_pd(ez, ez),
                );
                let mut bits = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, c2v)) as usize;
                if !full {
                    bits &= (1 << (m - i)) - 1;
                }
                // Branch-free compaction: the kept lanes moved to the front (a permutation per
                // mask), all four lanes stored at k (k + 4 ≤ the arrays' length: k counts kept
                // samples of the runs, and the arrays hold all of them plus 4), k advanced by
                // the number kept.
                let perm = _mm256_loadu_si256(COMPRESS[bits].as_ptr() as *const __m256i);
                let pack = |v: __m256d| _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), perm));
                _mm256_storeu_pd(cx.add(k), pack(px));
                _mm256_storeu_pd(cy.add(k), pack(py));
                _mm256_storeu_pd(cz.add(k), pack(pz));
                let slots = _mm_add_epi32(_mm_set1_epi32((lo + i) as i32), _mm_setr_epi32(0, 1, 2, 3));
                let slot_perm = _mm_loadu_si128(SLOT_COMPRESS[bits].as_ptr() as *const __m128i);
                let packed = _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(slots), slot_perm));
                _mm_storeu_si128(cs.add(k) as *mut __m128i, packed);
                k += bits.count_ones() as usize;
                i += 4;
            }
        }
        c.len = k;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::Candidates;
    use grainfield_core::Vec3;
    use std::arch::x86_64::*;

    #[target_feature(enable = "avx512f,avx512vl")]
    #[allow(clippy::too_many_arguments)]
    pub(super) unsafe fn near_segment(
        c: &mut Candidates,
        start: Vec3,
        n: Vec3,
        len: f64,
        c2: f64,
        runs: &[(usize, usize)],
        xs: &[f64],
        ys: &[f64],
        zs: &[f64],
    ) {
        let (sx, sy, sz) = (
            _mm512_set1_pd(start.x),
            _mm512_set1_pd(start.y),
            _mm512_set1_pd(start.z),
        );
        let (nx, ny, nz) = (_mm512_set1_pd(n.x), _mm512_set1_pd(n.y), _mm512_set1_pd(n.z));
        let (lenv, c2v, zero) = (_mm512_set1_pd(len), _mm512_set1_pd(c2), _mm512_setzero_pd());
        let lane_index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let (cx, cy, cz, cs) = (
            c.x.as_mut_ptr(),
            c.y.as_mut_ptr(),
            c.z.as_mut_ptr(),
            c.slot.as_mut_ptr(),
        );
        let mut k = c.len;
        for &(lo, hi) in runs {
            let (xs, ys, zs) = (&xs[lo..hi], &ys[lo..hi], &zs[lo..hi]);
            let m = hi - lo;
            let mut i = 0;
            while i < m {
                let mask: __mmask8 = if i + 8 <= m {
                    0xff
                } else {
                    ((1u32 << (m - i)) - 1) as __mmask8
                };
                let px = _mm512_maskz_loadu_pd(mask, xs.as_ptr().add(i));
                let py = _mm512_maskz_loadu_pd(mask, ys.as_ptr().add(i));
                let pz = _mm512_maskz_loadu_pd(mask, zs.as_ptr().add(i));
                let (ax, ay, az) = (_mm512_sub_pd(sx, px), _mm512_sub_pd(sy, py), _mm512_sub_pd(sz, pz));
                let p0 = _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(ax, nx), _mm512_mul_pd(ay, ny)),
                    _mm512_mul_pd(az, nz),
                );
                let t = _mm512_max_pd(_mm512_min_pd(_mm512_sub_pd(zero, p0), lenv), zero);
                let (ex, ey, ez) = (
                    _mm512_add_pd(ax, _mm512_mul_pd(nx, t)),
                    _mm512_add_pd(ay, _mm512_mul_pd(ny, t)),
                    _mm512_add_pd(az, _mm512_mul_pd(nz, t)),
                );
                let d2 = _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(ex, ex), _mm512_mul_pd(ey, ey)),
                    _mm512_mul_pd(ez, ez),
                );
                let keep = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, c2v) & mask;
                // The kept lanes stored contiguously at k (at most the samples of the runs).
                _mm512_mask_compressstoreu_pd(cx.add(k) as *mut _, keep, px);
                _mm512_mask_compressstoreu_pd(cy.add(k) as *mut _, keep, py);
                _mm512_mask_compressstoreu_pd(cz.add(k) as *mut _, keep, pz);
                let slots = _mm256_add_epi32(_mm256_set1_epi32((lo + i) as i32), lane_index);
                _mm256_mask_compressstoreu_epi32(cs.add(k) as *mut _, keep, slots);
                k += keep.count_ones() as usize;
                i += 8;
            }
        }
        c.len = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each vector test keeps exactly the samples the scalar test keeps, in order, for runs of
    /// every length 1..=9; and it keeps every sample within c of the segment (brute force on
    /// a dense set of points along it), none beyond c (1 + 1e-6).
    #[test]
    fn keeps_the_samples_near_the_segment() {
        let mut state = 0x1234_5678_u64;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64 - 0.5
        };
        let (c, mut kept, mut seen) = (1.5f64, 0, 0);
        for case in 0..4000 {
            let m = 1 + case % 9;
            let start = Vec3::new(uniform(), uniform(), uniform()) * 2.0;
            let n = Vec3::new(uniform(), uniform(), uniform()).normalize_or(Vec3::X);
            let len = if case % 5 == 0 { 0.0 } else { 2.0 * (uniform() + 0.5) };
            let pts: Vec<Vec3> = (0..m)
                .map(|_| Vec3::new(uniform(), uniform(), uniform()) * 7.0)
                .collect();
            let (xs, ys, zs): (Vec<f64>, Vec<f64>, Vec<f64>) = (
                pts.iter().map(|p| p.x).collect(),
                pts.iter().map(|p| p.y).collect(),
                pts.iter().map(|p| p.z).collect(),
            );
            let want: Vec<usize> = (0..m)
                .filter(|&i| distance2(start - pts[i], n, len) < c * c * (1.0 + MARGIN))
                .collect();
            // Two runs (the first possibly empty), to test the run bookkeeping.
            let runs = [(0, m / 3), (m / 3, m)];
            let mut got = Vec::new();
            for isa in Isa::available() {
                let mut cand = Candidates::default();
                cand.reset(m);
                cand.near_segment_with(isa, start, n, len, c * c * (1.0 + MARGIN), &runs, &xs, &ys, &zs);
                got = cand.slot[..cand.len].iter().map(|&s| s as usize).collect();
                assert_eq!(got, want, "{isa:?} case {case}");
                for (k, &i) in got.iter().enumerate() {
                    assert_eq!((cand.x[k], cand.y[k], cand.z[k]), (xs[i], ys[i], zs[i]));
                }
            }
            let mut cand = Candidates::default();
            cand.near_segment(start, n, len, c * c, &runs, &xs, &ys, &zs);
            assert_eq!(cand.slot[..cand.len].len(), want.len(), "case {case}: near_segment");
            for (i, p) in pts.iter().enumerate() {
                let brute = (0..=2000)
                    .map(|s| (start + n * (len * s as f64 / 2000.0) - *p).length())
                    .fold(f64::INFINITY, f64::min);
                if brute < c * (1.0 - 1e-6) {
                    assert!(got.contains(&i), "case {case}: sample {i} at {brute} dropped");
                }
                if brute > c * (1.0 + 1e-6) {
                    assert!(!got.contains(&i), "case {case}: sample {i} at {brute} kept");
                }
            }
            kept += got.len();
            seen += m;
        }
        assert!(kept > seen / 20 && kept < seen, "kept {kept} of {seen}");
    }
}

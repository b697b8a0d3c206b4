//! erfc on [0, 2.25] and exp on [−5, 0] from tables of Taylor polynomials, for the truncated
//! Gaussian (its exponents −r²/2w² never leave (−4.5, 0] inside the cut, and the erf arguments
//! of its line integrals never exceed 3/√2 = 2.1213).
//!
//! Each range is cut into equal intervals whose width is a power-of-two fraction of an exact
//! binary number, so the mid-points m and the offsets t = x − m are exact. On each interval
//! f(m + t) is its Taylor polynomial of degree 5 about m, with exact derivatives:
//! - erfc⁽ⁿ⁾(m) = (2/√π) (−1)ⁿ Hₙ₋₁(m) e^{−m²} (Hₖ the physicists' Hermite polynomials) and
//!   erfc(m) from `libm`; with |t| ≤ 2.25/2048 the first omitted term,
//!   |erfc⁽⁶⁾| |t|⁶/6! ≤ 36 · 1.8e-18/720, is below 1e-19 absolute, far under the 2.7e-3 that
//!   erfc keeps down to 2.1213;
//! - exp⁽ⁿ⁾(m) = e^m; with |t| ≤ 5/2048 the omitted term is e^m |t|⁶/720 < 3e-19 e^m.
//!
//! So both are as accurate as `libm`/`std` (a few ulp, tested against them) and evaluate with
//! six multiply-adds (Estrin's scheme, 48 KB of coefficients each) instead of exponentials and
//! rational approximations. Outside their ranges, and for NaN, they defer to `libm`/`std`.

use std::sync::OnceLock;

/// Intervals per table.
const INTERVALS: usize = 1024;

/// Degree-5 Taylor polynomials on equal intervals of [lo, lo + INTERVALS · h).
struct TaylorTable {
    lo: f64,
    h: f64,
    inv_h: f64,
    coef: Vec<[f64; 6]>,
}

impl TaylorTable {
    /// `taylor(m)` gives f(m), f′(m)/1!, …, f⁽⁵⁾(m)/5!.
    fn new(lo: f64, h: f64, taylor: impl Fn(f64) -> [f64; 6]) -> Self {
        let coef = (0..INTERVALS).map(|k| taylor(lo + (k as f64 + 0.5) * h)).collect();
        TaylorTable {
            lo,
            h,
            inv_h: 1.0 / h,
            coef,
        }
    }

    /// f(x) for x in the range (the caller checks).
    #[inline]
    fn eval(&self, x: f64) -> f64 {
        // The index only picks the interval (rounding there is harmless); t is exact.
        let k = (((x - self.lo) * self.inv_h) as usize).min(INTERVALS - 1);
        let t = x - (self.lo + (k as f64 + 0.5) * self.h);
        let c = &self.coef[k];
        let t2 = t * t;
        (c[0] + c[1] * t) + t2 * ((c[2] + c[3] * t) + t2 * (c[4] + c[5] * t))
    }
}

/// Upper end of the erfc range (the interval width 9/4096 is exact).
const ERFC_MAX: f64 = 2.25;
/// Lower end of the exp range (the interval width 5/1024 is exact).
const EXP_MIN: f64 = -5.0;

fn erfc_table() -> &'static TaylorTable {
    static TABLE: OnceLock<TaylorTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        TaylorTable::new(0.0, ERFC_MAX / INTERVALS as f64, |m| {
            let g = 2.0 / std::f64::consts::PI.sqrt() * (-m * m).exp();
            // Hermite H_0..H_4 at m.
            let mut hermite = [1.0, 2.0 * m, 0.0, 0.0, 0.0];
            for j in 1..4 {
                hermite[j + 1] = 2.0 * m * hermite[j] - 2.0 * j as f64 * hermite[j - 1];
            }
            let mut c = [libm::erfc(m), 0.0, 0.0, 0.0, 0.0, 0.0];
            let mut factorial = 1.0;
            for n in 1..6 {
                factorial *= n as f64;
                let sign = if n % 2 == 1 { -1.0 } else { 1.0 };
                c[n] = sign * g * hermite[n - 1] / factorial;
            }
            c
        })
    })
}

fn exp_table() -> &'static TaylorTable {
    static TABLE: OnceLock<TaylorTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        TaylorTable::new(EXP_MIN, -EXP_MIN / INTERVALS as f64, |m| {
            let e = m.exp();
            [e, e, e / 2.0, e / 6.0, e / 24.0, e / 120.0]
        })
    })
}

/// The raw table behind [`erfc`] or [`exp`], for the batched evaluations of
/// `gaussian_batch.rs`, which must reproduce [`TaylorTable::eval`] operation for operation.
#[derive(Clone, Copy)]
pub(crate) struct TableParts {
    /// `INTERVALS` × 6 coefficients, interval by interval.
    pub coef: &'static [[f64; 6]],
    pub lo: f64,
    pub h: f64,
    pub inv_h: f64,
}

impl TaylorTable {
    fn parts(&'static self) -> TableParts {
        TableParts {
            coef: &self.coef,
            lo: self.lo,
            h: self.h,
            inv_h: self.inv_h,
        }
    }
}

/// The erfc table (valid for 0 ≤ x < 2.25).
pub(crate) fn erfc_parts() -> TableParts {
    erfc_table().parts()
}

/// The exp table (valid for −5 ≤ x ≤ 0).
pub(crate) fn exp_parts() -> TableParts {
    exp_table().parts()
}

/// Intervals per table (the last valid index is `INTERVALS − 1`).
pub(crate) const TABLE_INTERVALS: usize = INTERVALS;

/// erfc(x), from the table for 0 ≤ x < 2.25.
#[inline]
pub(crate) fn erfc(x: f64) -> f64 {
    if !(0.0..ERFC_MAX).contains(&x) {
        return libm::erfc(x);
    }
    erfc_table().eval(x)
}

/// eˣ, from the table for −5 ≤ x ≤ 0.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    if !(EXP_MIN..=0.0).contains(&x) {
        return x.exp();
    }
    exp_table().eval(x)
}

#[cfg(test)]
mod tests {
    /// Against libm / std over the ranges and beyond: within 4 ulp relative (each is ≈ 1 ulp
    /// from the true value), and their values outside.
    #[test]
    fn match_libm() {
        let n = 200_000;
        let (mut worst_erfc, mut worst_exp): (f64, f64) = (0.0, 0.0);
        for i in 0..=n {
            let x = 2.3 * i as f64 / n as f64;
            let (a, b) = (super::erfc(x), libm::erfc(x));
            worst_erfc = worst_erfc.max(((a - b) / b).abs());
            let x = -5.1 * i as f64 / n as f64;
            let (a, b) = (super::exp(x), x.exp());
            worst_exp = worst_exp.max(((a - b) / b).abs());
        }
        assert!(
            worst_erfc < 4.0 * f64::EPSILON,
            "erfc: worst relative difference {worst_erfc:e}"
        );
        assert!(
            worst_exp < 4.0 * f64::EPSILON,
            "exp: worst relative difference {worst_exp:e}"
        );
        for x in [-1.0, 2.25, 3.0, f64::INFINITY] {
            assert_eq!(super::erfc(x), libm::erfc(x));
        }
        for x in [1e-300, 0.5, -5.5, f64::NEG_INFINITY] {
            assert_eq!(super::exp(x), x.exp());
        }
        assert!(super::erfc(f64::NAN).is_nan() && super::exp(f64::NAN).is_nan());
    }
}

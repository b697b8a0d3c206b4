//! erfc on [0, 2.25] from a table of Taylor polynomials, for the truncated Gaussian's line
//! integrals (their erf arguments never exceed 3/√2 = 2.1213 inside the cut).
//!
//! The range is cut into [`INTERVALS`] equal intervals; on each, erfc(m + t) is its Taylor
//! polynomial of degree 5 about the interval's mid-point m, with the exact derivatives
//! erfc⁽ⁿ⁾(m) = (2/√π) (−1)ⁿ Hₙ₋₁(m) e^{−m²} (Hₖ the physicists' Hermite polynomials) and
//! erfc(m) from `libm`. With |t| ≤ h/2 = 2.25/2048 the first omitted term,
//! |erfc⁽⁶⁾| (h/2)⁶/6! ≤ 36 · 1.8e-18/720, is below 1e-19 absolute, far under the 2.7e-3 that
//! erfc keeps down to 2.1213: the table is as accurate as `libm::erfc` (a few ulp, tested
//! against it) and evaluates with six multiply-adds (Estrin's scheme, 48 KB of coefficients)
//! instead of two exponentials and two rational approximations. Beyond the range, and for
//! negative or NaN arguments, it defers to `libm`.

use std::sync::OnceLock;

/// Upper end of the tabulated range (with [`INTERVALS`], the interval width 9/4096 is exact).
const X_MAX: f64 = 2.25;
/// Intervals in [0, X_MAX].
const INTERVALS: usize = 1024;
/// Degree of each Taylor polynomial.
const DEGREE: usize = 5;

type Table = Vec<[f64; DEGREE + 1]>;

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let h = X_MAX / INTERVALS as f64;
        let two_over_sqrt_pi = 2.0 / std::f64::consts::PI.sqrt();
        (0..INTERVALS)
            .map(|k| {
                let m = (k as f64 + 0.5) * h;
                let g = two_over_sqrt_pi * (-m * m).exp();
                // Hermite H_0..H_{DEGREE-1} at m.
                let mut hermite = [0.0; DEGREE];
                hermite[0] = 1.0;
                if DEGREE > 1 {
                    hermite[1] = 2.0 * m;
                }
                for j in 1..DEGREE - 1 {
                    hermite[j + 1] = 2.0 * m * hermite[j] - 2.0 * j as f64 * hermite[j - 1];
                }
                let mut c = [0.0; DEGREE + 1];
                c[0] = libm::erfc(m);
                let mut factorial = 1.0;
                for n in 1..=DEGREE {
                    factorial *= n as f64;
                    let sign = if n % 2 == 1 { -1.0 } else { 1.0 };
                    c[n] = sign * g * hermite[n - 1] / factorial;
                }
                c
            })
            .collect()
    })
}

/// erfc(x), from the table for 0 ≤ x < 2.25.
#[inline]
pub(crate) fn erfc(x: f64) -> f64 {
    if !(0.0..X_MAX).contains(&x) {
        return libm::erfc(x);
    }
    let k = ((x * (INTERVALS as f64 / X_MAX)) as usize).min(INTERVALS - 1);
    // m = (k + ½) · 9/4096 is exact in binary, and so is x − m: no rounding in the reduction.
    let t = x - (k as f64 + 0.5) * (X_MAX / INTERVALS as f64);
    let c = &table()[k];
    let t2 = t * t;
    (c[0] + c[1] * t) + t2 * ((c[2] + c[3] * t) + t2 * (c[4] + c[5] * t))
}

#[cfg(test)]
mod tests {
    /// Against libm over the range and its ends: within 4 ulp relative (both are ≈ 1 ulp from
    /// the true value), and libm's value outside.
    #[test]
    fn matches_libm() {
        let n = 200_000;
        let mut worst: f64 = 0.0;
        for i in 0..=n {
            let x = 2.3 * i as f64 / n as f64;
            let (a, b) = (super::erfc(x), libm::erfc(x));
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative difference {worst:e}");
        for x in [-1.0, 2.25, 3.0, f64::INFINITY] {
            assert_eq!(super::erfc(x), libm::erfc(x));
        }
        assert!(super::erfc(f64::NAN).is_nan());
    }
}

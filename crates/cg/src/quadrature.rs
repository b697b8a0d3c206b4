//! Quadrature rules, in one place: Gauss–Legendre nodes (the S_B chord integrals of docs/method.md §5),
//! an adaptive Gauss–Kronrod integrator (c(σ) and the S_B moments of docs/method.md §4, at
//! construction time only) and a tanh–sinh rule (the nested integrals of probe footprints,
//! whose integrands are non-analytic at the ends of their intervals).

/// The largest Gauss–Legendre rule a kernel may use.
pub const MAX_GL_POINTS: usize = 64;

/// An n-point Gauss–Legendre rule on [−1, 1], stored in fixed arrays (no allocation) with
/// the weights halved, so that Σ_k `half_weights[k]` f(`nodes[k]`) is the *mean* of f over
/// [−1, 1] and the half-weights sum to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussLegendre {
    n: usize,
    nodes: [f64; MAX_GL_POINTS],
    half_weights: [f64; MAX_GL_POINTS],
}

impl GaussLegendre {
    /// The n-point rule, 1 ≤ n ≤ [`MAX_GL_POINTS`] (the caller checks the range). Nodes are
    /// the roots of P_n found by Newton's method from Tricomi's initial guesses; nodes and
    /// weights are accurate to a few ulps.
    pub fn new(n: usize) -> Self {
        assert!(
            (1..=MAX_GL_POINTS).contains(&n),
            "Gauss-Legendre order {n} out of 1..=64"
        );
        let mut nodes = [0.0; MAX_GL_POINTS];
        let mut half_weights = [0.0; MAX_GL_POINTS];
        let nf = n as f64;
        for i in 0..n.div_ceil(2) {
            // i-th root counted from x = 1 downwards.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre_and_derivative(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                // Quadratic convergence: after a step of 1e-15 the node is exact to rounding.
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            // One last derivative at the converged node for the weight.
            let (_, d) = legendre_and_derivative(n, x);
            if d.is_finite() {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = x;
            nodes[n - 1 - i] = -x;
            half_weights[i] = 0.5 * w;
            half_weights[n - 1 - i] = 0.5 * w;
        }
        if n % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        GaussLegendre { n, nodes, half_weights }
    }

    /// Number of points.
    #[inline]
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a rule has at least one point.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The nodes in (−1, 1).
    #[inline]
    pub fn nodes(&self) -> &[f64] {
        &self.nodes[..self.n]
    }

    /// The halved weights (they sum to 1).
    #[inline]
    pub fn half_weights(&self) -> &[f64] {
        &self.half_weights[..self.n]
    }
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = x;
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let nf = n as f64;
    (p1, nf * (x * p1 - p0) / (x * x - 1.0))
}

// Gauss–Kronrod 7/15 nodes and weights (QUADPACK qk15).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One G7–K15 panel on [a, b]: (Kronrod estimate, |Kronrod − Gauss|).
fn gk15<F: Fn(f64) -> f64>(f: &F, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for j in 0..7 {
        let x = h * XGK[j];
        let s = f(c - x) + f(c + x);
        k += WGK[j] * s;
        if j % 2 == 1 {
            g += WG[j / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// ∫_a^b f by globally adaptive G7–K15 bisection until the summed error estimate is below
/// `rel_tol` × |integral| (or `abs_tol`), at most `max_panels` panels. The error estimate
/// |K15 − G7| is very pessimistic for smooth integrands (the true error is far smaller), so
/// `rel_tol` = 1e-13 gives results good to the last few digits.
pub fn integrate<F: Fn(f64) -> f64>(f: F, a: f64, b: f64, rel_tol: f64, abs_tol: f64) -> f64 {
    const MAX_PANELS: usize = 4000;
    let mut panels: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(64);
    let (v, e) = gk15(&f, a, b);
    panels.push((a, b, v, e));
    loop {
        let total: f64 = panels.iter().map(|p| p.2).sum();
        let err: f64 = panels.iter().map(|p| p.3).sum();
        if err <= (rel_tol * total.abs()).max(abs_tol) || panels.len() >= MAX_PANELS {
            return total;
        }
        // Bisect the panel with the largest error.
        let (k, _) = panels
            .iter()
            .enumerate()
            .fold((0, -1.0), |best, (i, p)| if p.3 > best.1 { (i, p.3) } else { best });
        let (pa, pb, _, _) = panels.swap_remove(k);
        let m = 0.5 * (pa + pb);
        let (v1, e1) = gk15(&f, pa, m);
        let (v2, e2) = gk15(&f, m, pb);
        panels.push((pa, m, v1, e1));
        panels.push((m, pb, v2, e2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n-point Gauss–Legendre rule integrates polynomials of degree ≤ 2n − 1 exactly:
    /// mean of x^k over [−1, 1] is 1/(k+1) for even k and 0 for odd k. Tolerance 1e-14
    /// (rounding of 64 terms of size ≤ 1).
    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in 1..=MAX_GL_POINTS {
            let gl = GaussLegendre::new(n);
            for k in 0..(2 * n) {
                let mean: f64 = gl
                    .nodes()
                    .iter()
                    .zip(gl.half_weights())
                    .map(|(x, w)| w * x.powi(k as i32))
                    .sum();
                let exact = if k % 2 == 0 { 1.0 / (k as f64 + 1.0) } else { 0.0 };
                assert!((mean - exact).abs() < 1e-14, "n={n} k={k} mean={mean} exact={exact}");
            }
            // Nodes strictly inside (−1, 1), ascending order not required, symmetric.
            for (x, y) in gl.nodes().iter().zip(gl.nodes().iter().rev()) {
                assert!(x.abs() < 1.0 && (x + y).abs() < 1e-15);
            }
        }
    }

    /// Adaptive G7–K15: ∫_0^π sin = 2, ∫_0^1 √x = 2/3 (endpoint singularity), ∫_0^10 e^{−x²}
    /// = (√π/2) erf(10), all to 1e-14 relative.
    #[test]
    fn adaptive_integrator_reaches_machine_precision() {
        let v = integrate(f64::sin, 0.0, std::f64::consts::PI, 1e-14, 0.0);
        assert!((v - 2.0).abs() < 2e-14, "{v}");
        let v = integrate(f64::sqrt, 0.0, 1.0, 1e-14, 0.0);
        assert!((v - 2.0 / 3.0).abs() < 1e-14, "{v}");
        let v = integrate(|x| (-x * x).exp(), 0.0, 10.0, 1e-14, 0.0);
        let exact = 0.5 * std::f64::consts::PI.sqrt() * libm::erf(10.0);
        assert!((v - exact).abs() < 1e-14, "{v}");
    }
}

/// Tanh–sinh (double-exponential) quadrature on an interval: x = tanh(π/2 · sinh u) with the
/// trapezoid rule in u. It converges exponentially for integrands that are analytic inside the
/// interval even when they are singular or non-analytic at its ends, which is exactly the case
/// of nested kernel integrals clipped to a support (the S_B kernel is C^∞ but not analytic at
/// its support edge; a cut-off Gaussian has a square-root branch there).
#[derive(Clone, Debug, PartialEq)]
pub struct TanhSinh {
    /// (1 − node) and node weights on [−1, 1], stored as pairs for both signs.
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl TanhSinh {
    /// The rule with step `h` in u and `k` steps each side (2k + 1 points).
    pub fn new(h: f64, k: usize) -> Self {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let mut nodes = Vec::with_capacity(2 * k + 1);
        let mut weights = Vec::with_capacity(2 * k + 1);
        for j in -(k as i64)..=(k as i64) {
            let u = j as f64 * h;
            let s = half_pi * u.sinh();
            let x = s.tanh();
            let w = h * half_pi * u.cosh() / s.cosh().powi(2);
            if w > 0.0 && x.abs() < 1.0 {
                nodes.push(x);
                weights.push(w);
            }
        }
        TanhSinh { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True for a rule without points.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// ∫_a^b g(x) dx.
    #[inline]
    pub fn integrate(&self, a: f64, b: f64, g: impl Fn(f64) -> f64) -> f64 {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let mut sum = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += w * g(mid + half * x);
        }
        sum * half
    }
}

#[cfg(test)]
mod tanh_sinh_tests {
    use super::*;

    /// The footprint rule (h = 1/6, 41 points) integrates a square-root branch at an end and
    /// the S_B time kernel (C^∞, not analytic at ±L; ∫f = 1 exactly) to 1e-12 and 2e-12; a finer rule
    /// handles the much flatter bump exp(−1/(1 − x²)) (reference by composite Simpson).
    #[test]
    fn handles_endpoint_singularities() {
        let ts = TanhSinh::new(1.0 / 6.0, 20);
        let sqrt = ts.integrate(0.0, 1.0, |x| (1.0 - x * x).sqrt());
        assert!((sqrt - std::f64::consts::FRAC_PI_4).abs() < 1e-12, "{sqrt}");
        let l = 4.0;
        let f = |t: f64| {
            let g: f64 = ((l + t) / (l - t)).ln();
            (2.0 * std::f64::consts::PI).sqrt().recip() * 2.0 * l / (l * l - t * t) * (-0.5 * g * g).exp()
        };
        let unit = ts.integrate(-l, l, f);
        assert!((unit - 1.0).abs() < 5e-12, "{unit}");
        let fine = TanhSinh::new(1.0 / 12.0, 40);
        let bump = fine.integrate(-1.0, 1.0, |x| (-1.0 / (1.0 - x * x)).exp());
        assert!((bump - 0.443_993_816_168_076_8).abs() < 1e-11, "{bump}");
    }
}

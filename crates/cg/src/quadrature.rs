//! Gauss–Legendre quadrature on an interval: nodes computed once, by Newton's method on the
//! Legendre polynomial, to full double precision.

/// An n-point Gauss–Legendre rule on [−1, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The n-point rule (n ≥ 1); exact for polynomials of degree ≤ 2n − 1.
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let m = n.div_ceil(2);
        for i in 0..m {
            // Tricomi's initial guess, then Newton on P_n.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            if d != 0.0 {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        GaussLegendre { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false (a rule has at least one point).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Nodes on [−1, 1].
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Weights on [−1, 1] (they sum to 2).
    pub fn weights(&self) -> &[f64] {
        &self.weights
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

/// (P_n(x), P_n'(x)) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n-point rule integrates x^k exactly for k ≤ 2n − 1 (to round-off).
    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in [1, 2, 5, 16, 24, 64] {
            let gl = GaussLegendre::new(n);
            assert!((gl.weights().iter().sum::<f64>() - 2.0).abs() < 1e-13);
            for k in 0..(2 * n) {
                let exact = (1.0 - (-1.0f64).powi(k as i32 + 1)) / (k as f64 + 1.0);
                let got = gl.integrate(-1.0, 1.0, |x| x.powi(k as i32));
                assert!((got - exact).abs() < 1e-12, "n={n} k={k}: {got} vs {exact}");
            }
        }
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

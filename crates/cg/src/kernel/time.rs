//! Time kernels f(t) (docs/method.md §4, §7).

use super::gaussian::GaussianTimeKernel;
use super::johnson_sb::JohnsonSbTimeKernel;
use super::KernelError;

/// A time kernel f, ∫f dt = 1.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeKernel {
    /// Johnson S_B f(t) = (σ/√(2π)) · 2L/(L² − t²) · exp[−(σ²/2) ln²((L+t)/(L−t))], |t| < L.
    JohnsonSb(JohnsonSbTimeKernel),
    /// Gaussian of width w cut at 3w and renormalised by erf(3/√2).
    Gaussian(GaussianTimeKernel),
    /// Uniform window [−half_width, half_width], f = 1/(2 half_width).
    Uniform {
        /// Half-width h > 0.
        half_width: f64,
    },
    /// No time averaging: a single frame at the output time.
    None,
}

impl TimeKernel {
    /// Johnson S_B time kernel; refuses L ≤ 0, non-finite parameters and σ < 1/√2 (bimodal).
    pub fn johnson_sb(l: f64, sigma: f64) -> Result<Self, KernelError> {
        JohnsonSbTimeKernel::new(l, sigma).map(TimeKernel::JohnsonSb)
    }

    /// Truncated Gaussian e^{−t²/2w²}/(√(2π) w erf(3/√2)) for |t| < 3w.
    pub fn gaussian(w: f64) -> Result<Self, KernelError> {
        GaussianTimeKernel::new(w).map(TimeKernel::Gaussian)
    }

    /// Uniform window of the given half-width (finite, > 0).
    pub fn uniform(half_width: f64) -> Result<Self, KernelError> {
        if !(half_width.is_finite() && half_width > 0.0) {
            return Err(KernelError(format!(
                "uniform time kernel: the half-width must be finite and > 0, got {half_width}"
            )));
        }
        Ok(TimeKernel::Uniform { half_width })
    }

    /// f(t); for `None` returns 1 at t = 0 and 0 elsewhere. The uniform window is 1/(2h) for
    /// |t| < h and 1/(4h) at |t| = h exactly (the mean of the one-sided limits, which makes
    /// trapezoidal frame sums over a window whose ends fall on frames exact).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            TimeKernel::JohnsonSb(k) => k.value(t),
            TimeKernel::Gaussian(k) => k.value(t),
            TimeKernel::Uniform { half_width } => {
                let s = t.abs();
                if s < *half_width {
                    0.5 / half_width
                } else if s == *half_width {
                    0.25 / half_width
                } else {
                    0.0
                }
            }
            TimeKernel::None => {
                if t == 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// f'(t), analytic (0 almost everywhere for `Uniform` and `None`; the jumps of the
    /// truncated kernels at their ends are not included).
    #[inline]
    pub fn derivative(&self, t: f64) -> f64 {
        match self {
            TimeKernel::JohnsonSb(k) => k.derivative(t),
            TimeKernel::Gaussian(k) => k.derivative(t),
            TimeKernel::Uniform { .. } | TimeKernel::None => 0.0,
        }
    }

    /// Support half-width (L, 3w, h; 0 for `None`).
    #[inline]
    pub fn half_width(&self) -> f64 {
        match self {
            TimeKernel::JohnsonSb(k) => k.l(),
            TimeKernel::Gaussian(k) => k.half_width(),
            TimeKernel::Uniform { half_width } => *half_width,
            TimeKernel::None => 0.0,
        }
    }

    /// Exact standard deviation √⟨t²⟩: S_B L√(4σ/(c(σ)√(2π))) (1.66621076 for L = 4, σ = 1),
    /// truncated Gaussian 0.986578 w, uniform h/√3, `None` 0.
    pub fn std_dev(&self) -> f64 {
        match self {
            TimeKernel::JohnsonSb(k) => k.std_dev(),
            TimeKernel::Gaussian(k) => k.std_dev(),
            TimeKernel::Uniform { half_width } => half_width / 3f64.sqrt(),
            TimeKernel::None => 0.0,
        }
    }

    /// Human-readable description, e.g. `johnson-sb L=4 sigma=1`.
    pub fn describe(&self) -> String {
        match self {
            TimeKernel::JohnsonSb(k) => k.describe(),
            TimeKernel::Gaussian(k) => k.describe(),
            TimeKernel::Uniform { half_width } => format!("uniform half_width={half_width}"),
            TimeKernel::None => "none (single frame)".to_string(),
        }
    }
}

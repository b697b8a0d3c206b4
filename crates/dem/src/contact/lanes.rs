//! The vectorised lane loop of the contact law and its run-time AVX2/scalar dispatch.
//!
//! Each kind of contact implements [`LaneLaw`] for its batch: the law on every lane as one
//! branch-free loop, and the Coulomb cap on the lanes that need it. [`compute`] runs the law
//! 4-wide with AVX2 when the CPU has it, otherwise with the baseline instructions; the two
//! instances perform the same IEEE operations lane by lane (no fused multiply-add), so results
//! do not depend on the CPU. The law is `#[inline(always)]` and [`compute`] generic, so each
//! kind's loop is compiled into each instance with nothing called per lane.

use grainfield_core::Real;

use super::{LawConstants, StepConstants};

/// The options every kind of contact passes to the law.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LawOptions {
    /// Clamp the normal force at ≥ 0.
    pub clamp: bool,
    /// Apply the Coulomb cap.
    pub cap: bool,
    /// Δt of the history increment.
    pub dt: Real,
}

impl LawOptions {
    /// The options of this force evaluation.
    pub fn new(s: &StepConstants) -> Self {
        LawOptions {
            clamp: s.clamp,
            cap: s.cap,
            dt: s.hist_dt,
        }
    }
}

/// The contact law over the lanes of a batch.
pub(crate) trait LaneLaw {
    /// The law's options (copied into the loop).
    type Options: Copy;

    /// The law without the Coulomb cap on every lane. With `UNIFORM` every lane uses the
    /// constants `uniform` (one material), otherwise its own.
    fn law<const UNIFORM: bool>(&mut self, uniform: &LawConstants, o: Self::Options);

    /// The Coulomb cap on the lanes whose sticking force exceeds it, after [`Self::law`].
    fn cap(&mut self, o: Self::Options);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn law_avx2<B: LaneLaw, const UNIFORM: bool>(b: &mut B, uniform: &LawConstants, o: B::Options) {
    b.law::<UNIFORM>(uniform, o)
}

/// Runs the law on every lane of `b` (the constants `uniform` when given, else per lane), then
/// the Coulomb cap where needed.
#[inline]
pub(crate) fn compute<B: LaneLaw>(b: &mut B, uniform: Option<&LawConstants>, o: B::Options) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2 (checked just above).
        unsafe {
            match uniform {
                Some(c) => law_avx2::<B, true>(b, c, o),
                None => law_avx2::<B, false>(b, &LawConstants::default(), o),
            }
        }
        b.cap(o);
        return;
    }
    match uniform {
        Some(c) => b.law::<true>(c, o),
        None => b.law::<false>(&LawConstants::default(), o),
    }
    b.cap(o);
}

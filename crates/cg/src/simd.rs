//! Which vector instructions the batched kernel weights may use (`kernel/gaussian_batch.rs`,
//! `averager/candidates.rs`), detected once at run time.
//!
//! Every vector path performs the scalar code's IEEE 754 operations lane by lane (or, for the
//! candidate filter, the same test), so the choice changes the speed and never a result; the
//! tests run every path the machine has against the scalar one.

/// An instruction set for the batched loops, best first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// AVX-512 F + VL: eight lanes, masked loads and compressing stores.
    #[cfg(target_arch = "x86_64")]
    Avx512,
    /// AVX2: four lanes.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// One lane, plain Rust.
    Scalar,
}

impl Isa {
    /// The best set this CPU has (detected once; `std` caches the answer).
    #[inline]
    pub(crate) fn best() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Scalar
    }

    /// Every set this CPU can run, best first (for the tests).
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Isa> {
        let mut v = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            if Isa::best() == Isa::Avx512 {
                v.push(Isa::Avx512);
            }
            if std::is_x86_feature_detected!("avx2") {
                v.push(Isa::Avx2);
            }
        }
        v.push(Isa::Scalar);
        v
    }
}

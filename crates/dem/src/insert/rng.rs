//! A small, seeded, reproducible random number generator (xoshiro256**, seeded by SplitMix64).
//!
//! The same seed gives the same stream on every platform; nothing here reads the clock or the
//! operating system.

/// xoshiro256** (Blackman & Vigna 2018).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator seeded from `seed` through SplitMix64.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// A standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the stream is reproducible and roughly uniform.
    #[test]
    fn reproducible_and_uniform() {
        let a: Vec<u64> = {
            let mut r = Rng::new(7);
            (0..5).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = Rng::new(7);
            (0..5).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        let mut r = Rng::new(1);
        let mean = (0..100_000).map(|_| r.uniform()).sum::<f64>() / 1e5;
        assert!((mean - 0.5).abs() < 0.01);
    }

    /// Proves: the generator is xoshiro256** seeded by SplitMix64 as published. SplitMix64 from
    /// 1477776061723855037 gives 1985237415132408290, 2979275885539914483, … (Vigna's
    /// `splitmix64.c`, the vector rand_xoshiro's tests record); xoshiro256** from the state
    /// [1, 2, 3, 4] gives 11520, 0, 1509978240, … (Blackman & Vigna's `xoshiro256starstar.c`,
    /// likewise). The first output, rotl(2·5, 7)·9 = 11520, can be checked by hand.
    #[test]
    fn matches_the_published_reference_outputs() {
        let seeded = [
            1985237415132408290,
            2979275885539914483,
            13511426838097143398,
            8488337342461049707,
        ];
        assert_eq!(Rng::new(1477776061723855037).s, seeded);
        let mut r = Rng { s: [1, 2, 3, 4] };
        let expected: [u64; 10] = [
            11520,
            0,
            1509978240,
            1215971899390074240,
            1216172134540287360,
            607988272756665600,
            16172922978634559625,
            8476171486693032832,
            10595114339597558777,
            2904607092377533576,
        ];
        for want in expected {
            assert_eq!(r.next_u64(), want);
        }
    }

    /// Proves: the stream the DEM's insertion draws from is pinned (insertion positions are
    /// part of the results). The values are what the algorithm gives for seed 0, as the first
    /// word of the seeded state (SplitMix64's first output from 0, 0xe220a8397b1dcdaf) is;
    /// a change here changes every inserted packing.
    #[test]
    fn seed_0_stream_is_pinned() {
        assert_eq!(Rng::new(0).s[0], 0xe220_a839_7b1d_cdaf);
        let mut r = Rng::new(0);
        let words: Vec<u64> = (0..6).map(|_| r.next_u64()).collect();
        assert_eq!(
            words,
            [
                11091344671253066420,
                13793997310169335082,
                1900383378846508768,
                7684712102626143532,
                13521403990117723737,
                18442103541295991498,
            ]
        );
        let mut r = Rng::new(0);
        let uniform = [r.uniform(), r.uniform(), r.uniform()].map(f64::to_bits);
        assert_eq!(
            uniform,
            [0x3fe3_3d8b_e6d9_6ebe, 0x3fe7_edc3_ef09_2ac8, 0x3fba_5f84_9d49_33e0]
        );
        let normal = [r.normal(), r.normal()].map(f64::to_bits);
        assert_eq!(normal, [0xbfbc_56b0_e7b9_e2e6, 0xc00c_c1ce_4477_231c]);
    }
}

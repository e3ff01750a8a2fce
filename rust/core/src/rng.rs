//! The seeded pseudo-random generator of measurement noise, gusts, slowly varying current and
//! wave phases: xoshiro256** from `rand_xoshiro`, standard normals by `rand_distr`'s ziggurat.
//!
//! - xoshiro256** (Blackman, Vigna, "Scrambled linear pseudorandom number generators", ACM TOMS
//!   47(4), 2021): period 2^256 - 1, passes BigCrush. Its 256-bit state is four splitmix64
//!   outputs of the `u64` seed (Steele, Lea, Flood, OOPSLA 2014), as the xoshiro authors
//!   recommend and as `SeedableRng::seed_from_u64` does.
//! - Uniform doubles in [0, 1) from the top 53 bits of a draw.
//! - Standard normals by the ziggurat method (Marsaglia, Tsang 2000; `rand_distr::StandardNormal`,
//!   Doornik's variant).
//!
//! Each random source of a run (noise, wind gusts, current, wave phases) draws from its own
//! [`Rng::stream`] of the run's seed, so switching one source on or off leaves the others'
//! sequences unchanged, and a seed reproduces a run bit for bit.
//!
//! Why the crates (BENCHMARKS.md, "RNG"; `cargo bench -p usvcore-core --bench replacements`):
//! this file held a hand-written xoshiro256** with a Box-Muller normal. Timed against that code
//! in the same run, the ziggurat normal takes 0.18x Box-Muller's time (no logarithm, square
//! root, sine and cosine per pair) and the uniform draws the same time: the same generator,
//! seeded the same way, so the uniform sequences (wave phases and frequencies) are unchanged and
//! the normal ones (noise, gusts, current) changed once.

use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::{SplitMix64, Xoshiro256StarStar};

/// Which random source a stream feeds (its id separates the streams of one seed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    MeasurementNoise = 1,
    WindGust = 2,
    Current = 3,
    WavePhases = 4,
}

/// xoshiro256** with uniform and normal draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    inner: Xoshiro256StarStar,
}

impl Rng {
    /// A generator whose state is four splitmix64 outputs from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            inner: Xoshiro256StarStar::seed_from_u64(seed),
        }
    }

    /// The stream of `seed` for one random source: the generator of the first splitmix64
    /// output of `seed ^ (id * 0xD1B54A32D192ED03)`.
    pub fn stream(seed: u64, stream: Stream) -> Self {
        let mixed = seed ^ (stream as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        Self::new(SplitMix64::seed_from_u64(mixed).next_u64())
    }

    /// Next 64 random bits (xoshiro256**).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in [0, 1), 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal (ziggurat).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// splitmix64 written out from Vigna's `splitmix64.c`.
    fn splitmix64(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn from_state(s: [u64; 4]) -> Xoshiro256StarStar {
        let mut bytes = [0u8; 32];
        for (chunk, word) in bytes.chunks_exact_mut(8).zip(s) {
            chunk.copy_from_slice(&word.to_le_bytes());
        }
        Xoshiro256StarStar::from_seed(bytes)
    }

    #[test]
    fn splitmix64_reference_values() {
        // First outputs of Vigna's splitmix64.c from state 0 (the published test vector), from
        // the transcription and from the crate's generator.
        let mut s = 0u64;
        let mut lib = SplitMix64::seed_from_u64(0);
        for expect in [
            0xE220_A839_7B1D_CDAF,
            0x6E78_9E6A_A1B9_65F4,
            0x06C4_5D18_8009_454F,
        ] {
            assert_eq!(splitmix64(&mut s), expect);
            assert_eq!(lib.next_u64(), expect);
        }
    }

    #[test]
    fn xoshiro_matches_the_recurrence_written_out() {
        // A literal transcription of xoshiro256starstar.c on a known state.
        let mut rng = from_state([1, 2, 3, 4]);
        let mut s = [1u64, 2, 3, 4];
        for _ in 0..100 {
            let expect = (s[1].wrapping_mul(5)).rotate_left(7).wrapping_mul(9);
            let t = s[1] << 17;
            s[2] ^= s[0];
            s[3] ^= s[1];
            s[1] ^= s[2];
            s[0] ^= s[3];
            s[2] ^= t;
            s[3] = s[3].rotate_left(45);
            assert_eq!(rng.next_u64(), expect);
        }
        // The first output from state [1, 2, 3, 4] is 11520 (= rotl(10, 7) * 9).
        assert_eq!(from_state([1, 2, 3, 4]).next_u64(), 11520);
    }

    #[test]
    fn seeding_is_four_splitmix64_outputs() {
        // The state the earlier hand-written generator had: so the uniform sequences (wave
        // phases) are those of earlier versions, bit for bit.
        for seed in [0u64, 7, 42, u64::MAX] {
            let mut sm = seed;
            let state = [0; 4].map(|_: u64| splitmix64(&mut sm));
            let mut a = from_state(state);
            let mut b = Rng::new(seed);
            for _ in 0..16 {
                assert_eq!(a.next_u64(), b.next_u64());
            }
        }
        // A stream is the generator of one splitmix64 output of the mixed seed.
        let mut sm = 9 ^ 4u64.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let mut a = Rng::new(splitmix64(&mut sm));
        let mut b = Rng::stream(9, Stream::WavePhases);
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn uniform_is_the_top_53_bits() {
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        for _ in 0..1000 {
            let u = a.uniform();
            assert!((0.0..1.0).contains(&u));
            assert_eq!(u, (b.next_u64() >> 11) as f64 / 9_007_199_254_740_992.0);
        }
    }

    #[test]
    fn normal_moments() {
        let mut rng = Rng::new(42);
        let n = 400_000;
        let (mut m1, mut m2, mut m4) = (0.0, 0.0, 0.0);
        let mut beyond_3 = 0u32;
        for _ in 0..n {
            let z = rng.normal();
            m1 += z;
            m2 += z * z;
            m4 += z * z * z * z;
            beyond_3 += u32::from(z.abs() > 3.0);
        }
        let nf = f64::from(n);
        let (mean, var, kurt) = (m1 / nf, m2 / nf, m4 / nf);
        // Standard errors: mean 1/sqrt(n) = 0.0016, var sqrt(2/n) = 0.0022, m4 sqrt(96/n) = 0.015.
        assert!(mean.abs() < 0.008, "mean {mean}");
        assert!((var - 1.0).abs() < 0.011, "var {var}");
        assert!((kurt - 3.0).abs() < 0.08, "m4 {kurt}");
        // P(|z| > 3) = 0.0026998: 1080 expected, standard deviation 33 (the ziggurat's tail).
        assert!((f64::from(beyond_3) - 1079.9).abs() < 165.0, "{beyond_3}");
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let draw = |seed, stream| {
            let mut r = Rng::stream(seed, stream);
            (0..4).map(|_| r.next_u64()).collect::<Vec<u64>>()
        };
        assert_eq!(draw(7, Stream::WindGust), draw(7, Stream::WindGust));
        assert_ne!(draw(7, Stream::WindGust), draw(7, Stream::MeasurementNoise));
        assert_ne!(draw(7, Stream::WindGust), draw(8, Stream::WindGust));
    }
}

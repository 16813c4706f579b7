//! The project's one seeded random-number generator, for simulated sensor noise in tests,
//! examples, benchmarks and the demo: SplitMix64 (G. L. Steele, D. Lea, C. H. Flood, *Fast
//! splittable pseudorandom number generators*, OOPSLA 2014; the constants are the paper's
//! `GOLDEN_GAMMA` and the `mix64` variant 13 of D. Stafford's finalizers). Deterministic for a
//! seed on every platform, `no_std`, not cryptographic.
//!
//! ```
//! use attitude::sim::rng::SplitMix64;
//! let (mut a, mut b) = (SplitMix64::new(7), SplitMix64::new(7));
//! assert_eq!(a.next_u64(), b.next_u64());
//! let u = a.uniform();
//! assert!(u > 0.0 && u <= 1.0);
//! ```

use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// SplitMix64: a 64-bit state advanced by the golden-ratio increment and mixed on output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator seeded with `seed` (every seed, 0 included, gives a full-period sequence).
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `(0, 1]` (53 random bits; never 0, so `ln` of it is finite).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[−1, 1)` (53 random bits).
    pub fn uniform_pm1(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 52) as f64) - 1.0
    }

    /// Standard normal, by the Box–Muller transform (G. E. P. Box, M. E. Muller, *A note on
    /// the generation of random normal deviates*, Ann. Math. Statist. 29, 1958):
    /// `√(−2 ln u₁)·cos(2π u₂)` (one value per call; the sine branch is not kept).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        ComplexField::sqrt(-2.0 * ComplexField::ln(u1))
            * ComplexField::cos(core::f64::consts::TAU * u2)
    }

    /// Three independent normals times `sigma`.
    pub fn normal3(&mut self, sigma: f64) -> Vec3<f64> {
        Vec3::new(self.normal(), self.normal(), self.normal()) * sigma
    }

    /// Uniform in `[0, 1)` (53 random bits; 0 included).
    pub fn uniform_01(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal in the scalar type `T` (the fault scenarios' draw, [`super::faults`]):
    /// Box–Muller as [`Self::normal`], with `u₁ = 1 − u ∈ (0, 1]`, `u₂ ∈ [0, 1)` from
    /// [`Self::uniform_01`] and the transform evaluated in `T`. Its bits differ from
    /// [`Self::normal`]'s; the scenarios keep it so that their rows (and the margins of their
    /// targets) stay what they were measured with.
    pub fn normal_in<T: Real>(&mut self) -> T {
        let u1 = T::lit(1.0 - self.uniform_01());
        let u2 = T::lit(self.uniform_01());
        (T::lit(-2.0) * u1.ln()).sqrt() * (T::two_pi() * u2).cos()
    }

    /// Three independent [`Self::normal_in`] draws times `sigma`.
    pub fn normal3_in<T: Real>(&mut self, sigma: f64) -> Vec3<T> {
        let s = T::lit(sigma);
        Vec3::new(
            self.normal_in::<T>() * s,
            self.normal_in::<T>() * s,
            self.normal_in::<T>() * s,
        )
    }

    /// Three independent `[−1, 1)` uniforms times `scale`.
    pub fn uniform3(&mut self, scale: f64) -> Vec3<f64> {
        Vec3::new(self.uniform_pm1(), self.uniform_pm1(), self.uniform_pm1()) * scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first outputs for seed 0 from the reference C code (Vigna's splitmix64.c).
    #[test]
    fn matches_the_reference_sequence() {
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    /// Moments of 10⁵ samples within 5 standard errors of the distributions' values.
    #[test]
    fn moments() {
        let mut r = SplitMix64::new(42);
        let n = 100_000;
        let (mut s1, mut s2, mut u1) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let x = r.normal();
            s1 += x;
            s2 += x * x;
            u1 += r.uniform_pm1();
        }
        let nf = n as f64;
        assert!((s1 / nf).abs() < 5.0 / nf.sqrt());
        assert!((s2 / nf - 1.0).abs() < 5.0 * 2f64.sqrt() / nf.sqrt());
        assert!((u1 / nf).abs() < 5.0 / (3.0 * nf).sqrt());
    }
}

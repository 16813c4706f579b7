//! The scalar type: `f32` for firmware, `f64` for analysis.

use nalgebra::RealField;

use crate::{Quat, Vec3};

/// A floating-point scalar the core computes in (`f32` or `f64`).
///
/// Float functions (`sin`, `sqrt`, …) come from [`RealField`]: from `std` when the `std` feature is
/// on, from `libm` otherwise, so the same code runs on a microcontroller.
pub trait Real: RealField + Copy + Default + core::fmt::Debug {
    /// Converts a literal `f64` constant to this type (rounding to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Converts to `f64` (exact for both `f32` and `f64`).
    fn to_f64(self) -> f64;
    /// Converts a count, rounding to nearest: the same value as `lit(n as f64)` (`n as f64` is
    /// exact), in one conversion, so an `f32` build converts no `f64` at run time.
    fn lit_u32(n: u32) -> Self {
        Self::lit(n as f64)
    }
    /// The square root, correctly rounded (IEEE 754), so the same bits as `RealField::sqrt`
    /// on every machine: on a hard-float ARM core without `std` (Cortex-M4F:
    /// `thumbv7em-none-eabihf`) the FPU's `vsqrt.f32` instead of `libm`'s software routine;
    /// elsewhere `RealField::sqrt` (`std`'s, which uses the FPU, or `libm`'s).
    fn sqrt_ieee(self) -> Self {
        nalgebra::ComplexField::sqrt(self)
    }
    /// `(sin x, cos x)` for angles known to be small (a wrapped heading, `|x| ≤ π`): for `f32`
    /// a quadrant reduction by `π/2` in three parts (Cody & Waite, *Software Manual for the
    /// Elementary Functions*, 1980, Ch. 8) and Taylor polynomials on `|r| ≤ π/4` (truncation
    /// below 2·10⁻⁹), in `f32` arithmetic only, so a Cortex-M4F runs neither `libm`'s
    /// large-argument reduction nor its `f64` kernels in software; within 2 ulp of the exact
    /// values (absolute error below 10⁻⁹ near the zeros at `±π/2`, `±π`). Outside `|x| ≤ 4` (and
    /// for NaN) it is `RealField::sin_cos`, as it is for `f64`.
    fn sin_cos_small(self) -> (Self, Self) {
        nalgebra::ComplexField::sin_cos(self)
    }
    /// Machine epsilon of this type.
    fn eps() -> Self;
    /// `true` when the value is neither NaN nor infinite.
    fn is_finite_val(self) -> bool;
}

impl Real for f32 {
    #[inline]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn lit_u32(n: u32) -> Self {
        n as f32
    }
    #[inline]
    fn sqrt_ieee(self) -> Self {
        sqrt_f32(self)
    }
    #[inline]
    fn sin_cos_small(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
    #[inline]
    fn eps() -> Self {
        f32::EPSILON
    }
    #[inline]
    fn is_finite_val(self) -> bool {
        self.is_finite()
    }
}

impl Real for f64 {
    #[inline]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn eps() -> Self {
        f64::EPSILON
    }
    #[inline]
    fn is_finite_val(self) -> bool {
        self.is_finite()
    }
}

/// `vsqrt.f32` on hard-float ARM without `std`. The register operands go through core
/// registers: the `sreg` class needs the `vfp2` target feature, which the single-precision FPU
/// of a Cortex-M4F (`fpv4-sp-d16`) does not enable in Rust, so `s0` is saved and restored
/// around the instruction instead of being named as an operand. Every hard-float ARM target
/// (`eabihf`) has an FPU with `vsqrt.f32`.
/// The crate's one `unsafe` block (the crate denies `unsafe_code`; stable Rust 1.81 has no safe
/// way to reach the FPU's square root without `std`).
#[cfg(all(target_arch = "arm", target_abi = "eabihf", not(feature = "std")))]
#[inline]
#[allow(unsafe_code)]
fn sqrt_f32(x: f32) -> f32 {
    let r: f32;
    // SAFETY: the instructions read `x`, write `r`, and leave every other register and memory
    // as they were (`s0` is pushed and popped; the stack is used only between them).
    unsafe {
        core::arch::asm!(
            "vpush {{s0}}",
            "vmov s0, {x}",
            "vsqrt.f32 s0, s0",
            "vmov {r}, s0",
            "vpop {{s0}}",
            x = in(reg) x,
            r = lateout(reg) r,
            options(pure, nomem, preserves_flags)
        );
    }
    r
}

#[cfg(not(all(target_arch = "arm", target_abi = "eabihf", not(feature = "std"))))]
#[inline]
fn sqrt_f32(x: f32) -> f32 {
    nalgebra::ComplexField::sqrt(x)
}

/// `‖v‖` as nalgebra's `norm` forms it, `√(v·v)`, with [`Real::sqrt_ieee`] (the same bits).
#[inline]
pub fn norm<T: Real>(v: &Vec3<T>) -> T {
    v.norm_squared().sqrt_ieee()
}

/// `q/‖q‖` as nalgebra's `Unit::new_normalize` forms it (the norm of the four coordinates, then
/// each divided by it), with [`Real::sqrt_ieee`] (the same bits).
#[inline]
pub fn normalize_quat<T: Real>(q: nalgebra::Quaternion<T>) -> Quat<T> {
    let n = q.coords.norm_squared().sqrt_ieee();
    Quat::new_unchecked(nalgebra::Quaternion::from(q.coords / n))
}

/// [`Real::sin_cos_small`] for `f32`.
fn sin_cos_f32(x: f32) -> (f32, f32) {
    if x.is_nan() || x.abs() > 4.0 {
        return nalgebra::ComplexField::sin_cos(x);
    }
    // π/2 = P1 + P2 + P3: P1 has 8 significant bits, so k·P1 and x − k·P1 are exact (|k| ≤ 3).
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.838_268e-4;
    const P3: f32 = 2.563_283e-12;
    let y = x * core::f32::consts::FRAC_2_PI;
    let k = (if y < 0.0 { y - 0.5 } else { y + 0.5 }) as i32; // round half away from zero
    let kf = k as f32;
    let r = ((x - kf * P1) - kf * P2) - kf * P3;
    let r2 = r * r;
    // sin r = r − r³/3! + r⁵/5! − r⁷/7! + r⁹/9!, cos r = 1 − r²/2! + … + r¹⁰/10! (Horner).
    let s = r + r
        * r2
        * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0))));
    let c = 1.0 - r2 * 0.5
        + r2 * r2
            * (1.0 / 24.0
                + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 + r2 * (-1.0 / 3_628_800.0))));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::Real;

    /// `sin_cos_small` in `f32` against `f64`'s `sin`/`cos` on a fine grid of `[−4, 4]` and at
    /// the quadrant boundaries: within 2 ulp of the exact value, or 10⁻⁹ absolute.
    #[test]
    fn sin_cos_small_f32_within_2_ulp() {
        let ulp = |v: f64| {
            let f = (v as f32).abs();
            (f32::from_bits(f.to_bits() + 1) - f) as f64
        };
        let mut xs: Vec<f32> = (0..=400_000)
            .map(|i| -4.0 + 8.0 * i as f32 / 400_000.0)
            .collect();
        for k in -2..=2 {
            let b = (k as f64 * core::f64::consts::FRAC_PI_4 * 2.0) as f32;
            let mut v = b;
            for _ in 0..50 {
                xs.push(v);
                xs.push(-v);
                v = f32::from_bits(v.to_bits() + 1);
            }
        }
        xs.extend([
            0.0,
            -0.0,
            core::f32::consts::PI,
            -core::f32::consts::PI,
            4.0,
            -4.0,
        ]);
        for &x in &xs {
            let (s, c) = x.sin_cos_small();
            for (got, exact) in [(s, (x as f64).sin()), (c, (x as f64).cos())] {
                let err = (got as f64 - exact).abs();
                let tol = (2.0 * ulp(exact)).max(1e-9);
                assert!(err <= tol, "x = {x:e}: {got:e} vs {exact:e}");
            }
        }
        assert_eq!(0.0f32.sin_cos_small(), (0.0, 1.0));
        let (s, c) = f32::NAN.sin_cos_small();
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = 10.0f32.sin_cos_small();
        assert_eq!((s, c), nalgebra::ComplexField::sin_cos(10.0f32));
    }
}

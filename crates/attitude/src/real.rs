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

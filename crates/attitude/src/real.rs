//! The scalar type: `f32` for firmware, `f64` for analysis.

use nalgebra::RealField;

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

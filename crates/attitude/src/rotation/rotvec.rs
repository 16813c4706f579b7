//! Rotation vectors `φ = θ·n̂` (the exponential and logarithm of SO(3)) and axis-angle pairs.
//!
//! ```text
//! exp(φ) = [cos(θ/2), sin(θ/2)·φ/θ],   θ = |φ|
//! ```
//! with the series `sin(θ/2)/θ = ½ − θ²/48 + θ⁴/3840` below θ = 1e-2 (f64 and f32 accurate),
//! as in Solà, Deray, Atchuthan, *A micro Lie theory for state estimation in robotics*,
//! arXiv:1812.01537, eq. (101) and the small-angle remark after it.

use crate::{Quat, Real, Vec3};
use nalgebra::{Quaternion, Unit};

/// `q = exp(φ)`: the rotation by `|φ|` radians about `φ/|φ|`. Exact for every `φ`, including 0.
///
/// ```
/// use attitude::{Vec3, rotation::{quat_from_rotvec, rotvec_from_quat}};
/// let phi = Vec3::new(0.3_f64, -0.2, 1.1);
/// assert!((rotvec_from_quat(&quat_from_rotvec(&phi)) - phi).norm() < 1e-15);
/// assert_eq!(quat_from_rotvec(&Vec3::<f64>::zeros()).w, 1.0);
/// ```
pub fn quat_from_rotvec<T: Real>(phi: &Vec3<T>) -> Quat<T> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt_ieee();
    let half = T::lit(0.5);
    let (c, k) = if theta < T::lit(1e-2) {
        // cos(θ/2) and sin(θ/2)/θ by their Taylor series (error < θ⁶/3e5).
        (
            T::one() - theta2 / T::lit(8.0) + theta2 * theta2 / T::lit(384.0),
            half - theta2 / T::lit(48.0) + theta2 * theta2 / T::lit(3840.0),
        )
    } else {
        let (s, c) = (theta * half).sin_cos();
        (c, s / theta)
    };
    // Normalize away the last rounding so the result is unit to machine precision.
    crate::real::normalize_quat(Quaternion::new(c, phi.x * k, phi.y * k, phi.z * k))
}

/// `φ = log(q)`, the rotation vector of `q`, with `|φ| ∈ [0, π]` (the sign of `q` is irrelevant).
///
/// ```text
/// φ = 2·atan2(|v|, w)/|v| · v     (q canonicalized to w ≥ 0; series 2/w·(1 − |v|²/(3w²)) for small |v|)
/// ```
pub fn rotvec_from_quat<T: Real>(q: &Quat<T>) -> Vec3<T> {
    let q = super::canonical(q);
    let v = Vec3::new(q.i, q.j, q.k);
    let n2 = v.norm_squared();
    let n = n2.sqrt();
    let two = T::lit(2.0);
    let k = if n < T::lit(1e-4) {
        // atan2(n, w)/n = (1/w)(1 − n²/(3w²) + …), w ≈ 1 here.
        two / q.w * (T::one() - n2 / (T::lit(3.0) * q.w * q.w))
    } else {
        two * n.atan2(q.w) / n
    };
    v * k
}

/// The rotation by `angle_rad` about the axis `axis` (normalized here).
/// Returns identity for a zero axis.
pub fn quat_from_axis_angle<T: Real>(axis: &Vec3<T>, angle_rad: T) -> Quat<T> {
    match Unit::try_new(*axis, T::zero()) {
        Some(a) => quat_from_rotvec(&(a.into_inner() * angle_rad)),
        None => Quat::identity(),
    }
}

/// `(unit axis, angle in [0, π])` of `q`; the axis is `x̂` for the identity (any axis would do).
pub fn axis_angle_from_quat<T: Real>(q: &Quat<T>) -> (Vec3<T>, T) {
    let phi = rotvec_from_quat(q);
    let angle = phi.norm();
    if angle > T::zero() {
        (phi / angle, angle)
    } else {
        (Vec3::x(), T::zero())
    }
}

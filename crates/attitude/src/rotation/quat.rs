//! Unit quaternions: construction from `w, x, y, z`, the error angle, gravity in the body frame.
//!
//! The attitude `q_nav_body` maps body vectors into the navigation frame,
//! `v_nav = q ⊗ v_body ⊗ q*` (Hamilton product). nalgebra stores quaternions as `x, y, z, w`:
//! go through [`quat_from_wxyz`] and [`quat_to_wxyz`], never through the storage.

use crate::{Quat, Real, Vec3};
use nalgebra::Quaternion;

/// Builds a unit quaternion from `[w, x, y, z]`, normalizing it.
///
/// The input must be finite and not near zero; use [`try_quat_from_wxyz`] for untrusted input.
///
/// ```
/// use attitude::rotation::{quat_from_wxyz, quat_to_wxyz};
/// let q = quat_from_wxyz([2.0_f64, 0.0, 0.0, 0.0]);
/// assert_eq!(quat_to_wxyz(&q), [1.0, 0.0, 0.0, 0.0]);
/// ```
pub fn quat_from_wxyz<T: Real>(wxyz: [T; 4]) -> Quat<T> {
    Quat::new_normalize(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// Like [`quat_from_wxyz`], but `None` when a component is not finite or the norm is below
/// `1e-6` (so a garbage row can never become a rotation). Components so large that the norm
/// overflows are divided by the largest first (they normalized to the zero quaternion: found
/// by the `mcap_reader` fuzz target, an `Imu.orientation` of 1e300); any other input gives the
/// same bits as before.
///
/// ```
/// use attitude::rotation::try_quat_from_wxyz;
/// assert!(try_quat_from_wxyz([0.0_f64, 0.0, 0.0, 0.0]).is_none());
/// assert!(try_quat_from_wxyz([f64::NAN, 0.0, 0.0, 1.0]).is_none());
/// assert!(try_quat_from_wxyz([0.0_f64, 0.0, 0.0, 3.0]).is_some());
/// let q = try_quat_from_wxyz([1e300_f64, 0.0, 0.0, 1e300]).unwrap();
/// assert!((q.w - 0.5_f64.sqrt()).abs() < 1e-15 && (q.k - 0.5_f64.sqrt()).abs() < 1e-15);
/// ```
pub fn try_quat_from_wxyz<T: Real>(wxyz: [T; 4]) -> Option<Quat<T>> {
    if !wxyz.iter().all(|c| c.is_finite_val()) {
        return None;
    }
    let mut q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    if !q.norm().is_finite_val() {
        let largest = wxyz.iter().fold(T::zero(), |m, c| m.max(c.abs()));
        q /= largest;
    }
    Quat::try_new(q, T::lit(1e-6))
}

/// Returns `[w, x, y, z]`.
pub fn quat_to_wxyz<T: Real>(q: &Quat<T>) -> [T; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The representative of `±q` with `w ≥ 0` (the same attitude).
pub fn canonical<T: Real>(q: &Quat<T>) -> Quat<T> {
    if q.w < T::zero() {
        Quat::new_unchecked(-q.into_inner())
    } else {
        *q
    }
}

/// The angle of the rotation between two attitudes, in radians, in `[0, π]`:
/// `2·acos(|⟨q1, q2⟩|)`, computed as `2·atan2(|vec(q1* ⊗ q2)|, |scalar(q1* ⊗ q2)|)`, which is the
/// same quantity but accurate for small angles. `q` and `−q` give 0.
///
/// ```
/// use attitude::rotation::{error_angle, quat_from_wxyz};
/// let a = quat_from_wxyz([1.0_f64, 0.0, 0.0, 0.0]);
/// let b = quat_from_wxyz([-1.0_f64, 0.0, 0.0, 0.0]);
/// assert_eq!(error_angle(&a, &b), 0.0);
/// ```
pub fn error_angle<T: Real>(q1: &Quat<T>, q2: &Quat<T>) -> T {
    let d = q1.inverse() * q2;
    let v = Vec3::new(d.i, d.j, d.k).norm();
    T::lit(2.0) * v.atan2(d.w.abs())
}

/// The navigation frame's up axis (`ẑ`) seen in the body frame: `q* ⊗ ẑ ⊗ q`, the third row of
/// `C_nav_body`:
///
/// ```text
/// up_body = ( 2(xz − wy),  2(yz + wx),  w² − x² − y² + z² )
/// ```
///
/// This is the tutorial's `vector_gravity`: the direction an ideal accelerometer at rest points to
/// (specific force is up). The tutorial's derivation text takes the third *column* instead; the third
/// row is the right one for a body-to-nav quaternion (CONVENTIONS.md, slip 3).
///
/// ```
/// use attitude::rotation::{up_in_body, quat_from_wxyz};
/// // Rolled 90° about x: the body y axis points up.
/// let h = core::f64::consts::FRAC_1_SQRT_2;
/// let up = up_in_body(&quat_from_wxyz([h, h, 0.0, 0.0]));
/// assert!((up - attitude::Vec3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
/// ```
pub fn up_in_body<T: Real>(q_nav_body: &Quat<T>) -> Vec3<T> {
    let (w, x, y, z) = (q_nav_body.w, q_nav_body.i, q_nav_body.j, q_nav_body.k);
    let two = T::lit(2.0);
    Vec3::new(
        two * (x * z - w * y),
        two * (y * z + w * x),
        w * w - x * x - y * y + z * z,
    )
}

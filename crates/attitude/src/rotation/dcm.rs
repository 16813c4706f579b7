//! Direction cosine matrices `C_nav_body` (`v_nav = C·v_body`).

use crate::{Mat3, Quat, Real};
use nalgebra::Rotation3;

/// `C_nav_body` from `q_nav_body`:
///
/// ```text
/// ⎡ w²+x²−y²−z²   2(xy − wz)    2(xz + wy)  ⎤
/// ⎢ 2(xy + wz)    w²−x²+y²−z²   2(yz − wx)  ⎥
/// ⎣ 2(xz − wy)    2(yz + wx)    w²−x²−y²+z² ⎦
/// ```
/// (the tutorial's `M_q`; Kuipers, *Quaternions and Rotation Sequences*, 1999, eq. 7.8).
pub fn dcm_from_quat<T: Real>(q_nav_body: &Quat<T>) -> Mat3<T> {
    q_nav_body.to_rotation_matrix().into_inner()
}

/// `q_nav_body` from an orthonormal `C_nav_body` (Shepperd's method as implemented by nalgebra,
/// stable for every rotation). The result has `w ≥ 0`.
///
/// The matrix must be orthonormal to rounding; orthonormalize first
/// ([`crate::kinematics::dcm_ode::orthonormalize`]) if it came out of an integration.
pub fn quat_from_dcm<T: Real>(c_nav_body: &Mat3<T>) -> Quat<T> {
    let q = Quat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*c_nav_body));
    super::canonical(&q)
}

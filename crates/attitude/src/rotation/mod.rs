//! Rotation representations and exact conversions between them.
//!
//! | representation | type | module |
//! |---|---|---|
//! | unit quaternion `q_nav_body` | [`Quat`](crate::Quat) | [`quat`] |
//! | direction cosine matrix `C_nav_body` | [`Mat3`](crate::Mat3) | [`dcm`] |
//! | ZYX Euler angles | [`EulerZyx`] | [`euler`] |
//! | rotation vector `φ = θ·n̂` (and axis-angle) | [`Vec3`](crate::Vec3) | [`rotvec`] |
//! | ENU / NED navigation frames, FLU / FRD body axes | [`NavFrame`] | [`frames`] |
//! | a sensor's mounting in the body: the 24 right-angle alignments by name, roll/pitch/yaw | [`Mounting`], [`AxisAlignment`] | [`mounting`] |
//!
//! All conversions round-trip (property tests in `tests/rotation_props.rs`).

pub mod dcm;
pub mod euler;
pub mod frames;
pub mod mounting;
pub mod quat;
pub mod rotvec;
pub mod skew;

pub use dcm::{dcm_from_quat, quat_from_dcm};
pub use euler::EulerZyx;
pub use frames::NavFrame;
pub use mounting::{AxisAlignment, Mounting};
pub use quat::{
    canonical, error_angle, quat_from_wxyz, quat_to_wxyz, try_quat_from_wxyz, up_in_body,
};
pub use rotvec::{axis_angle_from_quat, quat_from_axis_angle, quat_from_rotvec, rotvec_from_quat};
pub use skew::skew;

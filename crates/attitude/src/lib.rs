//! # attitude — attitude estimation from IMU data
//!
//! A `no_std`, allocation-free core that works in `f32` (firmware) and `f64` (analysis).
//!
//! ## Conventions (the whole project uses these; see `CONVENTIONS.md` in the repository's shared folder)
//! - **Quaternions**: Hamilton product, unit norm. In files and printed output the scalar comes
//!   first (`w, x, y, z`). Never index nalgebra's storage (it is `x, y, z, w`): use
//!   [`rotation::quat_from_wxyz`] / [`rotation::quat_to_wxyz`].
//! - **Attitude** `q_nav_body` maps body-frame vectors into the navigation frame:
//!   `v_nav = q_nav_body ⊗ v_body ⊗ q_nav_body*`.
//! - **Kinematics**: `dq/dt = ½ q ⊗ [0, ω_body]` with ω the gyro rate in the body frame.
//! - **Navigation frame**: ENU by default (x east, y north, z up); NED through [`rotation::frames`].
//! - **Gravity**: an accelerometer at rest measures specific force pointing *up*, about
//!   `(0, 0, +9.81) m/s²` with the body z axis up.
//! - **Euler angles**: ZYX intrinsic (yaw ψ, pitch θ, roll φ), `C_nav_body = Rz(ψ)·Ry(θ)·Rx(φ)`,
//!   radians in the API.
//! - **Units**: SI everywhere (s, rad/s, m/s²); time steps `dt_s` come from the data.
//! - `q` and `−q` are the same attitude: compare attitudes with [`rotation::error_angle`].
//!
//! ## Modules
//! - [`rotation`]: quaternion, direction cosine matrix, Euler angles, rotation vector, frames.
//! - [`kinematics`]: the attitude-update methods (Runge-Kutta, exponential map, Euler-angle ODE,
//!   DCM ODE, rotation vector with coning compensation).
//! - [`filter`]: the orientation filters behind [`filter::OrientationFilter`]: Mahony and
//!   Madgwick (one complementary-filter skeleton, [`filter::complementary`]), a bank of Mahony
//!   filters ([`filter::multi`]) and [`filter::robust`] (gyro-bias Kalman filter, rest
//!   detection, magnetic-disturbance rejection, offline smoothing with feature `alloc`); their
//!   shared options are [`filter::CommonParams`], their one parameter error [`ParamError`].
//! - [`metrics`]: attitude errors against a ground truth (BROAD's metric) and streaming statistics.
//! - [`sim`]: motions with closed-form truth (coning, constant rate), fault scenarios and the
//!   vehicle flights (multirotor, fixed-wing, car; feature `alloc`) for tests and demos.
//! - [`geo`]: WGS-84 positions and the local ENU frame (flat earth) for GNSS positions.
//! - `noise` (feature `alloc`): the overlapping Allan deviation of a static recording and the
//!   noise terms read off it (white noise, bias instability, rate random walk).
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code)]

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod error;
pub mod filter;
pub mod geo;
pub mod kinematics;
pub mod metrics;
#[cfg(feature = "alloc")]
pub mod noise;
pub mod real;
pub mod rotation;
pub mod sim;

pub use error::{ParamError, StateError};
pub use nalgebra;
pub use real::Real;

/// A 3-vector (nalgebra).
pub type Vec3<T> = nalgebra::Vector3<T>;
/// A unit quaternion (nalgebra; Hamilton convention).
pub type Quat<T> = nalgebra::UnitQuaternion<T>;
/// A 3×3 matrix (nalgebra).
pub type Mat3<T> = nalgebra::Matrix3<T>;

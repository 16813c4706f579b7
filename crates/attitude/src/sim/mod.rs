//! Motions with closed-form truth: attitude, body rate and exact angle increments.
//!
//! Used by the tests and the `compare_methods` example to measure the attitude-update methods
//! against an independent truth. [`rng`] is the one seeded noise generator of the project;
//! [`flight`] (feature `alloc`) has the vehicle flights (multirotor, fixed-wing, car) with IMU,
//! GNSS and airspeed.

use crate::{Quat, Real, Vec3};

pub mod coning;
pub mod constant_rate;
pub mod faults;
#[cfg(feature = "alloc")]
pub mod flight;
pub mod rng;
pub mod sequence;

pub use coning::Coning;
pub use constant_rate::ConstantRate;
pub use faults::{FaultRow, Scenario};

/// Gravity magnitude of the simulated accelerometers, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;
/// The simulated magnetic field in the ENU navigation frame, µT (dip ≈ 63°).
pub const MAG_ENU_UT: [f64; 3] = [0.0, 20.0, -40.0];

/// A rigid-body motion known in closed form.
pub trait Motion<T: Real> {
    /// `q_nav_body(t)`.
    fn attitude(&self, t_s: T) -> Quat<T>;
    /// Body angular rate `ω(t)`, rad/s (`q̇ = ½ q ⊗ [0, ω]`).
    fn rate_body(&self, t_s: T) -> Vec3<T>;
    /// The exact angle increment `∫_{t0}^{t1} ω dt` (closed form), rad.
    fn increment_body(&self, t0_s: T, t1_s: T) -> Vec3<T>;

    /// The gyro interval `[t0, t1]` from exact rate samples at its ends (no increment).
    fn rate_interval(&self, t0_s: T, t1_s: T) -> crate::kinematics::GyroInterval<T> {
        crate::kinematics::GyroInterval::from_rates(
            t1_s - t0_s,
            self.rate_body(t0_s),
            self.rate_body(t1_s),
        )
    }

    /// The gyro interval `[t0, t1]` with exact end rates and the exact increment.
    fn increment_interval(&self, t0_s: T, t1_s: T) -> crate::kinematics::GyroInterval<T> {
        let mut iv = self.rate_interval(t0_s, t1_s);
        iv.dtheta_rad = Some(self.increment_body(t0_s, t1_s));
        iv
    }
}

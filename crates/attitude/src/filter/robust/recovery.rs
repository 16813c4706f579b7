//! Recovery: a faster correction while the attitude is off by an unknown amount.
//!
//! A clipped gyro (`GYR_SATURATED`, [`strapdown`](super::strapdown)) reports only a lower
//! bound of the rate, and a data gap whose rate changed across it leaves the trapezoidal step
//! uncertain: the attitude is then off by an unknown amount, and a **recovery** starts
//! (Fusion's angular-rate recovery, Madgwick et al., Fusion README; VQF's faster correction after
//! a rejection, Laidig & Seel 2023 Sec. 3.5): for at least `common.recovery_time_s` the
//! inclination low-pass runs with `tau_acc_recovery_s` and the heading with
//! `tau_mag_recovery_s`, and it goes on while the tilt of the short-term mean specific force or
//! the magnetometer's heading error exceeds `recovery_end_rad` (by [`RECOVERY_HOLD_S`] at a time,
//! at most `recovery_max_time_s` in all). No bias is learned during a recovery (its corrections
//! remove an attitude error, not a bias), and the accelerometer gate is open. `RECOVERING` is
//! set while it lasts.

use super::{RobustParams, TIME_MAX_S};
use crate::filter::Status;
use crate::Real;

/// A recovery lasts at least this long after its residuals fell below `recovery_end_rad`, s.
pub const RECOVERY_HOLD_S: f64 = 0.5;

/// The recovery's state (part of [`RobustState`](super::RobustState)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Recovery<T: Real> {
    /// Remaining time of the current recovery, s (0: none).
    #[cfg_attr(feature = "serde", serde(rename = "recovery_s"))]
    pub remaining_s: T,
    /// Time since the current (or last) recovery started, s.
    #[cfg_attr(feature = "serde", serde(rename = "recovery_elapsed_s"))]
    pub elapsed_s: T,
}

impl<T: Real> Recovery<T> {
    /// None running.
    pub fn initial() -> Self {
        Self {
            remaining_s: T::zero(),
            elapsed_s: T::zero(),
        }
    }

    /// `true` when both floats are finite.
    pub fn is_finite(&self) -> bool {
        self.remaining_s.is_finite_val() && self.elapsed_s.is_finite_val()
    }

    /// A recovery is running.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.remaining_s > T::zero()
    }

    /// Starts (or restarts) a recovery of `CommonParams::recovery_time_s` (the one recovery
    /// length of every filter).
    #[inline]
    pub fn start(&mut self, p: &RobustParams<T>) {
        self.remaining_s = p.common.recovery_time_s;
        self.elapsed_s = T::zero();
    }

    /// Keeps a recovery running while a residual (tilt of the short-term specific force,
    /// heading error) is above `recovery_end_rad`, with [`RECOVERY_HOLD_S`] of hysteresis, for
    /// at most `recovery_max_time_s` in all.
    #[inline]
    pub fn extend(&mut self, p: &RobustParams<T>, residual_rad: T) {
        if residual_rad > p.recovery_end_rad && self.elapsed_s < p.recovery_max_time_s {
            self.remaining_s = self.remaining_s.max(T::lit(RECOVERY_HOLD_S));
        }
    }

    /// Counts a running recovery down by `dt` and reports it.
    #[inline]
    pub fn tick(&mut self, dt_s: T) -> Status {
        if self.remaining_s > T::zero() {
            self.remaining_s = (self.remaining_s - dt_s).max(T::zero());
            self.elapsed_s = (self.elapsed_s + dt_s).min(T::lit(TIME_MAX_S));
            Status::RECOVERING
        } else {
            Status::empty()
        }
    }
}

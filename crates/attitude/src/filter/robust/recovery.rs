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
//! at most `recovery_max_time_s` in all); it ends early once both residuals have stayed below
//! `recovery_end_rad` for [`RECOVERY_HOLD_S`] (the sensors agree with the attitude the gyro
//! carried: a glitch of three rows that cost nothing needs no fast gains, and a burst of
//! linear acceleration that comes during them would go into the fast low-pass with the gate
//! open). No bias is learned during a recovery (its corrections remove an attitude error, not a
//! bias), the accelerometer gate is open, and accelerometer rows that no rotation the gyro
//! allows explains are rejected ([`gate::outlier`](super::gate)). `RECOVERING` is set while it
//! lasts.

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
    /// Time the residuals have stayed below `recovery_end_rad` without a break, s.
    #[cfg_attr(feature = "serde", serde(rename = "recovery_quiet_s"))]
    pub quiet_s: T,
    /// A residual has been measured since the last high one, and it was below the threshold.
    #[cfg_attr(feature = "serde", serde(rename = "recovery_quiet"))]
    pub quiet: bool,
    /// The heading has not been confirmed by the magnetometer since the last recovery started
    /// (its residual not yet measured below `recovery_end_rad`): the magnetometer's correction
    /// stays fast until it is, even after the recovery ended (a magnetometer missing meanwhile
    /// would otherwise find the heading error of a clipped flip at the normal gain).
    #[cfg_attr(feature = "serde", serde(rename = "recovery_heading_open"))]
    pub heading_open: bool,
    /// Time since the last recovery started (whether it still runs or not), s.
    #[cfg_attr(feature = "serde", serde(rename = "recovery_since_s"))]
    pub since_s: T,
}

impl<T: Real> Recovery<T> {
    /// None running.
    pub fn initial() -> Self {
        Self {
            remaining_s: T::zero(),
            elapsed_s: T::zero(),
            quiet_s: T::zero(),
            quiet: false,
            heading_open: false,
            since_s: T::lit(TIME_MAX_S),
        }
    }

    /// `true` when both floats are finite.
    pub fn is_finite(&self) -> bool {
        self.remaining_s.is_finite_val()
            && self.elapsed_s.is_finite_val()
            && self.quiet_s.is_finite_val()
            && self.since_s.is_finite_val()
    }

    /// A recovery is running.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.remaining_s > T::zero()
    }

    /// A recovery is running and its residuals have not been found below `recovery_end_rad`
    /// since the last high one: the fast correction runs (and the gate is open). Once the
    /// sensors agree with the attitude the gyro carried, the recovery only holds the bias
    /// learning and counts down its hold.
    #[inline]
    pub fn is_fast(&self) -> bool {
        self.is_active() && !self.quiet
    }

    /// Starts (or restarts) a recovery of `CommonParams::recovery_time_s` (the one recovery
    /// length of every filter).
    #[inline]
    pub fn start(&mut self, p: &RobustParams<T>) {
        self.remaining_s = p.common.recovery_time_s;
        self.elapsed_s = T::zero();
        self.quiet_s = T::zero();
        self.quiet = false;
        self.heading_open = true;
        self.since_s = T::zero();
    }

    /// The bias filter may learn from the inclination again: no recovery runs, and its nominal
    /// length `recovery_time_s` plus one `τ_acc` (the low-pass's removal of what is left of the
    /// error, which a rate error would also make) have passed since the last one started. A
    /// recovery that ended early leaves an attitude error of up to `recovery_end_rad`, which
    /// the motion measurement would take for a bias and a scale-factor error.
    #[inline]
    pub fn allows_learning(&self, p: &RobustParams<T>) -> bool {
        !self.is_active() && !(self.since_s < p.common.recovery_time_s + p.tau_acc_s)
    }

    /// Keeps a recovery running while a residual (tilt of the short-term specific force,
    /// heading error) is above `recovery_end_rad`, with [`RECOVERY_HOLD_S`] of hysteresis, for
    /// at most `recovery_max_time_s` in all; and ends it once the residuals have stayed below it
    /// for [`RECOVERY_HOLD_S`] (counted by [`Self::tick`]): the sensors then
    /// agree with the attitude the gyro carried (a glitch that cost nothing), and the recovery's
    /// fast gains and open gate would only let linear acceleration in.
    #[inline]
    pub fn extend(&mut self, p: &RobustParams<T>, residual_rad: T) {
        if residual_rad > p.recovery_end_rad {
            self.quiet_s = T::zero();
            self.quiet = false;
            if self.elapsed_s < p.recovery_max_time_s {
                self.remaining_s = self.remaining_s.max(T::lit(RECOVERY_HOLD_S));
            }
        } else {
            self.quiet = true;
        }
    }

    /// Counts a running recovery down by `dt` and reports it.
    #[inline]
    pub fn tick(&mut self, dt_s: T) -> Status {
        self.since_s = (self.since_s + dt_s).min(T::lit(TIME_MAX_S));
        if self.quiet && self.remaining_s > T::zero() {
            self.quiet_s = (self.quiet_s + dt_s).min(T::lit(TIME_MAX_S));
            if !(self.quiet_s < T::lit(RECOVERY_HOLD_S)) {
                self.remaining_s = T::zero();
                self.quiet = false;
                self.quiet_s = T::zero();
                return Status::empty();
            }
        }
        if self.remaining_s > T::zero() {
            self.remaining_s = (self.remaining_s - dt_s).max(T::zero());
            self.elapsed_s = (self.elapsed_s + dt_s).min(T::lit(TIME_MAX_S));
            Status::RECOVERING
        } else {
            Status::empty()
        }
    }
}

//! Runge-Kutta integration of the quaternion ODE `dq/dt = ½ q ⊗ [0, ω]` on rate samples.
//!
//! Source: the tutorial (first-order update, CONVENTIONS.md slips 1 and 2 corrected);
//! Titterton & Weston, *Strapdown Inertial Navigation Technology*, 2nd ed., sec. 11.2.5; any
//! numerical-analysis text for the Runge-Kutta schemes. All three use the rates
//! (`w_start_rad_s`, `w_end_rad_s`) of the intervals, not the increments.

use super::{checked, rk1_step, rk2_step, rk4_step, AttitudeUpdate, GyroInterval, UpdateError};
use crate::{Quat, Real};
use nalgebra::Quaternion;

/// First-order Runge-Kutta (explicit Euler), the tutorial's update, *simultaneous* from the old `q`:
///
/// ```text
/// q(t+T) = q(t) + T·½ q(t) ⊗ [0, ω(t)]       (ω = w_start of the interval)
/// ```
///
/// Global error `O(T)`. Each step multiplies the norm by `√(1 + (|ω|T/2)²)`, so without
/// normalization `|q|` grows without bound; [`Rk1::raw`] exposes the unnormalized state so the
/// drift can be reported. With `normalize: true` the state is renormalized after every step
/// (which removes the norm growth but not the first-order attitude error: the map
/// `q ← (I + T·Ω_b)q` is linear, so scaling commutes with it and both settings give the *same*
/// attitude; only `|q|` differs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk1<T: Real> {
    /// Renormalize the state after each step.
    pub normalize: bool,
    q: Quaternion<T>,
}

impl<T: Real> Rk1<T> {
    /// Starts at `q0`.
    pub fn new(q0: Quat<T>, normalize: bool) -> Self {
        Self {
            normalize,
            q: q0.into_inner(),
        }
    }

    /// The raw (possibly non-unit) state quaternion.
    pub fn raw(&self) -> Quaternion<T> {
        self.q
    }
}

impl<T: Real> AttitudeUpdate<T> for Rk1<T> {
    fn intervals_per_update(&self) -> usize {
        1
    }
    fn attitude(&self) -> Quat<T> {
        Quat::new_normalize(self.q)
    }
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        self.q = q_nav_body.into_inner();
    }
    fn update(&mut self, intervals: &[GyroInterval<T>]) -> Result<(), UpdateError> {
        let [iv] = checked(intervals)?;
        let q = rk1_step(&self.q, &iv.w_start_rad_s, iv.dt_s);
        self.q = if self.normalize {
            super::renormalized_raw(&q)?.into_inner()
        } else {
            super::finite_raw(q)?
        };
        Ok(())
    }
}

/// Second-order Runge-Kutta (Heun) with the rates at both ends of the interval:
///
/// ```text
/// k1 = f(q, ω_start),  k2 = f(q + T·k1, ω_end),  q(t+T) = q + T/2·(k1 + k2),  then normalized
/// ```
/// Global error `O(T²)`. One interval per update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk2<T: Real> {
    q: Quat<T>,
}

impl<T: Real> Rk2<T> {
    /// Starts at `q0`.
    pub fn new(q0: Quat<T>) -> Self {
        Self { q: q0 }
    }
}

impl<T: Real> AttitudeUpdate<T> for Rk2<T> {
    fn intervals_per_update(&self) -> usize {
        1
    }
    fn attitude(&self) -> Quat<T> {
        self.q
    }
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        self.q = *q_nav_body;
    }
    fn update(&mut self, intervals: &[GyroInterval<T>]) -> Result<(), UpdateError> {
        let [iv] = checked(intervals)?;
        let q = rk2_step(
            self.q.quaternion(),
            &iv.w_start_rad_s,
            &iv.w_end_rad_s,
            iv.dt_s,
        );
        self.q = super::renormalized_raw(&q)?;
        Ok(())
    }
}

/// Classical fourth-order Runge-Kutta over **two** intervals (rate samples at rows `k`, `k+1`,
/// `k+2` are the start, middle and end of one step of length `T = dt₀ + dt₁`):
///
/// ```text
/// k1 = f(q, ω_k)  k2 = f(q + T/2·k1, ω_{k+1})  k3 = f(q + T/2·k2, ω_{k+1})  k4 = f(q + T·k3, ω_{k+2})
/// q(t+T) = q + T/6·(k1 + 2k2 + 2k3 + k4),  then normalized
/// ```
/// Global error `O(T⁴)` when `dt₀ = dt₁` (the middle sample is then the midpoint; with unequal
/// intervals the scheme is still consistent but only first order in the mismatch).
/// `ω_{k+1}` is the end rate of the first interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk4<T: Real> {
    q: Quat<T>,
}

impl<T: Real> Rk4<T> {
    /// Starts at `q0`.
    pub fn new(q0: Quat<T>) -> Self {
        Self { q: q0 }
    }
}

impl<T: Real> AttitudeUpdate<T> for Rk4<T> {
    fn intervals_per_update(&self) -> usize {
        2
    }
    fn attitude(&self) -> Quat<T> {
        self.q
    }
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        self.q = *q_nav_body;
    }
    fn update(&mut self, intervals: &[GyroInterval<T>]) -> Result<(), UpdateError> {
        let [a, b] = checked(intervals)?;
        let q = rk4_step(
            self.q.quaternion(),
            &a.w_start_rad_s,
            &a.w_end_rad_s,
            &b.w_end_rad_s,
            a.dt_s + b.dt_s,
        );
        self.q = super::renormalized_raw(&q)?;
        Ok(())
    }
}

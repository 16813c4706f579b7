//! The 1σ uncertainty of [`Robust`](super::Robust)'s inclination and heading, per sample.
//!
//! The filter is a fixed-gain complementary filter, so its error variance follows from its
//! error dynamics: for a scalar error `e` corrected with gain `k` towards a measurement with
//! noise variance `r`, and driven by process noise `q`,
//!
//! ```text
//! e ← e + w,  w ~ N(0, q)          ⇒  P ← P + q
//! e ← (1 − k)·e + k·n,  n ~ N(0, r) ⇒  P ← (1 − k)²·P + k²·r
//! ```
//!
//! (the variance of any linear estimator with the given gain, e.g. Gelb, *Applied Optimal
//! Estimation*, 1974, Sec. 4.2; it needs no optimal gain). Per horizontal axis of the inclination:
//! `q = (σ_ω² + (s_ω·|ω|)²·τ_s)·dt` from the gyro's white noise and its rate-proportional error
//! (scale factor, misalignment), `k = dt/τ_acc` (the low-pass's DC delay; `τ_acc_rest` at rest) and
//! `r = (|f_I − LP(f_I)|/g)²·2τ_c/dt`, the linear acceleration left in the specific force, seen as a
//! disturbance of correlation time `τ_c` (white-equivalent density `2σ²τ_c`, so `r·dt` does not
//! depend on the rate). A residual rate error `e_ω = e_b − diag(ω_m − b)·e_k` (the bias error
//! `e_b` and the scale-factor error `e_k` of the filter's estimates) tilts the estimate by
//! `τ_acc·LP{C_E'B·e_ω}` in steady state, the same low-pass of the rotated rate error that the
//! motion bias measurement sees; its variance is `τ_acc²·Σ_i g_iᵀ·P₆·g_i` over the two horizontal
//! rows `g_i = (LP{C_E'B}_i, −LP{C_E'B·diag(ω_m − b)}_i)` (`P₆` the joint covariance of
//! `(e_b, e_k)`), formed once per motion block. At rest (`ω = 0`, `LP{C}` the rotation) this is
//! `τ_acc²·(P_b,x + P_b,y)` in `E'`; in rotation the low-pass averages the rotated bias error
//! down, and a back-and-forth rotation averages the scale-factor term out. A floor adds the
//! accelerometer's own misalignment.
//!
//! Heading: the same random walk (`q`), and the vertical bias error, which turns the heading at
//! `e_b,z` (its 1σ effect grows linearly in time, `σ_h,b += σ_b,z·dt`, so without a magnetometer the
//! heading σ grows without bound); an accepted magnetometer sample corrects both with the
//! heading gain `k = 1 − exp(−dt/τ_mag)` against the noise `r = σ_ψ²·2τ_ψ/dt`. The scale-factor
//! error turns the heading by `u_Bᵀ·diag(ω_m − b)·e_k` per second: its effect is `J·e_k` with the
//! signed sensitivity `J = ∫ u_B∘(ω_m − b) dt` (rad per unit of `e_k`; a turn and its return
//! cancel, a full turn about one axis adds 2π), decayed by the magnetometer gain like the rest,
//! and its variance `Jᵀ·P_kk·J` ([`Uncertainty::sigma_heading_with_scale_rad`]; the bias–scale
//! cross-covariance is left out of the heading, which keeps the two terms separately bounded).
//!
//! The constants below are properties of the sensors and of the motion, one set for every log;
//! their calibration on BROAD is in `docs/accuracy.md`.

use super::{Mat6, Vec6};
use crate::{Mat3, Real, Vec3};

/// Gyro white noise used by the uncertainty model, rad/s/√Hz (0.05 °/s/√Hz: MEMS noise plus the
/// timing error between samples).
pub const GYR_NOISE_RAD_S_SQRT_HZ: f64 = 0.05 * core::f64::consts::PI / 180.0;
/// Relative rate error (scale factor and misalignment), 1σ.
pub const GYR_SCALE_SIGMA: f64 = 0.0015;
/// Correlation time of the relative rate error, s.
pub const GYR_SCALE_TAU_S: f64 = 1.0;
/// Correlation time of the linear acceleration left in the specific force, s.
pub const ACC_DISTURBANCE_TAU_S: f64 = 0.004;
/// Inclination floor (accelerometer misalignment and calibration), rad (0.1°).
pub const TILT_FLOOR_RAD: f64 = 0.1 * core::f64::consts::PI / 180.0;
/// Magnetometer heading noise, 1σ, rad (6°: indoor fields).
pub const MAG_HEADING_SIGMA_RAD: f64 = 6.0 * core::f64::consts::PI / 180.0;
/// Correlation time of the magnetometer heading error, s.
pub const MAG_HEADING_TAU_S: f64 = 1.0;
/// Gravity for the angle of the linear acceleration, m/s².
const G_M_S2: f64 = 9.81;

/// Error variances of the inclination and heading (see the [module documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Uncertainty<T: Real> {
    /// Variance of the inclination error from noise, sum of both horizontal axes, rad².
    pub tilt_var_rad2: T,
    /// Variance of the heading error from noise, rad².
    pub heading_var_rad2: T,
    /// 1σ of the heading error from the vertical bias error, rad.
    pub heading_bias_rad: T,
    /// Variance of the inclination error from the bias and scale-factor errors,
    /// `τ_acc²·Σ_i g_iᵀ·P₆·g_i`, rad² (updated once per motion block).
    pub tilt_bias_var_rad2: T,
    /// Sensitivity of the heading error to the gyro's scale-factor error per body axis,
    /// `J = ∫ u_B∘(ω_m − b) dt`, rad per unit (decayed by the magnetometer's corrections).
    pub heading_k_sens: Vec3<T>,
}

/// `x.min(m)` for a non-NaN `m` (also for a NaN `x`: then `m`), by one comparison instead of
/// `min`'s NaN handling.
#[inline]
fn cap<T: Real>(x: T, m: T) -> T {
    if x < m {
        x
    } else {
        m
    }
}

impl<T: Real> Uncertainty<T> {
    /// Before any sample: the inclination is unknown (1 rad², replaced by the first
    /// accelerometer sample's); the heading is measured from the start heading until a
    /// magnetometer sample sets it ([`Self::init_heading`]), so its variance starts at zero.
    pub fn initial() -> Self {
        Self {
            tilt_var_rad2: T::lit(1.0),
            heading_var_rad2: T::zero(),
            heading_bias_rad: T::zero(),
            tilt_bias_var_rad2: T::zero(),
            heading_k_sens: Vec3::zeros(),
        }
    }

    /// Gyro step: random walk of both, and the heading drift of the vertical bias error
    /// (`bias_p` the bias covariance, `up_b` the vertical in the body frame).
    pub fn predict(&mut self, rate_rad_s: T, dt_s: T, bias_p: &Mat3<T>, up_b: &Vec3<T>) {
        self.predict_with_vertical_var(rate_rad_s, dt_s, up_b.dot(&(bias_p * up_b)));
    }

    /// [`Self::predict`] with the vertical bias variance `u_Bᵀ·P·u_B` ((rad/s)², `u_B` the
    /// vertical in the body frame) already formed.
    pub fn predict_with_vertical_var(&mut self, rate_rad_s: T, dt_s: T, vertical_var: T) {
        let sr = T::lit(GYR_SCALE_SIGMA) * rate_rad_s;
        let s2 = T::lit(GYR_NOISE_RAD_S_SQRT_HZ * GYR_NOISE_RAD_S_SQRT_HZ);
        let q = (s2 + sr * sr * T::lit(GYR_SCALE_TAU_S)) * dt_s;
        self.tilt_var_rad2 = cap(self.tilt_var_rad2 + q + q, T::lit(10.0));
        self.heading_var_rad2 = cap(self.heading_var_rad2 + q, T::lit(100.0));
        let bz = vertical_var.max(T::zero()).sqrt_ieee();
        self.heading_bias_rad = cap(self.heading_bias_rad + bz * dt_s, T::lit(100.0));
    }

    /// Gyro step of the scale-factor sensitivity of the heading: `J += u_B∘(ω_m − b)·dt`
    /// (`uw_dt_rad`, rad). Finite without a clamp: each step is below `max_gyr_rad_s·max_dt_s`
    /// (the filter's input checks), so `J` and `Jᵀ·P_kk·J` stay finite for more than 10¹⁵
    /// samples even in `f32`.
    pub fn predict_scale(&mut self, uw_dt_rad: &Vec3<T>) {
        self.heading_k_sens += uw_dt_rad;
    }

    /// Accelerometer step with gain `k = dt/τ` and the linear-acceleration residual
    /// `resid_m_s2` (`|f_I − LP(f_I)|`).
    pub fn correct_tilt(&mut self, k: T, resid_m_s2: T, dt_s: T) {
        let a = resid_m_s2 / T::lit(G_M_S2);
        let r = a * a * T::lit(2.0 * ACC_DISTURBANCE_TAU_S) / dt_s;
        let k = k.min(T::one());
        let one_k = T::one() - k;
        self.tilt_var_rad2 = one_k * one_k * self.tilt_var_rad2 + k * k * r;
    }

    /// The inclination variance of the rate error, from the horizontal rows `g` of the motion
    /// measurement (`(LP{C_E'B}_i, −LP{C_E'B·diag(ω_m − b)}_i)`, per unit time), the joint
    /// covariance `p6` of the bias and scale-factor errors and `τ_acc`:
    /// `τ_acc²·Σ_i g_iᵀ·P₆·g_i`.
    pub fn set_tilt_rate_error(&mut self, g: &[Vec6<T>; 2], p6: &Mat6<T>, tau_s: T) {
        let v = g[0].dot(&(p6 * g[0])) + g[1].dot(&(p6 * g[1]));
        let v = if v > T::zero() { v } else { T::zero() };
        self.tilt_bias_var_rad2 = cap(v * tau_s * tau_s, T::lit(10.0));
    }

    /// Magnetometer step with the heading gain `k`.
    pub fn correct_heading(&mut self, k: T, dt_s: T) {
        let r =
            T::lit(MAG_HEADING_SIGMA_RAD * MAG_HEADING_SIGMA_RAD * 2.0 * MAG_HEADING_TAU_S) / dt_s;
        let k = k.min(T::one());
        let one_k = T::one() - k;
        self.heading_var_rad2 = one_k * one_k * self.heading_var_rad2 + k * k * r;
        self.heading_bias_rad *= one_k;
        self.heading_k_sens *= one_k;
    }

    /// The heading was set from the magnetometer (start-up): its error is the magnetometer's.
    pub fn init_heading(&mut self) {
        self.heading_var_rad2 = T::lit(MAG_HEADING_SIGMA_RAD * MAG_HEADING_SIGMA_RAD);
        self.heading_bias_rad = T::zero();
        self.heading_k_sens = Vec3::zeros();
    }

    /// 1σ of the inclination error (RMS of the horizontal error), rad.
    pub fn sigma_tilt_rad(&self) -> T {
        (self.tilt_var_rad2 + self.tilt_bias_var_rad2 + T::lit(TILT_FLOOR_RAD * TILT_FLOOR_RAD))
            .sqrt_ieee()
    }

    /// 1σ of the heading error from noise and the bias error, rad (without the scale factor's
    /// term: see [`Self::sigma_heading_with_scale_rad`]).
    pub fn sigma_heading_rad(&self) -> T {
        (self.heading_var_rad2 + self.heading_bias_rad * self.heading_bias_rad).sqrt_ieee()
    }

    /// 1σ of the heading error, rad, with the scale-factor term `Jᵀ·P_kk·J` (`p_kk` the
    /// covariance of the scale-factor error).
    pub fn sigma_heading_with_scale_rad(&self, p_kk: &Mat3<T>) -> T {
        let j = &self.heading_k_sens;
        let v = j.dot(&(p_kk * j));
        let v = if v > T::zero() { v } else { T::zero() };
        (self.heading_var_rad2 + self.heading_bias_rad * self.heading_bias_rad + v).sqrt_ieee()
    }

    /// All values finite.
    pub fn is_finite(&self) -> bool {
        self.tilt_var_rad2.is_finite_val()
            && self.heading_var_rad2.is_finite_val()
            && self.heading_bias_rad.is_finite_val()
            && self.tilt_bias_var_rad2.is_finite_val()
            && self.heading_k_sens.iter().all(|x| x.is_finite_val())
    }
}

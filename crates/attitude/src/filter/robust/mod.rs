//! `Robust`: a gyro-bias-estimating, disturbance-rejecting orientation filter (6D and 9D).
//!
//! The structure follows the decomposition of Laidig & Seel, *VQF: Highly accurate IMU
//! orientation estimation with bias estimation and magnetic disturbance rejection*, Information
//! Fusion 91 (2023), arXiv:2203.17024, Sec. 3: the attitude is a product of three parts,
//!
//! ```text
//! q_E_B = Rz(δ) ⊗ q_E'_I ⊗ q_I_B
//! ```
//!
//! 1. **Strapdown** `q_I_B ← q_I_B ⊗ exp((ω − b̂)·dt)`: the gyro alone, so `I` is an "almost
//!    inertial" frame (it rotates only by the residual gyro error);
//! 2. **Inclination** `q_E'_I`: the specific force, low-pass filtered in `I`, made vertical;
//! 3. **Heading** `δ`: the magnetometer, in `E'`, corrects only the rotation about the vertical.
//!
//! A Kalman filter estimates the gyro's bias and scale-factor error from rest and from the
//! inclination's corrections in motion; a gate rejects linear acceleration that the gyro does not
//! confirm, a disturbance detector rejects a magnetic field that is not the reference one, and a
//! recovery re-converges fast after a fault.
//!
//! # Where each concept lives (one file each, with its equations and sources)
//!
//! | file | concept | its part of [`RobustState`] |
//! |---|---|---|
//! | [`strapdown`] | the gyro step: `q_I_B`, unknown rates, data gaps | `q_i_b`, `last_w_*`, `dt_nominal_s` |
//! | [`rest`] | rest detection | [`rest::RestDetector`] |
//! | [`bias`] | the Kalman filter of the gyro bias and scale-factor error | [`bias::BiasFilter`] |
//! | [`inclination`] | the accelerometer step: low-pass in `I`, correction of `q_E'_I` | `q_e1_i`, `acc_lp_*` |
//! | [`gate`] | the accelerometer gate (linear acceleration the gyro does not confirm) | [`gate::AccGate`] |
//! | [`motion`] | the motion-bias measurement, per block of samples | [`motion::MotionBias`] ([`motion::BlockMode`]) |
//! | [`mag`] | the heading: disturbance rejection, reference field, correction | [`MagState`], `delta_rad` |
//! | [`mag_delay`] | the online magnetometer-latency estimate | [`mag_delay::MagDelay`] |
//! | [`recovery`] | faster correction after a fault | [`recovery::Recovery`] |
//! | [`uncertainty`] | the per-sample 1σ of tilt and heading | [`uncertainty::Uncertainty`] |
//! | [`coeffs`] | per-`dt` gains, the Butterworth discretization | [`Coefficients`] (a cache) |
//! | [`params`], [`state`] | the parameters; the state that composes the parts | |
//! | `offline` | forward–backward estimation, latency from a log (`alloc`) | |
//!
//! One sample ([`OrientationFilter::update`]): one `dt` check; [`strapdown`]'s gyro step (rest
//! detector's gyro part, bias prediction and rest update, strapdown, gate's rotation allowance,
//! uncertainty prediction); [`inclination`]'s accelerometer step (checks, rest detector's
//! accelerometer part, the gate, the low-pass, the correction, the motion block); [`mag`]'s
//! magnetometer step. The three steps are also public on their own ([`Robust::update_gyr`],
//! [`Robust::update_acc`], [`Robust::update_mag`]) for sensors at their own rates.
//!
//! **Faults** (measured in `docs/robustness.md`): an unknown or clipped gyro rate and data gaps in
//! [`strapdown`]; a clipped accelerometer row is flagged (`ACC_SATURATED`) and enters the
//! low-pass with its clipped value but teaches the bias nothing ([`inclination`]); a saturated
//! magnetometer row is not used;
//! the [`gate`]; the [`recovery`].

// `!(x > y)` is deliberate throughout: it is also true when `x` is NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bias;
pub mod coeffs;
pub mod gate;
pub mod inclination;
pub mod mag;
pub mod mag_delay;
pub mod motion;
#[cfg(feature = "alloc")]
pub mod offline;
pub mod params;
pub mod recovery;
pub mod rest;
pub mod state;
pub mod strapdown;
pub mod uncertainty;

pub use coeffs::Coefficients;
pub use params::RobustParams;
pub use state::{MagState, RobustState};

use super::common;
use super::{ImuSample, OrientationFilter, Status};
use crate::real::normalize_quat;
use crate::{Mat3, ParamError, Quat, Real, StateError, Vec3};

type Vec6<T> = nalgebra::Vector6<T>;
type Mat6<T> = nalgebra::Matrix6<T>;

/// Saturation of the sample counters (only the start-up uses them).
const COUNT_MAX: u32 = 1 << 30;
/// Saturation of the timers, s.
const TIME_MAX_S: f64 = 1e6;

/// The robust orientation filter. See the [module documentation](self) for the design.
///
/// ```
/// use attitude::filter::{ImuSample, OrientationFilter, robust::{Robust, RobustParams}};
/// use attitude::Vec3;
/// let mut f = Robust::<f64>::new(RobustParams::default()).unwrap();
/// let s = ImuSample {
///     dt_s: 0.01,
///     gyr_rad_s: Vec3::zeros(),
///     acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)),
///     mag: Some(Vec3::new(0.0, 20.0, -40.0)),
/// };
/// for _ in 0..100 {
///     f.update(&s);
/// }
/// assert!(f.attitude().angle() < 1e-6); // identity in ENU: level, body x east, y (magnetic) north
/// ```
#[derive(Clone, Debug)]
pub struct Robust<T: Real> {
    params: RobustParams<T>,
    coeffs: Coefficients<T>,
    state: RobustState<T>,
}

/// The gain of a low-pass that starts as a running mean: `max(k, 1/n)` for its `n`-th sample.
#[inline]
fn ramp<T: Real>(k: T, n: u32) -> T {
    let inv = T::one() / T::lit_u32(n);
    if inv > k {
        inv
    } else {
        k
    }
}

/// `n + 1`, saturating at [`COUNT_MAX`].
#[inline]
fn sat_inc(n: u32) -> u32 {
    if n < COUNT_MAX {
        n + 1
    } else {
        n
    }
}

/// Wraps an angle to `(−π, π]`.
#[inline]
fn wrap_pi<T: Real>(a: T) -> T {
    let pi = T::pi();
    let two_pi = T::two_pi();
    if a > pi {
        a - two_pi * ((a + pi) / two_pi).floor()
    } else if a <= -pi {
        a + two_pi * ((pi - a) / two_pi).floor()
    } else {
        a
    }
}

/// Every component finite and the squared norm finite: a NaN or infinite component makes the
/// squared norm NaN or infinite, so the squared norm alone decides.
#[inline]
fn vec_ok<T: Real>(v: &Vec3<T>) -> bool {
    v.norm_squared().is_finite_val()
}

/// `q = Rz(δ) ⊗ s` with `s` a rotation about a horizontal axis (`s.k = 0`): the twist about
/// the vertical `(w, 0, 0, z)/‖·‖` and the swing `s = twist* ⊗ q`. When `w = z = 0` (a half
/// turn about a horizontal axis) the twist is undefined and taken as the identity.
fn split_heading<T: Real>(q: &Quat<T>) -> (T, Quat<T>) {
    let n = (q.w * q.w + q.k * q.k).sqrt();
    if !(n > T::eps()) {
        return (T::zero(), *q);
    }
    let twist = Quat::new_unchecked(nalgebra::Quaternion::new(
        q.w / n,
        T::zero(),
        T::zero(),
        q.k / n,
    ));
    let swing = twist.inverse() * q;
    let swing = Quat::new_normalize(nalgebra::Quaternion::new(
        swing.w,
        swing.i,
        swing.j,
        T::zero(),
    ));
    (wrap_pi(T::lit(2.0) * q.k.atan2(q.w)), swing)
}

/// The state right after construction for `p` (its bias and scale-factor priors).
fn initial_state<T: Real>(p: &RobustParams<T>) -> RobustState<T> {
    RobustState::initial(p.bias_sigma_init_rad_s, p.gyr_scale_error_sigma)
}

impl<T: Real> Robust<T> {
    /// A filter with the given parameters (validated), uninitialized.
    pub fn new(params: RobustParams<T>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            coeffs: Coefficients::default(),
            state: initial_state(&params),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RobustParams<T> {
        &self.params
    }

    /// A copy of the whole state (restore it with [`Self::set_state`]).
    pub fn state(&self) -> RobustState<T> {
        self.state
    }

    /// Restores a state from [`Self::state`]: continuing from it reproduces the original run
    /// bit-exactly (the cached coefficients depend only on `dt` and the parameters). The
    /// restore policy of every filter ([`crate::filter`], "Saving and restoring a state"):
    /// refused (`Err`, the filter unchanged) when any number is not finite or a quaternion's
    /// norm is off 1 by more than [`common::RESTORE_UNIT_TOL`]; otherwise restored as saved
    /// (the strapdown quaternion's norm drifts by rounding over a long run and is kept as it
    /// is), the bias and the scale-factor error clipped to their bounds.
    pub fn set_state(&mut self, state: RobustState<T>) -> Result<(), StateError> {
        let mut s = state;
        if !s.is_finite() {
            return Err(StateError::NON_FINITE);
        }
        let rotation = |q: &Quat<T>| common::saved_unit_quat(q.as_ref()).is_some();
        if !(rotation(&s.q_i_b) && rotation(&s.q_e1_i) && rotation(&s.gate.snap_q_e1_i)) {
            return Err(StateError::NOT_A_ROTATION);
        }
        s.bias.clip(&self.params);
        self.state = s;
        Ok(())
    }

    /// The gyro bias estimate, rad/s, body frame.
    pub fn bias_rad_s(&self) -> Vec3<T> {
        self.state.bias.bias_rad_s
    }

    /// The covariance of the gyro bias estimate, (rad/s)².
    pub fn bias_covariance(&self) -> Mat3<T> {
        self.state.bias.bias_p
    }

    /// The standard deviation of each bias component, rad/s (square roots of `P`'s diagonal).
    pub fn bias_std_rad_s(&self) -> Vec3<T> {
        let p = &self.state.bias.bias_p;
        Vec3::new(p[(0, 0)].sqrt(), p[(1, 1)].sqrt(), p[(2, 2)].sqrt())
    }

    /// Sets the bias estimate and its covariance (e.g. from a calibration or a previous run).
    /// Ignored unless both are finite.
    pub fn set_bias(&mut self, bias_rad_s: &Vec3<T>, covariance: &Mat3<T>) {
        if vec_ok(bias_rad_s) && covariance.iter().all(|c| c.is_finite_val()) {
            let b = &mut self.state.bias;
            b.bias_rad_s = *bias_rad_s;
            b.bias_p = (covariance + covariance.transpose()) * T::lit(0.5);
            b.gyr_scale_bias_cov = Mat3::zeros();
        }
    }

    /// The magnetometer latency that the compensation uses, s: the online estimate of
    /// [`mag_delay`] (`mag_delay_sigma_s > 0`; the prior `mag_delay_s` until the first one), else
    /// `mag_delay_s`.
    pub fn mag_delay_s(&self) -> T {
        if self.params.mag_delay_sigma_s > T::zero() {
            self.state.mag_delay.delay_or(self.params.mag_delay_s)
        } else {
            self.params.mag_delay_s
        }
    }

    /// The gyro's scale-factor error per body axis `k` (`ω_i = (1 + k_i)·(ω_m − b)_i`; 0.004:
    /// that axis reads 0.4 % low) and its 1σ, dimensionless.
    pub fn gyr_scale_error(&self) -> (Vec3<T>, Vec3<T>) {
        let b = &self.state.bias;
        let p = &b.gyr_scale_p;
        let sd = |i: usize| p[(i, i)].max(T::zero()).sqrt_ieee();
        (b.gyr_scale_error, Vec3::new(sd(0), sd(1), sd(2)))
    }

    /// Rest is currently detected.
    pub fn is_rest(&self) -> bool {
        self.state.rest.at_rest
    }

    /// The magnetic field is currently judged disturbed (magnetometer rejected).
    pub fn is_mag_disturbed(&self) -> bool {
        self.state.mag.disturbed
    }

    /// 1σ of the inclination error (RMS of the horizontal attitude error) and of the heading
    /// error, rad, from the error-variance model of [`uncertainty`].
    pub fn sigma_tilt_heading_rad(&self) -> (T, T) {
        (
            self.state.unc.sigma_tilt_rad(),
            self.state
                .unc
                .sigma_heading_with_scale_rad(&self.state.bias.gyr_scale_p),
        )
    }

    /// The attitude without the magnetometer's heading correction, `q_E'_B` (6D estimate).
    pub fn attitude_6d(&self) -> Quat<T> {
        self.state.q_e1_i * self.state.q_i_b
    }

    /// The one `dt` rule ([`common::dt_is_valid_up_to`]) with `max_dt_s`.
    fn dt_ok(&self, dt_s: T) -> bool {
        common::dt_is_valid_up_to(dt_s, self.params.max_dt_s)
    }

    /// Propagates the attitude with one gyro sample (rad/s, body frame) held over `dt_s`
    /// seconds; also runs rest detection and the bias prediction and rest update
    /// ([`strapdown`]).
    pub fn update_gyr(&mut self, gyr_rad_s: &Vec3<T>, dt_s: T) -> Status {
        if !self.dt_ok(dt_s) {
            return Status::DT_INVALID;
        }
        self.gyr_step(gyr_rad_s, dt_s).0
    }

    /// Corrects the inclination with one accelerometer sample (specific force, m/s², body
    /// frame); `dt_s` is the time since the previous accelerometer sample ([`inclination`]).
    pub fn update_acc(&mut self, acc_m_s2: &Vec3<T>, dt_s: T) -> Status {
        if !self.dt_ok(dt_s) {
            return Status::DT_INVALID;
        }
        self.acc_step(acc_m_s2, dt_s, None)
    }

    /// Corrects the heading with one magnetometer sample (body frame, any unit); `dt_s` is the
    /// time since the previous magnetometer sample. Needs an initialized inclination ([`mag`]).
    pub fn update_mag(&mut self, mag: &Vec3<T>, dt_s: T) -> Status {
        if !self.dt_ok(dt_s) {
            return Status::DT_INVALID;
        }
        self.mag_step(mag, dt_s)
    }
}

impl<T: Real> OrientationFilter<T> for Robust<T> {
    fn update(&mut self, sample: &ImuSample<T>) -> Status {
        if !self.dt_ok(sample.dt_s) {
            return Status::DT_INVALID;
        }
        // One `dt` check for the three steps; the accelerometer step reuses the gyro step's
        // `q_E'_B` (nothing changes the attitude or `P` between them).
        let (mut st, pre) = self.gyr_step(&sample.gyr_rad_s, sample.dt_s);
        if let Some(a) = &sample.acc_m_s2 {
            st |= self.acc_step(a, sample.dt_s, pre);
        }
        // The magnetometer's own step: the time since its previous sample. A slower sensor
        // delivers on some rows only (the cells between are missing, not samples), and a first
        // order heading filter with the gain of one row's `dt` at a quarter of the rate has
        // four times its time constant.
        let since = self.state.mag.since_s + sample.dt_s;
        let dt_mag = if since < self.params.max_dt_s {
            since
        } else {
            self.params.max_dt_s
        };
        self.state.mag.since_s = dt_mag;
        if let (true, Some(m)) = (self.params.common.use_mag, &sample.mag) {
            let sm = self.mag_step(m, dt_mag);
            if !sm.contains(Status::MAG_INVALID) {
                self.state.mag.since_s = T::zero();
            }
            st |= sm;
        }
        st
    }

    fn attitude(&self) -> Quat<T> {
        let s = &self.state;
        let (sh, ch) = (s.delta_rad * T::lit(0.5)).sin_cos_small();
        let rz = Quat::new_unchecked(nalgebra::Quaternion::new(ch, T::zero(), T::zero(), sh));
        normalize_quat((rz * s.q_e1_i * s.q_i_b).into_inner())
    }

    /// Sets `q_E_B`; keeps the bias and the magnetic reference. The attitude is split as the
    /// state's invariant requires: `q_E_B ⊗ q_I_B* = Rz(δ) ⊗ q_E'_I` with `q_E'_I` a rotation
    /// about a horizontal axis (swing-twist decomposition about the vertical: for
    /// `(w, x, y, z)`, `δ = 2·atan2(z, w)` and `q_E'_I = Rz(δ)* ⊗ (w, x, y, z)`, whose `z`
    /// component is zero). The accelerometer low-pass is re-aligned so that the inclination is
    /// then corrected gradually (time constant `τ_acc`), not reset at the next sample; the
    /// heading is marked initialized. A non-finite or zero quaternion is ignored.
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        let Some(q_nav_body) = common::try_unit_quat(q_nav_body.as_ref()) else {
            return;
        };
        let q_nav_body = &q_nav_body;
        let s = &mut self.state;
        let q_e_i = q_nav_body * s.q_i_b.inverse();
        let (delta, q_e1_i) = split_heading(&q_e_i);
        s.delta_rad = delta;
        s.q_e1_i = q_e1_i;
        let up_i = s.q_e1_i.inverse() * Vec3::z();
        s.acc_lp_i = up_i * s.acc_lp_i.norm();
        s.acc_lp_rate_i = Vec3::zeros();
        s.motion.c_lp = q_nav_body.to_rotation_matrix().into_inner();
        s.motion.c_lp_rate = Mat3::zeros();
        s.acc_initialized = true;
        s.mag.heading_initialized = true;
    }

    fn sigma_tilt_heading_rad(&self) -> Option<(T, T)> {
        Some(Robust::sigma_tilt_heading_rad(self))
    }

    fn reset(&mut self) {
        self.coeffs = Coefficients::default();
        self.state = initial_state(&self.params);
    }
}

//! Mahony's explicit complementary filter (PI feedback of the vector error), 6D and 9D.
//!
//! R. Mahony, T. Hamel, J.-M. Pflimlin, *Nonlinear complementary filters on the special
//! orthogonal group*, IEEE Trans. Automatic Control 53(5):1203–1218, 2008,
//! doi:10.1109/TAC.2008.923738 — the "explicit complementary filter with bias correction",
//! eq. (32)–(33) (there with `R̂ = C_nav_body`, `v̂ᵢ = R̂ᵀv₀ᵢ`). It is the tutorial's filter
//! (quadcopter attitude solving with quaternions, Kp = 2.0, Ki = 0.001 per sample), with its slips fixed.
//!
//! # Update law (one sample, `T = dt_s`)
//!
//! ```text
//! â   = a / ‖a‖                                  measured up direction, body frame
//! v̂   = up_in_body(q) = (2(xz − wy), 2(yz + wx), w² − x² − y² + z²)   (third row of C_nav_body)
//! e_a = â × v̂                                    (tutorial step 3; Mahony eq. (32) ω_mes term)
//! e_m = |m_h|²·sin α · v̂                        heading only (9D, see below)
//! e   = e_a + k_m·e_m
//! ω_c = ω − b̂ₖ + Kp·e                           (tutorial step 5, with b_tutorial = −b̂)
//! q   ← normalize(propagate(q, ω_c, T))          Exp by default (exact for constant ω_c)
//! b̂ₖ₊₁ = clamp(b̂ₖ − Ki·e·T, ±b_max)              gyro-bias estimate (Mahony eq. (33)), anti-windup box
//! ```
//!
//! The corrected rate uses the bias *before* this sample's integral update, `b̂ₖ`: this is the
//! explicit (forward-Euler) discretization of Mahony's simultaneous equations (32)–(33), in which
//! every right-hand side is taken at the start of the step. It is also the bias of the gyro
//! prediction `q⁻` at which `e` is evaluated (see "Discretization"), so `ω_c` is exactly the
//! predicted rate plus `Kp·e`. Using `b̂ₖ₊₁` would move part of the integral action into this
//! step, an `O(Ki·T²)` difference that vanishes as `T → 0`.
//!
//! The integral is `∫ Ki·e dt` (CONVENTIONS.md, slip 4): the tutorial adds `Ki_tutorial·e` per sample,
//! which is `Ki = Ki_tutorial · f_s` in this form (`f_s` the sample rate in Hz). The tutorial's
//! `Ki_tutorial = 0.001` is `Ki = 0.1 s⁻²` at 100 Hz (the default here), `0.2857 s⁻²` at BROAD's
//! 285.714 Hz, `0.5 s⁻²` at 500 Hz; [`MahonyParams::from_tutorial`] does the conversion.
//!
//! # Discretization
//!
//! `v̂` and the heading error are evaluated at the gyro prediction `q⁻ = propagate(q_{k−1}, ω − b̂, T)`,
//! the attitude at the time the accelerometer and magnetometer sample was taken; then
//! `q_k = propagate(q_{k−1}, ω_c, T)`. The tutorial (and the usual C implementations) evaluate them
//! at `q_{k−1}`, which compares the estimate with a measurement one sample newer: the filter then
//! settles about one sample behind the truth (measured during development on a 0.94 rad/s
//! constant-rate rotation at 100 Hz, 9D, default gains: 0.55° steady error; with the prediction
//! the error is at rounding level, asserted in `tests/filter_static.rs`). The extra
//! propagation is skipped when no sensor corrects. As `T → 0` both forms are Mahony's
//! continuous-time filter.
//!
//! # Heading-only magnetometer correction
//!
//! Mahony's paper feeds the magnetometer through the same cross product as the accelerometer,
//! which lets a magnetic disturbance tilt the attitude. Here only the horizontal component of the
//! measured field in the navigation frame is used: `α` is the angle about the nav up axis from
//! that component to magnetic north ([`super::common::heading_error`]) and the correction
//! `e_m = |m_h|²·sin α · v̂` (`m_h` the horizontal part of the unit field in the nav frame,
//! `|m_h| = cos(dip)`) is a rotation about the (estimated) vertical, so the magnetometer can change
//! the heading and nothing else. The factor `|m_h|²` makes it exactly the vertical component of
//! the paper's `m̂ × m̂_ref` (with the reference `m̂_ref` built from the measured dip, as usual):
//! the heading gain is Mahony's, `Kp·cos²(dip)` (≈ 0.26 s⁻¹ at a 69° dip), and only the tilting
//! horizontal components are dropped. Without the factor the heading loop would be `1/cos²(dip)`
//! times faster than the paper's (≈ 8× at 69°), and noisier: on the 30 BROAD trials the 9D
//! total RMSE with `--ki 0.001` was 14.58° without it (docs/accuracy.md history). Without a declination the heading is referenced to magnetic north
//! (ENU y axis = magnetic north); with `declination_rad` set, to true north.
//!
//! # Closed loop (small errors, one axis)
//!
//! The error dynamics are `ë + Kp·ė + Ki·e = 0`: with Kp = 2 s⁻¹ and Ki = 0.1 s⁻² the poles are at
//! −0.05 s⁻¹ and −1.95 s⁻¹ (attitude time constant ≈ 0.5 s, bias learning ≈ 20 s).

use super::common;
use super::complementary::{Aiding, Complementary, ComplementaryState, Correction};
use super::{CommonParams, Status};
use crate::{ParamError, Real, StateError, Vec3};

/// Tuning of [`Mahony`] (independent of the sample rate). All fields are public; check them with
/// [`MahonyParams::validate`] (the constructor does).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct MahonyParams<T> {
    /// Proportional gain `Kp`, s⁻¹ (rad/s of correction per unit vector error `‖e‖ = sin(angle)`).
    /// Larger: faster convergence to the accelerometer, more noise and acceleration leak-through.
    /// Default 2.0 (the tutorial's). `≥ 0`.
    pub kp: T,
    /// Integral gain `Ki`, s⁻² (bias rate of change per unit error). 0 turns bias learning off.
    /// Default 0.1 = the tutorial's 0.001 per sample at 100 Hz (`Ki = Ki_tutorial · f_s`). `≥ 0`.
    pub ki: T,
    /// Weight `k_m` of the heading (magnetometer) error relative to the tilt error (Mahony's
    /// `k_i` weights). Dimensionless, default 1.0. `≥ 0`.
    pub mag_weight: T,
    /// Anti-windup: each component of the bias estimate is clamped to `±bias_limit_rad_s`, rad/s.
    /// Default 0.1745 (10°/s, above a MEMS gyro's turn-on bias). `≥ 0`.
    pub bias_limit_rad_s: T,
    /// Fast initial convergence: `Kp` used for the first `common.init_period_s` seconds after
    /// initialization (bias learning is frozen meanwhile), s⁻¹. Default 10.0. `≥ 0`.
    pub init_kp: T,
    /// The options every filter has (magnetometer use, declination, gravity, acceleration
    /// gate, fast-convergence period, propagation, sensor limits).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub common: CommonParams<T>,
}

impl<T: Real> MahonyParams<T> {
    /// The tutorial's tuning at a sample rate: `Kp = 2.0 s⁻¹`, `Ki = 0.001 · rate_hz s⁻²`
    /// (the tutorial adds `0.001·e` per sample), everything else default.
    ///
    /// ```
    /// use attitude::filter::mahony::MahonyParams;
    /// let p = MahonyParams::<f64>::from_tutorial(285.714);
    /// assert!((p.ki - 0.285714).abs() < 1e-12 && p.kp == 2.0);
    /// ```
    pub fn from_tutorial(rate_hz: T) -> Self {
        Self {
            kp: T::lit(2.0),
            ki: Self::ki_from_per_sample(T::lit(0.001), rate_hz),
            ..Self::default()
        }
    }

    /// The former name of [`Self::from_tutorial`], kept for existing callers.
    #[deprecated(note = "renamed to `from_tutorial`")]
    pub fn from_seed(rate_hz: T) -> Self {
        Self::from_tutorial(rate_hz)
    }

    /// Converts a per-sample integral gain (`b += Ki_tutorial·e` each sample) to `Ki` in s⁻²:
    /// `Ki = Ki_tutorial · rate_hz`.
    pub fn ki_from_per_sample(ki_per_sample: T, rate_hz: T) -> T {
        ki_per_sample * rate_hz
    }

    /// Checks every field's range: the common block ([`CommonParams::validate`]), then the
    /// gains (see the field docs).
    ///
    /// ```
    /// use attitude::filter::mahony::MahonyParams;
    /// assert!(MahonyParams::<f32>::default().validate().is_ok());
    /// let bad = MahonyParams { kp: -1.0_f32, ..Default::default() };
    /// assert_eq!(bad.validate().unwrap_err().name, "kp");
    /// ```
    pub fn validate(&self) -> Result<(), ParamError> {
        self.common.validate()?;
        common::check_ge("kp", self.kp, 0.0, "finite and >= 0")?;
        common::check_ge("ki", self.ki, 0.0, "finite and >= 0")?;
        common::check_ge("mag_weight", self.mag_weight, 0.0, "finite and >= 0")?;
        common::check_ge(
            "bias_limit_rad_s",
            self.bias_limit_rad_s,
            0.0,
            "finite and >= 0",
        )?;
        common::check_ge("init_kp", self.init_kp, 0.0, "finite and >= 0")?;
        Ok(())
    }
}

impl<T: Real> Default for MahonyParams<T> {
    fn default() -> Self {
        Self {
            kp: T::lit(2.0),
            ki: T::lit(0.1),
            mag_weight: T::one(),
            bias_limit_rad_s: T::lit(0.1745),
            init_kp: T::lit(10.0),
            common: CommonParams::default(),
        }
    }
}

/// Everything of [`Mahony`] that changes per sample; [`Mahony::state`] / [`Mahony::set_state`]
/// round-trip it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MahonyState<T: Real> {
    /// The skeleton's state: attitude, initialization flags, time since initialization.
    pub core: ComplementaryState<T>,
    /// Estimated gyro bias `b̂` (measured rate − true rate), body frame, rad/s.
    pub gyr_bias_rad_s: Vec3<T>,
}

/// Mahony's PI complementary filter (see the [module docs](self) for the equations).
///
/// ```
/// use attitude::{Vec3, filter::{ImuSample, OrientationFilter, Status, mahony::{Mahony, MahonyParams}}};
/// let mut f = Mahony::<f64>::new(MahonyParams::default()).unwrap();
/// let s = ImuSample {
///     dt_s: 0.01,
///     gyr_rad_s: Vec3::zeros(),
///     acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)),
///     mag: Some(Vec3::new(0.0, 20.0, -40.0)),
/// };
/// let st = f.update(&s);
/// assert!(st.contains(Status::INITIALIZED | Status::ACC_USED | Status::MAG_USED));
/// assert!(f.attitude().angle() < 1e-12); // identity: level, body x east, y magnetic north
/// ```
pub type Mahony<T> = Complementary<T, MahonyParams<T>>;

impl<T: Real> Mahony<T> {
    /// The full state.
    pub fn state(&self) -> MahonyState<T> {
        let (core, b) = self.parts();
        MahonyState {
            core: *core,
            gyr_bias_rad_s: *b,
        }
    }

    /// Sets the state as given (for [`super::multi`], which keeps it valid).
    pub(crate) fn set_state_unchecked(&mut self, s: MahonyState<T>) {
        self.set_parts(s.core, s.gyr_bias_rad_s);
    }

    /// Restores a state from [`Self::state`] under the restore policy ([`crate::filter`],
    /// "Saving and restoring a state"): refused (`Err`, the filter unchanged) when a number is
    /// not finite or the attitude is not a rotation ([`ComplementaryState::restorable`]);
    /// otherwise restored, the bias clamped to the anti-windup box.
    pub fn set_state(&mut self, state: MahonyState<T>) -> Result<(), StateError> {
        if !common::is_finite3(&state.gyr_bias_rad_s) {
            return Err(StateError::NON_FINITE);
        }
        let core = state.core.restorable()?;
        let b = common::clamp_box(&state.gyr_bias_rad_s, self.params().bias_limit_rad_s);
        self.set_parts(core, b);
        Ok(())
    }

    /// The estimated gyro bias `b̂` (measured − true rate), body frame, rad/s.
    pub fn gyr_bias_rad_s(&self) -> Vec3<T> {
        *self.parts().1
    }
}

/// Mahony's correction for the [skeleton](super::complementary): the PI law on the vector error, with
/// the gyro bias `b̂` as the filter's own state.
impl<T: Real> Correction<T> for MahonyParams<T> {
    type Extra = Vec3<T>;

    fn common(&self) -> &CommonParams<T> {
        &self.common
    }

    fn check(&self) -> Result<(), ParamError> {
        self.validate()
    }

    /// `ω − b̂ₖ`.
    #[inline]
    fn predicted_rate(&self, bias: &Vec3<T>, gyr_rad_s: &Vec3<T>) -> Vec3<T> {
        gyr_rad_s - bias
    }

    /// `Kp·e` (the fast phase's `init_kp`), after the integral step `b̂ ← clamp(b̂ − Ki·e·T)`
    /// (frozen in the fast phase); zero when no sensor corrects.
    #[inline]
    fn correction(&self, bias: &mut Vec3<T>, x: &Aiding<'_, T>, st: &mut Status) -> Vec3<T> {
        let q = x.q_pred;
        let v_hat = crate::rotation::up_in_body(q);
        let mut e = Vec3::zeros();
        if let Some(a) = x.acc_unit {
            e += a.cross(&v_hat);
            st.insert(Status::ACC_USED);
        }
        if let Some(m) = x.mag_unit {
            // Weighted |m_h|²: the vertical component of Mahony's m̂ × m̂_ref (see the module
            // docs), so the heading gain is the paper's.
            let h = q * m;
            match common::heading_error_of(&h, x.north_nav) {
                Some((sin_a, _)) => {
                    let hn2 = h.x * h.x + h.y * h.y;
                    e += v_hat * (sin_a * hn2 * self.mag_weight);
                    st.insert(Status::MAG_USED);
                }
                None => st.insert(Status::MAG_ZERO),
            }
        }
        if !(st.contains(Status::ACC_USED) || st.contains(Status::MAG_USED)) {
            return Vec3::zeros();
        }
        if !x.fast {
            let b = *bias - e * (self.ki * x.dt_s);
            *bias = common::clamp_box(&b, self.bias_limit_rad_s);
        }
        e * if x.fast { self.init_kp } else { self.kp }
    }
}

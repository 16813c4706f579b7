//! Everything [`Robust`](super::Robust) changes per sample; `Copy`, so it can be saved and
//! restored ([`Robust::state`](super::Robust::state), [`Robust::set_state`](super::Robust::set_state)).
//!
//! The state is the attitude's three parts and the inclination low-pass, then one sub-state per
//! concept, each defined in the file of its concept. With the `serde` feature the sub-states are
//! flattened under their historical names (one flat record, as before the split), so a saved
//! state keeps loading.

use super::bias::BiasFilter;
use super::gate::AccGate;
pub use super::mag::MagState;
use super::mag_delay::MagDelay;
use super::motion::MotionBias;
use super::recovery::Recovery;
use super::rest::RestDetector;
use super::uncertainty::Uncertainty;
use crate::filter::common::is_finite3;
use crate::filter::ClipDetector;
use crate::{Quat, Real, Vec3};

/// The filter state. Frames: `B` body, `I` the almost-inertial frame of the gyro strapdown
/// integration, `E'` the earth frame up to heading, `E` the earth (navigation, ENU) frame.
/// The attitude is `q_E_B = Rz(δ) ⊗ q_E'_I ⊗ q_I_B`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobustState<T: Real> {
    /// `q_I_B`: strapdown integration of the bias-corrected gyro ([`strapdown`](super::strapdown)).
    pub q_i_b: Quat<T>,
    /// `q_E'_I`: the inclination correction (rotations about horizontal axes only,
    /// [`inclination`](super::inclination)).
    pub q_e1_i: Quat<T>,
    /// `δ`: the heading correction about the vertical, rad (`E ← E'`, [`mag`](super::mag)).
    pub delta_rad: T,
    /// The accelerometer low-pass output, in `I`, m/s².
    pub acc_lp_i: Vec3<T>,
    /// Its time derivative (the filter's second state), in `I`, m/s³.
    pub acc_lp_rate_i: Vec3<T>,
    /// Accelerometer samples used so far (saturating; drives the start-up running mean).
    pub acc_n: u32,
    /// Time of accelerometer data used so far (saturating at a large value), s.
    pub acc_time_s: T,
    /// The accelerometer has initialized the inclination.
    pub acc_initialized: bool,
    /// The bias-corrected, unscaled rate of the last valid gyro sample `ω_m − b`, rad/s.
    pub last_w_m_rad_s: Vec3<T>,
    /// The last bias-corrected gyro sample, rad/s (magnetometer latency compensation).
    pub last_w_rad_s: Vec3<T>,
    /// Norm of the last bias-corrected gyro sample, rad/s.
    pub last_rate_rad_s: T,
    /// A valid gyro row has been seen (`last_w_rad_s` holds its rate).
    pub has_rate: bool,
    /// Nominal step: running mean of the steps that were not gaps, s (0: none yet).
    pub dt_nominal_s: T,
    /// The gyro's bias and scale-factor error ([`bias`](super::bias)).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub bias: BiasFilter<T>,
    /// The motion-bias measurement's low-passes and open block ([`motion`](super::motion)).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub motion: MotionBias<T>,
    /// Rest detection ([`rest`](super::rest)).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub rest: RestDetector<T>,
    /// The current recovery ([`recovery`](super::recovery)).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub recovery: Recovery<T>,
    /// The accelerometer gate ([`gate`](super::gate)).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub gate: AccGate<T>,
    /// Magnetometer part ([`mag`](super::mag)).
    pub mag: MagState<T>,
    /// Error variances of inclination and heading (the reported 1σ).
    pub unc: Uncertainty<T>,
    /// Online estimate of the magnetometer's latency.
    pub mag_delay: MagDelay<T>,
    /// The accelerometer's clipping at a range nobody gave
    /// ([`ClipDetector`], [`inclination`](super::inclination)).
    pub acc_clip: ClipDetector<T>,
}

impl<T: Real> RobustState<T> {
    /// The state right after construction: identity attitude, zero bias with covariance
    /// `σ_init²·I`, zero scale-factor error with variance `σ_k²`, nothing initialized.
    pub fn initial(bias_sigma_init_rad_s: T, gyr_scale_error_sigma: T) -> Self {
        let z = Vec3::zeros();
        Self {
            q_i_b: Quat::identity(),
            q_e1_i: Quat::identity(),
            delta_rad: T::zero(),
            acc_lp_i: z,
            acc_lp_rate_i: z,
            acc_n: 0,
            acc_time_s: T::zero(),
            acc_initialized: false,
            last_w_m_rad_s: z,
            last_w_rad_s: z,
            last_rate_rad_s: T::zero(),
            has_rate: false,
            dt_nominal_s: T::zero(),
            bias: BiasFilter::initial(bias_sigma_init_rad_s, gyr_scale_error_sigma),
            motion: MotionBias::initial(),
            rest: RestDetector::initial(),
            recovery: Recovery::initial(),
            gate: AccGate::initial(),
            mag: MagState::default(),
            unc: Uncertainty::initial(),
            mag_delay: MagDelay::new(),
            acc_clip: ClipDetector::default(),
        }
    }

    /// `true` when every float in the state is finite.
    pub fn is_finite(&self) -> bool {
        let q = |q: &Quat<T>| [q.w, q.i, q.j, q.k].iter().all(|c| c.is_finite_val());
        q(&self.q_i_b)
            && q(&self.q_e1_i)
            && self.delta_rad.is_finite_val()
            && is_finite3(&self.acc_lp_i)
            && is_finite3(&self.acc_lp_rate_i)
            && self.acc_time_s.is_finite_val()
            && is_finite3(&self.last_w_m_rad_s)
            && is_finite3(&self.last_w_rad_s)
            && self.last_rate_rad_s.is_finite_val()
            && self.dt_nominal_s.is_finite_val()
            && self.bias.is_finite()
            && self.motion.is_finite()
            && self.rest.is_finite()
            && self.recovery.is_finite()
            && self.gate.is_finite()
            && self.mag.is_finite()
            && self.unc.is_finite()
            && self.mag_delay.is_finite()
            && self.acc_clip.is_finite()
    }
}

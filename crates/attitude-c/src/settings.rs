//! The settings structs of the C API and their conversion into the core's parameters: one
//! function per filter ([`robust_params`], [`mahony_params`], [`madgwick_params`]) plus one for the
//! block every filter shares ([`common_params`], the core's `CommonParams`), so a change of the core's parameter types is
//! adapted here and nowhere else. C has no `Option`: a value of 0 means "off"/"none" where the
//! core takes `None` (documented per field).

use attitude::filter::common::Propagation;
use attitude::filter::madgwick::MadgwickParams;
use attitude::filter::mahony::MahonyParams;
use attitude::filter::robust::RobustParams;
use attitude::filter::{CommonParams, SensorLimits};
use attitude::Real;

/// `AttCommonSettings.propagation`: first-order Runge-Kutta (the tutorial's update).
pub const ATT_PROPAGATION_RK1: u32 = 0;
/// `AttCommonSettings.propagation`: second-order Runge-Kutta (Heun).
pub const ATT_PROPAGATION_RK2: u32 = 1;
/// `AttCommonSettings.propagation`: fourth-order Runge-Kutta.
pub const ATT_PROPAGATION_RK4: u32 = 2;
/// `AttCommonSettings.propagation`: exponential map, exact for a constant rate (default).
pub const ATT_PROPAGATION_EXP: u32 = 3;

/// Full-scale ranges of the sensors, per axis; a reading at or beyond 0.98 × full scale counts
/// as clipped (`ATT_STATUS_GYR_SATURATED`, `ATT_STATUS_ACC_SATURATED`). 0 = no limit.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttSensorLimits<T> {
    /// Gyro full scale, rad/s. Default 2000 °/s = 34.907 rad/s.
    pub gyr_full_scale_rad_s: T,
    /// Accelerometer full scale, m/s². Default 16 g = 156.91 m/s².
    pub acc_full_scale_m_s2: T,
    /// Magnetometer full scale, in the unit of the samples. Default 0 (none).
    pub mag_full_scale: T,
}

/// The options every filter has.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttCommonSettings<T> {
    /// Use the magnetometer when a sample has one (9D); `false`: heading from the gyro only (6D).
    /// Default `true`.
    pub use_mag: bool,
    /// Magnetic declination, rad, east positive; the heading is then referenced to true north.
    /// Default 0 (magnetic north on the navigation y axis).
    pub declination_rad: T,
    /// Specific-force norm at rest, m/s². Default 9.81.
    pub gravity_m_s2: T,
    /// Accelerometer rejection: skip it when `|‖a‖ − g|` exceeds this, m/s². Default 0 (off).
    pub acc_rejection_m_s2: T,
    /// Fast initial convergence for this many seconds after initialization. Default 0 (off).
    pub init_period_s: T,
    /// Attitude propagation, `ATT_PROPAGATION_*`. Default `ATT_PROPAGATION_EXP`.
    pub propagation: u32,
    /// Full-scale ranges of the sensors.
    pub limits: AttSensorLimits<T>,
    /// Recovery after a saturated gyro sample (and, robust filter, after a data gap that left the
    /// attitude uncertain), s: Mahony and Madgwick then converge with their fast-convergence
    /// gains (`init_kp`, `init_beta_rad_s`), the robust filter with its recovery time constants,
    /// for at least this long (`ATT_STATUS_RECOVERING`). `>= 0`. Default 2.0.
    pub recovery_time_s: T,
}

/// Settings of the robust filter (the default filter; docs/robust_filter.md). The remaining
/// parameters of the core keep their defaults.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttRobustSettings<T> {
    /// The options every filter has.
    pub common: AttCommonSettings<T>,
    /// Time constant of the accelerometer low-pass in the almost-inertial frame, s. Default 3.0.
    pub tau_acc_s: T,
    /// Time constant of the heading correction from the magnetometer, s. Default 9.0.
    pub tau_mag_s: T,
    /// Magnetometer latency behind the gyro, s (|d| ≤ 1). Default 0.
    pub mag_delay_s: T,
    /// Prior 1σ of the magnetometer latency, s: > 0 estimates the latency online with
    /// `mag_delay_s` as the prior mean; 0 keeps `mag_delay_s` fixed. Default 0.01.
    pub mag_delay_sigma_s: T,
    /// Estimate the gyro bias while moving (from the accelerometer). Default `true`.
    pub motion_bias_estimation: bool,
    /// Estimate the gyro bias at rest. Default `true`.
    pub rest_bias_estimation: bool,
    /// Reject disturbed magnetic field samples. Default `true`.
    pub mag_dist_rejection: bool,
    /// Initial standard deviation of the gyro bias, rad/s. Default 2 °/s (an uncalibrated MEMS
    /// gyro's zero-rate offset; 0.5 °/s for one calibrated before use).
    pub bias_sigma_init_rad_s: T,
    /// Prior 1σ of the gyro's scale-factor error per axis, estimated in motion (0: off).
    /// Default 0.002.
    pub gyr_scale_error_sigma: T,
    /// Rest detection: gyro deviation threshold, rad/s. Default 2 °/s.
    pub rest_th_gyr_rad_s: T,
    /// Rest detection: accelerometer deviation threshold, m/s². Default 0.5.
    pub rest_th_acc_m_s2: T,
    /// Largest time step accepted, s (a larger `dt` is a data gap: `ATT_STATUS_DT_INVALID`).
    /// Default 1.0.
    pub max_dt_s: T,
    /// Accelerometer gate: a specific force that leaves the inclination low-pass faster than
    /// gyro drift can, with a one-way velocity change and displacement beyond a hand's (2 m/s,
    /// 2 m), is linear acceleration the gyro does not confirm: the inclination is rewound to the
    /// start of the disagreement and held until the velocity has come back, for at most 6 s.
    /// Default `true` (it closes on none of BROAD's hand-held trials; docs/robustness.md);
    /// `false` is VQF's design, every sample into the low-pass.
    pub acc_gate: bool,
    /// Estimate the bias component about the vertical from the magnetometer's heading while the
    /// field is undisturbed. Default `true`.
    pub mag_bias_estimation: bool,
    /// Largest gyro bias considered possible (the estimate's clip), rad/s. Default 6 °/s.
    pub bias_clip_rad_s: T,
    /// The longest the magnetometer is rejected in one piece, s; then its reference re-learns
    /// from the current field (used at half gain, `ATT_STATUS_MAG_USED | ATT_STATUS_MAG_REJECTED`,
    /// while that field is steady in the earth frame). Default 20.
    pub mag_max_rejection_s: T,
    /// A closed accelerometer gate reopens after this long of agreement with the held
    /// estimate, s. Default 1.
    pub acc_gate_agree_time_s: T,
}

/// Settings of Mahony's PI complementary filter (the tutorial's).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttMahonySettings<T> {
    /// The options every filter has.
    pub common: AttCommonSettings<T>,
    /// Proportional gain Kp, 1/s. Default 2.0 (the tutorial's).
    pub kp: T,
    /// Integral gain Ki, 1/s² (the tutorial's 0.001 per sample at 100 Hz = 0.1). Default 0.1.
    pub ki: T,
    /// Weight of the heading error relative to the tilt error. Default 1.0.
    pub mag_weight: T,
    /// Anti-windup: each bias component is clamped to ± this, rad/s. Default 0.1745 (10 °/s).
    pub bias_limit_rad_s: T,
    /// Kp during the fast initial convergence (`common.init_period_s`), 1/s. Default 10.
    pub init_kp: T,
}

/// Settings of Madgwick's gradient-descent filter.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttMadgwickSettings<T> {
    /// The options every filter has.
    pub common: AttCommonSettings<T>,
    /// Gain β, rad/s. Default 0.1.
    pub beta_rad_s: T,
    /// β during the fast initial convergence (`common.init_period_s`), rad/s. Default 2.5.
    pub init_beta_rad_s: T,
}

/// Single-precision common settings.
pub type AttCommonSettingsF32 = AttCommonSettings<f32>;
/// Double-precision common settings.
pub type AttCommonSettingsF64 = AttCommonSettings<f64>;
/// Single-precision robust settings.
pub type AttRobustSettingsF32 = AttRobustSettings<f32>;
/// Double-precision robust settings.
pub type AttRobustSettingsF64 = AttRobustSettings<f64>;
/// Single-precision Mahony settings.
pub type AttMahonySettingsF32 = AttMahonySettings<f32>;
/// Double-precision Mahony settings.
pub type AttMahonySettingsF64 = AttMahonySettings<f64>;
/// Single-precision Madgwick settings.
pub type AttMadgwickSettingsF32 = AttMadgwickSettings<f32>;
/// Double-precision Madgwick settings.
pub type AttMadgwickSettingsF64 = AttMadgwickSettings<f64>;

/// 0 → `None` (the C convention for "off"), anything else → `Some` (validated by the core).
fn opt<T: Real>(x: T) -> Option<T> {
    (x != T::zero()).then_some(x)
}

fn unopt<T: Real>(x: Option<T>) -> T {
    x.unwrap_or_else(T::zero)
}

fn propagation(p: u32) -> Option<Propagation> {
    Some(match p {
        ATT_PROPAGATION_RK1 => Propagation::Rk1,
        ATT_PROPAGATION_RK2 => Propagation::Rk2,
        ATT_PROPAGATION_RK4 => Propagation::Rk4,
        ATT_PROPAGATION_EXP => Propagation::Exp,
        _ => return None,
    })
}

fn propagation_code(p: Propagation) -> u32 {
    match p {
        Propagation::Rk1 => ATT_PROPAGATION_RK1,
        Propagation::Rk2 => ATT_PROPAGATION_RK2,
        Propagation::Rk4 => ATT_PROPAGATION_RK4,
        Propagation::Exp => ATT_PROPAGATION_EXP,
    }
}

/// The common block with the core's defaults.
pub(crate) fn default_common<T: Real>() -> AttCommonSettings<T> {
    let c = CommonParams::<T>::default();
    AttCommonSettings {
        use_mag: c.use_mag,
        declination_rad: c.declination_rad,
        gravity_m_s2: c.gravity_m_s2,
        acc_rejection_m_s2: unopt(c.acc_rejection_m_s2),
        init_period_s: c.init_period_s,
        propagation: propagation_code(c.propagation),
        limits: AttSensorLimits {
            gyr_full_scale_rad_s: unopt(c.limits.gyr_full_scale_rad_s),
            acc_full_scale_m_s2: unopt(c.limits.acc_full_scale_m_s2),
            mag_full_scale: unopt(c.limits.mag_full_scale),
        },
        recovery_time_s: c.recovery_time_s,
    }
}

/// The core's common block (validated with the filter's parameters by its constructor), or
/// `None` when the propagation code is unknown.
pub(crate) fn common_params<T: Real>(c: &AttCommonSettings<T>) -> Option<CommonParams<T>> {
    Some(CommonParams {
        use_mag: c.use_mag,
        declination_rad: c.declination_rad,
        gravity_m_s2: c.gravity_m_s2,
        acc_rejection_m_s2: opt(c.acc_rejection_m_s2),
        init_period_s: c.init_period_s,
        propagation: propagation(c.propagation)?,
        limits: SensorLimits {
            gyr_full_scale_rad_s: opt(c.limits.gyr_full_scale_rad_s),
            acc_full_scale_m_s2: opt(c.limits.acc_full_scale_m_s2),
            mag_full_scale: opt(c.limits.mag_full_scale),
        },
        recovery_time_s: c.recovery_time_s,
    })
}

/// Robust settings with the core's defaults.
pub(crate) fn default_robust<T: Real>() -> AttRobustSettings<T> {
    let p = RobustParams::<T>::default();
    AttRobustSettings {
        common: default_common(),
        tau_acc_s: p.tau_acc_s,
        tau_mag_s: p.tau_mag_s,
        mag_delay_s: p.mag_delay_s,
        mag_delay_sigma_s: p.mag_delay_sigma_s,
        motion_bias_estimation: p.motion_bias_estimation,
        rest_bias_estimation: p.rest_bias_estimation,
        mag_dist_rejection: p.mag_dist_rejection,
        bias_sigma_init_rad_s: p.bias_sigma_init_rad_s,
        gyr_scale_error_sigma: p.gyr_scale_error_sigma,
        rest_th_gyr_rad_s: p.rest_th_gyr_rad_s,
        rest_th_acc_m_s2: p.rest_th_acc_m_s2,
        max_dt_s: p.max_dt_s,
        acc_gate: p.acc_gate,
        mag_bias_estimation: p.mag_bias_estimation,
        bias_clip_rad_s: p.bias_clip_rad_s,
        mag_max_rejection_s: p.mag_max_rejection_s,
        acc_gate_agree_time_s: p.acc_gate_agree_time_s,
    }
}

/// The core's robust parameters (not yet validated; the constructor does), or `None` when the
/// propagation code is unknown. The parameters without a C setting keep their defaults.
pub(crate) fn robust_params<T: Real>(s: &AttRobustSettings<T>) -> Option<RobustParams<T>> {
    Some(RobustParams {
        common: common_params(&s.common)?,
        tau_acc_s: s.tau_acc_s,
        tau_mag_s: s.tau_mag_s,
        mag_delay_s: s.mag_delay_s,
        mag_delay_sigma_s: s.mag_delay_sigma_s,
        motion_bias_estimation: s.motion_bias_estimation,
        rest_bias_estimation: s.rest_bias_estimation,
        mag_dist_rejection: s.mag_dist_rejection,
        bias_sigma_init_rad_s: s.bias_sigma_init_rad_s,
        gyr_scale_error_sigma: s.gyr_scale_error_sigma,
        rest_th_gyr_rad_s: s.rest_th_gyr_rad_s,
        rest_th_acc_m_s2: s.rest_th_acc_m_s2,
        max_dt_s: s.max_dt_s,
        acc_gate: s.acc_gate,
        mag_bias_estimation: s.mag_bias_estimation,
        bias_clip_rad_s: s.bias_clip_rad_s,
        mag_max_rejection_s: s.mag_max_rejection_s,
        acc_gate_agree_time_s: s.acc_gate_agree_time_s,
        ..RobustParams::default()
    })
}

/// Mahony settings with the core's defaults.
pub(crate) fn default_mahony<T: Real>() -> AttMahonySettings<T> {
    let p = MahonyParams::<T>::default();
    AttMahonySettings {
        common: default_common(),
        kp: p.kp,
        ki: p.ki,
        mag_weight: p.mag_weight,
        bias_limit_rad_s: p.bias_limit_rad_s,
        init_kp: p.init_kp,
    }
}

/// The core's Mahony parameters, or `None` when the propagation code is unknown.
pub(crate) fn mahony_params<T: Real>(s: &AttMahonySettings<T>) -> Option<MahonyParams<T>> {
    Some(MahonyParams {
        kp: s.kp,
        ki: s.ki,
        mag_weight: s.mag_weight,
        bias_limit_rad_s: s.bias_limit_rad_s,
        init_kp: s.init_kp,
        common: common_params(&s.common)?,
    })
}

/// Madgwick settings with the core's defaults.
pub(crate) fn default_madgwick<T: Real>() -> AttMadgwickSettings<T> {
    let p = MadgwickParams::<T>::default();
    AttMadgwickSettings {
        common: default_common(),
        beta_rad_s: p.beta_rad_s,
        init_beta_rad_s: p.init_beta_rad_s,
    }
}

/// The core's Madgwick parameters, or `None` when the propagation code is unknown.
pub(crate) fn madgwick_params<T: Real>(s: &AttMadgwickSettings<T>) -> Option<MadgwickParams<T>> {
    Some(MadgwickParams {
        beta_rad_s: s.beta_rad_s,
        init_beta_rad_s: s.init_beta_rad_s,
        common: common_params(&s.common)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C defaults are the core's defaults, field for field (a setting the C struct forgets to
    /// carry, or carries with another default, makes the round trip differ).
    #[test]
    fn defaults_round_trip_to_the_core_defaults() {
        assert_eq!(
            robust_params(&default_robust::<f64>()),
            Some(RobustParams::<f64>::default())
        );
        assert_eq!(
            robust_params(&default_robust::<f32>()),
            Some(RobustParams::<f32>::default())
        );
        assert_eq!(
            mahony_params(&default_mahony::<f64>()),
            Some(MahonyParams::<f64>::default())
        );
        assert_eq!(
            madgwick_params(&default_madgwick::<f32>()),
            Some(MadgwickParams::<f32>::default())
        );
    }

    /// `recovery_time_s` and `acc_gate` reach the core's parameters, and the core's validation
    /// (`ParamError`) refuses a bad `recovery_time_s` for every filter.
    #[test]
    fn recovery_time_and_acc_gate_are_forwarded_and_validated() {
        let mut r = default_robust::<f64>();
        assert!(r.acc_gate, "on by default, as in the core");
        r.acc_gate = false;
        r.common.recovery_time_s = 0.5;
        let p = robust_params(&r).unwrap();
        assert!(!p.acc_gate);
        assert_eq!(p.common.recovery_time_s, 0.5);
        assert!(p.validate().is_ok());
        let mut m = default_mahony::<f64>();
        m.common.recovery_time_s = 0.25;
        assert_eq!(mahony_params(&m).unwrap().common.recovery_time_s, 0.25);
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            r.common.recovery_time_s = bad;
            let e = robust_params(&r).unwrap().validate().unwrap_err();
            assert_eq!(e.name, "recovery_time_s");
            m.common.recovery_time_s = bad;
            let e = mahony_params(&m).unwrap().validate().unwrap_err();
            assert_eq!(e.name, "recovery_time_s");
        }
    }
}

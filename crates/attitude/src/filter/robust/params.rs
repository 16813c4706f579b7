//! Tuning of [`Robust`](super::Robust): physical time constants and sensor-noise levels,
//! independent of the sampling rate.

use crate::filter::common::{check_gt, check_within};
use crate::filter::CommonParams;
use crate::{ParamError, Real};

/// Parameters of [`Robust`](super::Robust). Every field is rate-independent (seconds, rad/s,
/// m/s², ratios); the per-sample gains are derived from them and `dt` in
/// [`Coefficients`](super::coeffs::Coefficients).
///
/// The defaults ([`RobustParams::default`]) are one global set chosen from sensor physics and the
/// reasoning of Laidig & Seel (VQF, Information Fusion 2023, arXiv:2203.17024, Sec. 3–4); see
/// `docs/robust_filter.md` for the table with the rationale of every value.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct RobustParams<T> {
    /// Time constant of the accelerometer low-pass filter in the almost-inertial frame, s.
    /// Larger: less sensitive to linear acceleration, slower removal of gyro-induced tilt.
    /// Default 3.0 s.
    pub tau_acc_s: T,
    /// Accelerometer time constant while rest is detected, s. At rest there is no linear
    /// acceleration, so the tilt accumulated in motion can be removed quickly. Default 1.0 s.
    pub tau_acc_rest_s: T,
    /// Time constant of the heading correction from the magnetometer, s. Larger: less
    /// sensitive to magnetic noise and short disturbances, slower heading correction.
    /// Default 9.0 s.
    pub tau_mag_s: T,

    /// Estimate the gyro bias in motion from the inclination correction. Default `true`.
    pub motion_bias_estimation: bool,
    /// Estimate the gyro bias at rest from the low-pass filtered gyro. Default `true`.
    pub rest_bias_estimation: bool,
    /// Estimate the bias component about the vertical from the heading correction while the
    /// magnetic field is undisturbed. Default `false`.
    pub mag_bias_estimation: bool,
    /// Initial standard deviation of the gyro bias, rad/s. Default 0.5°/s.
    pub bias_sigma_init_rad_s: T,
    /// Rate random walk of the gyro bias (in-run bias instability incl. temperature drift),
    /// rad/s/√s: the bias variance grows by `σ_rw²·dt` per step. Capped at
    /// `bias_sigma_init_rad_s`. Default 0.003 °/s/√s (0.03°/s after 100 s, 0.18°/s after 1 h).
    pub bias_rw_rad_s_sqrt_s: T,
    /// Largest gyro bias considered possible, rad/s; the estimate is clipped to it.
    /// Default 2°/s.
    pub bias_clip_rad_s: T,
    /// Noise of the motion bias measurement (the inclination-correction rate averaged over 1 s),
    /// rad/s. Default 0.1°/s.
    pub bias_sigma_motion_rad_s: T,
    /// Prior 1σ of the gyro's scale-factor error per body axis `k` (`ω_i = (1 + k_i)·(ω_m − b)_i`),
    /// dimensionless, estimated in motion with the bias from the inclination correction (a rate
    /// error proportional to the rate tilts the estimate as a bias does); each estimate is
    /// clipped to ±5σ. 0 disables it (the filter before it). Default 0.002 (0.2 %, the
    /// rate-proportional error of a calibrated MEMS gyro that the smoother's `gyr_scale_sigma`
    /// assumes; docs/robust_filter.md compares 0.5 % and 1 %).
    pub gyr_scale_error_sigma: T,
    /// Noise of the heading-based bias measurement (see `mag_bias_estimation`), rad/s.
    /// Default 0.2°/s.
    pub bias_sigma_mag_rad_s: T,
    /// Noise of the rest bias measurement (the low-pass filtered gyro averaged over 1 s), rad/s.
    /// Default 0.03°/s.
    pub bias_sigma_rest_rad_s: T,

    /// Rest detection: largest deviation of the gyro from its low-pass mean (and largest mean),
    /// rad/s. Default 2°/s.
    pub rest_th_gyr_rad_s: T,
    /// Rest detection: largest deviation of the accelerometer from its low-pass mean, m/s².
    /// Default 0.5 m/s².
    pub rest_th_acc_m_s2: T,
    /// Rest detection: time the thresholds must hold before rest is declared, s. Default 1.5 s.
    pub rest_min_time_s: T,
    /// Rest detection: time constant of the low-pass filters of gyro and accelerometer, s.
    /// Default 0.5 s.
    pub rest_filter_tau_s: T,

    /// Latency of the magnetometer relative to the gyro, s (internal filtering and output-data-rate
    /// delays; EKFs such as PX4's have the same parameter). Each magnetometer sample is rotated
    /// forward by the bias-corrected rate over this time, `m ← exp(−ω·d)·m`. Negative values
    /// (a lead) are allowed; the offline smoother uses them for its backward pass. Measure it with
    /// [`offline::estimate_mag_delay_s`](super::offline::estimate_mag_delay_s). Default 0 s.
    /// With `mag_delay_sigma_s > 0` this is the prior of the online estimate that replaces it.
    pub mag_delay_s: T,
    /// Prior 1σ of the magnetometer latency, s: > 0 estimates the latency online from the
    /// magnetometer and the gyro ([`mag_delay`](super::mag_delay), `ṁ = −ω(t − d) × m`), with
    /// `mag_delay_s` as the prior mean; 0 keeps `mag_delay_s` fixed. Within [0, 0.1] s.
    /// Default 0.01 s (MEMS magnetometers' output filters and data-rate delays are a few to
    /// ~20 ms).
    pub mag_delay_sigma_s: T,
    /// Reject the magnetometer when the field's norm or dip leaves the learned reference.
    /// Default `true`.
    pub mag_dist_rejection: bool,
    /// Time constant of the low-pass filter of the current field norm and dip, s. Default 0.05 s.
    pub mag_current_tau_s: T,
    /// Time constant with which the reference norm and dip follow the undisturbed field, s.
    /// Default 20 s.
    pub mag_ref_tau_s: T,
    /// Largest relative deviation of the field norm from the reference. Default 0.1.
    pub mag_norm_th: T,
    /// Largest deviation of the dip angle from the reference, rad. Default 10°.
    pub mag_dip_th_rad: T,
    /// Time the field must be back within the thresholds before it is used again, s.
    /// Default 0.5 s.
    pub mag_min_undisturbed_time_s: T,
    /// A steady disturbed field (norm and dip constant within the thresholds) observed for this
    /// long *while rotating* becomes the new reference, s. Default 20 s.
    pub mag_new_time_s: T,
    /// Before the first reference has been confirmed, a steady field becomes the reference after
    /// this time, s. Default 5 s.
    pub mag_new_first_time_s: T,
    /// Rotation rate above which the time towards a new reference counts, rad/s. A field fixed to
    /// the body changes norm/dip when the body rotates; a homogeneous one does not. Default 20°/s.
    pub mag_new_min_gyr_rad_s: T,
    /// After a disturbance, the heading gain is raised by this factor for
    /// `1/mag_rejection_factor` of the disturbance's duration, to remove the gyro drift
    /// accumulated meanwhile. Default 2.
    pub mag_rejection_factor: T,

    /// A recovery goes on (by 0.5 s at a time) while the tilt of the short-term mean specific
    /// force or the heading error seen by the magnetometer exceeds this, rad. Default 2°.
    pub recovery_end_rad: T,
    /// Longest recovery, s (under sustained linear acceleration the residual never falls).
    /// Default 20 s.
    pub recovery_max_time_s: T,
    /// Accelerometer time constant during a recovery, s. Default 0.4 s.
    pub tau_acc_recovery_s: T,
    /// Heading time constant during a recovery, s. Default 0.3 s.
    pub tau_mag_recovery_s: T,
    /// A step `dt` longer than this factor times the nominal step (a running mean of the
    /// steps) is a data gap: the gyro is integrated over it with the mean of the rates before
    /// and after it (trapezoidal rule). Default 1.5.
    pub gap_factor: T,
    /// A gap starts a recovery when its attitude uncertainty `|ω_after − ω_before|·dt/2` (the
    /// trapezoidal rule's error bound for a rate that changes monotonically) exceeds this, rad.
    /// Default 0.25°.
    pub gap_recovery_min_rad: T,
    /// Gate the accelerometer: a short-term mean of the specific force that disagrees with the
    /// inclination low-pass (linear acceleration the gyro does not confirm) for longer than
    /// `acc_gate_min_time_s`, with a velocity change and a displacement since it began beyond a
    /// hand's (`acc_gate_velocity_m_s`, `acc_gate_displacement_m`), rewinds the inclination to
    /// the start of the disagreement and holds it until the velocity has come back. Only the
    /// part of a disagreement that grew faster than gyro drift can (`acc_gate_drift_rad_s`)
    /// counts, so a tilt error from an unlearned bias is never locked in. Default `true`: a
    /// vehicle's linear accelerations last seconds, and with the 2 m displacement bound the gate
    /// closes on none of BROAD's hand-held trials (docs/robustness.md gives the numbers).
    pub acc_gate: bool,
    /// Time constant of the short-term mean of the specific force (in the almost-inertial
    /// frame) that the accelerometer gate compares with the inclination low-pass, s.
    /// Default 0.2 s.
    pub acc_gate_tau_s: T,
    /// Not used (deprecated, kept so that existing configurations, Python keywords and saved
    /// parameter sets still load; `attitude run --params` and Python warn when it is given):
    /// the gate used to compare with a reference mean of all samples of this delay, s; it now
    /// compares with the inclination low-pass's own output and rewinds it. Any value is
    /// accepted. Default 20 s.
    #[deprecated(
        note = "not used: the accelerometer gate compares with the inclination low-pass \
                         (RobustParams::DEPRECATED)"
    )]
    pub acc_gate_ref_tau_s: T,
    /// Accelerometer gate: largest angle between the short-term mean and the low-passed
    /// specific force, rad. In the gyro-propagated frame a true tilt error changes both alike;
    /// a difference is a direction change the gyro does not confirm — linear acceleration.
    /// Default 3°.
    pub acc_gate_angle_rad: T,
    /// Accelerometer gate: the bound grows by this fraction of the angle the gyro turned while
    /// samples were rejected (scale-factor and misalignment errors of a calibrated MEMS gyro
    /// are ~0.5–2 %). Default 0.02.
    pub acc_gate_scale_factor: T,
    /// Accelerometer gate: largest relative difference of their norms. Default 0.06.
    pub acc_gate_norm: T,
    /// Accelerometer gate: distance of the sensor from the rotation centre assumed for the
    /// specific force that rotations make there (`|ω|²·r + |ω̇|·r`, added to the allowed
    /// disagreement), m. A handheld or body-worn IMU turns about a joint a few cm to dm away.
    /// Default 0.1 m.
    pub acc_gate_lever_arm_m: T,
    /// The gate closes only after the disagreement has lasted this long, s: a hand-held or
    /// body-worn IMU's linear acceleration reverses within about a second (its velocity stays
    /// bounded) and the low-pass averages it out; a vehicle's lasts longer. Default 0.5 s.
    pub acc_gate_min_time_s: T,
    /// The gate closes only once the velocity change since the disagreement began,
    /// `|∫(f_I − LP(f_I)) dt|`, exceeds this (and the displacement `acc_gate_displacement_m`),
    /// m/s: a hand-held or body-worn IMU's velocity stays within a few m/s and reverses, and the
    /// low-pass averages its linear acceleration out; a vehicle's keeps growing. When the gate
    /// closes the inclination is rewound to the start of the disagreement (the samples taken
    /// while the velocity grew are undone); it opens again once the velocity change is back
    /// below a quarter of this and the means agree. Default 2 m/s.
    pub acc_gate_velocity_m_s: T,
    /// The gate closes only once the displacement since the disagreement began,
    /// `|∫∫(f_I − LP(f_I))|`, exceeds this too, m: a hand stays within an arm's reach (a
    /// standing adult's arm span is about 1.7 m, so one push, end to end of the reach, stays
    /// below 2 m). Default 2 m (it was 1 m: BROAD's vigorous hand pushes passed that, were
    /// rejected whole and cost 0.04° of inclination over the 30 trials; docs/robustness.md).
    pub acc_gate_displacement_m: T,
    /// After this long of continuous gating the gate opens (and stays open until the means
    /// agree again), s.
    /// Default 6 s.
    pub acc_gate_max_time_s: T,
    /// Accelerometer gate: the fastest the gyro's own drift can turn the almost-inertial frame,
    /// rad/s (the largest bias the filter admits, `bias_clip_rad_s`'s default; the
    /// scale-factor share `acc_gate_scale_factor·|ω|` is added). A tilt error that an unlearned
    /// bias builds moves the specific force away from the low-pass no faster than this, and the
    /// gate does not count that part of a disagreement (a linear acceleration's onset is faster:
    /// its jerk, not the gyro, moves the specific force). Default 2 °/s.
    pub acc_gate_drift_rad_s: T,
    /// Largest accepted time step, s; longer (and non-finite, or below 1 µs) are rejected as
    /// invalid (`common::dt_is_valid_up_to`, the one `dt` rule; the offline smoother takes the
    /// same bound). Default 1 s.
    pub max_dt_s: T,
    /// Largest plausible gyro norm, rad/s; larger readings are treated as invalid.
    /// Default 1000 rad/s.
    pub max_gyr_rad_s: T,
    /// Largest plausible accelerometer norm, m/s²; larger readings are treated as invalid.
    /// Default 10⁴ m/s².
    pub max_acc_m_s2: T,

    /// The options every filter has ([`CommonParams`]). In Robust: `use_mag` (`false`: the
    /// magnetometer of a sample is not used, 6D), `declination_rad` (the heading correction
    /// brings the field to `(sin δ, cos δ, 0)` instead of the nav y axis), `gravity_m_s2` and
    /// `acc_rejection_m_s2` (the same norm gate as the other filters, before the accelerometer
    /// enters the low-pass; off by default — the inertial-frame low-pass already rejects
    /// linear acceleration), `init_period_s` (the start-up running mean of the accelerometer,
    /// the fastest-converging unbiased average, lasts `max(τ_acc, init_period_s)`),
    /// `propagation` (the strapdown integration of `q_I_B`), `limits` (a gyro row at or beyond
    /// full scale, `GYR_SATURATED`, is replaced by the previous valid rate and starts a
    /// recovery; a saturated accelerometer or magnetometer row is not used, `ACC_SATURATED`).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub common: CommonParams<T>,
}

// The deprecated field is still set to its old default (its only use).
#[allow(deprecated)]
impl<T: Real> Default for RobustParams<T> {
    fn default() -> Self {
        let deg = core::f64::consts::PI / 180.0;
        Self {
            tau_acc_s: T::lit(3.0),
            tau_mag_s: T::lit(9.0),
            tau_acc_rest_s: T::lit(1.0),
            motion_bias_estimation: true,
            rest_bias_estimation: true,
            mag_bias_estimation: false,
            bias_sigma_init_rad_s: T::lit(0.5 * deg),
            bias_rw_rad_s_sqrt_s: T::lit(0.003 * deg),
            bias_clip_rad_s: T::lit(2.0 * deg),
            bias_sigma_motion_rad_s: T::lit(0.1 * deg),
            gyr_scale_error_sigma: T::lit(0.002),
            bias_sigma_mag_rad_s: T::lit(0.2 * deg),
            bias_sigma_rest_rad_s: T::lit(0.03 * deg),
            rest_th_gyr_rad_s: T::lit(2.0 * deg),
            rest_th_acc_m_s2: T::lit(0.5),
            rest_min_time_s: T::lit(1.5),
            rest_filter_tau_s: T::lit(0.5),
            mag_delay_s: T::zero(),
            mag_delay_sigma_s: T::lit(0.01),
            mag_dist_rejection: true,
            mag_current_tau_s: T::lit(0.05),
            mag_ref_tau_s: T::lit(20.0),
            mag_norm_th: T::lit(0.1),
            mag_dip_th_rad: T::lit(10.0 * deg),
            mag_min_undisturbed_time_s: T::lit(0.5),
            mag_new_time_s: T::lit(20.0),
            mag_new_first_time_s: T::lit(5.0),
            mag_new_min_gyr_rad_s: T::lit(20.0 * deg),
            mag_rejection_factor: T::lit(2.0),
            recovery_end_rad: T::lit(2.0 * deg),
            recovery_max_time_s: T::lit(20.0),
            tau_acc_recovery_s: T::lit(0.4),
            tau_mag_recovery_s: T::lit(0.3),
            gap_factor: T::lit(1.5),
            gap_recovery_min_rad: T::lit(0.25 * deg),
            acc_gate: true,
            acc_gate_tau_s: T::lit(0.2),
            acc_gate_angle_rad: T::lit(3.0 * deg),
            acc_gate_scale_factor: T::lit(0.02),
            acc_gate_ref_tau_s: T::lit(20.0),
            acc_gate_lever_arm_m: T::lit(0.1),
            acc_gate_norm: T::lit(0.06),
            acc_gate_min_time_s: T::lit(0.5),
            acc_gate_velocity_m_s: T::lit(2.0),
            acc_gate_displacement_m: T::lit(2.0),
            acc_gate_max_time_s: T::lit(6.0),
            acc_gate_drift_rad_s: T::lit(2.0 * deg),
            max_dt_s: T::lit(1.0),
            max_gyr_rad_s: T::lit(1000.0),
            max_acc_m_s2: T::lit(1e4),
            common: CommonParams::default(),
        }
    }
}

impl<T: Real> RobustParams<T> {
    /// The parameters that no longer do anything, with what to know about each: accepted
    /// and ignored (Rust: `#[deprecated]`; a `--params` file that sets one: a warning on
    /// stderr; Python: a `DeprecationWarning` when one is given as a keyword or in
    /// `params_file=`, and left out of `.params`).
    pub const DEPRECATED: &'static [(&'static str, &'static str)] = &[(
        "acc_gate_ref_tau_s",
        "not used: the accelerometer gate compares with the inclination low-pass (since the gate's rewind); the value is ignored",
    )];

    /// Checks the common block ([`CommonParams::validate`]), then that every time constant,
    /// threshold and noise level is finite and positive, that `mag_delay_s` is finite with
    /// `|mag_delay_s| ≤ 1 s` (negative delays, a lead, are allowed), and that the priors
    /// `mag_delay_sigma_s` (s) and `gyr_scale_error_sigma` are within `[0, 0.1]`.
    ///
    /// ```
    /// use attitude::filter::robust::RobustParams;
    /// assert!(RobustParams::<f64> { mag_delay_s: -0.02, ..Default::default() }.validate().is_ok());
    /// let e = RobustParams::<f64> { mag_delay_s: 2.0, ..Default::default() }.validate().unwrap_err();
    /// assert_eq!((e.name, e.requirement), ("mag_delay_s", "finite and within [-1, 1] s"));
    /// let e = RobustParams::<f64> { mag_delay_sigma_s: -0.01, ..Default::default() }.validate().unwrap_err();
    /// assert_eq!(e.name, "mag_delay_sigma_s");
    /// let e = RobustParams::<f64> { tau_acc_s: 0.0, ..Default::default() }.validate().unwrap_err();
    /// assert_eq!(e.name, "tau_acc_s");
    /// ```
    pub fn validate(&self) -> Result<(), ParamError> {
        self.common.validate()?;
        let fields = [
            (self.tau_acc_s, "tau_acc_s"),
            (self.tau_mag_s, "tau_mag_s"),
            (self.tau_acc_rest_s, "tau_acc_rest_s"),
            (self.bias_sigma_init_rad_s, "bias_sigma_init_rad_s"),
            (self.bias_rw_rad_s_sqrt_s, "bias_rw_rad_s_sqrt_s"),
            (self.bias_clip_rad_s, "bias_clip_rad_s"),
            (self.bias_sigma_motion_rad_s, "bias_sigma_motion_rad_s"),
            (self.bias_sigma_mag_rad_s, "bias_sigma_mag_rad_s"),
            (self.bias_sigma_rest_rad_s, "bias_sigma_rest_rad_s"),
            (self.rest_th_gyr_rad_s, "rest_th_gyr_rad_s"),
            (self.rest_th_acc_m_s2, "rest_th_acc_m_s2"),
            (self.rest_min_time_s, "rest_min_time_s"),
            (self.rest_filter_tau_s, "rest_filter_tau_s"),
            (self.mag_current_tau_s, "mag_current_tau_s"),
            (self.mag_ref_tau_s, "mag_ref_tau_s"),
            (self.mag_norm_th, "mag_norm_th"),
            (self.mag_dip_th_rad, "mag_dip_th_rad"),
            (
                self.mag_min_undisturbed_time_s,
                "mag_min_undisturbed_time_s",
            ),
            (self.mag_new_time_s, "mag_new_time_s"),
            (self.mag_new_first_time_s, "mag_new_first_time_s"),
            (self.mag_new_min_gyr_rad_s, "mag_new_min_gyr_rad_s"),
            (self.mag_rejection_factor, "mag_rejection_factor"),
            (self.recovery_end_rad, "recovery_end_rad"),
            (self.recovery_max_time_s, "recovery_max_time_s"),
            (self.tau_acc_recovery_s, "tau_acc_recovery_s"),
            (self.tau_mag_recovery_s, "tau_mag_recovery_s"),
            (self.gap_factor, "gap_factor"),
            (self.gap_recovery_min_rad, "gap_recovery_min_rad"),
            (self.acc_gate_tau_s, "acc_gate_tau_s"),
            (self.acc_gate_angle_rad, "acc_gate_angle_rad"),
            (self.acc_gate_scale_factor, "acc_gate_scale_factor"),
            (self.acc_gate_lever_arm_m, "acc_gate_lever_arm_m"),
            (self.acc_gate_norm, "acc_gate_norm"),
            (self.acc_gate_min_time_s, "acc_gate_min_time_s"),
            (self.acc_gate_velocity_m_s, "acc_gate_velocity_m_s"),
            (self.acc_gate_displacement_m, "acc_gate_displacement_m"),
            (self.acc_gate_max_time_s, "acc_gate_max_time_s"),
            (self.acc_gate_drift_rad_s, "acc_gate_drift_rad_s"),
            (self.max_dt_s, "max_dt_s"),
            (self.max_gyr_rad_s, "max_gyr_rad_s"),
            (self.max_acc_m_s2, "max_acc_m_s2"),
        ];
        check_within(
            "mag_delay_s",
            self.mag_delay_s,
            (-1.0, 1.0),
            "finite and within [-1, 1] s",
        )?;
        for (v, name) in fields {
            check_gt(name, v, 0.0, "finite and > 0")?;
        }
        check_within(
            "mag_delay_sigma_s",
            self.mag_delay_sigma_s,
            (0.0, 0.1),
            "finite and within [0, 0.1] s",
        )?;
        check_within(
            "gyr_scale_error_sigma",
            self.gyr_scale_error_sigma,
            (0.0, 0.1),
            "finite and within [0, 0.1]",
        )?;
        Ok(())
    }
}

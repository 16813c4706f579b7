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
    /// The motion bias measurement's noise is matched to its innovations (covariance matching,
    /// [`motion`](super::motion)): at least the white `bias_sigma_motion_rad_s`, more when the
    /// innovations of the last `4·τ_acc` carried more power than the bias uncertainty explains.
    /// Default `true`.
    pub motion_bias_noise_matching: bool,
    /// Estimate the gyro bias at rest from the low-pass filtered gyro. Default `true`.
    pub rest_bias_estimation: bool,
    /// Estimate the bias component about the vertical from the magnetometer's heading while the
    /// field is undisturbed (rejected samples teach nothing): the heading error the filter sees
    /// is the bias error integrated through the vertical since the heading correction last
    /// removed it, a measurement of the one component the inclination cannot see
    /// ([`mag`](super::mag)). Default `true` (`false` before: the vertical bias was learned only
    /// at rest, and a phone that is never still kept its raw gyro's offset about the vertical,
    /// a heading lag of `b·τ_mag`, 40° for 0.077 rad/s).
    pub mag_bias_estimation: bool,
    /// Initial standard deviation of the gyro bias, rad/s. Default 2°/s: the zero-rate offset
    /// of an uncalibrated consumer MEMS gyro (a phone's raw gyro, a flight controller before its
    /// calibration) is specified at ±1–5 °/s (BMI160 ±3, LSM6DSL ±3, MPU-6500 ±5 °/s, typical),
    /// the TyREX phones' measured 0.6–5.7 °/s; VQF's 0.5 °/s is for a gyro calibrated before use.
    /// A rest learns the bias in seconds whatever the prior; in motion without rest the prior
    /// sets how much of an offset the filter expects to find.
    pub bias_sigma_init_rad_s: T,
    /// Rate random walk of the gyro bias (in-run bias instability incl. temperature drift),
    /// rad/s/√s: the bias variance grows by `σ_rw²·dt` per step. Capped at
    /// `bias_sigma_init_rad_s`. Default 0.003 °/s/√s (0.03°/s after 100 s, 0.18°/s after 1 h).
    pub bias_rw_rad_s_sqrt_s: T,
    /// Largest gyro bias considered possible, rad/s; the estimate is clipped to it.
    /// Default 6 °/s: three prior σ (`bias_sigma_init_rad_s`, 2 °/s, the consumer parts'
    /// zero-rate tolerance), which takes the TyREX phones' 4.4–5.7 °/s raw offsets and issue
    /// 28's 0.1 rad/s (5.7 °/s) in (2 °/s before could not). Wider lets a sustained non-gravity
    /// force teach a false horizontal bias that the noise matching does not fully hold back:
    /// with 20 °/s (the MPU-6000/6050's ±20 °/s, the widest MEMS tolerance) the TyREX running
    /// files' 6D inclination was 8.2° against 5.5° (`broad_eval --data ../shared/data/tyrex
    /// --set bias_clip_dps=20`; docs/accuracy.md).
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
    /// Not used any more (kept so that existing configurations still load): the noise of the
    /// earlier heading-rate form of `mag_bias_estimation`, rad/s. Default 0.2°/s.
    pub bias_sigma_mag_rad_s: T,
    /// `mag_bias_estimation`: 1σ of the magnetometer's heading error, rad. Default 6° (the
    /// uncertainty model's heading noise, [`uncertainty`](super::uncertainty)).
    pub mag_bias_heading_sigma_rad: T,
    /// `mag_bias_estimation`: correlation time of that error, s (its white-equivalent variance
    /// per sample is `σ²·2τ/dt`). Default 5 s: indoors the field's direction changes over
    /// metres, which a walking person crosses in seconds, so the heading error is not white
    /// over the seconds that the bias is learned from (the uncertainty model's 1 s is for the
    /// reported σ).
    pub mag_bias_heading_tau_s: T,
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
    /// The longest the magnetometer is rejected in one piece, s: after this long judged
    /// disturbed, the reference re-learns from the current field (with `mag_ref_tau_s`) and the
    /// field is used at the gain `1/mag_rejection_factor` of the normal one, flagged
    /// `MAG_USED | MAG_REJECTED` until the field is back within the thresholds of the
    /// (re-learnt) reference. VQF does the same after its 60 s `magMaxRejectionTime`; a shorter
    /// bound because a heading held on the gyro alone drifts at the vertical bias error, and a
    /// phone's is learned from the magnetometer it rejects. Default 20 s.
    pub mag_max_rejection_s: T,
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
    /// agree again), s: the longest the accelerometer is ever rejected in one piece.
    /// Default 6 s.
    pub acc_gate_max_time_s: T,
    /// A closed gate reopens once the short-term mean has agreed with the held estimate (the
    /// gyro-propagated vertical) for this long, s, whatever the velocity change says: the
    /// bounded re-acquisition (issue 24). A hand's push and its return are seconds apart at
    /// most, so the return is still rejected with the push (the velocity rule); a vehicle's or a
    /// burst's velocity change never comes back. Default 1 s.
    pub acc_gate_agree_time_s: T,
    /// During a recovery, an accelerometer sample whose direction in the almost-inertial frame is
    /// farther than this from both the short-term mean and the low-pass is rejected
    /// (`ACC_REJECTED`), rad: no rotation the gyro allows explains it (a flipped or upside-down
    /// row, an impact), and the recovery's fast low-pass would take it at full weight. After a
    /// true attitude jump the short-term mean follows within its `acc_gate_tau_s`, and the
    /// samples are taken again. Default 30°.
    pub acc_outlier_rad: T,
    /// Detect an accelerometer that clips at a range nobody gave (`common.limits` at its
    /// defaults): a component pinned at its largest magnitude beyond 1.5 g, bit for bit, from
    /// its third occurrence on ([`ClipDetector`](crate::filter::ClipDetector)), is flagged
    /// `ACC_SATURATED` like a reading at a given full scale. `false`: only the given range
    /// counts (a log resampled or interpolated onto other stamps smears the pinned value, and
    /// needs the range given). Default `true`.
    pub acc_clip_detection: bool,
    /// Accelerometer gate: the least drift rate of the almost-inertial frame that the gate
    /// allows for, rad/s; the drift allowed is the larger of this and 3σ of the horizontal
    /// bias error (`√(tr P_b − uᵀP_b u)`, `u` the vertical in the body frame: what the bias
    /// filter does not yet know), plus the scale-factor share `acc_gate_scale_factor·|ω|`. A
    /// tilt error that an unlearned bias builds moves the specific force away from the low-pass
    /// no faster than the bias, and the gate does not count that part of a disagreement (a
    /// linear acceleration's onset is faster: its jerk, not the gyro, moves the specific
    /// force); with the default prior (2 °/s) an unlearned bias of up to 6 °/s is allowed for
    /// until the bias filter has learned it. Default 2 °/s.
    pub acc_gate_drift_rad_s: T,
    /// Accelerometer gate: how many σ of the horizontal bias error the drift envelope allows for
    /// (see `acc_gate_drift_rad_s`; 0: the fixed rate alone, the gate before 2026-12). Default 3.
    pub acc_gate_drift_sigmas: T,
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
    /// recovery; a clipped accelerometer row is flagged `ACC_SATURATED`, enters the low-pass
    /// with its clipped value and teaches the bias nothing ([`inclination`](super::inclination));
    /// a saturated magnetometer row is not used).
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
            motion_bias_noise_matching: true,
            rest_bias_estimation: true,
            mag_bias_estimation: true,
            bias_sigma_init_rad_s: T::lit(2.0 * deg),
            bias_rw_rad_s_sqrt_s: T::lit(0.003 * deg),
            bias_clip_rad_s: T::lit(6.0 * deg),
            bias_sigma_motion_rad_s: T::lit(0.1 * deg),
            gyr_scale_error_sigma: T::lit(0.002),
            bias_sigma_mag_rad_s: T::lit(0.2 * deg),
            mag_bias_heading_sigma_rad: T::lit(6.0 * deg),
            mag_bias_heading_tau_s: T::lit(5.0),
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
            mag_max_rejection_s: T::lit(20.0),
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
            acc_gate_drift_sigmas: T::lit(3.0),
            acc_gate_agree_time_s: T::lit(1.0),
            acc_outlier_rad: T::lit(30.0 * deg),
            acc_clip_detection: true,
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
            (
                self.mag_bias_heading_sigma_rad,
                "mag_bias_heading_sigma_rad",
            ),
            (self.mag_bias_heading_tau_s, "mag_bias_heading_tau_s"),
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
            (self.mag_max_rejection_s, "mag_max_rejection_s"),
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
            (self.acc_gate_agree_time_s, "acc_gate_agree_time_s"),
            (self.acc_outlier_rad, "acc_outlier_rad"),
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
        check_within(
            "acc_gate_drift_sigmas",
            self.acc_gate_drift_sigmas,
            (0.0, 10.0),
            "finite and within [0, 10]",
        )?;
        Ok(())
    }
}

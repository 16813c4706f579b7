//! The smoother's parameters: the noise densities and time-averaged bounds of the model
//! (`model.rs`), the priors of the constants, the covariance step. Every noise is a
//! density or a time-averaged value, so the model does not depend on the sampling rate
//! (docs/offline.md lists the rate dependence and the rationale of every default).

const DEG: f64 = core::f64::consts::PI / 180.0;

/// Parameters of the smoother. Every noise is a density or a time-averaged value, so the model
/// does not depend on the sampling rate (docs/offline.md lists the rate dependence).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SmootherParams {
    /// Gyro white noise (angle random walk), rad/s/√Hz.
    pub gyr_noise_rad_s_sqrt_hz: f64,
    /// Relative rate error (scale factor, misalignment, g-sensitivity), 1σ, dimensionless.
    pub gyr_scale_sigma: f64,
    /// Correlation time of that rate error, s.
    pub gyr_scale_tau_s: f64,
    /// Gyro bias random walk, rad/s/√s.
    pub bias_rw_rad_s_sqrt_s: f64,
    /// Initial gyro bias uncertainty, rad/s.
    pub bias_sigma_init_rad_s: f64,
    /// Accelerometer white noise incl. vibration, m/s²/√Hz.
    pub acc_noise_m_s2_sqrt_hz: f64,
    /// Timing error between the gyro and the accelerometer (sampling and filter delays), 1σ, s:
    /// the specific force is rotated with an attitude that is off by `ω·δt`, an acceleration
    /// error `|ω × f|·δt` in motion (zero at rest); process noise `(|ω × f|·δt)²·τ·dt` on the
    /// velocity. MEMS gyro and accelerometer low-pass filters differ in group delay by
    /// milliseconds (data sheets; per-axis offsets: Rehder et al., ICRA 2016).
    pub acc_sync_sigma_s: f64,
    /// Correlation time of that acceleration error, s.
    pub acc_sync_tau_s: f64,
    /// Velocity bound in motion: 1σ of the velocity averaged over `vel_tau_s`, m/s; with
    /// `vel_sigma_max_m_s` above it, the smallest bound of the search (the scale of hand-held
    /// motion).
    pub vel_sigma_m_s: f64,
    /// The largest velocity bound the smoother chooses from the log, m/s: from `vel_sigma_m_s`,
    /// the bound becomes `vel_sigma_rms_factor` times the RMS of the velocity it lets the filter
    /// estimate, until that settles, within `[vel_sigma_m_s, vel_sigma_max_m_s]`
    /// (docs/offline.md, "The velocity bound chosen from the log"); at most `vel_sigma_m_s`
    /// (e.g. 0) keeps `vel_sigma_m_s`.
    pub vel_sigma_max_m_s: f64,
    /// The chosen bound per RMS of the estimated velocity (per axis, in motion): 3 puts the
    /// velocity's usual excursions (a sinusoid's peak is 1.4× its RMS, a dash's 2–3×) within
    /// one σ of the bound, so that the bound does not pull them back through the tilt.
    pub vel_sigma_rms_factor: f64,
    /// The largest RMS per axis of the smoothed velocity (in motion, with the bound
    /// `vel_sigma_m_s`) of a hand-held or body-worn device, m/s: at most this, the bound stays
    /// `vel_sigma_m_s`; above it the log is a vehicle's and the bound is chosen from it. A device
    /// moves about its holder within an arm's reach and at walking pace (BROAD's trials: 0.5–0.8
    /// m/s; the demo's multirotor 1.45 m/s, the simulated car 2.7 m/s).
    pub vel_rms_hand_max_m_s: f64,
    /// Correlation time of the velocity, s.
    pub vel_tau_s: f64,
    /// Correlation time of a GNSS receiver's velocity error, s (> 0; 1 s): fixes closer than
    /// this are not independent (the receiver's tracking loops and its own filter smooth them),
    /// so a fix `Δt` after the one before stands for `R = σ²·τ/min(Δt, τ)`, the information of
    /// one fix per `τ` whatever the rate (the same rule as the velocity bound's `vel_tau_s`
    /// and the magnetometer's `mag_tau_s`). 10 Hz fixes of 0.1 m/s count as 0.32 m/s each.
    pub gnss_vel_tau_s: f64,
    /// Velocity 1σ at detected rest (zero-velocity update), m/s, as an average over `vel_tau_s`.
    pub rest_vel_sigma_m_s: f64,
    /// Magnetometer heading noise, 1σ, rad, averaged over `mag_tau_s`.
    pub mag_sigma_rad: f64,
    /// Correlation time of the magnetometer heading error, s.
    pub mag_tau_s: f64,
    /// Huber threshold, in standard deviations of the innovation.
    pub huber_k: f64,
    /// Initial inclination uncertainty, rad (per axis).
    pub tilt_sigma_init_rad: f64,
    /// Initial heading uncertainty with a magnetometer, rad.
    pub heading_sigma_init_rad: f64,
    /// Prior 1σ of the part of the gyro's scale-factor error `k` (`ω = (1 + k)∘(ω_m − b)`, per
    /// body axis) that the three axes share, a constant estimated per log (dimensionless).
    pub gyr_scale_error_sigma: f64,
    /// Prior 1σ of each axis's own part of `k` (the prior of `k` is
    /// `σ_k²·𝟙𝟙ᵀ + σ_axis²·I`); 0 makes it one common scale factor, both 0 disable the estimate.
    pub gyr_scale_axis_sigma: f64,
    /// Prior mean of the accelerometer's latency `d` relative to the gyro, s: the specific force
    /// of sample `k` was measured at `t_k − d` and is rotated with the attitude of that time.
    pub acc_delay_s: f64,
    /// Prior 1σ of that latency, s: `d` is a constant estimated per log (as `k`); 0 disables the
    /// estimate and keeps `acc_delay_s`.
    pub acc_delay_sigma_s: f64,
    /// Prior 1σ of the gravity the accelerometer measures, m/s² (a constant estimated per log,
    /// as `k` and `d`: local gravity through the accelerometer's scale and offset along the
    /// vertical; prior mean the online filter's rest gravity, else `common.gravity_m_s2`);
    /// 0 (the default) keeps the prior mean: with 0.3 m/s² BROAD's offline 6D total was 0.03°
    /// worse (`broad_eval --smoother --sset gravity_sigma=0.3`, 2026-12-25).
    pub gravity_sigma_m_s2: f64,
    /// Longest interval of one covariance step, s. Consecutive samples (same rest flag, valid
    /// `dt` and gyro) are combined into one step of the error-state model, `F = I + Σ E_j`,
    /// `Q = Σ Q_j` (first order in `dt`, the order of the per-sample `F`), and the measurements
    /// are applied once at the step's last sample with the noise of its duration (`R = σ²τ/Δt`,
    /// the same information per second); the nominal state is still integrated at every
    /// sample, and the samples inside a step get the smoothed error and σ of its end (applied to
    /// their own nominal state). 0 = a step per sample. Default 33 ms, 1/30 of the error model's
    /// shortest time constant (1 s): nine samples at 286 Hz, six at 200 Hz, three at 100 Hz and
    /// at 95 Hz, every sample below 60 Hz (docs/offline.md, "Covariance steps").
    pub cov_step_s: f64,
}

impl SmootherParams {
    /// Checks every parameter's range: the noises, the priors, their correlation times and
    /// `cov_step_s` finite and `≥ 0` (0 switches a term off, or makes a step per sample); the
    /// velocity bounds, the magnetometer's σ and τ, the Huber threshold and the initial
    /// uncertainties finite and `> 0` (they divide, or are the only information); the latency
    /// prior finite. [`smooth`](super::smooth) and [`smooth_log`](super::smooth_log) call it.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use crate::filter::common::{check_ge, check_gt};
        let ge0 = "finite and >= 0";
        for (name, v) in [
            ("gyr_noise_rad_s_sqrt_hz", self.gyr_noise_rad_s_sqrt_hz),
            ("gyr_scale_sigma", self.gyr_scale_sigma),
            ("gyr_scale_tau_s", self.gyr_scale_tau_s),
            ("bias_rw_rad_s_sqrt_s", self.bias_rw_rad_s_sqrt_s),
            ("bias_sigma_init_rad_s", self.bias_sigma_init_rad_s),
            ("acc_noise_m_s2_sqrt_hz", self.acc_noise_m_s2_sqrt_hz),
            ("acc_sync_sigma_s", self.acc_sync_sigma_s),
            ("acc_sync_tau_s", self.acc_sync_tau_s),
            ("gyr_scale_error_sigma", self.gyr_scale_error_sigma),
            ("gyr_scale_axis_sigma", self.gyr_scale_axis_sigma),
            ("acc_delay_sigma_s", self.acc_delay_sigma_s),
            ("gravity_sigma_m_s2", self.gravity_sigma_m_s2),
            ("vel_sigma_max_m_s", self.vel_sigma_max_m_s),
            ("vel_sigma_rms_factor", self.vel_sigma_rms_factor),
            ("vel_rms_hand_max_m_s", self.vel_rms_hand_max_m_s),
            ("cov_step_s", self.cov_step_s),
        ] {
            check_ge(name, v, 0.0, ge0)?;
        }
        let gt0 = "finite and > 0";
        for (name, v) in [
            ("vel_sigma_m_s", self.vel_sigma_m_s),
            ("vel_tau_s", self.vel_tau_s),
            ("gnss_vel_tau_s", self.gnss_vel_tau_s),
            ("rest_vel_sigma_m_s", self.rest_vel_sigma_m_s),
            ("mag_sigma_rad", self.mag_sigma_rad),
            ("mag_tau_s", self.mag_tau_s),
            ("huber_k", self.huber_k),
            ("tilt_sigma_init_rad", self.tilt_sigma_init_rad),
            ("heading_sigma_init_rad", self.heading_sigma_init_rad),
        ] {
            check_gt(name, v, 0.0, gt0)?;
        }
        if !self.acc_delay_s.is_finite() {
            return Err(crate::ParamError::new(
                "acc_delay_s",
                self.acc_delay_s,
                "finite",
            ));
        }
        Ok(())
    }
}

impl Default for SmootherParams {
    fn default() -> Self {
        Self {
            gyr_noise_rad_s_sqrt_hz: 0.05 * DEG,
            gyr_scale_sigma: 0.002,
            gyr_scale_tau_s: 1.0,
            bias_rw_rad_s_sqrt_s: 0.003 * DEG,
            bias_sigma_init_rad_s: 0.5 * DEG,
            acc_noise_m_s2_sqrt_hz: 0.02,
            acc_sync_sigma_s: 0.002,
            acc_sync_tau_s: 1.0,
            vel_sigma_m_s: 0.5,
            vel_sigma_max_m_s: 64.0,
            vel_sigma_rms_factor: 3.0,
            vel_rms_hand_max_m_s: 1.0,
            vel_tau_s: 1.0,
            gnss_vel_tau_s: 1.0,
            rest_vel_sigma_m_s: 0.01,
            mag_sigma_rad: 6.0 * DEG,
            mag_tau_s: 5.0,
            huber_k: 3.0,
            tilt_sigma_init_rad: 2.0 * DEG,
            heading_sigma_init_rad: 10.0 * DEG,
            gyr_scale_error_sigma: 0.01,
            gyr_scale_axis_sigma: 0.002,
            acc_delay_s: 0.0,
            acc_delay_sigma_s: 0.002,
            gravity_sigma_m_s2: 0.0,
            cov_step_s: 0.033,
        }
    }
}

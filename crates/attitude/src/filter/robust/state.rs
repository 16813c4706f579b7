//! Everything [`Robust`](super::Robust) changes per sample; `Copy`, so it can be saved and
//! restored ([`Robust::state`](super::Robust::state), [`Robust::set_state`](super::Robust::set_state)).

use crate::{Mat3, Quat, Real, Vec3};

/// The filter state. Frames: `B` body, `I` the almost-inertial frame of the gyro strapdown
/// integration, `E'` the earth frame up to heading, `E` the earth (navigation, ENU) frame.
/// The attitude is `q_E_B = Rz(δ) ⊗ q_E'_I ⊗ q_I_B`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RobustState<T: Real> {
    /// `q_I_B`: strapdown integration of the bias-corrected gyro.
    pub q_i_b: Quat<T>,
    /// `q_E'_I`: the inclination correction (rotations about horizontal axes only).
    pub q_e1_i: Quat<T>,
    /// `δ`: the heading correction about the vertical, rad (`E ← E'`).
    pub delta_rad: T,
    /// The accelerometer low-pass output, in `I`, m/s².
    pub acc_lp_i: Vec3<T>,
    /// Its time derivative (the filter's second state), in `I`, m/s³.
    pub acc_lp_rate_i: Vec3<T>,
    /// `C_E'B` passed through the same low-pass as the accelerometer: the Jacobian of the
    /// inclination-correction rate with respect to the bias error (see the motion bias update).
    pub c_lp: Mat3<T>,
    /// Its time derivative (the low-pass's second state), 1/s.
    pub c_lp_rate: Mat3<T>,
    /// Accelerometer samples used so far (saturating; drives the start-up running mean).
    pub acc_n: u32,
    /// Time of accelerometer data used so far (saturating at a large value), s.
    pub acc_time_s: T,
    /// The accelerometer has initialized the inclination.
    pub acc_initialized: bool,
    /// Gyro bias estimate, rad/s (body frame).
    pub bias_rad_s: Vec3<T>,
    /// Covariance of the gyro bias estimate, (rad/s)².
    pub bias_p: Mat3<T>,
    /// The gyro's scale-factor errors per body axis `k` (`ω_i = (1 + k_i)·(ω_m − b)_i`).
    pub gyr_scale_error: Vec3<T>,
    /// Covariance of `k`.
    pub gyr_scale_p: Mat3<T>,
    /// Covariance of the bias (rows) and `k` (columns), rad/s.
    pub gyr_scale_bias_cov: Mat3<T>,
    /// `LP{C_E'B·diag(ω_m − b)}`, low-passed as `c_lp` (the motion measurement's columns for
    /// `k`), rad/s.
    pub cw_lp: Mat3<T>,
    /// Rate state of that low-pass.
    pub cw_lp_rate: Mat3<T>,
    /// The bias-corrected, unscaled rate of the last valid gyro sample `ω_m − b`, rad/s.
    pub last_w_m_rad_s: Vec3<T>,
    /// Motion block (the accelerometer samples since the last motion update, see
    /// `MOTION_BLOCK_S`): its duration, s.
    pub blk_t_s: T,
    /// Its number of samples.
    pub blk_n: u32,
    /// `acc_n` at its last sample.
    pub blk_acc_n: u32,
    /// Its low-pass mode (0 start-up running mean, 1 motion, 2 rest, 3 recovery).
    pub blk_mode: u32,
    /// Its samples are motion-bias measurements.
    pub blk_motion: bool,
    /// `Σ dt·C_E'B` over the block, s.
    pub blk_c: Mat3<T>,
    /// `Σ dt·C_E'B·diag(ω_m − b)` over the block, rad.
    pub blk_cw: Mat3<T>,
    /// `Σ −c` over the block (x, y; the inclination corrections), rad.
    pub blk_z: Vec3<T>,
    /// Low-pass gyro for rest detection, rad/s.
    pub rest_gyr_lp: Vec3<T>,
    /// Low-pass accelerometer for rest detection, m/s².
    pub rest_acc_lp: Vec3<T>,
    /// Gyro samples seen by the rest detector (saturating).
    pub rest_gyr_n: u32,
    /// Accelerometer samples seen by the rest detector (saturating).
    pub rest_acc_n: u32,
    /// The last accelerometer sample was within the rest threshold.
    pub rest_acc_ok: bool,
    /// Time the rest thresholds have held, s.
    pub rest_time_s: T,
    /// Rest detected.
    pub rest: bool,
    /// The last bias-corrected gyro sample, rad/s (magnetometer latency compensation).
    pub last_w_rad_s: Vec3<T>,
    /// Norm of the last bias-corrected gyro sample, rad/s.
    pub last_rate_rad_s: T,
    /// A valid gyro row has been seen (`last_w_rad_s` holds its rate).
    pub has_rate: bool,
    /// Nominal step: running mean of the steps that were not gaps, s (0: none yet).
    pub dt_nominal_s: T,
    /// Remaining time of the current recovery, s (0: none).
    pub recovery_s: T,
    /// Time since the current (or last) recovery started, s.
    pub recovery_elapsed_s: T,
    /// Short-term mean of the specific force in `I` for the accelerometer gate, m/s².
    pub acc_gate_lp_i: Vec3<T>,
    /// Samples in the gate's mean (saturating).
    pub acc_gate_n: u32,
    /// Time the accelerometer has been gated without interruption, s.
    pub acc_gated_s: T,
    /// Time the short-term mean has disagreed with the reference without interruption, s.
    pub acc_disagree_s: T,
    /// Rotation angle the gyro integrated meanwhile, rad.
    pub acc_gated_rot_rad: T,
    /// Low-passed bias-corrected rate for the gate's rotation allowance, rad/s.
    pub acc_gate_w_lp: Vec3<T>,
    /// Low-passed rotation-induced specific force at the lever arm, m/s² (gate allowance).
    pub acc_gate_rot_m_s2: T,
    /// The gate may reject (false after it timed out, until the means agree again).
    pub acc_gate_armed: bool,
    /// The part of the gate's disagreement angle that gyro drift could have built since the
    /// means last agreed: follows the angle down at once, up at most at the drift rate, rad.
    pub acc_gate_drift_env_rad: T,
    /// Velocity change in `I` since the current disagreement began, `∫(f_I − LP(f_I)) dt`, m/s.
    pub acc_dv_i: Vec3<T>,
    /// Displacement in `I` since the current disagreement began, `∫ acc_dv_i dt`, m.
    pub acc_dp_i: Vec3<T>,
    /// Path length of the velocity since the disagreement began, `∫|ḡ − LP(f_I)| dt` (`ḡ` the
    /// gate's short-term mean), m/s.
    pub acc_path_m_s: T,
    /// `q_E'_I` when the current disagreement began (restored when the gate closes).
    pub acc_snap_q_e1_i: Quat<T>,
    /// The inclination low-pass output when the current disagreement began, m/s².
    pub acc_snap_lp_i: Vec3<T>,
    /// Its derivative then, m/s³.
    pub acc_snap_lp_rate_i: Vec3<T>,
    /// The bias estimate when the current disagreement began, rad/s.
    pub acc_snap_bias_rad_s: Vec3<T>,
    /// `k` at that time.
    pub acc_snap_gyr_scale_error: Vec3<T>,
    /// Magnetometer part.
    pub mag: MagState<T>,
    /// Error variances of inclination and heading (the reported 1σ).
    pub unc: super::uncertainty::Uncertainty<T>,
    /// Online estimate of the magnetometer's latency.
    pub mag_delay: super::mag_delay::MagDelay<T>,
}

/// The magnetometer part of [`RobustState`]: heading initialization and disturbance detection.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagState<T> {
    /// The heading has been set from a first magnetometer sample.
    pub heading_initialized: bool,
    /// Samples in the current-field low-pass (saturating).
    pub cur_n: u32,
    /// Low-pass field norm (magnetometer units).
    pub cur_norm: T,
    /// Low-pass dip angle, rad (positive: field points below the horizon).
    pub cur_dip_rad: T,
    /// Reference norm of the undisturbed field.
    pub ref_norm: T,
    /// Reference dip of the undisturbed field, rad.
    pub ref_dip_rad: T,
    /// Samples in the reference mean (saturating).
    pub ref_n: u32,
    /// The reference has held for `mag_new_first_time_s` (or was accepted as a new reference).
    pub ref_confirmed: bool,
    /// The field is judged disturbed (rejected).
    pub disturbed: bool,
    /// Time the field has been within the thresholds, s.
    pub undisturbed_time_s: T,
    /// Remaining fast-recovery budget: grows by `dt` while disturbed, shrinks by
    /// `factor·dt` while the raised gain is used, s.
    pub rejection_time_s: T,
    /// Candidate new reference norm.
    pub cand_norm: T,
    /// Candidate new reference dip, rad.
    pub cand_dip_rad: T,
    /// Samples in the candidate mean (saturating).
    pub cand_n: u32,
    /// Time the candidate has been steady while rotating, s.
    pub cand_time_s: T,
}

impl<T: Real> Default for MagState<T> {
    fn default() -> Self {
        let z = T::zero();
        Self {
            heading_initialized: false,
            cur_n: 0,
            cur_norm: z,
            cur_dip_rad: z,
            ref_norm: z,
            ref_dip_rad: z,
            ref_n: 0,
            ref_confirmed: false,
            disturbed: false,
            undisturbed_time_s: z,
            rejection_time_s: z,
            cand_norm: z,
            cand_dip_rad: z,
            cand_n: 0,
            cand_time_s: z,
        }
    }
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
            c_lp: Mat3::identity(),
            c_lp_rate: Mat3::zeros(),
            acc_n: 0,
            acc_time_s: T::zero(),
            acc_initialized: false,
            bias_rad_s: z,
            bias_p: Mat3::identity() * (bias_sigma_init_rad_s * bias_sigma_init_rad_s),
            gyr_scale_error: z,
            gyr_scale_p: Mat3::identity() * (gyr_scale_error_sigma * gyr_scale_error_sigma),
            gyr_scale_bias_cov: Mat3::zeros(),
            cw_lp: Mat3::zeros(),
            cw_lp_rate: Mat3::zeros(),
            last_w_m_rad_s: z,
            blk_t_s: T::zero(),
            blk_n: 0,
            blk_acc_n: 0,
            blk_mode: 0,
            blk_motion: false,
            blk_c: Mat3::zeros(),
            blk_cw: Mat3::zeros(),
            blk_z: z,
            rest_gyr_lp: z,
            rest_acc_lp: z,
            rest_gyr_n: 0,
            rest_acc_n: 0,
            rest_acc_ok: false,
            rest_time_s: T::zero(),
            rest: false,
            last_w_rad_s: z,
            last_rate_rad_s: T::zero(),
            has_rate: false,
            dt_nominal_s: T::zero(),
            recovery_s: T::zero(),
            recovery_elapsed_s: T::zero(),
            acc_gate_lp_i: z,
            acc_gate_n: 0,
            acc_gated_s: T::zero(),
            acc_gated_rot_rad: T::zero(),
            acc_disagree_s: T::zero(),
            acc_gate_w_lp: z,
            acc_gate_rot_m_s2: T::zero(),
            acc_gate_armed: true,
            acc_gate_drift_env_rad: T::zero(),
            acc_dv_i: z,
            acc_dp_i: z,
            acc_path_m_s: T::zero(),
            acc_snap_q_e1_i: Quat::identity(),
            acc_snap_lp_i: z,
            acc_snap_lp_rate_i: z,
            acc_snap_bias_rad_s: z,
            acc_snap_gyr_scale_error: z,
            mag: MagState::default(),
            unc: super::uncertainty::Uncertainty::initial(),
            mag_delay: super::mag_delay::MagDelay::new(),
        }
    }

    /// `true` when every float in the state is finite.
    pub fn is_finite(&self) -> bool {
        let q = |q: &Quat<T>| [q.w, q.i, q.j, q.k].iter().all(|c| c.is_finite_val());
        let v = |v: &Vec3<T>| v.iter().all(|c| c.is_finite_val());
        let m = &self.mag;
        q(&self.q_i_b)
            && q(&self.q_e1_i)
            && self.delta_rad.is_finite_val()
            && v(&self.acc_lp_i)
            && v(&self.acc_lp_rate_i)
            && self.c_lp.iter().all(|c| c.is_finite_val())
            && self.c_lp_rate.iter().all(|c| c.is_finite_val())
            && v(&self.bias_rad_s)
            && self.bias_p.iter().all(|c| c.is_finite_val())
            && v(&self.gyr_scale_error)
            && self.gyr_scale_p.iter().all(|c| c.is_finite_val())
            && self.gyr_scale_bias_cov.iter().all(|c| c.is_finite_val())
            && self.cw_lp.iter().all(|c| c.is_finite_val())
            && self.cw_lp_rate.iter().all(|c| c.is_finite_val())
            && v(&self.last_w_m_rad_s)
            && self.blk_t_s.is_finite_val()
            && self.blk_c.iter().all(|c| c.is_finite_val())
            && self.blk_cw.iter().all(|c| c.is_finite_val())
            && v(&self.blk_z)
            && v(&self.acc_snap_gyr_scale_error)
            && v(&self.rest_gyr_lp)
            && v(&self.rest_acc_lp)
            && self.rest_time_s.is_finite_val()
            && v(&self.last_w_rad_s)
            && self.dt_nominal_s.is_finite_val()
            && self.recovery_s.is_finite_val()
            && self.recovery_elapsed_s.is_finite_val()
            && v(&self.acc_gate_lp_i)
            && self.acc_gated_s.is_finite_val()
            && self.acc_gated_rot_rad.is_finite_val()
            && self.acc_disagree_s.is_finite_val()
            && self.acc_gate_rot_m_s2.is_finite_val()
            && self.acc_gate_drift_env_rad.is_finite_val()
            && v(&self.acc_gate_w_lp)
            && v(&self.acc_dv_i)
            && v(&self.acc_dp_i)
            && self.acc_path_m_s.is_finite_val()
            && q(&self.acc_snap_q_e1_i)
            && v(&self.acc_snap_lp_i)
            && v(&self.acc_snap_lp_rate_i)
            && v(&self.acc_snap_bias_rad_s)
            && self.unc.is_finite()
            && self.mag_delay.is_finite()
            && [
                m.cur_norm,
                m.cur_dip_rad,
                m.ref_norm,
                m.ref_dip_rad,
                m.cand_norm,
                m.cand_dip_rad,
            ]
            .iter()
            .all(|c| c.is_finite_val())
    }
}

//! The motion-bias measurement: the inclination correction as a measurement of the gyro's
//! bias and scale-factor error in motion, once per block of accelerometer samples.
//!
//! A residual bias `e_b` tilts the estimate at the rate `C_E'B·e_b`. The inclination correction
//! `c` (a rotation vector in `E'`, [`inclination`](super::inclination)) removes that drift as
//! seen through the accelerometer low-pass, so by linearity `−c ≈ dt·[LP{C_E'B}]_xy·e_b`, with
//! the same low-pass applied to the rotation matrix (using `C_E'B` itself would ignore the
//! filter's delay and point the measurement the wrong way whenever the body turns within
//! `τ_acc`). A scale-factor error `e_k` (`ω_i = (1 + k_i)·(ω_m − b)_i`) adds the rate error
//! `−diag(ω_m − b)·e_k`, seen through `LP{C_E'B·diag(ω_m − b)}`. This measures the two horizontal
//! components with noise `σ_motion` (a 1 s average); the gain is projected off the vertical
//! axis, about which the measurement says nothing ([`BiasFilter::update`] with `keep_axis`).
//!
//! The low-passes of `C_E'B` and the measurement run once per block of [`MOTION_BLOCK_S`]
//! (their time constants are `τ_acc` and the bias loop's `MOTION_LOOP_RATIO·τ_acc`, 150 and
//! 600 times longer), the inclination itself at every sample: a block ends early when the
//! low-pass mode ([`BlockMode`]) or the use of its samples changes.

use super::bias::BiasFilter;
use super::coeffs::{butterworth_step, Coefficients};
use super::uncertainty::Uncertainty;
use super::{sat_inc, RobustParams, Vec6};
use crate::real::norm;
use crate::{Mat3, Quat, Real, Vec3};

/// The motion bias loop is kept at least this many `τ_acc` slow (a PI loop around a delay `τ`
/// is well damped when its integral time is ≳ 4τ).
const MOTION_LOOP_RATIO: f64 = 4.0;
/// Longest motion block, s.
pub const MOTION_BLOCK_S: f64 = 0.02;

/// The low-pass mode of a block's samples, as the inclination low-pass ran for them (saved as
/// its code, `0..=3`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(into = "u32", try_from = "u32"))]
#[repr(u32)]
pub enum BlockMode {
    /// The start-up running mean (`max(τ_acc, init_period_s)`).
    #[default]
    Startup = 0,
    /// Motion: `τ_acc`.
    Motion = 1,
    /// Rest: `tau_acc_rest_s`.
    Rest = 2,
    /// A recovery: `tau_acc_recovery_s`.
    Recovery = 3,
}

impl From<BlockMode> for u32 {
    fn from(m: BlockMode) -> u32 {
        m as u32
    }
}

impl TryFrom<u32> for BlockMode {
    type Error = &'static str;
    fn try_from(code: u32) -> Result<Self, Self::Error> {
        match code {
            0 => Ok(Self::Startup),
            1 => Ok(Self::Motion),
            2 => Ok(Self::Rest),
            3 => Ok(Self::Recovery),
            _ => Err("a block mode is 0 (start-up), 1 (motion), 2 (rest) or 3 (recovery)"),
        }
    }
}

/// The low-passes of the measurement's Jacobian and the open block (part of
/// [`RobustState`](super::RobustState)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotionBias<T: Real> {
    /// `C_E'B` passed through the same low-pass as the accelerometer: the Jacobian of the
    /// inclination-correction rate with respect to the bias error.
    pub c_lp: Mat3<T>,
    /// Its time derivative (the low-pass's second state), 1/s.
    pub c_lp_rate: Mat3<T>,
    /// `LP{C_E'B·diag(ω_m − b)}`, low-passed as `c_lp` (the measurement's columns for `k`),
    /// rad/s.
    pub cw_lp: Mat3<T>,
    /// Rate state of that low-pass.
    pub cw_lp_rate: Mat3<T>,
    /// The open block (the accelerometer samples since the last update): its duration, s.
    pub blk_t_s: T,
    /// Its number of samples.
    pub blk_n: u32,
    /// `acc_n` at its last sample.
    pub blk_acc_n: u32,
    /// Its low-pass mode.
    pub blk_mode: BlockMode,
    /// Its samples are motion-bias measurements.
    pub blk_motion: bool,
    /// `Σ dt·C_E'B` over the block, s.
    pub blk_c: Mat3<T>,
    /// `Σ dt·C_E'B·diag(ω_m − b)` over the block, rad.
    pub blk_cw: Mat3<T>,
    /// `Σ −c` over the block (x, y; the inclination corrections), rad.
    pub blk_z: Vec3<T>,
    /// The motion measurement's innovation power, `LP{ν²/T}` over the motion blocks (mean of
    /// the two horizontal axes, low-passed with the bias loop's time constant
    /// `MOTION_LOOP_RATIO·τ_acc`), rad²/s: what `motion_bias_noise_matching` matches the
    /// measurement noise to.
    pub innov_pow_rad2_s: T,
}

impl<T: Real> MotionBias<T> {
    /// Before any sample (`LP{C_E'B}` starts as the identity).
    pub fn initial() -> Self {
        Self {
            c_lp: Mat3::identity(),
            c_lp_rate: Mat3::zeros(),
            cw_lp: Mat3::zeros(),
            cw_lp_rate: Mat3::zeros(),
            blk_t_s: T::zero(),
            blk_n: 0,
            blk_acc_n: 0,
            blk_mode: BlockMode::Startup,
            blk_motion: false,
            blk_c: Mat3::zeros(),
            blk_cw: Mat3::zeros(),
            blk_z: Vec3::zeros(),
            innov_pow_rad2_s: T::zero(),
        }
    }

    /// `true` when every float is finite.
    pub fn is_finite(&self) -> bool {
        let m = |m: &Mat3<T>| m.iter().all(|c| c.is_finite_val());
        m(&self.c_lp)
            && m(&self.c_lp_rate)
            && m(&self.cw_lp)
            && m(&self.cw_lp_rate)
            && self.blk_t_s.is_finite_val()
            && m(&self.blk_c)
            && m(&self.blk_cw)
            && self.blk_z.iter().all(|c| c.is_finite_val())
            && self.innov_pow_rad2_s.is_finite_val()
    }

    /// The block that a sample in `mode` (`motion`: a measurement sample) joins must first end
    /// the open one.
    #[inline]
    pub fn must_flush_before(&self, mode: BlockMode, motion: bool) -> bool {
        self.blk_n > 0 && (mode != self.blk_mode || motion != self.blk_motion)
    }

    /// Adds one accelerometer sample to the open block: `dt`, `C_E'B` (of `q_e1_b`), the
    /// unscaled rate `ω_m − b` and the correction `corr`; `true` when the block is then full.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn add(
        &mut self,
        mode: BlockMode,
        motion: bool,
        acc_n: u32,
        dt_s: T,
        q_e1_b: &Quat<T>,
        w_m_rad_s: &Vec3<T>,
        corr: &Vec3<T>,
    ) -> bool {
        if self.blk_mode == BlockMode::Recovery && mode != BlockMode::Recovery {
            // The recovery's fast low-pass ends: its rates of change would carry its speed into
            // the slow one (see `inclination::low_pass`).
            self.c_lp_rate = Mat3::zeros();
            self.cw_lp_rate = Mat3::zeros();
        }
        self.blk_mode = mode;
        self.blk_motion = motion;
        self.blk_n = sat_inc(self.blk_n);
        self.blk_acc_n = acc_n;
        self.blk_t_s += dt_s;
        // Σ dt·C_E'B and Σ dt·C_E'B·diag(ω_m − b) (k's columns).
        let c_e1_b = q_e1_b.to_rotation_matrix().into_inner();
        let w_dt = w_m_rad_s * dt_s;
        for j in 0..3 {
            for i in 0..3 {
                let cij = c_e1_b[(i, j)];
                self.blk_c[(i, j)] += cij * dt_s;
                self.blk_cw[(i, j)] += cij * w_dt[j];
            }
        }
        self.blk_z.x -= corr.x;
        self.blk_z.y -= corr.y;
        !(self.blk_t_s < T::lit(MOTION_BLOCK_S))
    }

    /// Ends the block: the low-passes `LP{C_E'B}` and `LP{C_E'B·diag(ω_m − b)}` take its mean
    /// inputs over its duration `T` (in the block's mode, as the specific force's low-pass did
    /// per sample), then, for a block of motion samples, one update of the bias and
    /// scale-factor errors with the block's summed corrections:
    /// `Σ(−c) ≈ T·[LP{C_E'B}]_xy·e_b − T·[LP{C_E'B·diag(ω_m − b)}]_xy·e_k`, the sum over its
    /// samples of the per-sample measurement (first order: the low-passes move by
    /// `T/τ_acc` ≪ 1 within a block), with the noise of its duration (`σ²·T`, the information
    /// per second of the per-sample form). Last, the inclination's share of the rate error in
    /// the uncertainty, with the covariance after the update.
    pub fn flush(
        &mut self,
        p: &RobustParams<T>,
        coeffs: &mut Coefficients<T>,
        bias: &mut BiasFilter<T>,
        unc: &mut Uncertainty<T>,
    ) {
        let t = self.blk_t_s;
        let n = self.blk_n;
        if n == 0 || !(t > T::zero()) {
            return;
        }
        let inv_t = T::one() / t;
        self.low_pass_block(p, coeffs, inv_t);
        let row = |i: usize| {
            let (c, w) = (self.c_lp.row(i), self.cw_lp.row(i));
            Vec6::new(c[0], c[1], c[2], -w[0], -w[1], -w[2])
        };
        let g = [row(0), row(1)];
        if self.blk_motion {
            let (h0, h1) = (g[0] * t, g[1] * t);
            let sig = p.bias_sigma_motion_rad_s;
            // Loop-stability floor: the correction sees the drift through the low-pass (mean
            // delay τ_acc), so the bias loop must be slower than MOTION_LOOP_RATIO·τ_acc.
            let p6 = bias.joint_cov();
            let ph0 = p6 * h0;
            let pmax = h0.dot(&ph0).max(h1.dot(&(p6 * h1))) * inv_t * inv_t;
            let r_floor = t * pmax * T::lit(MOTION_LOOP_RATIO) * p.tau_acc_s;
            // Both finite and ≥ 0: a comparison is `max` without its NaN handling.
            let r_white = sig * sig * t;
            let mut r = if r_floor > r_white { r_floor } else { r_white };
            let z = [self.blk_z.x, self.blk_z.y];
            if p.motion_bias_noise_matching {
                // Covariance matching (Mehra 1972; Myers & Tapley 1976): the innovation's
                // power `E[ν²] = hᵀPh + R`, so the noise is at least `T·LP{ν²/T} − hᵀPh`, the
                // power the past blocks' innovations had beyond what the bias uncertainty
                // explains. The white `σ_motion` holds for motion whose linear acceleration
                // averages out within the low-pass; a sustained non-gravity force (a turn's
                // centripetal force, a runner's impacts and clipped rows) makes the innovations
                // larger and one-sided, and the bias then learns from them no faster than their
                // measured power allows.
                let hph = (h0.dot(&ph0) + h1.dot(&(p6 * h1))) * T::lit(0.5);
                let r_match = t * self.innov_pow_rad2_s - hph;
                if r_match > r {
                    r = r_match;
                }
                let nu2 = (z[0] * z[0] + z[1] * z[1]) * T::lit(0.5) * inv_t;
                let k = t / (T::lit(MOTION_LOOP_RATIO) * p.tau_acc_s);
                let k = if k < T::one() { k } else { T::one() };
                if nu2.is_finite_val() {
                    self.innov_pow_rad2_s += (nu2 - self.innov_pow_rad2_s) * k;
                }
            }
            // The measurement says nothing about the bias along the (low-passed) vertical; do
            // not let cross-covariances move that component (it is what drifts the 6D heading).
            let up = self.c_lp.row(2).transpose();
            let nu = norm(&up);
            let keep = if nu > T::lit(0.5) {
                Some(up / nu)
            } else {
                None
            };
            bias.update(p, &[h0, h1], &z, r, keep, Some(ph0));
        }
        // The inclination's share of the rate error, with the covariance after the update.
        let p6 = bias.joint_cov();
        unc.set_tilt_rate_error(&g, &p6, p.tau_acc_s);
        self.blk_t_s = T::zero();
        self.blk_n = 0;
        self.blk_c = Mat3::zeros();
        self.blk_cw = Mat3::zeros();
        self.blk_z = Vec3::zeros();
    }

    /// The block's step of `LP{C_E'B}` and `LP{C_E'B·diag(ω_m − b)}` (`inv_t = 1/T`).
    #[inline]
    fn low_pass_block(&mut self, p: &RobustParams<T>, coeffs: &mut Coefficients<T>, inv_t: T) {
        let c_mean = self.blk_c * inv_t;
        let cw_mean = self.blk_cw * inv_t;
        let tau = match self.blk_mode {
            BlockMode::Startup => {
                // The running mean of the samples so far (`blk_acc_n` of them at the block's
                // end).
                let n = self.blk_n;
                let f = T::lit_u32(n) / T::lit_u32(self.blk_acc_n.max(n));
                self.c_lp += (c_mean - self.c_lp) * f;
                self.cw_lp += (cw_mean - self.cw_lp) * f;
                return;
            }
            BlockMode::Recovery => p.tau_acc_recovery_s,
            BlockMode::Rest => p.tau_acc_rest_s,
            BlockMode::Motion => p.tau_acc_s,
        };
        let phi = coeffs.block_phi(self.blk_t_s, tau);
        butterworth_step(
            self.c_lp.as_mut_slice(),
            self.c_lp_rate.as_mut_slice(),
            c_mean.as_slice(),
            &phi,
        );
        butterworth_step(
            self.cw_lp.as_mut_slice(),
            self.cw_lp_rate.as_mut_slice(),
            cw_mean.as_slice(),
            &phi,
        );
    }
}

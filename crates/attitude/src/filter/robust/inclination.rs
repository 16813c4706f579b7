//! The inclination `q_E'_I`: the accelerometer's step.
//!
//! The specific force is rotated into the almost-inertial frame `I` and low-pass filtered
//! there. In an inertial frame `f = g + a` and the mean of `a` over a window `T` is `Δv/T`,
//! which is small for any motion with bounded velocity, so the filtered specific force points up
//! even during sustained linear acceleration (Laidig & Seel 2023, Sec. 3). After every
//! accelerometer sample `q_E'_I` is corrected by the smallest rotation that makes the filtered
//! vector vertical.
//!
//! The low-pass is a second-order Butterworth filter whose DC group delay is `τ_acc`
//! (cutoff `√2/τ_acc`); for the same delay it attenuates linear acceleration ~2× more than two
//! cascaded first-order stages. It is discretized exactly for each `dt` and run in the
//! increment form `(y − u, ẏ)`, which stays accurate in `f32` where a direct-form biquad with
//! poles at 1 − 10⁻⁶ would not ([`coeffs::butterworth_phi`](super::coeffs::butterworth_phi)).
//!
//! **Start-up**: the low-pass starts as a running mean (gain `1/n`) for `max(τ_acc,
//! init_period_s)`, so the first accelerometer sample sets the inclination. While rest is
//! detected the time constant is `tau_acc_rest_s`, during a recovery `tau_acc_recovery_s`.
//!
//! Before the low-pass: the input checks (`ACC_INVALID`, `ACC_ZERO`, the optional norm gate
//! `common.acc_rejection_m_s2`), the clipping test (`ACC_SATURATED`), the rest detector's
//! accelerometer part and the accelerometer gate ([`gate`]); after the correction: the tilt
//! uncertainty and the motion-bias block ([`motion`](super::motion)).
//!
//! **Clipped rows** (at `common.limits`' range, or pinned at an extreme the
//! [`ClipDetector`](crate::filter::ClipDetector) found, `acc_clip_detection`) are flagged
//! `ACC_SATURATED`, teach the bias nothing (no motion block), and still enter the low-pass with
//! their clipped value. The low-pass rejects linear acceleration only as the mean of *every*
//! sample (`g + Δv/T`): a clipped component is a lower bound of the true one and loses the
//! excess beyond the range, a dropped row loses all of it, and the rows a runner's accelerometer
//! clips are the impacts, where the vertical specific force sits. Measured on the TyREX running
//! files (`broad_eval --data ../shared/data/tyrex --trial Running --no-offline`, 9D
//! inclination RMSE): Nexus 5 running in the hand 8.5° taking the clipped rows in, 67.7°
//! dropping them (27 % of its rows pinned); the others unchanged. The smoother, which has a
//! model for the lost excess, treats them as unknown inputs (`filter::smoother::saturation`).

use super::coeffs::{butterworth_step, Coefficients};
use super::gate;
use super::motion::BlockMode;
use super::{ramp, sat_inc, vec_ok, Robust, RobustParams, RobustState, TIME_MAX_S};
use crate::filter::common::ACC_ZERO_M_S2;
use crate::filter::Status;
use crate::real::norm;
use crate::rotation::quat_from_rotvec;
use crate::{Quat, Real, Vec3};

/// The clipping detector looks at components beyond this many g (no accelerometer's range is
/// below ±2 g).
const CLIP_FLOOR_G: f64 = 1.5;

impl<T: Real> Robust<T> {
    /// [`Self::update_acc`] after its `dt` check. `pre`: `q_E'_I ⊗ q_I_B` of the current state
    /// if the caller has it (the same product, so the same bits), else formed here.
    pub(super) fn acc_step(
        &mut self,
        acc_m_s2: &Vec3<T>,
        dt_s: T,
        mut pre: Option<Quat<T>>,
    ) -> Status {
        let clipped = match check_acc(&self.params, acc_m_s2) {
            Err(status) => return status,
            Ok(limit) => {
                // A reading pinned at an extreme beyond 1.5 g (no accelerometer clips lower).
                let floor = self.params.common.gravity_m_s2 * T::lit(CLIP_FLOOR_G);
                let pinned =
                    self.params.acc_clip_detection && self.state.acc_clip.update(acc_m_s2, floor);
                pinned || limit
            }
        };

        let p = &self.params;
        self.coeffs.for_acc(p, dt_s);
        if self.state.rest.at_rest {
            self.coeffs.for_acc_rest(p, dt_s);
        }
        self.coeffs.for_acc_recovery(p, dt_s);
        let c = &self.coeffs;
        let s = &mut self.state;
        let mut status = if clipped {
            Status::ACC_SATURATED
        } else {
            Status::empty()
        };

        s.rest.update_acc(p, acc_m_s2, c.k_rest_acc);
        let acc_i = s.q_i_b * acc_m_s2;
        s.gate.track_mean(&acc_i, c.k_acc_gate);
        if s.recovery.is_active() && gate::outlier(s, p, &acc_i) {
            return status | Status::ACC_REJECTED | Status::RECOVERING;
        }
        let g = gate::step(s, p, &acc_i, dt_s);
        if g.rewound {
            pre = None; // the gyro step's q_E'_I ⊗ q_I_B is no longer current
        }
        if g.gated {
            // The inclination low-pass holds.
            return status | Status::ACC_REJECTED;
        }
        let recovering = s.recovery.is_active();
        if recovering {
            status |= Status::RECOVERING;
            let a = s.q_e1_i * s.gate.lp_i;
            let tilt = (a.x * a.x + a.y * a.y).sqrt_ieee().atan2(a.z);
            s.recovery.extend(p, tilt);
        }

        let q_e1_b = pre.unwrap_or_else(|| s.q_e1_i * s.q_i_b);
        let mode = low_pass(s, p, c, &acc_i, dt_s, recovering);
        let Some(corr) = correct(s) else {
            return status | Status::ACC_ZERO;
        };
        status |= Status::ACC_USED;
        let tau = if s.rest.at_rest {
            p.tau_acc_rest_s
        } else {
            p.tau_acc_s
        };
        let k = ramp(dt_s / tau, s.acc_n);
        let resid = norm(&(acc_i - s.acc_lp_i));
        s.unc.correct_tilt(k, resid, dt_s);

        // Motion bias measurement, once the low-pass has settled (not during a recovery: its
        // corrections remove an attitude error, not a bias), in blocks of `MOTION_BLOCK_S`.
        let motion = p.motion_bias_estimation
            && !clipped
            && s.acc_initialized
            && !s.rest.at_rest
            && s.recovery.allows_learning(p)
            && s.acc_time_s > p.tau_acc_s;
        if s.motion.must_flush_before(mode, motion) {
            self.flush_block();
        }
        let s = &mut self.state;
        let full = s.motion.add(
            mode,
            motion,
            s.acc_n,
            dt_s,
            &q_e1_b,
            &s.last_w_m_rad_s,
            &corr,
        );
        if full {
            self.flush_block();
        }
        let s = &mut self.state;
        if !s.acc_initialized {
            s.acc_initialized = true;
            return status | Status::INITIALIZED;
        }
        status
    }

    /// Ends the open motion block ([`MotionBias::flush`](super::motion::MotionBias::flush)).
    fn flush_block(&mut self) {
        let s = &mut self.state;
        s.motion
            .flush(&self.params, &mut self.coeffs, &mut s.bias, &mut s.unc);
    }
}

/// The accelerometer row's checks: the status that skips it, if any; else whether it is at the
/// given full scale (`common.limits`).
#[inline]
fn check_acc<T: Real>(p: &RobustParams<T>, acc_m_s2: &Vec3<T>) -> Result<bool, Status> {
    if !vec_ok(acc_m_s2) || norm(acc_m_s2) > p.max_acc_m_s2 {
        return Err(Status::ACC_INVALID);
    }
    let saturated = p.common.limits.acc_saturated(acc_m_s2);
    let acc_norm = norm(acc_m_s2);
    if acc_norm < T::lit(ACC_ZERO_M_S2) {
        return Err(Status::ACC_ZERO);
    }
    if let Some(th) = p.common.acc_rejection_m_s2 {
        if (acc_norm - p.common.gravity_m_s2).abs() > th {
            return Err(Status::ACC_REJECTED);
        }
    }
    Ok(saturated)
}

/// One step of the inclination low-pass with the sample `acc_i` (in `I`): the running mean at
/// start-up, else the Butterworth step of the mode's time constant; returns the mode.
#[inline]
fn low_pass<T: Real>(
    s: &mut RobustState<T>,
    p: &RobustParams<T>,
    c: &Coefficients<T>,
    acc_i: &Vec3<T>,
    dt_s: T,
    recovering: bool,
) -> BlockMode {
    s.acc_n = sat_inc(s.acc_n);
    s.acc_time_s = (s.acc_time_s + dt_s).min(T::lit(TIME_MAX_S));
    let startup = T::lit_u32(s.acc_n) * dt_s < p.tau_acc_s.max(p.common.init_period_s);
    if startup {
        // Start-up (the fast-convergence phase): the running mean of the samples so far, no
        // lag to speak of.
        let inv_n = T::one() / T::lit_u32(s.acc_n);
        s.acc_lp_i += (acc_i - s.acc_lp_i) * inv_n;
        return BlockMode::Startup;
    }
    let (mode, phi) = if recovering {
        (BlockMode::Recovery, c.acc_rec_phi)
    } else if s.rest.at_rest {
        (BlockMode::Rest, c.acc_rest_phi)
    } else {
        (
            BlockMode::Motion,
            [c.acc_phi11m1, c.acc_phi12, c.acc_phi21, c.acc_phi22m1],
        )
    };
    if s.motion.blk_mode == BlockMode::Recovery && mode != BlockMode::Recovery {
        // A recovery ends: the low-pass's rate of change is the fast filter's (its time
        // constant a few tenths of a second), which the slow one would carry on for `τ_acc`
        // and overshoot by (an error of a degree after a recovery that ended early). The output
        // is where the recovery brought it; it goes on from rest.
        s.acc_lp_rate_i = Vec3::zeros();
    }
    butterworth_step(
        s.acc_lp_i.as_mut_slice(),
        s.acc_lp_rate_i.as_mut_slice(),
        acc_i.as_slice(),
        &phi,
    );
    mode
}

/// Turns `q_E'_I` by the smallest rotation (in `E'`) that makes the filtered specific force
/// vertical; that rotation vector `c`, or `None` when the filtered specific force is "zero".
#[inline]
fn correct<T: Real>(s: &mut RobustState<T>) -> Option<Vec3<T>> {
    let a = s.q_e1_i * s.acc_lp_i;
    let n = norm(&a);
    if !(n > T::lit(ACC_ZERO_M_S2)) {
        return None;
    }
    let a = a / n;
    let horiz = (a.x * a.x + a.y * a.y).sqrt_ieee();
    let corr = if horiz > T::eps() {
        let angle = horiz.atan2(a.z);
        Vec3::new(a.y, -a.x, T::zero()) * (angle / horiz)
    } else if a.z < T::zero() {
        Vec3::new(T::pi(), T::zero(), T::zero())
    } else {
        Vec3::zeros()
    };
    s.q_e1_i = quat_from_rotvec(&corr) * s.q_e1_i;
    Some(corr)
}

//! The gyro's step: the strapdown `q_I_B ← q_I_B ⊗ exp(ω·dt)` in the almost-inertial frame
//! `I`, with `ω = (1 + k)∘(ω_m − b)` (bias `b` and scale-factor error `k` from the
//! [`bias`](super::bias) filter), so `I` rotates only by the residual gyro error.
//!
//! The same step runs the rest detector's gyro part ([`rest`](super::rest)), the bias filter's
//! prediction and rest update, the accelerometer gate's rotation allowance
//! ([`gate`](super::gate)) and the uncertainty's prediction ([`uncertainty`](super::uncertainty)).
//!
//! # Faults (measured in `docs/robustness.md`)
//!
//! - **Unknown gyro rate** (NaN/inf, or a norm above `max_gyr_rad_s`: `GYR_INVALID`; at or beyond
//!   `common.limits`' full scale: `GYR_SATURATED`): the previous valid bias-corrected rate is
//!   extrapolated over the step (zero-order hold), and the gyro enters neither rest detection
//!   nor the bias filter. A clipped gyro reports only a lower bound of the rate, so it starts a
//!   [`recovery`](super::recovery).
//! - **Data gaps**: a step longer than `gap_factor` × the nominal step (a running mean of the
//!   other steps) is integrated with the mean of the rates before and after it (trapezoidal
//!   rule); when its error bound `|ω_after − ω_before|·dt/2` exceeds `gap_recovery_min_rad` a
//!   recovery starts. A dropped sample in smooth motion costs nothing; a 0.25 s gap during a
//!   turn converges at the recovery's rate.

use super::{vec_ok, Robust, RobustParams, RobustState, TIME_MAX_S};
use crate::filter::common::{self, Propagation};
use crate::filter::Status;
use crate::real::norm;
use crate::rotation::quat_from_rotvec;
use crate::{Quat, Real, Vec3};

/// Gain of the running mean of the step that defines the nominal `dt` (about 20 steps).
const DT_NOMINAL_GAIN: f64 = 0.05;

impl<T: Real> Robust<T> {
    /// [`Self::update_gyr`] after its `dt` check; also returns `q_E'_B = q_E'_I ⊗ q_I_B` after
    /// the step when it formed it (a valid gyro row), for the accelerometer step to reuse.
    pub(super) fn gyr_step(&mut self, gyr_rad_s: &Vec3<T>, dt_s: T) -> (Status, Option<Quat<T>>) {
        let p = &self.params;
        let s = &mut self.state;
        // Data gap: a step well above the nominal one (a running mean of the other steps).
        let gap = s.dt_nominal_s > T::zero() && dt_s > p.gap_factor * s.dt_nominal_s;
        if !gap {
            s.dt_nominal_s = if s.dt_nominal_s > T::zero() {
                s.dt_nominal_s + (dt_s - s.dt_nominal_s) * T::lit(DT_NOMINAL_GAIN)
            } else {
                dt_s
            };
        }
        let invalid = !vec_ok(gyr_rad_s) || norm(gyr_rad_s) > p.max_gyr_rad_s;
        let saturated = !invalid && p.common.limits.gyr_saturated(gyr_rad_s);
        if invalid || saturated {
            return (unknown_rate(s, p, saturated, dt_s), None);
        }
        self.coeffs.for_gyr(p, dt_s);
        let c = &self.coeffs;
        let s = &mut self.state;
        let mut status = Status::GYR_USED;

        let at_rest = s
            .rest
            .update_gyr(p, gyr_rad_s, &s.bias.bias_rad_s, c.k_rest_gyr, dt_s);
        if at_rest {
            status |= Status::REST;
        }
        // Bias: random-walk prediction, then the rest measurement ω_lp = b.
        s.bias
            .predict(c.bias_q, p.bias_sigma_init_rad_s * p.bias_sigma_init_rad_s);
        if at_rest && p.rest_bias_estimation {
            s.bias.rest_update(p, &s.rest.gyr_lp, dt_s);
        }

        // Strapdown integration in the almost-inertial frame I. Over a gap the rate is known
        // only at its ends: integrate their mean (trapezoidal rule). Its error is at most
        // |ω_after − ω_before|·dt/2 for a rate that moves monotonically between them; above
        // `gap_recovery_min_rad` the attitude counts as uncertain and a recovery starts.
        // The scale-factor error applies to the bias-corrected rate: ω = (1 + k)·(ω_m − b).
        let w_m = gyr_rad_s - s.bias.bias_rad_s;
        let w = w_m.component_mul(&s.bias.gyr_scale_error.add_scalar(T::one()));
        let w_step = if gap && s.has_rate {
            if norm(&(w - s.last_w_rad_s)) * dt_s * T::lit(0.5) > p.gap_recovery_min_rad {
                s.recovery.start(p);
            }
            (w + s.last_w_rad_s) * T::lit(0.5)
        } else {
            w
        };
        s.gate
            .track_rotation(&w, c.k_gate_gyr, p.acc_gate_lever_arm_m, dt_s);
        s.last_rate_rad_s = norm(&w);
        s.last_w_rad_s = w;
        s.last_w_m_rad_s = w_m;
        s.has_rate = true;
        propagate_i_b(s, &w_step, dt_s, p.common.propagation);
        let q_e1_b = s.q_e1_i * s.q_i_b;
        let u = up_in_body(&q_e1_b);
        let p_up = u.dot(&(s.bias.bias_p * u));
        s.gate.set_bias_uncertainty(s.bias.bias_p.trace(), p_up);
        s.unc
            .predict_with_vertical_var(s.last_rate_rad_s, dt_s, p_up);
        let uw = u.component_mul(&w_m) * dt_s;
        s.unc.predict_scale(&uw);
        if p.mag_bias_estimation && s.mag.heading_initialized {
            // The heading error's sensitivity to the bias and scale-factor errors
            // ([`mag`](super::mag)); bounded like the timers.
            let lim = T::lit(TIME_MAX_S);
            s.mag.w_b = common::clamp_box(&(s.mag.w_b + u * dt_s), lim);
            s.mag.w_k = common::clamp_box(&(s.mag.w_k - uw), lim);
        }
        (status | s.recovery.tick(dt_s), Some(q_e1_b))
    }
}

/// The step of an invalid or saturated gyro row: the rate over it is unknown, so the previous
/// valid one is extrapolated (zero-order hold, the least-squares guess for a smooth motion). A
/// clipped gyro says only that the rate was at least full scale, so the attitude is now off by
/// an unknown amount: recover (Fusion's "angular rate recovery", Madgwick et al., Fusion
/// README, and VQF's fast re-convergence after rejection, Laidig & Seel 2023 Sec. 3.5).
#[inline]
fn unknown_rate<T: Real>(
    s: &mut RobustState<T>,
    p: &RobustParams<T>,
    saturated: bool,
    dt_s: T,
) -> Status {
    let mut status = Status::GYR_INVALID;
    if saturated {
        status = Status::GYR_SATURATED;
        s.recovery.start(p);
    }
    if s.has_rate {
        let w = s.last_w_rad_s;
        propagate_i_b(s, &w, dt_s, p.common.propagation);
    }
    status | s.recovery.tick(dt_s)
}

/// The strapdown step `q_I_B ← q_I_B ⊗ exp(ω·dt)` with the configured propagation.
#[inline]
fn propagate_i_b<T: Real>(s: &mut RobustState<T>, w: &Vec3<T>, dt_s: T, prop: Propagation) {
    match prop {
        Propagation::Exp => s.q_i_b *= quat_from_rotvec(&(w * dt_s)),
        // `w` is finite and bounded by `max_gyr_rad_s`, so the step is finite.
        method => {
            if let Some(q) = common::propagate(&s.q_i_b, w, dt_s, method) {
                s.q_i_b = q;
            }
        }
    }
}

/// The vertical of `E'` in the body frame, `q_E'_B* · z`, as nalgebra's rotation
/// `v' = v + w·t + u × t`, `t = 2·(u × v)` (`u` the vector part of `q*`) evaluates it for
/// `v = z`, without its products by the zero and unit components of `z` (which change at most
/// the sign of a zero result).
#[inline]
fn up_in_body<T: Real>(q_e1_b: &Quat<T>) -> Vec3<T> {
    let (a, b, c, w) = (-q_e1_b.i, -q_e1_b.j, -q_e1_b.k, q_e1_b.w);
    let two = T::lit(2.0);
    // t = 2·(u × z) = 2·(b, −a, 0)
    let (tx, ty) = (b * two, -a * two);
    // u × t with t_z = 0
    let (cx, cy, cz) = (-(c * ty), c * tx, a * ty - b * tx);
    Vec3::new(tx * w + cx, ty * w + cy, cz + T::one())
}

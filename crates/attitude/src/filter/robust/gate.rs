//! The accelerometer gate (`acc_gate`, on by default): a specific-force change that the gyro
//! does not confirm is linear acceleration, and a long one-way push is rejected whole.
//!
//! In the gyro-propagated frame `I` gravity stays put (up to the drift the gyro's bias and
//! scale-factor uncertainty allow). The short-term mean of the specific force in `I`
//! (`acc_gate_tau_s`) is compared with the inclination low-pass's own output `LP(f_I)` (gravity
//! in `I` as the filter believes it). Their angle `θ` (as the chord `2·sin(θ/2)`) counts only
//! above a **drift envelope** `e`, which follows `θ` down at once and up at most at
//! `ḃ_max + k_sf·|ω|` (`acc_gate_drift_rad_s`, the largest bias the filter admits): a tilt error
//! that an unlearned bias builds (the low-pass lags a frame that drifts at `b`, by about
//! `b·τ_acc`) grows no faster than the drift itself, so it is never taken for a push, while a
//! linear acceleration's onset (its jerk) moves the specific force much faster.
//!
//! An excess `θ − e` beyond `acc_gate_angle_rad` (plus the drift while gated,
//! `σ_b·t + k_sf·∫|ω|dt`, and what a lever arm `acc_gate_lever_arm_m` explains), or a norm
//! difference beyond `acc_gate_norm`, is a *disagreement*. One that has lasted
//! `acc_gate_min_time_s`, and whose velocity change `Δv = ∫(f_I − LP(f_I)) dt` (each sample's
//! share at most 2 g: beyond it an impact) and displacement `∫Δv dt` since it began exceed a
//! hand's (`acc_gate_velocity_m_s`, `acc_gate_displacement_m`), one way (`|Δv|` at least 0.8 of
//! the path the short-term mean's velocity took: a push that has not turned), closes the gate:
//! the inclination (`q_E'_I` and the low-pass state) is **rewound** to its value when the
//! disagreement began and then held (`ACC_REJECTED`) until `|Δv|` is back below a quarter of
//! the velocity bound (plus `2σ_tilt·g·t`, what the held estimate's own tilt error makes of it)
//! and the means agree, for at most `acc_gate_max_time_s`. The bias estimate is rewound with it
//! (what the rejected samples taught it is undone).
//!
//! This is an innovation gate as in a Kalman filter (Bar-Shalom, Li & Kirubarajan, *Estimation
//! with Applications to Tracking and Navigation*, 2001, Sec. 5.4), whose bound grows with the
//! prediction's uncertainty. The physics: a hand-held IMU's velocity stays bounded and reverses
//! within about a second, so the low-pass averages its linear acceleration out, and a gate must
//! then reject a motion whole or not at all (rejecting only its strong phases leaves a biased
//! mean); a vehicle's velocity keeps growing. The rewind removes what the burst put into the
//! low-pass before the gate could tell, so the estimate is right after the burst, not seconds
//! later. With the 2 m bound it closes on none of BROAD's hand-held trials (their outputs are
//! the gate-off ones, bit for bit; docs/robustness.md gives the numbers). The norm test alone
//! (`common.acc_rejection_m_s2`) cannot see a direction change at `|f| = g`.

use super::{ramp, sat_inc, RobustParams, RobustState, TIME_MAX_S};
use crate::filter::common::is_finite3;
use crate::real::norm;
use crate::{Quat, Real, Vec3};

/// The gate closes only on a one-way velocity change: `|Δv|` at least this fraction of the path
/// length `∫|ḡ − LP(f_I)| dt` since the disagreement began.
const ACC_GATE_ONE_WAY: f64 = 0.8;
/// The gate's velocity counts a sample's linear acceleration up to this many g (a vehicle's
/// push; beyond it an impact).
const ACC_GATE_MAX_PUSH_G: f64 = 2.0;

/// The gate's state (part of [`RobustState`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccGate<T: Real> {
    /// Short-term mean of the specific force in `I`, m/s² (also the recovery's tilt residual).
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_lp_i"))]
    pub lp_i: Vec3<T>,
    /// Samples in that mean (saturating).
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_n"))]
    pub n: u32,
    /// Time the accelerometer has been gated without interruption, s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_gated_s"))]
    pub gated_s: T,
    /// Rotation angle the gyro integrated meanwhile, rad.
    #[cfg_attr(feature = "serde", serde(rename = "acc_gated_rot_rad"))]
    pub gated_rot_rad: T,
    /// Time the short-term mean has disagreed with the low-pass without interruption, s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_disagree_s"))]
    pub disagree_s: T,
    /// Low-passed bias-corrected rate for the rotation allowance, rad/s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_w_lp"))]
    pub w_lp: Vec3<T>,
    /// Low-passed rotation-induced specific force at the lever arm, m/s² (allowance).
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_rot_m_s2"))]
    pub rot_m_s2: T,
    /// The gate may reject (false after it timed out, until the means agree again).
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_armed"))]
    pub armed: bool,
    /// The part of the disagreement angle that gyro drift could have built since the means last
    /// agreed: follows the angle down at once, up at most at the drift rate, rad.
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_drift_env_rad"))]
    pub drift_env_rad: T,
    /// Velocity change in `I` since the current disagreement began, `∫(f_I − LP(f_I)) dt`, m/s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_dv_i"))]
    pub dv_i: Vec3<T>,
    /// Displacement in `I` since the current disagreement began, `∫ dv_i dt`, m.
    #[cfg_attr(feature = "serde", serde(rename = "acc_dp_i"))]
    pub dp_i: Vec3<T>,
    /// Path length of the velocity since the disagreement began, `∫|ḡ − LP(f_I)| dt` (`ḡ` the
    /// short-term mean), m/s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_path_m_s"))]
    pub path_m_s: T,
    /// `q_E'_I` when the current disagreement began (restored when the gate closes).
    #[cfg_attr(feature = "serde", serde(rename = "acc_snap_q_e1_i"))]
    pub snap_q_e1_i: Quat<T>,
    /// The inclination low-pass output when the current disagreement began, m/s².
    #[cfg_attr(feature = "serde", serde(rename = "acc_snap_lp_i"))]
    pub snap_lp_i: Vec3<T>,
    /// Its derivative then, m/s³.
    #[cfg_attr(feature = "serde", serde(rename = "acc_snap_lp_rate_i"))]
    pub snap_lp_rate_i: Vec3<T>,
    /// The bias estimate when the current disagreement began, rad/s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_snap_bias_rad_s"))]
    pub snap_bias_rad_s: Vec3<T>,
    /// The scale-factor error estimate `k` then.
    #[cfg_attr(feature = "serde", serde(rename = "acc_snap_gyr_scale_error"))]
    pub snap_gyr_scale_error: Vec3<T>,
    /// Time the means have agreed without interruption while the gate was closed, s.
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_agree_s"))]
    pub agree_s: T,
    /// The variance of the horizontal bias error, `tr P_b − uᵀP_b u` at the last gyro step,
    /// (rad/s)²: the drift the envelope allows for ([`set_bias_uncertainty`](Self::set_bias_uncertainty)).
    #[cfg_attr(feature = "serde", serde(rename = "acc_gate_bias_h_var"))]
    pub bias_h_var: T,
}

/// What the gate decided for one accelerometer sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GateStep {
    /// The sample is rejected (`ACC_REJECTED`): the inclination low-pass holds.
    pub gated: bool,
    /// The gate has just closed and rewound `q_E'_I`, the low-pass and the bias estimate.
    pub rewound: bool,
}

impl<T: Real> AccGate<T> {
    /// Before any sample: armed, nothing in the means.
    pub fn initial() -> Self {
        let z = Vec3::zeros();
        Self {
            lp_i: z,
            n: 0,
            gated_s: T::zero(),
            gated_rot_rad: T::zero(),
            disagree_s: T::zero(),
            w_lp: z,
            rot_m_s2: T::zero(),
            armed: true,
            drift_env_rad: T::zero(),
            dv_i: z,
            dp_i: z,
            path_m_s: T::zero(),
            snap_q_e1_i: Quat::identity(),
            snap_lp_i: z,
            snap_lp_rate_i: z,
            snap_bias_rad_s: z,
            snap_gyr_scale_error: z,
            bias_h_var: T::zero(),
            agree_s: T::zero(),
        }
    }

    /// `true` when every float is finite.
    pub fn is_finite(&self) -> bool {
        let q = &self.snap_q_e1_i;
        is_finite3(&self.lp_i)
            && self.gated_s.is_finite_val()
            && self.gated_rot_rad.is_finite_val()
            && self.disagree_s.is_finite_val()
            && self.rot_m_s2.is_finite_val()
            && self.drift_env_rad.is_finite_val()
            && is_finite3(&self.w_lp)
            && is_finite3(&self.dv_i)
            && is_finite3(&self.dp_i)
            && self.path_m_s.is_finite_val()
            && [q.w, q.i, q.j, q.k].iter().all(|c| c.is_finite_val())
            && is_finite3(&self.snap_lp_i)
            && is_finite3(&self.snap_lp_rate_i)
            && is_finite3(&self.snap_bias_rad_s)
            && is_finite3(&self.snap_gyr_scale_error)
            && self.bias_h_var.is_finite_val()
            && self.agree_s.is_finite_val()
    }

    /// Gyro step: the variance of the horizontal bias error from the bias covariance's trace
    /// and its vertical part `uᵀP_b u` (`u` the vertical in the body frame), clamped at 0.
    #[inline]
    pub fn set_bias_uncertainty(&mut self, trace_p: T, p_up: T) {
        let v = trace_p - p_up;
        self.bias_h_var = if v > T::zero() { v } else { T::zero() };
    }

    /// Gyro step: the specific force a rotation makes at a sensor `r` off the rotation centre,
    /// `|ω|²·r + |ω̇|·r` (centripetal and tangential), from the rate `w` low-passed like the
    /// gate's mean with gain `k` (`ω̇` of the raw rate would be gyro noise / dt): the gate allows
    /// this much disagreement (it is motion the gyro confirms).
    #[inline]
    pub fn track_rotation(&mut self, w: &Vec3<T>, k: T, lever_arm_m: T, dt_s: T) {
        let dw = (w - self.w_lp) * k;
        self.w_lp += dw;
        let a_rot = (self.w_lp.norm_squared() + norm(&dw) / dt_s) * lever_arm_m;
        self.rot_m_s2 += (a_rot - self.rot_m_s2) * k;
    }

    /// Accelerometer step: the short-term mean of the specific force in `I` (gain `k`, a
    /// running mean at first).
    #[inline]
    pub fn track_mean(&mut self, acc_i: &Vec3<T>, k: T) {
        self.n = sat_inc(self.n);
        self.lp_i += (acc_i - self.lp_i) * ramp(k, self.n);
    }
}

/// The gate for one accelerometer sample `acc_i` (in `I`), after [`AccGate::track_mean`]:
/// armed, it follows a disagreement and closes, holds or opens; it rewinds the inclination and
/// the bias when it closes. It runs once the low-pass has settled (`acc_time_s > τ_acc`), and
/// not while a recovery's fast correction runs (the residuals above `recovery_end_rad`).
#[inline]
pub(super) fn step<T: Real>(
    s: &mut RobustState<T>,
    p: &RobustParams<T>,
    acc_i: &Vec3<T>,
    dt_s: T,
) -> GateStep {
    let mut out = GateStep {
        gated: false,
        rewound: false,
    };
    if !(p.acc_gate && s.acc_initialized && s.acc_time_s > p.tau_acc_s && !s.recovery.is_fast()) {
        return out;
    }
    // The filter's own estimate of the specific force's mean in I (held, and rewound, while
    // gated).
    let lp = s.acc_lp_i;
    let nl = norm(&lp);
    let (angle, norm_ok) = excess_angle(s, p, &lp, nl, dt_s);
    let g = &mut s.gate;
    if !g.armed {
        if angle <= p.acc_gate_angle_rad && norm_ok {
            g.armed = true;
        }
        return out;
    }
    let was_gated = g.gated_s > T::zero();
    let mut allowed = p.acc_gate_angle_rad + g.rot_m_s2 / nl;
    if was_gated {
        let bp = &s.bias.bias_p;
        let p_max = bp[(0, 0)].max(bp[(1, 1)]).max(bp[(2, 2)]);
        allowed += p_max.sqrt_ieee() * g.gated_s + p.acc_gate_scale_factor * g.gated_rot_rad;
    }
    let disagree = !(angle <= allowed && norm_ok);
    if disagree && !(g.disagree_s > T::zero()) && !was_gated {
        // A disagreement begins: remember the inclination as it is now.
        g.snap_q_e1_i = s.q_e1_i;
        g.snap_lp_i = s.acc_lp_i;
        g.snap_lp_rate_i = s.acc_lp_rate_i;
        g.snap_bias_rad_s = s.bias.bias_rad_s;
        g.snap_gyr_scale_error = s.bias.gyr_scale_error;
        g.dv_i = Vec3::zeros();
        g.dp_i = Vec3::zeros();
        g.path_m_s = T::zero();
    }
    if !(disagree || was_gated) {
        // Agreement: no disagreement lasts (its velocity and displacement are zeroed when the
        // next one begins), and the gate is open.
        g.disagree_s = T::zero();
        return out;
    }
    let (close, stay) = close_or_stay(s, p, acc_i, &lp, nl, disagree, was_gated, dt_s);
    let g = &mut s.gate;
    if close || stay {
        if !(g.gated_s > T::zero()) {
            // The gate closes: undo what the samples since the disagreement began did to the
            // inclination and the bias (they were this linear acceleration).
            s.q_e1_i = g.snap_q_e1_i;
            s.acc_lp_i = g.snap_lp_i;
            s.acc_lp_rate_i = g.snap_lp_rate_i;
            s.bias.bias_rad_s = g.snap_bias_rad_s;
            s.bias.gyr_scale_error = g.snap_gyr_scale_error;
            out.rewound = true;
        }
        g.gated_s = (g.gated_s + dt_s).min(T::lit(TIME_MAX_S));
        g.gated_rot_rad = (g.gated_rot_rad + s.last_rate_rad_s * dt_s).min(T::lit(TIME_MAX_S));
        if g.gated_s < p.acc_gate_max_time_s {
            out.gated = true;
        } else {
            g.armed = false;
            g.disagree_s = T::zero();
        }
    }
    if !out.gated {
        g.gated_s = T::zero();
        g.gated_rot_rad = T::zero();
    }
    out
}

/// The angle between the short-term mean and the low-pass `lp` (norm `nl`) beyond the drift
/// envelope (which it updates), rad, and whether their norms agree (within `acc_gate_norm`
/// plus the rotation allowance).
#[inline]
fn excess_angle<T: Real>(
    s: &mut RobustState<T>,
    p: &RobustParams<T>,
    lp: &Vec3<T>,
    nl: T,
    dt_s: T,
) -> (T, bool) {
    let g = &mut s.gate;
    let ng = norm(&g.lp_i);
    // The angle θ between the two as the chord of their directions, 2·sin(θ/2) =
    // √(2 − 2·cos θ): monotonic on [0, π], within 0.3 % of θ below 15° (the bounds it meets
    // are a few degrees), and no arctangent on the per-sample path.
    let cos = lp.dot(&g.lp_i) / (nl * ng);
    let chord2 = T::lit(2.0) - T::lit(2.0) * cos;
    let angle = if chord2 > T::zero() {
        chord2.sqrt_ieee()
    } else {
        T::zero()
    };
    // What gyro drift explains: an unlearned bias tilts the estimate, and so moves the specific
    // force away from the low-pass, no faster than the bias (the larger of
    // `acc_gate_drift_rad_s` and 3σ of the horizontal bias error) plus the scale-factor share;
    // the envelope follows the angle down at once and up at that rate, and only the excess
    // counts as disagreement (a linear acceleration's onset is faster than any drift).
    let b3 = p.acc_gate_drift_sigmas * p.acc_gate_drift_sigmas * g.bias_h_var;
    let floor = p.acc_gate_drift_rad_s;
    let drift = if b3 > floor * floor {
        b3.sqrt_ieee()
    } else {
        floor
    };
    let rise = (drift + p.acc_gate_scale_factor * s.last_rate_rad_s) * dt_s;
    let env = g.drift_env_rad + rise;
    g.drift_env_rad = if angle < env { angle } else { env };
    let norm_ok = (ng - nl).abs() <= p.acc_gate_norm * nl + g.rot_m_s2;
    (angle - g.drift_env_rad, norm_ok)
}

/// During a disagreement (or while gated): integrates the velocity change and the displacement
/// and decides whether the gate closes now (`close`) or stays closed (`stay`).
///
/// Closes once the velocity change and the displacement since the disagreement began are both
/// beyond a hand's and the velocity change is one-way (at least [`ACC_GATE_ONE_WAY`] of the path
/// the short-term mean's velocity took: a push that has not turned; a hand's shaking turns
/// within the episode). Stays closed until the velocity change is back within a quarter of the
/// bound, plus what the held estimate's own tilt error makes of it (`2σ_tilt·g·t`), and the
/// means agree: a motion that returns is then rejected whole, outward and return push alike, so
/// the samples that are taken still average its linear acceleration out (a gate that reopened
/// as soon as the means agreed took the return push alone and tilted the estimate). Or until
/// the means have agreed for `acc_gate_agree_time_s`: a velocity change that never comes back
/// (a vehicle's, a burst's) must not hold the gate for its full `acc_gate_max_time_s`, during
/// which a second push would find it closed and, once it timed out, open.
#[inline]
#[allow(clippy::too_many_arguments)]
fn close_or_stay<T: Real>(
    s: &mut RobustState<T>,
    p: &RobustParams<T>,
    acc_i: &Vec3<T>,
    lp: &Vec3<T>,
    nl: T,
    disagree: bool,
    was_gated: bool,
    dt_s: T,
) -> (bool, bool) {
    let g = &mut s.gate;
    g.path_m_s += norm(&(g.lp_i - lp)) * dt_s;
    g.disagree_s = (g.disagree_s + dt_s).min(T::lit(TIME_MAX_S));
    // A vehicle's linear acceleration stays within a few g; a sample beyond
    // `ACC_GATE_MAX_PUSH_G`·g is an impact (a tap, a bump), whose impulse is a bounce, and, when
    // the rate is too low to resolve it, one sample held over the whole step inflates it: it
    // counts with that norm at most.
    let d = acc_i - lp;
    let d2 = d.norm_squared();
    let cap = T::lit(ACC_GATE_MAX_PUSH_G) * nl;
    let d = if d2 > cap * cap {
        d * (cap / d2.sqrt_ieee())
    } else {
        d
    };
    g.dv_i += d * dt_s;
    g.dp_i += g.dv_i * dt_s;
    let v2 = p.acc_gate_velocity_m_s * p.acc_gate_velocity_m_s;
    let dv2 = g.dv_i.norm_squared();
    let close = disagree
        && g.disagree_s >= p.acc_gate_min_time_s
        && !(dv2 < v2)
        && !(norm(&g.dp_i) < p.acc_gate_displacement_m)
        && !(dv2 < T::lit(ACC_GATE_ONE_WAY * ACC_GATE_ONE_WAY) * g.path_m_s * g.path_m_s);
    // Agreement with the held estimate for `acc_gate_agree_time_s` reopens the gate whatever
    // the velocity says: a vehicle's velocity change does not come back, and the re-acquisition
    // must be bounded.
    g.agree_s = if disagree {
        T::zero()
    } else {
        (g.agree_s + dt_s).min(T::lit(TIME_MAX_S))
    };
    let stay = was_gated && {
        let v_back = p.acc_gate_velocity_m_s * T::lit(0.25)
            + T::lit(2.0) * nl * s.unc.sigma_tilt_rad() * g.disagree_s;
        disagree || (!(dv2 < v_back * v_back) && g.agree_s < p.acc_gate_agree_time_s)
    };
    (close, stay)
}

/// During a recovery: the sample `acc_i` (in `I`) is farther than `acc_outlier_rad` from both
/// the short-term mean and the low-pass, i.e. no rotation the gyro allows explains it (the
/// low-pass is the attitude as the gyro carried it; the short-term mean follows a true jump
/// within `acc_gate_tau_s`). Compared by cosines, no arctangent.
#[inline]
pub(super) fn outlier<T: Real>(s: &RobustState<T>, p: &RobustParams<T>, acc_i: &Vec3<T>) -> bool {
    let cos_max = p.acc_outlier_rad.cos();
    let na = norm(acc_i);
    let far = |v: &Vec3<T>| {
        let nv = norm(v);
        !(v.dot(acc_i) > cos_max * na * nv)
    };
    s.acc_initialized && far(&s.gate.lp_i) && far(&s.acc_lp_i)
}

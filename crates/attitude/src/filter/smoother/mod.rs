//! Offline estimation of a whole log: an error-state (multiplicative) Kalman filter with a
//! fixed-interval (Bryson–Frazier) smoother over the attitude, the gyro bias, the inertial velocity, the
//! gyro scale factor and the accelerometer's latency relative to the gyro.
//! Feature `alloc`; `f64` (offline analysis). Model, equations and sources: `docs/offline.md`.
//!
//! **Model** (`model.rs`): nominal state `x = (q_nav_body, b_gyr, v_nav, k, d)`, error state (13)
//! `δx = (δθ, δb, δv, δk, δd)` with the global attitude error; the gyro and the specific force
//! are inputs of the strapdown and velocity propagation, and the bounded velocity of a hand-held,
//! body-worn or vehicle-borne device makes the inclination observable.
//!
//! **Smoother**: the fixed-interval smoother in the modified Bryson–Frazier form (Bierman,
//! *Fixed interval smoothing with discrete measurements*, Int. J. Control 18(1), 1973; Bierman,
//! *Factorization Methods for Discrete Sequential Estimation*, 1977, Ch. X), for a linear model
//! the same estimate as Rauch–Tung–Striebel (AIAA J. 3(8), 1965; Särkkä, *Bayesian Filtering and
//! Smoothing*, 2013, Sec. 8.2 and Ch. 9 for the extended/error-state form) without inverting the
//! predicted covariance. An adjoint `(λ, Λ)` of the measurements still ahead runs backward (zero
//! at the end) through each scalar update (`K = P⁻h/s`) and each propagation; after the updates
//! of sample `k` it gives the smoothed state from the predicted one `x̂ᵖ_k`:
//!
//! ```text
//! λ ← (I − K hᵀ)ᵀ λ − h ν/s,   Λ ← (I − K hᵀ)ᵀ Λ (I − K hᵀ) + h hᵀ/s,   λ ← Fᵀ λ,   Λ ← Fᵀ Λ F
//! δxˢ_k = −Pᵖ_k λ,   xˢ_k = x̂ᵖ_k ⊕ δxˢ_k,   Pˢ_k = Pᵖ_k − Pᵖ_k Λ Pᵖ_k
//! ```
//!
//! over all thirteen errors, so the constants `κ = (k, d)` (smoothed value: the filter's at the
//! end, `κ_N`) and their uncertainty are in the recursion; only the three attitude variances of
//!
//! # Where each part lives
//!
//! | file | what |
//! |---|---|
//! | `params.rs` | [`SmootherParams`]: noises, bounds, priors, the covariance step |
//! | `model.rs` | the nominal and error state, the strapdown step `predict` and its `F`, `Q`; covariance steps |
//! | `kernels.rs` | the error state's layout, the 9×9 covariance storage and propagation `F P Fᵀ + Q` by blocks, the constants' columns |
//! | `saturation.rs` | clipped samples: their axes, and the process noise of a clipped input |
//! | `update.rs` | the Huber-weighted scalar measurement updates and their record |
//! | `forward.rs` | the forward pass: the filter over the log, its measurements, what it stores |
//! | `adjoint.rs` | the 13×13 kernels of the backward pass: the adjoint through updates and propagation |
//! | `backward.rs` | the backward pass: the smoothed trajectory and its σ |
//!
//! [`smooth`] runs the online filter (rest, magnetic disturbances, the start attitude, gravity),
//! then the forward and the backward pass; [`smooth_log`] measures the magnetometer latency first.

mod adjoint;
mod backward;
mod forward;
mod kernels;
mod model;
mod params;
mod saturation;
mod update;

#[cfg(test)]
mod tests;

pub use params::SmootherParams;

use crate::filter::robust::offline::with_log_mag_delay;
use crate::filter::robust::{Robust, RobustParams};
use crate::filter::{ImuSample, OrientationFilter, Status};
use crate::{Quat, Vec3};
use alloc::vec::Vec;
use kernels::{KD, KG};
use model::vec_ok;

/// The smoothed estimate, one entry per input sample.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothedEstimate {
    /// `q_nav_body` per sample.
    pub attitude: Vec<Quat<f64>>,
    /// Gyro bias per sample, rad/s.
    pub bias_rad_s: Vec<Vec3<f64>>,
    /// Velocity in the navigation frame, m/s.
    pub vel_m_s: Vec<Vec3<f64>>,
    /// 1σ of the inclination error (RMS of the horizontal attitude error, `√(P_xx + P_yy)`), rad.
    pub sigma_tilt_rad: Vec<f64>,
    /// 1σ of the heading error (`√P_zz`), rad.
    pub sigma_heading_rad: Vec<f64>,
    /// Status per sample (the online filter's flags, which select rest and usable magnetometer).
    pub status: Vec<Status>,
    /// The gyro's scale-factor error per body axis `k` estimated from the whole log
    /// (`ω = (1 + k)∘(ω_m − b)`; dimensionless, 0.004 = that axis reads 0.4 % low).
    pub gyr_scale_error: Vec3<f64>,
    /// Its 1σ per axis after the whole log (the prior's, `√(σ_k² + σ_axis²)`, where the log does
    /// not inform it, e.g. without rotation about that axis).
    pub gyr_scale_error_sigma: Vec3<f64>,
    /// The accelerometer's latency `d` relative to the gyro estimated from the whole log, s
    /// (positive: the accelerometer lags).
    pub acc_delay_s: f64,
    /// Its 1σ after the whole log, s (the prior `acc_delay_sigma_s` where the log does not
    /// inform it, e.g. without rotation under gravity).
    pub acc_delay_sigma_s: f64,
    /// The gravity the accelerometer measures, estimated from the whole log, m/s² (the mean
    /// vertical specific force of a bounded velocity: local gravity through the accelerometer's
    /// scale and offset along the vertical).
    pub gravity_m_s2: f64,
    /// Its 1σ after the whole log, m/s².
    pub gravity_sigma_m_s2: f64,
    /// The velocity bound in motion the smoother used, m/s: `vel_sigma_m_s`, or the one chosen
    /// from the log (`SmootherParams::vel_sigma_max_m_s`).
    pub vel_sigma_m_s: f64,
}

/// A velocity measurement of the smoother's velocity state (GNSS): valid at sample `k` (the
/// first sample at or after the fix's time of validity: offline there is no latency to
/// handle), in the smoother's navigation frame (the online filter's: ENU turned by the yaw
/// between them, see [`crate::filter::aiding::Aiding::nav_from_enu_yaw_rad`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityFix {
    /// The sample the fix is valid at.
    pub k: usize,
    /// The velocity, navigation frame, m/s.
    pub vel_nav_m_s: Vec3<f64>,
    /// Its 1σ per axis, m/s (> 0).
    pub sigma_m_s: f64,
}

/// What [`smooth_log`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothedLog {
    /// The smoothed estimates, one per input sample.
    pub estimate: SmoothedEstimate,
    /// The magnetometer latency measured from the log and used, s (`None`: not measured, or no
    /// clear estimate; then `robust.mag_delay_s` was used).
    pub mag_delay_s: Option<f64>,
}

/// The offline pipeline of `attitude run --offline`, `attitude demo` and Python's
/// `robust_offline`: with `measure_mag_delay`, the magnetometer latency is measured from the log
/// ([`log_mag_delay_s`](crate::filter::robust::offline::log_mag_delay_s)) and replaces
/// `robust.mag_delay_s` when found (the same first step as
/// [`robust::offline::forward_backward_log`](crate::filter::robust::offline::forward_backward_log),
/// the earlier forward–backward pipeline, kept as the reference); then the log is smoothed ([`smooth`]).
pub fn smooth_log(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
    measure_mag_delay: bool,
) -> Result<SmoothedLog, crate::ParamError> {
    smooth_log_with_velocity(params, robust, samples, &[], measure_mag_delay)
}

/// [`smooth_log`] with velocity measurements (GNSS, [`VelocityFix`], in sample order): each
/// measures the velocity state, `v_meas = v + n`, `R = σ²·τ/min(Δt, τ)` (`gnss_vel_tau_s`),
/// Huber-weighted; while fixes come
/// (within [`GNSS_FRESH_S`] of the last one) they replace the velocity bound, and the bound is
/// not searched (`vel_sigma_max_m_s` holds between fixes that are further apart, an outage).
/// The body's acceleration then comes from the measured velocity, so the inclination is
/// observable through `v̇ = C·f − g` whatever the vehicle does (a loosely coupled GNSS/INS
/// smoother for the attitude: Groves 2013, Sec. 14.2 and 16.2; Särkkä 2013, Ch. 8–9). Without
/// fixes it is [`smooth_log`] (the same bits).
pub fn smooth_log_with_velocity(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
    vel: &[VelocityFix],
    measure_mag_delay: bool,
) -> Result<SmoothedLog, crate::ParamError> {
    // Invalid parameters are errors before the latency search, not after it.
    params.validate()?;
    robust.validate()?;
    if vel.windows(2).any(|w| w[1].k < w[0].k)
        || vel.iter().any(|f| {
            f.k >= samples.len()
                || !vec_ok(&f.vel_nav_m_s)
                || f.sigma_m_s.is_nan()
                || f.sigma_m_s <= 0.0
        })
    {
        return Err(crate::ParamError::new(
            "velocity fixes",
            f64::NAN,
            "in sample order, each at a sample of the log with a finite velocity and σ > 0",
        ));
    }
    let (robust, mag_delay_s) = with_log_mag_delay(robust, samples, measure_mag_delay);
    Ok(SmoothedLog {
        estimate: smooth_with_velocity(params, robust, samples, vel)?,
        mag_delay_s,
    })
}

/// What the smoother takes from the online filter ([`Robust`] over the log): its status per
/// sample (rest, usable magnetometer), the first attitude it set, gravity (the mean specific
/// force at rest), whether any magnetometer sample was used, and its `dt` bound.
struct Online {
    status: Vec<Status>,
    /// The clipped samples (from `status` and the sensors' ranges).
    sat: saturation::Saturation,
    q_start: Option<Quat<f64>>,
    /// The mean specific-force norm over the rest samples, m/s²; `common.gravity_m_s2` when
    /// fewer than [`MIN_REST_SAMPLES`] (a log without rest).
    g: f64,
    has_mag: bool,
    /// The largest valid `dt`, s (`RobustParams::max_dt_s`: the one `dt` rule).
    max_dt_s: f64,
}

/// The rest samples needed to take gravity from the log.
const MIN_REST_SAMPLES: usize = 100;

/// Runs the online filter over the log.
fn online_pass(
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
) -> Result<Online, crate::ParamError> {
    let gravity_m_s2 = robust.common.gravity_m_s2;
    let limits = robust.common.limits;
    let max_dt_s = robust.max_dt_s;
    let mut online = Robust::new(robust)?;
    let mut status = Vec::with_capacity(samples.len());
    let mut q_start = None;
    let mut g_sum = (0.0, 0usize);
    for s in samples {
        let st = online.update(s);
        if q_start.is_none() && st.contains(Status::ACC_USED) {
            q_start = Some(online.attitude());
        }
        if st.contains(Status::REST) {
            if let Some(a) = s.acc_m_s2.filter(vec_ok) {
                g_sum.0 += a.norm();
                g_sum.1 += 1;
            }
        }
        status.push(st);
    }
    let g = if g_sum.1 > MIN_REST_SAMPLES {
        g_sum.0 / g_sum.1 as f64
    } else {
        gravity_m_s2
    };
    let has_mag = status.iter().any(|s| s.contains(Status::MAG_USED));
    let sat = saturation::Saturation::of_log(samples, &status, &limits);
    Ok(Online {
        status,
        sat,
        q_start,
        g,
        has_mag,
        max_dt_s,
    })
}

/// Smooths a whole log. `samples[k].dt_s` is the time from sample `k − 1` to `k`. Samples with
/// an invalid `dt` or gyro are carried over (the estimate of the previous sample, flagged as
/// online); invalid accelerometer or magnetometer values are skipped.
///
/// The covariance, the measurements and the backward recursion go in steps of up to
/// `params.cov_step_s` ([`SmootherParams::cov_step_s`]; the nominal state at every sample).
/// Stored for the backward pass, per sample: the nominal state (with the estimates of the
/// constants, the gyro scale factor per axis and the accelerometer latency), 112 bytes; per
/// step: the upper triangle of the predicted covariance (45 values), the constants' covariance
/// columns and 4×4 block (52 values) and where its updates begin, 784 bytes; per scalar
/// measurement update `h`, `s` and `ν` (48 bytes; four updates per step in motion, seven at
/// rest). The predicted state and `F` are
/// recomputed from them (the same `predict` steps, in the same order).
pub fn smooth(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
) -> Result<SmoothedEstimate, crate::ParamError> {
    smooth_with_velocity(params, robust, samples, &[])
}

/// The time after a velocity fix during which the smoother takes no velocity bound, s (1 s:
/// ten missed fixes at 10 Hz; after it the bound `vel_sigma_max_m_s` of an outage).
pub const GNSS_FRESH_S: f64 = 1.0;

/// [`smooth`] with velocity measurements ([`smooth_log_with_velocity`]).
fn smooth_with_velocity(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
    vel: &[VelocityFix],
) -> Result<SmoothedEstimate, crate::ParamError> {
    params.validate()?;
    let p = *params;
    let mag = forward::MagModel {
        delay_s: robust.mag_delay_s,
        declination_rad: robust.common.declination_rad,
    };
    let online = online_pass(robust, samples)?;
    let (p, fwd, s) = if vel.is_empty() {
        vel_sigma_from_log(&p, samples, &online, mag)
    } else {
        let pv = SmootherParams {
            vel_sigma_m_s: p.vel_sigma_m_s.max(p.vel_sigma_max_m_s),
            ..p
        };
        let fwd = forward::run(&pv, samples, &online, mag, vel);
        let sm = backward::run(&pv, samples, &online, &fwd);
        (pv, fwd, sm)
    };
    // The constants κ = (k, d, g) (gyro scale-factor error per axis, accelerometer latency,
    // measured gravity): their smoothed value is the filter's at the end, `κ_N` (the nominal
    // state after the last sample, the prior for an empty log), with covariance `P_κκ,N`.
    let (k_n, d_n) = (fwd.x_end.k, fwd.x_end.d);
    let sd_n = |m: usize| fwd.consts.p[m][m].max(0.0).sqrt();
    Ok(SmoothedEstimate {
        attitude: s.attitude,
        bias_rad_s: s.bias,
        vel_m_s: s.vel,
        sigma_tilt_rad: s.sigma_tilt,
        sigma_heading_rad: s.sigma_heading,
        status: online.status,
        gyr_scale_error: k_n,
        gyr_scale_error_sigma: Vec3::new(sd_n(0), sd_n(1), sd_n(2)),
        acc_delay_s: d_n,
        acc_delay_sigma_s: sd_n(KD),
        gravity_m_s2: fwd.x_end.g,
        gravity_sigma_m_s2: sd_n(KG),
        vel_sigma_m_s: p.vel_sigma_m_s,
    })
}

/// The velocity bound chosen from the log (with `vel_sigma_max_m_s` above `vel_sigma_m_s`):
/// from `σ₀ = vel_sigma_m_s`, the smoother (forward and backward pass) with the bound `σ_n`, then
/// `σ_{n+1} = clamp(c·r(σ_n), vel_sigma_m_s, vel_sigma_max_m_s)` with `r` the RMS per axis of the
/// *smoothed* velocity (no search when `r(σ₀)` is at most `vel_rms_hand_max_m_s`: the motion of a
/// hand-held or body-worn device) over the samples in motion and `c = vel_sigma_rms_factor`, until the bound
/// changes by less than [`VEL_SIGMA_REL_TOL`] or after [`VEL_SIGMA_ITER_MAX`] passes; the
/// parameters with the last bound, its forward pass and its smoothed trajectory. A
/// covariance-matching estimate of the bound (the noise parameter matched to the second moment of
/// what the smoother estimates: Mehra, *Approaches to adaptive filtering*, IEEE TAC 17(5), 1972;
/// Myers & Tapley, *Adaptive sequential estimation with unknown noise statistics*, IEEE TAC
/// 21(4), 1976). The smoothed velocity, not the filtered one: a looser bound lets the filtered
/// velocity drift with every small tilt and bias error (BROAD's slow-rotation trial 01: `c·r`
/// climbs to 6.7 m/s on a hand-held log), while the smoothed one, fixed at both ends of each
/// motion, grows slowly with the bound on hand-held data (0.10 → 0.15 m/s for 0.5 → 1 m/s on
/// trial 01) and settles at the motion's own scale on a vehicle's (1.45 → 1.78 m/s on the
/// demo's multirotor; docs/offline.md, "The velocity bound chosen from the log").
fn vel_sigma_from_log(
    p: &SmootherParams,
    samples: &[ImuSample<f64>],
    online: &Online,
    mag: forward::MagModel,
) -> (SmootherParams, forward::Forward, backward::Smoothed) {
    let mut pv = *p;
    let mut fwd = forward::run(&pv, samples, online, mag, &[]);
    let mut sm = backward::run(&pv, samples, online, &fwd);
    if p.vel_sigma_max_m_s <= p.vel_sigma_m_s {
        return (pv, fwd, sm);
    }
    // Hand-held or body-worn: the smoothed velocity stays within the hand's scale.
    match motion_vel_rms(&sm.vel, &online.status) {
        Some(r) if r > p.vel_rms_hand_max_m_s => {}
        _ => return (pv, fwd, sm),
    }
    for _ in 1..VEL_SIGMA_ITER_MAX {
        let Some(r) = motion_vel_rms(&sm.vel, &online.status) else {
            break;
        };
        let next = (p.vel_sigma_rms_factor * r).clamp(p.vel_sigma_m_s, p.vel_sigma_max_m_s);
        if (next - pv.vel_sigma_m_s).abs() <= VEL_SIGMA_REL_TOL * pv.vel_sigma_m_s {
            break;
        }
        pv.vel_sigma_m_s = next;
        fwd = forward::run(&pv, samples, online, mag, &[]);
        sm = backward::run(&pv, samples, online, &fwd);
    }
    (pv, fwd, sm)
}

/// The relative change of the velocity bound below which its search stops.
const VEL_SIGMA_REL_TOL: f64 = 0.1;
/// The most smoother passes of the search (the first with `vel_sigma_m_s` included).
const VEL_SIGMA_ITER_MAX: usize = 6;

/// The RMS per axis of the velocity `vel` over the samples in motion (not at rest), m/s; `None`
/// without such a sample or with a non-finite velocity.
fn motion_vel_rms(vel: &[Vec3<f64>], status: &[Status]) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for (v, st) in vel.iter().zip(status) {
        if !st.contains(Status::REST) {
            sum += v.norm_squared();
            n += 1;
        }
    }
    let r = (sum / (3 * n.max(1)) as f64).sqrt();
    (n > 0 && r.is_finite()).then_some(r)
}

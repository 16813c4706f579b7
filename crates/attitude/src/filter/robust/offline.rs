//! Offline (whole-log) estimation with [`Robust`]: forward–backward smoothing.
//!
//! For a recorded log the estimate at time `t` may use the data after `t`. The smoother runs the
//! online filter three times:
//!
//! 1. **forward** over the log, to learn the bias at the end;
//! 2. **backward** in time, started from that bias. Time reversal turns the kinematics
//!    `q_{k+1} = q_k ⊗ exp(ω_{k+1}·dt_{k+1})` into `q_k = q_{k+1} ⊗ exp(−ω_{k+1}·dt_{k+1})`: the
//!    same filter fed the negated gyro (whose bias is `−b`) and the samples in reverse order;
//! 3. **forward** again, started from the backward pass's bias at the *start* of the log, so
//!    that neither pass spends its first motion phase with a bias learned only from the past.
//!
//! The two estimates of passes 2 and 3 have independent filter lags (one lags behind the
//! motion, the other leads it), so they are fused by their relative rotation,
//! `q = q_f ⊗ exp(½·log(q_f⁻¹ ⊗ q_b))` — the geodesic midpoint, the two-point Fréchet mean on
//! SO(3) (Moakher, *Means and averaging in the group of rotations*, SIAM J. Matrix Anal. Appl.
//! 24(1), 2002). The two bias estimates are combined by a precision-weighted average
//! (`precision_weighted_bias_mean`, weights `P⁻¹`). This is a heuristic average, not a
//! two-filter smoother: the Fraser–Potter combination (IEEE TAC 14(4), 1969) is optimal only
//! for *independent* estimates, and these are not (pass 3 starts from pass 2's bias, and both
//! see the same data), so `(P_f⁻¹ + P_b⁻¹)⁻¹` would overstate the certainty; no covariance is
//! reported for the average. It favours, per direction, the pass whose own filter is more
//! certain.
//!
//! Without any magnetometer sample (6D) the two passes have unrelated headings: before fusing, the
//! backward estimate is rotated about the vertical by the circular mean of the heading
//! difference between the passes.

use super::{Robust, RobustParams};
use crate::filter::{ImuSample, OrientationFilter, Status};
use crate::rotation::{quat_from_rotvec, rotvec_from_quat};
use crate::ParamError;
use crate::{Mat3, Quat, Real, Vec3};
use alloc::vec::Vec;

/// The smoothed estimates, one per input sample.
#[derive(Clone, Debug, PartialEq)]
pub struct OfflineEstimate<T: Real> {
    /// `q_nav_body` per sample.
    pub attitude: Vec<Quat<T>>,
    /// Smoothed gyro bias per sample, rad/s.
    pub bias_rad_s: Vec<Vec3<T>>,
    /// The final forward pass's status flags per sample.
    pub status: Vec<Status>,
}

fn run_backward<T: Real>(
    f: &mut Robust<T>,
    samples: &[ImuSample<T>],
    q_out: &mut Vec<Quat<T>>,
    b_out: &mut Vec<(Vec3<T>, Mat3<T>)>,
) {
    let n = samples.len();
    q_out.clear();
    b_out.clear();
    q_out.resize(n, Quat::identity());
    b_out.resize(n, (Vec3::zeros(), Mat3::zeros()));
    for k in (0..n).rev() {
        let dt = if k + 1 < n {
            let next = &samples[k + 1];
            f.update_gyr(&(-next.gyr_rad_s), next.dt_s);
            next.dt_s
        } else {
            samples[k].dt_s
        };
        if let Some(a) = &samples[k].acc_m_s2 {
            f.update_acc(a, dt);
        }
        if let Some(m) = &samples[k].mag {
            f.update_mag(m, dt);
        }
        q_out[k] = f.attitude();
        b_out[k] = (-f.bias_rad_s(), f.bias_covariance());
    }
}

/// Smooths a whole log (see the [module documentation](self)). `samples[k].dt_s` is the time
/// from sample `k − 1` to `k`. Invalid samples are skipped exactly as online.
///
/// ```
/// use attitude::filter::{ImuSample, robust::{RobustParams, offline::estimate_offline}};
/// use attitude::Vec3;
/// let s = ImuSample {
///     dt_s: 0.01,
///     gyr_rad_s: Vec3::new(0.0, 0.0, 0.01),
///     acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)),
///     mag: Some(Vec3::new(0.0, 20.0, -40.0)),
/// };
/// let est = estimate_offline(RobustParams::<f64>::default(), &vec![s; 500]).unwrap();
/// assert_eq!(est.attitude.len(), 500);
/// ```
pub fn estimate_offline<T: Real>(
    params: RobustParams<T>,
    samples: &[ImuSample<T>],
) -> Result<OfflineEstimate<T>, ParamError> {
    let n = samples.len();
    let mut f = Robust::new(params)?;
    // 1. Forward, for the bias at the end.
    for s in samples {
        f.update(s);
    }
    let (b_end, p_end) = (f.bias_rad_s(), f.bias_covariance());

    // 2. Backward from the end bias; in reversed time a magnetometer latency is a lead.
    let mut pb = params;
    pb.mag_delay_s = -params.mag_delay_s;
    let mut fb = Robust::new(pb)?;
    fb.set_bias(&(-b_end), &p_end);
    let mut q_b = Vec::new();
    let mut bias_b = Vec::new();
    run_backward(&mut fb, samples, &mut q_b, &mut bias_b);

    // 3. Forward from the backward bias at the start.
    let mut ff = Robust::new(params)?;
    if let Some((b0, p0)) = bias_b.first() {
        ff.set_bias(b0, p0);
    }
    let mut q_f = Vec::with_capacity(n);
    let mut bias_f = Vec::with_capacity(n);
    let mut status = Vec::with_capacity(n);
    for s in samples {
        status.push(ff.update(s));
        q_f.push(ff.attitude());
        bias_f.push((ff.bias_rad_s(), ff.bias_covariance()));
    }

    // 6D: align the backward heading to the forward one.
    let has_heading = ff.state().mag.heading_initialized && fb.state().mag.heading_initialized;
    let mut rz = Quat::identity();
    if !has_heading {
        let (mut ss, mut cs) = (T::zero(), T::zero());
        for (a, b) in q_f.iter().zip(&q_b) {
            let d = a * b.inverse();
            let h = T::lit(2.0) * (d.k / d.w).atan();
            if h.is_finite_val() {
                ss += h.sin();
                cs += h.cos();
            }
        }
        let off = ss.atan2(cs);
        rz = quat_from_rotvec(&Vec3::new(T::zero(), T::zero(), off));
    }

    let half = T::lit(0.5);
    let attitude = q_f
        .iter()
        .zip(&q_b)
        .map(|(a, b)| {
            let b = rz * b;
            a * quat_from_rotvec(&(rotvec_from_quat(&(a.inverse() * b)) * half))
        })
        .collect();
    let bias_rad_s = bias_f
        .iter()
        .zip(&bias_b)
        .map(|((bf, pf), (bb, pb))| precision_weighted_bias_mean(bf, pf, bb, pb))
        .collect();
    Ok(OfflineEstimate {
        attitude,
        bias_rad_s,
        status,
    })
}

/// Estimates the latency of the magnetometer relative to the gyro from a log alone (no ground
/// truth), for [`RobustParams::mag_delay_s`].
///
/// A field fixed in the navigation frame obeys `ṁ = −ω × m` in the body frame; with a latency `d`
/// the measured field satisfies `ṁ(t) = −ω(t − d) × m(t)`. The lag `s` (in samples, `|s| ≤
/// max_lag_s/dt`) that minimizes `Σ|ṁ + ω̄(t − s) × m|²` is found by search and refined by a
/// parabola through the minimum and its neighbours; `ṁ` is a central difference over ±20 ms and
/// `ω̄` the gyro averaged over the same window (magnetometers often hold samples). A constant gyro
/// bias only adds a constant. The result is the latency relative to the attitude at the
/// sample's time stamp (half a sample more than the lag behind the gyro values, which the filter
/// holds over the preceding interval). Needs rotation in the log; returns `None` without a clear minimum
/// (fewer than 100 usable samples, or a flat or edge minimum). Assumes a near-constant `dt`.
pub fn estimate_mag_delay_s<T: Real>(samples: &[ImuSample<T>], max_lag_s: T) -> Option<T> {
    let n = samples.len();
    if n < 200 {
        return None;
    }
    let total: f64 = samples.iter().map(|s| s.dt_s.to_f64()).sum();
    let dt = total / n as f64;
    if !(dt > 0.0 && dt.is_finite()) {
        return None;
    }
    let half = ((0.02 / dt).round() as usize).max(1);
    let max_lag = ((max_lag_s.to_f64() / dt).round() as isize).max(1);
    // Prefix sums of the gyro (f64), invalid samples as zero with a validity count.
    let mut cum = Vec::with_capacity(n + 1);
    let mut cnt = Vec::with_capacity(n + 1);
    let (mut c, mut k) = ([0.0f64; 3], 0usize);
    cum.push(c);
    cnt.push(k);
    for s in samples {
        let g = s.gyr_rad_s;
        if g.iter().all(|x| x.is_finite_val()) {
            for i in 0..3 {
                c[i] += g[i].to_f64();
            }
            k += 1;
        }
        cum.push(c);
        cnt.push(k);
    }
    let mag = |i: usize| -> Option<[f64; 3]> {
        let m = samples[i].mag?;
        if m.iter().all(|x| x.is_finite_val()) {
            Some([m.x.to_f64(), m.y.to_f64(), m.z.to_f64()])
        } else {
            None
        }
    };
    let lo = half + max_lag as usize;
    let hi = n.saturating_sub(half + max_lag as usize + 1);
    if hi <= lo + 100 {
        return None;
    }
    // The field's derivative and value at every usable sample, computed once for all lags.
    let inv = 1.0 / (2 * half) as f64 / dt;
    let terms: Vec<(usize, [f64; 3], [f64; 3])> = (lo..hi)
        .filter_map(|i| {
            let (a, b, m) = (mag(i + half)?, mag(i - half)?, mag(i)?);
            Some((i, [0, 1, 2].map(|j| (a[j] - b[j]) * inv), m))
        })
        .collect();
    // The gyro averaged over the window centred on sample c (None if a sample in it is
    // invalid); the lag only shifts the centre, so each mean is computed once.
    let w_mean: Vec<Option<[f64; 3]>> = (0..n)
        .map(|c| {
            let c0 = c.checked_sub(half)?;
            let c1 = c + half + 1;
            if c1 > n {
                return None;
            }
            let cnt_w = cnt[c1] - cnt[c0];
            if cnt_w != c1 - c0 {
                return None;
            }
            Some([0, 1, 2].map(|j| (cum[c1][j] - cum[c0][j]) / cnt_w as f64))
        })
        .collect();
    let cost = |lag: isize| -> (f64, usize) {
        let (mut sum, mut used) = (0.0, 0usize);
        for &(i, dm, m) in &terms {
            let Some(w) = w_mean[(i as isize - lag) as usize] else {
                continue;
            };
            let cr = [
                w[1] * m[2] - w[2] * m[1],
                w[2] * m[0] - w[0] * m[2],
                w[0] * m[1] - w[1] * m[0],
            ];
            let e: f64 = (0..3).map(|j| (dm[j] + cr[j]).powi(2)).sum();
            sum += e;
            used += 1;
        }
        (sum, used)
    };
    let costs: Vec<(f64, usize)> = (-max_lag..=max_lag).map(cost).collect();
    if costs.iter().any(|&(_, u)| u < 100) {
        return None;
    }
    let (imin, _) = costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))?;
    if imin == 0 || imin + 1 == costs.len() {
        return None;
    }
    let (y0, y1, y2) = (costs[imin - 1].0, costs[imin].0, costs[imin + 1].0);
    let curv = y0 - 2.0 * y1 + y2;
    if !(curv > 0.0) {
        return None;
    }
    let frac = 0.5 * (y0 - y2) / curv;
    let lag = (imin as isize - max_lag) as f64 + frac;
    // The filter holds gyro sample k over (t_{k−1}, t_k], so its value belongs to t_k − dt/2,
    // while the magnetometer sample is compared with the attitude at t_k: add half a sample.
    Some(T::lit((lag + 0.5) * dt))
}

/// The precision-weighted average `(P_f⁻¹ + P_b⁻¹)⁻¹·(P_f⁻¹·b_f + P_b⁻¹·b_b)` of two bias
/// estimates (their plain mean when a covariance is singular). The two passes are correlated,
/// so this is a weighting, not a fusion of independent information (see the module docs).
fn precision_weighted_bias_mean<T: Real>(
    bf: &Vec3<T>,
    pf: &Mat3<T>,
    bb: &Vec3<T>,
    pb: &Mat3<T>,
) -> Vec3<T> {
    match (pf.try_inverse(), pb.try_inverse()) {
        (Some(if_), Some(ib)) => match (if_ + ib).try_inverse() {
            Some(p) => p * (if_ * bf + ib * bb),
            None => (bf + bb) * T::lit(0.5),
        },
        _ => (bf + bb) * T::lit(0.5),
    }
}

/// The largest magnetometer latency [`log_mag_delay_s`] looks for, s.
pub const MAX_MAG_DELAY_S: f64 = 0.05;

/// The magnetometer latency of a log, measured from the log itself for the offline pipelines
/// ([`crate::filter::smoother::smooth_log`], [`forward_backward_log`]) and the Python package's
/// `estimate_mag_delay_s`: [`estimate_mag_delay_s`] up to [`MAX_MAG_DELAY_S`] over the samples
/// whose `dt_s` is finite (a rejected row has no time); `None` without magnetometer samples or
/// without a clear estimate.
pub fn log_mag_delay_s<T: Real>(samples: &[ImuSample<T>]) -> Option<T> {
    if !samples.iter().any(|s| s.mag.is_some()) {
        return None;
    }
    let max = T::lit(MAX_MAG_DELAY_S);
    if samples.iter().all(|s| s.dt_s.is_finite_val()) {
        estimate_mag_delay_s(samples, max)
    } else {
        let timed: Vec<ImuSample<T>> = samples
            .iter()
            .filter(|s| s.dt_s.is_finite_val())
            .copied()
            .collect();
        estimate_mag_delay_s(&timed, max)
    }
}

/// What [`forward_backward_log`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct ForwardBackwardLog<T: Real> {
    /// The estimates, one per input sample.
    pub estimate: OfflineEstimate<T>,
    /// The magnetometer latency measured from the log and used, s (`None`: not measured, or
    /// no clear estimate; then `params.mag_delay_s` was used).
    pub mag_delay_s: Option<T>,
}

/// The forward–backward estimate of a whole log, the **reference** that the whole-log
/// smoother ([`crate::filter::smoother::smooth_log`], the pipeline of `attitude run --offline`)
/// is compared with (`broad_eval`'s offline columns without `--smoother`, the smoother bench):
/// when `measure_mag_delay` and the log has magnetometer samples, the magnetometer's latency is
/// measured from the log itself ([`estimate_mag_delay_s`] up to [`MAX_MAG_DELAY_S`], over the
/// samples whose `dt_s` is finite, since a rejected row has no time) and replaces
/// `params.mag_delay_s` when found; then the log is estimated ([`estimate_offline`]). (Named
/// `smooth_log` / `SmoothedLog` before the smoother took those names.)
pub fn forward_backward_log<T: Real>(
    params: RobustParams<T>,
    samples: &[ImuSample<T>],
    measure_mag_delay: bool,
) -> Result<ForwardBackwardLog<T>, ParamError> {
    let (params, mag_delay_s) = with_log_mag_delay(params, samples, measure_mag_delay);
    Ok(ForwardBackwardLog {
        estimate: estimate_offline(params, samples)?,
        mag_delay_s,
    })
}

/// The first step of both offline pipelines ([`crate::filter::smoother::smooth_log`] and
/// [`forward_backward_log`]): with `measure_mag_delay`, the magnetometer latency
/// measured from the log ([`log_mag_delay_s`]) replaces `params.mag_delay_s` when found, and is
/// then kept fixed (`mag_delay_sigma_s = 0`: the whole log's estimate instead of the online
/// filter's running one). Returns the parameters to use and the measured latency.
pub(crate) fn with_log_mag_delay<T: Real>(
    params: RobustParams<T>,
    samples: &[ImuSample<T>],
    measure_mag_delay: bool,
) -> (RobustParams<T>, Option<T>) {
    let mut params = params;
    let mag_delay_s = if measure_mag_delay {
        log_mag_delay_s(samples)
    } else {
        None
    };
    if let Some(d) = mag_delay_s {
        params.mag_delay_s = d;
        params.mag_delay_sigma_s = T::zero();
    }
    (params, mag_delay_s)
}

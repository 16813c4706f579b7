//! Offline estimation of a whole log: an error-state (multiplicative) Kalman filter with a
//! Rauch–Tung–Striebel smoother over the attitude, the gyro bias and the inertial velocity.
//! Feature `alloc`; `f64` (offline analysis). Model, equations and sources: `docs/offline.md`.
//!
//! **Nominal state** `x = (q_nav_body, b_gyr, v_nav)`; **error state** (9) `δx = (δθ, δb, δv)`
//! with the *global* (navigation-frame) attitude error `q = exp(δθ) ⊗ q̂` (Markley, *Attitude
//! error representations for Kalman filtering*, JGCD 26(2), 2003; Solà, *Quaternion kinematics
//! for the error-state Kalman filter*, arXiv:1711.02508, Sec. 7.2 for the global error).
//!
//! **Propagation** with gyro `ω` and specific force `f` (body) held over `dt`:
//!
//! ```text
//! q ← q ⊗ exp((ω − b)·dt),  b ← b,  v ← v + (C f − g·ẑ)·dt          (strapdown, C = C(q))
//! δθ ← δθ − C·dt·δb,  δb ← δb,  δv ← δv − [C f]×·dt·δθ              (F)
//! Q = diag((σ_ω² + (s_ω·|ω|)²·τ_s)·dt·I,  σ_bw²·dt·I,  σ_a²·dt·I)
//! ```
//!
//! The accelerometer is an *input* of the velocity, not a measurement of gravity: linear
//! acceleration is estimated (as `v̇`) instead of filtered out. What makes the inclination
//! observable is that the velocity of a hand-held or body-worn device stays bounded:
//! a tilt error `ε` makes the velocity drift by `g·ε` per second.
//!
//! **Measurements** (sequential scalar updates, Huber-weighted: Huber, *Robust estimation of a
//! location parameter*, Ann. Math. Stat. 35(1), 1964):
//! - bounded velocity `0 = v + n`, `R = σ_v²·τ_v/dt` (a pseudo-measurement whose noise is the
//!   variance of `v` averaged over its correlation time `τ_v`, so the information per second
//!   does not depend on the rate); at detected rest `σ_v,rest` (zero-velocity update, Foxlin,
//!   *Pedestrian tracking with shoe-mounted inertial sensors*, IEEE CG&A 25(6), 2005);
//! - at rest the gyro measures the bias, `ω = b + n`, `R = σ_ω²/dt`;
//! - magnetometer heading `0 = ψ(C m) + n` with `ψ = atan2(m_x, m_y)` (magnetic north = +y),
//!   `R = σ_ψ²·τ_ψ/dt`, where the online filter judged the field undisturbed.
//!
//! **Smoother** (Rauch, Tung & Striebel, AIAA J. 3(8), 1965; Särkkä, *Bayesian Filtering and
//! Smoothing*, 2013, Sec. 8.2 and Ch. 9 for the linearized/extended form): with `x̂ᶠ_k` the filtered
//! and `x̂ᵖ_{k+1}` the predicted nominal state,
//!
//! ```text
//! G_k = Pᶠ_k F_kᵀ (Pᵖ_{k+1})⁻¹
//! δxˢ_k = G_k (xˢ_{k+1} ⊖ x̂ᵖ_{k+1}),      xˢ_k = x̂ᶠ_k ⊕ δxˢ_k
//! Pˢ_k = Pᶠ_k + G_k (Pˢ_{k+1} − Pᵖ_{k+1}) G_kᵀ
//! ```
//!
//! with `⊖` the global attitude error `log(q_a ⊗ q_b⁻¹)` and plain differences for `b`, `v`.
//! Time and memory are linear in the log's length (one 9×9 Cholesky solve per sample).

use crate::filter::robust::offline::log_mag_delay_s;
use crate::filter::robust::{Robust, RobustParams};
use crate::filter::{ImuSample, OrientationFilter, Status};
use crate::rotation::{quat_from_rotvec, rotvec_from_quat, skew};
use crate::{Quat, Vec3};
use alloc::vec::Vec;
use nalgebra::{SMatrix, SVector};

type M9 = SMatrix<f64, 9, 9>;
type V9 = SVector<f64, 9>;

const DEG: f64 = core::f64::consts::PI / 180.0;

/// Parameters of the smoother. Every noise is a density or a time-averaged value, so the model
/// does not depend on the sampling rate (docs/offline.md lists the rate dependence).
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// Velocity bound in motion: 1σ of the velocity averaged over `vel_tau_s`, m/s.
    pub vel_sigma_m_s: f64,
    /// Correlation time of the velocity, s.
    pub vel_tau_s: f64,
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
            vel_sigma_m_s: 0.5,
            vel_tau_s: 1.0,
            rest_vel_sigma_m_s: 0.01,
            mag_sigma_rad: 6.0 * DEG,
            mag_tau_s: 5.0,
            huber_k: 3.0,
            tilt_sigma_init_rad: 2.0 * DEG,
            heading_sigma_init_rad: 10.0 * DEG,
        }
    }
}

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
}

#[derive(Clone, Copy)]
struct Nominal {
    q: Quat<f64>,
    b: Vec3<f64>,
    v: Vec3<f64>,
}

fn dt_ok(dt: f64) -> bool {
    dt.is_finite() && (1e-6..=1.0).contains(&dt)
}

fn vec_ok(v: &Vec3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// `B = −[C f]×·dt`, the velocity error from the attitude error. Without a magnetometer the
/// column of the heading error is dropped: with only a velocity *bound* (no velocity
/// measurement) the heading is unobservable, and keeping the coupling lets accelerations move
/// it (an observability constraint as in Hesch et al., IEEE T-RO 30(1), 2014).
fn coupling(f_n: &Vec3<f64>, dt: f64, heading_observable: bool) -> nalgebra::Matrix3<f64> {
    let mut b = -skew(f_n) * dt;
    if !heading_observable {
        b[(0, 2)] = 0.0;
        b[(1, 2)] = 0.0;
        b[(2, 2)] = 0.0;
    }
    b
}

/// `F P Fᵀ` for the block structure `F = [I A 0; 0 I 0; B 0 I]` (`A = −C·dt`, `B = −[C f]×·dt`):
/// `F P` changes only the rows of `δθ` (`+ A·P_b`) and `δv` (`+ B·P_θ`), and likewise the
/// columns, so the product costs four 3×9 products instead of two dense 9×9 ones.
fn propagate_cov(p: &M9, a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> M9 {
    let mut fp = *p;
    let pb_rows = p.fixed_rows::<3>(3).into_owned();
    let pt_rows = p.fixed_rows::<3>(0).into_owned();
    let mut r0 = fp.fixed_rows_mut::<3>(0);
    r0 += a * pb_rows;
    let mut r6 = fp.fixed_rows_mut::<3>(6);
    r6 += b * pt_rows;
    // (F P) Fᵀ: columns likewise, with the rows of F P.
    let mut out = fp;
    let cb = fp.fixed_columns::<3>(3).into_owned();
    let ct = fp.fixed_columns::<3>(0).into_owned();
    let mut c0 = out.fixed_columns_mut::<3>(0);
    c0 += cb * a.transpose();
    let mut c6 = out.fixed_columns_mut::<3>(6);
    c6 += ct * b.transpose();
    out
}

/// [`scalar_update`] for `h = e_i` (a state measured directly): `P·h` is a column of `P`.
fn unit_update(dx: &mut V9, p: &mut M9, i: usize, z: f64, r: f64, huber_k: f64) {
    let ph = p.column(i).into_owned();
    let s0 = ph[i];
    let s = s0 + r;
    if !(s > 0.0 && s.is_finite()) {
        return;
    }
    let innov = z - dx[i];
    let nrm = innov.abs() / s.sqrt();
    let s = if nrm > huber_k {
        s0 + r * nrm / huber_k
    } else {
        s
    };
    let k = ph / s;
    *dx += k * innov;
    p.ger(-1.0, &k, &ph, 1.0);
}

/// One Huber-weighted scalar Kalman update `z = h·δx + n`, `n ~ N(0, r)`, of `(dx, p)`.
fn scalar_update(dx: &mut V9, p: &mut M9, h: &V9, z: f64, r: f64, huber_k: f64) {
    let ph = *p * h;
    let s = h.dot(&ph) + r;
    if !(s > 0.0 && s.is_finite()) {
        return;
    }
    let innov = z - h.dot(dx);
    let nrm = innov.abs() / s.sqrt();
    // Huber: beyond k σ the residual's weight falls as k/|r|, i.e. its noise grows by |r|/k.
    let (s, ph) = if nrm > huber_k {
        let r2 = r * nrm / huber_k;
        (h.dot(&ph) + r2, ph)
    } else {
        (s, ph)
    };
    let k = ph / s;
    *dx += k * innov;
    p.ger(-1.0, &k, &ph, 1.0);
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

/// The offline pipeline of `attitude run --offline`: with `measure_mag_delay`, the
/// magnetometer latency is measured from the log
/// ([`log_mag_delay_s`]) and replaces
/// `robust.mag_delay_s` when found; then the log is smoothed ([`smooth`]).
pub fn smooth_log(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
    measure_mag_delay: bool,
) -> Result<SmoothedLog, crate::ParamError> {
    let mut robust = robust;
    let mag_delay_s = if measure_mag_delay {
        log_mag_delay_s(samples)
    } else {
        None
    };
    if let Some(d) = mag_delay_s {
        robust.mag_delay_s = d;
    }
    Ok(SmoothedLog {
        estimate: smooth(params, robust, samples)?,
        mag_delay_s,
    })
}

/// Smooths a whole log. `samples[k].dt_s` is the time from sample `k − 1` to `k`. Samples with
/// an invalid `dt` or gyro are carried over (the estimate of the previous sample, flagged as
/// online); invalid accelerometer or magnetometer values are skipped.
pub fn smooth(
    params: &SmootherParams,
    robust: RobustParams<f64>,
    samples: &[ImuSample<f64>],
) -> Result<SmoothedEstimate, crate::ParamError> {
    let n = samples.len();
    let p = *params;
    // The online filter, for rest detection, magnetic-disturbance flags and the start attitude.
    let mag_delay_s = robust.mag_delay_s;
    let mut online = Robust::new(robust)?;
    let mut status = Vec::with_capacity(n);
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
    let g = if g_sum.1 > 100 {
        g_sum.0 / g_sum.1 as f64
    } else {
        9.81
    };
    let has_mag = status.iter().any(|s| s.contains(Status::MAG_USED));

    // Forward filter.
    let mut xf: Vec<Nominal> = Vec::with_capacity(n);
    let mut xp: Vec<Nominal> = Vec::with_capacity(n);
    let mut pf: Vec<M9> = Vec::with_capacity(n);
    let mut pp: Vec<M9> = Vec::with_capacity(n);
    let mut x = Nominal {
        q: q_start.unwrap_or_else(Quat::identity),
        b: Vec3::zeros(),
        v: Vec3::zeros(),
    };
    let mut pm = M9::zeros();
    let t2 = p.tilt_sigma_init_rad * p.tilt_sigma_init_rad;
    pm[(0, 0)] = t2;
    pm[(1, 1)] = t2;
    pm[(2, 2)] = if has_mag {
        p.heading_sigma_init_rad * p.heading_sigma_init_rad
    } else {
        0.0
    };
    let b2 = p.bias_sigma_init_rad_s * p.bias_sigma_init_rad_s;
    for i in 3..6 {
        pm[(i, i)] = b2;
    }
    for i in 6..9 {
        pm[(i, i)] = p.rest_vel_sigma_m_s * p.rest_vel_sigma_m_s;
    }
    let mut started = false;
    for (k, s) in samples.iter().enumerate() {
        let dt = s.dt_s;
        let propagate = started && dt_ok(dt) && vec_ok(&s.gyr_rad_s);
        let acc = s.acc_m_s2.filter(vec_ok);
        if propagate {
            // The specific force of sample k is measured at t_k: rotate it with the attitude at
            // t_k (after this step's rotation), not the one before it (at 95 Hz and 7 rad/s the
            // difference is 4°, a spurious 0.7 m/s² read as tilt).
            let w = s.gyr_rad_s - x.b;
            let q_new = x.q * quat_from_rotvec(&(w * dt));
            let c = q_new.to_rotation_matrix().into_inner();
            let f_n = acc.map(|a| c * a).unwrap_or(Vec3::new(0.0, 0.0, g));
            let mut pn = propagate_cov(&pm, &(-c * dt), &coupling(&f_n, dt, has_mag));
            let qth = (p.gyr_noise_rad_s_sqrt_hz.powi(2)
                + (p.gyr_scale_sigma * s.gyr_rad_s.norm()).powi(2) * p.gyr_scale_tau_s)
                * dt;
            let qb = p.bias_rw_rad_s_sqrt_s.powi(2) * dt;
            let qv = p.acc_noise_m_s2_sqrt_hz.powi(2) * dt;
            for i in 0..3 {
                pn[(i, i)] += qth;
                pn[(i + 3, i + 3)] += qb;
                pn[(i + 6, i + 6)] += qv;
            }
            pm = (pn + pn.transpose()) * 0.5;
            x.q = q_new;
            x.v += (f_n - Vec3::new(0.0, 0.0, g)) * dt;
        }
        started = true;
        xp.push(x);
        pp.push(pm);

        // Measurements.
        let dtm = if dt_ok(dt) { dt } else { 1e-2 };
        let mut dx = V9::zeros();
        let rest = status[k].contains(Status::REST);
        let (sv, huber) = if rest {
            (p.rest_vel_sigma_m_s, f64::INFINITY)
        } else {
            (p.vel_sigma_m_s, p.huber_k)
        };
        let rv = sv * sv * p.vel_tau_s / dtm;
        for i in 0..3 {
            unit_update(&mut dx, &mut pm, 6 + i, -x.v[i], rv, huber);
        }
        if rest && vec_ok(&s.gyr_rad_s) {
            let rg = p.gyr_noise_rad_s_sqrt_hz.powi(2) / dtm;
            let e = s.gyr_rad_s - x.b;
            for i in 0..3 {
                unit_update(&mut dx, &mut pm, 3 + i, e[i], rg, f64::INFINITY);
            }
        }
        let mag_ok =
            status[k].contains(Status::MAG_USED) && !status[k].contains(Status::INITIALIZED);
        if let (true, Some(m)) = (mag_ok, s.mag.filter(vec_ok)) {
            let w = s.gyr_rad_s - x.b;
            let m = if mag_delay_s != 0.0 {
                quat_from_rotvec(&(w * (-mag_delay_s))) * m
            } else {
                m
            };
            // The field in the navigation frame, corrected by the errors estimated so far.
            let q = quat_from_rotvec(&dx.fixed_rows::<3>(0).into_owned()) * x.q;
            let mn = q * m;
            let h2 = mn.x * mn.x + mn.y * mn.y;
            if h2 > 1e-6 * mn.norm_squared() {
                let psi = mn.x.atan2(mn.y);
                let mut h = V9::zeros();
                h[0] = mn.x * mn.z / h2;
                h[1] = mn.y * mn.z / h2;
                h[2] = -1.0;
                // Innovation relative to the error already in dx: z − h·dx is formed inside.
                let z = -psi + h.fixed_rows::<3>(0).dot(&dx.fixed_rows::<3>(0));
                let rm = p.mag_sigma_rad * p.mag_sigma_rad * p.mag_tau_s / dtm;
                scalar_update(&mut dx, &mut pm, &h, z, rm, p.huber_k);
            }
        }
        // Inject the error into the nominal state.
        x.q = quat_from_rotvec(&dx.fixed_rows::<3>(0).into_owned()) * x.q;
        x.b += dx.fixed_rows::<3>(3);
        x.v += dx.fixed_rows::<3>(6);
        pm = (pm + pm.transpose()) * 0.5;
        xf.push(x);
        pf.push(pm);
    }

    // Backward (RTS) pass.
    let mut attitude = alloc::vec![Quat::identity(); n];
    let mut bias = alloc::vec![Vec3::zeros(); n];
    let mut vel = alloc::vec![Vec3::zeros(); n];
    let mut s_tilt = alloc::vec![0.0; n];
    let mut s_head = alloc::vec![0.0; n];
    if n == 0 {
        return Ok(SmoothedEstimate {
            attitude,
            bias_rad_s: bias,
            vel_m_s: vel,
            sigma_tilt_rad: s_tilt,
            sigma_heading_rad: s_head,
            status,
        });
    }
    let mut xs = xf[n - 1];
    let mut ps = pf[n - 1];
    attitude[n - 1] = xs.q;
    bias[n - 1] = xs.b;
    vel[n - 1] = xs.v;
    s_tilt[n - 1] = (ps[(0, 0)] + ps[(1, 1)]).max(0.0).sqrt();
    s_head[n - 1] = ps[(2, 2)].max(0.0).sqrt();
    for k in (0..n - 1).rev() {
        let s1 = &samples[k + 1];
        let (xk, pk) = (&xf[k], &pf[k]);
        let propagated = dt_ok(s1.dt_s) && vec_ok(&s1.gyr_rad_s);
        // xˢ_{k+1} ⊖ x̂ᵖ_{k+1}.
        let xp1 = &xp[k + 1];
        let mut d = V9::zeros();
        d.fixed_rows_mut::<3>(0)
            .copy_from(&rotvec_from_quat(&(xs.q * xp1.q.inverse())));
        d.fixed_rows_mut::<3>(3).copy_from(&(xs.b - xp1.b));
        d.fixed_rows_mut::<3>(6).copy_from(&(xs.v - xp1.v));
        let (dxs, p_new) = if propagated {
            let c = xp[k + 1].q.to_rotation_matrix().into_inner();
            let dt = s1.dt_s;
            let f_n = s1
                .acc_m_s2
                .filter(vec_ok)
                .map(|a| c * a)
                .unwrap_or(Vec3::new(0.0, 0.0, g));
            let (a, bm) = (-c * dt, coupling(&f_n, dt, has_mag));
            // G = Pᶠ Fᵀ (Pᵖ)⁻¹  ⇔  Pᵖ Gᵀ = F Pᶠ.
            let mut fp = *pk;
            let mut r0 = fp.fixed_rows_mut::<3>(0);
            r0 += a * pk.fixed_rows::<3>(3);
            let mut r6 = fp.fixed_rows_mut::<3>(6);
            r6 += bm * pk.fixed_rows::<3>(0);
            match pp[k + 1].cholesky() {
                Some(ch) => {
                    let gt = ch.solve(&fp);
                    let g = gt.transpose();
                    let dxs = g * d;
                    let pn = pk + g * ((ps - pp[k + 1]) * gt);
                    (dxs, (pn + pn.transpose()) * 0.5)
                }
                None => (V9::zeros(), *pk),
            }
        } else {
            // No propagation between k and k+1: x̂ᵖ_{k+1} = x̂ᶠ_k.
            (d, ps)
        };
        xs = Nominal {
            q: quat_from_rotvec(&dxs.fixed_rows::<3>(0).into_owned()) * xk.q,
            b: xk.b + dxs.fixed_rows::<3>(3),
            v: xk.v + dxs.fixed_rows::<3>(6),
        };
        ps = p_new;
        attitude[k] = xs.q;
        bias[k] = xs.b;
        vel[k] = xs.v;
        s_tilt[k] = (ps[(0, 0)] + ps[(1, 1)]).max(0.0).sqrt();
        s_head[k] = ps[(2, 2)].max(0.0).sqrt();
    }
    Ok(SmoothedEstimate {
        attitude,
        bias_rad_s: bias,
        vel_m_s: vel,
        sigma_tilt_rad: s_tilt,
        sigma_heading_rad: s_head,
        status,
    })
}

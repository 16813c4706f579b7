//! The forward pass: the error-state Kalman filter over the log, in covariance steps
//! ([`step_ends`]), storing what the backward pass needs.
//!
//! **Measurements** at each step's last sample, with the noise of the step's duration
//! (sequential scalar updates, Huber-weighted, [`update`](super::update)):
//! - bounded velocity `0 = v + n`, `R = σ_v²·τ_v/dt` (a pseudo-measurement whose noise is the
//!   variance of `v` averaged over its correlation time `τ_v`, so the information per second
//!   does not depend on the rate); at detected rest `σ_v,rest` (zero-velocity update, Foxlin,
//!   *Pedestrian tracking with shoe-mounted inertial sensors*, IEEE CG&A 25(6), 2005);
//! - at rest the gyro measures the bias, `ω = b + n`, `R = σ_ω²/dt`;
//! - magnetometer heading `0 = ψ(C m) + n` with `ψ = atan2(m_x, m_y)` (magnetic north = +y),
//!   `R = σ_ψ²·τ_ψ/dt`, where the online filter judged the field undisturbed.
//!
//! Stored per sample: the nominal state after it (`x̂ᶠ`); per covariance step: the predicted
//! covariance of the nine errors (upper triangle), the constants' columns and block, and where
//! its updates begin; per scalar update its `h`, `s` and `ν` ([`Update`]).

// The diagonals and the samples are indexed as the equations do.
#![allow(clippy::needless_range_loop)]

use super::kernels::{
    f_rows, mirror_upper, pack, propagate_consts, propagate_cov, ConstCov, ConstPrior, Packed, ATT,
    BIAS, KD, KG, M9, N9, NK, V9, VEL,
};
use super::model::{dt_ok, predict, propagates, step_ends, v3, vec_ok, Nominal, Step};
use super::params::SmootherParams;
use super::update::{scalar_update, unit_update, Update};
use super::{Online, VelocityFix, GNSS_FRESH_S};
use crate::filter::{ImuSample, Status};
use crate::rotation::quat_from_rotvec;
use crate::{Quat, Vec3};
use alloc::vec::Vec;

/// `a` wrapped to `(−π, π]`.
fn wrap_pi(a: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    // (−π, π]: a − 2π·⌈(a − π)/2π⌉.
    a - TAU * <f64 as nalgebra::ComplexField>::ceil((a - PI) / TAU)
}

/// The interval a sample with an invalid `dt` stands for in the measurement noise, s (it
/// propagates nothing; its rest gyro and magnetometer still count).
const CARRIED_DT_S: f64 = 1e-2;

/// What the forward pass leaves for the backward pass.
pub(super) struct Forward {
    /// The last sample of each covariance step, ascending.
    pub step_end: Vec<usize>,
    /// The filtered nominal state after each sample.
    pub xf: Vec<Nominal>,
    /// The predicted covariance of the nine errors at each step (before its updates).
    pub p_prior: Vec<Packed>,
    /// The constants' columns and block at each step (before its updates).
    pub kc_prior: Vec<ConstPrior>,
    /// Every scalar update, step after step.
    pub ups: Vec<Update>,
    /// Where each step's updates begin in `ups`.
    pub ups_start: Vec<usize>,
    /// The nominal state before the first sample.
    pub x0: Nominal,
    /// The nominal state after the last sample (the constants' smoothed values).
    pub x_end: Nominal,
    /// The constants' covariance after the last sample.
    pub consts: ConstCov,
}

/// What a covariance step's measurements take from its samples.
struct StepInputs {
    /// The step's duration (a sample with an invalid `dt` counts [`CARRIED_DT_S`]), s.
    dtm_sum: f64,
    /// Sum, number and duration of the step's valid gyro samples.
    gyr_sum: Vec3<f64>,
    gyr_n: usize,
    gyr_dt: f64,
    /// The step's last usable field: the attitude it was seen with and the body-frame field.
    mag_last: Option<(Quat<f64>, Vec3<f64>)>,
    /// The time since the field before (kept across steps), s.
    mag_gap: f64,
    /// That time summed over the step's usable fields: the interval each measurement stands
    /// for, s.
    mag_span: f64,
    /// The step's last velocity fix: its innovation against the nominal velocity at the fix's
    /// own sample (navigation frame), m/s, and its variance `R`, (m/s)².
    vel_fix: Option<(Vec3<f64>, f64)>,
    /// The time since the last velocity fix (kept across steps; infinite before the first), s.
    since_fix_s: f64,
}

impl StepInputs {
    fn new() -> Self {
        Self {
            dtm_sum: 0.0,
            gyr_sum: Vec3::zeros(),
            gyr_n: 0,
            gyr_dt: 0.0,
            mag_last: None,
            mag_gap: 0.0,
            mag_span: 0.0,
            vel_fix: None,
            since_fix_s: f64::INFINITY,
        }
    }

    /// Adds sample `s` (its status `st`) after the propagation to `x`; `mag_delay_s` rotates
    /// the field back by the magnetometer's latency; `max_dt_s`: the online filter's `dt` bound.
    fn add(
        &mut self,
        s: &ImuSample<f64>,
        st: Status,
        x: &Nominal,
        mag_delay_s: f64,
        max_dt_s: f64,
    ) {
        let dtm = if dt_ok(s.dt_s, max_dt_s) {
            s.dt_s
        } else {
            CARRIED_DT_S
        };
        self.dtm_sum += dtm;
        self.since_fix_s += dtm;
        if vec_ok(&s.gyr_rad_s) {
            self.gyr_sum += s.gyr_rad_s;
            self.gyr_n += 1;
            self.gyr_dt += dtm;
        }
        self.mag_gap += dtm;
        if let Some(m) = s.mag.filter(vec_ok) {
            if st.contains(Status::MAG_USED) && !st.contains(Status::INITIALIZED) {
                let w = x.rate(&s.gyr_rad_s);
                let m = if mag_delay_s != 0.0 {
                    quat_from_rotvec(&(w * (-mag_delay_s))) * m
                } else {
                    m
                };
                self.mag_last = Some((x.q, m));
                self.mag_span += self.mag_gap;
            }
            self.mag_gap = 0.0;
        }
    }

    /// After the step's measurements: a new step begins (the time since the last field goes
    /// on).
    fn next_step(&mut self) {
        (self.dtm_sum, self.mag_span) = (0.0, 0.0);
        (self.gyr_sum, self.gyr_n, self.gyr_dt) = (Vec3::zeros(), 0, 0.0);
        self.mag_last = None;
        self.vel_fix = None;
    }
}

/// The prior of the nominal state and of the covariance: the online filter's first attitude,
/// zero bias, velocity and scale-factor error, the latency prior; the constants' prior
/// `P_kk = σ_k²·𝟙𝟙ᵀ + σ_axis²·I`, `σ_d²`; the nine errors' variances (the heading's zero
/// without a magnetometer).
fn prior(p: &SmootherParams, online: &Online) -> (Nominal, ConstCov, M9) {
    let x = Nominal {
        q: online.q_start.unwrap_or_else(Quat::identity),
        b: Vec3::zeros(),
        v: Vec3::zeros(),
        k: Vec3::zeros(),
        d: p.acc_delay_s,
        g: online.g,
    };
    let mut sc = ConstCov {
        c: [[0.0; N9]; NK],
        p: [[0.0; NK]; NK],
        dk: [0.0; NK],
    };
    for j in 0..3 {
        for l in 0..3 {
            sc.p[j][l] = p.gyr_scale_error_sigma * p.gyr_scale_error_sigma;
        }
        sc.p[j][j] += p.gyr_scale_axis_sigma * p.gyr_scale_axis_sigma;
    }
    sc.p[KD][KD] = p.acc_delay_sigma_s * p.acc_delay_sigma_s;
    sc.p[KG][KG] = p.gravity_sigma_m_s2 * p.gravity_sigma_m_s2;
    let mut pm: M9 = [[0.0; N9]; N9];
    let t2 = p.tilt_sigma_init_rad * p.tilt_sigma_init_rad;
    pm[ATT][ATT] = t2;
    pm[ATT + 1][ATT + 1] = t2;
    pm[ATT + 2][ATT + 2] = if online.has_mag {
        p.heading_sigma_init_rad * p.heading_sigma_init_rad
    } else {
        0.0
    };
    let b2 = p.bias_sigma_init_rad_s * p.bias_sigma_init_rad_s;
    for i in BIAS..BIAS + 3 {
        pm[i][i] = b2;
    }
    for i in VEL..VEL + 3 {
        pm[i][i] = p.rest_vel_sigma_m_s * p.rest_vel_sigma_m_s;
    }
    (x, sc, pm)
}

/// Runs the forward filter over `samples` (with the online filter's verdicts `online`).
pub(super) fn run(
    p: &SmootherParams,
    samples: &[ImuSample<f64>],
    online: &Online,
    mag: MagModel,
    vel: &[VelocityFix],
) -> Forward {
    let n = samples.len();
    let (status, has_mag) = (&online.status, online.has_mag);
    let step_end = step_ends(samples, status, p.cov_step_s, online.max_dt_s);
    let n_steps = step_end.len();
    let mut xf: Vec<Nominal> = Vec::with_capacity(n);
    let mut p_prior: Vec<Packed> = Vec::with_capacity(n_steps);
    let mut kc_prior: Vec<ConstPrior> = Vec::with_capacity(n_steps);
    // The scalar updates of every covariance step and where each step's updates begin in `ups`;
    // reserved at their most (three velocity bounds, three rest gyro at rest, one magnetometer),
    // so never moved.
    let most = step_end
        .iter()
        .map(|&e| 3 + 3 * usize::from(status[e].contains(Status::REST)) + usize::from(has_mag))
        .sum();
    let mut ups: Vec<Update> = Vec::with_capacity(most);
    let mut ups_start: Vec<usize> = Vec::with_capacity(n_steps);
    let (mut x, mut sc, mut pm) = prior(p, online);
    if !vel.is_empty() {
        // With GNSS the log may begin in motion (an aircraft in flight): the initial velocity
        // is unknown within the bound, and the first fix sets it.
        for i in VEL..VEL + 3 {
            pm[i][i] = p.vel_sigma_m_s * p.vel_sigma_m_s;
        }
    }
    let x0 = x;
    // A covariance step combines its samples' steps (`Step::then`); its measurements are applied
    // at its last sample.
    let mut next_end = step_end.iter();
    let mut end_at = next_end.next();
    let mut combined: Option<Step> = None;
    let mut inputs = StepInputs::new();
    let mut fixes = vel.iter().peekable();
    for (k, s) in samples.iter().enumerate() {
        if propagates(samples, k, online.max_dt_s) {
            let st = predict(&x, s, k, online, p);
            x = st.x;
            Step::chain(&mut combined, &st);
        }
        inputs.add(s, status[k], &x, mag.delay_s, online.max_dt_s);
        while let Some(f) = fixes.next_if(|f| f.k <= k) {
            let tau = p.gnss_vel_tau_s;
            let r = f.sigma_m_s * f.sigma_m_s * tau / inputs.since_fix_s.min(tau);
            inputs.vel_fix = Some((f.vel_nav_m_s - x.v, r));
            inputs.since_fix_s = 0.0;
        }
        if end_at != Some(&k) {
            xf.push(x);
            continue;
        }
        end_at = next_end.next();
        if let Some(st) = combined.take() {
            let xr = f_rows(&pm, &st.a, &st.b);
            let p_prev = pm;
            propagate_cov(&p_prev, &st, &xr, &mut pm);
            propagate_consts(&st, &mut sc, &mut pm);
        }

        // The prior of this step, for the backward pass.
        p_prior.push(pack(&pm));
        kc_prior.push((sc.c, sc.p));
        // Measurements, with the noise of the step's duration.
        ups_start.push(ups.len());
        sc.dk = [0.0; NK];
        let rest = status[k].contains(Status::REST);
        let dx = measure(p, &x, rest, &inputs, mag, &mut pm, &mut sc, &mut ups);
        // Inject the error into the nominal state.
        x = x.plus(&dx);
        x.k += v3(&sc.dk, 0);
        x.d += sc.dk[KD];
        x.g += sc.dk[KG];
        mirror_upper(&mut pm);
        xf.push(x);
        inputs.next_step();
    }
    Forward {
        step_end,
        xf,
        p_prior,
        kc_prior,
        ups,
        ups_start,
        x0,
        x_end: x,
        consts: sc,
    }
}

/// What the magnetometer's model takes from the online filter's parameters: its latency
/// relative to the gyro (the field is rotated back by it) and the declination the heading is
/// referenced with (0: magnetic north; the local declination: true north, as online).
#[derive(Clone, Copy)]
pub(super) struct MagModel {
    /// The magnetometer's latency, s.
    pub delay_s: f64,
    /// The magnetic declination, east positive, rad.
    pub declination_rad: f64,
}

/// The measurements of one covariance step at its last sample (nominal state `x`, rest flag
/// `rest`), with the noise of its duration: the step's last velocity fix (GNSS), else the
/// velocity bound (at rest the zero-velocity update, not Huber-weighted; neither while fixes
/// are fresh, [`GNSS_FRESH_S`]), at rest the gyro's mean as the bias, the step's last usable
/// field as a heading (referenced by `mag.declination_rad`). Updates `pm` (its upper triangle)
/// and `sc`, records the updates in `ups`, returns the error estimate `δx` of the nine.
#[allow(clippy::too_many_arguments)]
fn measure(
    p: &SmootherParams,
    x: &Nominal,
    rest: bool,
    inputs: &StepInputs,
    mag: MagModel,
    pm: &mut M9,
    sc: &mut ConstCov,
    ups: &mut Vec<Update>,
) -> V9 {
    let mut dx: V9 = [0.0; N9];
    let (sv, huber) = if rest {
        (p.rest_vel_sigma_m_s, f64::INFINITY)
    } else {
        (p.vel_sigma_m_s, p.huber_k)
    };
    if let Some((innovation, r)) = inputs.vel_fix {
        // The fix measures the velocity at its own sample (`R`: `gnss_vel_tau_s`); it is applied at the
        // step's end (at most `cov_step_s` later) with its innovation against the nominal
        // velocity at that sample, so the velocity's change in between is the strapdown's, not
        // an error (the error state changes little over the step: first order).
        for i in 0..3 {
            let z = innovation[i];
            let up = unit_update(&mut dx, pm, sc, VEL + i, z, r, huber);
            ups.extend(up);
        }
    } else if inputs.since_fix_s > GNSS_FRESH_S {
        // No fresh fix: the bound, or at rest the zero-velocity update (while fixes come, they
        // measure the velocity: a steady straight flight the online filter flags as rest is
        // not at rest).
        let rv = sv * sv * p.vel_tau_s / inputs.dtm_sum;
        for i in 0..3 {
            let up = unit_update(&mut dx, pm, sc, VEL + i, -x.v[i], rv, huber);
            ups.extend(up);
        }
    }
    if rest && inputs.gyr_n > 0 {
        let rg = p.gyr_noise_rad_s_sqrt_hz.powi(2) / inputs.gyr_dt;
        let e = inputs.gyr_sum / inputs.gyr_n as f64 - x.b;
        for i in 0..3 {
            let up = unit_update(&mut dx, pm, sc, BIAS + i, e[i], rg, f64::INFINITY);
            ups.extend(up);
        }
    }
    if let Some((q, m)) = inputs.mag_last {
        // The field in the navigation frame, corrected by the errors estimated so far (the
        // global attitude error is the same at every sample of the step, to first order).
        let mn = (quat_from_rotvec(&v3(&dx, ATT)) * q) * m;
        let h2 = mn.x * mn.x + mn.y * mn.y;
        if h2 > 1e-6 * mn.norm_squared() {
            // The heading of the horizontal field from the reference's north: magnetic north
            // (+y) turned by the declination east, ψ = atan2(m_x, m_y) − δ, wrapped to ±π.
            let psi = wrap_pi(mn.x.atan2(mn.y) - mag.declination_rad);
            let h = [mn.x * mn.z / h2, mn.y * mn.z / h2, -1.0];
            // Innovation relative to the error already in dx: z − h·dx is formed inside.
            let z = -psi + (h[0] * dx[ATT] + h[1] * dx[ATT + 1] + h[2] * dx[ATT + 2]);
            // The information of the interval the field stands for (the step, or the time
            // since the field before when it comes at a lower rate), at most one independent
            // heading per correlation time.
            let rm =
                p.mag_sigma_rad * p.mag_sigma_rad * p.mag_tau_s / inputs.mag_span.min(p.mag_tau_s);
            let up = scalar_update(&mut dx, pm, sc, &h, z, rm, p.huber_k);
            ups.extend(up);
        }
    }
    dx
}

//! **Nominal state** `x = (q_nav_body, b_gyr, v_nav, k, d)`; **error state** (13)
//! `δx = (δθ, δb, δv, δk, δd)` with the *global* (navigation-frame) attitude error
//! `q = exp(δθ) ⊗ q̂` (Markley, *Attitude error representations for Kalman filtering*, JGCD
//! 26(2), 2003; Solà, *Quaternion kinematics for the error-state Kalman filter*,
//! arXiv:1711.02508, Sec. 7.2 for the global error) and `k` the gyro's scale-factor error per
//! body axis, a constant (`ω_true = (1 + k)∘(ω − b)`; the scale factor as an augmented state: Groves,
//! *Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems*, 2nd ed. 2013,
//! Ch. 4 for the sensor error model, Ch. 14 for estimating its terms as states) and `d` the
//! accelerometer's latency, a constant too (sample `k` holds the specific force of `t_k − d`;
//! a sensor time offset as a state: Li & Mourikis, *Online temporal calibration for camera–IMU
//! systems*, IJRR 33(7), 2014).
//!
//! **Propagation** with gyro `ω` and specific force `f` (body) held over `dt`:
//!
//! ```text
//! q ← q ⊗ exp(ω̂·dt),  b ← b,  v ← v + (C(q ⊗ exp(−ω̂·d)) f − g·ẑ)·dt,  k ← k,  d ← d
//! δθ ← δθ − C·diag(1 + k)·dt·δb + C·diag(ω − b)·dt·δk,  δb ← δb
//! δv ← δv − [C f]×·dt·δθ − (ω_n × C f)·dt·δd,  δk ← δk,  δd ← δd
//! Q = diag((σ_ω² + (s_ω·|ω|)²·τ_s)·dt·I,  σ_bw²·dt·I,  (σ_a² + (|ω × f|·δt_s)²·τ_a)·dt·I,  0,  0)
//! (ω̂ = (1 + k)∘(ω − b), ω_n = C ω̂, C = C(q))
//! ```
//!
//! The scale-factor error of a MEMS gyro is a fraction of a percent and constant over a log; a
//! log that turns the same way for minutes (thousands of degrees) accumulates it into a heading
//! drift that no bias can explain (the bias is pinned by the rest phases), and the
//! white-equivalent `s_ω` term treats it as noise that averages out. On BROAD trial 01 the drift
//! was 8° over 125 s (docs/offline.md, "Gyro scale factor"). Its prior is a common part and a
//! per-axis part, `P_kk = σ_k²·𝟙𝟙ᵀ + σ_axis²·I`: the Coriolis force a vibrating gyro senses is
//! proportional to the velocity of its drive mode (Acar & Shkel, *MEMS Vibratory Gyroscopes*,
//! Springer 2009, Ch. 2), which in a three-axis gyro with one drive (e.g. Tsai & Sue, Sens.
//! Actuators A 158, 2010) scales the three axes together; the sense paths add smaller
//! per-axis errors (docs/offline.md, "Gyro scale factor per axis").
//!
//! `|ω × f|·δt_s` is the acceleration error of a gyro–accelerometer timing error `δt_s` (the
//! specific force rotated with an attitude off by `ω·δt_s`), white-equivalent over `τ_a`; `d`
//! is its constant part, estimated (docs/offline.md, "Accelerometer latency").
//!
//! The accelerometer is an *input* of the velocity, not a measurement of gravity: linear
//! acceleration is estimated (as `v̇`) instead of filtered out. What makes the inclination
//! observable is that the velocity of a hand-held or body-worn device stays bounded:
//! a tilt error `ε` makes the velocity drift by `g·ε` per second.
//!
//!
//! **Covariance steps**: consecutive samples (same rest flag, valid `dt` and gyro, up to
//! `cov_step_s`, 33 ms) share one step of the error-state model, `F = I + Σ E_j`, `Q = Σ Q_j`
//! (first order in `dt`, as the per-sample `F`), with the measurements at its last sample and the
//! noise of its duration; the strapdown integration stays per sample. This divides the matrix
//! work per sample by the samples per step (nine at 286 Hz, three at 95 Hz); below 60 Hz each

use super::kernels::{ATT, BIAS, M3, VEL};
use super::params::SmootherParams;
use super::saturation::add_excess_noise;
use super::Online;
use crate::filter::common::dt_is_valid_up_to;
use crate::filter::{ImuSample, Status};
use crate::rotation::quat_from_rotvec;
use crate::{Quat, Vec3};
use alloc::vec::Vec;

#[derive(Clone, Copy)]
pub(super) struct Nominal {
    pub(super) q: Quat<f64>,
    pub(super) b: Vec3<f64>,
    pub(super) v: Vec3<f64>,
    /// The gyro's scale-factor error per body axis (`ω = (1 + k)∘(ω_m − b)`).
    pub(super) k: Vec3<f64>,
    /// The accelerometer's latency, s.
    pub(super) d: f64,
    /// The gravity the accelerometer measures, m/s² (local gravity through the accelerometer's
    /// scale and offset along the vertical).
    pub(super) g: f64,
}

impl Nominal {
    /// The body rate from a gyro sample, `ω̂ = (1 + k)∘(ω_m − b)`.
    pub(super) fn rate(&self, gyr_rad_s: &Vec3<f64>) -> Vec3<f64> {
        (gyr_rad_s - self.b).component_mul(&self.k.add_scalar(1.0))
    }

    /// `x ⊕ δx` on the attitude, bias and velocity (the first nine errors of `dx`):
    /// `q ← exp(δθ) ⊗ q` (the global error), `b ← b + δb`, `v ← v + δv`; `k` and `d` unchanged.
    pub(super) fn plus(&self, dx: &[f64]) -> Self {
        Self {
            q: quat_from_rotvec(&v3(dx, ATT)) * self.q,
            b: self.b + v3(dx, BIAS),
            v: self.v + v3(dx, VEL),
            ..*self
        }
    }
}

/// The one `dt` rule of the filters ([`dt_is_valid_up_to`]) with the online filter's
/// `max_dt_s`: a sample the online filter rejects as `DT_INVALID` does not propagate here either.
pub(super) fn dt_ok(dt: f64, max_dt_s: f64) -> bool {
    dt_is_valid_up_to(dt, max_dt_s)
}

pub(super) fn vec_ok(v: &Vec3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// One propagation step of the nominal state and what the covariance step needs (of one sample,
/// or of several combined by [`Step::then`]).
#[derive(Clone, Copy)]
pub(super) struct Step {
    /// The predicted nominal state `x̂ᵖ_{k+1}`.
    pub(super) x: Nominal,
    /// `A = −C·dt`, the attitude error from the bias error.
    pub(super) a: M3,
    /// `B = −[C f]×·dt`, the velocity error from the attitude error ([`coupling`]).
    pub(super) b: M3,
    /// Process noise of `δθ` (3×3: a clipped gyro axis adds along its direction), rad².
    pub(super) q_att: M3,
    /// Process noise variance of each axis of `δb`, (rad/s)².
    pub(super) q_bias: f64,
    /// Process noise of `δv` (3×3: a clipped accelerometer axis adds along its direction), (m/s)².
    pub(super) q_vel: M3,
    /// `a_k,j = C_·j·(ω_m − b)_j·dt`, the attitude error from the scale-factor error `δk_j` of
    /// body axis `j` (column `j` of `C·diag(ω_m − b)·dt`).
    pub(super) ak: [[f64; 3]; 3],
    /// `−(ω_n × f_n)·dt`, the velocity error from the accelerometer latency error `δd`.
    pub(super) ad: [f64; 3],
    /// `(0, 0, −dt)`, the velocity error from the measured gravity's error `δg`.
    pub(super) ag: [f64; 3],
}

impl Step {
    /// `acc` followed by `next` as one step ([`Step::then`]; `next` alone when `acc` is empty):
    /// the one way both passes combine a covariance step's samples, so that the backward pass
    /// rebuilds the forward pass's `F` with the same arithmetic.
    pub(super) fn chain(acc: &mut Option<Step>, next: &Step) {
        match acc {
            Some(a) => a.then(next),
            None => *acc = Some(*next),
        }
    }

    /// This step followed by `next` as one step: `F_next·F = I + E + E_next` to first order in
    /// `dt` (the neglected products, e.g. `B_next·A`, are of second order, as in the per-sample
    /// `F` itself), `Q = Q + Q_next`, the nominal state `next`'s.
    pub(super) fn then(&mut self, next: &Step) {
        self.x = next.x;
        self.q_bias += next.q_bias;
        for i in 0..3 {
            for j in 0..3 {
                self.a[i][j] += next.a[i][j];
                self.b[i][j] += next.b[i][j];
            }
            for j in 0..3 {
                self.q_att[i][j] += next.q_att[i][j];
                self.q_vel[i][j] += next.q_vel[i][j];
            }
            for j in 0..3 {
                self.ak[j][i] += next.ak[j][i];
            }
            self.ad[i] += next.ad[i];
            self.ag[i] += next.ag[i];
        }
    }
}

/// The strapdown step from `x` with sample `s`, the `k`-th of the log (gyro and specific force
/// held over `s.dt_s`; a clipped axis of either adds process noise, [`saturation`]).
/// The forward pass and the backward pass both call it, so the backward pass recomputes
/// `x̂ᵖ_{k+1}`, `F_k` and `Pᵖ_{k+1}` from `x̂ᶠ_k` and `Pᶠ_k` instead of storing them (the same
/// arithmetic on the same inputs: the same values).
pub(super) fn predict(
    x: &Nominal,
    s: &ImuSample<f64>,
    k: usize,
    online: &Online,
    p: &SmootherParams,
) -> Step {
    let (g, has_mag) = (x.g, online.has_mag);
    let dt = s.dt_s;
    // The specific force of sample k is measured at t_k: rotate it with the attitude at t_k
    // (after this step's rotation), not the one before it (at 95 Hz and 7 rad/s the difference
    // is 4°, a spurious 0.7 m/s² read as tilt).
    let w_m = s.gyr_rad_s - x.b;
    let w = x.rate(&s.gyr_rad_s);
    let q_new = x.q * quat_from_rotvec(&(w * dt));
    let c = q_new.to_rotation_matrix().into_inner();
    // Measured at t_k − d: rotated with the attitude of that time, `q ⊗ exp(−ω·d)`, i.e.
    // `C·exp(−[θ]×)·f` with `θ = ω·d` (a few milliradians), to second order in `θ`:
    // `f − θ × f + ½ θ × (θ × f)` (the third-order term is below 10⁻⁵·|f| for |θ| < 0.05 rad).
    let acc = s.acc_m_s2.filter(vec_ok);
    let f_n = match acc {
        Some(a) if x.d != 0.0 => {
            let th = w * x.d;
            let ta = th.cross(&a);
            c * (a - ta + th.cross(&ta) * 0.5)
        }
        Some(a) => c * a,
        None => Vec3::new(0.0, 0.0, g),
    };
    let mut a = [[0.0; 3]; 3];
    // A = −C·diag(1 + k)·dt.
    for (i, row) in a.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = -c[(i, j)] * (1.0 + x.k[j]) * dt;
        }
    }
    let qth = (p.gyr_noise_rad_s_sqrt_hz.powi(2)
        + (p.gyr_scale_sigma * s.gyr_rad_s.norm()).powi(2) * p.gyr_scale_tau_s)
        * dt;
    let q_bias = p.bias_rw_rad_s_sqrt_s.powi(2) * dt;
    let ak = core::array::from_fn(|j| core::array::from_fn(|i| c[(i, j)] * w_m[j] * dt));
    let w_n = c * w;
    let w_x_f = w_n.cross(&f_n);
    let qv = (p.acc_noise_m_s2_sqrt_hz.powi(2)
        + (w_x_f.norm() * p.acc_sync_sigma_s).powi(2) * p.acc_sync_tau_s)
        * dt;
    let (mut q_att, mut q_vel) = (diag3(qth), diag3(qv));
    let clip = online.sat.at(k);
    if clip.gyr_axes != 0 {
        let fs = online.sat.gyr_full_scale_rad_s;
        add_excess_noise(&mut q_att, clip.gyr_axes, &clip.gyr_run, &c, fs, dt);
    }
    if clip.acc_axes != 0 {
        let fs = online.sat.acc_full_scale_m_s2;
        add_excess_noise(&mut q_vel, clip.acc_axes, &clip.acc_run, &c, fs, dt);
    }
    // ∂f_n/∂d = −ω_n × f_n (rotating back by ω·d), so δv ← δv − (ω_n × f_n)·dt·δd.
    let ad = if acc.is_some() {
        [-w_x_f.x * dt, -w_x_f.y * dt, -w_x_f.z * dt]
    } else {
        [0.0; 3]
    };
    Step {
        x: Nominal {
            q: q_new,
            b: x.b,
            v: x.v + (f_n - Vec3::new(0.0, 0.0, g)) * dt,
            k: x.k,
            d: x.d,
            g: x.g,
        },
        a,
        b: coupling(&f_n, dt, has_mag),
        q_att,
        q_bias,
        q_vel,
        ak,
        ad,
        ag: [0.0, 0.0, -dt],
    }
}

/// `B = −[C f]×·dt`, the velocity error from the attitude error. Without a magnetometer the
/// column of the heading error is dropped: with only a velocity *bound* (no velocity
/// measurement) the heading is unobservable, and keeping the coupling lets accelerations move
/// it (an observability constraint as in Hesch et al., IEEE T-RO 30(1), 2014).
fn coupling(f_n: &Vec3<f64>, dt: f64, heading_observable: bool) -> M3 {
    let (x, y, z) = (f_n.x * dt, f_n.y * dt, f_n.z * dt);
    // −[f]× = [[0, z, −y], [−z, 0, x], [y, −x, 0]] (times dt).
    let mut b = [[0.0, z, -y], [-z, 0.0, x], [y, -x, 0.0]];
    if !heading_observable {
        for row in &mut b {
            row[2] = 0.0;
        }
    }
    b
}

/// Whether sample `k` propagates the state from sample `k − 1`: not the first, nor one with an
/// invalid `dt` or gyro (those carry the state of the sample before).
/// `max_dt_s`: the online filter's bound.
pub(super) fn propagates(samples: &[ImuSample<f64>], k: usize, max_dt_s: f64) -> bool {
    k > 0 && dt_ok(samples[k].dt_s, max_dt_s) && vec_ok(&samples[k].gyr_rad_s)
}

/// The last sample of each covariance step, ascending: a step combines consecutive samples that
/// propagate and share the rest flag, whose `dt` add up to at most `cov_step_s` (with a
/// tolerance of 10⁻⁶ of it, so that e.g. four samples of 5 ms make a step of 20 ms); a sample
/// that does not propagate is a step of its own. A step ends at sample `k` unless `k + 1` can
/// join it (`max_dt_s`: the online filter's bound, [`propagates`]).
pub(super) fn step_ends(
    samples: &[ImuSample<f64>],
    status: &[Status],
    cov_step_s: f64,
    max_dt_s: f64,
) -> Vec<usize> {
    let n = samples.len();
    let rest = |k: usize| status[k].contains(Status::REST);
    let mut ends = Vec::new();
    let mut span = 0.0;
    for k in 0..n {
        if propagates(samples, k, max_dt_s) {
            span += samples[k].dt_s;
        }
        let joins = k + 1 < n
            && propagates(samples, k, max_dt_s)
            && propagates(samples, k + 1, max_dt_s)
            && rest(k) == rest(k + 1)
            && span + samples[k + 1].dt_s <= cov_step_s * (1.0 + 1e-6);
        if !joins {
            ends.push(k);
            span = 0.0;
        }
    }
    ends
}

/// `x·I` (3×3).
fn diag3(x: f64) -> M3 {
    [[x, 0.0, 0.0], [0.0, x, 0.0], [0.0, 0.0, x]]
}

pub(super) fn v3(v: &[f64], i: usize) -> Vec3<f64> {
    Vec3::new(v[i], v[i + 1], v[i + 2])
}

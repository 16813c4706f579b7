//! The backward pass: the modified Bryson–Frazier smoother (Bierman 1973; 1977, Ch. X) over the
//! forward pass's covariance steps, last to first.
//!
//! The adjoint `λ`, `Λ` of the measurements after covariance step `k` (zero after the last)
//! goes back through the updates of step `k` ([`adjoint_update`]; their `P⁻h` from the stored
//! prior, [`update_gains`]), which gives the smoothed error relative to the predicted state,
//! `δxˢ_k = −Pᵖ_k λ` with covariance `Pˢ_k = Pᵖ_k − Pᵖ_k Λ Pᵖ_k` (the same as
//! Rauch–Tung–Striebel for a linear model, without inverting `Pᵖ`), then back through the
//! propagation from `k − 1` ([`adjoint_step`]). The thirteen errors, the constants with them.
//! The predicted state and `F` of each step are recomputed from the stored filtered states (the
//! same [`predict`] steps in the same order: the same values).

// The diagonals and the samples are indexed as the equations do.
#![allow(clippy::needless_range_loop)]

use super::adjoint::{adjoint_step, adjoint_update, attitude_variances, sym_mul, update_gains};
use super::forward::Forward;
use super::kernels::{full_cov, ME, NE, VE};
use super::model::{predict, propagates, Step};
use super::params::SmootherParams;
use super::update::MAX_UPDATES;
use super::Online;
use crate::filter::ImuSample;
use crate::{Quat, Vec3};
use alloc::vec::Vec;

/// The smoothed trajectory, one entry per sample.
pub(super) struct Smoothed {
    pub attitude: Vec<Quat<f64>>,
    pub bias: Vec<Vec3<f64>>,
    pub vel: Vec<Vec3<f64>>,
    pub sigma_tilt: Vec<f64>,
    pub sigma_heading: Vec<f64>,
}

/// Runs the backward pass over the forward pass `fwd` (nothing to do for an empty log: no
/// covariance steps).
pub(super) fn run(
    p: &SmootherParams,
    samples: &[ImuSample<f64>],
    online: &Online,
    fwd: &Forward,
) -> Smoothed {
    let n = samples.len();
    let (step_end, xf, ups) = (&fwd.step_end, &fwd.xf, &fwd.ups);
    let mut out = Smoothed {
        attitude: alloc::vec![Quat::identity(); n],
        bias: alloc::vec![Vec3::zeros(); n],
        vel: alloc::vec![Vec3::zeros(); n],
        sigma_tilt: alloc::vec![0.0; n],
        sigma_heading: alloc::vec![0.0; n],
    };
    let mut lam: VE = [0.0; NE];
    let mut big: ME = [[0.0; NE]; NE];
    let mut ph = [[0.0; NE]; MAX_UPDATES];
    let mut ups_end = ups.len();
    let mut sample_steps: Vec<Step> = Vec::new();
    for (si, &e) in step_end.iter().enumerate().rev() {
        let first = if si == 0 { 0 } else { step_end[si - 1] + 1 };
        let pk = full_cov(&fwd.p_prior[si], &fwd.kc_prior[si]);
        let step_ups = &ups[fwd.ups_start[si]..ups_end];
        update_gains(&pk, step_ups, &mut ph);
        for (up, phj) in step_ups.iter().zip(&ph).rev() {
            adjoint_update(&mut lam, &mut big, up, phj);
        }
        ups_end = fwd.ups_start[si];
        // The step's samples recomputed in the forward pass's order (the same arithmetic: the
        // same values): x̂ᵖ at its end and its combined `F`; without propagation the state
        // carried from the sample before.
        sample_steps.clear();
        sample_steps.extend(
            (first..=e)
                .filter(|&j| propagates(samples, j, online.max_dt_s))
                .map(|j| predict(&xf[j - 1], &samples[j], j, online, p)),
        );
        let mut step = None;
        for st in &sample_steps {
            Step::chain(&mut step, st);
        }
        let xp = match (&step, e) {
            (Some(st), _) => st.x,
            (None, 0) => fwd.x0,
            (None, _) => xf[e - 1],
        };
        let dxs = sym_mul(&pk, &lam).map(|v| -v);
        let var = attitude_variances(&pk, &big);
        let (st_e, sh_e) = ((var[0] + var[1]).max(0.0).sqrt(), var[2].max(0.0).sqrt());
        let xs = xp.plus(&dxs);
        (out.attitude[e], out.bias[e], out.vel[e]) = (xs.q, xs.b, xs.v);
        (out.sigma_tilt[e], out.sigma_heading[e]) = (st_e, sh_e);
        // The samples before the end of the step (predicted from the step's start, with no
        // update in between) get its smoothed error and σ: from one sample to the next the error
        // changes by `E δx` (`A δb`, `a_k δk` on the attitude: under 10⁻⁵ rad at 5 ms) and the
        // σ by the process noise of under `cov_step_s`.
        for j in first..e {
            let xs = xf[j].plus(&dxs);
            (out.attitude[j], out.bias[j], out.vel[j]) = (xs.q, xs.b, xs.v);
            (out.sigma_tilt[j], out.sigma_heading[j]) = (st_e, sh_e);
        }
        if let Some(st) = &step {
            adjoint_step(st, &mut lam, &mut big);
        }
    }
    out
}

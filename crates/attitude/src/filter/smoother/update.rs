//! The measurement updates of the forward filter: sequential scalar Kalman updates,
//! Huber-weighted (Huber, *Robust estimation of a location parameter*, Ann. Math. Stat. 35(1),
//! 1964), on the upper triangle of the nine errors' covariance and the constants' columns, and
//! the record of each update that the backward pass replays ([`Update`]).

// The small matrix kernels index rows and columns as the equations do (`P[i][j]`).
#![allow(clippy::needless_range_loop)]

use super::kernels::{upper, ConstCov, ATT, M9, N9, NK, V9};

/// The Huber-weighted innovation variance: beyond `k` σ the residual's weight falls as
/// `k/|r|`, i.e. its noise `r` grows by `|r|/k` (Huber 1964).
fn huber_s(s0: f64, r: f64, innov: f64, huber_k: f64) -> Option<f64> {
    let s = s0 + r;
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let nrm = innov.abs() / s.sqrt();
    Some(if nrm > huber_k {
        s0 + r * nrm / huber_k
    } else {
        s
    })
}

/// `δx += K·ν`, `P −= K·(P h)ᵀ` with `K = P h / s`, for the thirteen errors: `ph` is the part of
/// `P h` of the nine, `phk = P_κx h` that of the constants (`h` is zero on them). `P` is
/// symmetric and so is the update: only its upper triangle is updated ([`upper`] reads it,
/// [`mirror_upper`] completes it after the sample's last update).
fn apply_gain(
    dx: &mut V9,
    p: &mut M9,
    sc: &mut ConstCov,
    ph: &V9,
    phk: [f64; NK],
    s: f64,
    innov: f64,
) {
    let inv = 1.0 / s;
    let k: V9 = core::array::from_fn(|i| ph[i] * inv);
    for i in 0..N9 {
        dx[i] += k[i] * innov;
        for j in i..N9 {
            p[i][j] -= k[i] * ph[j];
        }
        for m in 0..NK {
            sc.c[m][i] -= k[i] * phk[m];
        }
    }
    for m in 0..NK {
        let kk = phk[m] * inv;
        sc.dk[m] += kk * innov;
        for l in 0..NK {
            sc.p[m][l] -= kk * phk[l];
        }
    }
}

/// [`scalar_update`] for `h = e_i` (a state measured directly): `P·h` is a column of `P`.
pub(super) fn unit_update(
    dx: &mut V9,
    p: &mut M9,
    sc: &mut ConstCov,
    i: usize,
    z: f64,
    r: f64,
    huber_k: f64,
) -> Option<Update> {
    let ph: V9 = core::array::from_fn(|j| upper(p, j, i));
    let innov = z - dx[i];
    let s = huber_s(ph[i], r, innov, huber_k)?;
    let phk = sc.c.map(|c| c[i]);
    apply_gain(dx, p, sc, &ph, phk, s, innov);
    Some(Update::new(&[1.0], i, s, innov))
}

/// One Huber-weighted scalar Kalman update `z = h·δx + n`, `n ~ N(0, r)`, of `(dx, p)`, for an
/// `h` that is zero outside the attitude error (`h = (h_θ, 0, 0, 0)`).
pub(super) fn scalar_update(
    dx: &mut V9,
    p: &mut M9,
    sc: &mut ConstCov,
    h: &[f64; 3],
    z: f64,
    r: f64,
    huber_k: f64,
) -> Option<Update> {
    let ph: V9 = core::array::from_fn(|i| {
        upper(p, i, ATT) * h[0] + upper(p, i, ATT + 1) * h[1] + upper(p, i, ATT + 2) * h[2]
    });
    let s0 = h[0] * ph[ATT] + h[1] * ph[ATT + 1] + h[2] * ph[ATT + 2];
    let innov = z - (h[0] * dx[ATT] + h[1] * dx[ATT + 1] + h[2] * dx[ATT + 2]);
    let s = huber_s(s0, r, innov, huber_k)?;
    let phk =
        sc.c.map(|c| c[ATT] * h[0] + c[ATT + 1] * h[1] + c[ATT + 2] * h[2]);
    apply_gain(dx, p, sc, &ph, phk, s, innov);
    Some(Update::new(h, ATT, s, innov))
}

/// One scalar measurement update of the forward filter, as the backward pass needs it: `h`
/// (its `hn` non-zero entries, on the errors from `h0` on: one for a state measured directly,
/// three for the attitude), the innovation variance `s` (Huber-weighted, as used) and the
/// innovation `ν`. `P⁻h` is recomputed from the sample's prior covariance ([`update_gains`]).
#[derive(Clone, Copy)]
pub(super) struct Update {
    h: [f64; 3],
    hn: u8,
    h0: u8,
    pub(super) s: f64,
    pub(super) innov: f64,
}

/// The most scalar updates in one covariance step: three velocity bounds, three rest gyro axes,
/// one magnetometer heading.
pub(super) const MAX_UPDATES: usize = 7;

impl Update {
    pub(super) fn new(h: &[f64], h0: usize, s: f64, innov: f64) -> Self {
        let mut h3 = [0.0; 3];
        h3[..h.len()].copy_from_slice(h);
        Self {
            h: h3,
            hn: h.len() as u8,
            h0: h0 as u8,
            s,
            innov,
        }
    }

    /// The non-zero entries of `h` and their first index.
    pub(super) fn h(&self) -> (&[f64], usize) {
        (&self.h[..self.hn as usize], self.h0 as usize)
    }
}

//! The backward pass's kernels: the adjoint `(λ, Λ)` of the modified Bryson–Frazier smoother
//! over the thirteen errors (Bierman, *Fixed interval smoothing with discrete measurements*,
//! Int. J. Control 18(1), 1973; Bierman, *Factorization Methods for Discrete Sequential
//! Estimation*, 1977, Ch. X) back through the scalar updates and the propagation, the gains
//! `P⁻h` rebuilt from a step's prior, and the smoothed attitude variances.

// The small matrix kernels index rows and columns as the equations do (`P[i][j]`).
#![allow(clippy::needless_range_loop)]

use super::kernels::{ATT, BIAS, DELAY, GRAV, ME, NE, SCALE, VE, VEL};
use super::model::Step;
use super::update::{Update, MAX_UPDATES};

/// The adjoint `(λ, Λ)` of the modified Bryson–Frazier smoother back through one scalar
/// update (Bierman, *Factorization Methods for Discrete Sequential Estimation*, 1977, Ch. X;
/// Bierman, *Fixed interval smoothing with discrete measurements*, Int. J. Control 18(1), 1973):
/// with `K = P⁻h/s`,
///
/// ```text
/// λ⁻ = (I − K hᵀ)ᵀ λ⁺ − h ν/s,    Λ⁻ = (I − K hᵀ)ᵀ Λ⁺ (I − K hᵀ) + h hᵀ/s
/// ```
///
/// `Λ⁺ − h uᵀ − u hᵀ + (Kᵀu + 1/s) h hᵀ` with `u = Λ⁺K`: only the rows and columns where `h` is
/// non-zero change.
pub(super) fn adjoint_update(lam: &mut VE, big: &mut ME, up: &Update, ph: &VE) {
    let inv = 1.0 / up.s;
    let k: VE = core::array::from_fn(|i| ph[i] * inv);
    let u = sym_mul(big, &k);
    let kl = dot_e(&k, lam) + up.innov * inv;
    let c = dot_e(&k, &u) + inv;
    let (h, h0) = up.h();
    for (a, &ha) in h.iter().enumerate() {
        lam[h0 + a] -= ha * kl;
        for (e, &v) in big[h0 + a].iter_mut().zip(&u) {
            *e -= ha * v;
        }
    }
    for (row, &v) in big.iter_mut().zip(&u) {
        for (a, &ha) in h.iter().enumerate() {
            row[h0 + a] -= v * ha;
        }
    }
    for (a, &ha) in h.iter().enumerate() {
        for (b, &hb) in h.iter().enumerate() {
            big[h0 + a][h0 + b] += c * ha * hb;
        }
    }
}

/// The adjoint back through the propagation `δx_{k+1} = F δx_k + w`: `λ ← Fᵀλ`, `Λ ← Fᵀ Λ F`,
/// with `F = I + E` and `E`'s blocks `A` (`δθ` from `δb`), `a_k` (`δθ` from `δk`), `B` (`δv`
/// from `δθ`) and `a_d` (`δv` from `δd`): `Λ F = Λ + Λ E` changes the columns of `δb`, `δk`,
/// `δd` and `δθ`, `Fᵀ(Λ F)` the same rows (each from the columns or rows of `δθ` and `δv`, so
/// those of `δθ` last).
pub(super) fn adjoint_step(st: &Step, lam: &mut VE, big: &mut ME) {
    let (a, b, ak, ad, ag) = (&st.a, &st.b, &st.ak, &st.ad, &st.ag);
    let fv = |v: &mut VE| {
        for j in 0..3 {
            v[BIAS + j] += a[0][j] * v[ATT] + a[1][j] * v[ATT + 1] + a[2][j] * v[ATT + 2];
        }
        for (j, akj) in ak.iter().enumerate() {
            v[SCALE + j] += akj[0] * v[ATT] + akj[1] * v[ATT + 1] + akj[2] * v[ATT + 2];
        }
        v[DELAY] += ad[0] * v[VEL] + ad[1] * v[VEL + 1] + ad[2] * v[VEL + 2];
        v[GRAV] += ag[0] * v[VEL] + ag[1] * v[VEL + 1] + ag[2] * v[VEL + 2];
        for j in 0..3 {
            v[ATT + j] += b[0][j] * v[VEL] + b[1][j] * v[VEL + 1] + b[2][j] * v[VEL + 2];
        }
    };
    fv(lam);
    for row in big.iter_mut() {
        fv(row);
    }
    for j in 0..3 {
        for c in 0..NE {
            big[BIAS + j][c] +=
                a[0][j] * big[ATT][c] + a[1][j] * big[ATT + 1][c] + a[2][j] * big[ATT + 2][c];
        }
    }
    for c in 0..NE {
        for (j, akj) in ak.iter().enumerate() {
            big[SCALE + j][c] +=
                akj[0] * big[ATT][c] + akj[1] * big[ATT + 1][c] + akj[2] * big[ATT + 2][c];
        }
        big[DELAY][c] += ad[0] * big[VEL][c] + ad[1] * big[VEL + 1][c] + ad[2] * big[VEL + 2][c];
        big[GRAV][c] += ag[0] * big[VEL][c] + ag[1] * big[VEL + 1][c] + ag[2] * big[VEL + 2][c];
    }
    for j in 0..3 {
        for c in 0..NE {
            big[ATT + j][c] +=
                b[0][j] * big[VEL][c] + b[1][j] * big[VEL + 1][c] + b[2][j] * big[VEL + 2][c];
        }
    }
}

/// `P⁻h` of each of a sample's sequential updates from the covariance `P` before the first:
/// the `j`-th sees `P − Σ_{i<j} (P⁻h)_i (P⁻h)_iᵀ / s_i`, so
/// `(P⁻h)_j = P h_j − Σ_{i<j} (P⁻h)_i ((P⁻h)_i·h_j) / s_i` (a few dozen operations instead of
/// storing thirteen values per update).
pub(super) fn update_gains(p: &ME, ups: &[Update], out: &mut [VE; MAX_UPDATES]) {
    debug_assert!(ups.len() <= MAX_UPDATES, "more updates than MAX_UPDATES");
    for j in 0..ups.len() {
        let (h, h0) = ups[j].h();
        let mut v = [0.0; NE];
        for (a, &ha) in h.iter().enumerate() {
            for (e, &pv) in v.iter_mut().zip(&p[h0 + a]) {
                *e += ha * pv;
            }
        }
        for i in 0..j {
            let c = h
                .iter()
                .enumerate()
                .map(|(a, &ha)| out[i][h0 + a] * ha)
                .sum::<f64>()
                / ups[i].s;
            for (e, &o) in v.iter_mut().zip(&out[i]) {
                *e -= c * o;
            }
        }
        out[j] = v;
    }
}

/// `m x` for a symmetric `m`, as `Σ_j x_j·m_j·` (whole rows: independent lanes that the compiler
/// vectorizes, instead of thirteen dependent sums).
pub(super) fn sym_mul(m: &ME, x: &VE) -> VE {
    let mut o = [0.0; NE];
    for (row, &xj) in m.iter().zip(x) {
        for (e, &v) in o.iter_mut().zip(row) {
            *e += xj * v;
        }
    }
    o
}

/// The smoothed variances of the three attitude errors, `Pˢ_ii = P_ii − p_iᵀ Λ p_i` (`p_i` the
/// row `i` of `P`, the covariance the adjoint `Λ` goes with).
pub(super) fn attitude_variances(p: &ME, big: &ME) -> [f64; 3] {
    core::array::from_fn(|i| p[i][i] - dot_e(&p[i], &sym_mul(big, &p[i])))
}

fn dot_e(a: &VE, b: &VE) -> f64 {
    let mut s = 0.0;
    for i in 0..NE {
        s += a[i] * b[i];
    }
    s
}

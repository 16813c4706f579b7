//! The covariance kernels of the nine propagated errors `(δθ, δb, δv)` (9×9, fixed-size
//! row-major arrays on the stack: the structure of `F` and the symmetry of `P` are used by hand,
//! which nalgebra's generic products do not) and of the constants `κ = (δk, δd)` beside them:
//! storage, propagation `F P Fᵀ + Q` by blocks, and the thirteen-error covariance the backward
//! pass reads. The measurement updates are in [`update`](super::update), the backward pass's
//! 13×13 kernels in [`adjoint`](super::adjoint).

// The small matrix kernels index rows and columns as the equations do (`P[i][j]`).
#![allow(clippy::needless_range_loop)]

use super::model::Step;

/// The nine errors propagated per covariance step, in this order: the attitude `δθ` (global,
/// rad), the gyro bias `δb` (rad/s), the velocity `δv` (m/s); `ATT`, `BIAS`, `VEL` are the first
/// index of each (three components each).
pub(super) const N9: usize = 9;
/// The first index of the attitude error `δθ` (its `z`, `ATT + 2`, is the heading).
pub(super) const ATT: usize = 0;
/// The first index of the gyro-bias error `δb`.
pub(super) const BIAS: usize = 3;
/// The first index of the velocity error `δv`.
pub(super) const VEL: usize = 6;
/// The 3×3 blocks of the nine errors' covariance by part: `blk(p, BLK_ATT, BLK_BIAS)` is `P_θb`.
pub(super) const BLK_ATT: usize = 0;
/// The block of `δb`.
pub(super) const BLK_BIAS: usize = 1;
/// The block of `δv`.
pub(super) const BLK_VEL: usize = 2;
pub(super) type M9 = [[f64; N9]; N9];
pub(super) type V9 = [f64; N9];
pub(super) type M3 = [[f64; 3]; 3];
/// The constants of the log in the error state: the gyro's scale-factor error per body axis
/// `δk` (three), the accelerometer's latency `δd` and the gravity it measures `δg`.
pub(super) const NK: usize = 5;
/// The index of the accelerometer latency `δd` among the constants (after the three `δk`).
pub(super) const KD: usize = 3;
/// The index of the measured gravity `δg` among the constants.
pub(super) const KG: usize = 4;
/// The thirteen errors `(δθ, δb, δv, δk, δd)` of the backward pass: the constants follow the
/// nine.
pub(super) const NE: usize = N9 + NK;
/// The first index of the scale-factor errors `δk` among the thirteen.
pub(super) const SCALE: usize = N9;
/// The index of the latency error `δd` among the thirteen.
pub(super) const DELAY: usize = N9 + KD;
/// The index of the gravity error `δg` among the fourteen.
pub(super) const GRAV: usize = N9 + KG;
pub(super) type VE = [f64; NE];
pub(super) type ME = [[f64; NE]; NE];

/// The upper triangle of a symmetric 9×9 matrix, row by row (45 entries): what is stored per
/// sample of the filtered covariance.
pub(super) type Packed = [f64; N9 * (N9 + 1) / 2];

pub(super) fn pack(p: &M9) -> Packed {
    let mut o = [0.0; 45];
    let mut n = 0;
    for i in 0..N9 {
        for j in i..N9 {
            o[n] = p[i][j];
            n += 1;
        }
    }
    o
}

/// Copies the upper triangle of `p` onto the lower one (the measurement updates,
/// [`apply_gain`], keep only the upper triangle).
pub(super) fn mirror_upper(p: &mut M9) {
    for i in 0..N9 {
        for j in i + 1..N9 {
            p[j][i] = p[i][j];
        }
    }
}

/// `P_ij` of a symmetric `p` of which only the upper triangle is current.
#[inline(always)]
pub(super) fn upper(p: &M9, i: usize, j: usize) -> f64 {
    if i <= j {
        p[i][j]
    } else {
        p[j][i]
    }
}

/// The 3×3 block of `p` at rows `3r..3r+3`, columns `3c..3c+3`.
#[inline(always)]
fn blk(p: &M9, r: usize, c: usize) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        row.copy_from_slice(&p[3 * r + i][3 * c..3 * c + 3]);
    }
    m
}

/// Writes block `(r, c)` of `p` and its transpose at `(c, r)`.
fn put_sym(p: &mut M9, r: usize, c: usize, m: &M3) {
    for i in 0..3 {
        for j in 0..3 {
            p[3 * r + i][3 * c + j] = m[i][j];
            p[3 * c + j][3 * r + i] = m[i][j];
        }
    }
}

/// `x + a·b` (3×3).
#[inline(always)]
fn madd(x: &M3, a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = x[i][j] + (a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]);
        }
    }
    o
}

/// `x + a·bᵀ` (3×3).
#[inline(always)]
fn madd_t(x: &M3, a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = x[i][j] + (a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2]);
        }
    }
    o
}

/// The rows of `δθ` and `δv` of `F P` for `F = [I A 0; 0 I 0; B 0 I]` (blocks `δθ, δb, δv`):
/// `X_θ· = P_θ· + A·P_b·`, `X_v· = P_v· + B·P_θ·` (the rows of `δb` are `P_b·`), as blocks
/// `[[X_θθ, X_θb, X_θv], [X_vθ, X_vb, X_vv]]`.
pub(super) fn f_rows(p: &M9, a: &M3, b: &M3) -> [[M3; 3]; 2] {
    let mut x = [[[[0.0; 3]; 3]; 3]; 2];
    for c in 0..3 {
        x[0][c] = madd(&blk(p, BLK_ATT, c), a, &blk(p, BLK_BIAS, c));
        x[1][c] = madd(&blk(p, BLK_VEL, c), b, &blk(p, BLK_ATT, c));
    }
    x
}

/// `Pᵖ = F P Fᵀ + Q` by blocks (symmetric, upper blocks computed and mirrored), with `X = F P`
/// from [`f_rows`]: `(X Fᵀ)_·θ = X_·θ + X_·b·Aᵀ`, `(X Fᵀ)_·b = X_·b`,
/// `(X Fᵀ)_·v = X_·v + X_·θ·Bᵀ`. About 250 multiply–adds instead of two dense 9×9 products.
pub(super) fn propagate_cov(p: &M9, st: &Step, x: &[[M3; 3]; 2], out: &mut M9) {
    let (a, b) = (&st.a, &st.b);
    let [[xtt, xtb, xtv], [xvt, _, xvv]] = x;
    let pbt = blk(p, BLK_BIAS, BLK_ATT);
    let mut tt = madd_t(xtt, xtb, a);
    let tv = madd_t(xtv, xtt, b);
    let mut bb = blk(p, BLK_BIAS, BLK_BIAS);
    let bv = madd_t(&blk(p, BLK_BIAS, BLK_VEL), &pbt, b);
    let mut vv = madd_t(xvv, xvt, b);
    for i in 0..3 {
        for j in 0..3 {
            tt[i][j] += st.q_att[i][j];
            vv[i][j] += st.q_vel[i][j];
        }
        bb[i][i] += st.q_bias;
    }
    // The diagonal blocks are symmetric in exact arithmetic; make them so in floating point.
    for m in [&mut tt, &mut bb, &mut vv] {
        for i in 0..3 {
            for j in i + 1..3 {
                let s = (m[i][j] + m[j][i]) * 0.5;
                m[i][j] = s;
                m[j][i] = s;
            }
        }
    }
    put_sym(out, BLK_ATT, BLK_ATT, &tt);
    put_sym(out, BLK_ATT, BLK_BIAS, xtb);
    put_sym(out, BLK_ATT, BLK_VEL, &tv);
    put_sym(out, BLK_BIAS, BLK_BIAS, &bb);
    put_sym(out, BLK_BIAS, BLK_VEL, &bv);
    put_sym(out, BLK_VEL, BLK_VEL, &vv);
}

/// The constants of the log in the error state, `κ = (δk_x, δk_y, δk_z, δd)` (the gyro
/// scale-factor error per body axis and the accelerometer latency): `c[j] = P_xκⱼ` (the
/// covariance of the nine other errors with `κⱼ`), `p = P_κκ`, and the corrections `dk` of this
/// sample's measurements.
#[derive(Clone, Copy)]
pub(super) struct ConstCov {
    pub(super) c: [V9; NK],
    pub(super) p: [[f64; NK]; NK],
    pub(super) dk: [f64; NK],
}

/// What is stored per covariance step of the constants' covariance: `P_xκ` and `P_κκ`.
pub(super) type ConstPrior = ([V9; NK], [[f64; NK]; NK]);

/// The columns of `κ` in `F`, each as its non-zero part and that part's first row: each `δk_j`
/// enters the rows of `δθ` (`a_k,j`, rows 0..3), `δd` those of `δv` (`a_d`, rows 6..9).
fn const_cols(st: &Step) -> [(&[f64; 3], usize); NK] {
    // In the order of κ: the three `δk`, then `δd` (index `KD`), then `δg` (index `KG`).
    [
        (&st.ak[0], ATT),
        (&st.ak[1], ATT),
        (&st.ak[2], ATT),
        (&st.ad, VEL),
        (&st.ag, VEL),
    ]
}

/// `F v` for a vector `v` of the nine errors, by the block structure of
/// `F = [I A 0; 0 I 0; B 0 I]` (blocks `δθ, δb, δv`): `(F v)_θ = v_θ + A v_b`, `(F v)_b = v_b`,
/// `(F v)_v = v_v + B v_θ` (the vector form of [`f_rows`]).
fn f_vec(st: &Step, v: &V9) -> V9 {
    let (a, b) = (&st.a, &st.b);
    let mut u = *v;
    for i in 0..3 {
        u[ATT + i] += a[i][0] * v[BIAS] + a[i][1] * v[BIAS + 1] + a[i][2] * v[BIAS + 2];
        u[VEL + i] += b[i][0] * v[ATT] + b[i][1] * v[ATT + 1] + b[i][2] * v[ATT + 2];
    }
    u
}

/// The propagation of the rows and columns of the constants `κ`, with their columns `A_κ` in
/// `F` ([`const_cols`]) and `κ ← κ`: `C ← F C + A_κ P_κκ`, and `P_xx` (already `F P Fᵀ + Q`)
/// gets `F C A_κᵀ + A_κ (F C)ᵀ + A_κ P_κκ A_κᵀ` ([`f_vec`] for `F C`). `a_k` is non-zero on the
/// rows of `δθ` only and `a_d` on those of `δv`, which the loops use.
pub(super) fn propagate_consts(st: &Step, k: &mut ConstCov, out: &mut M9) {
    let mut u = k.c.map(|c| f_vec(st, &c));
    let cols = const_cols(st);
    for (m, &(col, r0)) in cols.iter().enumerate() {
        for i in 0..N9 {
            for j in 0..3 {
                let e = u[m][i] * col[j];
                out[i][r0 + j] += e;
                out[r0 + j][i] += e;
            }
        }
    }
    for (m, &(cm, rm)) in cols.iter().enumerate() {
        for (l, &(cl, rl)) in cols.iter().enumerate() {
            let pml = k.p[m][l];
            for i in 0..3 {
                let e = cm[i] * pml;
                for j in 0..3 {
                    out[rm + i][rl + j] += e * cl[j];
                }
                u[l][rm + i] += e;
            }
        }
    }
    k.c = u;
}

/// The covariance of the thirteen errors from what is stored per sample (the prior, before the
/// sample's updates): the upper triangle of the nine (`Packed`), their covariance with the
/// constants and `P_κκ`.
pub(super) fn full_cov(s: &Packed, kc: &ConstPrior) -> ME {
    let (c, p_cc) = kc;
    let mut o = [[0.0; NE]; NE];
    let mut n = 0;
    for i in 0..N9 {
        for j in i..N9 {
            o[i][j] = s[n];
            o[j][i] = s[n];
            n += 1;
        }
        for m in 0..NK {
            o[i][N9 + m] = c[m][i];
            o[N9 + m][i] = c[m][i];
        }
    }
    for m in 0..NK {
        o[N9 + m][N9..].copy_from_slice(&p_cc[m]);
    }
    o
}

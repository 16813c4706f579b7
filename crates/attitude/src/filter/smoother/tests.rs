//! Unit tests of the smoother's kernels against their textbook forms.

use super::adjoint::{adjoint_step, adjoint_update, attitude_variances, update_gains};
use super::kernels::{mirror_upper, ConstCov, KD, KG, M3, M9, ME, NE, NK, V9, VE};
use super::model::{step_ends, Nominal, Step};
use super::update::{scalar_update, unit_update, Update, MAX_UPDATES};
use crate::filter::{ImuSample, Status};
use crate::sim::rng::SplitMix64;
use crate::{Quat, Vec3};
use alloc::vec;
use alloc::vec::Vec;

/// A random symmetric positive definite 9×9 matrix `B Bᵀ + 0.1 I`, entries of `B` in ±1.
fn spd(rng: &mut SplitMix64) -> M9 {
    let b: M9 = core::array::from_fn(|_| core::array::from_fn(|_| rng.uniform_pm1()));
    let mut a = [[0.0; 9]; 9];
    for i in 0..9 {
        for j in 0..9 {
            a[i][j] = (0..9).map(|k| b[i][k] * b[j][k]).sum::<f64>();
        }
        a[i][i] += 0.1;
    }
    a
}

type Mx = nalgebra::SMatrix<f64, NE, NE>;
type Vx = nalgebra::SVector<f64, NE>;

/// `n` random steps with the structure of `F` (`A`, `B`, `a_k`, `a_d`).
fn random_steps(rng: &mut SplitMix64, n: usize) -> Vec<Step> {
    (0..n)
        .map(|_| {
            let m3 = |rng: &mut SplitMix64, sc: f64| -> M3 {
                core::array::from_fn(|_| core::array::from_fn(|_| sc * rng.uniform_pm1()))
            };
            Step {
                x: Nominal {
                    q: Quat::identity(),
                    b: Vec3::zeros(),
                    v: Vec3::zeros(),
                    k: Vec3::zeros(),
                    d: 0.0,
                    g: 9.81,
                },
                a: m3(rng, 0.3),
                b: m3(rng, 0.3),
                // Full 3×3 blocks, as a clipped axis makes them (`saturation.rs`).
                q_att: [
                    [0.01, 0.002, 0.0],
                    [0.002, 0.012, -0.001],
                    [0.0, -0.001, 0.01],
                ],
                q_bias: 0.002,
                q_vel: [
                    [0.03, 0.01, -0.005],
                    [0.01, 0.04, 0.002],
                    [-0.005, 0.002, 0.03],
                ],
                ak: m3(rng, 0.5),
                ad: core::array::from_fn(|_| 0.5 * rng.uniform_pm1()),
                ag: core::array::from_fn(|_| 0.5 * rng.uniform_pm1()),
            }
        })
        .collect()
}

/// A step's `F` as a dense 13×13 matrix.
fn dense_f(st: &Step) -> Mx {
    let mut f = Mx::identity();
    for i in 0..3 {
        for j in 0..3 {
            f[(i, 3 + j)] = st.a[i][j];
            f[(6 + i, j)] = st.b[i][j];
        }
        for j in 0..3 {
            f[(i, 9 + j)] = st.ak[j][i];
        }
        f[(6 + i, 9 + KD)] = st.ad[i];
        f[(6 + i, 9 + KG)] = st.ag[i];
    }
    f
}

/// A step's `Q` as a dense 13×13 matrix.
fn dense_q(st: &Step) -> Mx {
    let mut q = Mx::zeros();
    for i in 0..3 {
        for j in 0..3 {
            q[(i, j)] = st.q_att[i][j];
            q[(6 + i, 6 + j)] = st.q_vel[i][j];
        }
        q[(3 + i, 3 + i)] = st.q_bias;
    }
    q
}

/// The textbook filter's run: filtered and predicted means and covariances per step, the
/// updates as `smooth` records them and their `P⁻h`.
struct Textbook {
    xf: Vec<Vx>,
    pf: Vec<Mx>,
    xp: Vec<Vx>,
    pp: Vec<Mx>,
    ups: Vec<Vec<Update>>,
    phs: Vec<Vec<Vx>>,
}

/// The textbook Kalman filter over `steps`, three random scalar updates per step (two of a
/// state measured directly, one of the attitude).
fn textbook_forward(rng: &mut SplitMix64, steps: &[Step]) -> Textbook {
    let mut p = Mx::identity() * 0.1;
    let mut x = Vx::zeros();
    let mut t = Textbook {
        xf: vec![],
        pf: vec![],
        xp: vec![],
        pp: vec![],
        ups: vec![],
        phs: vec![],
    };
    for (k, st) in steps.iter().enumerate() {
        if k > 0 {
            let f = dense_f(st);
            x = f * x;
            p = f * p * f.transpose() + dense_q(st);
        }
        t.xp.push(x);
        t.pp.push(p);
        let (mut u, mut phk) = (vec![], vec![]);
        for m in 0..3 {
            let (h, h0): (Vec<f64>, usize) = if m == 2 {
                ((0..3).map(|_| rng.uniform_pm1()).collect(), 0)
            } else {
                (vec![1.0], (rng.next_u64() % NE as u64) as usize)
            };
            let mut hv = Vx::zeros();
            for (a, &e) in h.iter().enumerate() {
                hv[h0 + a] = e;
            }
            let ph = p * hv;
            let s = hv.dot(&ph) + 0.05 + 0.1 * rng.uniform();
            let innov = 0.3 * rng.uniform_pm1() - hv.dot(&x);
            x += ph * (innov / s);
            p -= ph * ph.transpose() / s;
            u.push(Update::new(&h, h0, s, innov));
            phk.push(ph);
        }
        t.ups.push(u);
        t.phs.push(phk);
        t.xf.push(x);
        t.pf.push(p);
    }
    t
}

/// The textbook Rauch–Tung–Striebel smoother over the filter's run: smoothed means and
/// covariances.
fn rts(t: &Textbook, steps: &[Step]) -> (Vec<Vx>, Vec<Mx>) {
    let n = steps.len();
    let mut xs = vec![Vx::zeros(); n];
    let mut ps = vec![Mx::zeros(); n];
    xs[n - 1] = t.xf[n - 1];
    ps[n - 1] = t.pf[n - 1];
    for k in (0..n - 1).rev() {
        let f = dense_f(&steps[k + 1]);
        let g = t.pf[k] * f.transpose() * t.pp[k + 1].try_inverse().unwrap();
        xs[k] = t.xf[k] + g * (xs[k + 1] - t.xp[k + 1]);
        ps[k] = t.pf[k] + g * (ps[k + 1] - t.pp[k + 1]) * g.transpose();
    }
    (xs, ps)
}

/// The modified Bryson–Frazier backward pass ([`adjoint_update`], [`adjoint_step`]) against
/// the textbook Rauch–Tung–Striebel smoother on a random linear-Gaussian model with the
/// structure of `F` (`A`, `B`, `a_k`, `a_d`), unit and attitude measurements: the same
/// smoothed mean and covariance (they are two forms of the same smoother).
#[test]
fn bryson_frazier_backward_pass_equals_rts() {
    let mut rng = SplitMix64::new(5);
    let n = 40;
    let steps = random_steps(&mut rng, n);
    let t = textbook_forward(&mut rng, &steps);
    let (xs, ps) = rts(&t, &steps);
    // Backward, modified Bryson–Frazier, as `smooth` runs it: from the prior of each sample.
    let mut lam: VE = [0.0; NE];
    let mut big: ME = [[0.0; NE]; NE];
    let mut ph = [[0.0; NE]; MAX_UPDATES];
    let mut worst = 0.0f64;
    for k in (0..n).rev() {
        let pk: ME = core::array::from_fn(|i| core::array::from_fn(|j| t.pp[k][(i, j)]));
        update_gains(&pk, &t.ups[k], &mut ph);
        for (j, want) in t.phs[k].iter().enumerate() {
            let got = Vx::from_column_slice(&ph[j]);
            worst = worst.max((got - want).amax() / want.amax());
        }
        for (up, phj) in t.ups[k].iter().zip(&ph).rev() {
            adjoint_update(&mut lam, &mut big, up, phj);
        }
        let lv = Vx::from_column_slice(&lam);
        let bm = Mx::from_fn(|i, j| big[i][j]);
        let x_mbf = t.xp[k] - t.pp[k] * lv;
        let p_mbf = t.pp[k] - t.pp[k] * bm * t.pp[k];
        worst = worst
            .max((x_mbf - xs[k]).amax() / xs[k].amax())
            .max((p_mbf - ps[k]).amax() / ps[k].amax());
        for (i, v) in attitude_variances(&pk, &big).iter().enumerate() {
            assert!((v - ps[k][(i, i)]).abs() < 1e-9 * ps[k].amax());
        }
        if k > 0 {
            adjoint_step(&steps[k], &mut lam, &mut big);
        }
    }
    assert!(worst < 1e-9, "largest relative difference {worst:e}");
}

#[test]
fn a_gain_on_the_upper_triangle_is_the_full_update() {
    let mut rng = SplitMix64::new(3);
    let p0 = spd(&mut rng);
    let mut p = p0;
    let mut dx = [0.0; 9];
    let mut sc = ConstCov {
        c: core::array::from_fn(|m| {
            let sc = if m < 3 { 0.01 } else { 0.001 };
            core::array::from_fn(|_| sc * (0.5 * rng.uniform_pm1()))
        }),
        p: core::array::from_fn(|m| {
            core::array::from_fn(|l| match (m, l) {
                (3, 3) => 2.5e-5,
                _ if m == l => 1e-4,
                _ => 1e-7,
            })
        }),
        dk: [0.0; NK],
    };
    let h = [0.3, -0.7, 0.2];
    assert!(scalar_update(&mut dx, &mut p, &mut sc, &h, 0.05, 0.5, f64::INFINITY).is_some());
    assert!(unit_update(&mut dx, &mut p, &mut sc, 7, -0.02, 0.3, f64::INFINITY).is_some());
    mirror_upper(&mut p);
    // The same two updates on the full matrix, by the textbook formulas.
    let mut q = p0;
    for (hv, r) in [
        ([h[0], h[1], h[2], 0., 0., 0., 0., 0., 0.], 0.5),
        ([0., 0., 0., 0., 0., 0., 0., 1., 0.], 0.3),
    ] {
        let ph: V9 = core::array::from_fn(|i| (0..9).map(|j| q[i][j] * hv[j]).sum());
        let s: f64 = (0..9).map(|i| hv[i] * ph[i]).sum::<f64>() + r;
        for i in 0..9 {
            for j in 0..9 {
                q[i][j] -= ph[i] * ph[j] / s;
            }
        }
    }
    for i in 0..9 {
        for j in 0..9 {
            assert_eq!(p[i][j], p[j][i]);
            assert!(
                (p[i][j] - q[i][j]).abs() < 1e-12,
                "{i},{j}: {} vs {}",
                p[i][j],
                q[i][j]
            );
        }
    }
}

#[test]
fn covariance_steps_join_samples_up_to_the_interval_and_break_at_rest_changes_and_gaps() {
    let sample = |dt_s: f64| ImuSample {
        dt_s,
        gyr_rad_s: Vec3::new(0.1, 0.0, 0.0),
        acc_m_s2: None,
        mag: None,
    };
    let mut s: Vec<_> = (0..12).map(|_| sample(0.005)).collect();
    let moving = alloc::vec![Status::empty(); 12];
    // The first sample does not propagate; then four of 5 ms (20 ms, within the rounding
    // tolerance), four more, and what is left at the end.
    assert_eq!(step_ends(&s, &moving, 0.02, 1.0), [0, 4, 8, 11]);
    assert_eq!(
        step_ends(&s, &moving, 0.0, 1.0),
        (0..12).collect::<Vec<_>>()
    );
    assert_eq!(step_ends(&s, &moving, 0.012, 1.0), [0, 2, 4, 6, 8, 10, 11]);
    // A change of the rest flag ends a step, and so does a sample that does not propagate
    // (an invalid dt or gyro), which is a step of its own.
    let mut rest = moving.clone();
    for st in &mut rest[6..] {
        *st = Status::REST;
    }
    assert_eq!(step_ends(&s, &rest, 0.02, 1.0), [0, 4, 5, 9, 11]);
    s[3].dt_s = f64::NAN;
    s[9].gyr_rad_s.y = f64::INFINITY;
    assert_eq!(step_ends(&s, &moving, 0.02, 1.0), [0, 2, 3, 7, 8, 9, 11]);
}

//! Tests of the `Robust` filter: bias convergence, tilt, magnetic disturbance, state round trip,
//! multi-rate updates, NaN robustness of the per-sensor updates, and a BROAD regression (the
//! checks every filter shares are in `conformance.rs`).

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{CommonParams, ImuSample, OrientationFilter, Propagation, Status};
use attitude::rotation::{error_angle, quat_from_rotvec, up_in_body, EulerZyx};
use attitude::sim::rng::SplitMix64;
use attitude::{Quat, Real, Vec3};
use proptest::prelude::*;

const DEG: f64 = core::f64::consts::PI / 180.0;
/// Earth field in ENU, µT: 20 µT north, 40 µT down (dip ≈ 63°).
fn mag_nav() -> Vec3<f64> {
    Vec3::new(0.0, 20.0, -40.0)
}
const G: f64 = 9.81;

/// Ideal sensor readings of a body at attitude `q` (static specific force).
fn readings(q: &Quat<f64>) -> (Vec3<f64>, Vec3<f64>) {
    let qi = q.inverse();
    (qi * Vec3::new(0.0, 0.0, G), qi * mag_nav())
}

fn new_f64() -> Robust<f64> {
    Robust::new(RobustParams::default()).unwrap()
}

#[test]
fn bias_converges_at_rest() {
    let bias = Vec3::new(0.5, -0.8, 0.3) * DEG;
    let q = EulerZyx::new(0.3, -0.2, 1.0).to_quat();
    let (acc, mag) = readings(&q);
    let mut f = new_f64();
    let mut n = SplitMix64::new(7);
    let dt = 0.005;
    let mut t_conv = None;
    for k in 0..(20.0 / dt) as usize {
        let s = ImuSample {
            dt_s: dt,
            gyr_rad_s: bias + n.uniform3(0.2 * DEG),
            acc_m_s2: Some(acc + n.uniform3(0.05)),
            mag: Some(mag + n.uniform3(0.3)),
        };
        f.update(&s);
        let err = (f.bias_rad_s() - bias).norm();
        if err < 0.02 * DEG && t_conv.is_none() {
            t_conv = Some(k as f64 * dt);
        }
    }
    let t_conv = t_conv.expect("bias did not converge");
    println!("rest bias convergence to 0.02°/s: {t_conv:.2} s");
    // Rest is declared after 1.5 s; the rest measurement then converges within a few seconds.
    assert!(t_conv < 5.0, "took {t_conv} s");
    assert!((f.bias_rad_s() - bias).norm() < 0.01 * DEG);
    assert!(f.is_rest());
    // The covariance is exposed and small after 20 s of rest.
    assert!(f.bias_std_rad_s().max() < 0.02 * DEG);
}

#[test]
fn bias_converges_in_motion() {
    // No rest at all: a continuous two-axis rotation; only the motion update can learn the bias.
    let bias = Vec3::new(0.6, -0.4, 0.5) * DEG;
    let p = RobustParams {
        rest_bias_estimation: false,
        ..RobustParams::default()
    };
    let mut f = Robust::new(p).unwrap();
    let dt = 0.005;
    let mut q = Quat::identity();
    let mut t_conv = None;
    let mut err0 = f64::NAN;
    for k in 0..(300.0 / dt) as usize {
        let t = k as f64 * dt;
        let w = Vec3::new(0.6 * (0.5 * t).sin(), 0.5 * (0.3 * t).cos(), 0.3);
        q *= quat_from_rotvec(&(w * dt));
        let (acc, _) = readings(&q);
        f.update(&ImuSample {
            dt_s: dt,
            gyr_rad_s: w + bias,
            acc_m_s2: Some(acc),
            mag: None,
        });
        let err = (f.bias_rad_s() - bias).norm();
        if k == 0 {
            err0 = err;
        }
        if err < 0.1 * DEG && t_conv.is_none() {
            t_conv = Some(t);
        }
    }
    let err = (f.bias_rad_s() - bias).norm();
    println!(
        "motion bias: initial error {:.3}°/s, converged to 0.1°/s at {:?} s, final error {:.3}°/s",
        err0 / DEG,
        t_conv,
        err / DEG
    );
    assert!(t_conv.expect("no convergence") < 120.0);
    assert!(err < 0.1 * DEG);
}

/// Issue 28: a start with a 0.1 rad/s (5.7 °/s) gyro bias on one body axis and no rest at all,
/// in a motion that turns every body axis through the horizontal, 9D with noiseless sensors:
/// the horizontal components are learned from the inclination correction, the vertical one
/// from the magnetometer's heading (`mag_bias_estimation`), so the bias on each axis converges
/// (within 0.1 °/s of the truth after 120 s), and the reported σ is honest meanwhile: the error
/// of each component stays within 3σ of it (σ per axis, `bias_std_rad_s`) at 95 % of the
/// samples from 1 s on.
#[test]
fn a_0_1_rad_s_bias_on_any_axis_is_learned_in_motion_with_honest_sigma() {
    for axis in 0..3 {
        let mut bias = Vec3::zeros();
        bias[axis] = 0.1;
        let p = RobustParams {
            rest_bias_estimation: false,
            ..RobustParams::default()
        };
        let mut f = Robust::new(p).unwrap();
        let dt = 0.01;
        let mut q = Quat::identity();
        let (mut inside, mut n) = (0usize, 0usize);
        let mut err_at_120 = f64::NAN;
        for k in 0..(180.0 / dt) as usize {
            let t = k as f64 * dt;
            let w = Vec3::new(0.6 * (0.5 * t).sin(), 0.5 * (0.3 * t).cos(), 0.3);
            q *= quat_from_rotvec(&(w * dt));
            let (acc, mag) = readings(&q);
            f.update(&ImuSample {
                dt_s: dt,
                gyr_rad_s: w + bias,
                acc_m_s2: Some(acc),
                mag: Some(mag),
            });
            let e = f.bias_rad_s() - bias;
            let sd = f.bias_std_rad_s();
            if t >= 1.0 {
                n += 3;
                inside += (0..3).filter(|&i| e[i].abs() <= 3.0 * sd[i]).count();
            }
            if (t - 120.0).abs() < 0.5 * dt {
                err_at_120 = e.norm();
            }
        }
        let err = (f.bias_rad_s() - bias).norm();
        let frac = inside as f64 / n as f64;
        println!(
            "0.1 rad/s on axis {axis}: error {:.3} °/s after 120 s, {:.3} °/s after 180 s; within 3σ at {:.1} % of the samples",
            err_at_120 / DEG,
            err / DEG,
            100.0 * frac
        );
        assert!(
            err_at_120 < 0.1 * DEG,
            "axis {axis}: {:.3} °/s",
            err_at_120 / DEG
        );
        assert!(
            frac >= 0.95,
            "axis {axis}: within 3σ at {:.1} %",
            100.0 * frac
        );
    }
}

/// A gyro whose axes read `1/(1 + k_i)` of the true rate, on a motion that turns every body
/// axis while it is horizontal: the filter estimates `k` per axis from the inclination alone, and
/// the inclination is then better than without the estimate.
#[test]
fn gyro_scale_factor_is_estimated_per_axis_in_motion() {
    let k_true = Vec3::new(0.003, -0.002, 0.0025);
    let run = |sigma: f64| {
        // A calibrated gyro (no bias): the bias prior of one, 0.5 °/s. With the default 2 °/s
        // (an uncalibrated gyro's) the bias takes up more of the tilt correction at first, and
        // `k` is learned about three times slower (after 300 s: 0.26 / −0.11 / 0.12 %).
        let mut f = Robust::new(RobustParams {
            gyr_scale_error_sigma: sigma,
            bias_sigma_init_rad_s: 0.5 * DEG,
            ..RobustParams::default()
        })
        .unwrap();
        let dt = 0.005;
        let mut q = Quat::identity();
        let (mut se, mut n) = (0.0, 0);
        for k in 0..(300.0 / dt) as usize {
            let t = k as f64 * dt;
            let w = Vec3::new(
                1.8 * (0.5 * t).sin(),
                1.5 * (0.3 * t).cos(),
                0.9 * (0.2 * t).sin(),
            );
            q *= quat_from_rotvec(&(w * dt));
            let (acc, _) = readings(&q);
            f.update(&ImuSample {
                dt_s: dt,
                gyr_rad_s: w.component_div(&k_true.add_scalar(1.0)),
                acc_m_s2: Some(acc),
                mag: None,
            });
            if t > 200.0 {
                let tilt = up_in_body(&f.attitude()).angle(&up_in_body(&q));
                se += tilt * tilt;
                n += 1;
            }
        }
        ((se / n as f64).sqrt(), f.gyr_scale_error())
    };
    let (rms_off, (k_off, _)) = run(0.0);
    let (rms_on, (k_est, k_sd)) = run(0.002);
    println!(
        "scale factor: true {:?} %, estimated {:?} ± {:?} %; tilt RMS over the last 100 s {:.3}° (off: {:.3}°)",
        k_true * 100.0,
        k_est * 100.0,
        k_sd * 100.0,
        rms_on / DEG,
        rms_off / DEG
    );
    assert_eq!(k_off, Vec3::zeros(), "σ_k = 0 switches the estimate off");
    for i in 0..3 {
        assert!(
            (k_est[i] - k_true[i]).abs() < 0.0006,
            "axis {i}: {} vs {}",
            k_est[i],
            k_true[i]
        );
        assert!(k_sd[i] < 0.001, "axis {i}: σ {} not informed", k_sd[i]);
    }
    assert!(rms_on < 0.5 * rms_off, "{rms_on} vs {rms_off}");
}

/// The heading σ's scale-factor term `√(Jᵀ·P_kk·J)`, `J = ∫ u_B∘(ω_m − b) dt`: a yaw about the
/// body's vertical axis leaves `k_z` unobserved (the inclination sees only the horizontal rows), so
/// after `θ` rad of turning the term is `θ·σ_k`; a yaw back and forth returns `J` to about zero.
/// 6D, level, after a rest that learns the bias; the rest of the σ (noise, bias) is read from the
/// state without the term and removed in quadrature.
#[test]
fn heading_sigma_counts_the_scale_factor_for_turns_not_for_oscillation() {
    let sigma_k = 0.002;
    let run = |rate: &dyn Fn(f64) -> f64| {
        let mut f = Robust::new(RobustParams {
            gyr_scale_error_sigma: sigma_k,
            ..RobustParams::default()
        })
        .unwrap();
        let dt = 0.01;
        let (acc, _) = readings(&Quat::identity());
        let (mut yaw, mut turned) = (0.0f64, 0.0f64);
        for k in 0..(70.0 / dt) as usize {
            let t = k as f64 * dt;
            let w = if t < 10.0 { 0.0 } else { rate(t - 10.0) };
            yaw += w * dt;
            turned += w * dt;
            let q = quat_from_rotvec(&Vec3::new(0.0, 0.0, yaw));
            f.update(&ImuSample {
                dt_s: dt,
                gyr_rad_s: Vec3::new(0.0, 0.0, w),
                acc_m_s2: Some(q.inverse() * acc),
                mag: None,
            });
        }
        let st = f.state();
        let total = f.sigma_tilt_heading_rad().1;
        let rest = st.unc.sigma_heading_rad();
        (
            (total * total - rest * rest).max(0.0).sqrt(),
            turned,
            st.bias.gyr_scale_p[(2, 2)].sqrt(),
        )
    };
    let (term, turned, sd_z) = run(&|_| 1.0);
    println!(
        "turn: {turned:.1} rad, scale term {:.3}°, σ_kz {sd_z:.5}",
        term / DEG
    );
    assert!(
        (sd_z - sigma_k).abs() < 1e-4 * sigma_k,
        "k_z observed in a level yaw: {sd_z}"
    );
    assert!(
        (term - turned * sigma_k).abs() < 1e-3 * turned * sigma_k,
        "{term} vs {}",
        turned * sigma_k
    );
    // Six periods of ±1 rad/s: 38 rad of path, none of it net.
    let (term, turned, _) = run(&|t| (std::f64::consts::TAU * t / 10.0).sin());
    println!(
        "oscillation: net {turned:.4} rad, scale term {:.4}°",
        term / DEG
    );
    assert!(turned.abs() < 0.02, "{turned}");
    assert!(term < 0.05 * 38.0 * sigma_k, "{term}");
}

/// The latency tests' motion: a rotation about one fixed, tilted axis by `θ(t)`, a one-way turn
/// with two sines on it (a back-and-forth turn would average a lag out), closed-form at every
/// time.
fn one_way_turn(t: f64) -> (Quat<f64>, Vec3<f64>) {
    let axis = Vec3::new(0.3, -0.2, 0.93).normalize();
    let theta = 0.8 * t + 2.0 * (0.7 * t).sin() + 1.5 * (0.31 * t).sin();
    let theta_dot = 0.8 + 1.4 * (0.7 * t).cos() + 0.465 * (0.31 * t).cos();
    (quat_from_rotvec(&(axis * theta)), axis * theta_dot)
}

/// The default filter with `mag_delay_sigma_s = sigma` over 120 s of [`one_way_turn`] at 200 Hz,
/// the gyro exact, the field `mag_at(t)`: the attitude RMS after 60 s and the filter.
fn run_one_way_turn(sigma: f64, mag_at: &dyn Fn(f64) -> Vec3<f64>) -> (f64, Robust<f64>) {
    let mut f = Robust::new(RobustParams {
        mag_delay_sigma_s: sigma,
        ..RobustParams::default()
    })
    .unwrap();
    let dt = 0.005;
    let (mut se, mut n) = (0.0, 0);
    for k in 0..(120.0 / dt) as usize {
        let t = k as f64 * dt;
        let (q, w) = one_way_turn(t);
        let (acc, _) = readings(&q);
        f.update(&ImuSample {
            dt_s: dt,
            gyr_rad_s: w,
            acc_m_s2: Some(acc),
            mag: Some(mag_at(t)),
        });
        if t > 60.0 {
            let e = error_angle(&f.attitude(), &q);
            se += e * e;
            n += 1;
        }
    }
    ((se / n as f64).sqrt(), f)
}

/// The magnetometer latency estimated online (`mag_delay_sigma_s > 0`, the default) from a
/// field that lags the gyro by exactly `d` on [`one_way_turn`], where the gyro's sample and the
/// delayed field `q(t − d)⁻¹·m_N` are closed-form at every time stamp. The estimate must find `d`
/// and, against the latency left uncompensated (`mag_delay_sigma_s = 0`), cut the attitude error.
#[test]
fn mag_latency_is_estimated_online() {
    let d_true = 0.012;
    let run = |sigma: f64| {
        let (rms, f) = run_one_way_turn(sigma, &|t| readings(&one_way_turn(t - d_true).0).1);
        (rms, f.mag_delay_s(), f.state())
    };
    let (rms_on, d_est, st) = run(0.01);
    let (rms_off, d_off, _) = run(0.0);
    println!(
        "latency: true {:.2} ms, estimated {:.3} ms ({:.0} blocks); attitude RMS after 60 s {:.3}° (fixed at 0: {:.3}°)",
        d_true * 1e3,
        d_est * 1e3,
        st.mag_delay.n,
        rms_on / DEG,
        rms_off / DEG
    );
    assert_eq!(d_off, 0.0, "σ = 0 keeps mag_delay_s");
    assert!((d_est - d_true).abs() < 0.5e-3, "{d_est} vs {d_true}");
    assert!(rms_on < 0.5 * rms_off, "{rms_on} vs {rms_off}");
}

/// A field that turns with the body (a magnet on the board: `ṁ = 0`, the model's `ṁ = −ω × m`
/// fails everywhere) and a spin faster than the central differences allow: the estimate stays
/// finite and within its clip `d₀ ± 5σ₀`.
#[test]
fn mag_latency_estimate_stays_bounded_on_a_body_fixed_field() {
    let mut f = Robust::new(RobustParams::default()).unwrap();
    let dt = 0.01;
    let axis = Vec3::new(0.0, 0.6, 0.8);
    for k in 0..(60.0 / dt) as usize {
        let t = k as f64 * dt;
        let rate = 3.0 * (0.5 * t).sin() + if t > 40.0 { 30.0 } else { 0.0 };
        let q = quat_from_rotvec(&(axis * (6.0 * (1.0 - (0.5 * t).cos()))));
        let (acc, _) = readings(&q);
        f.update(&ImuSample {
            dt_s: dt,
            gyr_rad_s: axis * rate,
            acc_m_s2: Some(acc),
            mag: Some(Vec3::new(0.2, 0.1, -0.4)),
        });
        let d = f.mag_delay_s();
        assert!(d.is_finite() && d.abs() <= 0.05 + 1e-12, "t = {t}: {d}");
    }
    assert!(f.state().is_finite());
}

fn to64<T: Real>(q: &Quat<T>) -> Quat<f64> {
    attitude::rotation::quat_from_wxyz(attitude::rotation::quat_to_wxyz(q).map(|c| c.to_f64()))
}

fn static_tilt<T: Real>(tol_rad: f64) {
    let q = EulerZyx::new(0.4, 0.7, -2.0).to_quat();
    let (acc, mag) = readings(&q);
    let c = |v: Vec3<f64>| v.map(T::lit);
    let mut f = Robust::<T>::new(RobustParams::default()).unwrap();
    let st = f.update(&ImuSample {
        dt_s: T::lit(0.01),
        gyr_rad_s: Vec3::zeros(),
        acc_m_s2: Some(c(acc)),
        mag: Some(c(mag)),
    });
    assert!(st.contains(Status::INITIALIZED));
    // Initialized from the first sample: no convergence transient.
    let est = to64(&f.attitude());
    assert!(error_angle(&est, &q) < tol_rad, "{}", error_angle(&est, &q));
    for _ in 0..500 {
        f.update(&ImuSample {
            dt_s: T::lit(0.01),
            gyr_rad_s: Vec3::zeros(),
            acc_m_s2: Some(c(acc)),
            mag: Some(c(mag)),
        });
    }
    let est = to64(&f.attitude());
    assert!(error_angle(&est, &q) < tol_rad, "{}", error_angle(&est, &q));
}

#[test]
fn static_tilt_f64() {
    static_tilt::<f64>(1e-9);
}

#[test]
fn static_tilt_f32() {
    static_tilt::<f32>(1e-5);
}

#[test]
fn magnetic_disturbance_does_not_tilt_and_is_rejected() {
    let q = EulerZyx::new(1.0, 0.2, 0.1).to_quat();
    let (acc, mag) = readings(&q);
    let mut with_mag = new_f64();
    let mut without = new_f64();
    let dt = 0.01;
    let mut rejected = 0;
    for k in 0..3000 {
        let t = k as f64 * dt;
        // 10–20 s: a magnet nearby adds 30 µT sideways.
        let m = if (10.0..20.0).contains(&t) {
            mag + Vec3::new(30.0, 0.0, 10.0)
        } else {
            mag
        };
        let s = ImuSample {
            dt_s: dt,
            gyr_rad_s: Vec3::zeros(),
            acc_m_s2: Some(acc),
            mag: Some(m),
        };
        let st = with_mag.update(&s);
        if st.contains(Status::MAG_REJECTED) {
            rejected += 1;
        }
        without.update(&ImuSample { mag: None, ..s });
        // The magnetometer never changes the inclination (heading-only correction).
        let d = (up_in_body(&with_mag.attitude()) - up_in_body(&without.attitude())).norm();
        assert!(d < 1e-12, "tilted by the magnetometer at t = {t}: {d}");
        if (10.0..20.0).contains(&t) {
            assert!(error_angle(&with_mag.attitude(), &q) < 0.5 * DEG, "t = {t}");
        }
    }
    assert!(rejected > 900, "rejected only {rejected} samples");
    assert!(error_angle(&with_mag.attitude(), &q) < 0.1 * DEG);
}

#[test]
fn long_steady_disturbance_becomes_new_reference() {
    // After a permanent change of the field (new environment), seen while rotating, the filter
    // accepts the new field after `mag_new_time_s` instead of rejecting it forever.
    let p = RobustParams::<f64>::default();
    let mut f = Robust::new(p).unwrap();
    let dt = 0.01;
    let new_field = Vec3::new(0.0, 30.0, -30.0); // same heading, other norm and dip
    let mut q = Quat::identity();
    let mut last = Status::empty();
    for k in 0..6000 {
        let t = k as f64 * dt;
        let w = if t > 10.0 {
            Vec3::new(0.2 * t.sin(), 0.0, 0.6)
        } else {
            Vec3::zeros()
        };
        q *= quat_from_rotvec(&(w * dt));
        let field = if t < 10.0 { mag_nav() } else { new_field };
        let qi = q.inverse();
        last = f.update(&ImuSample {
            dt_s: dt,
            gyr_rad_s: w,
            acc_m_s2: Some(qi * Vec3::new(0.0, 0.0, G)),
            mag: Some(qi * field),
        });
    }
    assert!(last.contains(Status::MAG_USED), "{last}");
    assert!(!f.is_mag_disturbed());
}

fn synthetic_log(n: usize) -> Vec<ImuSample<f64>> {
    let mut noise = SplitMix64::new(99);
    let mut q = Quat::identity();
    let dt = 0.005;
    let bias = Vec3::new(0.3, -0.2, 0.4) * DEG;
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let w = if t < 3.0 {
                Vec3::zeros()
            } else {
                Vec3::new(
                    (1.3 * t).sin(),
                    0.7 * (0.4 * t).cos(),
                    0.5 * (0.9 * t).sin(),
                )
            };
            q *= quat_from_rotvec(&(w * dt));
            let (acc, mag) = readings(&q);
            let disturbed = (6.0..8.0).contains(&t);
            ImuSample {
                dt_s: dt,
                gyr_rad_s: w + bias + noise.uniform3(0.3 * DEG),
                acc_m_s2: Some(acc + noise.uniform3(0.1)),
                mag: Some(
                    mag + noise.uniform3(0.5)
                        + if disturbed {
                            Vec3::new(25.0, 0.0, 0.0)
                        } else {
                            Vec3::zeros()
                        },
                ),
            }
        })
        .collect()
}

/// The conformance suite (`conformance.rs`) checks split-and-restore, reset and invalid `dt` for
/// every filter; this is the same split check on a log that reaches the states its input does
/// not: rest and a sustained magnetic disturbance.
#[test]
fn split_and_restore_equals_unsplit_bit_exactly() {
    let log = synthetic_log(4000);
    let mut whole = new_f64();
    let out_whole: Vec<[f64; 4]> = log
        .iter()
        .map(|s| {
            whole.update(s);
            attitude::rotation::quat_to_wxyz(&whole.attitude())
        })
        .collect();
    for split in [1, 700, 1234, 3999] {
        let mut a = new_f64();
        for s in &log[..split] {
            a.update(s);
        }
        let saved = a.state();
        let mut b = new_f64(); // a fresh filter, coefficients not cached
        b.set_state(saved).unwrap();
        for (k, s) in log.iter().enumerate().skip(split) {
            b.update(s);
            assert_eq!(
                attitude::rotation::quat_to_wxyz(&b.attitude()),
                out_whole[k],
                "split {split}, sample {k}"
            );
        }
        assert_eq!(b.state(), whole.state());
    }
}

#[test]
fn multi_rate_mag_at_one_tenth() {
    // Gyro and accelerometer at 100 Hz, magnetometer at 10 Hz (its own dt = 0.1 s).
    let q_true = EulerZyx::new(2.0, 0.1, -0.3).to_quat();
    let (acc, mag) = readings(&q_true);
    let mut f = new_f64();
    f.update_acc(&acc, 0.01);
    f.update_mag(&mag, 0.1);
    // Start 30° off in heading.
    let q0 = EulerZyx::new(2.0 + 30.0 * DEG, 0.1, -0.3).to_quat();
    f.set_attitude(&q0);
    let mut mag_used = 0;
    for k in 0..6000 {
        assert!(f
            .update_gyr(&Vec3::zeros(), 0.01)
            .contains(Status::GYR_USED));
        assert!(f.update_acc(&acc, 0.01).contains(Status::ACC_USED));
        if k % 10 == 9 && f.update_mag(&mag, 0.1).contains(Status::MAG_USED) {
            mag_used += 1;
        }
    }
    let err = error_angle(&f.attitude(), &q_true);
    println!("multi-rate: heading error after 60 s: {:.4}°", err / DEG);
    assert_eq!(mag_used, 600);
    // τ_mag = 9 s: 30°·exp(−60/9) ≈ 0.04°.
    assert!(err < 0.1 * DEG);
}

fn finite_unit<T: Real>(q: &Quat<T>) -> bool {
    let n = (q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k).to_f64();
    [q.w, q.i, q.j, q.k].iter().all(|c| c.is_finite_val()) && (n - 1.0).abs() < 1e-3
}

fn arb_vec32() -> impl Strategy<Value = Vec3<f32>> {
    let c = prop_oneof![
        any::<f32>(),
        -20.0..20.0f32,
        Just(0.0),
        Just(f32::NAN),
        Just(f32::NEG_INFINITY),
        Just(f32::MAX)
    ];
    (c.clone(), c.clone(), c).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The per-sensor updates (`update_gyr`, `update_acc`, `update_mag`, each with its own
    /// `dt`); `update` itself is in the conformance suite.
    #[test]
    fn arbitrary_per_sensor_input_never_makes_nan_f32(
        steps in prop::collection::vec(
            (arb_vec32(), prop::option::of(arb_vec32()), prop::option::of(arb_vec32()),
             prop_oneof![any::<f32>(), 0.001..0.1f32]),
            1..200)
    ) {
        let mut f = Robust::<f32>::new(RobustParams::default()).unwrap();
        for (g, a, m, dt) in steps {
            f.update_gyr(&g, dt);
            if let Some(a) = a { f.update_acc(&a, dt); }
            if let Some(m) = m { f.update_mag(&m, dt); }
            prop_assert!(f.state().is_finite());
            prop_assert!(finite_unit(&f.attitude()));
        }
    }
}

#[test]
fn invalid_vectors_are_flagged() {
    let mut f = new_f64();
    let nan = Vec3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(f.update_gyr(&nan, 0.01), Status::GYR_INVALID);
    assert_eq!(f.update_acc(&nan, 0.01), Status::ACC_INVALID);
    assert_eq!(f.update_acc(&Vec3::zeros(), 0.01), Status::ACC_ZERO);
    f.update_acc(&Vec3::new(0.0, 0.0, G), 0.01);
    assert_eq!(f.update_mag(&nan, 0.01), Status::MAG_INVALID);
    assert_eq!(f.update_mag(&Vec3::zeros(), 0.01), Status::MAG_ZERO);
    // Field parallel to gravity: no heading information.
    assert_eq!(
        f.update_mag(&Vec3::new(0.0, 0.0, -40.0), 0.01),
        Status::MAG_ZERO
    );
}

#[test]
fn params_are_validated() {
    let mut p = RobustParams::<f64> {
        tau_acc_s: -1.0,
        ..RobustParams::default()
    };
    assert!(Robust::new(p).is_err());
    p.tau_acc_s = f64::NAN;
    assert!(Robust::new(p).is_err());
    // The one `ParamError`, and the common block validated as in the other filters.
    p.tau_acc_s = 3.0;
    p.common.declination_rad = f64::INFINITY;
    assert_eq!(Robust::new(p).unwrap_err().name, "declination_rad");
    p.common.declination_rad = 0.0;
    p.mag_delay_s = -0.5; // a lead is allowed
    assert!(Robust::new(p).is_ok());
    p.mag_delay_s = f64::NAN;
    let e = Robust::new(p).unwrap_err();
    assert_eq!(e.name, "mag_delay_s");
    assert!(!e.to_string().contains("> 0"), "{e}");
}

/// `set_attitude` keeps the state's invariant: the inclination part `q_E'_I` is a rotation
/// about a horizontal axis (no vertical component), the heading goes into `δ`, and the
/// attitude read back is the one set (also after strapdown motion, so `q_I_B ≠ 1`).
#[test]
fn set_attitude_splits_heading_from_inclination() {
    let log = synthetic_log(300);
    for target in [
        EulerZyx::new(10.0 * DEG, -20.0 * DEG, 135.0 * DEG).to_quat(),
        EulerZyx::new(0.0, 0.0, -170.0 * DEG).to_quat(),
        EulerZyx::new(180.0 * DEG, 0.0, 30.0 * DEG).to_quat(),
    ] {
        let mut f = new_f64();
        for s in &log {
            f.update(s);
        }
        f.set_attitude(&target);
        let st = f.state();
        assert!(
            st.q_e1_i.k.abs() < 1e-12,
            "q_E'_I has a vertical part: {:?}",
            st.q_e1_i
        );
        assert!(error_angle(&f.attitude(), &target) < 1e-12);
        assert!(st.delta_rad.abs() <= core::f64::consts::PI);
    }
    let mut f = new_f64();
    let before = f.state();
    let nan = Quat::new_unchecked(attitude::nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    f.set_attitude(&nan);
    assert_eq!(f.state(), before, "a NaN attitude is ignored");
}

/// The restore policy (`attitude::filter`, "Saving and restoring a state"): `set_state` refuses
/// a state with a NaN, an infinity or a quaternion that is not a rotation, and the filter keeps
/// the state it had (it does not carry the NaN into every later attitude, nor restart); a valid
/// state is kept bit for bit.
#[test]
fn set_state_refuses_a_non_finite_state() {
    let log = synthetic_log(300);
    let mut f = new_f64();
    for s in &log {
        f.update(s);
    }
    let good = f.state();
    let mut g = new_f64();
    g.set_state(good).unwrap();
    assert_eq!(g.state(), good, "a valid state is kept bit for bit");
    let mut h = new_f64();
    for s in &log[..100] {
        h.update(s);
    }
    let before = h.state();
    let mut bad = [good; 5];
    bad[0].acc_lp_i.x = f64::NAN;
    bad[1].mag.cand_time_s = f64::INFINITY;
    bad[2].last_rate_rad_s = f64::NAN;
    bad[3].q_e1_i = Quat::new_unchecked(bad[3].q_e1_i.into_inner() * 1.01);
    bad[4].gate.snap_q_e1_i =
        Quat::new_unchecked(attitude::nalgebra::Quaternion::new(0.0, 0.0, 0.0, 0.0));
    for (k, b) in bad.iter().enumerate() {
        assert!(h.set_state(*b).is_err(), "bad state {k} refused");
        assert_eq!(
            h.state(),
            before,
            "bad state {k}: the filter keeps its state"
        );
    }
    for s in &log[100..] {
        h.update(s);
    }
    assert_eq!(
        h.state(),
        f.state(),
        "the run goes on as if nothing had been offered"
    );
}

/// The options every filter has, in Robust: the declination references the heading to true
/// north, `use_mag = false` equals a log without magnetometer, the acceleration gate rejects
/// with the same flag as the other filters, and the propagation methods agree on a slow turn.
#[test]
fn common_options_apply_to_robust() {
    // Declination δ = +12°: the field points at azimuth δ east of true north (= nav y).
    let d = 12.0 * DEG;
    let truth = EulerZyx::new(10.0 * DEG, 5.0 * DEG, -135.0 * DEG).to_quat();
    let m_true_nav = Quat::from_axis_angle(&Vec3::z_axis(), -d) * mag_nav();
    let p = RobustParams {
        common: CommonParams {
            declination_rad: d,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut f = Robust::new(p).unwrap();
    let (acc, _) = readings(&truth);
    let s = ImuSample {
        dt_s: 0.01,
        gyr_rad_s: Vec3::zeros(),
        acc_m_s2: Some(acc),
        mag: Some(truth.inverse() * m_true_nav),
    };
    for _ in 0..500 {
        f.update(&s);
    }
    let err = error_angle(&f.attitude(), &truth);
    assert!(err < 1e-6, "declination: {err}");

    // use_mag = false is the 6D filter.
    let log = synthetic_log(500);
    let no_mag = RobustParams {
        common: CommonParams {
            use_mag: false,
            ..Default::default()
        },
        ..Default::default()
    };
    let (mut a, mut b) = (Robust::new(no_mag).unwrap(), new_f64());
    for s in &log {
        a.update(s);
        b.update(&ImuSample { mag: None, ..*s });
    }
    assert_eq!(a.state(), b.state());

    // The acceleration gate.
    let gated = RobustParams {
        common: CommonParams {
            acc_rejection_m_s2: Some(2.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut f = Robust::new(gated).unwrap();
    let st = f.update(&ImuSample {
        acc_m_s2: Some(Vec3::new(0.0, 0.0, 15.0)),
        ..log[0]
    });
    assert!(st.contains(Status::ACC_REJECTED) && !st.contains(Status::ACC_USED));
    assert!(f.update(&log[0]).contains(Status::ACC_USED));

    // Every propagation method: the same attitude to well below a degree after 5 s of the log.
    let exp = {
        let mut f = new_f64();
        log.iter().for_each(|s| {
            f.update(s);
        });
        f.attitude()
    };
    for m in [Propagation::Rk1, Propagation::Rk2, Propagation::Rk4] {
        let p = RobustParams {
            common: CommonParams {
                propagation: m,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut f = Robust::new(p).unwrap();
        log.iter().for_each(|s| {
            f.update(s);
        });
        let e = error_angle(&f.attitude(), &exp);
        assert!(e < 0.01 * DEG, "{m:?}: {e}");
    }
}

#[test]
fn offline_smoother_beats_online_on_synthetic_log() {
    use attitude::filter::robust::offline::estimate_offline;
    // Ground truth of `synthetic_log`, regenerated with the same motion.
    let log = synthetic_log(6000);
    let mut q = Quat::identity();
    let truth: Vec<Quat<f64>> = (0..log.len())
        .map(|k| {
            let t = k as f64 * 0.005;
            let w = if t < 3.0 {
                Vec3::zeros()
            } else {
                Vec3::new(
                    (1.3 * t).sin(),
                    0.7 * (0.4 * t).cos(),
                    0.5 * (0.9 * t).sin(),
                )
            };
            q *= quat_from_rotvec(&(w * 0.005));
            q
        })
        .collect();
    let mut f = new_f64();
    let online: Vec<Quat<f64>> = log
        .iter()
        .map(|s| {
            f.update(s);
            f.attitude()
        })
        .collect();
    let off = estimate_offline(RobustParams::default(), &log).unwrap();
    assert_eq!(off.attitude.len(), log.len());
    let rms = |est: &[Quat<f64>]| {
        (est.iter()
            .zip(&truth)
            .map(|(a, b)| error_angle(a, b).powi(2))
            .sum::<f64>()
            / est.len() as f64)
            .sqrt()
    };
    let (on, offl) = (rms(&online), rms(&off.attitude));
    println!(
        "synthetic: online RMSE {:.3}°, offline {:.3}°",
        on / DEG,
        offl / DEG
    );
    assert!(offl < on);
}

#[test]
fn magnetometer_latency_is_estimated_and_compensated() {
    use attitude::filter::robust::offline::estimate_mag_delay_s;
    // 200 Hz, the magnetometer 4 samples (20 ms) late; rotation about all axes.
    let dt = 0.005;
    let lag = 4;
    let mut q = Quat::identity();
    let mut qs = Vec::new();
    let mut ws = Vec::new();
    for k in 0..8000 {
        let t = k as f64 * dt;
        let w = Vec3::new(
            1.5 * (1.1 * t).sin(),
            1.0 * (0.7 * t).cos(),
            2.0 * (0.5 * t).sin(),
        );
        q *= quat_from_rotvec(&(w * dt));
        qs.push(q);
        ws.push(w);
    }
    let samples: Vec<ImuSample<f64>> = (0..qs.len())
        .map(|k| {
            let (acc, _) = readings(&qs[k]);
            let (_, mag) = readings(&qs[k.saturating_sub(lag)]);
            ImuSample {
                dt_s: dt,
                gyr_rad_s: ws[k],
                acc_m_s2: Some(acc),
                mag: Some(mag),
            }
        })
        .collect();
    let d = estimate_mag_delay_s(&samples, 0.05).expect("no estimate");
    println!(
        "estimated magnetometer latency {:.2} ms (true 20 ms)",
        d * 1e3
    );
    assert!((d - 0.02).abs() < 0.002, "{d}");

    // Compensating it removes the heading error it causes.
    let heading_rms = |delay: f64| {
        let p = RobustParams {
            mag_delay_s: delay,
            mag_delay_sigma_s: 0.0, // the fixed compensation (the online estimate has its test)
            ..RobustParams::default()
        };
        let mut f = Robust::new(p).unwrap();
        let mut se = 0.0;
        for (k, s) in samples.iter().enumerate() {
            f.update(s);
            if k > 2000 {
                se += error_angle(&f.attitude(), &qs[k]).powi(2);
            }
        }
        (se / (samples.len() - 2001) as f64).sqrt() / DEG
    };
    let (e0, e1) = (heading_rms(0.0), heading_rms(d));
    println!("RMS error without compensation {e0:.3}°, with {e1:.3}°");
    assert!(e1 < 0.5 * e0);
}

/// The robust filter's recovery length is `CommonParams::recovery_time_s`, the one every filter
/// reads, unless the sensors end it sooner: after one saturated gyro sample that cost nothing
/// (the accelerometer and magnetometer agree with the attitude the gyro carried) it ends once
/// their residuals have been below `recovery_end_rad` for 0.5 s; without them it lasts the
/// setting; a shorter setting ends it sooner in both cases.
#[test]
fn recovery_length_is_the_common_parameter() {
    let recovering_rows = |recovery_time_s: f64, aiding: bool| {
        let mut p = RobustParams::<f64>::default();
        p.common.recovery_time_s = recovery_time_s;
        p.common.limits.gyr_full_scale_rad_s = Some(1.0);
        let mut f = Robust::new(p).unwrap();
        let (acc, mag) = readings(&Quat::identity());
        (0..600)
            .filter(|&k| {
                let g = Vec3::new(if k == 200 { 5.0 } else { 0.0 }, 0.0, 0.0);
                let st = f.update(&ImuSample {
                    dt_s: 0.01,
                    gyr_rad_s: g,
                    acc_m_s2: Some(acc).filter(|_| aiding || k < 200),
                    mag: Some(mag).filter(|_| aiding || k < 200),
                });
                st.contains(Status::RECOVERING)
            })
            .count()
    };
    let (short, long) = (recovering_rows(0.1, false), recovering_rows(2.0, false));
    assert!(short >= 10 && long >= 200, "gyro only: {short} {long}");
    assert!(short < long, "gyro only: {short} {long}");
    let (short, long) = (recovering_rows(0.1, true), recovering_rows(2.0, true));
    assert!((10..=60).contains(&short), "aided: {short}");
    assert!(
        (50..=60).contains(&long),
        "aided: the quiet residuals end it after 0.5 s: {long}"
    );
}

/// An uncalibrated magnetometer (a hard-iron offset of 10 % of the field, in the body frame) breaks
/// the model `ṁ = −ω × m` by `ω × h`, which the regression partly reads as latency: the estimate
/// is biased (a few ms where the true latency is 0) but must cost little next to the error the
/// offset itself makes (docs/robust_filter.md, "Online latency estimate").
#[test]
fn mag_latency_estimate_costs_little_on_an_uncalibrated_magnetometer() {
    let h = Vec3::new(0.6, -0.8, 0.0) * (0.1 * mag_nav().norm());
    let run = |sigma: f64| {
        let (rms, f) = run_one_way_turn(sigma, &|t| readings(&one_way_turn(t).0).1 + h);
        (rms, f.mag_delay_s())
    };
    let ((rms_on, d), (rms_off, _)) = (run(0.01), run(0.0));
    println!(
        "hard iron 10 %: latency estimate {:.2} ms (true 0); attitude RMS {:.3}° (latency fixed at 0: {:.3}°)",
        d * 1e3,
        rms_on / DEG,
        rms_off / DEG
    );
    assert!(d.abs() <= 0.05, "{d}");
    assert!(rms_on < rms_off + 0.3 * DEG, "{rms_on} vs {rms_off}");
}

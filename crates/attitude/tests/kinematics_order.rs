//! Order of accuracy, exactness for constant rate, the Euler singularity, input validation.

mod support;

use attitude::kinematics::{
    AttitudeUpdate, EulerOde, ExpMap, GyroInterval, Integrator, Method, Rk1, UpdateError,
};
use attitude::rotation::{error_angle, EulerZyx};
use attitude::sim::{Coning, ConstantRate, Motion};
use attitude::{Quat, Vec3};
use support::*;

/// A smooth, non-constant motion: 20° coning at 0.5 Hz (body rate ≈ 1.1 rad/s, axis moving).
fn smooth() -> Coning<f64> {
    Coning {
        half_angle_rad: 20f64.to_radians(),
        freq_hz: 0.5,
    }
}

fn err(method: Method, h: f64, t_end: f64, exact: bool) -> f64 {
    let steps = (t_end / h).round() as usize;
    let (est, truth) = run(method, &smooth(), h, steps, exact);
    error_angle(&est, &truth)
}

/// Error ratio when `h` halves: ≈ 2^order.
/// (Over 1.3 s, not a whole coning period: over whole periods RK1's first-order error term
/// cancels for this motion and the ratio would look like 4.)
fn ratio(method: Method, h: f64, exact: bool) -> f64 {
    err(method, h, 1.3, exact) / err(method, h / 2.0, 1.3, exact)
}

#[test]
fn rk1_is_first_order() {
    for m in [Method::Rk1, Method::Rk1Normalized] {
        let r = ratio(m, 0.01, false);
        assert!((1.8..2.2).contains(&r), "{m}: ratio {r}");
    }
}

#[test]
fn second_order_methods() {
    for (m, exact) in [
        (Method::Rk2, false),
        (Method::EulerAngles, false),
        (Method::Exp, false),
        (Method::Dcm, false),
        (Method::Exp, true),
    ] {
        let r = ratio(m, 0.01, exact);
        assert!((3.6..4.4).contains(&r), "{m} exact={exact}: ratio {r}");
    }
}

#[test]
fn rk4_is_fourth_order() {
    // Steps of 0.04 s and 0.02 s (two intervals each).
    let r = ratio(Method::Rk4, 0.02, false);
    eprintln!("rk4 ratio {r}");
    assert!((14.0..18.0).contains(&r), "rk4 ratio {r}");
    assert!(err(Method::Rk4, 0.01, 2.0, false) > 1e-12, "above rounding");
}

#[test]
fn constant_rate_exp_is_exact() {
    let q0 = EulerZyx::new(0.4, -0.3, 2.0).to_quat();
    let m = ConstantRate {
        q0,
        w_body_rad_s: Vec3::new(0.3, -0.5, 0.8),
    };
    // 100 s at 100 Hz, from rates (trapezoid = exact for a constant rate) and from increments.
    for exact in [true, false] {
        let (est, truth) = run(Method::Exp, &m, 0.01, 10_000, exact);
        let e = error_angle(&est, &truth);
        assert!(e < 1e-12, "exp exact={exact}: {e:e}");
    }
    // The rotation vector methods too (all cross products vanish for a fixed axis).
    for method in Method::ALL
        .iter()
        .filter(|m| matches!(m, Method::RotVec { .. }))
    {
        let (est, truth) = run(*method, &m, 0.01, 2400, true);
        assert!(error_angle(&est, &truth) < 1e-12, "{method}");
    }
    // ...whereas RK1 is not (so the test can tell).
    let (est, truth) = run(Method::Rk1Normalized, &m, 0.01, 2400, false);
    assert!(error_angle(&est, &truth) > 1e-6);
}

#[test]
fn rk1_unnormalized_norm_grows_as_predicted() {
    let w = Vec3::new(0.0, 1.0, 0.0);
    let h = 0.01;
    let mut m = Rk1::new(Quat::identity(), false);
    for _ in 0..1000 {
        m.update(&[GyroInterval::from_rates(h, w, w)]).unwrap();
    }
    // |q| grows by √(1 + (|ω|h/2)²) per step.
    let expect = (1.0 + (0.5 * h) * (0.5f64 * h)).powf(500.0);
    assert!(
        (m.raw().norm() - expect).abs() < 1e-12,
        "{} vs {expect}",
        m.raw().norm()
    );
    assert!((m.attitude().norm() - 1.0).abs() < 1e-15);
}

#[test]
fn euler_ode_reports_singularity() {
    // Pitching up at 0.5 rad/s from 80°: must stop before 90° with the singularity error.
    let q0 = EulerZyx::new(0.0, 80f64.to_radians(), -1.0).to_quat();
    let w = Vec3::new(0.0, 0.5, 0.0);
    let truth = ConstantRate {
        q0,
        w_body_rad_s: w,
    };
    let mut e = EulerOde::new(q0);
    let h = 0.001;
    let mut t = 0.0;
    let mut stopped = None;
    for _ in 0..1000 {
        match e.update(&[GyroInterval::from_rates(h, w, w)]) {
            Ok(()) => {
                t += h;
                // Heun's error grows with tan θ near the singularity, but stays bounded.
                let er = error_angle(&e.attitude(), &truth.attitude(t));
                let lim = if e.angles().pitch_rad < 85f64.to_radians() {
                    1e-5
                } else {
                    1e-3
                };
                assert!(
                    er < lim,
                    "pitch {}: error {er:e}",
                    e.angles().pitch_rad.to_degrees()
                );
            }
            Err(err) => {
                stopped = Some(err);
                break;
            }
        }
    }
    let Some(UpdateError::EulerSingularity { pitch_rad }) = stopped else {
        panic!("no singularity reported: {stopped:?}");
    };
    let cos_min = attitude::kinematics::euler_ode::EULER_MIN_COS_PITCH;
    assert!(pitch_rad.cos() < cos_min * 1.1 && pitch_rad.to_degrees() > 89.0);
    // State unchanged by the failed update, and it keeps failing (no garbage).
    let before = e.angles();
    assert!(e.update(&[GyroInterval::from_rates(h, w, w)]).is_err());
    assert_eq!(e.angles(), before);
    assert!(before.pitch_rad.cos() >= cos_min);
}

#[test]
fn invalid_input_leaves_state_unchanged() {
    let q0 = EulerZyx::new(0.1, 0.2, 0.3).to_quat();
    let w = Vec3::new(0.1, 0.2, 0.3);
    let nan = Vec3::new(f64::NAN, 0.0, 0.0);
    for method in Method::ALL {
        let mut m = Integrator::new(method, q0).unwrap();
        let n = m.intervals_per_update();
        let good = [GyroInterval::from_rates(0.01, w, w); 4];
        let wrong = if n == 1 { 2 } else { n - 1 };
        assert_eq!(
            m.update(&good[..wrong]),
            Err(UpdateError::WrongIntervalCount {
                expected: n,
                got: wrong
            })
        );
        let mut bad = good;
        bad[0].w_start_rad_s = nan;
        bad[0].dtheta_rad = Some(nan);
        assert_eq!(
            m.update(&bad[..n]),
            Err(UpdateError::InvalidInput),
            "{method}"
        );
        let mut bad_dt = good;
        bad_dt[n - 1].dt_s = 0.0;
        assert_eq!(
            m.update(&bad_dt[..n]),
            Err(UpdateError::InvalidInput),
            "{method}"
        );
        assert!(error_angle(&m.attitude(), &q0) < 1e-15, "{method}");
        assert!(m.update(&good[..n]).is_ok());
        assert!(
            error_angle(&m.attitude(), &q0) > 1e-4,
            "{method} did not move"
        );
    }
}

#[test]
fn method_names_round_trip() {
    for m in Method::ALL {
        assert_eq!(m.to_string().parse::<Method>(), Ok(m));
    }
    for s in [
        "rk1",
        "rk1-normalized",
        "rk2",
        "rk4",
        "exp",
        "euler-angles",
        "dcm",
        "rotvec",
    ] {
        assert!(s.parse::<Method>().is_ok(), "{s}");
    }
    for s in ["rk3", "rotvec:0", "rotvec:5", "rotvec:2:foo", "RK1", ""] {
        assert!(s.parse::<Method>().is_err(), "{s}");
    }
}

#[test]
fn f32_tracks_f64() {
    let m32 = Coning {
        half_angle_rad: 1f32.to_radians(),
        freq_hz: 1.0,
    };
    let m64 = Coning {
        half_angle_rad: 1f64.to_radians(),
        freq_hz: 1.0,
    };
    let mut a = ExpMap::new(m32.attitude(0.0));
    let mut b = ExpMap::new(m64.attitude(0.0));
    let h = 0.005;
    for k in 0..2000 {
        let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
        a.update(&[m32.increment_interval(t0 as f32, t1 as f32)])
            .unwrap();
        b.update(&[m64.increment_interval(t0, t1)]).unwrap();
    }
    let qa = a.attitude();
    let qa64 = Quat::new_normalize(nalgebra::Quaternion::new(
        qa.w as f64,
        qa.i as f64,
        qa.j as f64,
        qa.k as f64,
    ));
    let e = error_angle(&qa64, &b.attitude());
    assert!(e < 1e-4, "f32 vs f64: {e:e}");
}

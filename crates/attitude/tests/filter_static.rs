//! Filters against independent truth: static and constant-rate motions generated here from the
//! conventions (acc = g·up_in_body(q), mag = q⁻¹·m_nav, gyro = ω + bias), never from filter code.

use attitude::filter::CommonParams;
use attitude::filter::{
    ImuSample, Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Propagation,
    Status,
};
use attitude::kinematics::exp_step;
use attitude::rotation::{error_angle, quat_from_rotvec, up_in_body, EulerZyx};
use attitude::{nalgebra, Quat, Real, Vec3};

const G: f64 = 9.81;
const DEG: f64 = core::f64::consts::PI / 180.0;

/// Earth field in ENU with y = magnetic north, dip 65° (µT).
fn m_nav<T: Real>() -> Vec3<T> {
    let dip = 65.0 * DEG;
    Vec3::new(0.0, 48.0 * dip.cos(), -48.0 * dip.sin()).map(T::lit)
}

fn sample<T: Real>(q: &Quat<T>, w: Vec3<T>, dt: T, mag: bool) -> ImuSample<T> {
    ImuSample {
        dt_s: dt,
        gyr_rad_s: w,
        acc_m_s2: Some(up_in_body(q) * T::lit(G)),
        mag: if mag {
            Some(q.inverse() * m_nav::<T>())
        } else {
            None
        },
    }
}

fn mahony<T: Real>(p: MahonyParams<T>) -> Mahony<T> {
    Mahony::new(p).unwrap()
}
fn madgwick<T: Real>(p: MadgwickParams<T>) -> Madgwick<T> {
    Madgwick::new(p).unwrap()
}

/// Both filters, default parameters, boxed behind the common trait.
fn both<T: Real + 'static>() -> Vec<(&'static str, Box<dyn OrientationFilter<T>>)> {
    vec![
        ("mahony", Box::new(mahony::<T>(MahonyParams::default()))),
        (
            "madgwick",
            Box::new(madgwick::<T>(MadgwickParams::default())),
        ),
    ]
}

/// Both filters with the acceleration-rejection gate on (2 m/s²; off by default).
fn both_gated<T: Real + 'static>() -> Vec<(&'static str, Box<dyn OrientationFilter<T>>)> {
    let gate = Some(T::lit(2.0));
    vec![
        (
            "mahony",
            Box::new(mahony::<T>(MahonyParams {
                common: CommonParams {
                    acc_rejection_m_s2: gate,
                    ..Default::default()
                },
                ..MahonyParams::default()
            })),
        ),
        (
            "madgwick",
            Box::new(madgwick::<T>(MadgwickParams {
                common: CommonParams {
                    acc_rejection_m_s2: gate,
                    ..Default::default()
                },
                ..MadgwickParams::default()
            })),
        ),
    ]
}

/// Angle between the estimated and true up directions (atan2 form: accurate near 0).
fn tilt_error(q: &Quat<f64>, truth: &Quat<f64>) -> f64 {
    let (a, b) = (up_in_body(q), up_in_body(truth));
    a.cross(&b).norm().atan2(a.dot(&b))
}

#[test]
fn first_sample_initializes_exactly_9d_and_tilt_6d() {
    let cases = [
        (0.0, 0.0, 0.0),
        (30.0, 0.0, 0.0),
        (-20.0, 45.0, 120.0),
        (170.0, -60.0, -100.0),
        (10.0, 89.0, 30.0),
    ];
    for (r, p, y) in cases {
        let truth = EulerZyx::new(r * DEG, p * DEG, y * DEG).to_quat();
        for (name, mut f) in both::<f64>() {
            let st = f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
            assert!(st.contains(Status::INITIALIZED | Status::ACC_USED | Status::MAG_USED));
            let err = error_angle(&f.attitude(), &truth);
            assert!(err < 1e-9, "{name} 9D init at {r},{p},{y}: {err}");
        }
        for (name, mut f) in both::<f64>() {
            f.update(&sample(&truth, Vec3::zeros(), 0.01, false));
            let e = EulerZyx::from_quat(&f.attitude());
            assert!(tilt_error(&f.attitude(), &truth) < 1e-9, "{name} 6D tilt");
            if p.abs() < 80.0 {
                assert!(
                    (e.roll_rad - r * DEG).abs() < 1e-9 && e.yaw_rad.abs() < 1e-9,
                    "{name}"
                );
            }
        }
    }
}

#[test]
fn converges_to_roll_plus_30_from_level() {
    // Sign check: body rolled +30° (C = Rz Ry Rx): acc = (0, g sin30, g cos30).
    let truth = EulerZyx::new(30.0 * DEG, 0.0, 0.0).to_quat();
    let acc = up_in_body(&truth) * G;
    assert!((acc - Vec3::new(0.0, G * 0.5, G * 0.75f64.sqrt())).norm() < 1e-12);
    let truth2 = EulerZyx::new(0.0, -25.0 * DEG, 0.0).to_quat();
    for t in [truth, truth2] {
        for (name, mut f) in both::<f64>() {
            f.set_attitude(&Quat::identity());
            // 120 s: Mahony's slow PI pole (−0.05 s⁻¹ with the defaults) must settle too.
            for _ in 0..12_000 {
                f.update(&sample(&t, Vec3::zeros(), 0.01, false));
            }
            let e = EulerZyx::from_quat(&f.attitude());
            let et = EulerZyx::from_quat(&t);
            assert!(
                (e.roll_rad - et.roll_rad).abs() < 0.01 * DEG
                    && (e.pitch_rad - et.pitch_rad).abs() < 0.01 * DEG,
                "{name}: {:?} vs {:?}",
                e.to_degrees(),
                et.to_degrees()
            );
        }
    }
}

#[test]
fn mahony_integral_learns_gyro_bias_9d_and_tilt_bias_6d() {
    let truth = EulerZyx::new(20.0 * DEG, -10.0 * DEG, 70.0 * DEG).to_quat();
    let bias = Vec3::new(0.01, -0.02, 0.015);
    let mut f = mahony::<f64>(MahonyParams::default());
    for _ in 0..20_000 {
        f.update(&sample(&truth, bias, 0.01, true)); // 200 s at 100 Hz
    }
    let b = f.gyr_bias_rad_s();
    assert!((b - bias).norm() < 1e-5, "9D bias {b} vs {bias}");
    assert!(error_angle(&f.attitude(), &truth) < 1e-4 * DEG);

    // 6D, level: the bias about the vertical is unobservable; x and y are learned.
    let level = Quat::identity();
    let mut f = mahony::<f64>(MahonyParams::default());
    for _ in 0..20_000 {
        f.update(&sample(&level, bias, 0.01, false));
    }
    let b = f.gyr_bias_rad_s();
    assert!(
        (b.x - bias.x).abs() < 1e-5 && (b.y - bias.y).abs() < 1e-5,
        "6D bias {b}"
    );
    assert!(tilt_error(&f.attitude(), &level) < 1e-4 * DEG);
}

#[test]
fn seed_ki_conversion_at_rate() {
    // The tutorial adds 0.001·e per sample; the ∫Ki·e dt form with Ki = 0.001·f_s does the same.
    let f_s = 250.0;
    let p = MahonyParams::<f64>::from_tutorial(f_s);
    let truth = EulerZyx::new(5.0 * DEG, 0.0, 0.0).to_quat();
    let mut f = mahony(MahonyParams { kp: 0.0, ..p });
    f.set_attitude(&Quat::identity());
    f.update(&sample(&truth, Vec3::zeros(), 1.0 / f_s, false));
    let e_tutorial = up_in_body(&truth).cross(&Vec3::z()); // â × v̂ at identity
    let b_tutorial = e_tutorial * 0.001; // tutorial's integral after one sample (V_error_I)
    assert!((f.gyr_bias_rad_s() + b_tutorial).norm() < 1e-15); // b̂ = −V_error_I
}

#[test]
fn heading_from_mag_with_and_without_declination() {
    let truth = EulerZyx::new(10.0 * DEG, 5.0 * DEG, -135.0 * DEG).to_quat();
    let mut f = mahony::<f64>(MahonyParams::default());
    f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
    assert!(error_angle(&f.attitude(), &truth) < 1e-9);

    // With a declination δ = +12° (magnetic north east of true north), the nav y axis is true
    // north: the field points at azimuth δ, and the heading comes out relative to true north.
    let d = 12.0 * DEG;
    let m_true_nav = Quat::from_axis_angle(&Vec3::z_axis(), -d) * m_nav::<f64>();
    assert!(m_true_nav.x > 0.0);
    let common = CommonParams {
        declination_rad: d,
        ..Default::default()
    };
    for name in ["mahony", "madgwick"] {
        let mut f: Box<dyn OrientationFilter<f64>> = if name == "mahony" {
            Box::new(mahony(MahonyParams {
                common,
                ..Default::default()
            }))
        } else {
            Box::new(madgwick(MadgwickParams {
                common,
                ..Default::default()
            }))
        };
        let mut s = sample(&truth, Vec3::zeros(), 0.01, false);
        s.mag = Some(truth.inverse() * m_true_nav);
        for _ in 0..500 {
            f.update(&s);
        }
        let err = error_angle(&f.attitude(), &truth);
        assert!(err < 1e-6, "{name}: {err}");
    }
}

#[test]
fn heading_converges_from_wrong_start_9d() {
    let truth = EulerZyx::new(-15.0 * DEG, 20.0 * DEG, 100.0 * DEG).to_quat();
    let start = EulerZyx::new(-15.0 * DEG, 20.0 * DEG, 60.0 * DEG).to_quat();
    for (name, mut f) in both::<f64>() {
        f.set_attitude(&start);
        for _ in 0..20_000 {
            f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
        }
        let err = error_angle(&f.attitude(), &truth);
        assert!(err < 0.01 * DEG, "{name}: {}", err / DEG);
    }
}

#[test]
fn magnetic_disturbance_never_tilts() {
    let truth = EulerZyx::new(25.0 * DEG, -15.0 * DEG, 40.0 * DEG).to_quat();
    // Disturbed field: the true field rotated 40° about a horizontal nav axis (and scaled).
    let rot = quat_from_rotvec(&Vec3::new(0.6, 0.8, 0.0).normalize().scale(40.0 * DEG));
    let m_dist_body = truth.inverse() * (rot * m_nav::<f64>() * 1.7);
    for (name, mut f) in both::<f64>() {
        f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
        let tilt0 = tilt_error(&f.attitude(), &truth);
        for _ in 0..2000 {
            let mut s = sample(&truth, Vec3::zeros(), 0.01, true);
            s.mag = Some(m_dist_body);
            let st = f.update(&s);
            assert!(st.contains(Status::MAG_USED));
        }
        let tilt = tilt_error(&f.attitude(), &truth);
        let heading_moved = error_angle(&f.attitude(), &truth);
        assert!(tilt - tilt0 < 1e-9, "{name}: disturbance tilted by {tilt}");
        // The disturbance does reach the heading (so this test is sensitive).
        assert!(
            heading_moved > 1.0 * DEG,
            "{name}: heading moved {}",
            heading_moved / DEG
        );
    }
}

#[test]
fn magnetic_disturbance_without_acc_keeps_tilt() {
    // Even with the accelerometer rejected, the magnetometer cannot tilt.
    let truth = EulerZyx::new(-35.0 * DEG, 10.0 * DEG, 0.0).to_quat();
    let rot = quat_from_rotvec(&Vec3::new(1.0, 0.0, 0.0).scale(-50.0 * DEG));
    for (name, mut f) in both_gated::<f64>() {
        f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
        let up0 = up_in_body(&f.attitude());
        for _ in 0..1000 {
            let s = ImuSample {
                dt_s: 0.01,
                gyr_rad_s: Vec3::zeros(),
                acc_m_s2: Some(Vec3::new(30.0, 0.0, 0.0)),
                mag: Some(truth.inverse() * (rot * m_nav::<f64>())),
            };
            assert!(f
                .update(&s)
                .contains(Status::ACC_REJECTED | Status::MAG_USED));
        }
        let u = up_in_body(&f.attitude());
        let d = u.cross(&up0).norm().atan2(u.dot(&up0));
        assert!(d < 1e-9, "{name}: {d}");
    }
}

#[test]
fn acceleration_rejection_flags_and_limits_error() {
    let truth = EulerZyx::new(5.0 * DEG, 0.0, 0.0).to_quat();
    let a_nav = Vec3::new(8.0, 0.0, 0.0); // 8 m/s² east for 2 s
    let run = |rej: Option<f64>| -> (f64, usize) {
        let mut f = mahony::<f64>(MahonyParams {
            common: CommonParams {
                acc_rejection_m_s2: rej,
                ..Default::default()
            },
            ..Default::default()
        });
        for _ in 0..100 {
            f.update(&sample(&truth, Vec3::zeros(), 0.01, false));
        }
        let mut rejected = 0;
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let mut s = sample(&truth, Vec3::zeros(), 0.01, false);
            s.acc_m_s2 = Some(truth.inverse() * (a_nav + Vec3::new(0.0, 0.0, G)));
            let st = f.update(&s);
            if st.contains(Status::ACC_REJECTED) {
                rejected += 1;
                assert!(!st.contains(Status::ACC_USED) && st.contains(Status::GYR_USED));
            }
            worst = worst.max(tilt_error(&f.attitude(), &truth));
        }
        (worst, rejected)
    };
    let (err_on, n_on) = run(Some(2.0));
    let (err_off, n_off) = run(None);
    assert_eq!((n_on, n_off), (200, 0));
    assert!(err_on < 1e-9, "with rejection: {}°", err_on / DEG);
    assert!(
        err_off > 10.0 * DEG,
        "without rejection: {}°",
        err_off / DEG
    );
}

/// Constant-rate motion with closed-form truth `q(t) = q0 ⊗ exp(ω t)`.
fn run_rotation<T: Real>(f: &mut dyn OrientationFilter<T>, n: usize) -> f64 {
    let q0 = EulerZyx::new(0.3, -0.2, 1.0).to_quat();
    let w = Vec3::new(0.4, -0.3, 0.8);
    let dt = 0.01;
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let truth = q0 * quat_from_rotvec(&(w * (k as f64 * dt)));
        let tq: Quat<T> = Quat::new_normalize(truth.into_inner().cast::<T>());
        let s = sample(&tq, w.cast::<T>(), T::lit(dt), true);
        f.update(&s);
        let a = f.attitude();
        let est: Quat<f64> = Quat::new_normalize(nalgebra::Quaternion::new(
            a.w.to_f64(),
            a.i.to_f64(),
            a.j.to_f64(),
            a.k.to_f64(),
        ));
        worst = worst.max(error_angle(&est, &truth));
    }
    worst
}

#[test]
fn tracks_constant_rate_rotation_f32_close_to_f64() {
    let mut m64 = mahony::<f64>(MahonyParams::default());
    let mut m32 = mahony::<f32>(MahonyParams::default());
    let mut g64 = madgwick::<f64>(MadgwickParams::default());
    let mut g32 = madgwick::<f32>(MadgwickParams::default());
    let e = [
        run_rotation(&mut m64, 1000),
        run_rotation(&mut m32, 1000),
        run_rotation(&mut g64, 1000),
        run_rotation(&mut g32, 1000),
    ];
    assert!(e[0] < 1e-9 && e[2] < 1e-9, "f64 errors {e:?}");
    assert!(e[1] < 1e-4 && e[3] < 1e-4, "f32 errors {e:?}");
    let a64 = m64.attitude();
    let a32: Quat<f64> = Quat::new_normalize(m32.attitude().into_inner().cast());
    assert!(error_angle(&a64, &a32) < 1e-4);
}

#[test]
fn mahony_zero_gains_is_pure_gyro_integration() {
    let p = MahonyParams {
        kp: 0.0,
        ki: 0.0,
        ..Default::default()
    };
    let mut f = mahony::<f64>(p);
    let q0 = EulerZyx::new(0.1, 0.2, 0.3).to_quat();
    f.set_attitude(&q0);
    let mut q = q0;
    for k in 0..500 {
        let t = k as f64 * 0.01;
        let w = Vec3::new(t.sin(), 0.5 * (2.0 * t).cos(), -0.3);
        let s = ImuSample {
            dt_s: 0.01,
            gyr_rad_s: w,
            acc_m_s2: Some(Vec3::new(1.0, 2.0, 9.0)),
            mag: Some(Vec3::new(5.0, 20.0, -30.0)),
        };
        f.update(&s);
        q = exp_step(&q, &(w * 0.01));
    }
    let err = error_angle(&f.attitude(), &q);
    assert!(err < 1e-12, "{err}");
    assert_eq!(f.gyr_bias_rad_s(), Vec3::zeros());
}

#[test]
fn propagation_methods_agree_on_small_steps() {
    let mut errs = vec![];
    for m in [
        Propagation::Rk1,
        Propagation::Rk2,
        Propagation::Rk4,
        Propagation::Exp,
    ] {
        let mut f = mahony::<f64>(MahonyParams {
            common: CommonParams {
                propagation: m,
                ..Default::default()
            },
            ..Default::default()
        });
        errs.push(run_rotation(&mut f, 500));
        let mut g = madgwick::<f64>(MadgwickParams {
            common: CommonParams {
                propagation: m,
                ..Default::default()
            },
            ..Default::default()
        });
        errs.push(run_rotation(&mut g, 500));
    }
    // RK1's local error is T²|ω|²/8 ≈ 1e-5 rad per step, held down by the feedback.
    assert!(errs.iter().all(|e| *e < 1e-3), "{errs:?}");
    assert!(errs[6] < 1e-9 && errs[4] < 1e-7, "{errs:?}");
}

#[test]
fn madgwick_beta_is_the_quaternion_convergence_rate() {
    // From a 10° tilt error, the body correction is 2β rad/s until the error is small.
    let truth = EulerZyx::new(10.0 * DEG, 0.0, 0.0).to_quat();
    let mut f = madgwick::<f64>(MadgwickParams {
        beta_rad_s: 0.1,
        ..Default::default()
    });
    f.set_attitude(&Quat::identity());
    for _ in 0..50 {
        f.update(&sample(&truth, Vec3::zeros(), 0.01, false));
    }
    let err = tilt_error(&f.attitude(), &truth);
    let expect = 10.0 * DEG - 2.0 * 0.1 * 0.5;
    assert!(
        (err - expect).abs() < 0.05 * DEG,
        "{} vs {}",
        err / DEG,
        expect / DEG
    );
}

#[test]
fn fast_initial_convergence() {
    let truth = EulerZyx::new(40.0 * DEG, 0.0, 0.0).to_quat();
    let p = MahonyParams {
        init_kp: 10.0,
        common: CommonParams {
            init_period_s: 1.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut fast = mahony::<f64>(p);
    let mut slow = mahony::<f64>(MahonyParams::default());
    fast.set_attitude(&Quat::identity());
    slow.set_attitude(&Quat::identity());
    for _ in 0..50 {
        fast.update(&sample(&truth, Vec3::zeros(), 0.01, false));
        slow.update(&sample(&truth, Vec3::zeros(), 0.01, false));
    }
    let (ef, es) = (
        tilt_error(&fast.attitude(), &truth),
        tilt_error(&slow.attitude(), &truth),
    );
    assert!(ef < 0.1 * es, "fast {} slow {}", ef / DEG, es / DEG);
    assert_eq!(fast.gyr_bias_rad_s(), Vec3::zeros()); // integral frozen during the fast phase
}

#[test]
fn bad_samples_are_skipped_and_flagged() {
    let truth = EulerZyx::new(0.2, 0.1, 0.5).to_quat();
    for (name, mut f) in both::<f64>() {
        f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
        let q0 = f.attitude();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, 1.5] {
            let st = f.update(&sample(&truth, Vec3::new(1.0, 0.0, 0.0), dt, true));
            assert_eq!(st, Status::DT_INVALID, "{name} dt={dt}");
            assert_eq!(f.attitude(), q0);
        }
        let mut s = sample(&truth, Vec3::new(f64::NAN, 0.0, 0.0), 0.01, true);
        let st = f.update(&s);
        assert!(
            st.contains(Status::GYR_INVALID) && !st.contains(Status::GYR_USED),
            "{name}"
        );
        assert_eq!(f.attitude(), q0, "{name}: gyro NaN must hold the attitude");
        s.gyr_rad_s = Vec3::new(0.1, 0.0, 0.0);
        s.acc_m_s2 = Some(Vec3::new(0.0, f64::INFINITY, 1.0));
        s.mag = Some(Vec3::zeros());
        let st = f.update(&s);
        assert!(
            st.contains(Status::GYR_USED | Status::ACC_INVALID | Status::MAG_ZERO),
            "{st}"
        );
        assert!(!st.contains(Status::ACC_USED) && !st.contains(Status::MAG_USED));
        s.acc_m_s2 = Some(Vec3::zeros());
        s.mag = Some(Vec3::new(f64::NAN, 1.0, 1.0));
        let st = f.update(&s);
        assert!(st.contains(Status::ACC_ZERO | Status::MAG_INVALID), "{st}");
        // Field parallel to gravity: no heading information.
        s.acc_m_s2 = Some(up_in_body(&f.attitude()) * G);
        s.mag = Some(up_in_body(&f.attitude()) * -40.0);
        let st = f.update(&s);
        assert!(st.contains(Status::MAG_ZERO | Status::ACC_USED), "{st}");
    }
}

#[test]
fn tilt_only_start_then_heading_from_first_valid_mag() {
    let truth = EulerZyx::new(0.3, -0.2, 2.0).to_quat();
    for (name, mut f) in both::<f64>() {
        let st = f.update(&sample(&truth, Vec3::zeros(), 0.01, false));
        assert!(st.contains(Status::INITIALIZED) && !st.contains(Status::MAG_USED));
        let st = f.update(&sample(&truth, Vec3::zeros(), 0.01, true));
        assert!(
            st.contains(Status::INITIALIZED | Status::MAG_USED),
            "{name}"
        );
        assert!(error_angle(&f.attitude(), &truth) < 1e-9, "{name}");
    }
}

#[test]
fn uninitialized_until_acc_passes_the_gate_and_reset() {
    for (name, mut f) in both_gated::<f64>() {
        let s = ImuSample {
            dt_s: 0.01,
            gyr_rad_s: Vec3::new(0.0, 0.0, 1.0),
            acc_m_s2: Some(Vec3::new(0.0, 0.0, 20.0)),
            mag: None,
        };
        let st = f.update(&s);
        assert!(
            st.contains(Status::ACC_REJECTED | Status::GYR_USED),
            "{name}"
        );
        assert!(!st.contains(Status::INITIALIZED));
        let st = f.update(&ImuSample {
            acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.7)),
            ..s
        });
        assert!(st.contains(Status::INITIALIZED));
        assert!(f.attitude().angle() < 1e-12);
        f.reset();
        let st = f.update(&ImuSample {
            acc_m_s2: Some(Vec3::new(0.0, 9.8, 0.0)),
            ..s
        });
        assert!(
            st.contains(Status::INITIALIZED),
            "{name}: reset must uninitialize"
        );
    }
}

#[test]
fn mahony_state_round_trip() {
    let truth = EulerZyx::new(0.3, -0.2, 2.0).to_quat();
    let bias = Vec3::new(0.01, 0.0, -0.01);
    let mut a = mahony::<f64>(MahonyParams::default());
    for _ in 0..300 {
        a.update(&sample(&truth, bias, 0.01, true));
    }
    let mut b = mahony::<f64>(MahonyParams::default());
    b.set_state(a.state()).unwrap();
    for _ in 0..300 {
        a.update(&sample(&truth, bias, 0.01, true));
        b.update(&sample(&truth, bias, 0.01, true));
    }
    assert_eq!(a.state(), b.state());
}

#[test]
fn params_validation() {
    assert!(Mahony::<f64>::new(MahonyParams {
        common: CommonParams {
            acc_rejection_m_s2: Some(0.0),
            ..Default::default()
        },
        ..Default::default()
    })
    .is_err());
    assert!(Mahony::<f64>::new(MahonyParams {
        common: CommonParams {
            gravity_m_s2: 0.0,
            ..Default::default()
        },
        ..Default::default()
    })
    .is_err());
    assert!(Mahony::<f64>::new(MahonyParams {
        common: CommonParams {
            declination_rad: f64::NAN,
            ..Default::default()
        },
        ..Default::default()
    })
    .is_err());
    assert!(Madgwick::<f32>::new(MadgwickParams {
        common: CommonParams {
            init_period_s: -1.0,
            ..Default::default()
        },
        ..Default::default()
    })
    .is_err());
    let e = Mahony::<f64>::new(MahonyParams {
        ki: -1.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid parameter `ki` = -1: must be finite and >= 0"
    );
}

/// Every filter (Mahony, Madgwick, the bank, Robust) and the smoother take one valid-`dt` rule
/// (`common::dt_is_valid_up_to`: finite, ≥ 1 µs, ≤ the bound, 1 s by default) and give
/// `acc_zero` and `mag_zero` one meaning (a specific force below 0.1 m/s², a field within 3° of
/// the vertical): each bit is set by every filter on the same sample, and by none on a
/// neighbouring valid one.
#[test]
fn one_dt_rule_and_one_meaning_of_the_zero_bits_in_every_filter() {
    use attitude::filter::common::{dt_is_valid_up_to, ACC_ZERO_M_S2, MAG_MIN_HORIZONTAL};
    use attitude::filter::multi::{BankSamples, MahonyBank};
    use attitude::filter::robust::{Robust, RobustParams};
    use attitude::filter::smoother::{smooth, SmootherParams};
    /// A one-lane bank behind the filter trait (what this test needs of it).
    struct Lane(MahonyBank<f64, 1>);
    impl OrientationFilter<f64> for Lane {
        fn update(&mut self, s: &ImuSample<f64>) -> Status {
            let nan = f64::NAN;
            let v = |v: Option<Vec3<f64>>| v.map(|v| [[v.x], [v.y], [v.z]]);
            let b = BankSamples {
                dt_s: [s.dt_s],
                gyr_rad_s: v(Some(s.gyr_rad_s)).unwrap(),
                acc_m_s2: v(s.acc_m_s2).unwrap_or([[nan]; 3]),
                mag: v(s.mag),
            };
            let mut st = [Status::empty()];
            self.0.update(&b, &mut st);
            st[0]
        }
        fn attitude(&self) -> Quat<f64> {
            self.0.attitude(0).unwrap()
        }
        fn set_attitude(&mut self, _: &Quat<f64>) {}
        fn reset(&mut self) {
            self.0.reset()
        }
    }
    type Filters = Vec<(&'static str, Box<dyn OrientationFilter<f64>>)>;
    let filters = || -> Filters {
        let mut f = both::<f64>();
        f.push((
            "robust",
            Box::new(Robust::new(RobustParams::default()).unwrap()),
        ));
        let bank = MahonyBank::<f64, 1>::new(MahonyParams::default()).unwrap();
        f.push(("bank", Box::new(Lane(bank))));
        f
    };
    let level = sample(&Quat::identity(), Vec3::zeros(), 0.01, true);
    let dts = [
        f64::NAN,
        -0.01,
        0.0,
        5e-7,
        1e-6,
        0.01,
        1.0,
        1.0 + 1e-9,
        f64::INFINITY,
    ];
    for (name, mut f) in filters() {
        for _ in 0..200 {
            f.update(&level);
        }
        for dt in dts {
            let st = f.update(&ImuSample { dt_s: dt, ..level });
            assert_eq!(
                st.contains(Status::DT_INVALID),
                !dt_is_valid_up_to(dt, 1.0),
                "{name}: dt {dt:e}"
            );
        }
        // The zero thresholds, just below and above.
        for (k, zero) in [(0.99, true), (1.01, false)] {
            let a = Vec3::new(0.0, 0.0, ACC_ZERO_M_S2 * k);
            let st = f.update(&ImuSample {
                acc_m_s2: Some(a),
                mag: None,
                ..level
            });
            assert_eq!(st.contains(Status::ACC_ZERO), zero, "{name}: |a| = {}", a.z);
            // A field whose horizontal part is `k·MAG_MIN_HORIZONTAL` of its norm (the body is
            // level, so body and navigation frames share the vertical).
            let h = MAG_MIN_HORIZONTAL * k;
            let m = Vec3::new(0.0, h, -(1.0 - h * h).sqrt()) * 48.0;
            let st = f.update(&ImuSample {
                mag: Some(m),
                ..level
            });
            assert_eq!(
                st.contains(Status::MAG_ZERO),
                zero,
                "{name}: horizontal {h}"
            );
        }
    }
    // The smoother: a sample the online filter rejects for its `dt` is flagged so and carried.
    let mut log: Vec<ImuSample<f64>> = (0..400).map(|_| level).collect();
    log[300].dt_s = 5e-7;
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &log).unwrap();
    assert!(e.status[300].contains(Status::DT_INVALID));
    assert_eq!(e.attitude[300], e.attitude[299]);
}

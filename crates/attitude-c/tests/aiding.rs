//! `att_aiding_*` and `att_robust_*_update_aided` against the core, through the C ABI: without a
//! push the aided update is `att_robust_*_update` bit for bit (f32 and f64); with pushes it is
//! the core's `Aiding::update_robust` bit for bit (the C object's clock and ages give the same
//! times); on issue 26's coordinated turn (`attitude::sim`'s `fixed_wing_turn`, exact truth) the
//! inclination is better with GNSS; bad arguments are error codes. The C program
//! `tests/c/test_api.c` (run by `c_api.rs`) feeds a closed-form turn from C.

use attitude::filter::aiding::{Aiding, AidingParams};
use attitude::filter::{ImuSample, OrientationFilter, Robust, RobustParams};
use attitude::rotation::{quat_from_wxyz, quat_to_wxyz};
use attitude::sim::flight::{simulate_flight, FlightConfig, FlightSample};
use attitude::Vec3;
use attitude_c::*;
use std::mem::MaybeUninit;

fn robust64() -> Box<AttRobustF64> {
    let mut s = MaybeUninit::<AttRobustSettingsF64>::uninit();
    let mut f = Box::new(AttRobustF64 {
        opaque: [0; ATT_ROBUST_F64_SIZE / 8],
    });
    unsafe {
        assert_eq!(att_robust_f64_default_settings(s.as_mut_ptr()), ATT_OK);
        assert_eq!(att_robust_f64_init(&mut *f, s.as_ptr()), ATT_OK);
    }
    f
}

fn robust32() -> Box<AttRobustF32> {
    let mut s = MaybeUninit::<AttRobustSettingsF32>::uninit();
    let mut f = Box::new(AttRobustF32 {
        opaque: [0; ATT_ROBUST_F32_SIZE / 8],
    });
    unsafe {
        assert_eq!(att_robust_f32_default_settings(s.as_mut_ptr()), ATT_OK);
        assert_eq!(att_robust_f32_init(&mut *f, s.as_ptr()), ATT_OK);
    }
    f
}

fn aiding64() -> Box<AttAidingF64> {
    let mut a = Box::new(AttAidingF64 {
        opaque: [0; ATT_AIDING_F64_SIZE / 8],
    });
    assert_eq!(unsafe { att_aiding_f64_init(&mut *a, 0.0) }, ATT_OK);
    a
}

fn aiding32() -> Box<AttAidingF32> {
    let mut a = Box::new(AttAidingF32 {
        opaque: [0; ATT_AIDING_F32_SIZE / 8],
    });
    assert_eq!(unsafe { att_aiding_f32_init(&mut *a, 0.0) }, ATT_OK);
    a
}

/// Issue 26's turn: 120 s at 100 Hz, 30 s straight, 60 s in a 22° coordinated turn, 30 s
/// straight; GNSS at 10 Hz, 0.1 s late (the preset's sensors).
fn turn() -> Vec<FlightSample> {
    simulate_flight(&FlightConfig::fixed_wing_turn())
}

/// `dt` of sample `k` (the first: the interval to the second), plus a few rows a real log has:
/// an invalid step, a missing accelerometer sample, a NaN magnetometer.
/// One input row: `dt`, gyro, accelerometer and magnetometer (`None`: no sample).
type Row = (f64, [f64; 3], Option<[f64; 3]>, Option<[f64; 3]>);

fn inputs(s: &[FlightSample]) -> Vec<Row> {
    (0..s.len())
        .map(|k| {
            let dt = match k {
                0 => s[1].t_s - s[0].t_s,
                500 => f64::NAN,
                _ => s[k].t_s - s[k - 1].t_s,
            };
            let acc = (k % 97 != 0).then(|| s[k].acc_m_s2.into());
            let mag = match k % 131 {
                0 => Some([f64::NAN; 3]),
                _ => (k % 4 == 0).then(|| s[k].mag_ut.into()),
            };
            (dt, s[k].gyr_rad_s.into(), acc, mag)
        })
        .collect()
}

fn ptr<T>(v: &Option<[T; 3]>) -> *const T {
    v.as_ref().map_or(std::ptr::null(), |a| a.as_ptr())
}

fn q64(f: &AttRobustF64) -> [u64; 4] {
    let mut q = [0.0; 4];
    assert_eq!(
        unsafe { att_robust_f64_get_quaternion(f, q.as_mut_ptr()) },
        ATT_OK
    );
    q.map(f64::to_bits)
}

fn q32(f: &AttRobustF32) -> [u32; 4] {
    let mut q = [0.0f32; 4];
    assert_eq!(
        unsafe { att_robust_f32_get_quaternion(f, q.as_mut_ptr()) },
        ATT_OK
    );
    q.map(f32::to_bits)
}

#[test]
fn without_a_push_the_aided_update_is_the_update_bit_for_bit() {
    let rows = inputs(&turn()[..3000]);
    let (mut a, mut b, mut aid) = (robust64(), robust64(), aiding64());
    let (mut a32, mut b32, mut aid32) = (robust32(), robust32(), aiding32());
    for (k, (dt, g, acc, mag)) in rows.iter().enumerate() {
        let mut st_aid = -1;
        let (s1, s2) = unsafe {
            (
                att_robust_f64_update(&mut *a, g.as_ptr(), ptr(acc), ptr(mag), *dt),
                att_robust_f64_update_aided(
                    &mut *b,
                    &mut *aid,
                    g.as_ptr(),
                    ptr(acc),
                    ptr(mag),
                    *dt,
                    &mut st_aid,
                ),
            )
        };
        assert_eq!((s1, q64(&a)), (s2, q64(&b)), "f64 row {k}");
        assert_eq!(st_aid, 0, "no aiding without a push");
        let f = |v: &Option<[f64; 3]>| v.map(|x| x.map(|c| c as f32));
        let (g32, acc32, mag32) = (g.map(|c| c as f32), f(acc), f(mag));
        let (s1, s2) = unsafe {
            (
                att_robust_f32_update(
                    &mut *a32,
                    g32.as_ptr(),
                    ptr(&acc32),
                    ptr(&mag32),
                    *dt as f32,
                ),
                att_robust_f32_update_aided(
                    &mut *b32,
                    &mut *aid32,
                    g32.as_ptr(),
                    ptr(&acc32),
                    ptr(&mag32),
                    *dt as f32,
                    std::ptr::null_mut(),
                ),
            )
        };
        assert_eq!((s1, q32(&a32)), (s2, q32(&b32)), "f32 row {k}");
    }
}

/// The C run of the turn with GNSS pushed as it arrives (age = the latency plus the time since
/// the last IMU sample), and the core's `Aiding::update_robust` on the same times: bit for bit.
/// Returns the C run's worst inclination error in the turn, rad.
fn aided_turn_c_equals_core(s: &[FlightSample], push: bool) -> f64 {
    let rows = inputs(s);
    let (mut f, mut aid) = (robust64(), aiding64());
    let mut core = Robust::new(RobustParams::<f64>::default()).unwrap();
    let mut stage = Aiding::new(AidingParams::<f64>::default()).unwrap();
    let mut clock = 0.0f64; // the C object's clock, reproduced
    let mut fixes: Vec<_> = s.iter().filter_map(|x| x.gnss).collect();
    fixes.reverse(); // a stack, the earliest arrival on top
    let mut worst: f64 = 0.0;
    for (k, (dt, g, acc, mag)) in rows.iter().enumerate() {
        let mut aid_st = 0;
        let st = unsafe {
            att_robust_f64_update_aided(
                &mut *f,
                &mut *aid,
                g.as_ptr(),
                ptr(acc),
                ptr(mag),
                *dt,
                &mut aid_st,
            )
        };
        let sample = ImuSample {
            dt_s: *dt,
            gyr_rad_s: Vec3::from(*g),
            acc_m_s2: acc.map(Vec3::from),
            mag: mag.map(Vec3::from),
        };
        let t = clock + dt;
        let (cs, ca) = stage.update_robust(&mut core, t, &sample);
        if !cs.contains(attitude::filter::Status::DT_INVALID) {
            clock = t;
        }
        assert_eq!((st, aid_st), (i32::from(cs.0), i32::from(ca.0)), "row {k}");
        assert_eq!(
            q64(&f),
            quat_to_wxyz(&core.attitude()).map(f64::to_bits),
            "row {k}"
        );
        // The fixes that arrived by this sample, pushed with their age at this sample.
        while push
            && fixes
                .last()
                .is_some_and(|g| g.t_arrival_s <= s[k].t_s + 1e-9)
        {
            let g = fixes.pop().unwrap();
            let age = s[k].t_s - g.t_valid_s;
            let v: [f64; 3] = g.vel_enu_m_s.into();
            let rc =
                unsafe { att_aiding_f64_push_gnss(&mut *aid, age, v.as_ptr(), g.vel_sigma_m_s) };
            assert_eq!(rc, ATT_OK);
            stage.push_gnss(clock - age, &g.vel_enu_m_s, g.vel_sigma_m_s);
        }
        // The inclination error at the end of the turn's roll-in onwards (32–88 s).
        if (40.0..88.0).contains(&s[k].t_s) {
            let q = quat_from_wxyz(q64(&f).map(f64::from_bits));
            let z = Vec3::z();
            let up_est = q.inverse_transform_vector(&z);
            let up_true = s[k].q_nav_body_true.inverse_transform_vector(&z);
            worst = worst.max(up_est.angle(&up_true));
        }
    }
    worst
}

#[test]
fn with_gnss_pushes_c_is_the_core_and_the_turn_stays_level() {
    let s = turn();
    let with = aided_turn_c_equals_core(&s, true);
    let without = aided_turn_c_equals_core(&s, false);
    println!(
        "inclination error in the turn, worst: {:.2}° without GNSS, {:.2}° with",
        without.to_degrees(),
        with.to_degrees()
    );
    assert!(
        without.to_degrees() > 10.0,
        "the turn pulls the unaided filter off"
    );
    assert!(with.to_degrees() < 2.0 && with < without / 5.0);
}

#[test]
fn bad_arguments_are_error_codes() {
    let mut aid = aiding64();
    let mut f = robust64();
    let v = [1.0, 2.0, 0.0];
    let g = [0.0, 0.0, 0.0];
    unsafe {
        assert_eq!(
            att_aiding_f64_push_gnss(&mut *aid, -0.1, v.as_ptr(), 0.1),
            ATT_ERR_VALUE
        );
        assert_eq!(
            att_aiding_f64_push_gnss(&mut *aid, f64::NAN, v.as_ptr(), 0.1),
            ATT_ERR_VALUE
        );
        assert_eq!(
            att_aiding_f64_push_gnss(&mut *aid, 0.1, std::ptr::null(), 0.1),
            ATT_ERR_NULL
        );
        assert_eq!(
            att_aiding_f64_push_gnss(std::ptr::null_mut(), 0.1, v.as_ptr(), 0.1),
            ATT_ERR_NULL
        );
        assert_eq!(
            att_aiding_f64_push_airspeed(&mut *aid, 0.0, -1.0),
            ATT_ERR_VALUE
        );
        assert_eq!(
            att_aiding_f64_push_airspeed(&mut *aid, 0.0, f64::INFINITY),
            ATT_ERR_VALUE
        );
        assert_eq!(att_aiding_f64_init(&mut *aid, f64::NAN), ATT_ERR_PARAM);
        // An object never initialized, and a robust object passed as the aiding.
        let mut raw = Box::new(AttAidingF64 {
            opaque: [0; ATT_AIDING_F64_SIZE / 8],
        });
        assert_eq!(
            att_aiding_f64_push_airspeed(&mut *raw, 0.0, 20.0),
            ATT_ERR_NOT_INITIALIZED
        );
        assert_eq!(att_aiding_f64_reset(&mut *raw), ATT_ERR_NOT_INITIALIZED);
        let wrong = (&mut *f as *mut AttRobustF64).cast::<AttAidingF64>();
        assert_eq!(att_aiding_f64_reset(wrong), ATT_ERR_NOT_INITIALIZED);
        let rc = att_robust_f64_update_aided(
            &mut *f,
            &mut *raw,
            g.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0.01,
            std::ptr::null_mut(),
        );
        assert_eq!(rc, ATT_ERR_NOT_INITIALIZED);
        let rc = att_robust_f64_update_aided(
            &mut *f,
            &mut *aid,
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0.01,
            std::ptr::null_mut(),
        );
        assert_eq!(rc, ATT_ERR_NULL);
        // A non-finite velocity is accepted and flagged by the next update (once the stage has
        // inputs: before any valid push the update is the filter's own).
        assert_eq!(att_aiding_f64_init(&mut *aid, 0.0), ATT_OK);
        let acc = [0.0, 0.0, 9.81];
        let mut st = 0;
        let step = |f: &mut AttRobustF64, aid: &mut AttAidingF64, st: &mut i32| {
            att_robust_f64_update_aided(
                f,
                aid,
                g.as_ptr(),
                acc.as_ptr(),
                std::ptr::null(),
                0.01,
                st,
            )
        };
        for _ in 0..10 {
            step(&mut f, &mut aid, &mut st);
        }
        assert_eq!(
            att_aiding_f64_push_gnss(&mut *aid, 0.0, v.as_ptr(), 0.1),
            ATT_OK
        );
        step(&mut f, &mut aid, &mut st);
        let nan = [f64::NAN; 3];
        assert_eq!(
            att_aiding_f64_push_gnss(&mut *aid, 0.0, nan.as_ptr(), 0.1),
            ATT_OK
        );
        let rc = step(&mut f, &mut aid, &mut st);
        assert!(rc >= 0 && st & ATT_AID_GNSS_INVALID != 0, "{rc} {st}");
    }
}

//! The C functions called from Rust: the robust filter's 1σ (`att_robust_*_get_sigma`) equals the
//! core's bit for bit after every sample; the settings `recovery_time_s` and `acc_gate` change
//! the filter exactly as the core's parameters do; a saved state of another format version is
//! refused.

use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{CommonParams, ImuSample, OrientationFilter, SensorLimits};
use attitude::rotation::quat_to_wxyz;
use attitude::Vec3;
use attitude_c::*;

fn robust_f64(s: &AttRobustSettingsF64) -> Box<AttRobustF64> {
    let mut f = Box::new(AttRobustF64 {
        opaque: [0; ATT_ROBUST_F64_SIZE / 8],
    });
    assert_eq!(unsafe { att_robust_f64_init(&mut *f, s) }, ATT_OK);
    f
}

fn robust_defaults() -> AttRobustSettingsF64 {
    let mut s = unsafe { core::mem::zeroed::<AttRobustSettingsF64>() };
    assert_eq!(unsafe { att_robust_f64_default_settings(&mut s) }, ATT_OK);
    s
}

/// A level sensor, still for 20 s, then 4 s of a sustained 3 m/s² acceleration along body x that
/// the gyro does not see (a vehicle speeding up), then still again; magnetometer at every sample
/// when `mag`, with a slow rotation about the vertical from 30 s on.
fn samples(mag: bool) -> Vec<ImuSample<f64>> {
    (0..6000)
        .map(|k| {
            let t = k as f64 * 0.01;
            let push = if (20.0..24.0).contains(&t) { 3.0 } else { 0.0 };
            let wz = if t >= 30.0 { 0.3 } else { 0.0 };
            let yaw = if t >= 30.0 { 0.3 * (t - 30.0) } else { 0.0 };
            // The field (0, 20, -40) in nav, seen from a body yawed by `yaw`.
            let m = Vec3::new(20.0 * yaw.sin(), 20.0 * yaw.cos(), -40.0);
            ImuSample {
                dt_s: 0.01,
                gyr_rad_s: Vec3::new(0.001, -0.002, wz + 0.001),
                acc_m_s2: Some(Vec3::new(push, 0.0, 9.81)),
                mag: mag.then_some(m),
            }
        })
        .collect()
}

unsafe fn update_c(f: &mut AttRobustF64, s: &ImuSample<f64>) -> i32 {
    let g: [f64; 3] = s.gyr_rad_s.into();
    let a: Option<[f64; 3]> = s.acc_m_s2.map(Into::into);
    let m: Option<[f64; 3]> = s.mag.map(Into::into);
    att_robust_f64_update(
        f,
        g.as_ptr(),
        a.as_ref().map_or(core::ptr::null(), |a| a.as_ptr()),
        m.as_ref().map_or(core::ptr::null(), |m| m.as_ptr()),
        s.dt_s,
    )
}

#[test]
fn sigma_equals_the_core_bit_for_bit_and_grows_in_6d() {
    for mag in [true, false] {
        let mut c = robust_f64(&robust_defaults());
        let mut core = Robust::<f64>::new(RobustParams::default()).unwrap();
        let mut heading_6d = vec![];
        for s in samples(mag) {
            let st_c = unsafe { update_c(&mut c, &s) };
            let st = core.update(&s);
            assert_eq!(st_c, i32::from(st.0));
            let (mut tilt, mut heading) = (f64::NAN, f64::NAN);
            assert_eq!(
                unsafe { att_robust_f64_get_sigma(&*c, &mut tilt, &mut heading) },
                ATT_OK
            );
            let (t_core, h_core) = core.sigma_tilt_heading_rad();
            assert_eq!(tilt.to_bits(), t_core.to_bits());
            assert_eq!(heading.to_bits(), h_core.to_bits());
            heading_6d.push(heading);
        }
        if !mag {
            // Without a magnetometer nothing corrects the heading: its σ never falls, and it
            // is larger at the end than after the first second.
            assert!(heading_6d.windows(2).all(|w| w[1] >= w[0]));
            assert!(heading_6d[5999] > heading_6d[99]);
        }
    }
    // f32: the same through the float object.
    let mut s32 = unsafe { core::mem::zeroed::<AttRobustSettingsF32>() };
    assert_eq!(unsafe { att_robust_f32_default_settings(&mut s32) }, ATT_OK);
    let mut c = Box::new(AttRobustF32 {
        opaque: [0; ATT_ROBUST_F32_SIZE / 8],
    });
    assert_eq!(unsafe { att_robust_f32_init(&mut *c, &s32) }, ATT_OK);
    let mut core = Robust::<f32>::new(RobustParams::default()).unwrap();
    for s in samples(true) {
        let v = |x: Vec3<f64>| Vec3::new(x.x as f32, x.y as f32, x.z as f32);
        let s32 = ImuSample {
            dt_s: s.dt_s as f32,
            gyr_rad_s: v(s.gyr_rad_s),
            acc_m_s2: s.acc_m_s2.map(v),
            mag: s.mag.map(v),
        };
        let (g, a, m): ([f32; 3], [f32; 3], [f32; 3]) = (
            s32.gyr_rad_s.into(),
            s32.acc_m_s2.unwrap().into(),
            s32.mag.unwrap().into(),
        );
        unsafe { att_robust_f32_update(&mut *c, g.as_ptr(), a.as_ptr(), m.as_ptr(), 0.01) };
        core.update(&s32);
        let (mut tilt, mut heading) = (f32::NAN, f32::NAN);
        assert_eq!(
            unsafe { att_robust_f32_get_sigma(&*c, &mut tilt, &mut heading) },
            ATT_OK
        );
        let (t_core, h_core) = core.sigma_tilt_heading_rad();
        assert_eq!(
            (tilt.to_bits(), heading.to_bits()),
            (t_core.to_bits(), h_core.to_bits())
        );
    }
}

#[test]
fn acc_gate_setting_is_the_core_parameter() {
    let run_c = |gate: bool| {
        let mut s = robust_defaults();
        s.acc_gate = gate;
        let mut f = robust_f64(&s);
        samples(false)
            .iter()
            .map(|x| {
                let st = unsafe { update_c(&mut f, x) };
                let mut q = [0.0; 4];
                assert_eq!(
                    unsafe { att_robust_f64_get_quaternion(&*f, q.as_mut_ptr()) },
                    ATT_OK
                );
                (st, q.map(f64::to_bits))
            })
            .collect::<Vec<_>>()
    };
    let run_core = |gate: bool| {
        let mut f = Robust::<f64>::new(RobustParams {
            acc_gate: gate,
            ..Default::default()
        })
        .unwrap();
        samples(false)
            .iter()
            .map(|x| {
                let st = f.update(x);
                (
                    i32::from(st.0),
                    quat_to_wxyz(&f.attitude()).map(f64::to_bits),
                )
            })
            .collect::<Vec<_>>()
    };
    let gated = run_c(true);
    assert_eq!(gated, run_core(true));
    assert_eq!(run_c(false), run_core(false));
    // The 4 s push is long enough for the gate to act: the two runs must differ.
    assert_ne!(gated, run_core(false));
}

#[test]
fn recovery_time_setting_is_the_core_parameter() {
    // Mahony with a 1 rad/s gyro full scale; one saturated sample starts a recovery.
    let run_c = |recovery_time_s: f64| {
        let mut s = unsafe { core::mem::zeroed::<AttMahonySettingsF64>() };
        assert_eq!(unsafe { att_mahony_f64_default_settings(&mut s) }, ATT_OK);
        s.common.recovery_time_s = recovery_time_s;
        s.common.limits.gyr_full_scale_rad_s = 1.0;
        let mut f = Box::new(AttMahonyF64 { opaque: [0; 44] });
        assert_eq!(unsafe { att_mahony_f64_init(&mut *f, &s) }, ATT_OK);
        (0..500)
            .map(|k| {
                let g = [if k == 100 { 5.0 } else { 0.0 }, 0.0, 0.0];
                let a = [0.0, 0.0, 9.81];
                unsafe {
                    att_mahony_f64_update(&mut *f, g.as_ptr(), a.as_ptr(), core::ptr::null(), 0.01)
                }
            })
            .collect::<Vec<_>>()
    };
    let run_core = |recovery_time_s: f64| {
        let mut f = Mahony::<f64>::new(MahonyParams {
            common: CommonParams {
                recovery_time_s,
                limits: SensorLimits {
                    gyr_full_scale_rad_s: Some(1.0),
                    ..Default::default()
                },
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap();
        (0..500)
            .map(|k| {
                let g = Vec3::new(if k == 100 { 5.0 } else { 0.0 }, 0.0, 0.0);
                let st = f.update(&ImuSample {
                    dt_s: 0.01,
                    gyr_rad_s: g,
                    acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)),
                    mag: None,
                });
                i32::from(st.0)
            })
            .collect::<Vec<_>>()
    };
    let recovering = |v: &[i32]| v.iter().filter(|s| *s & ATT_STATUS_RECOVERING != 0).count();
    let short = run_c(0.1);
    assert_eq!(short, run_core(0.1));
    let default = run_c(CommonParams::<f64>::default().recovery_time_s);
    assert_eq!(
        default,
        run_core(CommonParams::<f64>::default().recovery_time_s)
    );
    assert!(recovering(&short) > 0 && recovering(&short) < recovering(&default));
    // Refused like any other out-of-range setting.
    let mut s = unsafe { core::mem::zeroed::<AttMahonySettingsF64>() };
    unsafe { att_mahony_f64_default_settings(&mut s) };
    s.common.recovery_time_s = -0.5;
    let mut f = Box::new(AttMahonyF64 { opaque: [0; 44] });
    assert_eq!(unsafe { att_mahony_f64_init(&mut *f, &s) }, ATT_ERR_PARAM);
}

#[test]
fn a_state_of_another_format_version_is_refused() {
    let mut f = robust_f64(&robust_defaults());
    for s in samples(true).iter().take(300) {
        unsafe { update_c(&mut f, s) };
    }
    let mut buf = vec![0u8; ATT_ROBUST_F64_STATE_SIZE];
    let mut n = 0usize;
    assert_eq!(
        unsafe { att_robust_f64_save_state(&*f, buf.as_mut_ptr(), buf.len(), &mut n) },
        ATT_OK
    );
    assert_eq!(u16::from_le_bytes([buf[4], buf[5]]), ATT_STATE_VERSION);
    let mut g = robust_f64(&robust_defaults());
    let before = g.opaque;
    for v in [ATT_STATE_VERSION - 1, ATT_STATE_VERSION + 1, 0, u16::MAX] {
        let mut other = buf.clone();
        other[4..6].copy_from_slice(&v.to_le_bytes());
        assert_eq!(
            unsafe { att_robust_f64_restore_state(&mut *g, other.as_ptr(), n) },
            ATT_ERR_STATE,
            "version {v}"
        );
        assert!(
            g.opaque == before,
            "a refused state left the object unchanged"
        );
    }
    assert_eq!(
        unsafe { att_robust_f64_restore_state(&mut *g, buf.as_ptr(), n) },
        ATT_OK
    );
}

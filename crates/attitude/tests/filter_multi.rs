//! `MahonyBank` equals `N` scalar `Mahony` filters bit for bit (attitude, bias, time, flags and
//! every status), for f32 and f64, 6D and 9D, several parameter sets, on the fault-laden input
//! (each lane a different stretch of it, so lanes differ in phase, faults and initialization).

use attitude::filter::multi::{BankSamples, MahonyBank};
use attitude::filter::CommonParams;
use attitude::filter::{ImuSample, Mahony, MahonyParams, OrientationFilter, Propagation, Status};
use attitude::{Real, Vec3};

#[path = "support/imu.rs"]
mod imu;

fn lane_inputs<T: Real>(lanes: usize) -> Vec<Vec<ImuSample<T>>> {
    let all = imu::faulty::<T>();
    (0..lanes)
        .map(|i| {
            let mut v: Vec<_> = all.iter().skip(i * 37 % 480).take(1500).copied().collect();
            // Lanes start at different times: a missing accelerometer delays initialization.
            for s in v.iter_mut().take(i * 3) {
                s.acc_m_s2 = None;
            }
            // Sensor limits (2000 °/s, 16 g by default), at a step short enough (0.1 ms) that
            // the clipped rate turns less than 0.01 rad, so the vector kernel itself must see
            // the saturation; then the recovery (2 s) that follows it.
            let k0 = 300 + 50 * i % 1000;
            match i % 3 {
                1 => {
                    for s in &mut v[k0..k0 + 3] {
                        s.dt_s = T::lit(1e-4);
                        s.gyr_rad_s.x = T::lit(40.0);
                    }
                }
                2 => {
                    for s in &mut v[k0..k0 + 4] {
                        s.acc_m_s2 = Some(Vec3::new(T::lit(200.0), T::zero(), T::zero()));
                        s.mag = Some(Vec3::new(T::lit(1e3), T::zero(), T::zero()));
                    }
                }
                _ => {}
            }
            v
        })
        .collect()
}

fn bank_sample<T: Real, const L: usize>(
    lanes: &[Vec<ImuSample<T>>],
    k: usize,
    nine: bool,
) -> (BankSamples<T, L>, Vec<ImuSample<T>>) {
    let nan = T::lit(f64::NAN);
    let mut b = BankSamples {
        dt_s: [T::zero(); L],
        gyr_rad_s: [[T::zero(); L]; 3],
        acc_m_s2: [[T::zero(); L]; 3],
        mag: nine.then_some([[T::zero(); L]; 3]),
    };
    let mut scalar = vec![];
    for (i, lane) in lanes.iter().enumerate() {
        let mut s = lane[k];
        // The bank takes NaN for a missing sample; the scalar filter gets the same NaN.
        let acc = s.acc_m_s2.unwrap_or(Vec3::new(nan, nan, nan));
        let mag = s.mag.unwrap_or(Vec3::new(nan, nan, nan));
        s.acc_m_s2 = Some(acc);
        s.mag = nine.then_some(mag);
        b.dt_s[i] = s.dt_s;
        for ax in 0..3 {
            b.gyr_rad_s[ax][i] = s.gyr_rad_s[ax];
            b.acc_m_s2[ax][i] = acc[ax];
            if let Some(m) = b.mag.as_mut() {
                m[ax][i] = mag[ax];
            }
        }
        scalar.push(s);
    }
    (b, scalar)
}

fn same<T: Real, const L: usize>(p: MahonyParams<T>, nine: bool) {
    let lanes = lane_inputs::<T>(L);
    let mut bank = MahonyBank::<T, L>::new(p).unwrap();
    let mut filters: Vec<Mahony<T>> = (0..L).map(|_| Mahony::new(p).unwrap()).collect();
    let mut st = [Status::empty(); L];
    let bits = |x: T| x.to_f64().to_bits();
    for k in 0..lanes[0].len() {
        let (b, scalar) = bank_sample(&lanes, k, nine);
        bank.update(&b, &mut st);
        for (i, (f, s)) in filters.iter_mut().zip(&scalar).enumerate() {
            let want = f.update(s);
            assert_eq!(st[i], want, "status, lane {i}, sample {k}: {s:?}");
            let (x, y) = (bank.state(i).unwrap(), f.state());
            assert_eq!(
                x.core.q_nav_body.coords.map(bits),
                y.core.q_nav_body.coords.map(bits),
                "attitude, lane {i}, sample {k}"
            );
            assert_eq!(
                x.gyr_bias_rad_s.map(bits),
                y.gyr_bias_rad_s.map(bits),
                "bias, lane {i}, sample {k}"
            );
            assert_eq!(
                bits(x.core.time_since_init_s),
                bits(y.core.time_since_init_s)
            );
            assert_eq!(bits(x.core.recovery_s), bits(y.core.recovery_s));
            assert_eq!(
                x.core.last_gyr_rad_s.map(bits),
                y.core.last_gyr_rad_s.map(bits),
                "last valid rate, lane {i}, sample {k}"
            );
            assert_eq!(x.core.initialized, y.core.initialized);
            assert_eq!(x.core.heading_initialized, y.core.heading_initialized);
        }
    }
}

fn params<T: Real>() -> Vec<MahonyParams<T>> {
    vec![
        MahonyParams::default(),
        MahonyParams {
            ki: T::lit(5.0),
            mag_weight: T::lit(0.5),
            common: CommonParams {
                init_period_s: T::lit(0.5),
                acc_rejection_m_s2: None,
                declination_rad: T::lit(0.2),
                ..Default::default()
            },
            ..Default::default()
        },
        MahonyParams {
            common: CommonParams {
                propagation: Propagation::Rk2,
                ..Default::default()
            },
            ..Default::default()
        },
        MahonyParams {
            kp: T::zero(),
            common: CommonParams {
                use_mag: false,
                ..Default::default()
            },
            ..Default::default()
        },
    ]
}

#[test]
fn bank_equals_scalar_filters_f32() {
    for p in params::<f32>() {
        same::<f32, 8>(p, false);
        same::<f32, 8>(p, true);
    }
    // A width that is not a multiple of any SIMD width, and a wide bank.
    same::<f32, 13>(MahonyParams::default(), true);
    same::<f32, 64>(MahonyParams::default(), false);
}

#[test]
fn bank_equals_scalar_filters_f64() {
    for p in params::<f64>() {
        same::<f64, 8>(p, false);
        same::<f64, 8>(p, true);
    }
    same::<f64, 13>(MahonyParams::default(), false);
}

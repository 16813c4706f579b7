//! A seeded IMU input with every kind of fault, shared by the filter tests.

use attitude::filter::ImuSample;
use attitude::rotation::up_in_body;
use attitude::sim::{Coning, Motion};
use attitude::{Real, Vec3};

/// Samples in [`faulty`].
pub const N: usize = 2000;

/// Coning at 200 Hz with noise, bias and injected faults (NaN, missing, zero, rejected, bad dt,
/// and a fast-rotation stretch that takes the exp map's sin/cos branch).
pub fn faulty<T: Real>() -> Vec<ImuSample<T>> {
    let m = Coning {
        half_angle_rad: 25f64.to_radians(),
        freq_hz: 0.7,
    };
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let c = |v: Vec3<f64>| v.map(T::lit);
    (0..N)
        .map(|k| {
            let dt = 0.005;
            let t = k as f64 * dt;
            let q = m.attitude(t);
            let mut gyr = m.rate_body(t) + Vec3::new(0.02, -0.01, 0.015);
            gyr += Vec3::new(rnd(), rnd(), rnd()) * 0.02;
            if (1200..1240).contains(&k) {
                gyr += Vec3::new(0.0, 0.0, 25.0); // θ > 1e-2 per sample
            }
            let acc = up_in_body(&q) * 9.81 + Vec3::new(rnd(), rnd(), rnd()) * 0.2;
            let mag = q.inverse_transform_vector(&mag_nav) + Vec3::new(rnd(), rnd(), rnd());
            let mut s = ImuSample {
                dt_s: T::lit(dt),
                gyr_rad_s: c(gyr),
                acc_m_s2: Some(c(acc)),
                mag: Some(c(mag)),
            };
            if k % 97 == 5 {
                s.gyr_rad_s.y = T::lit(f64::NAN);
            }
            if k % 131 == 7 {
                s.acc_m_s2 = None;
            }
            if k % 151 == 9 {
                s.acc_m_s2 = Some(Vec3::zeros());
            }
            if k % 173 == 11 {
                s.acc_m_s2 = Some(c(acc * 3.0));
            }
            if k % 211 == 13 {
                s.mag = Some(Vec3::new(T::lit(f64::NAN), T::one(), T::one()));
            }
            if k % 223 == 17 {
                s.mag = Some(Vec3::zeros());
            }
            if k % 89 == 3 {
                s.dt_s = T::zero();
            }
            if k % 307 == 19 {
                s.dt_s = T::lit(2.0);
            }
            s
        })
        .collect()
}

/// [`faulty`] with extremes inserted at sample 100: an infinite rate with a 1e30 accelerometer,
/// ±1e30 rates with a 1e-30 accelerometer, an infinite accelerometer, and 1e3 rad/s with no
/// accelerometer (each also as the magnetometer); preceded by [`REST`] samples at rest (the
/// start attitude, the gyro bias only), long enough for rest detection.
#[allow(dead_code)]
pub fn faulty_extreme<T: Real>() -> Vec<ImuSample<T>> {
    let mut v = faulty::<T>();
    let first = v[0];
    let q0 = Coning {
        half_angle_rad: 25f64.to_radians(),
        freq_hz: 0.7,
    }
    .attitude(0.0);
    let rest = ImuSample {
        gyr_rad_s: Vec3::new(0.02, -0.01, 0.015).map(T::lit),
        acc_m_s2: Some((up_in_body(&q0) * 9.81).map(T::lit)),
        mag: Some(
            q0.inverse_transform_vector(&Vec3::new(0.0, 20.0, -40.0))
                .map(T::lit),
        ),
        ..first
    };
    let big = T::lit(1e30);
    let inf = T::lit(f64::INFINITY);
    let tiny = T::lit(1e-30);
    let extremes = [
        (
            Vec3::new(inf, T::zero(), T::zero()),
            Some(Vec3::new(big, big, big)),
        ),
        (Vec3::new(big, -big, big), Some(Vec3::new(tiny, tiny, tiny))),
        (Vec3::zeros(), Some(Vec3::new(T::zero(), T::zero(), inf))),
        (Vec3::new(T::lit(1e3), T::zero(), T::zero()), None),
    ];
    for (k, (g, a)) in extremes.into_iter().enumerate() {
        let mut s = v[100 + k];
        s.gyr_rad_s = g;
        s.acc_m_s2 = a;
        s.mag = a;
        v.insert(100 + k, s);
    }
    let mut out = vec![rest; REST];
    out.extend(v);
    out
}

/// Samples at rest before [`faulty_extreme`]'s faulty part (2.5 s).
#[allow(dead_code)]
pub const REST: usize = 500;

//! Shared pieces of the peer comparisons: seeded benchmark inputs in every peer's units.
//!
//! The inputs are those of `crates/attitude/benches/filters.rs`: a 20° coning motion at 0.5 Hz
//! sampled at 200 Hz, with white noise (gyro ±0.01 rad/s, acc ±0.1 m/s², mag ±0.5 µT, uniform)
//! and a constant gyro bias, from a fixed xorshift64* seed. Every vector is finite and
//! non-zero, so the peers whose update returns an error on a zero-norm input never take that
//! path.

use attitude::filter::ImuSample;
use attitude::rotation::up_in_body;
use attitude::sim::{rng::SplitMix64, Coning, Motion};
use attitude::{Real, Vec3};

/// Samples per benchmark iteration.
pub const N: usize = 4096;

/// Sample period of the inputs, s.
pub const DT_S: f64 = 1.0 / 200.0;

/// One sample in plain arrays (SI units, body frame, ENU): gyro rad/s, acc m/s², mag µT.
#[derive(Clone, Copy, Debug)]
pub struct Raw {
    /// Angular rate, rad/s.
    pub gyr: [f64; 3],
    /// Specific force, m/s².
    pub acc: [f64; 3],
    /// Magnetic field, µT.
    pub mag: [f64; 3],
}

/// The `N` seeded samples (same seed and motion as the core's `filters` bench).
pub fn raw() -> Vec<Raw> {
    let m = Coning {
        half_angle_rad: 20f64.to_radians(),
        freq_hz: 0.5,
    };
    let mut rng = SplitMix64::new(0x9E37_79B9_7F4A_7C15);
    let bias = Vec3::new(0.01, -0.02, 0.005);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let a = |v: Vec3<f64>| [v.x, v.y, v.z];
    (0..N)
        .map(|k| {
            let t = k as f64 * DT_S;
            let q = m.attitude(t);
            let gyr = m.rate_body(t) + bias + rng.uniform3(0.01);
            let acc = up_in_body(&q) * 9.81 + rng.uniform3(0.1);
            let mag = q.inverse_transform_vector(&mag_nav) + rng.uniform3(0.5);
            Raw {
                gyr: a(gyr),
                acc: a(acc),
                mag: a(mag),
            }
        })
        .collect()
}

/// The samples as attitude's [`ImuSample`]s (with the magnetometer when `nine_d`).
pub fn samples<T: Real>(raw: &[Raw], nine_d: bool) -> Vec<ImuSample<T>> {
    let c = |v: [f64; 3]| Vec3::new(T::lit(v[0]), T::lit(v[1]), T::lit(v[2]));
    raw.iter()
        .map(|r| ImuSample {
            dt_s: T::lit(DT_S),
            gyr_rad_s: c(r.gyr),
            acc_m_s2: Some(c(r.acc)),
            mag: nine_d.then(|| c(r.mag)),
        })
        .collect()
}

/// Our Mahony in the tutorial's configuration at the inputs' rate: first-order Runge-Kutta
/// ([`Propagation::Rk1`](attitude::filter::common::Propagation)) and the tutorial's gains
/// ([`MahonyParams::from_tutorial`](attitude::filter::mahony::MahonyParams::from_tutorial):
/// `Kp = 2 s⁻¹`, `Ki = 0.001 · 200 = 0.2 s⁻²`), the configuration the `ahrs` crate's Mahony
/// implements; everything else default.
pub fn mahony_tutorial<T: Real>() -> attitude::filter::mahony::MahonyParams<T> {
    let mut p = attitude::filter::mahony::MahonyParams::from_tutorial(T::lit(1.0 / DT_S));
    p.common.propagation = attitude::filter::common::Propagation::Rk1;
    p
}

/// Our Madgwick in the same configuration: first-order Runge-Kutta, `β = 0.1 rad/s` (the
/// default, the `ahrs` crate's Madgwick gain here); everything else default.
pub fn madgwick_tutorial<T: Real>() -> attitude::filter::madgwick::MadgwickParams<T> {
    let mut p = attitude::filter::madgwick::MadgwickParams::default();
    p.common.propagation = attitude::filter::common::Propagation::Rk1;
    p
}

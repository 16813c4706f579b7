//! Shared proptest strategies and helpers for the integration tests.
#![allow(dead_code)]

use attitude::rotation::EulerZyx;
use attitude::{Quat, Vec3};
use nalgebra::Quaternion;
use proptest::prelude::*;

/// A unit quaternion, uniform enough over SO(3) (normalized 4-vector of norm ≥ 0.1, either sign).
pub fn quat() -> impl Strategy<Value = Quat<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("norm", |a| a.iter().map(|x| x * x).sum::<f64>() > 0.01)
        .prop_map(|a| Quat::new_normalize(Quaternion::new(a[0], a[1], a[2], a[3])))
}

/// A vector with components in `[-r, r]`.
pub fn vec3(r: f64) -> impl Strategy<Value = Vec3<f64>> {
    prop::array::uniform3(-r..r).prop_map(|a| Vec3::new(a[0], a[1], a[2]))
}

/// A rotation vector of norm below `π − 1e-3` (so `log(exp(φ)) = φ`).
pub fn rotvec() -> impl Strategy<Value = Vec3<f64>> {
    vec3(std::f64::consts::PI).prop_map(|v| {
        let lim = std::f64::consts::PI - 1e-3;
        if v.norm() > lim {
            v * (lim / v.norm())
        } else {
            v
        }
    })
}

/// ZYX Euler angles inside their ranges, with `|pitch| ≤ max_pitch`.
pub fn euler(max_pitch: f64) -> impl Strategy<Value = EulerZyx<f64>> {
    let pi = std::f64::consts::PI;
    (-pi + 1e-9..pi, -max_pitch..max_pitch, -pi + 1e-9..pi)
        .prop_map(|(r, p, y)| EulerZyx::new(r, p, y))
}

/// ZYX Euler angles with pitch within `1e-3` rad of ±90° (including exactly ±90°).
pub fn euler_near_lock() -> impl Strategy<Value = EulerZyx<f64>> {
    let pi = std::f64::consts::PI;
    (
        -pi + 1e-9..pi,
        prop_oneof![Just(0.0), 0.0..1e-12, 0.0..1e-6, 0.0..1e-3],
        any::<bool>(),
        -pi + 1e-9..pi,
    )
        .prop_map(|(r, d, up, y)| {
            let p = std::f64::consts::FRAC_PI_2 - d;
            EulerZyx::new(r, if up { p } else { -p }, y)
        })
}

/// The difference of two angles wrapped to (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::sim::Motion;

/// Runs `method` over `motion` from `t = 0` for `steps` intervals of `h` seconds (whole updates
/// only), fed with exact increments (`exact = true`) or with end rates only. Returns the final
/// estimate and the truth at the same time.
pub fn run<M: Motion<f64>>(
    method: Method,
    motion: &M,
    h: f64,
    steps: usize,
    exact: bool,
) -> (Quat<f64>, Quat<f64>) {
    let mut integ = Integrator::new(method, motion.attitude(0.0)).expect("a supported method");
    let n = integ.intervals_per_update();
    let updates = steps / n;
    let mut buf = [GyroInterval::from_rates(h, Vec3::zeros(), Vec3::zeros()); 4];
    for u in 0..updates {
        for (i, b) in buf.iter_mut().enumerate().take(n) {
            let k = (u * n + i) as f64;
            *b = if exact {
                motion.increment_interval(k * h, (k + 1.0) * h)
            } else {
                motion.rate_interval(k * h, (k + 1.0) * h)
            };
        }
        integ.update(&buf[..n]).expect("update");
    }
    let t = (updates * n) as f64 * h;
    (integ.attitude(), motion.attitude(t))
}

/// The body-frame error rotation vector `log(q_true* ⊗ q_est)`.
pub fn body_error(est: &Quat<f64>, truth: &Quat<f64>) -> Vec3<f64> {
    attitude::rotation::rotvec_from_quat(&(truth.inverse() * est))
}

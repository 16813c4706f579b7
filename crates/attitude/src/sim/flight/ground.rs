//! The ground vehicle: a car that follows the road, with cornering, braking and bumps.
//!
//! The car drives along a horizontal track: distance `s(t) = ∫ v dt` with the speed `v(t)` a
//! [`Profile`], heading `ψ(t) = ψ₀ + ∫ ψ̇ dt` with the yaw rate `ψ̇(t)` a profile, so the
//! horizontal velocity is `v (cos ψ, sin ψ)` and the acceleration
//! `v̇ (cos ψ, sin ψ) + v ψ̇ (−sin ψ, cos ψ)`: braking is longitudinal, cornering lateral
//! (`v ψ̇`, which the accelerometer sees, unlike an aircraft's coordinated turn). There is no
//! sideslip: the body x axis points along the track.
//!
//! **The road.** Each side of the road (left and right wheel tracks) has a height profile along
//! the distance, a sum of [`Bump`]s of the C² shape `b(u) = 64 u³ (1 − u)³` (peak 1 at `u = ½`;
//! a long, high bump is a hill). The wheels touch the road at `s ± L/2` (wheelbase `L`) on each
//! side (track width `W`), and the body follows the four contact heights rigidly (no suspension):
//!
//! ```text
//! z = mean of the four heights
//! θ = −atan((h_front − h_rear) / L)       (ZYX pitch, positive nose down)
//! φ =  atan((h_left − h_right) / W)       (ZYX roll, positive left side up)
//! ```
//!
//! with `h_front` the mean of the two front contacts, and so on. Attitude `EulerZyx(φ, θ, ψ)`; the
//! body rate from the Euler rates `φ̇ = φ'(s) v`, `θ̇ = θ'(s) v`, `ψ̇` (the same kinematics as
//! the multirotor's); the vertical velocity `z'(s) v` and acceleration `z''(s) v² + z'(s) v̇`.

use super::multirotor::omega_from_euler;
use super::profile::Profile;
use super::Kinematics;
use crate::rotation::EulerZyx;
use crate::{ParamError, Vec3};
use alloc::vec::Vec;
use nalgebra::ComplexField;

/// Which wheel track a [`Bump`] is under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Across the road (a speed bump, a hill).
    Both,
    /// Under the left wheels only.
    Left,
    /// Under the right wheels only.
    Right,
}

/// A bump (or, with a negative height, a dip) in the road: height `height_m·b((s − s_start_m) /
/// length_m)` over `[s_start_m, s_start_m + length_m]`, `b(u) = 64 u³ (1 − u)³`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    /// Distance along the track where it starts, m.
    pub s_start_m: f64,
    /// Length along the track, m (> 0).
    pub length_m: f64,
    /// Peak height, m (negative: a pothole).
    pub height_m: f64,
    /// Which wheels it is under.
    pub side: Side,
}

impl Bump {
    /// The height and its first two derivatives with respect to the distance at `s_m`.
    fn at(&self, s_m: f64) -> (f64, f64, f64) {
        let u = (s_m - self.s_start_m) / self.length_m;
        if !(u > 0.0 && u < 1.0) {
            return (0.0, 0.0, 0.0);
        }
        let (a, w) = (u, 1.0 - u);
        let b = 64.0 * a * a * a * w * w * w;
        let db = 192.0 * a * a * w * w * (w - a);
        let ddb = 384.0 * a * w * ((w - a) * (w - a) - a * w);
        let l = self.length_m;
        (
            self.height_m * b,
            self.height_m * db / l,
            self.height_m * ddb / (l * l),
        )
    }
}

/// A ground-vehicle trajectory (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Ground {
    /// Speed along the track, m/s (≥ 0: the car does not reverse).
    pub speed_m_s: Profile,
    /// Yaw rate, rad/s (positive: left, counter-clockwise from above).
    pub yaw_rate_rad_s: Profile,
    /// Heading at `t = 0`, rad (ENU yaw: 0 = east, π/2 = north).
    pub initial_heading_rad: f64,
    /// The road's bumps and dips.
    pub bumps: Vec<Bump>,
    /// Wheelbase `L`, m (> 0).
    pub wheelbase_m: f64,
    /// Track width `W`, m (> 0).
    pub track_m: f64,
}

/// The road height of one wheel track and its derivatives with respect to distance.
fn track_height(bumps: &[Bump], left: bool, s_m: f64) -> (f64, f64, f64) {
    let mut h = (0.0, 0.0, 0.0);
    for b in bumps {
        let on = match b.side {
            Side::Both => true,
            Side::Left => left,
            Side::Right => !left,
        };
        if on {
            let (x, dx, ddx) = b.at(s_m);
            h.0 += x;
            h.1 += dx;
            h.2 += ddx;
        }
    }
    h
}

/// `atan(d/k)` and its derivative with respect to the distance (`d' / (k (1 + (d/k)²))`).
fn atan_ratio(d: (f64, f64, f64), k: f64) -> (f64, f64) {
    let r = d.0 / k;
    (ComplexField::atan(r), d.1 / (k * (1.0 + r * r)))
}

impl Ground {
    /// The road under the car at distance `s_m`: `(z, z', z'')`, `(θ, θ')`, `(φ, φ')` (primes:
    /// derivatives with respect to the distance).
    #[allow(clippy::type_complexity)]
    fn road(&self, s_m: f64) -> ((f64, f64, f64), (f64, f64), (f64, f64)) {
        let half = 0.5 * self.wheelbase_m;
        let fl = track_height(&self.bumps, true, s_m + half);
        let rl = track_height(&self.bumps, true, s_m - half);
        let fr = track_height(&self.bumps, false, s_m + half);
        let rr = track_height(&self.bumps, false, s_m - half);
        let comb = |a: (f64, f64, f64),
                    b: (f64, f64, f64),
                    c: (f64, f64, f64),
                    d: (f64, f64, f64),
                    wa: f64,
                    wb: f64| {
            (
                wa * (a.0 + b.0) + wb * (c.0 + d.0),
                wa * (a.1 + b.1) + wb * (c.1 + d.1),
                wa * (a.2 + b.2) + wb * (c.2 + d.2),
            )
        };
        let z = comb(fl, rl, fr, rr, 0.25, 0.25);
        // front − rear and left − right, each side's mean.
        let pitch_d = comb(fl, fr, rl, rr, 0.5, -0.5);
        let roll_d = comb(fl, rl, fr, rr, 0.5, -0.5);
        let (th, dth) = atan_ratio(pitch_d, self.wheelbase_m);
        let (ph, dph) = atan_ratio(roll_d, self.track_m);
        (z, (-th, -dth), (ph, dph))
    }

    /// The exact motion at `t_s`: attitude, body rate, velocity, acceleration, and the height
    /// (the horizontal position is left at zero for the caller to integrate).
    pub fn kinematics(&self, t_s: f64) -> Kinematics {
        let (v, dv, _) = self.speed_m_s.at(t_s);
        let s = self.speed_m_s.integral(t_s);
        let (dpsi, _, _) = self.yaw_rate_rad_s.at(t_s);
        let psi = self.initial_heading_rad + self.yaw_rate_rad_s.integral(t_s);
        let (z, (th, dth), (ph, dph)) = self.road(s);
        let (sp, cp) = ComplexField::sin_cos(psi);
        let omega = omega_from_euler([ph, th, psi], [dph * v, dth * v, dpsi]);
        Kinematics {
            q_nav_body: EulerZyx::new(ph, th, psi).to_quat(),
            omega_body_rad_s: omega,
            pos_nav_m: Vec3::new(0.0, 0.0, z.0),
            vel_nav_m_s: Vec3::new(v * cp, v * sp, z.1 * v),
            acc_nav_m_s2: Vec3::new(
                dv * cp - v * dpsi * sp,
                dv * sp + v * dpsi * cp,
                z.2 * v * v + z.1 * dv,
            ),
        }
    }

    /// The exact body rate at `t_s`.
    pub fn omega_body(&self, t_s: f64) -> Vec3<f64> {
        self.kinematics(t_s).omega_body_rad_s
    }

    /// `Err` for an invalid profile, bump or dimension.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.speed_m_s.validate("speed_m_s")?;
        self.yaw_rate_rad_s.validate("yaw_rate_rad_s")?;
        for (name, x) in [("wheelbase_m", self.wheelbase_m), ("track_m", self.track_m)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(ParamError::new(name, x, "finite and > 0"));
            }
        }
        if !self.initial_heading_rad.is_finite() {
            return Err(ParamError::new(
                "initial_heading_rad",
                self.initial_heading_rad,
                "finite",
            ));
        }
        for b in &self.bumps {
            if !(b.s_start_m.is_finite() && b.height_m.is_finite()) {
                return Err(ParamError::new(
                    "bumps",
                    b.height_m,
                    "finite start and height",
                ));
            }
            if !(b.length_m.is_finite() && b.length_m > 0.0) {
                return Err(ParamError::new(
                    "bumps",
                    b.length_m,
                    "a length finite and > 0",
                ));
            }
        }
        Ok(())
    }
}

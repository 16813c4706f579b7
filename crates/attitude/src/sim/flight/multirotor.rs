//! The multirotor: attitude and position as independent sums of smooth steps (the flight of
//! `attitude demo`).
//!
//! - the attitude is `q_nav_body = EulerZyx(φ(t), θ(t), ψ(t)).to_quat()` with each angle a sum of
//!   quintic steps ([`EulerMove`]); yaw is not wrapped internally, so full turns are fine;
//! - the body rate comes from the angles and their analytic rates,
//!   `ω = (φ̇ − ψ̇ sin θ,  θ̇ cos φ + ψ̇ sin φ cos θ,  −θ̇ sin φ + ψ̇ cos φ cos θ)`, which is exactly
//!   `2·vec(q* ⊗ q̇)`;
//! - the position is a sum of quintic displacements ([`Move`]); every move starts and ends at
//!   rest, so the linear acceleration is smooth and integrates to zero over the flight.
//!
//! A multirotor's tilt and its acceleration are not tied here (the tilt is commanded, the
//! displacement too): the specific force is whatever the two give, `C_nav_bodyᵀ·(a_nav + g·ẑ)`,
//! exact for both.

use super::profile::step;
use super::Kinematics;
use crate::rotation::EulerZyx;
use crate::{ParamError, Vec3};
use alloc::vec;
use alloc::vec::Vec;
use nalgebra::ComplexField;

/// A smooth change of the ZYX Euler angles: over `[t_start_s, t_start_s + duration_s]` each angle
/// moves by its delta along the quintic smooth step `s(u) = 10u³ − 15u⁴ + 6u⁵` (zero rate and zero
/// angular acceleration at both ends). Moves add up and may overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerMove {
    /// Start time, s.
    pub t_start_s: f64,
    /// Duration, s (> 0).
    pub duration_s: f64,
    /// Change of roll, rad.
    pub d_roll_rad: f64,
    /// Change of pitch, rad.
    pub d_pitch_rad: f64,
    /// Change of yaw, rad (may exceed ±π: a full turn is `2π`).
    pub d_yaw_rad: f64,
}

/// A smooth displacement in the navigation frame (ENU, metres) along the same quintic step:
/// the vehicle starts and ends the move at rest, so its acceleration integrates to zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// Start time, s.
    pub t_start_s: f64,
    /// Duration, s (> 0).
    pub duration_s: f64,
    /// Displacement `[east, north, up]`, m.
    pub d_pos_m: [f64; 3],
}

/// The multirotor's trajectory: an initial attitude, attitude moves and displacements.
#[derive(Clone, Debug, PartialEq)]
pub struct Multirotor {
    /// Attitude at `t = 0`: `[roll, pitch, yaw]`, rad.
    pub initial_euler_rad: [f64; 3],
    /// The attitude manoeuvres.
    pub euler_moves: Vec<EulerMove>,
    /// The displacements (the only source of linear acceleration).
    pub moves: Vec<Move>,
}

impl Default for Multirotor {
    /// The demo's 90 s flight: rest (0–5 s), take-off (5–9 s), hover (9–15 s), a banked right
    /// turn (35°, 180°, 15–29 s), a banked left turn (−40°, 270°, 31–43 s), a fast manoeuvre
    /// (roll snaps ±60° at up to ≈ 375°/s, a 30° pitch dip, a 90° yaw snap, 44–47.5 s), a dash
    /// with sustained linear acceleration (40 m in 10 s: peak ≈ 2.3 m/s², above 1.5 m/s² for
    /// 2 s each way, 52–62 s) and the return (64–74 s), landing (80–85 s) and rest. Yaw crosses
    /// ±180° twice.
    fn default() -> Self {
        let d = core::f64::consts::PI / 180.0;
        let em = |t: f64, dur: f64, r: f64, p: f64, y: f64| EulerMove {
            t_start_s: t,
            duration_s: dur,
            d_roll_rad: r * d,
            d_pitch_rad: p * d,
            d_yaw_rad: y * d,
        };
        let mv = |t: f64, dur: f64, e: f64, n: f64, u: f64| Move {
            t_start_s: t,
            duration_s: dur,
            d_pos_m: [e, n, u],
        };
        Self {
            initial_euler_rad: [0.0, 0.0, 30.0 * d],
            euler_moves: vec![
                // Small trim wobble at take-off.
                em(5.0, 2.0, 3.0, -2.0, 0.0),
                em(7.0, 2.0, -3.0, 2.0, 0.0),
                // Banked right turn: bank in, turn 180° (heading decreases), bank out.
                em(15.0, 2.0, 35.0, 5.0, 0.0),
                em(16.5, 11.0, 0.0, 0.0, -180.0),
                em(27.0, 2.0, -35.0, -5.0, 0.0),
                // Banked left turn, 270°.
                em(31.0, 2.0, -40.0, 0.0, 0.0),
                em(32.5, 9.0, 0.0, 0.0, 270.0),
                em(41.0, 2.0, 40.0, 0.0, 0.0),
                // Fast manoeuvre: roll snap ±60°, pitch dip, yaw snap 90°.
                em(44.0, 0.4, 60.0, 0.0, 0.0),
                em(44.4, 0.6, -120.0, 0.0, 0.0),
                em(45.0, 0.4, 60.0, 0.0, 0.0),
                em(45.5, 0.5, 0.0, 30.0, 0.0),
                em(46.0, 0.5, 0.0, -30.0, 0.0),
                em(46.5, 1.0, 0.0, 0.0, 90.0),
                // Dash: pitch nose-down while accelerating, nose-up while braking.
                em(52.0, 1.0, 0.0, 15.0, 0.0),
                em(55.5, 2.0, 0.0, -30.0, 0.0),
                em(61.0, 1.0, 0.0, 15.0, 0.0),
                // Slow heading change during the magnetic disturbance.
                em(66.0, 5.0, 0.0, 0.0, -45.0),
                // Landing wobble.
                em(80.0, 1.5, -2.0, 2.0, 0.0),
                em(82.0, 1.5, 2.0, -2.0, 0.0),
            ],
            moves: vec![
                mv(5.0, 4.0, 0.0, 0.0, 10.0),    // take-off
                mv(15.0, 14.0, 25.0, 30.0, 0.0), // drift during the first turn
                mv(31.0, 12.0, -20.0, -10.0, 0.0),
                // Dash and return: peak ≈ 2.3 m/s², what a multirotor gets from a ~13° tilt
                // (a = g·tan θ), sustained for seconds each way.
                mv(52.0, 10.0, 40.0, 0.0, 0.0),
                mv(64.0, 10.0, -45.0, -20.0, 0.0),
                mv(80.0, 5.0, 0.0, 0.0, -10.0), // landing
            ],
        }
    }
}

/// The body rate from the ZYX angles and their rates (see the module documentation).
pub(super) fn omega_from_euler(
    [roll, pitch, _]: [f64; 3],
    [droll, dpitch, dyaw]: [f64; 3],
) -> Vec3<f64> {
    let (sr, cr) = ComplexField::sin_cos(roll);
    let (sp, cp) = ComplexField::sin_cos(pitch);
    Vec3::new(
        droll - dyaw * sp,
        dpitch * cr + dyaw * sr * cp,
        -dpitch * sr + dyaw * cr * cp,
    )
}

impl Multirotor {
    /// ZYX Euler angles `[roll, pitch, yaw]` and their rates at `t_s`.
    fn euler_at(&self, t_s: f64) -> ([f64; 3], [f64; 3]) {
        let mut a = self.initial_euler_rad;
        let mut r = [0.0; 3];
        for m in &self.euler_moves {
            let (s, ds, _) = step(t_s, m.t_start_s, m.duration_s);
            let d = [m.d_roll_rad, m.d_pitch_rad, m.d_yaw_rad];
            for i in 0..3 {
                a[i] += d[i] * s;
                r[i] += d[i] * ds;
            }
        }
        (a, r)
    }

    /// The exact body rate at `t_s`, rad/s.
    pub fn omega_body(&self, t_s: f64) -> Vec3<f64> {
        let (a, r) = self.euler_at(t_s);
        omega_from_euler(a, r)
    }

    /// The exact motion at `t_s` (position relative to the start).
    pub fn kinematics(&self, t_s: f64) -> Kinematics {
        let (angles, rates) = self.euler_at(t_s);
        let [roll, pitch, yaw] = angles;
        let mut pos = Vec3::zeros();
        let mut vel = Vec3::zeros();
        let mut acc = Vec3::zeros();
        for m in &self.moves {
            let (s, ds, dds) = step(t_s, m.t_start_s, m.duration_s);
            let d = Vec3::from(m.d_pos_m);
            pos += d * s;
            vel += d * ds;
            acc += d * dds;
        }
        Kinematics {
            q_nav_body: EulerZyx::new(roll, pitch, yaw).to_quat(),
            omega_body_rad_s: omega_from_euler(angles, rates),
            pos_nav_m: pos,
            vel_nav_m_s: vel,
            acc_nav_m_s2: acc,
        }
    }

    /// `Err` for a non-finite angle or a move with a non-finite field or a duration ≤ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        if let Some(x) = self.initial_euler_rad.iter().find(|x| !x.is_finite()) {
            return Err(ParamError::new("initial_euler_rad", *x, "finite"));
        }
        for m in &self.euler_moves {
            let ok = m.duration_s > 0.0
                && m.duration_s.is_finite()
                && m.t_start_s.is_finite()
                && [m.d_roll_rad, m.d_pitch_rad, m.d_yaw_rad]
                    .iter()
                    .all(|x| x.is_finite());
            if !ok {
                return Err(ParamError::new(
                    "euler_moves",
                    m.duration_s,
                    "finite fields and a duration > 0",
                ));
            }
        }
        for m in &self.moves {
            let ok = m.duration_s > 0.0
                && m.duration_s.is_finite()
                && m.t_start_s.is_finite()
                && m.d_pos_m.iter().all(|x| x.is_finite());
            if !ok {
                return Err(ParamError::new(
                    "moves",
                    m.duration_s,
                    "finite fields and a duration > 0",
                ));
            }
        }
        Ok(())
    }
}

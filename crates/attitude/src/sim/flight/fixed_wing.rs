//! The fixed-wing aircraft: coordinated flight along a path of airspeed, heading and climb angle.
//!
//! The air-relative velocity is `v_air = V·u` with `u = (cos γ cos χ, cos γ sin χ, sin γ)` (ENU):
//! airspeed `V(t)`, course `χ(t)` in the air (ENU yaw: 0 = east, counter-clockwise) and climb
//! angle `γ(t)` are [`Profile`]s — `V` and `γ` directly, `χ` through its rate `χ̇(t)` (a turn is a
//! pulse of turn rate). The ground velocity is `v = v_air + w` with a constant wind `w`.
//!
//! **Coordinated flight** (no sideslip, zero angle of attack): the body x axis lies along `v_air`
//! and the body z axis along the part of the specific force `f = a + g·ẑ` normal to it,
//!
//! ```text
//! x_b = u,   z_b = f⊥ / |f⊥|  with  f⊥ = f − (f·x_b) x_b,   y_b = z_b × x_b
//! ```
//!
//! so the accelerometer never sees a lateral force (`f_y = 0`) and in a level turn at rate `χ̇`
//! the lift balances gravity and supplies the centripetal force, `L cos φ = m g`,
//! `L sin φ = m V χ̇`, so the bank angle is `φ = atan(V χ̇ / g)` (the coordinated turn, e.g.
//! Beard & McLain, *Small Unmanned Aircraft: Theory and Practice*, 2012, §5.2). A left turn
//! (`χ̇ > 0`) banks left (negative roll).
//!
//! The body rate follows from the axes' derivatives: with `ė_i = ω × e_i`,
//! `ω_body = (−y_b·ż_b, ż_b·x_b, ẋ_b·y_b)`, where `ẋ_b = u̇` and `ż_b` come in closed form from
//! `u̇`, the acceleration `a = V̇u + Vu̇` and the jerk `ȧ = V̈u + 2V̇u̇ + Vü` (so the profiles need
//! their second derivatives, which [`Profile::at`] gives). The position is the integral of `v`
//! (numerical, see [`super::Flight`]).

use super::profile::Profile;
use super::Kinematics;
use crate::{ParamError, Quat, Vec3};
use nalgebra::{ComplexField, Matrix3, Rotation3};

/// A fixed-wing trajectory (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct FixedWing {
    /// True airspeed `V`, m/s (> 0 at every instant).
    pub airspeed_m_s: Profile,
    /// Turn rate `χ̇` of the air-relative course, rad/s (positive: left turn, counter-clockwise
    /// seen from above).
    pub turn_rate_rad_s: Profile,
    /// Course in the air at `t = 0`, rad (ENU yaw: 0 = east, π/2 = north).
    pub initial_course_rad: f64,
    /// Climb angle `γ` of the air-relative velocity, rad (|γ| < 90°).
    pub climb_angle_rad: Profile,
}

/// `(u, u̇, ü)` and `(V, V̇, V̈)`: the direction of the air-relative velocity and its derivatives.
struct AirPath {
    v: (f64, f64, f64),
    u: Vec3<f64>,
    du: Vec3<f64>,
    ddu: Vec3<f64>,
}

impl FixedWing {
    /// The issue-26 reference case: 20 m/s level flight to the north, after `turn_start_s` a
    /// coordinated left turn at `turn_rate_rad_s` lasting `turn_duration_s` (rolled in and out
    /// over `roll_s` each, inside the turn's duration).
    pub fn level_turn(
        airspeed_m_s: f64,
        turn_start_s: f64,
        turn_duration_s: f64,
        roll_s: f64,
        turn_rate_rad_s: f64,
    ) -> Self {
        Self {
            airspeed_m_s: Profile::constant(airspeed_m_s),
            turn_rate_rad_s: Profile::constant(0.0).pulse(
                turn_start_s,
                turn_duration_s,
                roll_s,
                turn_rate_rad_s,
            ),
            initial_course_rad: core::f64::consts::FRAC_PI_2,
            climb_angle_rad: Profile::constant(0.0),
        }
    }

    fn air_path(&self, t_s: f64) -> AirPath {
        let v = self.airspeed_m_s.at(t_s);
        let (dchi, ddchi, _) = self.turn_rate_rad_s.at(t_s);
        let chi = self.initial_course_rad + self.turn_rate_rad_s.integral(t_s);
        let (g, dg, ddg) = self.climb_angle_rad.at(t_s);
        let (sg, cg) = ComplexField::sin_cos(g);
        let (sc, cc) = ComplexField::sin_cos(chi);
        let u = Vec3::new(cg * cc, cg * sc, sg);
        let e_g = Vec3::new(-sg * cc, -sg * sc, cg); // ∂u/∂γ
        let e_c = Vec3::new(-sc, cc, 0.0); // ∂u/∂χ / cos γ
        let h = Vec3::new(cc, sc, 0.0);
        let du = e_g * dg + e_c * (dchi * cg);
        // ė_γ = −γ̇ u − χ̇ sin γ e_χ,  ė_χ = −χ̇ h.
        let de_g = -u * dg - e_c * (dchi * sg);
        let de_c = -h * dchi;
        let ddu = e_g * ddg + de_g * dg + e_c * (ddchi * cg - dchi * dg * sg) + de_c * (dchi * cg);
        AirPath { v, u, du, ddu }
    }

    /// The exact attitude, body rate, velocity and acceleration at `t_s` for gravity `g` (m/s²)
    /// and a constant wind (ENU, m/s); the position is left at zero (the caller integrates the
    /// velocity).
    pub fn kinematics(&self, t_s: f64, gravity_m_s2: f64, wind_enu_m_s: &Vec3<f64>) -> Kinematics {
        let AirPath { v, u, du, ddu } = self.air_path(t_s);
        let (vv, dv, ddv) = v;
        let acc = u * dv + du * vv;
        let jerk = u * ddv + du * (2.0 * dv) + ddu * vv;
        let f = acc + Vec3::new(0.0, 0.0, gravity_m_s2);
        let x = u;
        let dx = du;
        let fx = f.dot(&x);
        let f_perp = f - x * fx;
        let df_perp = jerk - x * (jerk.dot(&x) + f.dot(&dx)) - dx * fx;
        let n = f_perp.norm();
        let z = f_perp / n;
        let dz = (df_perp - z * df_perp.dot(&z)) / n;
        let y = z.cross(&x);
        let omega = Vec3::new(-y.dot(&dz), dz.dot(&x), dx.dot(&y));
        let c = Matrix3::from_columns(&[x, y, z]);
        Kinematics {
            q_nav_body: Quat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(c)),
            omega_body_rad_s: omega,
            pos_nav_m: Vec3::zeros(),
            vel_nav_m_s: u * vv + wind_enu_m_s,
            acc_nav_m_s2: acc,
        }
    }

    /// `Err` for an invalid profile or course.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.airspeed_m_s.validate("airspeed_m_s")?;
        self.turn_rate_rad_s.validate("turn_rate_rad_s")?;
        self.climb_angle_rad.validate("climb_angle_rad")?;
        if !self.initial_course_rad.is_finite() {
            return Err(ParamError::new(
                "initial_course_rad",
                self.initial_course_rad,
                "finite",
            ));
        }
        Ok(())
    }
}

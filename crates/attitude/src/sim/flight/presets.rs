//! The project's vehicle flights (`attitude simulate flight --vehicle NAME`, docs/vehicles.md).
//!
//! | name | what |
//! |---|---|
//! | `multirotor` | the demo's 90 s quadcopter flight at 200 Hz ([`FlightConfig::multirotor`]) |
//! | `fixed-wing` | 260 s at 100 Hz: climb, turns both ways, a speed change, a two-circle loiter, a descent, S-turns, in wind ([`FlightConfig::fixed_wing`]) |
//! | `fixed-wing-turn` | issue 26's reference case: 20 m/s, a 60 s coordinated left turn at 0.2 rad/s (22° bank), 100 Hz ([`FlightConfig::fixed_wing_turn`]) |
//! | `car` | 150 s at 100 Hz: accelerating, corners, braking to a stop, a hill, bumps and potholes, a speed bump, lane changes ([`FlightConfig::car`]) |

use super::{
    AirspeedConfig, Bump, FixedWing, FlightConfig, GnssConfig, Ground, MagDisturbance, Multirotor,
    Profile, Side, Vehicle, Vibration, DEFAULT_ORIGIN,
};
use crate::sim::MAG_ENU_UT;
use alloc::vec;
use alloc::vec::Vec;

/// The names of the presets, as [`FlightConfig::preset`] takes them.
pub const PRESET_NAMES: [&str; 4] = ["fixed-wing", "fixed-wing-turn", "multirotor", "car"];

impl Default for FlightConfig {
    /// [`FlightConfig::multirotor`]: the demo's flight.
    fn default() -> Self {
        Self::multirotor()
    }
}

/// Adds a turn of `angle_rad` (> 0) at `rate_rad_s` (sign: direction) from `t_start_s`, rolled
/// in and out over `ramp_s` each.
fn turn(p: Profile, t_start_s: f64, angle_rad: f64, rate_rad_s: f64, ramp_s: f64) -> Profile {
    // A pulse of rate r lasting D with ramps τ turns by r (D − τ).
    let duration = angle_rad / rate_rad_s.abs() + ramp_s;
    p.pulse(t_start_s, duration, ramp_s, rate_rad_s)
}

impl FlightConfig {
    /// A preset by name ([`PRESET_NAMES`]).
    pub fn preset(name: &str) -> Option<Self> {
        Some(match name {
            "fixed-wing" => Self::fixed_wing(),
            "fixed-wing-turn" => Self::fixed_wing_turn(),
            "multirotor" => Self::multirotor(),
            "car" => Self::car(),
            _ => return None,
        })
    }

    /// The demo's 90 s quadcopter flight at 200 Hz ([`Multirotor::default`]) with motor
    /// vibration (0.3 m/s², 0.01 rad/s at 83 Hz), a 5 s magnetic disturbance (67–72 s) and GNSS
    /// ([`GnssConfig::default`]).
    pub fn multirotor() -> Self {
        Self {
            vehicle: Vehicle::Multirotor(Multirotor::default()),
            rate_hz: 200.0,
            duration_s: 90.0,
            seed: 1,
            gyro_noise_rad_s: 0.005,
            gyro_bias_rad_s: [0.01, -0.008, 0.006],
            acc_noise_m_s2: 0.05,
            mag_noise_ut: 0.5,
            vibration: Vibration {
                acc_amplitude_m_s2: 0.3,
                gyr_amplitude_rad_s: 0.01,
                frequency_hz: 83.0,
                t_on_s: 4.0,
                t_off_s: 86.0,
            },
            gravity_m_s2: 9.81,
            mag_nav_ut: MAG_ENU_UT,
            mag_disturbances: vec![MagDisturbance {
                t_start_s: 67.0,
                t_end_s: 72.0,
                ramp_s: 0.5,
                field_ut: [25.0, -10.0, 15.0],
            }],
            dtheta_substeps: 8,
            wind_enu_m_s: [0.0; 3],
            origin: DEFAULT_ORIGIN,
            initial_pos_enu_m: [0.0; 3],
            gnss: Some(GnssConfig::default()),
            airspeed: None,
        }
    }

    /// The sensors of the fixed-wing presets: 100 Hz, gyro 0.003 rad/s and accelerometer
    /// 0.05 m/s² per sample, propeller vibration (0.2 m/s², 0.004 rad/s at 137 Hz, aliased to
    /// 37 Hz), GNSS and airspeed; the aircraft starts 100 m above the origin.
    fn fixed_wing_sensors(vehicle: FixedWing, duration_s: f64) -> Self {
        Self {
            vehicle: Vehicle::FixedWing(vehicle),
            rate_hz: 100.0,
            duration_s,
            seed: 1,
            gyro_noise_rad_s: 0.003,
            gyro_bias_rad_s: [0.008, -0.006, 0.004],
            acc_noise_m_s2: 0.05,
            mag_noise_ut: 0.4,
            vibration: Vibration {
                acc_amplitude_m_s2: 0.2,
                gyr_amplitude_rad_s: 0.004,
                frequency_hz: 137.0,
                t_on_s: 0.0,
                t_off_s: f64::MAX,
            },
            gravity_m_s2: 9.81,
            mag_nav_ut: MAG_ENU_UT,
            mag_disturbances: Vec::new(),
            dtheta_substeps: 8,
            wind_enu_m_s: [0.0; 3],
            origin: DEFAULT_ORIGIN,
            initial_pos_enu_m: [0.0, 0.0, 100.0],
            gnss: Some(GnssConfig::default()),
            airspeed: Some(AirspeedConfig::default()),
        }
    }

    /// Issue 26's reference case: 20 m/s level flight to the north, 30 s straight, a 60 s
    /// coordinated left turn at 0.2 rad/s (bank `atan(20·0.2/9.81)` = 22.2°; rolled in over
    /// 30–32 s and out over 88–90 s), 30 s straight; 100 Hz IMU, no wind.
    pub fn fixed_wing_turn() -> Self {
        Self::fixed_wing_sensors(FixedWing::level_turn(20.0, 30.0, 60.0, 2.0, 0.2), 120.0)
    }

    /// A 260 s fixed-wing flight at 100 Hz in a 3.6 m/s wind (from the south-west): 20 m/s
    /// cruise to the north, a 6° climb (15–35 s), a 180° left turn at 0.15 rad/s (17° bank,
    /// 40–63 s), a 90° right turn at 0.25 rad/s (27°, 68–76 s), speed 20 → 26 m/s (85–93 s), a
    /// loiter of two left circles at 0.2 rad/s (28°, r = 130 m, 100–166 s), a 5° descent and
    /// speed back to 20 m/s (175–195 s), S-turns at ±0.3 rad/s (31°, 205–235 s), straight to the
    /// end.
    pub fn fixed_wing() -> Self {
        let pi = core::f64::consts::PI;
        let d = pi / 180.0;
        let mut rate = Profile::constant(0.0);
        rate = turn(rate, 40.0, pi, 0.15, 2.0);
        rate = turn(rate, 68.0, pi / 2.0, -0.25, 2.0);
        rate = turn(rate, 100.0, 4.0 * pi, 0.2, 3.0);
        for (i, r) in [0.3, -0.3, -0.3, 0.3, 0.3, -0.3].iter().enumerate() {
            rate = rate.pulse(205.0 + 5.0 * i as f64, 5.0, 1.5, *r);
        }
        let plane = FixedWing {
            airspeed_m_s: Profile::constant(20.0)
                .ramp(85.0, 8.0, 6.0)
                .ramp(175.0, 10.0, -6.0),
            turn_rate_rad_s: rate,
            initial_course_rad: pi / 2.0,
            climb_angle_rad: Profile::constant(0.0)
                .pulse(15.0, 20.0, 3.0, 6.0 * d)
                .pulse(180.0, 15.0, 3.0, -5.0 * d),
        };
        Self {
            wind_enu_m_s: [3.0, 2.0, 0.0],
            ..Self::fixed_wing_sensors(plane, 260.0)
        }
    }

    /// A 150 s drive at 100 Hz: rest (0–5 s), 0 → 14 m/s (5–13 s), a 90° left corner at
    /// 0.28 rad/s (r = 50 m, 3.9 m/s² lateral, 20–28 s), braking to 6 m/s (35–39 s), a 90° right
    /// corner at 0.4 rad/s (r = 15 m, 40–45 s), 6 → 16 m/s (47–53 s), a hill (8 m over 340 m, up
    /// to 7 % grade) with potholes and bumps under either side, a 180° left sweep at 0.2 rad/s
    /// (3.2 m/s², 82–101 s) past a steel bridge (a 4 s magnetic disturbance, 90–94 s), an
    /// emergency stop from 16 m/s (105–108.5 s, up to 8.6 m/s²), rest, a speed bump at 3 m/s
    /// (≈ 120 s), lane changes at 10 m/s (131–139 s), a stop (140–145 s) and rest. Engine
    /// vibration 0.4 m/s² at 31 Hz while running.
    pub fn car() -> Self {
        let pi = core::f64::consts::PI;
        let speed = Profile::constant(0.0)
            .ramp(5.0, 8.0, 14.0)
            .ramp(35.0, 4.0, -8.0)
            .ramp(47.0, 6.0, 10.0)
            .ramp(105.0, 3.5, -16.0)
            .ramp(115.0, 3.0, 3.0)
            .ramp(125.0, 5.0, 7.0)
            .ramp(140.0, 5.0, -10.0);
        let mut yaw_rate = Profile::constant(0.0);
        yaw_rate = turn(yaw_rate, 20.0, pi / 2.0, 0.28, 2.0);
        yaw_rate = turn(yaw_rate, 40.0, pi / 2.0, -0.4, 1.5);
        yaw_rate = turn(yaw_rate, 82.0, pi, 0.2, 3.0);
        for (i, r) in [0.15, -0.15, -0.15, 0.15].iter().enumerate() {
            yaw_rate = yaw_rate.pulse(131.0 + 2.0 * i as f64, 2.0, 1.0, *r);
        }
        let bump = |s: f64, len: f64, h: f64, side: Side| Bump {
            s_start_m: s,
            length_m: len,
            height_m: h,
            side,
        };
        let car = Ground {
            speed_m_s: speed,
            yaw_rate_rad_s: yaw_rate,
            initial_heading_rad: 0.0,
            bumps: vec![
                bump(560.0, 340.0, 8.0, Side::Both), // the hill
                bump(620.0, 4.0, -0.03, Side::Left),
                bump(640.0, 4.0, 0.03, Side::Right),
                bump(700.0, 3.0, 0.02, Side::Both),
                bump(760.0, 5.0, 0.04, Side::Left),
                bump(800.0, 5.0, -0.03, Side::Right),
                bump(1386.0, 3.0, 0.08, Side::Both), // the speed bump
                bump(1470.0, 4.0, 0.03, Side::Both),
            ],
            wheelbase_m: 2.7,
            track_m: 1.6,
        };
        Self {
            vehicle: Vehicle::Ground(car),
            rate_hz: 100.0,
            duration_s: 150.0,
            seed: 1,
            gyro_noise_rad_s: 0.003,
            gyro_bias_rad_s: [-0.006, 0.005, 0.008],
            acc_noise_m_s2: 0.05,
            mag_noise_ut: 0.4,
            vibration: Vibration {
                acc_amplitude_m_s2: 0.4,
                gyr_amplitude_rad_s: 0.005,
                frequency_hz: 31.0,
                t_on_s: 3.0,
                t_off_s: 147.0,
            },
            gravity_m_s2: 9.81,
            mag_nav_ut: MAG_ENU_UT,
            mag_disturbances: vec![MagDisturbance {
                t_start_s: 90.0,
                t_end_s: 94.0,
                ramp_s: 0.7,
                field_ut: [-12.0, 8.0, 10.0],
            }],
            dtheta_substeps: 8,
            wind_enu_m_s: [0.0; 3],
            origin: DEFAULT_ORIGIN,
            initial_pos_enu_m: [0.0; 3],
            gnss: Some(GnssConfig::default()),
            airspeed: None,
        }
    }
}

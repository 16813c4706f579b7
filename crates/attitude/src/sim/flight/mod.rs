//! Simulated vehicle flights with exact truth: a multirotor (the flight of `attitude demo`), a
//! fixed-wing aircraft in coordinated flight and a car on a bumpy road, each with an IMU (gyro,
//! accelerometer, magnetometer), GNSS velocity and position, and airspeed.
//!
//! **Truth.** Each vehicle ([`Vehicle`]) gives its attitude `q_nav_body`, body rate `ω`, velocity
//! and acceleration in closed form ([`multirotor`], [`fixed_wing`], [`ground`]); the position is
//! closed form where it can be (the multirotor, the car's height) and otherwise the integral of the
//! closed-form velocity by 3-point Gauss–Legendre quadrature on 20 ms knots (error far below a
//! micrometre). From them, exactly:
//!
//! ```text
//! specific force   f_body = C_nav_bodyᵀ·(a_nav − g_nav),   g_nav = (0, 0, −g)
//! magnetic field   m_body = C_nav_bodyᵀ·(m_nav + disturbance(t))
//! airspeed         V_x = (C_nav_bodyᵀ·(v_nav − w_nav))_x     (true airspeed along body x, wind w)
//! ```
//!
//! The navigation frame is a local ENU tangent plane at [`FlightConfig::origin`], treated as
//! inertial and flat (no Earth rate in the gyro, no transport rate, constant gravity); positions
//! become WGS-84 latitude, longitude and height by the flat-earth conversion of [`crate::geo`],
//! fine for km-scale flights (the local vertical turns by 0.009° per km from the origin).
//!
//! **Sensors** (their errors are added to the outputs only, never to the truth): the IMU at
//! `t_k = k / rate_hz` with a constant gyro bias, white noise on each sensor, motor vibration,
//! and exact angle increments `Δθ` ([`FlightSample::dtheta_rad`]); GNSS velocity and position
//! ([`GnssConfig`]) at the IMU rows at or after each multiple of `1/rate_hz` of the receiver, valid
//! at that row's time (its *time of validity*) and delivered `delay_s` later
//! ([`GnssSample::t_arrival_s`]); airspeed ([`AirspeedConfig`]) at its own rate. Everything is
//! deterministic from [`FlightConfig::seed`]: the IMU's noise from one [`SplitMix64`] stream (so
//! adding GNSS or airspeed leaves the IMU stream bit-identical), GNSS and airspeed from a second
//! one seeded from the same seed.
//!
//! Frames: ENU navigation frame, FLU body axes, Hamilton quaternions.

pub mod fixed_wing;
pub mod ground;
pub mod multirotor;
pub mod online;
pub mod presets;
pub mod profile;
pub mod sensors;

pub use fixed_wing::FixedWing;
pub use ground::{Bump, Ground, Side};
pub use multirotor::{EulerMove, Move, Multirotor};
pub use profile::{Profile, Ramp};
pub use sensors::{AirspeedConfig, GnssConfig, GnssSample};

use super::rng::SplitMix64;
use crate::filter::ImuSample;
use crate::geo::Geodetic;
use crate::{ParamError, Quat, Vec3};
use alloc::vec::Vec;
use nalgebra::ComplexField;
use sensors::AuxSensors;

/// The exact motion of a vehicle at one instant (navigation frame ENU, body FLU).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Attitude `q_nav_body`.
    pub q_nav_body: Quat<f64>,
    /// Body angular rate, rad/s.
    pub omega_body_rad_s: Vec3<f64>,
    /// Position, m (the closed-form part; see [`Vehicle::integrated_axes`]).
    pub pos_nav_m: Vec3<f64>,
    /// Velocity over ground, m/s.
    pub vel_nav_m_s: Vec3<f64>,
    /// Acceleration, m/s².
    pub acc_nav_m_s2: Vec3<f64>,
}

/// The vehicle and its trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum Vehicle {
    /// Attitude and position as independent smooth steps (the demo's flight).
    Multirotor(Multirotor),
    /// Coordinated flight along airspeed, course and climb profiles.
    FixedWing(FixedWing),
    /// A car following the road.
    Ground(Ground),
}

impl Vehicle {
    /// The vehicle's name as the CLI writes it: `multirotor`, `fixed-wing`, `car`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Multirotor(_) => "multirotor",
            Self::FixedWing(_) => "fixed-wing",
            Self::Ground(_) => "car",
        }
    }

    /// The exact motion at `t_s` (position: the closed-form axes only).
    pub fn kinematics(&self, t_s: f64, gravity_m_s2: f64, wind_enu_m_s: &Vec3<f64>) -> Kinematics {
        match self {
            Self::Multirotor(m) => m.kinematics(t_s),
            Self::FixedWing(f) => f.kinematics(t_s, gravity_m_s2, wind_enu_m_s),
            Self::Ground(g) => g.kinematics(t_s),
        }
    }

    /// The exact body rate at `t_s` (the same as [`Self::kinematics`]' rate; cheaper for the
    /// multirotor).
    pub fn omega_body(&self, t_s: f64, gravity_m_s2: f64, wind_enu_m_s: &Vec3<f64>) -> Vec3<f64> {
        match self {
            Self::Multirotor(m) => m.omega_body(t_s),
            Self::FixedWing(f) => {
                f.kinematics(t_s, gravity_m_s2, wind_enu_m_s)
                    .omega_body_rad_s
            }
            Self::Ground(g) => g.omega_body(t_s),
        }
    }

    /// The position axes (east, north, up) that are integrals of the velocity rather than closed
    /// form.
    pub fn integrated_axes(&self) -> [bool; 3] {
        match self {
            Self::Multirotor(_) => [false; 3],
            Self::FixedWing(_) => [true; 3],
            Self::Ground(_) => [true, true, false],
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        match self {
            Self::Multirotor(m) => m.validate(),
            Self::FixedWing(f) => f.validate(),
            Self::Ground(g) => g.validate(),
        }
    }
}

/// A magnetic disturbance: a field added in the navigation frame over `[t_start_s, t_end_s]`,
/// faded in and out over `ramp_s` with the quintic step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagDisturbance {
    /// Start of the fade-in, s.
    pub t_start_s: f64,
    /// End of the fade-out, s.
    pub t_end_s: f64,
    /// Fade in/out time, s (≥ 0).
    pub ramp_s: f64,
    /// Extra field `[east, north, up]`, µT.
    pub field_ut: [f64; 3],
}

/// Engine or motor vibration: sinusoids on the accelerometer and the gyro (sensor outputs only),
/// one random phase per axis, present while the engine runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vibration {
    /// Amplitude on each accelerometer axis, m/s².
    pub acc_amplitude_m_s2: f64,
    /// Amplitude on each gyro axis, rad/s.
    pub gyr_amplitude_rad_s: f64,
    /// Frequency, Hz (above Nyquist it aliases, as in a real IMU without anti-alias filtering).
    pub frequency_hz: f64,
    /// Engine on from this time, s.
    pub t_on_s: f64,
    /// Engine off from this time, s.
    pub t_off_s: f64,
}

/// Everything that defines a simulated flight: the vehicle, the world and the sensors.
/// [`Default`] is the demo's 90 s multirotor flight at 200 Hz ([`presets`] has the others).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightConfig {
    /// The vehicle and its trajectory.
    pub vehicle: Vehicle,
    /// IMU sample rate, Hz.
    pub rate_hz: f64,
    /// Length of the flight, s (samples at `t = k / rate_hz` for `t ≤ duration_s`).
    pub duration_s: f64,
    /// Seed of the noise generators.
    pub seed: u64,
    /// Gyro white noise: standard deviation **per sample**, rad/s. The equivalent noise density is
    /// `gyro_noise_rad_s / √rate_hz` rad/s/√Hz.
    pub gyro_noise_rad_s: f64,
    /// Constant gyro bias, rad/s (body axes).
    pub gyro_bias_rad_s: [f64; 3],
    /// Accelerometer white noise: standard deviation per sample, m/s².
    pub acc_noise_m_s2: f64,
    /// Magnetometer white noise: standard deviation per sample, µT.
    pub mag_noise_ut: f64,
    /// Engine vibration.
    pub vibration: Vibration,
    /// Gravity magnitude, m/s².
    pub gravity_m_s2: f64,
    /// The Earth's field in the navigation frame `[east, north, up]`, µT (the CLI takes it from
    /// the World Magnetic Model at the origin).
    pub mag_nav_ut: [f64; 3],
    /// Magnetic disturbances.
    pub mag_disturbances: Vec<MagDisturbance>,
    /// Sub-steps per sample interval for the angle increment `Δθ` (Gauss–Legendre); ≥ 1.
    pub dtheta_substeps: usize,
    /// Constant wind, ENU, m/s (the fixed-wing flies its profiles in the air mass; every vehicle's
    /// airspeed is relative to it).
    pub wind_enu_m_s: [f64; 3],
    /// The WGS-84 origin of the local ENU frame.
    pub origin: Geodetic,
    /// Position at `t = 0` relative to the origin, ENU, m.
    pub initial_pos_enu_m: [f64; 3],
    /// The GNSS receiver (`None`: no GNSS).
    pub gnss: Option<GnssConfig>,
    /// The airspeed sensor (`None`: none).
    pub airspeed: Option<AirspeedConfig>,
}

/// PX4's default simulator home (Zurich): the origin of the simulated flights.
pub const DEFAULT_ORIGIN: Geodetic = Geodetic::new(47.397742, 8.545594, 488.0);

/// One simulated sample. Sensors are in the body frame (FLU) and include bias, vibration and noise;
/// `q_nav_body_true` is the exact attitude at `t_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightSample {
    /// Time, s.
    pub t_s: f64,
    /// Measured angular rate, rad/s.
    pub gyr_rad_s: Vec3<f64>,
    /// Measured specific force, m/s².
    pub acc_m_s2: Vec3<f64>,
    /// Measured magnetic field, µT.
    pub mag_ut: Vec3<f64>,
    /// True attitude `q_nav_body` (ENU ← FLU).
    pub q_nav_body_true: Quat<f64>,
    /// Measured angle increment over `[t_s − 1/rate_hz, t_s]`, rad: the exact integral of the true
    /// rate plus bias and vibration, plus this sample's white gyro noise times the interval.
    pub dtheta_rad: Vec3<f64>,
    /// The GNSS sample valid at `t_s`, if the receiver measured at this row.
    pub gnss: Option<GnssSample>,
    /// Measured true airspeed along body x, m/s, if the sensor sampled at this row.
    pub airspeed_m_s: Option<f64>,
}

/// The exact state of the flight at one instant (no sensor errors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// Attitude `q_nav_body`.
    pub q_nav_body: Quat<f64>,
    /// Body angular rate, rad/s.
    pub omega_body_rad_s: Vec3<f64>,
    /// Linear acceleration in the navigation frame, m/s².
    pub acc_nav_m_s2: Vec3<f64>,
    /// Velocity over ground in the navigation frame, m/s.
    pub vel_nav_m_s: Vec3<f64>,
    /// Position in the navigation frame relative to the origin, m.
    pub pos_nav_m: Vec3<f64>,
    /// Magnetic field in the navigation frame (Earth plus disturbance), µT.
    pub mag_nav_ut: Vec3<f64>,
    /// Noiseless specific force in the body frame, `C_nav_bodyᵀ·(a_nav + g·ẑ)`, m/s².
    pub specific_force_body_m_s2: Vec3<f64>,
    /// Noiseless magnetic field in the body frame, µT.
    pub mag_body_ut: Vec3<f64>,
    /// True airspeed along body x (relative to the wind), m/s.
    pub airspeed_m_s: f64,
}

/// 3-point Gauss–Legendre nodes on [−1, 1] and weights: exact for polynomials up to degree 5.
const GL3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// `∫ f dt` over `[a, b]`: `n` sub-intervals, 3-point Gauss–Legendre on each.
fn gauss_legendre(a: f64, b: f64, n: usize, f: impl Fn(f64) -> Vec3<f64>) -> Vec3<f64> {
    let n = n.max(1);
    let h = (b - a) / n as f64;
    let mut sum = Vec3::zeros();
    for i in 0..n {
        let mid = a + (i as f64 + 0.5) * h;
        for (x, w) in GL3 {
            sum += f(mid + 0.5 * h * x) * (w * 0.5 * h);
        }
    }
    sum
}

/// Spacing of the knots of the integrated position, s.
const KNOT_S: f64 = 0.02;

/// The quintic step's value (the fade of a magnetic disturbance).
fn fade(t: f64, t0: f64, dur: f64) -> f64 {
    profile::step(t, t0, dur).0
}

/// A validated flight, ready to give its truth at any time and its samples.
#[derive(Clone, Debug)]
pub struct Flight {
    cfg: FlightConfig,
    wind: Vec3<f64>,
    /// The integrated position at `k·KNOT_S`, `k = 0..`, m (relative to the start).
    knots: Vec<Vec3<f64>>,
}

impl FlightConfig {
    /// Checks the parameters (finite, positive rate and duration, at most 10⁸ samples, valid
    /// trajectory, sensors and origin).
    pub fn validate(&self) -> Result<(), ParamError> {
        let pos = |name, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(ParamError::new(name, x, "finite and > 0"))
            }
        };
        let nonneg = |name, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(ParamError::new(name, x, "finite and >= 0"))
            }
        };
        pos("rate_hz", self.rate_hz)?;
        nonneg("duration_s", self.duration_s)?;
        if self.duration_s * self.rate_hz > 1e8 {
            return Err(ParamError::new(
                "duration_s",
                self.duration_s,
                "at most 1e8 samples (duration_s × rate_hz)",
            ));
        }
        nonneg("gyro_noise_rad_s", self.gyro_noise_rad_s)?;
        nonneg("acc_noise_m_s2", self.acc_noise_m_s2)?;
        nonneg("mag_noise_ut", self.mag_noise_ut)?;
        pos("gravity_m_s2", self.gravity_m_s2)?;
        let v = &self.vibration;
        let finite: [(&'static str, &[f64]); 6] = [
            ("gyro_bias_rad_s", &self.gyro_bias_rad_s),
            ("mag_nav_ut", &self.mag_nav_ut),
            ("wind_enu_m_s", &self.wind_enu_m_s),
            ("initial_pos_enu_m", &self.initial_pos_enu_m),
            (
                "vibration",
                &[
                    v.acc_amplitude_m_s2,
                    v.gyr_amplitude_rad_s,
                    v.frequency_hz,
                    v.t_on_s,
                    v.t_off_s,
                ],
            ),
            ("dtheta_substeps", &[self.dtheta_substeps as f64]),
        ];
        for (name, xs) in finite {
            if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
                return Err(ParamError::new(name, *x, "finite"));
            }
        }
        if self.dtheta_substeps == 0 {
            return Err(ParamError::new("dtheta_substeps", 0.0, ">= 1"));
        }
        for d in &self.mag_disturbances {
            let ok = [d.t_start_s, d.t_end_s, d.ramp_s]
                .iter()
                .all(|x| x.is_finite())
                && d.ramp_s >= 0.0
                && d.t_end_s >= d.t_start_s + 2.0 * d.ramp_s
                && d.field_ut.iter().all(|x| x.is_finite());
            if !ok {
                return Err(ParamError::new(
                    "mag_disturbances",
                    d.t_end_s,
                    "finite fields, ramp >= 0 and end >= start + 2 ramp",
                ));
            }
        }
        if !self.origin.is_valid_origin() {
            return Err(ParamError::new(
                "origin",
                self.origin.lat_deg,
                "finite, |lat| < 90°, |lon| <= 180°",
            ));
        }
        if let Some(g) = &self.gnss {
            pos("gnss.rate_hz", g.rate_hz)?;
            nonneg("gnss.delay_s", g.delay_s)?;
            nonneg("gnss.vel_noise_m_s", g.vel_noise_m_s)?;
            nonneg("gnss.pos_noise_m", g.pos_noise_m)?;
            nonneg("gnss.alt_noise_m", g.alt_noise_m)?;
            if let Some(o) = g
                .outages_s
                .iter()
                .find(|o| o[0].is_nan() || o[1].is_nan() || o[0] > o[1])
            {
                return Err(ParamError::new("gnss.outages_s", o[0], "start <= end"));
            }
        }
        if let Some(a) = &self.airspeed {
            pos("airspeed.rate_hz", a.rate_hz)?;
            nonneg("airspeed.noise_m_s", a.noise_m_s)?;
        }
        self.vehicle.validate()
    }

    /// The number of IMU samples, `⌊duration_s · rate_hz⌋ + 1`.
    pub fn sample_count(&self) -> usize {
        (self.duration_s * self.rate_hz + 1e-9).floor() as usize + 1
    }
}

impl Flight {
    /// Validates the configuration and prepares the integrated position (0.02 s knots over the
    /// flight). For the fixed-wing it also checks that the trajectory is flyable at every knot:
    /// airspeed > 0, |climb angle| < 80° and a specific force normal to the path of at least
    /// 0.1 g (else the body z axis would be undefined); for the car that the speed is ≥ 0.
    pub fn new(cfg: FlightConfig) -> Result<Self, ParamError> {
        cfg.validate()?;
        let wind = Vec3::from(cfg.wind_enu_m_s);
        let n = (cfg.duration_s / KNOT_S).ceil() as usize + 1;
        let integrate = cfg.vehicle.integrated_axes().iter().any(|&a| a);
        let mut knots = Vec::with_capacity(if integrate { n } else { 1 });
        let mut p = Vec3::zeros();
        knots.push(p);
        let mut z_prev = None;
        for k in 0..n {
            let t = k as f64 * KNOT_S;
            check_flyable(&cfg, t, &mut z_prev)?;
            if k > 0 && integrate {
                p += gauss_legendre(t - KNOT_S, t, 1, |s| {
                    cfg.vehicle
                        .kinematics(s, cfg.gravity_m_s2, &wind)
                        .vel_nav_m_s
                });
                knots.push(p);
            }
        }
        Ok(Self { cfg, wind, knots })
    }

    /// The configuration.
    pub fn config(&self) -> &FlightConfig {
        &self.cfg
    }

    /// The exact body rate at `t_s`, rad/s.
    pub fn omega_at(&self, t_s: f64) -> Vec3<f64> {
        self.cfg
            .vehicle
            .omega_body(t_s, self.cfg.gravity_m_s2, &self.wind)
    }

    /// The position relative to the origin at `t_s` (closed form or from the nearest knot).
    fn position(&self, t_s: f64, closed: &Vec3<f64>) -> Vec3<f64> {
        let axes = self.cfg.vehicle.integrated_axes();
        let mut p = *closed;
        if axes.iter().any(|&a| a) {
            let last = self.knots.len() - 1;
            let k = if t_s > 0.0 {
                ((t_s / KNOT_S).floor() as usize).min(last)
            } else {
                0
            };
            let tk = k as f64 * KNOT_S;
            let steps = ((t_s - tk).abs() / KNOT_S).ceil() as usize;
            let g = self.cfg.gravity_m_s2;
            let int = self.knots[k]
                + gauss_legendre(tk, t_s, steps, |s| {
                    self.cfg.vehicle.kinematics(s, g, &self.wind).vel_nav_m_s
                });
            for i in 0..3 {
                if axes[i] {
                    p[i] = int[i];
                }
            }
        }
        p + Vec3::from(self.cfg.initial_pos_enu_m)
    }

    /// The exact truth at time `t_s` (any real `t_s`).
    pub fn truth_at(&self, t_s: f64) -> Truth {
        let cfg = &self.cfg;
        let k = cfg.vehicle.kinematics(t_s, cfg.gravity_m_s2, &self.wind);
        let q = k.q_nav_body;
        let mut mag_nav = Vec3::from(cfg.mag_nav_ut);
        for md in &cfg.mag_disturbances {
            let ramp = md.ramp_s.max(1e-9);
            let up = fade(t_s, md.t_start_s, ramp);
            let down = fade(t_s, md.t_end_s - ramp, ramp);
            mag_nav += Vec3::from(md.field_ut) * (up - down);
        }
        let f_nav = k.acc_nav_m_s2 + Vec3::new(0.0, 0.0, cfg.gravity_m_s2);
        Truth {
            q_nav_body: q,
            omega_body_rad_s: k.omega_body_rad_s,
            acc_nav_m_s2: k.acc_nav_m_s2,
            vel_nav_m_s: k.vel_nav_m_s,
            pos_nav_m: self.position(t_s, &k.pos_nav_m),
            mag_nav_ut: mag_nav,
            specific_force_body_m_s2: q.inverse_transform_vector(&f_nav),
            mag_body_ut: q.inverse_transform_vector(&mag_nav),
            airspeed_m_s: q.inverse_transform_vector(&(k.vel_nav_m_s - self.wind)).x,
        }
    }

    /// `∫ ω_true dt` over `[a, b]` (3-point Gauss–Legendre on `dtheta_substeps` sub-intervals).
    fn integrate_omega(&self, a: f64, b: f64) -> Vec3<f64> {
        gauss_legendre(a, b, self.cfg.dtheta_substeps, |t| self.omega_at(t))
    }

    /// Simulates the sensors: IMU samples at `t_k = k / rate_hz`, `0 ≤ t_k ≤ duration_s`.
    ///
    /// Per sample: `gyr = ω_true + bias + vibration + n_g`, `acc = f_body + vibration + n_a`,
    /// `mag = m_body + n_m` (white Gaussian `n`, per-sample standard deviations from the config),
    /// and `Δθ = ∫(ω_true + bias + vibration) dt + n_g·dt` over `[t_k − dt, t_k]`, with the
    /// true-rate integral by 3-point Gauss–Legendre on `dtheta_substeps` sub-intervals (error far
    /// below 1e-12 rad for the default flight) and the vibration integrated in closed form. GNSS
    /// and airspeed samples are attached to the rows where they are valid.
    pub fn samples(&self) -> Vec<FlightSample> {
        let cfg = &self.cfg;
        let dt = 1.0 / cfg.rate_hz;
        let n = cfg.sample_count();
        let mut rng = SplitMix64::new(cfg.seed);
        let mut aux = AuxSensors::new(cfg);
        let tau = core::f64::consts::TAU;
        // Random vibration phases, one per axis and sensor.
        let ph_acc: [f64; 3] = core::array::from_fn(|_| tau * rng.uniform());
        let ph_gyr: [f64; 3] = core::array::from_fn(|_| tau * rng.uniform());
        let vib = cfg.vibration;
        let wv = tau * vib.frequency_hz;
        let on = |t: f64| t >= vib.t_on_s && t < vib.t_off_s;
        let bias = Vec3::from(cfg.gyro_bias_rad_s);

        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 * dt;
            let tr = self.truth_at(t);
            let mut vib_acc = Vec3::zeros();
            let mut vib_gyr = Vec3::zeros();
            let mut vib_gyr_int = Vec3::zeros();
            if on(t) {
                for i in 0..3 {
                    vib_acc[i] = vib.acc_amplitude_m_s2 * ComplexField::sin(wv * t + ph_acc[i]);
                    vib_gyr[i] = vib.gyr_amplitude_rad_s * ComplexField::sin(wv * t + ph_gyr[i]);
                }
            }
            // Closed-form ∫ A sin(w s + φ) ds over the part of [t − dt, t] where the engine runs.
            let a = (t - dt).max(vib.t_on_s);
            let b = t.min(vib.t_off_s);
            if b > a && wv > 0.0 {
                for i in 0..3 {
                    vib_gyr_int[i] = vib.gyr_amplitude_rad_s
                        * (ComplexField::cos(wv * a + ph_gyr[i])
                            - ComplexField::cos(wv * b + ph_gyr[i]))
                        / wv;
                }
            } else if b > a {
                for i in 0..3 {
                    vib_gyr_int[i] =
                        vib.gyr_amplitude_rad_s * ComplexField::sin(ph_gyr[i]) * (b - a);
                }
            }
            let n_g = rng.normal3(cfg.gyro_noise_rad_s);
            let n_a = rng.normal3(cfg.acc_noise_m_s2);
            let n_m = rng.normal3(cfg.mag_noise_ut);
            let dtheta_true = self.integrate_omega(t - dt, t);
            out.push(FlightSample {
                t_s: t,
                gyr_rad_s: tr.omega_body_rad_s + bias + vib_gyr + n_g,
                acc_m_s2: tr.specific_force_body_m_s2 + vib_acc + n_a,
                mag_ut: tr.mag_body_ut + n_m,
                q_nav_body_true: tr.q_nav_body,
                dtheta_rad: dtheta_true + bias * dt + vib_gyr_int + n_g * dt,
                gnss: aux.gnss(cfg, k, t, &tr),
                airspeed_m_s: aux.airspeed(cfg, k, t, &tr),
            });
        }
        out
    }
}

/// The fixed-wing's and the car's trajectory checks at one instant (see [`Flight::new`]);
/// `z_prev`: the fixed-wing's body z axis at the previous knot (a lift that changes sign between
/// two knots flips the body over).
fn check_flyable(
    cfg: &FlightConfig,
    t: f64,
    z_prev: &mut Option<Vec3<f64>>,
) -> Result<(), ParamError> {
    match &cfg.vehicle {
        Vehicle::Multirotor(_) => Ok(()),
        Vehicle::FixedWing(f) => {
            let v = f.airspeed_m_s.at(t).0;
            let g = f.climb_angle_rad.at(t).0;
            if v.is_nan() || v <= 0.0 {
                return Err(ParamError::new("airspeed_m_s", v, "> 0 at every instant"));
            }
            if g.is_nan() || g.abs() >= 80f64.to_radians() {
                return Err(ParamError::new(
                    "climb_angle_rad",
                    g,
                    "|γ| < 80° at every instant",
                ));
            }
            let k = f.kinematics(t, cfg.gravity_m_s2, &Vec3::zeros());
            let fb = k.q_nav_body.inverse_transform_vector(
                &(k.acc_nav_m_s2 + Vec3::new(0.0, 0.0, cfg.gravity_m_s2)),
            );
            // f_body = (f·x, 0, |f⊥|): the lift is the body-z component.
            let z = k.q_nav_body.transform_vector(&Vec3::z());
            let flipped = z_prev.is_some_and(|zp| zp.dot(&z) < 0.0);
            *z_prev = Some(z);
            if fb.z.is_nan() || fb.z <= 0.1 * cfg.gravity_m_s2 || flipped {
                return Err(ParamError::new(
                    "climb_angle_rad",
                    fb.z,
                    "a path the lift can fly: a specific force normal to it >= 0.1 g, not \
                     changing sign",
                ));
            }
            Ok(())
        }
        Vehicle::Ground(g) => {
            let v = g.speed_m_s.at(t).0;
            if v < -1e-9 {
                return Err(ParamError::new("speed_m_s", v, ">= 0 at every instant"));
            }
            Ok(())
        }
    }
}

/// [`Flight::new`] then [`Flight::samples`].
pub fn try_simulate_flight(cfg: &FlightConfig) -> Result<Vec<FlightSample>, ParamError> {
    Ok(Flight::new(cfg.clone())?.samples())
}

/// [`try_simulate_flight`], returning an empty vector for an invalid config.
pub fn simulate_flight(cfg: &FlightConfig) -> Vec<FlightSample> {
    try_simulate_flight(cfg).unwrap_or_default()
}

/// The flight's IMU readings as filter input: `dt` of sample k is `t_k − t_(k−1)` (sample 0
/// takes the first interval's, as `attitude run` does); the magnetometer only with `with_mag`.
pub fn imu_samples(samples: &[FlightSample], with_mag: bool) -> Vec<ImuSample<f64>> {
    samples
        .iter()
        .enumerate()
        .map(|(k, s)| ImuSample {
            dt_s: match k {
                0 => samples.get(1).map_or(f64::NAN, |n| n.t_s - s.t_s),
                _ => s.t_s - samples[k - 1].t_s,
            },
            gyr_rad_s: s.gyr_rad_s,
            acc_m_s2: Some(s.acc_m_s2),
            mag: with_mag.then_some(s.mag_ut),
        })
        .collect()
}

//! A simulated quadcopter-like flight with exact ground truth, for demos and tests.
//!
//! The truth is analytic, so it is self-consistent to machine precision:
//! - the attitude is `q_nav_body = EulerZyx(φ(t), θ(t), ψ(t)).to_quat()` with each angle a sum of
//!   smooth quintic steps ([`EulerMove`]); yaw is not wrapped internally, so full turns are fine;
//! - the body rate is derived from the angles and their analytic rates,
//!   `ω = (φ̇ − ψ̇ sin θ,  θ̇ cos φ + ψ̇ sin φ cos θ,  −θ̇ sin φ + ψ̇ cos φ cos θ)`, which is exactly
//!   `2·vec(q* ⊗ q̇)` (checked in the tests);
//! - the position is a sum of smooth quintic displacements ([`Move`]); every move starts and ends at
//!   rest, so the linear acceleration `a_nav` is smooth and integrates to zero over the flight;
//! - specific force `f_body = C_nav_bodyᵀ·(a_nav + g·ẑ)`, magnetic field
//!   `m_body = C_nav_bodyᵀ·(m_nav + disturbance(t))`.
//!
//! Frames: ENU navigation frame, FLU body axes, Hamilton quaternions (CONVENTIONS.md).
//! Sensor errors (bias, vibration, white noise) are added to the sensor outputs only, never to the
//! truth. Everything is deterministic from [`FlightConfig::seed`] ([`attitude::sim::rng::SplitMix64`] and
//! Box–Muller normals; no global state).

use anyhow::ensure;
use attitude::rotation::EulerZyx;
use attitude::sim::rng::SplitMix64;
use attitude::{Quat, Vec3};
use std::path::Path;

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

/// Motor vibration: sinusoids on the accelerometer and the gyro (sensor outputs only), one random
/// phase per axis, present while the motors run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vibration {
    /// Amplitude on each accelerometer axis, m/s².
    pub acc_amplitude_m_s2: f64,
    /// Amplitude on each gyro axis, rad/s.
    pub gyr_amplitude_rad_s: f64,
    /// Frequency, Hz (above Nyquist it aliases, as in a real IMU without anti-alias filtering).
    pub frequency_hz: f64,
    /// Motors on from this time, s.
    pub t_on_s: f64,
    /// Motors off from this time, s.
    pub t_off_s: f64,
}

/// Everything that defines a simulated flight. [`Default`] is a 90 s quadcopter flight at 200 Hz:
/// rest (0–5 s), take-off (5–9 s), hover (9–15 s), a banked right turn (35°, 180°, 15–29 s), a
/// banked left turn (−40°, 270°, 31–43 s), a fast manoeuvre (roll snaps ±60° at up to ≈ 375°/s,
/// a 30° pitch dip, a 90° yaw snap, 44–47.5 s), a dash with sustained linear acceleration (peak
/// ≈ 7 m/s², 5 s each way, 52–62 s) and the return (64–74 s), a 5 s magnetic disturbance
/// (67–72 s), landing (80–85 s) and rest. Yaw crosses ±180° twice.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightConfig {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Length of the flight, s (samples at `t = k / rate_hz` for `t ≤ duration_s`).
    pub duration_s: f64,
    /// Seed of the noise generator.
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
    /// Motor vibration.
    pub vibration: Vibration,
    /// Gravity magnitude, m/s².
    pub gravity_m_s2: f64,
    /// The Earth's field in the navigation frame `[east, north, up]`, µT.
    pub mag_nav_ut: [f64; 3],
    /// Attitude at `t = 0`: `[roll, pitch, yaw]`, rad.
    pub initial_euler_rad: [f64; 3],
    /// The attitude manoeuvres.
    pub euler_moves: Vec<EulerMove>,
    /// The displacements (the only source of linear acceleration).
    pub moves: Vec<Move>,
    /// Magnetic disturbances.
    pub mag_disturbances: Vec<MagDisturbance>,
    /// Sub-steps per sample interval for the angle increment `Δθ` (Gauss–Legendre, see
    /// [`simulate_flight`]); ≥ 1.
    pub dtheta_substeps: usize,
}

impl Default for FlightConfig {
    fn default() -> Self {
        let d = std::f64::consts::PI / 180.0;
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
            mag_nav_ut: [0.0, 20.0, -40.0],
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
            mag_disturbances: vec![MagDisturbance {
                t_start_s: 67.0,
                t_end_s: 72.0,
                ramp_s: 0.5,
                field_ut: [25.0, -10.0, 15.0],
            }],
            dtheta_substeps: 8,
        }
    }
}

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
    /// Position in the navigation frame, m (0 at `t = 0`).
    pub pos_nav_m: Vec3<f64>,
    /// Magnetic field in the navigation frame (Earth plus disturbance), µT.
    pub mag_nav_ut: Vec3<f64>,
    /// Noiseless specific force in the body frame, `C_nav_bodyᵀ·(a_nav + g·ẑ)`, m/s².
    pub specific_force_body_m_s2: Vec3<f64>,
    /// Noiseless magnetic field in the body frame, µT.
    pub mag_body_ut: Vec3<f64>,
}

/// Quintic smooth step on `u = (t − t0)/T`: value, first and second time derivatives (per unit
/// change).
fn step(t: f64, t0: f64, dur: f64) -> (f64, f64, f64) {
    if t <= t0 {
        return (0.0, 0.0, 0.0);
    }
    if t >= t0 + dur {
        return (1.0, 0.0, 0.0);
    }
    let u = (t - t0) / dur;
    let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / dur;
    let dds = (60.0 * u - 180.0 * u * u + 120.0 * u * u * u) / (dur * dur);
    (s, ds, dds)
}

/// ZYX Euler angles `[roll, pitch, yaw]` and their rates at `t_s`.
fn euler_at(cfg: &FlightConfig, t_s: f64) -> ([f64; 3], [f64; 3]) {
    let mut a = cfg.initial_euler_rad;
    let mut r = [0.0; 3];
    for m in &cfg.euler_moves {
        let (s, ds, _) = step(t_s, m.t_start_s, m.duration_s);
        let d = [m.d_roll_rad, m.d_pitch_rad, m.d_yaw_rad];
        for i in 0..3 {
            a[i] += d[i] * s;
            r[i] += d[i] * ds;
        }
    }
    (a, r)
}

/// The body rate from the ZYX angles and their rates.
fn omega_from_euler([roll, pitch, _]: [f64; 3], [droll, dpitch, dyaw]: [f64; 3]) -> Vec3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    Vec3::new(
        droll - dyaw * sp,
        dpitch * cr + dyaw * sr * cp,
        -dpitch * sr + dyaw * cr * cp,
    )
}

/// The exact body rate at `t_s`, rad/s (the same as [`truth_at`]`.omega_body_rad_s`, cheaper).
pub fn omega_at(cfg: &FlightConfig, t_s: f64) -> Vec3<f64> {
    let (a, r) = euler_at(cfg, t_s);
    omega_from_euler(a, r)
}

/// The exact truth at time `t_s` (any real `t_s`; before 0 the vehicle is at its initial state).
pub fn truth_at(cfg: &FlightConfig, t_s: f64) -> Truth {
    let (angles, rates) = euler_at(cfg, t_s);
    let [roll, pitch, yaw] = angles;
    let q = EulerZyx::new(roll, pitch, yaw).to_quat();
    let omega = omega_from_euler(angles, rates);

    let mut pos = Vec3::zeros();
    let mut acc = Vec3::zeros();
    for m in &cfg.moves {
        let (s, _, dds) = step(t_s, m.t_start_s, m.duration_s);
        let d = Vec3::from(m.d_pos_m);
        pos += d * s;
        acc += d * dds;
    }

    let mut mag_nav = Vec3::from(cfg.mag_nav_ut);
    for md in &cfg.mag_disturbances {
        let ramp = md.ramp_s.max(1e-9);
        let (up, _, _) = step(t_s, md.t_start_s, ramp);
        let (down, _, _) = step(t_s, md.t_end_s - ramp, ramp);
        mag_nav += Vec3::from(md.field_ut) * (up - down);
    }

    let f_nav = acc + Vec3::new(0.0, 0.0, cfg.gravity_m_s2);
    Truth {
        q_nav_body: q,
        omega_body_rad_s: omega,
        acc_nav_m_s2: acc,
        pos_nav_m: pos,
        mag_nav_ut: mag_nav,
        specific_force_body_m_s2: q.inverse_transform_vector(&f_nav),
        mag_body_ut: q.inverse_transform_vector(&mag_nav),
    }
}

/// 3-point Gauss–Legendre nodes on [−1, 1] and weights: exact for polynomials up to degree 5.
const GL3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// `∫ ω_true dt` over `[a, b]`: `substeps` sub-intervals, 3-point Gauss–Legendre on each.
fn integrate_omega(cfg: &FlightConfig, a: f64, b: f64, substeps: usize) -> Vec3<f64> {
    let n = substeps.max(1);
    let h = (b - a) / n as f64;
    let mut sum = Vec3::zeros();
    for i in 0..n {
        let mid = a + (i as f64 + 0.5) * h;
        for (x, w) in GL3 {
            sum += omega_at(cfg, mid + 0.5 * h * x) * (w * 0.5 * h);
        }
    }
    sum
}

impl FlightConfig {
    /// Checks the parameters (finite, positive rate and duration, at most 10⁸ samples, moves with
    /// positive durations).
    pub fn validate(&self) -> anyhow::Result<()> {
        ensure!(
            self.rate_hz.is_finite() && self.rate_hz > 0.0,
            "rate_hz must be finite and > 0, got {}",
            self.rate_hz
        );
        ensure!(
            self.duration_s.is_finite() && self.duration_s >= 0.0,
            "duration_s must be finite and ≥ 0, got {}",
            self.duration_s
        );
        ensure!(
            self.duration_s * self.rate_hz <= 1e8,
            "too many samples: {} s at {} Hz",
            self.duration_s,
            self.rate_hz
        );
        let scalars = [
            self.gyro_noise_rad_s,
            self.acc_noise_m_s2,
            self.mag_noise_ut,
            self.gravity_m_s2,
            self.vibration.acc_amplitude_m_s2,
            self.vibration.gyr_amplitude_rad_s,
            self.vibration.frequency_hz,
            self.vibration.t_on_s,
            self.vibration.t_off_s,
        ];
        ensure!(
            scalars.iter().all(|x| x.is_finite())
                && self.gyro_bias_rad_s.iter().all(|x| x.is_finite())
                && self.mag_nav_ut.iter().all(|x| x.is_finite())
                && self.initial_euler_rad.iter().all(|x| x.is_finite()),
            "non-finite flight parameter"
        );
        ensure!(
            self.gyro_noise_rad_s >= 0.0 && self.acc_noise_m_s2 >= 0.0 && self.mag_noise_ut >= 0.0,
            "noise standard deviations must be ≥ 0"
        );
        for m in &self.euler_moves {
            ensure!(
                m.duration_s > 0.0
                    && m.duration_s.is_finite()
                    && m.t_start_s.is_finite()
                    && [m.d_roll_rad, m.d_pitch_rad, m.d_yaw_rad]
                        .iter()
                        .all(|x| x.is_finite()),
                "invalid attitude move {m:?}"
            );
        }
        for m in &self.moves {
            ensure!(
                m.duration_s > 0.0
                    && m.duration_s.is_finite()
                    && m.t_start_s.is_finite()
                    && m.d_pos_m.iter().all(|x| x.is_finite()),
                "invalid move {m:?}"
            );
        }
        for d in &self.mag_disturbances {
            ensure!(
                [d.t_start_s, d.t_end_s, d.ramp_s]
                    .iter()
                    .all(|x| x.is_finite())
                    && d.ramp_s >= 0.0
                    && d.t_end_s >= d.t_start_s + 2.0 * d.ramp_s
                    && d.field_ut.iter().all(|x| x.is_finite()),
                "invalid magnetic disturbance {d:?}"
            );
        }
        Ok(())
    }
}

/// Simulates the flight: samples at `t_k = k / rate_hz`, `0 ≤ t_k ≤ duration_s`.
///
/// Per sample: `gyr = ω_true + bias + vibration + n_g`, `acc = f_body + vibration + n_a`,
/// `mag = m_body + n_m` (white Gaussian `n`, per-sample standard deviations from the config), and
/// `Δθ = ∫(ω_true + bias + vibration) dt + n_g·dt` over `[t_k − dt, t_k]`, with the true-rate
/// integral by 3-point Gauss–Legendre on `dtheta_substeps` sub-intervals (error far below 1e-12 rad
/// for the default flight) and the vibration integrated in closed form.
///
/// Returns an error for an invalid config (see [`FlightConfig::validate`]).
pub fn try_simulate_flight(cfg: &FlightConfig) -> anyhow::Result<Vec<FlightSample>> {
    cfg.validate()?;
    let dt = 1.0 / cfg.rate_hz;
    let n = (cfg.duration_s * cfg.rate_hz + 1e-9).floor() as usize + 1;
    let mut rng = SplitMix64::new(cfg.seed);
    let tau = std::f64::consts::TAU;
    // Random vibration phases, one per axis and sensor.
    let ph_acc: [f64; 3] = std::array::from_fn(|_| tau * rng.uniform());
    let ph_gyr: [f64; 3] = std::array::from_fn(|_| tau * rng.uniform());
    let vib = cfg.vibration;
    let wv = tau * vib.frequency_hz;
    let on = |t: f64| t >= vib.t_on_s && t < vib.t_off_s;
    let bias = Vec3::from(cfg.gyro_bias_rad_s);

    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let tr = truth_at(cfg, t);
        let mut vib_acc = Vec3::zeros();
        let mut vib_gyr = Vec3::zeros();
        let mut vib_gyr_int = Vec3::zeros();
        if on(t) {
            for i in 0..3 {
                vib_acc[i] = vib.acc_amplitude_m_s2 * (wv * t + ph_acc[i]).sin();
                vib_gyr[i] = vib.gyr_amplitude_rad_s * (wv * t + ph_gyr[i]).sin();
            }
        }
        // Closed-form ∫ A sin(w s + φ) ds over the part of [t − dt, t] where the motors run.
        let a = (t - dt).max(vib.t_on_s);
        let b = t.min(vib.t_off_s);
        if b > a && wv > 0.0 {
            for i in 0..3 {
                vib_gyr_int[i] = vib.gyr_amplitude_rad_s
                    * ((wv * a + ph_gyr[i]).cos() - (wv * b + ph_gyr[i]).cos())
                    / wv;
            }
        } else if b > a {
            for i in 0..3 {
                vib_gyr_int[i] = vib.gyr_amplitude_rad_s * ph_gyr[i].sin() * (b - a);
            }
        }
        let n_g = rng.normal3(cfg.gyro_noise_rad_s);
        let n_a = rng.normal3(cfg.acc_noise_m_s2);
        let n_m = rng.normal3(cfg.mag_noise_ut);
        let dtheta_true = integrate_omega(cfg, t - dt, t, cfg.dtheta_substeps);
        out.push(FlightSample {
            t_s: t,
            gyr_rad_s: tr.omega_body_rad_s + bias + vib_gyr + n_g,
            acc_m_s2: tr.specific_force_body_m_s2 + vib_acc + n_a,
            mag_ut: tr.mag_body_ut + n_m,
            q_nav_body_true: tr.q_nav_body,
            dtheta_rad: dtheta_true + bias * dt + vib_gyr_int + n_g * dt,
        });
    }
    Ok(out)
}

/// [`try_simulate_flight`], returning an empty vector for an invalid config.
pub fn simulate_flight(cfg: &FlightConfig) -> Vec<FlightSample> {
    try_simulate_flight(cfg).unwrap_or_default()
}

/// The CSV header of [`write_csv`] (FORMAT.md columns, plus the angle increments).
pub const CSV_HEADER: [&str; 17] = [
    "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "q_w",
    "q_x", "q_y", "q_z", "dth_x", "dth_y", "dth_z",
];

/// The flight's sensor readings as filter input: `dt` of sample k is `t_k − t_(k−1)` (sample 0
/// takes the first interval's, as `attitude run` does); the magnetometer only with `with_mag`.
pub fn imu_samples(
    samples: &[FlightSample],
    with_mag: bool,
) -> Vec<attitude::filter::ImuSample<f64>> {
    samples
        .iter()
        .enumerate()
        .map(|(k, s)| attitude::filter::ImuSample {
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

/// Writes the samples as CSV (FORMAT.md columns `t, gyr_*, acc_*, mag_*, q_w..q_z, dth_*`), every
/// value with full `f64` precision (shortest round-trip representation).
pub fn write_csv(samples: &[FlightSample], path: &Path) -> anyhow::Result<()> {
    // The project's one writer: full precision, gzip by name, atomic.
    let mut w = crate::io::CsvWriter::create(path, &CSV_HEADER)?;
    let mut row: Vec<f64> = Vec::with_capacity(CSV_HEADER.len());
    for s in samples {
        row.clear();
        row.push(s.t_s);
        for v in [&s.gyr_rad_s, &s.acc_m_s2, &s.mag_ut] {
            row.extend(v.iter());
        }
        row.extend(attitude::rotation::quat_to_wxyz(&s.q_nav_body_true));
        row.extend(s.dtheta_rad.iter());
        w.write_row(&row)?;
    }
    w.finish()
}

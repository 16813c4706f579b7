//! Fault scenarios with exact truth: the glitches, limits and gaps of real IMU logs, injected
//! into a motion known in closed form (issue 8's list).
//!
//! Every scenario is a seeded, allocation-free stream of [`FaultRow`]s — time stamp, gyro,
//! accelerometer, magnetometer and the true `q_nav_body` — at any sample rate. The true sample
//! times are `t_k = k/R`; the time stamps equal them except in [`Scenario::JitterDrop`].
//!
//! **Sensor model.** The gyro row `k` is the mean rate over the sensor's own interval
//! `(t_k − 1/R, t_k]` (as an integrating MEMS gyro with its decimation filter reports it): the
//! exact increment over `1/R` where the motion has one in closed form (fixed-axis spin, coning),
//! else the rate at the interval's midpoint (error `O(R⁻³)` per step). A filter that holds the
//! row's rate over its `dt` therefore integrates exactly when no row is missing. The specific
//! force is `f_B = C_BN·(a_N + g·ẑ)` (`g` = [`GRAVITY_M_S2`]), the field `m_B = C_BN·m_N`
//! ([`MAG_ENU_UT`]); white noise (gyro 0.003 rad/s, acc 0.03 m/s², mag 0.3 µT, per sample) and
//! a constant gyro bias of norm 0.3 °/s (1.3 °/s in [`Scenario::StaticBias`]) along `(0.6, −0.48, 0.64)` are added.
//!
//! **Base motion** (unless the scenario says otherwise): ZYX Euler angles
//! `φ = 30° sin(2π·0.23t)`, `θ = 20° sin(2π·0.17t + 0.5)`, `ψ = 40° + 60° sin(2π·0.11t)`, body
//! rate from the Euler-rate kinematics
//!
//! ```text
//! ω_x = φ̇ − ψ̇ sin θ,  ω_y = θ̇ cos φ + ψ̇ sin φ cos θ,  ω_z = −θ̇ sin φ + ψ̇ cos φ cos θ
//! ```
//!
//! (rates up to ~0.9 rad/s, tilts up to ~36°), after [`REST_START_S`] at rest and a 2 s smooth
//! start. Faults start at [`FAULT_TIME_S`].
//!
//! The targets a filter is held to on each scenario (time windows with error limits) are test
//! policy, not part of the simulation: `crates/attitude/tests/support/fault_targets.rs`, which
//! the tests (`filter_faults.rs`) and the table of `docs/robustness.md` (`attitude-bench`'s
//! `robustness`) share.

use super::rng::SplitMix64;
use super::{Coning, Motion, GRAVITY_M_S2, MAG_ENU_UT};
use crate::rotation::{quat_from_rotvec, EulerZyx};
use crate::{Quat, Real, Vec3};

/// When the (first) fault of a scenario happens, s after the start.
pub const FAULT_TIME_S: f64 = 10.0;
/// Gyro full scale assumed by the scenarios (the [`SensorLimits`](crate::filter::SensorLimits)
/// default), rad/s.
pub const GYR_FULL_SCALE_RAD_S: f64 = 2000.0 * core::f64::consts::PI / 180.0;

/// The sensor a single-sample fault hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// Gyroscope.
    Gyr,
    /// Accelerometer.
    Acc,
    /// Magnetometer.
    Mag,
}

/// The value a single-sample fault writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bad {
    /// NaN in every axis.
    Nan,
    /// `+∞` in every axis.
    Inf,
    /// `−∞` in every axis.
    NegInf,
    /// The zero vector.
    Zero,
    /// `10⁶` in the x axis (far beyond any full scale).
    Huge,
}

/// The fault scenarios. Names (for the CLI) are [`Scenario::name`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// The base motion without faults (the reference row of the table).
    Clean,
    /// Three gyro rows of 60 rad/s on x (beyond the 2000 °/s full scale: an SPI glitch; the true
    /// motion is unchanged).
    GyrOverrangeBurst,
    /// One row of one sensor replaced by a bad value.
    Single(Sensor, Bad),
    /// Three accelerometer rows with every sign flipped (`−f`).
    AccSignFlip3,
    /// Three accelerometer rows of a sensor read upside down (rotated 180° about x: `y, z`
    /// negated).
    AccUpsideDown3,
    /// No magnetometer for 15 s (NaN cells from [`FAULT_TIME_S`]).
    MagMissing,
    /// One row whose every cell, time stamp included, is NaN.
    NanRow,
    /// Time stamps jittered by up to ±30 % of the step (each stamp moved by up to ±15 %), and
    /// 3 % of the rows dropped at random (the true sample times stay regular).
    JitterDrop,
    /// No rows for 0.25 s during the motion.
    Gap,
    /// Three 3 s bursts of linear acceleration (2.5 m/s² horizontal plus 2 m/s² vertical, with
    /// 0.3 s raised-cosine edges) at 10, 20 and 30 s: |f| and the direction of f change.
    AccBursts,
    /// 4 s of a specific force of unchanged norm `g` turned 15° from the vertical (a direction
    /// change that the gyro does not confirm, invisible to a norm test), 0.3 s edges.
    AccBurstNormG,
    /// Rest, a spin about a fixed tilted axis up to 1900 °/s (1 s ramp, 2 s hold, 1 s ramp
    /// down), then rest; exact gyro increments.
    FastSpin,
    /// A flip about the body x axis at up to 50 rad/s (0.1 s ramps, 0.1 s hold) during the
    /// motion: the gyro clips at its 2000 °/s full scale, so the attitude after it is off by
    /// tens of degrees for any filter. Not one of the issue's targets; shows the recovery.
    GyrClippedFlip,
    /// Classical coning (half angle 10°, 1 Hz) with accelerometer vibration (1.5 m/s² at 37 Hz
    /// plus 0.5 m/s² at 81 Hz, below Nyquist folded) and 3× the accelerometer noise.
    ConingVibration,
    /// A static, tilted sensor with a gyro bias of 1.3 °/s (norm).
    StaticBias,
}

const SENSORS: [Sensor; 3] = [Sensor::Gyr, Sensor::Acc, Sensor::Mag];
const BADS: [Bad; 5] = [Bad::Nan, Bad::Inf, Bad::NegInf, Bad::Zero, Bad::Huge];
/// Start times of the [`Scenario::AccBursts`] bursts, s (each 3 s long).
pub const ACC_BURST_STARTS_S: [f64; 3] = [10.0, 20.0, 30.0];
pub(super) const ACC_BURST_LEN_S: f64 = 3.0;
pub(super) const NORM_G_BURST_LEN_S: f64 = 4.0;
const BURST_EDGE_S: f64 = 0.3;
/// Length of the [`Scenario::Gap`] data gap, s.
pub const GAP_LEN_S: f64 = 0.25;
/// The base motion begins after this long at rest, s (a device switched on and left still, as
/// every BROAD trial begins).
pub const REST_START_S: f64 = 3.0;
/// [`Scenario::FastSpin`]: start of the spin, s.
pub const SPIN_START_S: f64 = 5.0;
/// [`Scenario::FastSpin`]: length of each rate ramp, s.
pub const SPIN_RAMP_S: f64 = 1.0;
/// [`Scenario::FastSpin`]: time at the top rate, s.
pub const SPIN_HOLD_S: f64 = 2.0;
pub(super) const SPIN_MAX_RAD_S: f64 = 1900.0 * core::f64::consts::PI / 180.0;
const SPIN: (f64, f64, f64, f64) = (SPIN_START_S, SPIN_RAMP_S, SPIN_HOLD_S, SPIN_MAX_RAD_S);
/// The clipped flip: from [`FAULT_TIME_S`], 0.1 s ramps, 0.1 s at 50 rad/s (4 full turns
/// minus a little: 10 rad).
const FLIP: (f64, f64, f64, f64) = (FAULT_TIME_S, 0.1, 0.1, 50.0);

impl Scenario {
    /// Every scenario, in table order.
    pub fn all() -> impl Iterator<Item = Scenario> {
        let head = [
            Scenario::Clean,
            Scenario::GyrOverrangeBurst,
            Scenario::AccSignFlip3,
            Scenario::AccUpsideDown3,
            Scenario::NanRow,
        ];
        let singles = SENSORS
            .into_iter()
            .flat_map(|s| BADS.into_iter().map(move |b| Scenario::Single(s, b)));
        let tail = [
            Scenario::MagMissing,
            Scenario::JitterDrop,
            Scenario::Gap,
            Scenario::AccBursts,
            Scenario::AccBurstNormG,
            Scenario::FastSpin,
            Scenario::GyrClippedFlip,
            Scenario::ConingVibration,
            Scenario::StaticBias,
        ];
        head.into_iter().chain(singles).chain(tail)
    }

    /// The CLI name, e.g. `gyr-overrange-burst`, `acc-nan`, `mag-huge`.
    pub fn name(&self) -> &'static str {
        use Bad::*;
        use Sensor::*;
        match self {
            Scenario::Clean => "clean",
            Scenario::GyrOverrangeBurst => "gyr-overrange-burst",
            Scenario::Single(s, b) => match (s, b) {
                (Gyr, Nan) => "gyr-nan",
                (Gyr, Inf) => "gyr-inf",
                (Gyr, NegInf) => "gyr-neginf",
                (Gyr, Zero) => "gyr-zero",
                (Gyr, Huge) => "gyr-huge",
                (Acc, Nan) => "acc-nan",
                (Acc, Inf) => "acc-inf",
                (Acc, NegInf) => "acc-neginf",
                (Acc, Zero) => "acc-zero",
                (Acc, Huge) => "acc-huge",
                (Mag, Nan) => "mag-nan",
                (Mag, Inf) => "mag-inf",
                (Mag, NegInf) => "mag-neginf",
                (Mag, Zero) => "mag-zero",
                (Mag, Huge) => "mag-huge",
            },
            Scenario::AccSignFlip3 => "acc-sign-flip3",
            Scenario::AccUpsideDown3 => "acc-upside-down3",
            Scenario::MagMissing => "mag-missing",
            Scenario::NanRow => "nan-row",
            Scenario::JitterDrop => "jitter-drop",
            Scenario::Gap => "gap",
            Scenario::AccBursts => "acc-bursts",
            Scenario::AccBurstNormG => "acc-burst-norm-g",
            Scenario::FastSpin => "fast-spin",
            Scenario::GyrClippedFlip => "gyr-clipped-flip",
            Scenario::ConingVibration => "coning-vibration",
            Scenario::StaticBias => "static-bias",
        }
    }

    /// The scenario called `name` ([`Scenario::name`]).
    pub fn from_name(name: &str) -> Option<Scenario> {
        Scenario::all().find(|s| s.name() == name)
    }

    /// Length of the simulated log, s.
    pub fn duration_s(&self) -> f64 {
        match self {
            Scenario::AccBursts => 40.0,
            Scenario::StaticBias => 60.0,
            Scenario::FastSpin => 20.0,
            _ => 30.0,
        }
    }

    /// A single- or few-sample fault (the "every sample from 3 s" target applies).
    pub fn is_few_sample(&self) -> bool {
        matches!(
            self,
            Scenario::GyrOverrangeBurst
                | Scenario::Single(..)
                | Scenario::AccSignFlip3
                | Scenario::AccUpsideDown3
                | Scenario::NanRow
        )
    }

    /// The rows of this scenario at `rate_hz` (seeded: the same rows every time).
    pub fn rows<T: Real>(&self, rate_hz: f64) -> FaultRows<T> {
        let n = if rate_hz.is_finite() && rate_hz > 0.0 {
            (self.duration_s() * rate_hz + 1e-9) as u64 + 1
        } else {
            0
        };
        FaultRows {
            scenario: *self,
            rate_hz,
            k: 0,
            n,
            rng: SplitMix64::new(0x5eed_0008 ^ (rate_hz.to_bits())),
            _t: core::marker::PhantomData,
        }
    }
}

/// One row of a scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultRow<T: Real> {
    /// The time stamp written to the log, s (NaN in [`Scenario::NanRow`]'s bad row).
    pub t_s: T,
    /// The true sample time, s (the truth belongs to it).
    pub t_true_s: T,
    /// Gyro, rad/s, body frame.
    pub gyr_rad_s: Vec3<T>,
    /// Specific force, m/s², body frame.
    pub acc_m_s2: Vec3<T>,
    /// Magnetic field, µT, body frame.
    pub mag_ut: Vec3<T>,
    /// The true attitude `q_nav_body` (ENU).
    pub q_nav_body: Quat<T>,
    /// This row carries an injected fault.
    pub faulty: bool,
}

/// The stream of a scenario's rows ([`Scenario::rows`]); dropped rows are not produced.
#[derive(Clone, Debug)]
pub struct FaultRows<T> {
    scenario: Scenario,
    rate_hz: f64,
    k: u64,
    n: u64,
    rng: SplitMix64,
    _t: core::marker::PhantomData<T>,
}

/// The wandering motion's parameters: ZYX Euler angles `φ = A_φ sin(2π f_φ t + p_φ)`,
/// `θ = A_θ sin(2π f_θ t + p_θ)`, `ψ = ψ₀ + A_ψ sin(2π f_ψ t + p_ψ)` (amplitudes and `ψ₀` in
/// degrees, frequencies in Hz, phases in rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wander {
    /// `A_φ, f_φ, p_φ`.
    pub roll: (f64, f64, f64),
    /// `A_θ, f_θ, p_θ`.
    pub pitch: (f64, f64, f64),
    /// `ψ₀`, degrees.
    pub yaw0_deg: f64,
    /// `A_ψ, f_ψ, p_ψ`.
    pub yaw: (f64, f64, f64),
}

impl Wander {
    /// The catalogue's base motion (the module documentation's).
    pub const CATALOGUE: Wander = Wander {
        roll: (30.0, 0.23, 0.0),
        pitch: (20.0, 0.17, 0.5),
        yaw0_deg: 40.0,
        yaw: (60.0, 0.11, 0.0),
    };

    /// Truth and body rate at `t` (the Euler-rate kinematics of the module documentation).
    pub fn at<T: Real>(&self, t: T) -> (Quat<T>, Vec3<T>) {
        let deg = T::lit(core::f64::consts::PI / 180.0);
        let w = |f: f64| T::two_pi() * T::lit(f);
        let (ar, wr, pr) = (
            T::lit(self.roll.0) * deg,
            w(self.roll.1),
            T::lit(self.roll.2),
        );
        let (ap, wp, pp) = (
            T::lit(self.pitch.0) * deg,
            w(self.pitch.1),
            T::lit(self.pitch.2),
        );
        let (ay, wy, py) = (T::lit(self.yaw.0) * deg, w(self.yaw.1), T::lit(self.yaw.2));
        let phi = ar * (wr * t + pr).sin();
        let dphi = ar * wr * (wr * t + pr).cos();
        let theta = ap * (wp * t + pp).sin();
        let dtheta = ap * wp * (wp * t + pp).cos();
        let psi = T::lit(self.yaw0_deg) * deg + ay * (wy * t + py).sin();
        let dpsi = ay * wy * (wy * t + py).cos();
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let rate = Vec3::new(
            dphi - dpsi * st,
            dtheta * cf + dpsi * sf * ct,
            -dtheta * sf + dpsi * cf * ct,
        );
        (EulerZyx::new(phi, theta, psi).to_quat(), rate)
    }
}

/// The base motion: truth and body rate at `t`.
fn wander<T: Real>(t: T) -> (Quat<T>, Vec3<T>) {
    Wander::CATALOGUE.at(t)
}

/// The base motion starts at rest: time warp `s(t)` with `ṡ = 0` for `t < T₀`, a raised-cosine
/// ramp of `ṡ` to 1 over `T₁`, then `ṡ = 1` (`T₀` = [`REST_START_S`], `T₁` = 2 s). Returns
/// `(s, ṡ)`.
fn start_warp(t: f64) -> (f64, f64) {
    use core::f64::consts::PI;
    let (t0, t1) = (REST_START_S, 2.0);
    let x = t - t0;
    if x <= 0.0 {
        (0.0, 0.0)
    } else if x < t1 {
        let a = PI * x / t1;
        (
            0.5 * (x - t1 / PI * <f64 as nalgebra::ComplexField>::sin(a)),
            0.5 - 0.5 * cos_f64(a),
        )
    } else {
        (0.5 * t1 + (x - t1), 1.0)
    }
}

/// Smooth 0 → 1 → 0 window of length `len` starting at `t0` with raised-cosine edges.
pub(super) fn burst_window(t: f64, t0: f64, len: f64) -> f64 {
    let e = BURST_EDGE_S;
    let x = t - t0;
    if x <= 0.0 || x >= len {
        0.0
    } else if x < e {
        0.5 - 0.5 * cos_f64(core::f64::consts::PI * x / e)
    } else if x > len - e {
        0.5 - 0.5 * cos_f64(core::f64::consts::PI * (len - x) / e)
    } else {
        1.0
    }
}

pub(super) fn cos_f64(x: f64) -> f64 {
    <f64 as nalgebra::ComplexField>::cos(x)
}

/// Spin angle about the fixed axis at `t` for the profile `(t0, T_r, T_h, Ω)`: smooth
/// (raised-cosine rate) ramps of `T_r`, so the rate is `ω(t) = Ω·(1 − cos(π(t − t0)/T_r))/2` on
/// the way up, a hold of `T_h` at `Ω`, the mirrored ramp down; the angle is the rate's integral
/// in closed form.
pub(super) fn spin_angle(t: f64, (t0, tr, th, w): (f64, f64, f64, f64)) -> f64 {
    use core::f64::consts::PI;
    // ∫ Ω(1 − cos(πx/T))/2 dx = Ω/2·(x − T/π·sin(πx/T))
    let ramp = |x: f64| 0.5 * w * (x - tr / PI * <f64 as nalgebra::ComplexField>::sin(PI * x / tr));
    let full = ramp(tr);
    let x = t - t0;
    if x <= 0.0 {
        0.0
    } else if x < tr {
        ramp(x)
    } else if x < tr + th {
        full + w * (x - tr)
    } else if x < 2.0 * tr + th {
        // The ramp down mirrors the ramp up.
        2.0 * full + w * th - ramp(2.0 * tr + th - x)
    } else {
        2.0 * full + w * th
    }
}

impl<T: Real> FaultRows<T> {
    /// Truth, the gyro row (mean rate over `(t − dt, t]`, without bias and noise) and the
    /// nav-frame linear acceleration, for the true time `t`.
    fn motion(&self, t: f64, dt: f64) -> (Quat<T>, Vec3<T>, Vec3<T>) {
        let deg = core::f64::consts::PI / 180.0;
        let zero = Vec3::zeros();
        match self.scenario {
            Scenario::FastSpin | Scenario::StaticBias => {
                // A tilted resting attitude; the spin axis is fixed in body and nav frame.
                let q0 = EulerZyx::new(T::lit(12.0 * deg), T::lit(-8.0 * deg), T::lit(30.0 * deg))
                    .to_quat();
                if self.scenario == Scenario::StaticBias {
                    return (q0, zero, zero);
                }
                let axis = Vec3::new(T::lit(0.3), T::lit(-0.2), T::lit(0.93)).normalize();
                let a1 = spin_angle(t, SPIN);
                let a0 = spin_angle(t - dt, SPIN);
                let q = q0 * quat_from_rotvec(&(axis * T::lit(a1)));
                (q, axis * T::lit((a1 - a0) / dt), zero)
            }
            Scenario::GyrClippedFlip => {
                // The wander motion with a fast flip about the body x axis inserted.
                let (s1, _) = start_warp(t);
                let (s_mid, ds_mid) = start_warp(t - 0.5 * dt);
                let (qw, _) = wander(T::lit(s1));
                let (_, w_mid) = wander(T::lit(s_mid));
                let a1 = spin_angle(t, FLIP);
                let a0 = spin_angle(t - dt, FLIP);
                // q = W(s) ⊗ Rx(a): body rate = Rx(−a)·ω_W + ẋ·a-rate (the flip is innermost).
                let rx = quat_from_rotvec(&(Vec3::x() * T::lit(0.5 * (a0 + a1))));
                let w =
                    rx.inverse() * (w_mid * T::lit(ds_mid)) + Vec3::x() * T::lit((a1 - a0) / dt);
                (qw * quat_from_rotvec(&(Vec3::x() * T::lit(a1))), w, zero)
            }
            Scenario::ConingVibration => {
                let c = Coning {
                    half_angle_rad: T::lit(10.0 * deg),
                    freq_hz: T::one(),
                };
                let tt = T::lit(t);
                let inc = c.increment_body(T::lit(t - dt), tt);
                (c.attitude(tt), inc / T::lit(dt), zero)
            }
            _ => {
                // Rest, then the wander motion started smoothly: q(t) = W(s(t)), ω = ω_W(s)·ṡ.
                let (s1, _) = start_warp(t);
                let (s_mid, ds_mid) = start_warp(t - 0.5 * dt);
                let (q, _) = wander(T::lit(s1));
                let (_, w_mid) = wander(T::lit(s_mid));
                let w_mid = w_mid * T::lit(ds_mid);
                let a = match self.scenario {
                    Scenario::AccBursts => {
                        let s: f64 = ACC_BURST_STARTS_S
                            .iter()
                            .map(|&t0| burst_window(t, t0, ACC_BURST_LEN_S))
                            .sum();
                        Vec3::new(
                            T::lit(2.5 * 0.8 * s),
                            T::lit(2.5 * 0.6 * s),
                            T::lit(2.0 * s),
                        )
                    }
                    Scenario::AccBurstNormG => {
                        // f_N = g·(sin β, 0, cos β) with β ramping to 15°: a = f_N − g·ẑ.
                        let b = 15.0 * deg * burst_window(t, FAULT_TIME_S, NORM_G_BURST_LEN_S);
                        let (sb, cb) = (<f64 as nalgebra::ComplexField>::sin(b), cos_f64(b));
                        Vec3::new(
                            T::lit(GRAVITY_M_S2 * sb),
                            T::zero(),
                            T::lit(GRAVITY_M_S2 * (cb - 1.0)),
                        )
                    }
                    _ => zero,
                };
                (q, w_mid, a)
            }
        }
    }
}

impl<T: Real> Iterator for FaultRows<T> {
    type Item = FaultRow<T>;

    fn next(&mut self) -> Option<FaultRow<T>> {
        let deg = core::f64::consts::PI / 180.0;
        loop {
            if self.k >= self.n {
                return None;
            }
            let k = self.k;
            self.k += 1;
            let dt = 1.0 / self.rate_hz;
            let t = k as f64 * dt;
            // Rounded to the nearest row (`f64::round` is not in `core`; the product is ≥ 0).
            let k_fault = (FAULT_TIME_S * self.rate_hz + 0.5) as u64;
            let sc = self.scenario;

            // Random draws happen in the same order for every row (dropped or not).
            let jitter = (self.rng.uniform_01() - 0.5) * 0.3;
            let drop = self.rng.uniform_01() < 0.03;
            let acc_sigma = if sc == Scenario::ConingVibration {
                0.09
            } else {
                0.03
            };
            let n_gyr: Vec3<T> = self.rng.normal3_in(0.003);
            let n_acc: Vec3<T> = self.rng.normal3_in(acc_sigma);
            let n_mag: Vec3<T> = self.rng.normal3_in(0.3);

            if sc == Scenario::JitterDrop && drop && k > 0 {
                continue;
            }
            if sc == Scenario::Gap && t > FAULT_TIME_S && t < FAULT_TIME_S + GAP_LEN_S - 1e-9 {
                continue;
            }

            let (q, w, a_nav) = self.motion(t, dt);
            let bias_deg_s = if sc == Scenario::StaticBias { 1.3 } else { 0.3 };
            let bias =
                Vec3::new(T::lit(0.6), T::lit(-0.48), T::lit(0.64)) * T::lit(bias_deg_s * deg);
            let mut gyr = w + bias + n_gyr;
            let fs = T::lit(GYR_FULL_SCALE_RAD_S);
            let clipped = gyr.iter().any(|c| c.abs() > fs);
            if clipped {
                gyr = gyr.map(|c| c.max(-fs).min(fs));
            }
            let f_nav = a_nav + Vec3::z() * T::lit(GRAVITY_M_S2);
            let mut acc = q.inverse() * f_nav + n_acc;
            if sc == Scenario::ConingVibration {
                let tt = T::lit(t);
                let v1 = (T::two_pi() * T::lit(37.0) * tt).sin() * T::lit(1.5);
                let v2 = (T::two_pi() * T::lit(81.0) * tt).sin() * T::lit(0.5);
                acc += Vec3::new(v1, v2, v1 * T::lit(0.5) + v2);
            }
            let m_nav = Vec3::new(
                T::lit(MAG_ENU_UT[0]),
                T::lit(MAG_ENU_UT[1]),
                T::lit(MAG_ENU_UT[2]),
            );
            let mut row = FaultRow {
                t_s: T::lit(t),
                t_true_s: T::lit(t),
                gyr_rad_s: gyr,
                acc_m_s2: acc,
                mag_ut: q.inverse() * m_nav + n_mag,
                q_nav_body: q,
                faulty: clipped,
            };
            if sc == Scenario::JitterDrop && k > 0 {
                row.t_s = T::lit(t + jitter * dt);
            }
            let nan = Vec3::repeat(T::lit(f64::NAN));
            let few = |n: u64| k >= k_fault && k < k_fault + n;
            match sc {
                Scenario::GyrOverrangeBurst if few(3) => {
                    row.gyr_rad_s.x = T::lit(60.0);
                    row.faulty = true;
                }
                Scenario::Single(s, bad) if few(1) => {
                    let v = match bad {
                        Bad::Nan => nan,
                        Bad::Inf => Vec3::repeat(T::lit(f64::INFINITY)),
                        Bad::NegInf => Vec3::repeat(T::lit(f64::NEG_INFINITY)),
                        Bad::Zero => Vec3::zeros(),
                        Bad::Huge => Vec3::new(T::lit(1e6), T::zero(), T::zero()),
                    };
                    match s {
                        Sensor::Gyr if bad == Bad::Huge => row.gyr_rad_s.x = v.x,
                        Sensor::Acc if bad == Bad::Huge => row.acc_m_s2.x = v.x,
                        Sensor::Mag if bad == Bad::Huge => row.mag_ut.x = v.x,
                        Sensor::Gyr => row.gyr_rad_s = v,
                        Sensor::Acc => row.acc_m_s2 = v,
                        Sensor::Mag => row.mag_ut = v,
                    }
                    row.faulty = true;
                }
                Scenario::AccSignFlip3 if few(3) => {
                    row.acc_m_s2 = -row.acc_m_s2;
                    row.faulty = true;
                }
                Scenario::AccUpsideDown3 if few(3) => {
                    row.acc_m_s2.y = -row.acc_m_s2.y;
                    row.acc_m_s2.z = -row.acc_m_s2.z;
                    row.faulty = true;
                }
                Scenario::MagMissing if (FAULT_TIME_S..FAULT_TIME_S + 15.0).contains(&t) => {
                    row.mag_ut = nan;
                    row.faulty = true;
                }
                Scenario::NanRow if few(1) => {
                    row.t_s = T::lit(f64::NAN);
                    row.gyr_rad_s = nan;
                    row.acc_m_s2 = nan;
                    row.mag_ut = nan;
                    row.faulty = true;
                }
                _ => {}
            }
            return Some(row);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::error_angle;

    /// The Euler-rate kinematics of the base motion agree with the derivative of its attitude:
    /// `ω ≈ 2·vec(q* ⊗ q̇)` by central differences.
    #[test]
    fn wander_rate_is_the_attitude_derivative() {
        for i in 0..200 {
            let t = i as f64 * 0.173;
            let h = 1e-5;
            let (q0, w) = wander::<f64>(t);
            let (qm, _) = wander::<f64>(t - h);
            let (qp, _) = wander::<f64>(t + h);
            let dq = crate::rotation::rotvec_from_quat(&(qm.inverse() * qp)) / (2.0 * h);
            assert!((dq - w).norm() < 1e-6, "t {t}: {dq:?} vs {w:?}");
            let _ = q0;
        }
    }

    /// Integrating the gyro rows (bias and noise aside) reproduces the truth of the spin.
    #[test]
    fn fast_spin_rows_integrate_to_the_truth() {
        for rate in [100.0, 400.0] {
            let rows: FaultRows<f64> = Scenario::FastSpin.rows(rate);
            let dt = 1.0 / rate;
            let mut q = None;
            let mut worst = 0.0f64;
            let b = 0.3f64.to_radians();
            let mut prev: Option<FaultRow<f64>> = None;
            for r in rows {
                let qe = match (q, prev) {
                    (None, _) | (_, None) => r.q_nav_body,
                    (Some(q), Some(_)) => {
                        // Remove the simulated bias; the noise stays (0.003 rad/s per row).
                        let w = r.gyr_rad_s - Vec3::new(0.6, -0.48, 0.64) * b;
                        q * quat_from_rotvec(&(w * dt))
                    }
                };
                worst = worst.max(error_angle(&qe, &r.q_nav_body));
                q = Some(qe);
                prev = Some(r);
            }
            assert!(
                worst.to_degrees() < 0.5,
                "{rate} Hz: {}",
                worst.to_degrees()
            );
        }
    }

    #[test]
    fn names_round_trip_and_are_unique() {
        for s in Scenario::all() {
            assert_eq!(Scenario::from_name(s.name()), Some(s));
        }
        assert_eq!(Scenario::all().count(), 29);
    }
}

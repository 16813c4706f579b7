//! Random sequences of the fault catalogue's faults ([`super::faults`]), for the property test
//! of issue 24: a fault right after a fault.
//!
//! A [`Sequence`] is drawn from a seed: a wandering motion with random amplitudes, frequencies
//! and phases ([`Wander`], the catalogue's base motion is one of them), a gyro bias of the
//! catalogue's 0.3 °/s in a random direction, optionally the catalogue's time-stamp jitter and
//! dropped rows, and 4–8 faults of the catalogue in random order, each on random sensors or
//! axes, 0.5–5 s apart (from the end of one to the start of the next). Like the catalogue's
//! scenarios it is a seeded, allocation-free stream of [`FaultRow`]s with exact truth, at any
//! rate; the sensor model, the noise and the fault values are the catalogue's.
//!
//! **Truth.** `q(t) = W(s(t)) ⊗ P(t)`: the wander `W` on a time warp `s` (at rest for
//! [`REST_START_S`], a 2 s smooth start, and a smooth pause around each spin: the catalogue's
//! spin is from rest to rest), and `P` the product of the fast rotations so far (spins and
//! clipped flips, each about a random body axis, innermost the latest). The gyro row is
//! `P⁻¹·ω_W(s)·ṡ` at the interval's midpoint plus the active rotation's exact increment, so
//! a spin (with the wander paused) integrates exactly, as in the catalogue.
//!
//! **Targets** ([`Sequence::bound`]). Each fault carries the catalogue's targets for its
//! scenario as phases after its start: a fault with a documented recovery time has a looser
//! bound (or none) until its recovery time has passed, then its single-fault target. At any
//! row the bound of each quantity is the loosest over the faults started so far (a fault may
//! leave what its own target allows, e.g. 1.5° of tilt after a burst, when the next one
//! begins), and before the first fault the clean target (from 3 s). Per fault, from its start:
//!
//! | fault | until | total / incl / heading (°) | then |
//! |---|---|---|---|
//! | few-sample (gyro over-range, one bad value, flips, NaN row) | – | 2 / 1 / 2 | |
//! | magnetometer missing (2–15 s) | – | 2 / 1 / 2 | |
//! | gap (0.25 s) | 2.25 s after it | 3 / 2.5 / 3 | 1 / 1 / 1 |
//! | burst (3 s, \|f\| changes) | 3 s after it | – / 3 / 5 | – / 1.5 / 5 |
//! | burst at \|f\| = g (4 s) | – | 4 / 4 / 4 | |
//! | spin to 1900 °/s (pause 1 s, spin 4 s, rest 1 s, resume 1 s) | spin's end; rest's end | 1.5 / 1.5 / 1.5; 1.5 / 0.5 / 1.5 | 2 / 1 / 2 |
//! | clipped flip (50 rad/s, 0.3 s) | 3 s after it | – | 2 / 2 / 2 |
//!
//! (`–`: not bounded.) The jitter's own target (1° total) is for jitter alone; here it is a
//! background of the other faults, which keep theirs.

use super::faults::{
    burst_window, cos_f64, spin_angle, Bad, FaultRow, Sensor, Wander, ACC_BURST_LEN_S, GAP_LEN_S,
    GYR_FULL_SCALE_RAD_S, NORM_G_BURST_LEN_S, REST_START_S, SPIN_HOLD_S, SPIN_MAX_RAD_S,
    SPIN_RAMP_S,
};
use super::rng::SplitMix64;
use super::{GRAVITY_M_S2, MAG_ENU_UT};
use crate::filter::{ImuSample, OrientationFilter};
use crate::rotation::quat_from_rotvec;
use crate::{Quat, Real, Vec3};

/// Most faults in one sequence.
pub const MAX_EVENTS: usize = 8;
/// The smooth pause around a spin: ramp down, then the spin, then rest, then ramp up, s.
const PAUSE_RAMP_S: f64 = 1.0;
const SPIN_REST_S: f64 = 1.0;
/// The clipped flip's profile: 0.1 s ramps, 0.1 s hold, 50 rad/s (the catalogue's).
const FLIP_RAMP_S: f64 = 0.1;
const FLIP_HOLD_S: f64 = 0.1;
const FLIP_RAD_S: f64 = 50.0;
const INF: f64 = f64::INFINITY;

/// One fault of the catalogue with its random choices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// Three gyro rows at ±60 rad/s on one axis (`GyrOverrangeBurst`).
    GyrOverrange {
        /// The axis, 0–2.
        axis: usize,
        /// ±1.
        sign: f64,
    },
    /// One row of one sensor replaced by a bad value (`Single`).
    Single(Sensor, Bad),
    /// Three accelerometer rows with every sign flipped.
    AccSignFlip3,
    /// Three accelerometer rows read upside down (`y, z` negated).
    AccUpsideDown3,
    /// One row whose every cell, time stamp included, is NaN.
    NanRow,
    /// No magnetometer for a while.
    MagMissing {
        /// How long, s.
        len_s: f64,
    },
    /// No rows for 0.25 s.
    Gap,
    /// A 3 s burst of linear acceleration (2.5 m/s² horizontal towards `azimuth_rad` from
    /// east, plus 2 m/s² up; 0.3 s edges).
    AccBurst {
        /// The horizontal direction.
        azimuth_rad: f64,
    },
    /// 4 s of a specific force of norm `g` turned 15° from the vertical towards `azimuth_rad`.
    AccBurstNormG {
        /// The direction of the turn.
        azimuth_rad: f64,
    },
    /// A spin about a body axis to 1900 °/s (1 s ramps, 2 s hold), the wander paused around it.
    Spin {
        /// Unit body axis.
        axis: [f64; 3],
    },
    /// A flip about a body axis at up to 50 rad/s (the gyro clips at 2000 °/s).
    ClippedFlip {
        /// Unit body axis.
        axis: [f64; 3],
    },
}

/// Error bounds, degrees (`INFINITY`: not bounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// Total attitude error.
    pub total_deg: f64,
    /// Inclination error.
    pub incl_deg: f64,
    /// Heading error.
    pub heading_deg: f64,
}

const fn bound(total_deg: f64, incl_deg: f64, heading_deg: f64) -> Bound {
    Bound {
        total_deg,
        incl_deg,
        heading_deg,
    }
}

/// The clean target of the catalogue: total < 2°, inclination < 1°.
pub const CLEAN: Bound = bound(2.0, 1.0, 2.0);
const NONE: Bound = bound(INF, INF, INF);

impl Bound {
    fn max(self, o: Bound) -> Bound {
        bound(
            self.total_deg.max(o.total_deg),
            self.incl_deg.max(o.incl_deg),
            self.heading_deg.max(o.heading_deg),
        )
    }
}

impl Fault {
    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Fault::GyrOverrange { .. } => "gyr-overrange-burst",
            Fault::Single(Sensor::Gyr, _) => "gyr-bad-value",
            Fault::Single(Sensor::Acc, _) => "acc-bad-value",
            Fault::Single(Sensor::Mag, _) => "mag-bad-value",
            Fault::AccSignFlip3 => "acc-sign-flip3",
            Fault::AccUpsideDown3 => "acc-upside-down3",
            Fault::NanRow => "nan-row",
            Fault::MagMissing { .. } => "mag-missing",
            Fault::Gap => "gap",
            Fault::AccBurst { .. } => "acc-burst",
            Fault::AccBurstNormG { .. } => "acc-burst-norm-g",
            Fault::Spin { .. } => "fast-spin",
            Fault::ClippedFlip { .. } => "gyr-clipped-flip",
        }
    }

    /// How long the fault lasts from its start, s (until the motion is under way again after a
    /// spin); the next fault starts 0.5–5 s after that.
    pub fn len_s(&self) -> f64 {
        match self {
            Fault::MagMissing { len_s } => *len_s,
            Fault::Gap => GAP_LEN_S,
            Fault::AccBurst { .. } => ACC_BURST_LEN_S,
            Fault::AccBurstNormG { .. } => NORM_G_BURST_LEN_S,
            Fault::Spin { .. } => spin_end_s() + SPIN_REST_S + PAUSE_RAMP_S,
            Fault::ClippedFlip { .. } => 2.0 * FLIP_RAMP_S + FLIP_HOLD_S,
            _ => 0.05,
        }
    }

    /// The targets as phases from the fault's start: `(until_s, bound)`, the last one open.
    fn phases(&self) -> [(f64, Bound); 3] {
        const AFTER: f64 = INF;
        match self {
            Fault::Gap => [
                (GAP_LEN_S + 2.25, bound(3.0, 2.5, 3.0)),
                (AFTER, bound(1.0, 1.0, 1.0)),
                (AFTER, NONE),
            ],
            Fault::AccBurst { .. } => [
                (ACC_BURST_LEN_S + 3.0, bound(INF, 3.0, 5.0)),
                (AFTER, bound(INF, 1.5, 5.0)),
                (AFTER, NONE),
            ],
            Fault::AccBurstNormG { .. } => {
                [(AFTER, bound(4.0, 4.0, 4.0)), (AFTER, NONE), (AFTER, NONE)]
            }
            Fault::Spin { .. } => [
                (spin_end_s(), bound(1.5, 1.5, 1.5)),
                (spin_end_s() + SPIN_REST_S, bound(1.5, 0.5, 1.5)),
                (AFTER, CLEAN),
            ],
            Fault::ClippedFlip { .. } => [
                (self.len_s() + 3.0, NONE),
                (AFTER, bound(2.0, 2.0, 2.0)),
                (AFTER, NONE),
            ],
            _ => [(AFTER, CLEAN), (AFTER, NONE), (AFTER, NONE)],
        }
    }

    /// The bound this fault sets `dt_s` after its start.
    fn bound_at(&self, dt_s: f64) -> Bound {
        let ph = self.phases();
        ph.iter()
            .find(|(until, _)| dt_s < *until)
            .map(|(_, b)| *b)
            .unwrap_or(ph[0].1)
    }
}

/// The spin's stop after the fault's start: the pause's ramp, then the spin's two ramps and
/// hold.
fn spin_end_s() -> f64 {
    PAUSE_RAMP_S + 2.0 * SPIN_RAMP_S + SPIN_HOLD_S
}

/// A fast rotation's profile `(t0, T_ramp, T_hold, Ω)` (the catalogue's `spin_angle`).
type Profile = (f64, f64, f64, f64);

/// A fault and when it starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// The fault.
    pub fault: Fault,
    /// Its start, s.
    pub start_s: f64,
}

impl Event {
    /// The fast rotation's profile `(t0, T_ramp, T_hold, Ω)` and unit body axis, if it is one.
    fn rotation(&self) -> Option<(Profile, [f64; 3])> {
        match self.fault {
            Fault::Spin { axis } => Some((
                (
                    self.start_s + PAUSE_RAMP_S,
                    SPIN_RAMP_S,
                    SPIN_HOLD_S,
                    SPIN_MAX_RAD_S,
                ),
                axis,
            )),
            Fault::ClippedFlip { axis } => {
                Some(((self.start_s, FLIP_RAMP_S, FLIP_HOLD_S, FLIP_RAD_S), axis))
            }
            _ => None,
        }
    }
}

/// One random sequence of faults ([module documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sequence {
    /// The seed it was drawn from.
    pub seed: u64,
    /// The faults in time order (the first `n`).
    pub events: [Event; MAX_EVENTS],
    /// Number of faults.
    pub n: usize,
    /// The base motion.
    pub wander: Wander,
    /// The gyro bias, rad/s, body frame.
    pub bias_rad_s: [f64; 3],
    /// Time stamps jittered by up to ±15 % of the step and 3 % of the rows dropped.
    pub jitter: bool,
    /// Length of the log, s.
    pub duration_s: f64,
}

fn unit3(rng: &mut SplitMix64) -> [f64; 3] {
    loop {
        let v = [0, 1, 2].map(|_| 2.0 * rng.uniform_01() - 1.0);
        let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if n2 > 0.01 && n2 <= 1.0 {
            let n = <f64 as nalgebra::ComplexField>::sqrt(n2);
            return v.map(|x| x / n);
        }
    }
}

impl Sequence {
    /// The sequence of `seed`.
    pub fn random(seed: u64) -> Sequence {
        let mut rng = SplitMix64::new(seed ^ 0x5e9_0024);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform_01();
        let two_pi = core::f64::consts::TAU;
        let wander = Wander {
            roll: (u(15.0, 35.0), u(0.12, 0.3), u(0.0, two_pi)),
            pitch: (u(10.0, 25.0), u(0.1, 0.25), u(0.0, two_pi)),
            yaw0_deg: u(0.0, 360.0),
            yaw: (u(30.0, 80.0), u(0.06, 0.15), u(0.0, two_pi)),
        };
        let jitter = u(0.0, 1.0) < 0.3;
        let n = 4 + (u(0.0, 5.0) as usize).min(4);
        let mut rng = SplitMix64::new(seed ^ 0xfa17_0024);
        let b = unit3(&mut rng);
        let bias_rad_s = b.map(|x| x * 0.3f64.to_radians());
        let none = Event {
            fault: Fault::NanRow,
            start_s: INF,
        };
        let mut events = [none; MAX_EVENTS];
        // The motion is under way from REST_START_S + 2 s.
        let mut t = REST_START_S + 3.0 + 3.0 * rng.uniform_01();
        for e in events.iter_mut().take(n) {
            let fault = random_fault(&mut rng);
            *e = Event { fault, start_s: t };
            t += fault.len_s() + 0.5 + 4.5 * rng.uniform_01();
        }
        // The last fault's targets get at least 5 s after its recovery.
        let last = &events[n - 1];
        let settle = last.fault.phases()[0].0.clamp(0.0, 10.0);
        let duration_s = last.start_s + last.fault.len_s().max(settle) + 5.0;
        Sequence {
            seed,
            events,
            n,
            wander,
            bias_rad_s,
            jitter,
            duration_s,
        }
    }

    /// The faults.
    pub fn events(&self) -> &[Event] {
        &self.events[..self.n]
    }

    /// The bound at true time `t_s` (the loosest of the faults started so far; the clean target
    /// before the first; none before 3 s), with the recovery windows of `Self::recovery_end`.
    pub fn bound(&self, t_s: f64) -> Bound {
        if t_s < 3.0 {
            return NONE;
        }
        let mut b: Option<Bound> = None;
        for (i, e) in self
            .events()
            .iter()
            .enumerate()
            .filter(|(_, e)| e.start_s <= t_s)
        {
            // Shift the phases so that the recovery window ends where `recovery_end` says.
            let dt = t_s - e.start_s - (self.recovery_end(i) - self.own_recovery_end(e));
            let x = e.fault.bound_at(dt.max(0.0));
            b = Some(b.map_or(x, |b| b.max(x)));
        }
        b.unwrap_or(CLEAN)
    }

    /// Where a fault's recovery window (its first, looser phase) ends by itself.
    fn own_recovery_end(&self, e: &Event) -> f64 {
        e.start_s + e.fault.phases()[0].0.min(e.fault.len_s().max(0.0) + 1e6)
    }

    /// Where the recovery window of fault `i` ends: its own end, but a fault that begins inside
    /// it is judged together with it (the earlier fault's looser bound holds until the later one
    /// has recovered too: a burst during a clipped flip's recovery, before the attitude is back,
    /// cannot be told from the flip's error), and a clipped flip's heading comes back only with
    /// the magnetometer (when it is missing meanwhile, the window ends 3 s after its return).
    fn recovery_end(&self, i: usize) -> f64 {
        let e = &self.events()[i];
        let own = self.own_recovery_end(e);
        let windowed = matches!(
            e.fault,
            Fault::Gap | Fault::AccBurst { .. } | Fault::ClippedFlip { .. }
        );
        if !windowed {
            return own;
        }
        let mut end = own;
        for f in self.events().iter().skip(i + 1) {
            if f.start_s >= end {
                break;
            }
            let f_end = match f.fault {
                Fault::MagMissing { len_s } if matches!(e.fault, Fault::ClippedFlip { .. }) => {
                    f.start_s + len_s + 3.0
                }
                Fault::MagMissing { .. } => f.start_s + f.fault.len_s(),
                _ => self.own_recovery_end(f).min(f.start_s + 1e6),
            };
            // A fault without a window of its own (one phase) recovers at once.
            let f_end = if f.fault.phases()[0].0.is_finite()
                || matches!(f.fault, Fault::MagMissing { .. })
            {
                f_end
            } else {
                f.start_s + f.fault.len_s()
            };
            end = end.max(f_end);
        }
        end
    }

    /// The latest fault started at `t_s`, if any (index into [`Self::events`]).
    pub fn latest_event(&self, t_s: f64) -> Option<usize> {
        self.events().iter().rposition(|e| e.start_s <= t_s)
    }

    /// The time warp `(s, ṡ)`: rest for `REST_START_S`, a 2 s raised-cosine start, and around
    /// each spin a 1 s ramp down, the pause, a 1 s ramp up.
    fn warp(&self, t: f64) -> (f64, f64) {
        let mut s = ramp_integral(t, REST_START_S, 2.0);
        for e in self.events() {
            if let Fault::Spin { .. } = e.fault {
                let down = e.start_s;
                let up = e.start_s + spin_end_s() + SPIN_REST_S;
                s.0 -=
                    ramp_integral(t, down, PAUSE_RAMP_S).0 - ramp_integral(t, up, PAUSE_RAMP_S).0;
                s.1 -=
                    ramp_integral(t, down, PAUSE_RAMP_S).1 - ramp_integral(t, up, PAUSE_RAMP_S).1;
            }
        }
        s
    }

    /// Truth and the gyro row (mean rate over `(t − dt, t]`, without bias and noise) at `t`.
    fn motion<T: Real>(&self, t: f64, dt: f64) -> (Quat<T>, Vec3<T>) {
        let (s1, _) = self.warp(t);
        let (s_mid, ds_mid) = self.warp(t - 0.5 * dt);
        let (qw, _) = self.wander.at(T::lit(s1));
        let (_, w_mid) = self.wander.at(T::lit(s_mid));
        let mut p1 = Quat::identity();
        let mut p_mid = Quat::identity();
        let mut inc = Vec3::zeros();
        for e in self.events() {
            let Some((profile, axis)) = e.rotation() else {
                continue;
            };
            let axis = Vec3::new(T::lit(axis[0]), T::lit(axis[1]), T::lit(axis[2]));
            let (a1, a0) = (spin_angle(t, profile), spin_angle(t - dt, profile));
            p1 *= quat_from_rotvec(&(axis * T::lit(a1)));
            p_mid *= quat_from_rotvec(&(axis * T::lit(0.5 * (a0 + a1))));
            inc += axis * T::lit((a1 - a0) / dt);
        }
        let w = p_mid.inverse() * (w_mid * T::lit(ds_mid)) + inc;
        (qw * p1, w)
    }

    /// The rows at `rate_hz` (seeded: the same rows every time).
    pub fn rows<T: Real>(&self, rate_hz: f64) -> SequenceRows<'_, T> {
        let n = if rate_hz.is_finite() && rate_hz > 0.0 {
            (self.duration_s * rate_hz + 1e-9) as u64 + 1
        } else {
            0
        };
        SequenceRows {
            seq: self,
            rate_hz,
            k: 0,
            n,
            rng: SplitMix64::new(self.seed ^ rate_hz.to_bits()),
            _t: core::marker::PhantomData,
        }
    }
}

/// `∫ ramp` and `ramp` at `t` for a raised-cosine ramp from 0 to 1 over `[t0, t0 + len]`.
fn ramp_integral(t: f64, t0: f64, len: f64) -> (f64, f64) {
    use core::f64::consts::PI;
    let x = t - t0;
    if x <= 0.0 {
        (0.0, 0.0)
    } else if x < len {
        let a = PI * x / len;
        (
            0.5 * (x - len / PI * <f64 as nalgebra::ComplexField>::sin(a)),
            0.5 - 0.5 * cos_f64(a),
        )
    } else {
        (0.5 * len + (x - len), 1.0)
    }
}

fn random_fault(rng: &mut SplitMix64) -> Fault {
    const SENSORS: [Sensor; 3] = [Sensor::Gyr, Sensor::Acc, Sensor::Mag];
    const BADS: [Bad; 5] = [Bad::Nan, Bad::Inf, Bad::NegInf, Bad::Zero, Bad::Huge];
    let pick = |rng: &mut SplitMix64, n: usize| ((rng.uniform_01() * n as f64) as usize).min(n - 1);
    let two_pi = core::f64::consts::TAU;
    match pick(rng, 11) {
        0 => Fault::GyrOverrange {
            axis: pick(rng, 3),
            sign: if rng.uniform_01() < 0.5 { -1.0 } else { 1.0 },
        },
        1 => Fault::Single(SENSORS[pick(rng, 3)], BADS[pick(rng, 5)]),
        2 => Fault::AccSignFlip3,
        3 => Fault::AccUpsideDown3,
        4 => Fault::NanRow,
        5 => Fault::MagMissing {
            len_s: 2.0 + 13.0 * rng.uniform_01(),
        },
        6 => Fault::Gap,
        7 => Fault::AccBurst {
            azimuth_rad: two_pi * rng.uniform_01(),
        },
        8 => Fault::AccBurstNormG {
            azimuth_rad: two_pi * rng.uniform_01(),
        },
        9 => Fault::Spin { axis: unit3(rng) },
        _ => Fault::ClippedFlip { axis: unit3(rng) },
    }
}

/// The stream of a sequence's rows ([`Sequence::rows`]); dropped rows are not produced.
#[derive(Clone, Debug)]
pub struct SequenceRows<'a, T> {
    seq: &'a Sequence,
    rate_hz: f64,
    k: u64,
    n: u64,
    rng: SplitMix64,
    _t: core::marker::PhantomData<T>,
}

impl<T: Real> Iterator for SequenceRows<'_, T> {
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
            let seq = self.seq;
            // Random draws in the same order for every row (dropped or not).
            let jitter = (self.rng.uniform_01() - 0.5) * 0.3;
            let drop = self.rng.uniform_01() < 0.03;
            let n_gyr: Vec3<T> = self.rng.normal3_in(0.003);
            let n_acc: Vec3<T> = self.rng.normal3_in(0.03);
            let n_mag: Vec3<T> = self.rng.normal3_in(0.3);
            if seq.jitter && drop && k > 0 {
                continue;
            }
            // The catalogue's gap: no rows strictly inside it.
            let in_gap = seq.events().iter().any(|e| {
                e.fault == Fault::Gap && t > e.start_s && t < e.start_s + GAP_LEN_S - 1e-9
            });
            if in_gap {
                continue;
            }
            let (q, w) = seq.motion::<T>(t, dt);
            let b = seq.bias_rad_s;
            let mut gyr = w + Vec3::new(T::lit(b[0]), T::lit(b[1]), T::lit(b[2])) + n_gyr;
            let fs = T::lit(GYR_FULL_SCALE_RAD_S);
            let clipped = gyr.iter().any(|c| c.abs() > fs);
            if clipped {
                gyr = gyr.map(|c| c.max(-fs).min(fs));
            }
            let mut a_nav = Vec3::zeros();
            for e in seq.events() {
                match e.fault {
                    Fault::AccBurst { azimuth_rad } => {
                        let s = burst_window(t, e.start_s, ACC_BURST_LEN_S);
                        let (sa, ca) = (
                            <f64 as nalgebra::ComplexField>::sin(azimuth_rad),
                            cos_f64(azimuth_rad),
                        );
                        a_nav +=
                            Vec3::new(T::lit(2.5 * ca * s), T::lit(2.5 * sa * s), T::lit(2.0 * s));
                    }
                    Fault::AccBurstNormG { azimuth_rad } => {
                        let beta = 15.0 * deg * burst_window(t, e.start_s, NORM_G_BURST_LEN_S);
                        let (sb, cb) = (<f64 as nalgebra::ComplexField>::sin(beta), cos_f64(beta));
                        let (sa, ca) = (
                            <f64 as nalgebra::ComplexField>::sin(azimuth_rad),
                            cos_f64(azimuth_rad),
                        );
                        a_nav += Vec3::new(
                            T::lit(GRAVITY_M_S2 * sb * ca),
                            T::lit(GRAVITY_M_S2 * sb * sa),
                            T::lit(GRAVITY_M_S2 * (cb - 1.0)),
                        );
                    }
                    _ => {}
                }
            }
            let f_nav = a_nav + Vec3::z() * T::lit(GRAVITY_M_S2);
            let m_nav = Vec3::new(
                T::lit(MAG_ENU_UT[0]),
                T::lit(MAG_ENU_UT[1]),
                T::lit(MAG_ENU_UT[2]),
            );
            let mut row = FaultRow {
                t_s: T::lit(t),
                t_true_s: T::lit(t),
                gyr_rad_s: gyr,
                acc_m_s2: q.inverse() * f_nav + n_acc,
                mag_ut: q.inverse() * m_nav + n_mag,
                q_nav_body: q,
                faulty: clipped,
            };
            if seq.jitter && k > 0 {
                row.t_s = T::lit(t + jitter * dt);
            }
            let nan = Vec3::repeat(T::lit(f64::NAN));
            for e in seq.events() {
                let k0 = (e.start_s * self.rate_hz + 0.5) as u64;
                let few = |n: u64| k >= k0 && k < k0 + n;
                match e.fault {
                    Fault::GyrOverrange { axis, sign } if few(3) => {
                        row.gyr_rad_s[axis] = T::lit(60.0 * sign);
                        row.faulty = true;
                    }
                    Fault::Single(s, bad) if few(1) => {
                        let v = match bad {
                            Bad::Nan => nan,
                            Bad::Inf => Vec3::repeat(T::lit(f64::INFINITY)),
                            Bad::NegInf => Vec3::repeat(T::lit(f64::NEG_INFINITY)),
                            Bad::Zero => Vec3::zeros(),
                            Bad::Huge => Vec3::new(T::lit(1e6), T::zero(), T::zero()),
                        };
                        let target = match s {
                            Sensor::Gyr => &mut row.gyr_rad_s,
                            Sensor::Acc => &mut row.acc_m_s2,
                            Sensor::Mag => &mut row.mag_ut,
                        };
                        if bad == Bad::Huge {
                            target.x = v.x;
                        } else {
                            *target = v;
                        }
                        row.faulty = true;
                    }
                    Fault::AccSignFlip3 if few(3) => {
                        row.acc_m_s2 = -row.acc_m_s2;
                        row.faulty = true;
                    }
                    Fault::AccUpsideDown3 if few(3) => {
                        row.acc_m_s2.y = -row.acc_m_s2.y;
                        row.acc_m_s2.z = -row.acc_m_s2.z;
                        row.faulty = true;
                    }
                    Fault::MagMissing { len_s } if t >= e.start_s && t < e.start_s + len_s => {
                        row.mag_ut = nan;
                        row.faulty = true;
                    }
                    Fault::NanRow if few(1) => {
                        row.t_s = T::lit(f64::NAN);
                        row.gyr_rad_s = nan;
                        row.acc_m_s2 = nan;
                        row.mag_ut = nan;
                        row.faulty = true;
                    }
                    _ => {}
                }
            }
            return Some(row);
        }
    }
}

/// The first row whose error exceeds its bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure {
    /// True time, s.
    pub t_s: f64,
    /// The quantity: `"total"`, `"inclination"` or `"heading"`.
    pub quantity: &'static str,
    /// The error, degrees.
    pub error_deg: f64,
    /// Its bound, degrees.
    pub bound_deg: f64,
    /// The latest fault started then (index into [`Sequence::events`]).
    pub event: Option<usize>,
}

/// What a filter did on one sequence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SequenceReport {
    /// Rows given to the filter.
    pub rows: usize,
    /// The largest ratio of an error to its bound over the checked rows (below 1: every target
    /// met).
    pub worst_ratio: f64,
    /// The first row beyond its bound, if any.
    pub failure: Option<Failure>,
}

impl SequenceReport {
    /// Every bound met.
    pub fn passed(&self) -> bool {
        self.failure.is_none()
    }
}

/// Runs a filter (9D) over a sequence's rows as the fault catalogue's evaluation runs a scenario
/// (`dt` from the time stamps, a NaN stamp keeps the previous valid one) and checks every row
/// against [`Sequence::bound`].
pub fn evaluate<T: Real, F: OrientationFilter<T> + ?Sized>(
    filter: &mut F,
    seq: &Sequence,
    rate_hz: f64,
) -> SequenceReport {
    let mut rep = SequenceReport {
        rows: 0,
        worst_ratio: 0.0,
        failure: None,
    };
    let mut t_prev: Option<T> = None;
    for r in seq.rows::<T>(rate_hz) {
        let dt_s = match t_prev {
            Some(tp) => r.t_s - tp,
            None => T::lit(1.0 / rate_hz),
        };
        if r.t_s.is_finite_val() {
            t_prev = Some(r.t_s);
        }
        filter.update(&ImuSample {
            dt_s,
            gyr_rad_s: r.gyr_rad_s,
            acc_m_s2: Some(r.acc_m_s2),
            mag: Some(r.mag_ut),
        });
        rep.rows += 1;
        let t = r.t_true_s.to_f64();
        let b = seq.bound(t);
        let e = crate::metrics::attitude_errors(&filter.attitude(), &r.q_nav_body);
        let deg = |x: T| {
            let v = x.to_f64().to_degrees();
            if v.is_finite() {
                v
            } else {
                180.0
            }
        };
        for (name, err, lim) in [
            ("total", deg(e.total_rad), b.total_deg),
            ("inclination", deg(e.inclination_rad), b.incl_deg),
            ("heading", deg(e.heading_rad), b.heading_deg),
        ] {
            if lim.is_finite() {
                let ratio = err / lim;
                if ratio > rep.worst_ratio {
                    rep.worst_ratio = ratio;
                }
                if ratio >= 1.0 && rep.failure.is_none() {
                    rep.failure = Some(Failure {
                        t_s: t,
                        quantity: name,
                        error_deg: err,
                        bound_deg: lim,
                        event: seq.latest_event(t),
                    });
                }
            }
        }
    }
    rep
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::error_angle;

    /// The gyro rows (bias removed, noise left) integrate to the truth: the spins exactly, the
    /// rest to the midpoint rule's accuracy.
    #[test]
    fn sequence_rows_integrate_to_the_truth() {
        for seed in [0u64, 1, 5, 17, 21, 30] {
            let seq = Sequence::random(seed);
            for rate in [100.0, 400.0] {
                let dt = 1.0 / rate;
                let b = seq.bias_rad_s;
                let b = Vec3::new(b[0], b[1], b[2]);
                let (mut q, mut worst, mut prev_t) = (None::<Quat<f64>>, 0.0f64, f64::NAN);
                for r in seq.rows::<f64>(rate) {
                    let qe = match q {
                        // Faulty rows and the rows after a gap or a drop do not integrate;
                        // restart from the truth there.
                        Some(q) if !r.faulty && (r.t_true_s - prev_t - dt).abs() < 1e-9 => {
                            q * quat_from_rotvec(&((r.gyr_rad_s - b) * dt))
                        }
                        _ => r.q_nav_body,
                    };
                    worst = worst.max(error_angle(&qe, &r.q_nav_body));
                    q = Some(qe);
                    prev_t = r.t_true_s;
                }
                println!("seed {seed} {rate} Hz: {:.4}", worst.to_degrees());
                assert!(
                    worst.to_degrees() < 0.5,
                    "seed {seed} {rate} Hz: {}",
                    worst.to_degrees()
                );
            }
        }
    }

    /// Seeds give different sequences, each with 4–8 faults in time order, spaced 0.5–5 s.
    #[test]
    fn sequences_are_random_and_well_formed() {
        let a = Sequence::random(1);
        let b = Sequence::random(2);
        assert_ne!(a, b);
        for seed in 0..200 {
            let s = Sequence::random(seed);
            assert!((4..=MAX_EVENTS).contains(&s.n));
            for w in s.events().windows(2) {
                let gap = w[1].start_s - w[0].start_s - w[0].fault.len_s();
                assert!(
                    (0.5 - 1e-9..=5.0 + 1e-9).contains(&gap),
                    "seed {seed}: {gap}"
                );
            }
            assert!(s.duration_s > s.events()[s.n - 1].start_s);
            assert_eq!(s.bound(1.0), NONE);
        }
    }
}

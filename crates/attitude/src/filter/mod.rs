//! Orientation filters: fuse gyro, accelerometer and (optionally) magnetometer into `q_nav_body`.
//!
//! Every filter implements [`OrientationFilter`]. The update is infallible: invalid sensor data
//! (NaN, infinite, zero vector, `dt` out of range) is skipped for that sample and reported in the
//! returned [`Status`]; the state never becomes NaN. Construction validates parameters.
//!
//! | filter | module | params | sensors |
//! |---|---|---|---|
//! | Mahony PI complementary filter (the tutorial's), bias learning | [`mahony`] | [`MahonyParams`] | 6D / 9D |
//! | Madgwick gradient descent | [`madgwick`] | [`MadgwickParams`] | 6D / 9D |
//! | many Mahony filters at once (structure of arrays, SIMD) | [`multi`] | [`MahonyParams`] | 6D / 9D |
//! | Robust: gyro-bias Kalman filter, rest detection, inertial-frame accelerometer low-pass, magnetic-disturbance rejection (the CLI's default) | [`robust`] | [`RobustParams`] | 6D / 9D |
//!
//! The options every filter has (magnetometer use, declination, gravity, acceleration gate,
//! fast-convergence period, propagation, sensor limits) are one block, [`CommonParams`]
//! ([`params`]), embedded as the field `common` of each filter's parameters and validated once
//! by [`CommonParams::validate`]; every filter refuses bad values with [`crate::ParamError`].
//! Mahony and Madgwick are one update skeleton ([`complementary`]) with their own correction;
//! shared validation, initialization and propagation are in [`common`]. 9D means a
//! magnetometer is in the sample (and `use_mag` is on); it corrects the heading only,
//! referenced to magnetic north (ENU y axis) unless a declination is given.
//!
//! # Saving and restoring a state
//!
//! Every filter's `state()` is a `Copy` value (Mahony's, Madgwick's, Robust's, a bank lane's);
//! `set_state(state)` restores it, and the run then continues bit for bit as the saved one. One
//! policy in every front end (Rust `set_state`, C `att_*_restore_state`, Python
//! `Filter.set_state`), tested in each (`crates/attitude/tests/conformance.rs` and
//! `filter_robust.rs`, `crates/attitude-c/tests/c/test_api.c`, `python/tests/test_filters.py`):
//!
//! - **refused**, the filter keeps the state it had: a state that holds a non-finite number
//!   (NaN, ±inf), or a quaternion whose norm is off 1 by more than
//!   [`common::RESTORE_UNIT_TOL`] (10⁻³): a damaged or hand-made state, not one that `state()`
//!   gave. Rust: `Err(`[`crate::StateError`]`)`; C: `ATT_ERR_STATE`; Python: `ValueError`.
//! - **restored** otherwise, with the filter's invariants kept: a quaternion within the
//!   tolerance as saved (Robust's, whose strapdown quaternion drifts from unit norm by rounding
//!   over a long run) or renormalized when it is off by more than rounding (Mahony's and
//!   Madgwick's, which normalize at every step); a bias beyond its bound clamped (Mahony's
//!   anti-windup box, Robust's `bias_clip_rad_s` and scale-factor clip); a negative timer zeroed.
//!
//! The C API also refuses a buffer whose header, length or flag bytes are wrong
//! (`crates/attitude-c/src/state.rs`).
//!
//! [`aiding`] is a stage before any filter: it removes the body's known acceleration (from GNSS
//! velocity at its time of validity, or the centripetal term from airspeed) from the specific
//! force that the filter then takes ([`Aiding`]).

pub mod aiding;
pub mod common;
pub mod complementary;
pub mod limits;
pub mod madgwick;
pub mod mahony;
pub mod multi;
pub mod params;

pub use aiding::{AidStatus, Aiding, AidingParams};
pub use common::Propagation;
pub use complementary::ComplementaryState;
pub use limits::{ClipDetector, SensorLimits};
pub use madgwick::{Madgwick, MadgwickParams, MadgwickState};
pub use mahony::{Mahony, MahonyParams, MahonyState};
pub use params::CommonParams;
pub use robust::{Robust, RobustParams};

use crate::{Quat, Real, Vec3};

pub mod robust;
#[cfg(feature = "alloc")]
pub mod smoother;

/// One IMU sample, body frame, SI units. Missing sensors are `None`; NaN values are allowed here
/// (the filter skips them and says so in [`Status`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample<T> {
    /// Time since the previous sample, seconds.
    pub dt_s: T,
    /// Angular rate, rad/s.
    pub gyr_rad_s: Vec3<T>,
    /// Specific force, m/s² (about `+9.81` on the up axis at rest).
    pub acc_m_s2: Option<Vec3<T>>,
    /// Magnetic field, any consistent unit (µT in files).
    pub mag: Option<Vec3<T>>,
}

/// What a filter did with one sample: a set of flags (cheap to copy, no allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Status(pub u16);

impl Status {
    /// The gyro propagated the attitude.
    pub const GYR_USED: Status = Status(1 << 0);
    /// The accelerometer corrected the attitude.
    pub const ACC_USED: Status = Status(1 << 1);
    /// The magnetometer corrected the heading.
    pub const MAG_USED: Status = Status(1 << 2);
    /// Gyro NaN/infinite: not used for this sample (Mahony and Madgwick hold the attitude,
    /// Robust extrapolates the previous valid rate).
    pub const GYR_INVALID: Status = Status(1 << 3);
    /// Accelerometer NaN/infinite: skipped.
    pub const ACC_INVALID: Status = Status(1 << 4);
    /// Accelerometer (near) zero: skipped.
    pub const ACC_ZERO: Status = Status(1 << 5);
    /// Accelerometer rejected as linear acceleration: its norm too far from gravity
    /// ([`CommonParams::acc_rejection_m_s2`], off by default), or Robust's accelerometer gate
    /// (sustained linear acceleration the gyro does not confirm, `RobustParams::acc_gate`).
    pub const ACC_REJECTED: Status = Status(1 << 6);
    /// Magnetometer NaN/infinite: skipped.
    pub const MAG_INVALID: Status = Status(1 << 7);
    /// Magnetometer (near) zero, or parallel to gravity: skipped.
    pub const MAG_ZERO: Status = Status(1 << 8);
    /// Magnetometer judged disturbed: rejected.
    pub const MAG_REJECTED: Status = Status(1 << 9);
    /// `dt` outside [`common::dt_is_valid_up_to`]'s rule (NaN, below 1 µs, above 1 s or Robust's
    /// `max_dt_s`): the whole sample rejected, state unchanged.
    pub const DT_INVALID: Status = Status(1 << 10);
    /// This sample initialized the attitude (from accelerometer / magnetometer).
    pub const INITIALIZED: Status = Status(1 << 11);
    /// The filter detected rest (gyro and accelerometer steady) during this sample (Robust
    /// only; it learns the gyro bias then).
    pub const REST: Status = Status(1 << 12);
    /// Gyro reading at or beyond its full scale ([`SensorLimits`]): the true rate is unknown.
    pub const GYR_SATURATED: Status = Status(1 << 13);
    /// Accelerometer (or magnetometer) reading at or beyond its full scale: not used.
    pub const ACC_SATURATED: Status = Status(1 << 14);
    /// The filter is recovering from an event that made the attitude uncertain (gyro saturation,
    /// a data gap): the aiding sensors are trusted with a raised gain while this is set.
    pub const RECOVERING: Status = Status(1 << 15);

    const NAMES: [(Status, &'static str); 16] = [
        (Self::GYR_USED, "gyr"),
        (Self::ACC_USED, "acc"),
        (Self::MAG_USED, "mag"),
        (Self::GYR_INVALID, "gyr_invalid"),
        (Self::ACC_INVALID, "acc_invalid"),
        (Self::ACC_ZERO, "acc_zero"),
        (Self::ACC_REJECTED, "acc_rejected"),
        (Self::MAG_INVALID, "mag_invalid"),
        (Self::MAG_ZERO, "mag_zero"),
        (Self::MAG_REJECTED, "mag_rejected"),
        (Self::DT_INVALID, "dt_invalid"),
        (Self::INITIALIZED, "init"),
        (Self::REST, "rest"),
        (Self::GYR_SATURATED, "gyr_saturated"),
        (Self::ACC_SATURATED, "acc_saturated"),
        (Self::RECOVERING, "recovering"),
    ];

    /// No flag set.
    pub const fn empty() -> Status {
        Status(0)
    }
    /// `true` when every flag of `other` is set.
    pub const fn contains(self, other: Status) -> bool {
        self.0 & other.0 == other.0
    }
    /// Sets the flags of `other`.
    pub fn insert(&mut self, other: Status) {
        self.0 |= other.0;
    }
}

impl core::ops::BitOr for Status {
    type Output = Status;
    fn bitor(self, rhs: Status) -> Status {
        Status(self.0 | rhs.0)
    }
}

impl core::ops::BitOrAssign for Status {
    fn bitor_assign(&mut self, rhs: Status) {
        self.0 |= rhs.0;
    }
}

/// Writes the names of the flags that `is_set` (in `names`' order) joined by `|`, or `none`:
/// the one format of [`Status`] and [`aiding::AidStatus`].
pub(crate) fn write_flag_names<F: Copy>(
    f: &mut core::fmt::Formatter<'_>,
    names: &[(F, &str)],
    is_set: impl Fn(F) -> bool,
) -> core::fmt::Result {
    let mut first = true;
    for &(flag, name) in names {
        if is_set(flag) {
            if !first {
                f.write_str("|")?;
            }
            f.write_str(name)?;
            first = false;
        }
    }
    if first {
        f.write_str("none")?;
    }
    Ok(())
}

/// Formats as the flags' names joined by `|`, e.g. `gyr|acc|mag_rejected` (`none` when empty).
/// This is the `status` column of `attitude run`.
impl core::fmt::Display for Status {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write_flag_names(f, &Self::NAMES, |flag| self.contains(flag))
    }
}

/// An orientation filter (object safe, so the CLI can hold `Box<dyn OrientationFilter<f64>>`).
pub trait OrientationFilter<T: Real> {
    /// Processes one sample and returns what was used or skipped. Never panics; the attitude
    /// stays a finite unit quaternion whatever the input.
    fn update(&mut self, sample: &ImuSample<T>) -> Status;
    /// The current attitude `q_nav_body` (ENU navigation frame).
    fn attitude(&self) -> Quat<T>;
    /// Sets the attitude (keeps the learned bias and other state).
    fn set_attitude(&mut self, q_nav_body: &Quat<T>);
    /// Back to the state right after construction (uninitialized).
    fn reset(&mut self);
    /// The 1σ uncertainty of the current inclination and heading, rad, for filters that model
    /// it (the default returns `None`).
    fn sigma_tilt_heading_rad(&self) -> Option<(T, T)> {
        None
    }

    /// Processes `samples` in order, writing the attitude after each sample to `out_q` and its
    /// status to `out_status`; exactly the same as calling [`Self::update`] per sample (bit for
    /// bit). Processes `n = min(samples.len(), out_q.len(), out_status.len())` samples and
    /// returns `n`; never allocates, never panics (no indexing).
    ///
    /// ```
    /// use attitude::{Quat, Vec3, filter::{ImuSample, OrientationFilter, Status, Mahony, MahonyParams}};
    /// let mut f = Mahony::<f32>::new(MahonyParams::default()).unwrap();
    /// let s = ImuSample { dt_s: 0.01, gyr_rad_s: Vec3::zeros(), acc_m_s2: Some(Vec3::z() * 9.81), mag: None };
    /// let (mut q, mut st) = ([Quat::identity(); 3], [Status::empty(); 3]);
    /// assert_eq!(f.update_batch(&[s; 3], &mut q, &mut st), 3);
    /// assert!(st[0].contains(Status::INITIALIZED) && st[2].contains(Status::ACC_USED));
    /// ```
    fn update_batch(
        &mut self,
        samples: &[ImuSample<T>],
        out_q: &mut [Quat<T>],
        out_status: &mut [Status],
    ) -> usize {
        let mut n = 0;
        for ((s, q), st) in samples
            .iter()
            .zip(out_q.iter_mut())
            .zip(out_status.iter_mut())
        {
            *st = self.update(s);
            *q = self.attitude();
            n += 1;
        }
        n
    }
}

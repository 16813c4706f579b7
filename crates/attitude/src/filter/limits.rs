//! The sensors' measurement range (full scale), shared by every filter.
//!
//! A MEMS gyro or accelerometer clips at its configured full scale: a reading at or beyond it is
//! not the true value but a lower bound of its magnitude. A filter that integrates a clipped gyro
//! loses an unknown amount of attitude, so such a sample is flagged
//! ([`Status::GYR_SATURATED`](super::Status::GYR_SATURATED),
//! [`Status::ACC_SATURATED`](super::Status::ACC_SATURATED)) and handled as described by each
//! filter (recovery, [`Status::RECOVERING`](super::Status::RECOVERING)).
//!
//! The defaults are the largest ranges common MEMS parts offer (±2000 °/s, ±16 g, e.g. the
//! ICM-42688, BMI088 gyro, MPU-6000 family); `None` turns a check off.

use crate::Real;

/// Full-scale ranges of the sensors, per axis (a reading with any component whose magnitude is
/// `≥ 0.98 ×` full scale counts as saturated, [`SATURATION_FRACTION`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct SensorLimits<T> {
    /// Gyro full scale, rad/s per axis. Default 2000 °/s (34.9 rad/s); `None`: never saturated.
    pub gyr_full_scale_rad_s: Option<T>,
    /// Accelerometer full scale, m/s² per axis. Default 16 g (156.9 m/s²); `None`: never saturated.
    pub acc_full_scale_m_s2: Option<T>,
    /// Magnetometer full scale per axis, in the unit of the samples (µT in files). Default
    /// `None` (magnetometer ranges vary too much between parts for a useful default).
    pub mag_full_scale: Option<T>,
}

/// Fraction of full scale from which a reading counts as clipped. A sensor that clips reports
/// its largest code, and what a log holds is that code after the device's own calibration
/// (offset and scale, ~1–2 % of full scale on a phone): the TyREX Nexus 5's ±2 g accelerometer
/// pins at −19.545 and +19.553 m/s², 0.9966–0.9970 of 2 g (0.999 before: those rows passed as
/// true readings).
pub const SATURATION_FRACTION: f64 = 0.98;

impl<T: Real> Default for SensorLimits<T> {
    fn default() -> Self {
        Self {
            gyr_full_scale_rad_s: Some(T::lit(2000.0 * core::f64::consts::PI / 180.0)),
            acc_full_scale_m_s2: Some(T::lit(16.0 * 9.80665)),
            mag_full_scale: None,
        }
    }
}

impl<T: Real> SensorLimits<T> {
    /// No range check at all (every finite reading is trusted).
    pub fn off() -> Self {
        Self {
            gyr_full_scale_rad_s: None,
            acc_full_scale_m_s2: None,
            mag_full_scale: None,
        }
    }

    /// The name of the first limit that is given but not finite and `> 0`.
    pub fn first_invalid(&self) -> Option<&'static str> {
        let fields = [
            (self.gyr_full_scale_rad_s, "gyr_full_scale_rad_s"),
            (self.acc_full_scale_m_s2, "acc_full_scale_m_s2"),
            (self.mag_full_scale, "mag_full_scale"),
        ];
        fields
            .into_iter()
            .find(|(v, _)| matches!(v, Some(x) if !(x.is_finite_val() && *x > T::zero())))
            .map(|(_, name)| name)
    }
}

/// `true` when a component of `v` is at or beyond `SATURATION_FRACTION × full_scale` (never for
/// `None`; NaN components never count: they are invalid, not saturated).
#[inline]
fn beyond<T: Real>(v: &crate::Vec3<T>, full_scale: Option<T>) -> bool {
    match full_scale {
        Some(fs) => {
            let lim = fs * T::lit(SATURATION_FRACTION);
            // `|` rather than `any`: three compares, no branch per component.
            (v.x.abs() >= lim) | (v.y.abs() >= lim) | (v.z.abs() >= lim)
        }
        None => false,
    }
}

impl<T: Real> SensorLimits<T> {
    /// The gyro reading (rad/s) is at or beyond full scale.
    #[inline]
    pub fn gyr_saturated(&self, gyr_rad_s: &crate::Vec3<T>) -> bool {
        beyond(gyr_rad_s, self.gyr_full_scale_rad_s)
    }
    /// The accelerometer reading (m/s²) is at or beyond full scale.
    #[inline]
    pub fn acc_saturated(&self, acc_m_s2: &crate::Vec3<T>) -> bool {
        beyond(acc_m_s2, self.acc_full_scale_m_s2)
    }
    /// The magnetometer reading is at or beyond full scale.
    #[inline]
    pub fn mag_saturated(&self, mag: &crate::Vec3<T>) -> bool {
        beyond(mag, self.mag_full_scale)
    }
}

/// Detects a sensor that clips at a range nobody gave (`SensorLimits` at its defaults, a phone's
/// ±2 g accelerometer): a component *pinned* at its extreme, the largest magnitude seen so far on
/// that axis and sign, bit for bit, and seen there twice before, beyond `floor`, is a clipped
/// reading. A true peak is not repeated to the last bit (sensor noise); a clipping sensor
/// reports its largest code every time. The first two clipped samples of a log cannot be told
/// from a true peak; every later one can. Interpolated or resampled logs (iOS rows interpolated onto
/// the gyro's stamps) smear the pinned value and need the range given instead.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ClipDetector<T> {
    /// Per axis and sign (`+x, −x, +y, −y, +z, −z`), the largest magnitude seen, in the
    /// sensor's unit (0: none yet).
    pub extreme: [T; 6],
    /// That magnitude has been seen twice (from the third time on, it is pinned).
    pub repeated: [bool; 6],
}

impl<T: Real> Default for ClipDetector<T> {
    fn default() -> Self {
        Self {
            extreme: [T::zero(); 6],
            repeated: [false; 6],
        }
    }
}

impl<T: Real> ClipDetector<T> {
    /// Feeds one finite reading: `true` when a component beyond `floor` sits at its pinned
    /// extreme.
    #[inline]
    pub fn update(&mut self, v: &crate::Vec3<T>, floor: T) -> bool {
        let mut pinned = false;
        for i in 0..3 {
            let x = v[i];
            let a = x.abs();
            // A finite reading (the caller's check); NaN would fail `a >= floor` as well.
            if !a.is_finite_val() || a < floor {
                continue;
            }
            let j = 2 * i + usize::from(x < T::zero());
            if a > self.extreme[j] {
                self.extreme[j] = a;
                self.repeated[j] = false;
            } else if a == self.extreme[j] {
                pinned |= self.repeated[j];
                self.repeated[j] = true;
            }
        }
        pinned
    }

    /// Every value finite.
    pub fn is_finite(&self) -> bool {
        self.extreme.iter().all(|x| x.is_finite_val())
    }
}

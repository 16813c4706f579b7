//! The options every filter has, in one block: [`CommonParams`], validated once by
//! [`CommonParams::validate`] (each filter's `validate` calls it first, so every filter refuses
//! the same values with the same [`ParamError`]).
//!
//! | field | meaning | default | valid |
//! |---|---|---|---|
//! | `use_mag` | use a sample's magnetometer (9D); `false` forces 6D | `true` | any |
//! | `declination_rad` | magnetic declination δ, east positive: 0 references the heading to magnetic north (nav y axis = magnetic north), the local δ to true north | 0 | finite |
//! | `gravity_m_s2` | specific-force norm at rest (the acceleration gate's centre) | 9.81 | finite, `> 0` |
//! | `acc_rejection_m_s2` | skip the accelerometer (`ACC_REJECTED`) when `abs(‖a‖ − g)` exceeds this | `None` (off) | finite, `> 0`, or `None` |
//! | `init_period_s` | length of the initial fast-convergence phase after initialization | 0 (off) | finite, `≥ 0` |
//! | `propagation` | how the attitude is propagated with the (corrected) body rate ([`Propagation`]) | `Exp` | any |
//! | `limits` | the sensors' full-scale ranges ([`SensorLimits`]) | 2000 °/s, 16 g, none | each finite, `> 0`, or `None` |
//! | `recovery_time_s` | after a saturated gyro sample, the fast-convergence gains are used this long (`RECOVERING`) | 2 s | finite, `≥ 0` |
//!
//! What "fast convergence" means is the filter's own: Mahony uses `init_kp` (and freezes its
//! bias integral), Madgwick `init_beta_rad_s`, Robust extends its start-up running mean of the
//! accelerometer (see [`super::robust`]). The acceleration gate defaults to off in every filter:
//! a norm gate without a recovery timeout can shut the accelerometer out for seconds during
//! sustained motion, and the attitude then drifts on the gyro alone (measured on the 30 BROAD
//! trials, `bash bench/accuracy.sh`, docs/accuracy.md: with `Some(2.0)` Mahony's mean 9D total
//! RMSE was 25.0° against 16.0° without it, Madgwick's 7.7° against 5.0°).

use super::common::{check_ge, check_gt, Propagation};
use super::SensorLimits;
use crate::{ParamError, Real};

/// The options shared by every filter (see the [module docs](self) for the table of fields,
/// defaults and valid ranges). Embedded as the field `common` of
/// [`MahonyParams`](super::MahonyParams), [`MadgwickParams`](super::MadgwickParams) and
/// [`RobustParams`](super::robust::RobustParams).
///
/// ```
/// use attitude::filter::{CommonParams, MahonyParams};
/// let p = MahonyParams::<f64> {
///     common: CommonParams { use_mag: false, ..Default::default() },
///     ..Default::default()
/// };
/// assert!(p.validate().is_ok());
/// let bad = CommonParams::<f64> { gravity_m_s2: 0.0, ..Default::default() };
/// assert_eq!(bad.validate().unwrap_err().name, "gravity_m_s2");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct CommonParams<T> {
    /// Use the magnetometer when a sample carries one (9D). `false` forces 6D. Default `true`.
    pub use_mag: bool,
    /// Magnetic declination δ, radians, east positive. 0 (default): the nav y axis is magnetic
    /// north. The local declination: the nav y axis is true north. Finite.
    pub declination_rad: T,
    /// Expected specific-force norm at rest, m/s². Default 9.81. `> 0`.
    pub gravity_m_s2: T,
    /// Acceleration-rejection gate: the accelerometer is ignored (`ACC_REJECTED`) when
    /// `|‖a‖ − g| >` this, m/s² (e.g. `Some(2.0)`, ≈ 0.2 g). `> 0` when set. Default `None`
    /// (never rejected, as in the tutorial and the papers; see the [module docs](self)).
    pub acc_rejection_m_s2: Option<T>,
    /// Length of the initial fast-convergence phase after initialization, s. Default 0.0 (off:
    /// the attitude is already initialized from the first accelerometer sample). `≥ 0`.
    pub init_period_s: T,
    /// How the attitude is propagated with the body rate. Default [`Propagation::Exp`].
    pub propagation: Propagation,
    /// The sensors' full-scale ranges (each `> 0` or `None`). Default [`SensorLimits::default`].
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub limits: SensorLimits<T>,
    /// Recovery after a saturated gyro sample, s: the attitude is off by an unknown amount, so
    /// the filter converges with its fast-convergence gains for this long (Mahony `init_kp`,
    /// Madgwick `init_beta_rad_s`; Robust has its own recovery, `RobustParams`). Default 2 s
    /// (Fusion's initialisation period is 3 s). `≥ 0`.
    pub recovery_time_s: T,
}

impl<T: Real> Default for CommonParams<T> {
    fn default() -> Self {
        Self {
            use_mag: true,
            declination_rad: T::zero(),
            gravity_m_s2: T::lit(9.81),
            acc_rejection_m_s2: None,
            init_period_s: T::zero(),
            propagation: Propagation::Exp,
            limits: SensorLimits::default(),
            recovery_time_s: T::lit(2.0),
        }
    }
}

impl<T: Real> CommonParams<T> {
    /// Checks every field against the table in the [module docs](self); the error names the
    /// first offending field (`limits.*` for the sensor limits).
    pub fn validate(&self) -> Result<(), ParamError> {
        if !self.declination_rad.is_finite_val() {
            return Err(ParamError::new(
                "declination_rad",
                self.declination_rad.to_f64(),
                "finite",
            ));
        }
        check_gt("gravity_m_s2", self.gravity_m_s2, 0.0, "finite and > 0")?;
        if let Some(t) = self.acc_rejection_m_s2 {
            check_gt("acc_rejection_m_s2", t, 0.0, "finite and > 0 (or None)")?;
        }
        check_ge("init_period_s", self.init_period_s, 0.0, "finite and >= 0")?;
        check_ge(
            "recovery_time_s",
            self.recovery_time_s,
            0.0,
            "finite and >= 0",
        )?;
        let l = &self.limits;
        let limits = [
            ("limits.gyr_full_scale_rad_s", l.gyr_full_scale_rad_s),
            ("limits.acc_full_scale_m_s2", l.acc_full_scale_m_s2),
            ("limits.mag_full_scale", l.mag_full_scale),
        ];
        for (name, v) in limits {
            if let Some(x) = v {
                check_gt(name, x, 0.0, "finite and > 0 (or None)")?;
            }
        }
        Ok(())
    }
}

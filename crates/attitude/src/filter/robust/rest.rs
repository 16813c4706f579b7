//! Rest detection: the gyro and the accelerometer each stay within a threshold of their
//! low-pass means (time constant `rest_filter_tau_s`, 0.5 s by default), and the gyro's mean
//! within the threshold of the bias estimate, for `rest_min_time_s` (1.5 s) — VQF's rest
//! detection (Laidig & Seel 2023). While rest is detected the gyro's mean measures the
//! bias ([`BiasFilter::rest_update`](super::bias::BiasFilter::rest_update)), the inclination
//! low-pass runs with `tau_acc_rest_s` and neither the motion-bias measurement nor the
//! magnetometer-latency estimate runs.

use super::{ramp, sat_inc, RobustParams, TIME_MAX_S};
use crate::filter::common::is_finite3;
use crate::{Real, Vec3};

/// The rest detector's state (part of [`RobustState`](super::RobustState)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RestDetector<T: Real> {
    /// Low-pass gyro, rad/s.
    #[cfg_attr(feature = "serde", serde(rename = "rest_gyr_lp"))]
    pub gyr_lp: Vec3<T>,
    /// Low-pass accelerometer, m/s².
    #[cfg_attr(feature = "serde", serde(rename = "rest_acc_lp"))]
    pub acc_lp: Vec3<T>,
    /// Gyro samples seen (saturating).
    #[cfg_attr(feature = "serde", serde(rename = "rest_gyr_n"))]
    pub gyr_n: u32,
    /// Accelerometer samples seen (saturating).
    #[cfg_attr(feature = "serde", serde(rename = "rest_acc_n"))]
    pub acc_n: u32,
    /// The last accelerometer sample was within the rest threshold.
    #[cfg_attr(feature = "serde", serde(rename = "rest_acc_ok"))]
    pub acc_ok: bool,
    /// Time the rest thresholds have held, s.
    #[cfg_attr(feature = "serde", serde(rename = "rest_time_s"))]
    pub time_s: T,
    /// Rest detected.
    #[cfg_attr(feature = "serde", serde(rename = "rest"))]
    pub at_rest: bool,
}

impl<T: Real> RestDetector<T> {
    /// Before any sample.
    pub fn initial() -> Self {
        Self {
            gyr_lp: Vec3::zeros(),
            acc_lp: Vec3::zeros(),
            gyr_n: 0,
            acc_n: 0,
            acc_ok: false,
            time_s: T::zero(),
            at_rest: false,
        }
    }

    /// `true` when every float is finite.
    pub fn is_finite(&self) -> bool {
        is_finite3(&self.gyr_lp) && is_finite3(&self.acc_lp) && self.time_s.is_finite_val()
    }

    /// The gyro part, for a valid gyro sample: its low-pass mean (gain `k`, a running mean at
    /// first), the rest time (both sensors within their thresholds; the accelerometer's verdict
    /// is that of its last sample) and the verdict, which is returned.
    #[inline]
    pub fn update_gyr(
        &mut self,
        p: &RobustParams<T>,
        gyr_rad_s: &Vec3<T>,
        bias_rad_s: &Vec3<T>,
        k: T,
        dt_s: T,
    ) -> bool {
        self.gyr_n = sat_inc(self.gyr_n);
        let k = ramp(k, self.gyr_n);
        self.gyr_lp += (gyr_rad_s - self.gyr_lp) * k;
        let th2 = p.rest_th_gyr_rad_s * p.rest_th_gyr_rad_s;
        let gyr_ok = (gyr_rad_s - self.gyr_lp).norm_squared() < th2
            && (self.gyr_lp - bias_rad_s).norm_squared() < th2;
        if gyr_ok && self.acc_ok {
            self.time_s = (self.time_s + dt_s).min(T::lit(TIME_MAX_S));
        } else {
            self.time_s = T::zero();
        }
        self.at_rest = self.time_s >= p.rest_min_time_s;
        self.at_rest
    }

    /// The accelerometer part, for a used accelerometer sample: its low-pass mean (gain `k`)
    /// and whether the sample is within `rest_th_acc_m_s2` of it.
    #[inline]
    pub fn update_acc(&mut self, p: &RobustParams<T>, acc_m_s2: &Vec3<T>, k: T) {
        self.acc_n = sat_inc(self.acc_n);
        let k = ramp(k, self.acc_n);
        self.acc_lp += (acc_m_s2 - self.acc_lp) * k;
        self.acc_ok =
            (acc_m_s2 - self.acc_lp).norm_squared() < p.rest_th_acc_m_s2 * p.rest_th_acc_m_s2;
    }
}

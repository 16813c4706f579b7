//! The GNSS receiver and the airspeed sensor of the simulated flights: their samples, rates,
//! noise and latency, drawn from their own noise stream.

use super::{FlightConfig, Truth};
use crate::geo::Geodetic;
use crate::sim::rng::SplitMix64;
use crate::Vec3;
use alloc::vec::Vec;

/// The GNSS receiver: velocity and position at `rate_hz`, white noise, latency.
#[derive(Clone, Debug, PartialEq)]
pub struct GnssConfig {
    /// Sample rate, Hz (> 0; samples at the first IMU row at or after each multiple of
    /// `1/rate_hz`).
    pub rate_hz: f64,
    /// Latency, s (≥ 0): a sample valid at `t` arrives at `t + delay_s`.
    pub delay_s: f64,
    /// White noise on each velocity axis (east, north, up), 1σ, m/s; also the reported accuracy
    /// ([`GnssSample::vel_sigma_m_s`]).
    pub vel_noise_m_s: f64,
    /// White noise on each horizontal position axis, 1σ, m.
    pub pos_noise_m: f64,
    /// White noise on the height, 1σ, m.
    pub alt_noise_m: f64,
    /// Outages `[start, end)`, s: no sample is valid inside them.
    pub outages_s: Vec<[f64; 2]>,
}

impl Default for GnssConfig {
    /// 10 Hz, 0.1 s latency, 0.1 m/s velocity noise, 0.5 m horizontal and 1 m vertical position
    /// noise, no outage (a good single-frequency receiver in open sky).
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            delay_s: 0.1,
            vel_noise_m_s: 0.1,
            pos_noise_m: 0.5,
            alt_noise_m: 1.0,
            outages_s: Vec::new(),
        }
    }
}

/// The airspeed sensor: true airspeed along body x with white noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirspeedConfig {
    /// Sample rate, Hz (> 0).
    pub rate_hz: f64,
    /// White noise, 1σ, m/s.
    pub noise_m_s: f64,
}

impl Default for AirspeedConfig {
    /// 20 Hz, 0.3 m/s.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            noise_m_s: 0.3,
        }
    }
}

/// A GNSS sample: measured at `t_valid_s` (an IMU row's time), delivered at `t_arrival_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssSample {
    /// Time of validity, s (the IMU row the sample belongs to).
    pub t_valid_s: f64,
    /// Time of arrival, `t_valid_s + delay_s`, s.
    pub t_arrival_s: f64,
    /// Latency, s (the receiver's [`GnssConfig::delay_s`]).
    pub delay_s: f64,
    /// Measured velocity, ENU, m/s.
    pub vel_enu_m_s: Vec3<f64>,
    /// The receiver's reported 1σ speed accuracy, m/s.
    pub vel_sigma_m_s: f64,
    /// Measured position (WGS-84).
    pub pos: Geodetic,
    /// Measured position in the local ENU frame, m (the same as `pos`).
    pub pos_enu_m: Vec3<f64>,
}

/// `true` when row `k` at `t` (previous row at `t − dt`) is the first at or after a multiple of
/// `1/rate_hz`.
fn epoch_at(k: usize, t: f64, dt: f64, rate_hz: f64) -> bool {
    k == 0 || (t * rate_hz + 1e-9).floor() > ((t - dt) * rate_hz + 1e-9).floor()
}

/// The GNSS and airspeed sensors: their own noise stream.
pub(super) struct AuxSensors {
    rng: SplitMix64,
    dt: f64,
}

/// Mixed into the seed of the GNSS/airspeed stream (the fractional part of √2 in hex), so that it
/// differs from the IMU's.
const AUX_STREAM: u64 = 0x6A09_E667_F3BC_C908;

impl AuxSensors {
    pub(super) fn new(cfg: &FlightConfig) -> Self {
        Self {
            rng: SplitMix64::new(cfg.seed ^ AUX_STREAM),
            dt: 1.0 / cfg.rate_hz,
        }
    }

    pub(super) fn gnss(
        &mut self,
        cfg: &FlightConfig,
        k: usize,
        t: f64,
        tr: &Truth,
    ) -> Option<GnssSample> {
        let g = cfg.gnss.as_ref()?;
        if !epoch_at(k, t, self.dt, g.rate_hz) || g.outages_s.iter().any(|o| t >= o[0] && t < o[1])
        {
            return None;
        }
        let vel = tr.vel_nav_m_s + self.rng.normal3(g.vel_noise_m_s);
        let n = self.rng.normal3(1.0);
        let pos_enu = tr.pos_nav_m
            + Vec3::new(
                n.x * g.pos_noise_m,
                n.y * g.pos_noise_m,
                n.z * g.alt_noise_m,
            );
        Some(GnssSample {
            t_valid_s: t,
            t_arrival_s: t + g.delay_s,
            delay_s: g.delay_s,
            vel_enu_m_s: vel,
            vel_sigma_m_s: g.vel_noise_m_s,
            pos: cfg.origin.from_enu_m(&pos_enu),
            pos_enu_m: pos_enu,
        })
    }

    pub(super) fn airspeed(
        &mut self,
        cfg: &FlightConfig,
        k: usize,
        t: f64,
        tr: &Truth,
    ) -> Option<f64> {
        let a = cfg.airspeed.as_ref()?;
        if !epoch_at(k, t, self.dt, a.rate_hz) {
            return None;
        }
        Some(tr.airspeed_m_s + a.noise_m_s * self.rng.normal())
    }
}

//! A simulated flight through the robust filter online with the aiding stage
//! ([`crate::filter::aiding`]), the sensors delivered as a receiver delivers them: each GNSS fix
//! at the first IMU row at or after its arrival (`t_valid + delay`), pushed with its time of
//! validity as the receiver states it (`t_valid + delay − assumed delay`), airspeed at its own
//! row. The tests of the aiding stage and `examples/aiding_flights.rs` run on it.

use super::FlightSample;
use crate::filter::aiding::{AidStatus, Aiding, AidingParams};
use crate::filter::{ImuSample, OrientationFilter, Robust, RobustParams, Status};
use crate::{ParamError, Quat, Real, Vec3};
use alloc::collections::VecDeque;
use alloc::vec::Vec;

/// Which aiding inputs reach the stage, and how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AidInputs {
    /// GNSS velocity fixes.
    pub gnss: bool,
    /// Airspeed samples.
    pub airspeed: bool,
    /// The magnetometer (9D).
    pub mag: bool,
    /// The delay the stage is told, s (`None`: the receiver's own, i.e. the right one).
    pub assumed_delay_s: Option<f64>,
}

impl Default for AidInputs {
    /// GNSS and airspeed (where the flight has them), 9D, the right delay.
    fn default() -> Self {
        Self {
            gnss: true,
            airspeed: true,
            mag: true,
            assumed_delay_s: None,
        }
    }
}

/// One row of [`run_aided`]: the estimate and the two status sets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AidedRow<T: Real> {
    /// `q_nav_body` after the row.
    pub q_nav_body: Quat<T>,
    /// The filter's status.
    pub status: Status,
    /// The aiding stage's status.
    pub aid: AidStatus,
}

/// Runs `samples` through [`Robust`] (`robust`, `use_mag` from `inputs`) and [`Aiding`]
/// (`aiding`), in `T`, one row per sample.
pub fn run_aided<T: Real>(
    samples: &[FlightSample],
    robust: RobustParams<T>,
    aiding: AidingParams<T>,
    inputs: AidInputs,
) -> Result<Vec<AidedRow<T>>, ParamError> {
    let mut p = robust;
    p.common.use_mag = inputs.mag;
    let mut filter = Robust::new(p)?;
    let mut stage = Aiding::new(aiding)?;
    let mut queue: VecDeque<(f64, f64, Vec3<f64>, f64)> = VecDeque::new();
    let lit = |v: &Vec3<f64>| Vec3::new(T::lit(v.x), T::lit(v.y), T::lit(v.z));
    let mut out = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        if let (true, Some(g)) = (inputs.gnss, &s.gnss) {
            let assumed = inputs.assumed_delay_s.unwrap_or(g.delay_s);
            queue.push_back((
                g.t_arrival_s,
                g.t_arrival_s - assumed,
                g.vel_enu_m_s,
                g.vel_sigma_m_s,
            ));
        }
        while let Some(&(t_arr, t_valid, v, sigma)) = queue.front() {
            if t_arr > s.t_s + 1e-9 {
                break;
            }
            stage.push_gnss(T::lit(t_valid), &lit(&v), T::lit(sigma));
            queue.pop_front();
        }
        if let (true, Some(v)) = (inputs.airspeed, s.airspeed_m_s) {
            stage.push_airspeed(T::lit(s.t_s), T::lit(v));
        }
        let dt = match k {
            0 => samples.get(1).map_or(0.01, |n| n.t_s - s.t_s),
            _ => s.t_s - samples[k - 1].t_s,
        };
        let imu = ImuSample {
            dt_s: T::lit(dt),
            gyr_rad_s: lit(&s.gyr_rad_s),
            acc_m_s2: Some(lit(&s.acc_m_s2)),
            mag: inputs.mag.then(|| lit(&s.mag_ut)),
        };
        let (status, aid) = stage.update_robust(&mut filter, T::lit(s.t_s), &imu);
        out.push(AidedRow {
            q_nav_body: filter.attitude(),
            status,
            aid,
        });
    }
    Ok(out)
}

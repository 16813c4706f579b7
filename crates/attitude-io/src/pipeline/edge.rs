//! The input edge: what is done to every sample once, after its reader and before any filter.
//!
//! Order, each step on every event it concerns:
//! 1. units: the reader's (each format knows its own: the CSV unit options, `--mag-unit`, the
//!    flight-log readers' conversion to SI and µT), before the event exists;
//! 2. the magnetometer left out when the filter does not use it (`--no-mag`, `use_mag=False`):
//!    a row's magnetometer cells and every separate magnetometer sample dropped;
//! 3. calibration (`--calibration`, [`crate::calib::Calibration`]): gyro bias, accelerometer
//!    bias and matrix, magnetometer hard and soft iron, in the sensor's own axes;
//! 4. the mounting rotations ([`Mountings`]: `--imu-rotation`, `--mag-rotation`,
//!    `attitude::rotation::mounting`): sensor axes → body axes, `v_body = C_body_sensor ·
//!    v_sensor`, the gyro and the accelerometer by the IMU's, the magnetometer (a row's and
//!    every separate sample) by its own, after the calibration that was estimated in the
//!    sensor's axes. A right-angle alignment changes no bit but signs (docs/mounting.md).
//!
//! GNSS velocity and position are in the navigation frame (ENU, WGS-84) and airspeed is a speed
//! along the body's x axis: the edge passes them through unchanged (no calibration, no mounting
//! rotation applies to them).
//!
//! Every route (online, offline, CLI, Python) goes through [`InputEdge::apply`], so a
//! transform added here reaches them all.

use super::input::Event;
use attitude::rotation::Mounting;

/// How the sensors sit in the body: the IMU (gyro and accelerometer) and the magnetometer
/// (the IMU's own unless a compass is mounted apart). The default: the sensors' axes are the
/// body's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mountings {
    /// The IMU's mounting.
    pub imu: Mounting<f64>,
    /// The magnetometer's mounting.
    pub mag: Mounting<f64>,
}

impl Mountings {
    /// Both are the identity (nothing to apply).
    pub fn is_identity(&self) -> bool {
        self.imu.is_identity() && self.mag.is_identity()
    }

    /// What is applied, for the summaries: `mounting: IMU -Y+X+Z, magnetometer -Y+X+Z
    /// (v_body = C·v_sensor)`.
    pub fn describe(&self) -> String {
        format!(
            "mounting applied: IMU {}, magnetometer {} (sensor axes to body axes; docs/mounting.md)",
            self.imu, self.mag
        )
    }
}

/// The command-line options of the mountings (`--imu-rotation`, `--mag-rotation`).
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct MountingOptions {
    /// How the IMU is mounted: where the body's x, y, z axes point in the sensor's axes
    /// (`+Y-X+Z`: body x = sensor +Y, body y = sensor −X; the 24 names in docs/mounting.md), or
    /// `roll,pitch,yaw` in degrees (the sensor frame in the body, ZYX). Applied to the gyro and
    /// the accelerometer (and the magnetometer unless --mag-rotation) of every sample, after
    /// --calibration, before the filter [default: +X+Y+Z].
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "AXES|R,P,Y",
            allow_hyphen_values = true,
            help_heading = "Mounting"
        )
    )]
    pub imu_rotation: Option<String>,
    /// How the magnetometer is mounted, when apart from the IMU (an external compass): as
    /// --imu-rotation [default: the IMU's].
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "AXES|R,P,Y",
            allow_hyphen_values = true,
            help_heading = "Mounting"
        )
    )]
    pub mag_rotation: Option<String>,
}

impl MountingOptions {
    /// The mountings the options name (an error names the option and says what is wrong).
    pub fn mountings(&self) -> anyhow::Result<Mountings> {
        Mountings::parse(
            self.imu_rotation.as_deref(),
            self.mag_rotation.as_deref(),
            ["--imu-rotation", "--mag-rotation"],
        )
    }
}

impl Mountings {
    /// The mountings of an IMU and a magnetometer text ([`Mounting::parse`]; the magnetometer's
    /// is the IMU's when not given); an error names the option (`names`: the IMU's, the
    /// magnetometer's, as the caller spells them) and says what is wrong.
    pub fn parse(
        imu: Option<&str>,
        mag: Option<&str>,
        names: [&str; 2],
    ) -> anyhow::Result<Mountings> {
        let parse = |name: &str, s: Option<&str>| -> anyhow::Result<Option<Mounting<f64>>> {
            s.map(|s| Mounting::parse(s).map_err(|e| anyhow::anyhow!("{name} {s}: {e}")))
                .transpose()
        };
        let imu = parse(names[0], imu)?.unwrap_or_default();
        let mag = parse(names[1], mag)?.unwrap_or(imu);
        Ok(Mountings { imu, mag })
    }
}

/// The transforms of the input edge (see the [module docs](self)); the default does nothing.
#[derive(Clone, Debug, Default)]
pub struct InputEdge {
    /// The calibration applied to every gyro, accelerometer and magnetometer sample.
    #[cfg(feature = "calib")]
    pub calibration: Option<crate::calib::Calibration>,
    /// The sensors' mountings, applied after the calibration.
    pub mountings: Mountings,
}

impl InputEdge {
    /// The event after the edge, or `None` when the edge drops it (a separate magnetometer
    /// sample when the filter does not `use_mag`).
    pub fn apply(&self, ev: Event, use_mag: bool) -> Option<Event> {
        match ev {
            Event::Imu(mut e) => {
                if !use_mag {
                    e.sample.mag = None;
                }
                #[cfg(feature = "calib")]
                if let Some(c) = &self.calibration {
                    c.apply(&mut e.sample);
                }
                let m = &self.mountings;
                e.sample.gyr_rad_s = m.imu.apply(&e.sample.gyr_rad_s);
                e.sample.acc_m_s2 = e.sample.acc_m_s2.map(|a| m.imu.apply(&a));
                e.sample.mag = e.sample.mag.map(|v| m.mag.apply(&v));
                Some(Event::Imu(e))
            }
            Event::Mag(_) if !use_mag => None,
            Event::Mag(mut e) => {
                #[cfg(feature = "calib")]
                if let Some(c) = &self.calibration {
                    e.mag = c.mag(&e.mag);
                }
                e.mag = self.mountings.mag.apply(&e.mag);
                Some(Event::Mag(e))
            }
            // GNSS (navigation frame) and airspeed (a speed along the body x axis the mounting
            // defines) are not rotated or calibrated.
            Event::Gnss(_) | Event::Airspeed(_) | Event::Rejected(_) => Some(ev),
        }
    }
}

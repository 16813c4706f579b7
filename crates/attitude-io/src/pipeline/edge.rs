//! The input edge: what is done to every sample once, after its reader and before any filter.
//!
//! Order, each step on every event it concerns:
//! 1. units: the reader's (each format knows its own: the CSV unit options, `--mag-unit`, the
//!    flight-log readers' conversion to SI and µT), before the event exists;
//! 2. the magnetometer left out when the filter does not use it (`--no-mag`, `use_mag=False`):
//!    a row's magnetometer cells and every separate magnetometer sample dropped;
//! 3. calibration (`--calibration`, [`crate::calib::Calibration`]): gyro bias, accelerometer
//!    bias and matrix, magnetometer hard and soft iron, in the sensor's own axes;
//! 4. (issue 29) the mounting rotations (`--imu-rotation`, `--mag-rotation`,
//!    `attitude::rotation::mounting`): sensor axes → body axes, after the calibration that
//!    was estimated in the sensor's axes; a new field of [`InputEdge`] applied here.
//!
//! Every route (online, offline, CLI, Python) goes through [`InputEdge::apply`], so a
//! transform added here reaches them all.

use super::input::Event;

/// The transforms of the input edge (see the [module docs](self)); the default does nothing.
#[derive(Clone, Debug, Default)]
pub struct InputEdge {
    /// The calibration applied to every gyro, accelerometer and magnetometer sample.
    #[cfg(feature = "calib")]
    pub calibration: Option<crate::calib::Calibration>,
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
                Some(Event::Imu(e))
            }
            Event::Mag(_) if !use_mag => None,
            #[cfg_attr(not(feature = "calib"), allow(unused_mut))]
            Event::Mag(mut e) => {
                #[cfg(feature = "calib")]
                if let Some(c) = &self.calibration {
                    e.mag = c.mag(&e.mag);
                }
                Some(Event::Mag(e))
            }
            Event::Rejected(r) => Some(Event::Rejected(r)),
        }
    }
}

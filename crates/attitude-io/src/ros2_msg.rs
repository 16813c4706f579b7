//! The ROS 2 message layouts the project reads and writes (feature `ros2`), in one place: the
//! bag reader ([`crate::log`]'s ROS 2 part) decodes them, the MCAP output
//! ([`crate::mcap_out`]) and the tests' bags encode them. Each struct lists the message's fields
//! in their ROS 2 Humble order (`ros2 interface show sensor_msgs/msg/Imu`, …): CDR (OMG CDR,
//! little endian, with the 4-byte encapsulation header the `cdr` crate writes) lays the fields
//! out in declaration order with their natural alignment, so the order is the layout.

use serde::{Deserialize, Serialize};

/// The CDR bytes of a message (little endian with its encapsulation header, as ROS 2 writes).
pub fn to_cdr<M: Serialize>(m: &M) -> Result<Vec<u8>, cdr::Error> {
    cdr::serialize::<_, _, cdr::CdrLe>(m, cdr::Infinite)
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in `[0, 10⁹)`.
    pub nanosec: u32,
}

impl Time {
    /// `sec + nanosec·10⁻⁹`, s.
    pub fn seconds(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }

    /// The time `t_s` in seconds: `sec = ⌊t⌋`, `nanosec` rounded and kept below 10⁹ (a
    /// non-finite time is 0).
    pub fn from_seconds(t_s: f64) -> Self {
        if !t_s.is_finite() {
            return Self { sec: 0, nanosec: 0 };
        }
        let sec = t_s.floor();
        let ns = ((t_s - sec) * 1e9).round().min(999_999_999.0);
        Self {
            sec: sec.clamp(i32::MIN as f64, i32::MAX as f64) as i32,
            nanosec: ns as u32,
        }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The stamp.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<&attitude::Vec3<f64>> for Vector3 {
    fn from(v: &attitude::Vec3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<&Vector3> for attitude::Vec3<f64> {
    fn from(v: &Vector3) -> Self {
        attitude::Vec3::new(v.x, v.y, v.z)
    }
}

/// `geometry_msgs/msg/Quaternion` (x, y, z, w).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// The identity (the message's default).
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

/// `sensor_msgs/msg/Imu`: covariances row major about x, y, z; element 0 of a covariance = −1
/// means "no estimate of this quantity", all zeros "covariance unknown" (the message
/// definition).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Stamp and frame.
    pub header: Header,
    /// The orientation.
    pub orientation: Quaternion,
    /// Its covariance, rad².
    pub orientation_covariance: [f64; 9],
    /// Angular rate, rad/s.
    pub angular_velocity: Vector3,
    /// Its covariance.
    pub angular_velocity_covariance: [f64; 9],
    /// Specific force, m/s².
    pub linear_acceleration: Vector3,
    /// Its covariance.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `sensor_msgs/msg/MagneticField` (tesla).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MagneticField {
    /// Stamp and frame.
    pub header: Header,
    /// The field, T.
    pub magnetic_field: Vector3,
    /// Its covariance.
    pub magnetic_field_covariance: [f64; 9],
}

/// `sensor_msgs/msg/NavSatStatus`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NavSatStatus {
    /// −1: no fix, 0: fix, 1: SBAS, 2: GBAS.
    pub status: i8,
    /// The constellations.
    pub service: u16,
}

/// `sensor_msgs/msg/NavSatFix`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NavSatFix {
    /// Stamp (time of validity) and frame.
    pub header: Header,
    /// Fix status.
    pub status: NavSatStatus,
    /// Latitude, degrees.
    pub latitude: f64,
    /// Longitude, degrees.
    pub longitude: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub altitude: f64,
    /// ENU position covariance, m².
    pub position_covariance: [f64; 9],
    /// How the covariance is known.
    pub position_covariance_type: u8,
}

/// `geometry_msgs/msg/Twist`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity.
    pub linear: Vector3,
    /// Angular velocity.
    pub angular: Vector3,
}

/// `geometry_msgs/msg/TwistStamped`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The twist.
    pub twist: Twist,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// The 6×6 row-major covariance (x, y, z, rot x, rot y, rot z) in two halves (serde's
    /// arrays stop at 32 elements; CDR lays a fixed array out element by element either way).
    pub covariance: ([f64; 18], [f64; 18]),
}

/// `geometry_msgs/msg/TwistWithCovarianceStamped`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovarianceStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The twist and its covariance.
    pub twist: TwistWithCovariance,
}

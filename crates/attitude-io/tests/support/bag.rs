//! ROS 2 bags (MCAP, CDR little endian, the `sensor_msgs` layouts of ROS 2 Humble) written with
//! known values, for the bag reader's tests and the `ros2_metadata` fuzz target
//! (`fuzz/fuzz_targets/ros2_metadata.rs` includes this file).
#![allow(dead_code)]

use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Serialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}
#[derive(Serialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}
#[derive(Serialize)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}
#[derive(Serialize)]
struct Q {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}
#[derive(Serialize)]
struct Imu {
    header: Header,
    orientation: Q,
    orientation_covariance: [f64; 9],
    angular_velocity: V3,
    angular_velocity_covariance: [f64; 9],
    linear_acceleration: V3,
    linear_acceleration_covariance: [f64; 9],
}
#[derive(Serialize)]
struct Mag {
    header: Header,
    magnetic_field: V3,
    magnetic_field_covariance: [f64; 9],
}

fn header(t_ns: u64) -> Header {
    Header {
        stamp: Time {
            sec: (t_ns / 1_000_000_000) as i32,
            nanosec: (t_ns % 1_000_000_000) as u32,
        },
        frame_id: "imu_link".into(),
    }
}

/// How [`write_bag`] lays the bag out.
#[derive(Clone, Copy, Debug)]
pub struct BagLayout {
    /// IMU rows per topic (at 100 Hz from t = 1 s).
    pub n_imu: u64,
    /// `/imu` carries its orientation (covariance ≥ 0), else covariance −1.
    pub with_orientation: bool,
    /// Chunk size in bytes (`None`: the messages outside chunks).
    pub chunk_size: Option<u64>,
    /// zstd-compressed chunks.
    pub zstd: bool,
}

impl Default for BagLayout {
    fn default() -> Self {
        Self {
            n_imu: 100,
            with_orientation: true,
            chunk_size: Some(1 << 20),
            zstd: false,
        }
    }
}

/// Writes a bag: `/imu` (orientation given when `with_orientation`), `/imu2` (none), both
/// `n_imu` rows at 100 Hz from t = 1 s (gyro z 0.1 and 0.2 rad/s, accelerometer z 9.81 m/s²),
/// and `/mag` (0, 20, −40 µT) 3 ms after every fourth IMU row, from k = 1.
pub fn write_bag(path: &Path, layout: BagLayout) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let opts = mcap::WriteOptions::new()
        .use_chunks(layout.chunk_size.is_some())
        .chunk_size(layout.chunk_size)
        .compression(layout.zstd.then_some(mcap::Compression::Zstd));
    let mut w = opts.create(f).unwrap();
    let si = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", b"").unwrap();
    let sm = w
        .add_schema("sensor_msgs/msg/MagneticField", "ros2msg", b"")
        .unwrap();
    let meta = BTreeMap::new();
    let ci = w.add_channel(si, "/imu", "cdr", &meta).unwrap();
    let ci2 = w.add_channel(si, "/imu2", "cdr", &meta).unwrap();
    let cm = w.add_channel(sm, "/mag", "cdr", &meta).unwrap();
    let half = std::f64::consts::FRAC_1_SQRT_2;
    for k in 0..layout.n_imu {
        let t = 1_000_000_000 + k * 10_000_000; // 1 s + k·10 ms
        for (ch, gz) in [(ci, 0.1), (ci2, 0.2)] {
            let m = Imu {
                header: header(t),
                // 90° about z: facing north in ENU.
                orientation: Q {
                    x: 0.0,
                    y: 0.0,
                    z: half,
                    w: half,
                },
                orientation_covariance: [if layout.with_orientation && ch == ci {
                    0.01
                } else {
                    -1.0
                }; 9],
                angular_velocity: V3 {
                    x: 0.0,
                    y: 0.0,
                    z: gz,
                },
                angular_velocity_covariance: [0.0; 9],
                linear_acceleration: V3 {
                    x: 0.0,
                    y: 0.0,
                    z: 9.81,
                },
                linear_acceleration_covariance: [0.0; 9],
            };
            let data = cdr::serialize::<_, _, cdr::CdrLe>(&m, cdr::Infinite).unwrap();
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: k as u32,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
        if k % 4 == 1 {
            let m = Mag {
                header: header(t + 3_000_000),
                magnetic_field: V3 {
                    x: 0.0,
                    y: 20e-6,
                    z: -40e-6,
                },
                magnetic_field_covariance: [0.0; 9],
            };
            let data = cdr::serialize::<_, _, cdr::CdrLe>(&m, cdr::Infinite).unwrap();
            let h = mcap::records::MessageHeader {
                channel_id: cm,
                sequence: k as u32,
                log_time: t + 3_000_000,
                publish_time: t + 3_000_000,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
    }
    w.finish().unwrap();
}

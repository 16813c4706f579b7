//! ROS 2 bags (MCAP, CDR little endian, the `sensor_msgs` layouts of ROS 2 Humble) written with
//! known values, for the bag reader's tests and the `ros2_metadata` fuzz target
//! (`fuzz/fuzz_targets/ros2_metadata.rs` includes this file).
#![allow(dead_code)]

use attitude_io::ros2_msg::{
    to_cdr, Header, Imu, MagneticField, NavSatFix, NavSatStatus, Quaternion as Q, Time, Twist,
    TwistStamped, TwistWithCovariance, TwistWithCovarianceStamped, Vector3 as V3,
};
use std::collections::BTreeMap;
use std::path::Path;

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
            let data = to_cdr(&m).unwrap();
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: k as u32,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
        if k % 4 == 1 {
            let m = MagneticField {
                header: header(t + 3_000_000),
                magnetic_field: V3 {
                    x: 0.0,
                    y: 20e-6,
                    z: -40e-6,
                },
                magnetic_field_covariance: [0.0; 9],
            };
            let data = to_cdr(&m).unwrap();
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

/// The GNSS messages of [`write_gnss_bag`]: fix `k` at `1 s + k·200 ms`, position
/// (47 + k·10⁻⁵ °, 8.5 °, 500 + k m), velocity ENU (1, 2 + k, −0.5) m/s.
pub fn gnss_fix(k: u64) -> (f64, [f64; 3], [f64; 3]) {
    let kf = k as f64;
    (
        1.0 + 0.2 * kf,
        [47.0 + kf * 1e-5, 8.5, 500.0 + kf],
        [1.0, 2.0 + kf, -0.5],
    )
}

/// Writes a bag with `/imu` (100 Hz from 1 s, 200 rows), `/fix` (`sensor_msgs/NavSatFix` at
/// 5 Hz from 1 s, 10 messages [`gnss_fix`]; message 3 has status −1, no fix), `/vel`
/// (`geometry_msgs/TwistStamped`, the same stamps and values) and `/vel_cov`
/// (`TwistWithCovarianceStamped`: σ²_xx = 0.04, σ²_yy = 0.09, so σ = 0.3 m/s).
pub fn write_gnss_bag(path: &Path) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new().create(f).unwrap();
    let meta = BTreeMap::new();
    let si = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", b"").unwrap();
    let sf = w
        .add_schema("sensor_msgs/msg/NavSatFix", "ros2msg", b"")
        .unwrap();
    let st = w
        .add_schema("geometry_msgs/msg/TwistStamped", "ros2msg", b"")
        .unwrap();
    let sc = w
        .add_schema(
            "geometry_msgs/msg/TwistWithCovarianceStamped",
            "ros2msg",
            b"",
        )
        .unwrap();
    let ci = w.add_channel(si, "/imu", "cdr", &meta).unwrap();
    let cf = w.add_channel(sf, "/fix", "cdr", &meta).unwrap();
    let cv = w.add_channel(st, "/vel", "cdr", &meta).unwrap();
    let cc = w.add_channel(sc, "/vel_cov", "cdr", &meta).unwrap();
    let mut put = |ch: u16, t: u64, data: Result<Vec<u8>, cdr::Error>| {
        let data = data.unwrap();
        let h = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&h, &data).unwrap();
    };
    for k in 0..200u64 {
        let t = 1_000_000_000 + k * 10_000_000;
        let m = Imu {
            header: header(t),
            orientation: Q {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
            orientation_covariance: [-1.0; 9],
            angular_velocity: V3 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            },
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: V3 {
                x: 0.0,
                y: 0.0,
                z: 9.81,
            },
            linear_acceleration_covariance: [0.0; 9],
        };
        put(ci, t, to_cdr(&m));
        if k % 20 == 0 {
            let j = k / 20;
            let (ts, p, v) = gnss_fix(j);
            let tn = (ts * 1e9).round() as u64;
            let fix = NavSatFix {
                header: header(tn),
                status: NavSatStatus {
                    status: if j == 3 { -1 } else { 0 },
                    service: 1,
                },
                latitude: p[0],
                longitude: p[1],
                altitude: p[2],
                position_covariance: [0.0; 9],
                position_covariance_type: 0,
            };
            put(cf, tn, to_cdr(&fix));
            let twist = || Twist {
                linear: V3 {
                    x: v[0],
                    y: v[1],
                    z: v[2],
                },
                angular: V3 {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
            };
            put(
                cv,
                tn,
                to_cdr(&TwistStamped {
                    header: header(tn),
                    twist: twist(),
                }),
            );
            let mut cov = ([0.0; 18], [0.0; 18]);
            cov.0[0] = 0.04;
            cov.0[7] = 0.09;
            put(
                cc,
                tn,
                to_cdr(&TwistWithCovarianceStamped {
                    header: header(tn),
                    twist: TwistWithCovariance {
                        twist: twist(),
                        covariance: cov,
                    },
                }),
            );
        }
    }
    w.finish().unwrap();
}

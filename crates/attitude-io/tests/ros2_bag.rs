//! A ROS 2 bag written here (MCAP, CDR little endian, the `sensor_msgs` layouts of ROS 2
//! Humble) with known values: the reader's units, topic selection, and `Imu.orientation` as the
//! reference only when its covariance says it is given (REP-145).

use attitude_io::log::{FlightLog, LogOptions, ReferenceKind};
use serde::Serialize;
use std::collections::BTreeMap;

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

/// Writes a bag: `/imu` (orientation given when `with_orientation`), `/imu2` (none), `/mag`.
fn write_bag(path: &std::path::Path, with_orientation: bool) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::Writer::new(f).unwrap();
    let si = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", b"").unwrap();
    let sm = w
        .add_schema("sensor_msgs/msg/MagneticField", "ros2msg", b"")
        .unwrap();
    let meta = BTreeMap::new();
    let ci = w.add_channel(si, "/imu", "cdr", &meta).unwrap();
    let ci2 = w.add_channel(si, "/imu2", "cdr", &meta).unwrap();
    let cm = w.add_channel(sm, "/mag", "cdr", &meta).unwrap();
    let half = std::f64::consts::FRAC_1_SQRT_2;
    for k in 0..100u64 {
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
                orientation_covariance: [if with_orientation && ch == ci {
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

#[test]
fn bag_units_topics_and_orientation_reference() {
    let dir = std::env::temp_dir().join(format!("attitude-bag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("b.mcap");
    write_bag(&p, true);
    let log = FlightLog::open(&p, &LogOptions::default()).unwrap();
    assert_eq!(log.imu_source, "/imu", "the first Imu topic in name order");
    assert_eq!(log.imu.len(), 100);
    assert!((log.imu[0].t_s - 1.0).abs() < 1e-12 && (log.imu[99].t_s - 1.99).abs() < 1e-9);
    assert_eq!(log.imu[5].gyr_rad_s.z, 0.1);
    assert_eq!(log.imu[5].acc_m_s2.z, 9.81);
    // Tesla → µT, at the magnetometer's own stamps.
    assert_eq!(log.mag.len(), 25);
    assert!((log.mag[0].mag_ut.y - 20.0).abs() < 1e-9 && (log.mag[0].mag_ut.z + 40.0).abs() < 1e-9);
    assert!((log.mag[0].t_s - 1.013).abs() < 1e-9);
    let r = log
        .reference
        .as_ref()
        .expect("orientation_covariance[0] ≥ 0: a reference");
    assert_eq!(r.kind, ReferenceKind::Onboard);
    assert_eq!(r.rows.len(), 100);
    let yaw = attitude::rotation::EulerZyx::from_quat(&r.rows[0].q_nav_body).to_degrees()[2];
    assert!((yaw - 90.0).abs() < 1e-9);
    // Another topic; no orientation there.
    let o = LogOptions {
        imu_topic: Some("/imu2".into()),
        mag_topic: Some("none".into()),
        ..LogOptions::default()
    };
    let log2 = FlightLog::open(&p, &o).unwrap();
    assert_eq!(log2.imu[5].gyr_rad_s.z, 0.2);
    assert!(log2.reference.is_none() && log2.mag.is_empty());
    // A topic that is not there is an error that names it.
    let o = LogOptions {
        mag_topic: Some("/nope".into()),
        ..LogOptions::default()
    };
    let e = FlightLog::open(&p, &o).unwrap_err().to_string();
    assert!(e.contains("/nope"), "{e}");
    // Covariance −1: no reference.
    write_bag(&p, false);
    assert!(FlightLog::open(&p, &LogOptions::default())
        .unwrap()
        .reference
        .is_none());
    std::fs::remove_dir_all(&dir).ok();
}

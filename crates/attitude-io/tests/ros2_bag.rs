//! A ROS 2 bag written here (MCAP, CDR little endian, the `sensor_msgs` layouts of ROS 2
//! Humble) with known values: the reader's units, topic selection, and `Imu.orientation` as the
//! reference only when its covariance says it is given (REP-145).

use attitude_io::log::{FlightLog, LogOptions, ReferenceKind};

mod support;
use support::bag::{write_bag, BagLayout};

#[test]
fn bag_units_topics_and_orientation_reference() {
    let dir = std::env::temp_dir().join(format!("attitude-bag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("b.mcap");
    write_bag(&p, BagLayout::default());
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
    write_bag(
        &p,
        BagLayout {
            with_orientation: false,
            ..BagLayout::default()
        },
    );
    assert!(FlightLog::open(&p, &LogOptions::default())
        .unwrap()
        .reference
        .is_none());
    std::fs::remove_dir_all(&dir).ok();
}

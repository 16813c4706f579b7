//! Flight-log boundary rules without log files: format detection by content (not by name),
//! the frame conversions, declination, the event order, and the gyro-unconfirmed jumps.

use attitude::rotation::{quat_from_rotvec, EulerZyx};
use attitude::Vec3;
use attitude_io::log::{
    detect, frd_to_flu, magnetic_to_true, ned_frd_wxyz_to_enu_flu, unconfirmed_jumps, Event,
    FlightLog, ImuRow, LogFormat, MagRow, RefRow, DATAFLASH_MAGIC, MCAP_MAGIC, ULOG_MAGIC,
};
use std::path::Path;

#[test]
fn format_by_content_not_by_name() {
    let dir = std::env::temp_dir().join(format!("attitude-detect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let mut ulog = ULOG_MAGIC.to_vec();
    ulog.push(1);
    assert_eq!(detect(&write("a.csv", &ulog)).unwrap(), LogFormat::Ulog);
    assert_eq!(
        detect(&write("b.log", &[0xA3, 0x95, 0x80])).unwrap(),
        LogFormat::DataFlash
    );
    assert_eq!(DATAFLASH_MAGIC, [0xA3, 0x95]);
    assert_eq!(
        detect(&write("c.bin", &MCAP_MAGIC)).unwrap(),
        LogFormat::Ros2
    );
    assert_eq!(
        detect(&write("d.ulg", b"t,gyr_x\n")).unwrap(),
        LogFormat::Csv
    );
    assert_eq!(detect(&write("e.ulg", b"")).unwrap(), LogFormat::Csv);
    // A folder is a bag when it has metadata.yaml.
    let bag = dir.join("bag");
    std::fs::create_dir_all(&bag).unwrap();
    assert_eq!(detect(&bag).unwrap(), LogFormat::Csv);
    std::fs::write(bag.join("metadata.yaml"), "x: 1\n").unwrap();
    assert_eq!(detect(&bag).unwrap(), LogFormat::Ros2);
    // A CSV is not a flight log; a broken ULog is an error, not a panic.
    assert!(FlightLog::open(&dir.join("d.ulg"), &Default::default()).is_err());
    assert!(FlightLog::open(&dir.join("a.csv"), &Default::default()).is_err());
    assert!(detect(Path::new("/nonexistent/x.ulg")).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn frd_ned_to_flu_enu() {
    // Body FRD aligned with NED (level, nose north) is, in ENU/FLU, level with yaw +90°.
    let q = ned_frd_wxyz_to_enu_flu([1.0, 0.0, 0.0, 0.0]).unwrap();
    let [r, p, y] = EulerZyx::from_quat(&q).to_degrees();
    assert!(
        r.abs() < 1e-9 && p.abs() < 1e-9 && (y - 90.0).abs() < 1e-9,
        "{r} {p} {y}"
    );
    // Nose up 10° (FRD pitch +10° in NED) is pitch −10° about FLU's y (left): nose up.
    let q_ned = EulerZyx::new(0.0, 10f64.to_radians(), 0.0).to_quat();
    let w = attitude::rotation::quat_to_wxyz(&q_ned);
    let q = ned_frd_wxyz_to_enu_flu(w).unwrap();
    let nose = q * Vec3::x();
    assert!(
        (nose.z - 10f64.to_radians().sin()).abs() < 1e-12,
        "{nose:?}"
    );
    // Vectors: gravity reaction (−g on FRD z at rest) is +g on FLU z.
    assert_eq!(frd_to_flu([0.1, 0.2, -9.81]), Vec3::new(0.1, -0.2, 9.81));
    assert!(ned_frd_wxyz_to_enu_flu([0.0; 4]).is_none());
    assert!(ned_frd_wxyz_to_enu_flu([f64::NAN, 0.0, 0.0, 0.0]).is_none());
}

#[test]
fn declination_turns_magnetic_to_true_north() {
    // Facing magnetic north (ENU yaw 90°) with declination +10° east is true heading 10°,
    // i.e. ENU yaw 80°.
    let q = EulerZyx::new(0.0, 0.0, 90f64.to_radians()).to_quat();
    let t = magnetic_to_true(&q, 10f64.to_radians());
    let y = EulerZyx::from_quat(&t).to_degrees()[2];
    assert!((y - 80.0).abs() < 1e-9, "{y}");
}

fn imu(t: f64, w: Vec3<f64>) -> ImuRow {
    ImuRow {
        t_s: t,
        gyr_rad_s: w,
        acc_m_s2: Vec3::new(0.0, 0.0, 9.81),
    }
}

#[test]
fn events_interleave_by_time_imu_first() {
    let mut log = FlightLog::empty(Path::new("x"), LogFormat::Ulog);
    log.imu = (0..4)
        .map(|k| imu(k as f64 * 0.01, Vec3::zeros()))
        .collect();
    log.mag = [0.005, 0.02, 0.05]
        .iter()
        .map(|&t| MagRow {
            t_s: t,
            mag_ut: Vec3::x(),
        })
        .collect();
    assert_eq!(
        log.events(),
        vec![
            Event::Imu(0),
            Event::Mag(0),
            Event::Imu(1),
            Event::Imu(2),
            Event::Mag(1),
            Event::Imu(3),
            Event::Mag(2)
        ]
    );
}

#[test]
fn a_jump_the_gyro_does_not_confirm_is_found_and_a_turn_it_confirms_is_not() {
    // 0.5 rad/s about z for 2 s at 200 Hz; the reference follows it at 20 Hz exactly, then
    // jumps by 30° in heading at t = 1.5 s.
    let w = Vec3::new(0.0, 0.0, 0.5);
    let imu_rows: Vec<ImuRow> = (0..=400).map(|k| imu(k as f64 * 0.005, w)).collect();
    let refs: Vec<RefRow> = (0..=40)
        .map(|k| {
            let t = k as f64 * 0.05;
            let mut q = quat_from_rotvec(&(w * t));
            if t >= 1.5 {
                q = quat_from_rotvec(&(Vec3::z() * 30f64.to_radians())) * q;
            }
            RefRow {
                t_s: t,
                q_nav_body: q,
            }
        })
        .collect();
    let j = unconfirmed_jumps(&imu_rows, &refs);
    assert_eq!(j.len(), 1, "{j:?}");
    assert!((j[0].t_s - 1.5).abs() < 1e-9);
    assert!((j[0].angle_rad.to_degrees() - 30.0).abs() < 0.5);
}

/// A DataFlash file whose FMT record declares a message length below the 3-byte header: the
/// decoder crate computes `length − 3` on it. Reading it is an error (or an empty log), never a
/// panic that reaches the caller.
#[test]
fn a_crafted_dataflash_fmt_record_is_an_error_not_a_panic() {
    let dir = std::env::temp_dir().join(format!("attitude-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = vec![0xA3, 0x95, 0x80];
    // FMT body: type, length, name[4], format[16], columns[64].
    bytes.extend_from_slice(&[0x81, 0x01]);
    bytes.extend_from_slice(b"IMU\0");
    bytes.extend_from_slice(&[b'f'; 16]);
    bytes.extend_from_slice(&[b'a'; 64]);
    // A message of the crafted type.
    bytes.extend_from_slice(&[0xA3, 0x95, 0x81, 0, 0, 0, 0]);
    let p = dir.join("crafted.bin");
    std::fs::write(&p, &bytes).unwrap();
    let r = std::panic::catch_unwind(|| FlightLog::open(&p, &Default::default()));
    assert!(r.is_ok(), "the reader panicked");
    assert!(r.unwrap().is_err(), "a log without IMU samples is an error");
    std::fs::remove_dir_all(&dir).ok();
}

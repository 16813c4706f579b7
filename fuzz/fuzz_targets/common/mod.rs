//! What every flight-log fuzz target checks: the input as a file, read by
//! `attitude_io::log::FlightLog::open` (the route of `attitude info`, `run` and `eval`), and the
//! result's contract.
//!
//! - It never panics, hangs or allocates without bound (libFuzzer's `-rss_limit_mb` and
//!   `-timeout` turn the last two into crashes).
//! - An error names the file (or the bag folder).
//! - A log has IMU rows; IMU, magnetometer and reference times are finite and strictly
//!   increasing; reference attitudes are finite unit quaternions; every note is text.
//! - The robust filter over the log (the pipeline, `attitude_io::pipeline::estimate`, as
//!   `attitude run` runs it) gives one finite unit attitude per IMU row, whatever the values
//!   (NaN, inf, 1e300).
#![allow(dead_code)]

use attitude_io::log::{FlightLog, LogOptions};
use attitude_io::pipeline::{self, FilterName, FilterSpec, Input, InputEdge, RowOutcome, RunSpec};
use std::path::{Path, PathBuf};

/// A directory of this process for the inputs: in memory (`/dev/shm`) where there is one.
pub fn work_dir(target: &str) -> PathBuf {
    let shm = Path::new("/dev/shm");
    let base = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let d = base.join(format!("attitude-fuzz-{target}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `bytes` with its first `magic.len()` bytes replaced by `magic` (the format is found by
/// content: without its magic the input would only test the "not a flight log" error).
pub fn with_magic(magic: &[u8], bytes: &[u8]) -> Vec<u8> {
    let mut v = magic.to_vec();
    v.extend_from_slice(bytes.get(magic.len()..).unwrap_or(&[]));
    v
}

/// Log options chosen by one control byte.
pub fn options(k: u8) -> LogOptions {
    let d = LogOptions::default();
    match k % 4 {
        0 => d,
        1 => LogOptions {
            mag_topic: Some("none".into()),
            ..d
        },
        2 => LogOptions {
            instance: Some(1),
            ..d
        },
        _ => LogOptions {
            imu_topic: Some(match k % 3 {
                0 => "vehicle_imu".into(),
                1 => "/imu".into(),
                _ => "IMU".into(),
            }),
            ..d
        },
    }
}

fn strictly_increasing(t: impl Iterator<Item = f64>, what: &str) {
    let mut last = f64::NEG_INFINITY;
    for v in t {
        assert!(v.is_finite() && v > last, "{what}: time {v} after {last}");
        last = v;
    }
}

/// Opens `path` as a flight log and checks the contract of the module docs.
pub fn check_open(path: &Path, opts: &LogOptions) {
    let log = match FlightLog::open(path, opts) {
        Ok(log) => log,
        Err(e) => {
            let msg = format!("{e:#}");
            let name = path.file_name().unwrap().to_string_lossy();
            assert!(
                msg.contains(&*name),
                "an error that does not name {name}: {msg}"
            );
            return;
        }
    };
    assert!(!log.imu.is_empty(), "a log without IMU rows");
    strictly_increasing(log.imu.iter().map(|r| r.t_s), "IMU");
    strictly_increasing(log.mag.iter().map(|r| r.t_s), "magnetometer");
    if let Some(r) = &log.reference {
        strictly_increasing(r.rows.iter().map(|r| r.t_s), "reference");
        for row in &r.rows {
            let q = row.q_nav_body;
            assert!((q.coords.norm() - 1.0).abs() < 1e-9, "reference {q:?}");
        }
    }
    for n in &log.notes {
        assert!(!n.trim().is_empty(), "an empty note");
    }
    let n_imu = log.imu.len();
    let spec = RunSpec::online(FilterSpec::default_for(FilterName::Robust));
    let mut input = Input::from_flight_log(log);
    let (rows, _) = pipeline::estimate(&mut input, &InputEdge::default(), &spec).unwrap();
    assert_eq!(rows.len(), n_imu, "one attitude per IMU row");
    for r in &rows {
        assert!(
            matches!(r.outcome, RowOutcome::Filter(_)),
            "a flight-log row rejected"
        );
        let q = r.q_nav_body;
        assert!(q.coords.iter().all(|c| c.is_finite()), "{q:?}");
        assert!((q.coords.norm() - 1.0).abs() < 1e-12, "{q:?}");
    }
}

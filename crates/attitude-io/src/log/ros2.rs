//! ROS 2 bags in MCAP storage (a bag folder with `metadata.yaml`, or one `.mcap` file) through
//! the `mcap` crate, messages decoded from CDR (OMG CDR with the 4-byte encapsulation header,
//! the ROS 2 default) by the `cdr` crate.
//!
//! Messages: `sensor_msgs/msg/Imu` (`angular_velocity` rad/s, `linear_acceleration` m/s², body
//! FLU per REP-103; `orientation` = `q_enu_flu` and used as the reference when
//! `orientation_covariance[0] ≥ 0`, REP-145: −1 marks "no orientation") and
//! `sensor_msgs/msg/MagneticField` (`magnetic_field`, tesla → µT). Times are the header stamps
//! (`sec + nanosec·10⁻⁹`). Default topics: the first topic of each type, in name order;
//! `--imu-topic`, `--mag-topic` choose others.

use super::{
    span, FlightLog, ImuRow, LogFormat, LogOptions, MagRow, RefRow, Reference, ReferenceKind,
    StreamInfo,
};
use anyhow::{anyhow, bail, Context, Result};
use attitude::Vec3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const IMU_TYPE: &str = "sensor_msgs/msg/Imu";
const MAG_TYPE: &str = "sensor_msgs/msg/MagneticField";

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}

#[derive(Deserialize)]
struct Header {
    stamp: Time,
    #[allow(dead_code)]
    frame_id: String,
}

#[derive(Deserialize)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(Deserialize)]
struct Imu {
    header: Header,
    orientation: Quaternion,
    orientation_covariance: [f64; 9],
    angular_velocity: Vector3,
    #[allow(dead_code)]
    angular_velocity_covariance: [f64; 9],
    linear_acceleration: Vector3,
    #[allow(dead_code)]
    linear_acceleration_covariance: [f64; 9],
}

#[derive(Deserialize)]
struct MagneticField {
    header: Header,
    magnetic_field: Vector3,
    #[allow(dead_code)]
    magnetic_field_covariance: [f64; 9],
}

fn stamp_s(h: &Header) -> f64 {
    h.stamp.sec as f64 + h.stamp.nanosec as f64 * 1e-9
}

fn v3(v: &Vector3) -> Vec3<f64> {
    Vec3::new(v.x, v.y, v.z)
}

/// The MCAP files of a bag: the file itself, or the `relative_file_paths` of a bag folder's
/// `metadata.yaml` (every `*.mcap` in the folder when that list cannot be read).
fn mcap_files(path: &Path) -> Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let meta = std::fs::read_to_string(path.join("metadata.yaml"))
        .with_context(|| format!("cannot read {}/metadata.yaml", path.display()))?;
    if let Some(id) = meta
        .lines()
        .find_map(|l| l.trim().strip_prefix("storage_identifier:"))
    {
        let id = id.trim().trim_matches('\'').trim_matches('"');
        if id != "mcap" {
            bail!(
                "{}: storage '{id}' (only MCAP bags are read; convert with `ros2 bag convert`)",
                path.display()
            );
        }
    }
    // The block list under `relative_file_paths:` (one `- name` per line).
    let mut files = vec![];
    let mut inside = false;
    for l in meta.lines() {
        let t = l.trim();
        if t.starts_with("relative_file_paths:") {
            inside = true;
            continue;
        }
        if inside {
            match t.strip_prefix("- ") {
                Some(f) => files.push(path.join(f.trim().trim_matches('\'').trim_matches('"'))),
                None => break,
            }
        }
    }
    if files.is_empty() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
            .collect();
        v.sort();
        files = v;
    }
    if files.is_empty() {
        bail!("{}: a bag folder without .mcap files", path.display());
    }
    Ok(files)
}

/// Reads a ROS 2 bag (see the module docs for the messages and conversions).
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let files = mcap_files(path)?;
    // First pass over the channels: topic → (type, count, stamps).
    struct Topic {
        kind: String,
        count: usize,
        t: Vec<f64>,
    }
    let mut topics: BTreeMap<String, Topic> = BTreeMap::new();
    let mut imu_msgs: BTreeMap<String, Vec<Imu>> = BTreeMap::new();
    let mut mag_msgs: BTreeMap<String, Vec<MagneticField>> = BTreeMap::new();
    let mut bad: BTreeMap<String, usize> = BTreeMap::new();
    for f in &files {
        let buf = std::fs::read(f).with_context(|| format!("cannot read {}", f.display()))?;
        let stream = mcap::MessageStream::new(&buf)
            .map_err(|e| anyhow!("{}: not an MCAP file: {e}", f.display()))?;
        for m in stream {
            let m = m.map_err(|e| anyhow!("{}: {e}", f.display()))?;
            let kind = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            let topic = topics.entry(m.channel.topic.clone()).or_insert(Topic {
                kind: kind.clone(),
                count: 0,
                t: vec![],
            });
            topic.count += 1;
            let cdr_ok = m.channel.message_encoding == "cdr";
            match kind.as_str() {
                IMU_TYPE if cdr_ok => match cdr::deserialize::<Imu>(&m.data) {
                    Ok(v) => {
                        topic.t.push(stamp_s(&v.header));
                        imu_msgs.entry(m.channel.topic.clone()).or_default().push(v);
                    }
                    Err(_) => *bad.entry(m.channel.topic.clone()).or_default() += 1,
                },
                MAG_TYPE if cdr_ok => match cdr::deserialize::<MagneticField>(&m.data) {
                    Ok(v) => {
                        topic.t.push(stamp_s(&v.header));
                        mag_msgs.entry(m.channel.topic.clone()).or_default().push(v);
                    }
                    Err(_) => *bad.entry(m.channel.topic.clone()).or_default() += 1,
                },
                _ => topic.t.push(m.log_time as f64 * 1e-9),
            }
        }
    }
    let mut log = FlightLog::empty(path, LogFormat::Ros2);
    for (t, n) in &bad {
        log.notes.push(format!(
            "{n} messages of {t} could not be decoded (CDR) and were skipped"
        ));
    }
    let imu_topic = match &opts.imu_topic {
        Some(t) => t.clone(),
        None => imu_msgs
            .keys()
            .next()
            .cloned()
            .ok_or_else(|| anyhow!("{}: no {IMU_TYPE} topic", path.display()))?,
    };
    let imu = imu_msgs
        .get(&imu_topic)
        .ok_or_else(|| anyhow!("{}: no {IMU_TYPE} messages on {imu_topic}", path.display()))?;
    let mut ref_rows = vec![];
    for m in imu {
        let t_s = stamp_s(&m.header);
        log.imu.push(ImuRow {
            t_s,
            gyr_rad_s: v3(&m.angular_velocity),
            acc_m_s2: v3(&m.linear_acceleration),
        });
        if m.orientation_covariance[0] >= 0.0 {
            let o = &m.orientation;
            if let Some(q) = attitude::rotation::try_quat_from_wxyz([o.w, o.x, o.y, o.z]) {
                ref_rows.push(RefRow { t_s, q_nav_body: q });
            }
        }
    }
    log.imu_source = imu_topic.clone();
    if !ref_rows.is_empty() {
        log.reference = Some(Reference {
            kind: ReferenceKind::Onboard,
            source: format!("{imu_topic} orientation"),
            rows: ref_rows,
        });
    }
    let mag_topic = match opts.mag_topic.as_deref() {
        Some("none") => None,
        Some(t) => {
            if !mag_msgs.contains_key(t) {
                bail!("{}: no {MAG_TYPE} messages on {t}", path.display());
            }
            Some(t.to_string())
        }
        None => mag_msgs.keys().next().cloned(),
    };
    if let Some(t) = &mag_topic {
        for m in &mag_msgs[t] {
            log.mag.push(MagRow {
                t_s: stamp_s(&m.header),
                mag_ut: v3(&m.magnetic_field) * 1e6,
            });
        }
        log.mag_source = Some(t.clone());
    }
    log.streams = topics
        .into_iter()
        .map(|(name, t)| {
            let role = if name == imu_topic {
                Some(if log.reference.is_some() {
                    "imu+reference"
                } else {
                    "imu"
                })
            } else if mag_topic.as_deref() == Some(name.as_str()) {
                Some("mag")
            } else {
                None
            };
            StreamInfo {
                span_s: span(t.t.iter().copied()),
                name,
                instance: 0,
                kind: t.kind,
                count: t.count,
                role,
            }
        })
        .collect();
    Ok(log)
}

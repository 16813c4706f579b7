//! PX4 ULog (`.ulg`) through the `px4-ulog` crate.
//!
//! Streams used (PX4 message definitions, `msg/*.msg` of PX4-Autopilot):
//! - IMU: `sensor_combined` (`gyro_rad[3]` rad/s, `accelerometer_m_s2[3]` m/s², body FRD,
//!   at `timestamp`); when it is absent, `vehicle_imu` (`delta_angle[3]` rad and
//!   `delta_velocity[3]` m/s over `delta_angle_dt` / `delta_velocity_dt` µs, so rate =
//!   increment / dt), instance `--instance`.
//! - Magnetometer, the first with data of: `vehicle_magnetometer` (`magnetometer_ga[3]`, gauss,
//!   at `timestamp_sample` when logged, else `timestamp`), `sensor_mag` (`x, y, z`, gauss), and
//!   the old layout's fields inside `sensor_combined` (`magnetometer_ga[3]`; a new sample when
//!   `timestamp + magnetometer_timestamp_relative` changes).
//! - Reference: `vehicle_attitude_groundtruth` (a simulator's truth; at `timestamp`, its
//!   `timestamp_sample` is 0 in SITL logs) over `vehicle_attitude` (`q[4]` = w, x, y, z of
//!   body FRD → NED). Resets: `quat_reset_counter` increments (with `delta_q_reset`).
//! - Declination: the parameter `EKF2_MAG_DECL` (degrees; EKF2 saves its learned declination
//!   there), else `ATT_MAG_DECL` (attitude_estimator_q), else `LPE`'s none.

use super::{
    frd_to_flu, ned_frd_wxyz_to_enu_flu, span, FlightLog, ImuRow, LogFormat, LogOptions, MagRow,
    RefRow, Reference, ReferenceKind, ResetEvent, StreamInfo,
};
use anyhow::{anyhow, bail, Result};
use px4_ulog::stream_parser::model::{FlattenedFieldType, FlattenedFormat};
use px4_ulog::stream_parser::{read_file_with_simple_callback, Message, SimpleCallbackResult};
use std::collections::BTreeMap;
use std::path::Path;

/// Topics whose fields are kept (the others are only counted).
const DECODED: [&str; 6] = [
    "sensor_combined",
    "vehicle_imu",
    "vehicle_magnetometer",
    "sensor_mag",
    "vehicle_attitude",
    "vehicle_attitude_groundtruth",
];

/// PX4's marker for "no sample" in a `*_timestamp_relative` field.
const RELATIVE_TIMESTAMP_INVALID: f64 = 2147483647.0;

/// The fields of one topic instance, column by column (every value as f64; µs time stamps are
/// exact below 2⁵³).
#[derive(Default)]
struct Table {
    names: Vec<String>,
    cols: Vec<Vec<f64>>,
    count: usize,
    t_first_us: Option<u64>,
    t_last_us: Option<u64>,
}

impl Table {
    fn col(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.cols[i])
    }
    fn cols3(&self, base: &str) -> Option<[&[f64]; 3]> {
        Some([
            self.col(&format!("{base}[0]"))?,
            self.col(&format!("{base}[1]"))?,
            self.col(&format!("{base}[2]"))?,
        ])
    }
}

fn value(format: &FlattenedFormat, i: usize, data: &[u8]) -> f64 {
    let f = &format.fields[i];
    let Some(b) = data.get(f.offset as usize..) else {
        return f64::NAN;
    };
    macro_rules! le {
        ($t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            match b.get(..N) {
                Some(s) => <$t>::from_le_bytes(s.try_into().unwrap_or([0; N])) as f64,
                None => f64::NAN,
            }
        }};
    }
    match f.field_type {
        FlattenedFieldType::Int8 => le!(i8),
        FlattenedFieldType::UInt8 => le!(u8),
        FlattenedFieldType::Int16 => le!(i16),
        FlattenedFieldType::UInt16 => le!(u16),
        FlattenedFieldType::Int32 => le!(i32),
        FlattenedFieldType::UInt32 => le!(u32),
        FlattenedFieldType::Int64 => le!(i64),
        FlattenedFieldType::UInt64 => le!(u64),
        FlattenedFieldType::Float => le!(f32),
        FlattenedFieldType::Double => le!(f64),
        FlattenedFieldType::Bool | FlattenedFieldType::Char => le!(u8),
    }
}

/// Reads a ULog file (see the module docs for the streams and conversions).
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let mut tables: BTreeMap<(String, u8), Table> = BTreeMap::new();
    let mut params: BTreeMap<String, f64> = BTreeMap::new();
    let path_str = path
        .to_str()
        .ok_or_else(|| anyhow!("{}: path is not UTF-8", path.display()))?;
    let mut cb = |m: &Message| {
        match m {
            Message::Data(d) => {
                let fmt = d.flattened_format;
                let name = fmt.message_name();
                let tab = tables
                    .entry((name.to_string(), d.multi_id.value()))
                    .or_default();
                tab.count += 1;
                if let Some(ts) = &fmt.timestamp_field {
                    if d.data.len() >= ts.offset as usize + 8 {
                        let t = ts.parse_timestamp(d.data);
                        tab.t_first_us.get_or_insert(t);
                        tab.t_last_us = Some(t);
                    }
                }
                if DECODED.contains(&name) {
                    if tab.names.is_empty() {
                        tab.names = fmt
                            .fields
                            .iter()
                            .map(|f| f.flattened_field_name.clone())
                            .collect();
                        tab.cols = vec![vec![]; tab.names.len()];
                    }
                    for (i, c) in tab.cols.iter_mut().enumerate() {
                        c.push(value(fmt, i, d.data));
                    }
                }
            }
            Message::ParameterMessage(p) => {
                use px4_ulog::stream_parser::model::ParameterMessage as P;
                match p {
                    P::Float(n, v, _) => params.insert(n.to_string(), *v as f64),
                    P::Int32(n, v, _) => params.insert(n.to_string(), *v as f64),
                };
            }
            _ => {}
        }
        SimpleCallbackResult::KeepReading
    };
    let completeness = read_file_with_simple_callback(path_str, &mut cb)
        .map_err(|e| anyhow!("{}: not a readable ULog file: {e}", path.display()))?;

    let mut log = FlightLog::empty(path, LogFormat::Ulog);
    if completeness.is_incomplete() {
        log.notes.push(format!(
            "the log ends early ({completeness:?}); the data before that point are used"
        ));
    }
    let inst = opts.instance() as u8;
    let get = |name: &str| {
        tables
            .get(&(name.to_string(), inst))
            .filter(|t| t.count > 0)
    };

    // IMU.
    let imu_topic = match opts.imu_topic.as_deref() {
        Some(t) => t.to_string(),
        None if get("sensor_combined").is_some() => "sensor_combined".into(),
        None => "vehicle_imu".into(),
    };
    let tab = get(&imu_topic).ok_or_else(|| {
        anyhow!(
            "{}: no {imu_topic} instance {inst} in the log (see `attitude info`)",
            path.display()
        )
    })?;
    let t = tab
        .col("timestamp")
        .ok_or_else(|| anyhow!("{imu_topic}: no timestamp"))?;
    match imu_topic.as_str() {
        "sensor_combined" => {
            let g = tab
                .cols3("gyro_rad")
                .ok_or_else(|| anyhow!("sensor_combined: no gyro_rad"))?;
            let a = tab
                .cols3("accelerometer_m_s2")
                .ok_or_else(|| anyhow!("sensor_combined: no accelerometer_m_s2"))?;
            for k in 0..t.len() {
                log.imu.push(ImuRow {
                    t_s: t[k] * 1e-6,
                    gyr_rad_s: frd_to_flu([g[0][k], g[1][k], g[2][k]]),
                    acc_m_s2: frd_to_flu([a[0][k], a[1][k], a[2][k]]),
                });
            }
        }
        "vehicle_imu" => {
            let th = tab
                .cols3("delta_angle")
                .ok_or_else(|| anyhow!("vehicle_imu: no delta_angle"))?;
            let dv = tab
                .cols3("delta_velocity")
                .ok_or_else(|| anyhow!("vehicle_imu: no delta_velocity"))?;
            let dt_th = tab
                .col("delta_angle_dt")
                .ok_or_else(|| anyhow!("vehicle_imu: no delta_angle_dt"))?;
            let dt_v = tab
                .col("delta_velocity_dt")
                .ok_or_else(|| anyhow!("vehicle_imu: no delta_velocity_dt"))?;
            let ts = tab.col("timestamp_sample").unwrap_or(t);
            for k in 0..t.len() {
                let (s_th, s_v) = (1e6 / dt_th[k], 1e6 / dt_v[k]);
                log.imu.push(ImuRow {
                    t_s: ts[k] * 1e-6,
                    gyr_rad_s: frd_to_flu([th[0][k] * s_th, th[1][k] * s_th, th[2][k] * s_th]),
                    acc_m_s2: frd_to_flu([dv[0][k] * s_v, dv[1][k] * s_v, dv[2][k] * s_v]),
                });
            }
            let r = (t.len().saturating_sub(1)) as f64 / ((t[t.len() - 1] - t[0]) * 1e-6);
            if r < 50.0 {
                log.notes.push(format!(
                    "vehicle_imu is logged at only {r:.1} Hz: its increments are averages over \
                     that interval, too coarse for attitude estimation"
                ));
            }
        }
        other => bail!(
            "{}: --imu-topic {other}: use sensor_combined or vehicle_imu",
            path.display()
        ),
    }
    log.imu_source = format!("{imu_topic}[{inst}]");

    // Magnetometer.
    let mag_choice: Vec<&str> = match opts.mag_topic.as_deref() {
        Some("none") => vec![],
        Some(t) => vec![t],
        None => vec!["vehicle_magnetometer", "sensor_mag", "sensor_combined"],
    };
    for topic in mag_choice {
        let Some(tab) = get(topic) else { continue };
        let Some(t) = tab.col("timestamp") else {
            continue;
        };
        let n0 = log.mag.len();
        match topic {
            "vehicle_magnetometer" | "sensor_mag" => {
                let m = if topic == "sensor_mag" {
                    match (tab.col("x"), tab.col("y"), tab.col("z")) {
                        (Some(x), Some(y), Some(z)) => Some([x, y, z]),
                        _ => None,
                    }
                } else {
                    tab.cols3("magnetometer_ga")
                };
                let Some(m) = m else { continue };
                let ts = tab.col("timestamp_sample").filter(|c| c.iter().all(|v| *v > 0.0));
                let ts = ts.unwrap_or(t);
                for k in 0..t.len() {
                    log.mag.push(MagRow {
                        t_s: ts[k] * 1e-6,
                        mag_ut: frd_to_flu([m[0][k], m[1][k], m[2][k]]) * 100.0,
                    });
                }
            }
            "sensor_combined" => {
                let (Some(m), Some(rel)) = (
                    tab.cols3("magnetometer_ga"),
                    tab.col("magnetometer_timestamp_relative"),
                ) else {
                    continue;
                };
                let mut last = f64::NAN;
                for k in 0..t.len() {
                    if rel[k] == RELATIVE_TIMESTAMP_INVALID {
                        continue;
                    }
                    let tm = t[k] + rel[k];
                    if tm != last {
                        last = tm;
                        log.mag.push(MagRow {
                            t_s: tm * 1e-6,
                            mag_ut: frd_to_flu([m[0][k], m[1][k], m[2][k]]) * 100.0,
                        });
                    }
                }
            }
            other => bail!(
                "{}: --mag-topic {other}: use vehicle_magnetometer, sensor_mag, sensor_combined or none",
                path.display()
            ),
        }
        if log.mag.len() > n0 {
            log.mag_source = Some(format!("{topic}[{inst}]"));
            break;
        }
    }

    // Reference attitude and resets.
    for (topic, kind) in [
        ("vehicle_attitude_groundtruth", ReferenceKind::Groundtruth),
        ("vehicle_attitude", ReferenceKind::Onboard),
    ] {
        let Some(tab) = tables.get(&(topic.to_string(), 0)).filter(|t| t.count > 0) else {
            continue;
        };
        let (Some(t), Some(q0), Some(q1), Some(q2), Some(q3)) = (
            tab.col("timestamp"),
            tab.col("q[0]"),
            tab.col("q[1]"),
            tab.col("q[2]"),
            tab.col("q[3]"),
        ) else {
            continue;
        };
        // A simulator's groundtruth has timestamp_sample 0: always use timestamp; for the
        // onboard estimate timestamp_sample is the IMU sample the estimate belongs to.
        let ts = match kind {
            ReferenceKind::Onboard => tab
                .col("timestamp_sample")
                .filter(|c| c.iter().all(|v| *v > 0.0))
                .unwrap_or(t),
            ReferenceKind::Groundtruth => t,
        };
        let mut rows = vec![];
        let mut bad = 0;
        for k in 0..t.len() {
            match ned_frd_wxyz_to_enu_flu([q0[k], q1[k], q2[k], q3[k]]) {
                Some(q) => rows.push(RefRow {
                    t_s: ts[k] * 1e-6,
                    q_nav_body: q,
                }),
                None => bad += 1,
            }
        }
        if bad > 0 {
            log.notes.push(format!(
                "{bad} {topic} rows without a valid quaternion skipped"
            ));
        }
        if kind == ReferenceKind::Onboard {
            if let Some(c) = tab.col("quat_reset_counter") {
                // delta_q_reset = (w, x, y, z): the rotation the reset applied.
                let dq = [0, 1, 2, 3].map(|i| tab.col(&format!("delta_q_reset[{i}]")));
                for k in 1..c.len() {
                    if c[k] != c[k - 1] {
                        let angle = match dq {
                            [Some(w), Some(x), Some(y), Some(z)] => {
                                let n = (x[k].powi(2) + y[k].powi(2) + z[k].powi(2)).sqrt();
                                2.0 * n.atan2(w[k].abs())
                            }
                            _ => f64::NAN,
                        };
                        log.resets.push(ResetEvent {
                            t_s: ts[k] * 1e-6,
                            source: format!("{topic}.quat_reset_counter {} → {}", c[k - 1], c[k]),
                            angle_rad: angle,
                        });
                    }
                }
            }
        }
        log.reference = Some(Reference {
            kind,
            source: topic.to_string(),
            rows,
        });
        break;
    }

    // Declination.
    for p in ["EKF2_MAG_DECL", "ATT_MAG_DECL"] {
        if let Some(v) = params.get(p) {
            log.declination = Some((v.to_radians(), format!("parameter {p} = {v:.3}°")));
            break;
        }
    }

    // The stream list.
    let used = |name: &str, i: u8, log: &FlightLog| -> Option<&'static str> {
        let key = format!("{name}[{i}]");
        let mag = log.mag_source.as_deref() == Some(&key);
        if log.imu_source == key && mag {
            Some("imu+mag")
        } else if log.imu_source == key {
            Some("imu")
        } else if mag {
            Some("mag")
        } else if i == 0 && log.reference.as_ref().is_some_and(|r| r.source == name) {
            Some("reference")
        } else {
            None
        }
    };
    let streams: Vec<StreamInfo> = tables
        .iter()
        .map(|((name, i), t)| StreamInfo {
            name: name.clone(),
            instance: *i as u32,
            kind: String::new(),
            count: t.count,
            span_s: span(
                [t.t_first_us, t.t_last_us]
                    .into_iter()
                    .flatten()
                    .map(|v| v as f64 * 1e-6),
            ),
            role: used(name, *i, &log),
        })
        .collect();
    log.streams = streams;
    Ok(log)
}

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
//! - GNSS: `vehicle_gps_position` (the receiver PX4 selected or blended), else `sensor_gps`
//!   instance `--instance` (PX4's `SensorGps` message): `fix_type` (3 = 3D fix; lower is not a
//!   sample, counted in the notes), velocity `vel_n_m_s, vel_e_m_s, vel_d_m_s` (NED → ENU) where
//!   `vel_ned_valid`, position `lat, lon` (1e-7 degrees; `latitude_deg, longitude_deg` in newer
//!   logs) and `alt_ellipsoid` (mm; `altitude_ellipsoid_m`), `s_variance_m_s` (despite the name
//!   the receiver's 1σ speed accuracy, m/s), `time_utc_usec` (the WMM's date). Time: arrival
//!   `timestamp_sample` where logged (> 0), else `timestamp`; validity = arrival −
//!   `--gnss-delay-s`, else `EKF2_GPS_DELAY` (ms), else PX4's default 110 ms (EKF2 does the same
//!   subtraction).
//! - Airspeed: `airspeed_validated` (`true_airspeed_m_s`), else `airspeed` (`true_airspeed_m_s`);
//!   `timestamp_sample` where logged (> 0), else `timestamp`; NaN or negative values skipped.
//! - Declination: the parameter `EKF2_MAG_DECL` (degrees; EKF2 saves its learned declination
//!   there), else `ATT_MAG_DECL` (attitude_estimator_q), else `LPE`'s none.

use super::{
    frd_to_flu, guard, ned_frd_wxyz_to_enu_flu, span, AirspeedRow, FlightLog, GnssRow, ImuRow,
    LogFormat, LogOptions, MagRow, RefRow, Reference, ReferenceKind, ResetEvent, StreamInfo,
};
use anyhow::{anyhow, bail, Context, Result};
use attitude::geo::Geodetic;
use attitude::Vec3;
use px4_ulog::stream_parser::model::{FlattenedFieldType, FlattenedFormat};
use px4_ulog::stream_parser::{DataMessage, LogParser, ParameterMessage};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Topics whose fields are kept (the others are only counted).
const DECODED: [&str; 10] = [
    "sensor_combined",
    "vehicle_imu",
    "vehicle_magnetometer",
    "sensor_mag",
    "vehicle_attitude",
    "vehicle_attitude_groundtruth",
    "vehicle_gps_position",
    "sensor_gps",
    "airspeed_validated",
    "airspeed",
];

/// PX4's default `EKF2_GPS_DELAY`, s.
pub const PX4_DEFAULT_GPS_DELAY_S: f64 = 0.110;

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

/// Reads a ULog file (see the module docs for the streams and conversions, and [`decode`] for
/// what happens to a cut or corrupt file).
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let mut tables: BTreeMap<(String, u8), Table> = BTreeMap::new();
    let mut params: BTreeMap<String, f64> = BTreeMap::new();
    let mut on_data = |d: &DataMessage| {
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
    };
    let mut on_param = |p: &ParameterMessage| {
        match p {
            ParameterMessage::Float(n, v, _) => params.insert(n.to_string(), *v as f64),
            ParameterMessage::Int32(n, v, _) => params.insert(n.to_string(), *v as f64),
        };
    };
    let mut parser = LogParser::default();
    parser.set_data_message_callback(&mut on_data);
    parser.set_parameter_message_callback(&mut on_param);
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let decoded = decode(&mut parser, file)
        .map_err(|e| anyhow!("{}: not a readable ULog file: {e}", path.display()))?;
    drop(parser);

    let mut log = FlightLog::empty(path, LogFormat::Ulog);
    log.notes.extend(decoded.notes());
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
        .ok_or_else(|| anyhow!("{}: {imu_topic}: no timestamp", path.display()))?;
    match imu_topic.as_str() {
        "sensor_combined" => {
            let g = tab
                .cols3("gyro_rad")
                .ok_or_else(|| anyhow!("{}: sensor_combined: no gyro_rad", path.display()))?;
            let a = tab.cols3("accelerometer_m_s2").ok_or_else(|| {
                anyhow!("{}: sensor_combined: no accelerometer_m_s2", path.display())
            })?;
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
                .ok_or_else(|| anyhow!("{}: vehicle_imu: no delta_angle", path.display()))?;
            let dv = tab
                .cols3("delta_velocity")
                .ok_or_else(|| anyhow!("{}: vehicle_imu: no delta_velocity", path.display()))?;
            let dt_th = tab
                .col("delta_angle_dt")
                .ok_or_else(|| anyhow!("{}: vehicle_imu: no delta_angle_dt", path.display()))?;
            let dt_v = tab
                .col("delta_velocity_dt")
                .ok_or_else(|| anyhow!("{}: vehicle_imu: no delta_velocity_dt", path.display()))?;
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

    read_gnss(&tables, &params, opts, &mut log)?;
    read_airspeed(&tables, opts, &mut log)?;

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
        if log.gnss_source.as_deref() == Some(&key) {
            return Some("gnss");
        }
        if log.airspeed_source.as_deref() == Some(&key) {
            return Some("airspeed");
        }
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

/// The GNSS samples (see the module docs): the first topic of the choice with a 3D fix.
fn read_gnss(
    tables: &BTreeMap<(String, u8), Table>,
    params: &BTreeMap<String, f64>,
    opts: &LogOptions,
    log: &mut FlightLog,
) -> Result<()> {
    let inst = opts.instance() as u8;
    let choice: Vec<(&str, u8)> = match opts.gnss_topic.as_deref() {
        Some("none") => return Ok(()),
        Some(t @ ("vehicle_gps_position" | "sensor_gps")) => vec![(t, inst)],
        Some(other) => bail!(
            "{}: --gnss-topic {other}: use vehicle_gps_position, sensor_gps or none",
            log.path.display()
        ),
        None => vec![("vehicle_gps_position", 0), ("sensor_gps", inst)],
    };
    let (delay_s, delay_from) = match opts.gnss_delay_s {
        Some(d) => (d, "--gnss-delay-s".to_string()),
        None => match params.get("EKF2_GPS_DELAY") {
            Some(ms) => (ms * 1e-3, format!("EKF2_GPS_DELAY = {ms} ms")),
            None => (PX4_DEFAULT_GPS_DELAY_S, "PX4's default 110 ms".into()),
        },
    };
    super::check_delay(delay_s, &log.path)?;
    for (topic, i) in choice {
        let Some(tab) = tables.get(&(topic.to_string(), i)).filter(|t| t.count > 0) else {
            continue;
        };
        let Some(t) = tab.col("timestamp") else {
            continue;
        };
        let ts = tab
            .col("timestamp_sample")
            .filter(|c| c.iter().all(|v| *v > 0.0))
            .unwrap_or(t);
        let fix = tab.col("fix_type");
        let vel = match (
            tab.col("vel_n_m_s"),
            tab.col("vel_e_m_s"),
            tab.col("vel_d_m_s"),
        ) {
            (Some(n), Some(e), Some(d)) => Some([n, e, d]),
            _ => None,
        };
        let vel_valid = tab.col("vel_ned_valid");
        let (lat, lon, alt, deg_scale, alt_scale) = match (
            tab.col("latitude_deg"),
            tab.col("longitude_deg"),
            tab.col("altitude_ellipsoid_m"),
        ) {
            (Some(a), Some(b), Some(c)) => (Some(a), Some(b), Some(c), 1.0, 1.0),
            _ => (
                tab.col("lat"),
                tab.col("lon"),
                tab.col("alt_ellipsoid"),
                1e-7,
                1e-3,
            ),
        };
        let sigma = tab.col("s_variance_m_s");
        let utc = tab.col("time_utc_usec");
        let n0 = log.gnss.len();
        let mut no_fix = 0;
        for k in 0..t.len() {
            if fix.map_or(true, |f| f[k].is_nan() || f[k] < 3.0) {
                no_fix += 1;
                continue;
            }
            let vel_enu_m_s = vel
                .filter(|_| vel_valid.map_or(true, |v| v[k] != 0.0))
                .map(|[n, e, d]| Vec3::new(e[k], n[k], -d[k]))
                .filter(|v| v.iter().all(|x| x.is_finite()));
            let pos = match (lat, lon, alt) {
                (Some(a), Some(b), Some(c)) => Some(Geodetic::new(
                    a[k] * deg_scale,
                    b[k] * deg_scale,
                    c[k] * alt_scale,
                ))
                .filter(|p| p.is_valid_origin() && !(p.lat_deg == 0.0 && p.lon_deg == 0.0)),
                _ => None,
            };
            if vel_enu_m_s.is_none() && pos.is_none() {
                no_fix += 1;
                continue;
            }
            if log.gnss.len() == n0 {
                log.gnss_date_unix_s = utc.map(|u| u[k] * 1e-6).filter(|u| *u > 0.0);
            }
            let arrival = ts[k] * 1e-6;
            log.gnss.push(GnssRow {
                t_s: arrival - delay_s,
                t_arrival_s: arrival,
                vel_enu_m_s,
                vel_sigma_m_s: sigma.map(|s| s[k]).filter(|s| s.is_finite() && *s > 0.0),
                pos,
            });
        }
        if log.gnss.len() > n0 {
            log.gnss_source = Some(format!("{topic}[{i}]"));
            log.notes.push(format!(
                "GNSS from {topic}[{i}]: {} samples with a 3D fix, {no_fix} without (not \
                 used); valid {delay_s:.3} s before their time stamp ({delay_from})",
                log.gnss.len() - n0,
            ));
            break;
        }
    }
    Ok(())
}

/// The airspeed samples (see the module docs).
fn read_airspeed(
    tables: &BTreeMap<(String, u8), Table>,
    opts: &LogOptions,
    log: &mut FlightLog,
) -> Result<()> {
    let choice: Vec<&str> = match opts.airspeed_topic.as_deref() {
        Some("none") => return Ok(()),
        Some(t @ ("airspeed_validated" | "airspeed")) => vec![t],
        Some(other) => bail!(
            "{}: --airspeed-topic {other}: use airspeed_validated, airspeed or none",
            log.path.display()
        ),
        None => vec!["airspeed_validated", "airspeed"],
    };
    for topic in choice {
        let Some(tab) = tables.get(&(topic.to_string(), 0)).filter(|t| t.count > 0) else {
            continue;
        };
        let (Some(t), Some(v)) = (tab.col("timestamp"), tab.col("true_airspeed_m_s")) else {
            continue;
        };
        let ts = tab
            .col("timestamp_sample")
            .filter(|c| c.iter().all(|v| *v > 0.0))
            .unwrap_or(t);
        let mut bad = 0;
        for k in 0..t.len() {
            if v[k].is_finite() && v[k] >= 0.0 {
                log.airspeed.push(AirspeedRow {
                    t_s: ts[k] * 1e-6,
                    airspeed_m_s: v[k],
                });
            } else {
                bad += 1;
            }
        }
        if bad > 0 {
            log.notes.push(format!(
                "{bad} {topic} samples without a valid airspeed skipped"
            ));
        }
        if !log.airspeed.is_empty() {
            log.airspeed_source = Some(format!("{topic}[0]"));
            break;
        }
    }
    Ok(())
}

/// The ULog file header: the magic, the version byte, the start time (µs).
const HEADER_LEN: u64 = 16;
/// The payload of a ULog sync message (`S`), written periodically by PX4 for resynchronization.
const SYNC_MAGIC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];

/// How the records of a ULog file went: counts and where it was cut or corrupt.
#[derive(Debug, Default)]
struct Decoded {
    /// File length, bytes.
    len: u64,
    /// Records decoded, of which data (`D`) messages.
    records: usize,
    data: usize,
    /// Where the file ends inside a record: the record's offset and its length.
    cut: Option<(u64, u64)>,
    /// Corrupt records skipped, the bytes skipped with them, and the first one's offset.
    corrupt: usize,
    corrupt_bytes: u64,
    first_corrupt: Option<u64>,
    /// A record cut by the start of an appended-data section (PX4 crash dumps), its offset.
    cut_by_appended: Vec<u64>,
    /// Records of a type the ULog spec does not define (skipped, as the spec asks of readers),
    /// and the first one's offset and type.
    unknown: usize,
    first_unknown: Option<(u64, u8)>,
}

impl Decoded {
    /// The notes for [`FlightLog::notes`].
    fn notes(&self) -> Vec<String> {
        let mut v = vec![];
        if let Some((off, n)) = self.cut {
            v.push(format!(
                "the file ends at byte {} inside a record that starts at byte {off} ({n} bytes \
                 long): the {} data messages before it are used ({} records read)",
                self.len, self.data, self.records
            ));
        }
        if self.corrupt > 0 {
            v.push(format!(
                "{} corrupt records skipped ({} bytes, the first at byte {}); reading resumed at \
                 the next valid record each time",
                self.corrupt,
                self.corrupt_bytes,
                self.first_corrupt.unwrap_or(0)
            ));
        }
        if let Some((off, typ)) = self.first_unknown {
            v.push(format!(
                "{} records of a type ULog does not define skipped (the first at byte {off}: \
                 type 0x{typ:02X})",
                self.unknown
            ));
        }
        for off in &self.cut_by_appended {
            v.push(format!(
                "a record at byte {off} cut by the start of appended data skipped"
            ));
        }
        v
    }
}

/// A file read front to back through a buffer that can look ahead: ULog records are at most
/// 65 538 bytes, so memory stays that of a few records whatever the file's size.
struct Window {
    file: std::fs::File,
    buf: Vec<u8>,
    /// File offset of `buf[0]`.
    base: u64,
    eof: bool,
}

impl Window {
    /// Up to `n` bytes at file offset `at` (≥ the last [`Self::release`]d offset): fewer only
    /// at the end of the file.
    fn peek(&mut self, at: u64, n: usize) -> std::io::Result<&[u8]> {
        let from = (at - self.base) as usize;
        let need = from + n;
        while self.buf.len() < need && !self.eof {
            let have = self.buf.len();
            self.buf.resize(have + (need - have).max(1 << 16), 0);
            let k = self.file.read(&mut self.buf[have..])?;
            self.buf.truncate(have + k);
            self.eof = k == 0;
        }
        let end = need.min(self.buf.len());
        Ok(&self.buf[from.min(end)..end])
    }
    /// Forgets the bytes before file offset `at` (≥ every offset released before).
    fn release(&mut self, at: u64) {
        let k = ((at - self.base) as usize).min(self.buf.len());
        if k > 1 << 16 || k == self.buf.len() {
            self.buf.drain(..k);
            self.base += k as u64;
        }
    }
    /// Continues reading at file offset `at`.
    fn seek(&mut self, at: u64) -> std::io::Result<()> {
        self.file.seek(SeekFrom::Start(at))?;
        self.buf.clear();
        self.base = at;
        self.eof = false;
        Ok(())
    }
}

/// The message ids the log has registered (`A`) and the sizes of their data messages as seen:
/// what makes a position plausible as the start of a data record.
#[derive(Default)]
struct Known {
    sizes: HashMap<u16, u16>,
    registered: HashSet<u16>,
}

/// Whether a record header `(size, type)` with its first payload bytes is a plausible ULog
/// record (ULog spec, "Data section" and "Definitions section": fixed sizes, key lengths that
/// fit, known message ids). Used only to find where to resume after a corrupt record.
fn plausible_record(size: u16, typ: u8, payload: &[u8], known: &Known) -> bool {
    let n = size as usize;
    let key = |k: usize| payload.get(k).map(|&b| b as usize);
    match typ {
        b'D' => {
            let Some(id) = payload.get(..2) else {
                return false;
            };
            let id = u16::from_le_bytes([id[0], id[1]]);
            // Before the first subscription (a damaged definitions section ends there) any
            // id, after it one registered.
            match known.sizes.get(&id) {
                Some(&s) => s == size,
                None => (known.registered.is_empty() || known.registered.contains(&id)) && n >= 2,
            }
        }
        b'A' => (4..=3 + 255).contains(&n),
        b'R' | b'O' => n == 2,
        b'S' => n == 8 && payload.get(..8) == Some(&SYNC_MAGIC[..]),
        b'L' => n >= 9,
        b'C' => n >= 11,
        b'P' => key(0).is_some_and(|k| n == 1 + k + 4 && k > 0),
        b'Q' => key(1).is_some_and(|k| n == 2 + k + 4 && k > 0),
        b'I' => key(0).is_some_and(|k| n > k && k > 0),
        b'M' => key(1).is_some_and(|k| n >= 2 + k && k > 0),
        b'F' => n >= 3 && payload.first().is_some_and(u8::is_ascii_alphabetic),
        _ => false,
    }
}

/// The end of the plausible record at `at` within `[at, end)`, if there is one.
fn record_at(win: &mut Window, at: u64, end: u64, known: &Known) -> Option<u64> {
    let h = win.peek(at, 3 + 8).ok()?;
    if h.len() < 3 {
        return None;
    }
    let size = u16::from_le_bytes([h[0], h[1]]);
    let rec_end = at + 3 + size as u64;
    (rec_end <= end && plausible_record(size, h[2], &h[3..], known)).then_some(rec_end)
}

/// Where to resume after the corrupt record at `at` (`size` its length field): its own end
/// when two plausible records follow there (only this record was bad), else the first offset
/// after `at` where two plausible records follow each other (or one that ends the section), or
/// the section's end.
fn resync(win: &mut Window, at: u64, size: u16, end: u64, known: &Known) -> u64 {
    let two = |win: &mut Window, p: u64| {
        record_at(win, p, end, known)
            .is_some_and(|e| e == end || record_at(win, e, end, known).is_some())
    };
    let own_end = at + 3 + size as u64;
    if own_end < end && two(win, own_end) {
        return own_end;
    }
    let mut p = at + 1;
    while p < end {
        win.release(p);
        if two(win, p) {
            return p;
        }
        p += 1;
    }
    end
}

/// Feeds the records of a ULog file one by one to `parser` (the `px4-ulog` crate's, which
/// decodes them and calls its callbacks), through the primary section and the appended-data
/// sections of the flag bits (ULog spec, "Flag Bits Message").
///
/// Salvage, each case reported by [`Decoded::notes`]:
/// - a file that ends inside a record (a cut log) gives every complete record before the cut;
/// - a record the parser refuses (corrupt bytes) is skipped, and reading resumes at the next
///   plausible record ([`resync`]: the record's own end, else the first offset where two
///   plausible records follow, which PX4's periodic sync messages make quick to find);
/// - a file cut or corrupt before its data section (header, formats, parameters) is an error:
///   nothing of it can be decoded.
fn decode(parser: &mut LogParser, file: std::fs::File) -> Result<Decoded> {
    let len = file.metadata()?.len();
    let mut win = Window {
        file,
        buf: vec![],
        base: 0,
        eof: false,
    };
    let mut d = Decoded {
        len,
        ..Decoded::default()
    };
    let header = win.peek(0, HEADER_LEN as usize)?;
    if header.len() < HEADER_LEN as usize {
        bail!("{len} bytes, shorter than the 16-byte ULog header");
    }
    parser.consume_bytes(header).map_err(|e| anyhow!("{e}"))?;
    let mut known = Known::default();
    // The flag bits, when there are any, are the first record: read it alone, so that the end
    // of the primary section (the first appended-data offset) is known before reading on.
    let h = win.peek(HEADER_LEN, 3)?;
    let first_end = match h {
        [a, b, b'B'] => (HEADER_LEN + 3 + u16::from_le_bytes([*a, *b]) as u64).min(len),
        _ => HEADER_LEN,
    };
    decode_section(parser, &mut win, HEADER_LEN, first_end, &mut known, &mut d)?;
    let appended: Vec<u64> = parser
        .appended_offsets()
        .iter()
        .copied()
        .filter(|&o| o != 0)
        .collect();
    let primary_end = appended.first().map_or(len, |&o| o.min(len)).max(first_end);
    decode_section(parser, &mut win, first_end, primary_end, &mut known, &mut d)?;
    for (i, &start) in appended.iter().enumerate() {
        let end = appended.get(i + 1).map_or(len, |&o| o.min(len));
        if start < end {
            win.seek(start)?;
            decode_section(parser, &mut win, start, end, &mut known, &mut d)?;
        }
    }
    if !parser.in_data() {
        bail!(
            "the file ends at byte {len} before its data section (header, formats and \
             parameters only: a log cut early, or not a ULog file)"
        );
    }
    Ok(d)
}

/// The records of `[start, end)`.
fn decode_section(
    parser: &mut LogParser,
    win: &mut Window,
    start: u64,
    end: u64,
    known: &mut Known,
    d: &mut Decoded,
) -> Result<()> {
    let mut off = start;
    while off < end {
        guard::at_offset(off);
        win.release(off);
        let h = win.peek(off, 3)?;
        if h.len() < 3 {
            d.cut = Some((off, 3));
            return Ok(());
        }
        let (size, typ) = (u16::from_le_bytes([h[0], h[1]]), h[2]);
        let rec_end = off + 3 + size as u64;
        if rec_end > end {
            if end < d.len {
                d.cut_by_appended.push(off);
                return Ok(());
            }
            // A length past the end of the file: the file was cut inside this record, or the
            // length is corrupt and valid records follow (found within the one record's 64 KiB
            // at most when the file was cut).
            let next = resync(win, off, size, end, known);
            if next == end {
                d.cut = Some((off, 3 + size as u64));
                return Ok(());
            }
            d.corrupt += 1;
            d.corrupt_bytes += next - off;
            d.first_corrupt.get_or_insert(off);
            off = next;
            continue;
        }
        if !b"FDIMPARSOLCQB".contains(&typ) {
            // A type the spec does not define: a newer writer's record (skipped by its length
            // when valid records follow it there), or bytes out of step (a corrupt stretch).
            let next = resync(win, off, size, end, known);
            if next == rec_end {
                d.unknown += 1;
                d.first_unknown.get_or_insert((off, typ));
            } else {
                d.corrupt += 1;
                d.corrupt_bytes += next - off;
                d.first_corrupt.get_or_insert(off);
            }
            off = next;
            continue;
        }
        let rec = win.peek(off, 3 + size as usize)?;
        let id = rec.get(3..5).map(|b| u16::from_le_bytes([b[0], b[1]]));
        match parser.consume_bytes(rec) {
            Ok(()) => {
                d.records += 1;
                match (typ, id) {
                    (b'D', Some(id)) => {
                        d.data += 1;
                        known.sizes.insert(id, size);
                    }
                    (b'A', _) => {
                        if let Some(b) = rec.get(4..6) {
                            known.registered.insert(u16::from_le_bytes([b[0], b[1]]));
                        }
                    }
                    _ => {}
                }
                off = rec_end;
            }
            Err(e) => {
                let in_data = parser.in_data();
                let next = resync(win, off, size, end, known);
                // Before the data section only a record with intact framing (the next record
                // where its length says) can be skipped; anything else there is fatal.
                if !in_data
                    && (next != rec_end
                        || matches!(typ, b'A' | b'B' | b'L' | b'C' | b'O' | b'S' | b'R'))
                {
                    bail!("{e} (the record at byte {off}, before the data section)");
                }
                d.corrupt += 1;
                d.corrupt_bytes += next - off;
                d.first_corrupt.get_or_insert(off);
                off = next;
            }
        }
    }
    Ok(())
}

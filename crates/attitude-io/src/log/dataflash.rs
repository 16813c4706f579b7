//! ArduPilot DataFlash (`.bin`) through the `ardupilot-binlog` crate.
//!
//! Messages used (ArduPilot's log message documentation, `LogStructure.h`):
//! - IMU: `IMU` (`GyrX..Z` rad/s, `AccX..Z` m/s², body FRD, `TimeUS` µs). Instance `N` is the
//!   message `IMU` with field `I = N` (ArduPilot ≥ 4.0), or the message `IMU{N+1}` (`IMU2`,
//!   `IMU3`; older logs).
//! - Magnetometer: `MAG` (`MagX..Z`, milligauss, offsets already applied), instances likewise
//!   (`I` field, or `MAG2`, `MAG3`).
//! - Reference: `ATT` (`Roll`, `Pitch`, `Yaw`, degrees: ZYX Euler angles of body FRD in NED).
//! - Declination: parameter `COMPASS_DEC` (radians) from the `PARM` messages.

use super::{
    frd_to_flu, span, FlightLog, ImuRow, LogFormat, LogOptions, MagRow, RefRow, Reference,
    ReferenceKind, StreamInfo,
};
use anyhow::{anyhow, bail, Context, Result};
use ardupilot_binlog::Entry;
use attitude::rotation::frames::ned_frd_to_enu_flu;
use attitude::rotation::EulerZyx;
use std::collections::BTreeMap;
use std::path::Path;

/// The stream key of an entry: (message name, instance from the `I` field or 0).
fn key(e: &Entry) -> (String, u32) {
    let inst = e
        .get("I")
        .and_then(|v| v.as_f64())
        .filter(|v| *v >= 0.0)
        .map(|v| v as u32)
        .unwrap_or(0);
    (e.name.clone(), inst)
}

/// The stream of `name` instance `inst`: the message `name` with `I = inst` (ArduPilot ≥ 4.0,
/// or any log for instance 0), else the message `{name}{inst+1}` (`IMU2`, `MAG3`: older logs).
fn stream_key(
    by_key: &BTreeMap<(String, u32), Vec<Entry>>,
    name: &str,
    inst: u32,
) -> Option<(String, u32)> {
    let k = (name.to_string(), inst);
    if by_key.contains_key(&k) {
        return Some(k);
    }
    let old = (format!("{name}{}", inst + 1), 0);
    (inst > 0 && by_key.contains_key(&old)).then_some(old)
}

fn vec3(e: &Entry, names: [&str; 3]) -> Option<[f64; 3]> {
    Some([
        e.get_f64(names[0])?,
        e.get_f64(names[1])?,
        e.get_f64(names[2])?,
    ])
}

/// Reads a DataFlash log (see the module docs for the messages and conversions).
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let reader = ardupilot_binlog::Reader::new(std::io::BufReader::new(file));
    let mut log = FlightLog::empty(path, LogFormat::DataFlash);
    // The decoder crate can panic on a crafted FMT record (a length below its header size): a
    // malformed file must be an error, never a crash, so its loop runs under catch_unwind.
    let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| decode_all(reader)))
        .map_err(|_| {
            anyhow!(
                "{}: the DataFlash decoder failed on a malformed record (FMT)",
                path.display()
            )
        })?;
    let (by_key, counts, params, errors) = decoded;
    if errors > 0 {
        log.notes.push(format!(
            "{errors} records could not be decoded (a cut-off or corrupt tail) and were skipped"
        ));
    }
    let inst = opts.instance();

    let imu_name = opts.imu_topic.as_deref().unwrap_or("IMU");
    let ik = stream_key(&by_key, imu_name, inst).ok_or_else(|| {
        anyhow!(
            "{}: no {imu_name} instance {inst} (see `attitude info`)",
            path.display()
        )
    })?;
    let mut bad = 0;
    for e in &by_key[&ik] {
        match (
            e.timestamp_usec,
            vec3(e, ["GyrX", "GyrY", "GyrZ"]),
            vec3(e, ["AccX", "AccY", "AccZ"]),
        ) {
            (Some(t), Some(g), Some(a)) => log.imu.push(ImuRow {
                t_s: t as f64 * 1e-6,
                gyr_rad_s: frd_to_flu(g),
                acc_m_s2: frd_to_flu(a),
            }),
            _ => bad += 1,
        }
    }
    if bad > 0 {
        log.notes.push(format!(
            "{bad} {imu_name} messages without TimeUS/Gyr/Acc skipped"
        ));
    }
    log.imu_source = format!("{}[{}]", ik.0, ik.1);

    let mag_name = opts.mag_topic.as_deref().unwrap_or("MAG");
    if mag_name != "none" {
        if let Some(mk) = stream_key(&by_key, mag_name, inst) {
            let mut bad = 0;
            for e in &by_key[&mk] {
                match (e.timestamp_usec, vec3(e, ["MagX", "MagY", "MagZ"])) {
                    (Some(t), Some(m)) => log.mag.push(MagRow {
                        t_s: t as f64 * 1e-6,
                        mag_ut: frd_to_flu(m) * 0.1,
                    }),
                    _ => bad += 1,
                }
            }
            if bad > 0 {
                log.notes.push(format!(
                    "{bad} {mag_name} messages without TimeUS/MagX..Z skipped"
                ));
            }
            log.mag_source = Some(format!("{}[{}]", mk.0, mk.1));
        } else if opts.mag_topic.is_some() {
            bail!("{}: no {mag_name} instance {inst}", path.display());
        }
    }

    if let Some(att) = by_key.get(&("ATT".to_string(), 0)) {
        let mut rows = vec![];
        for e in att {
            if let (Some(t), Some(r), Some(p), Some(y)) = (
                e.timestamp_usec,
                e.get_f64("Roll"),
                e.get_f64("Pitch"),
                e.get_f64("Yaw"),
            ) {
                let q_ned_frd =
                    EulerZyx::new(r.to_radians(), p.to_radians(), y.to_radians()).to_quat();
                rows.push(RefRow {
                    t_s: t as f64 * 1e-6,
                    q_nav_body: ned_frd_to_enu_flu(&q_ned_frd),
                });
            }
        }
        log.reference = Some(Reference {
            kind: ReferenceKind::Onboard,
            source: "ATT".into(),
            rows,
        });
    }
    if let Some(d) = params.get("COMPASS_DEC") {
        log.declination = Some((
            *d,
            format!("parameter COMPASS_DEC = {:.3}°", d.to_degrees()),
        ));
    }

    let imu_key = ik;
    let mag_key = log.mag_source.clone();
    log.streams = counts
        .into_iter()
        .map(|((name, i), (count, t))| {
            let k = format!("{name}[{i}]");
            let role = if (name.clone(), i) == imu_key {
                Some("imu")
            } else if mag_key.as_deref() == Some(&k) {
                Some("mag")
            } else if name == "ATT" && log.reference.is_some() {
                Some("reference")
            } else {
                None
            };
            StreamInfo {
                name,
                instance: i,
                kind: String::new(),
                count,
                span_s: span(t),
                role,
            }
        })
        .collect();
    Ok(log)
}

/// Records of the log grouped by (name, instance), their counts and time stamps, the
/// parameters, and the count of records that
/// could not be decoded.
type Decoded = (
    BTreeMap<(String, u32), Vec<Entry>>,
    BTreeMap<(String, u32), (usize, Vec<f64>)>,
    BTreeMap<String, f64>,
    usize,
);

fn decode_all<R: std::io::Read>(reader: ardupilot_binlog::Reader<R>) -> Decoded {
    let mut by_key: BTreeMap<(String, u32), Vec<Entry>> = BTreeMap::new();
    let mut counts: BTreeMap<(String, u32), (usize, Vec<f64>)> = BTreeMap::new();
    let mut params: BTreeMap<String, f64> = BTreeMap::new();
    let mut errors = 0usize;
    for e in reader {
        let e = match e {
            Ok(e) => e,
            Err(_) => {
                errors += 1;
                continue;
            }
        };
        if e.name == "FMT" || e.name == "FMTU" || e.name == "UNIT" || e.name == "MULT" {
            continue;
        }
        if e.name == "PARM" {
            if let (Some(n), Some(v)) = (e.get_str("Name"), e.get_f64("Value")) {
                params.insert(n.to_string(), v);
            }
        }
        let k = key(&e);
        let c = counts.entry(k.clone()).or_default();
        c.0 += 1;
        if let Some(t) = e.timestamp_usec {
            c.1.push(t as f64 * 1e-6);
        }
        let base = e.name.trim_end_matches(|c: char| c.is_ascii_digit());
        if matches!(base, "IMU" | "MAG" | "ATT") {
            by_key.entry(k).or_default().push(e);
        }
    }
    (by_key, counts, params, errors)
}

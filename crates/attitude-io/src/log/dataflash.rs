//! ArduPilot DataFlash (`.bin`) through the `ardupilot-binlog` crate.
//!
//! Messages used (ArduPilot's log message documentation, `LogStructure.h`):
//! - IMU: `IMU` (`GyrX..Z` rad/s, `AccX..Z` m/s², body FRD, `TimeUS` µs). Instance `N` is the
//!   message `IMU` with field `I = N` (ArduPilot ≥ 4.0), or the message `IMU{N+1}` (`IMU2`,
//!   `IMU3`; older logs).
//! - Magnetometer: `MAG` (`MagX..Z`, milligauss, offsets already applied), instances likewise
//!   (`I` field, or `MAG2`, `MAG3`).
//! - Reference: `ATT` (`Roll`, `Pitch`, `Yaw`, degrees: ZYX Euler angles of body FRD in NED).
//! - GNSS: `GPS` with `GPA` (see [`read_gnss`]); airspeed: `ARSP` ([`read_airspeed`]).
//! - Declination: parameter `COMPASS_DEC` (radians) from the `PARM` messages.

use super::{
    frd_to_flu, guard, span, AirspeedRow, FlightLog, GnssRow, ImuRow, LogFormat, LogOptions,
    MagRow, RefRow, Reference, ReferenceKind, StreamInfo,
};
use anyhow::{anyhow, bail, Context, Result};
use ardupilot_binlog::Entry;
use attitude::geo::Geodetic;
use attitude::rotation::frames::ned_frd_to_enu_flu;
use attitude::rotation::EulerZyx;
use attitude::Vec3;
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
///
/// Salvage: the decoder resynchronizes on the next record header after a corrupt or cut
/// record; the bytes it passed over are reported in [`FlightLog::notes`] (where the file ends
/// inside a record, corrupt stretches in the middle, and where decoding stopped if too many
/// records in a row failed). A file without any data record (cut inside its format
/// definitions) is an error.
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let file_len = file
        .metadata()
        .with_context(|| format!("cannot read {}", path.display()))?
        .len();
    let mut log = FlightLog::empty(path, LogFormat::DataFlash);
    let d = decode_all(ardupilot_binlog::Reader::new(file));
    if d.data_records == 0 {
        bail!(
            "{}: no data records in {file_len} bytes ({} format definitions; a file cut inside \
             its header, or not a DataFlash log)",
            path.display(),
            d.formats
        );
    }
    if d.gave_up {
        log.notes.push(format!(
            "decoding stopped at byte {} of {file_len}: too many records in a row could not be \
             decoded; the {} records before are used, the rest of the file is not read",
            d.position, d.records
        ));
    }
    let tail = if d.gave_up {
        0
    } else {
        file_len - d.end_of_last
    };
    if tail > 0 {
        log.notes.push(format!(
            "the file ends at byte {file_len} inside a record: the last {tail} bytes (from byte \
             {}) are not a complete record (a cut or padded end); the {} records before are used",
            d.end_of_last, d.records
        ));
    }
    let corrupt = d.bytes_skipped.saturating_sub(tail);
    if corrupt > 0 {
        log.notes.push(format!(
            "{corrupt} bytes before byte {} could not be decoded (corrupt records) and were \
             skipped; reading resumed at the next valid record each time",
            d.end_of_last
        ));
    }
    let (by_key, counts, params) = (d.by_key, d.counts, d.params);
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

    read_gnss(&by_key, &params, opts, &mut log)?;
    read_airspeed(&by_key, opts, &mut log)?;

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
            } else if log.gnss_source.as_deref() == Some(&k) {
                Some("gnss")
            } else if log.airspeed_source.as_deref() == Some(&k) {
                Some("airspeed")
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

/// ArduPilot's generic GNSS lag when `GPS_DELAY_MS` is 0 (`AP_GPS_Backend::get_lag`), s.
pub const ARDUPILOT_DEFAULT_GPS_LAG_S: f64 = 0.2;

/// Seconds from the Unix epoch to the GPS epoch (1980-01-06); GPS time has no leap seconds
/// (18 s ahead of UTC since 2017), irrelevant for a date.
const GPS_EPOCH_UNIX_S: f64 = 315_964_800.0;

/// The GNSS samples: `GPS` instance `--instance` (`Status` ≥ 3: a 3D fix; `Lat`, `Lng` in 1e-7
/// degrees, `Alt` m above mean sea level — taken as the ellipsoidal height: the geoid is
/// within ±110 m of it, which moves the World Magnetic Model's declination by far less than
/// its uncertainty —, ground speed `Spd` along course `GCrs` (degrees) and `VZ` (m/s, down)
/// as ENU `(Spd·sin GCrs, Spd·cos GCrs, −VZ)`), with the `GPA` record of the same `TimeUS`
/// (`SAcc`: speed accuracy, m/s; `SMS`: the sample's time, ms since boot). Arrival: `SMS`
/// where logged, else `TimeUS`; validity = arrival − the lag (`--gnss-delay-s`, else
/// `GPS_DELAY_MS` / `GPS1_DELAY_MS` when not 0, else the EKF's own parameter of older firmware,
/// `EK3_GPS_DELAY` / `EK2_GPS_DELAY` (ms; ArduPilot 3.x, default 220 ms), else
/// [`ARDUPILOT_DEFAULT_GPS_LAG_S`]).
fn read_gnss(
    by_key: &BTreeMap<(String, u32), Vec<Entry>>,
    params: &BTreeMap<String, f64>,
    opts: &LogOptions,
    log: &mut FlightLog,
) -> Result<()> {
    let name = opts.gnss_topic.as_deref().unwrap_or("GPS");
    if name == "none" {
        return Ok(());
    }
    let inst = opts.instance();
    let Some(gk) = stream_key(by_key, name, inst) else {
        if opts.gnss_topic.is_some() {
            bail!("{}: no {name} instance {inst}", log.path.display());
        }
        return Ok(());
    };
    let (delay_s, delay_from) = match opts.gnss_delay_s {
        Some(d) => (d, "--gnss-delay-s".to_string()),
        None => match [
            "GPS_DELAY_MS",
            "GPS1_DELAY_MS",
            "EK3_GPS_DELAY",
            "EK2_GPS_DELAY",
        ]
        .iter()
        .find_map(|p| params.get(*p).filter(|v| **v > 0.0).map(|v| (*p, *v)))
        {
            Some((p, ms)) => (ms * 1e-3, format!("{p} = {ms} ms")),
            None => (
                ARDUPILOT_DEFAULT_GPS_LAG_S,
                "ArduPilot's default GNSS lag 0.2 s".into(),
            ),
        },
    };
    super::check_delay(delay_s, &log.path)?;
    // GPA of the same instance, by TimeUS.
    let gpa_key = (format!("GPA{}", gk.0.get(3..).unwrap_or("")), gk.1);
    let gpa: BTreeMap<u64, &Entry> = by_key
        .get(&gpa_key)
        .into_iter()
        .flatten()
        .filter_map(|e| Some((e.timestamp_usec?, e)))
        .collect();
    let mut no_fix = 0;
    for e in &by_key[&gk] {
        let Some(t_us) = e.timestamp_usec else {
            no_fix += 1;
            continue;
        };
        if e.get_f64("Status").map_or(true, |s| s.is_nan() || s < 3.0) {
            no_fix += 1;
            continue;
        }
        let a = gpa.get(&t_us);
        let vel_enu_m_s = match (e.get_f64("Spd"), e.get_f64("GCrs"), e.get_f64("VZ")) {
            (Some(s), Some(c), Some(vz)) => {
                let c = c.to_radians();
                Some(Vec3::new(s * c.sin(), s * c.cos(), -vz))
            }
            _ => None,
        }
        .filter(|v| v.iter().all(|x| x.is_finite()));
        let pos = match (e.get_f64("Lat"), e.get_f64("Lng"), e.get_f64("Alt")) {
            (Some(la), Some(lo), Some(h)) => Some(Geodetic::new(la * 1e-7, lo * 1e-7, h))
                .filter(|p| p.is_valid_origin() && !(p.lat_deg == 0.0 && p.lon_deg == 0.0)),
            _ => None,
        };
        if vel_enu_m_s.is_none() && pos.is_none() {
            no_fix += 1;
            continue;
        }
        if log.gnss.is_empty() {
            if let (Some(w), Some(ms)) = (e.get_f64("GWk"), e.get_f64("GMS")) {
                log.gnss_date_unix_s =
                    Some(GPS_EPOCH_UNIX_S + w * 604_800.0 + ms * 1e-3).filter(|_| w > 0.0);
            }
        }
        let arrival = a
            .and_then(|a| a.get_f64("SMS"))
            .filter(|ms| *ms > 0.0)
            .map_or(t_us as f64 * 1e-6, |ms| ms * 1e-3);
        log.gnss.push(GnssRow {
            t_s: arrival - delay_s,
            t_arrival_s: arrival,
            vel_enu_m_s,
            vel_sigma_m_s: a
                .and_then(|a| a.get_f64("SAcc"))
                .filter(|s| s.is_finite() && *s > 0.0),
            pos,
        });
    }
    if !log.gnss.is_empty() {
        let src = format!("{}[{}]", gk.0, gk.1);
        log.notes.push(format!(
            "GNSS from {src}: {} samples with a 3D fix, {no_fix} without (not used); valid \
             {delay_s:.3} s before their time stamp ({delay_from})",
            log.gnss.len()
        ));
        log.gnss_source = Some(src);
    }
    Ok(())
}

/// The airspeed samples: `ARSP` instance `--instance` (`Airspeed`, m/s: ArduPilot's
/// equivalent airspeed, taken as the true airspeed — they differ by the square root of the
/// air density ratio, 1.5 % per 300 m of altitude; a record with `U` = 0, a sensor the
/// autopilot does not use, is skipped).
fn read_airspeed(
    by_key: &BTreeMap<(String, u32), Vec<Entry>>,
    opts: &LogOptions,
    log: &mut FlightLog,
) -> Result<()> {
    let name = opts.airspeed_topic.as_deref().unwrap_or("ARSP");
    if name == "none" {
        return Ok(());
    }
    let inst = opts.instance();
    let Some(ak) = stream_key(by_key, name, inst) else {
        if opts.airspeed_topic.is_some() {
            bail!("{}: no {name} instance {inst}", log.path.display());
        }
        return Ok(());
    };
    let mut bad = 0;
    for e in &by_key[&ak] {
        match (e.timestamp_usec, e.get_f64("Airspeed")) {
            (Some(t), Some(v)) if v.is_finite() && v >= 0.0 && e.get_f64("U") != Some(0.0) => {
                log.airspeed.push(AirspeedRow {
                    t_s: t as f64 * 1e-6,
                    airspeed_m_s: v,
                })
            }
            _ => bad += 1,
        }
    }
    if bad > 0 {
        log.notes.push(format!(
            "{bad} {name} records without a usable airspeed skipped"
        ));
    }
    if !log.airspeed.is_empty() {
        log.airspeed_source = Some(format!("{}[{}]", ak.0, ak.1));
    }
    Ok(())
}

/// What [`decode_all`] read.
struct Decoded {
    /// The IMU, MAG, ATT, GPS, GPA and ARSP records by (name, instance).
    by_key: BTreeMap<(String, u32), Vec<Entry>>,
    /// Every stream's record count and time stamps.
    counts: BTreeMap<(String, u32), (usize, Vec<f64>)>,
    /// `PARM` values.
    params: BTreeMap<String, f64>,
    /// Records decoded (every kind), data records (not FMT, FMTU, UNIT, MULT, PARM), FMT records.
    records: usize,
    data_records: usize,
    formats: usize,
    /// Where the last decoded record ends, the decoder's position, the bytes it passed over.
    end_of_last: u64,
    position: u64,
    bytes_skipped: u64,
    /// The decoder stopped after too many undecodable records in a row.
    gave_up: bool,
}

fn decode_all<R: std::io::Read>(mut reader: ardupilot_binlog::Reader<R>) -> Decoded {
    let mut d = Decoded {
        by_key: BTreeMap::new(),
        counts: BTreeMap::new(),
        params: BTreeMap::new(),
        records: 0,
        data_records: 0,
        formats: 0,
        end_of_last: 0,
        position: 0,
        bytes_skipped: 0,
        gave_up: false,
    };
    loop {
        guard::at_offset(reader.position());
        // The decoder resynchronizes by itself and never yields an error today; one would be a
        // stretch it could not read, which the position and skipped bytes below account for.
        let e = match reader.next() {
            None => break,
            Some(Ok(e)) => e,
            Some(Err(_)) => continue,
        };
        d.records += 1;
        d.end_of_last = reader.position();
        match e.name.as_str() {
            "FMT" => {
                d.formats += 1;
                continue;
            }
            "FMTU" | "UNIT" | "MULT" => continue,
            "PARM" => {
                if let (Some(n), Some(v)) = (e.get_str("Name"), e.get_f64("Value")) {
                    d.params.insert(n.to_string(), v);
                }
            }
            _ => d.data_records += 1,
        }
        let k = key(&e);
        let c = d.counts.entry(k.clone()).or_default();
        c.0 += 1;
        if let Some(t) = e.timestamp_usec {
            c.1.push(t as f64 * 1e-6);
        }
        let base = e.name.trim_end_matches(|c: char| c.is_ascii_digit());
        if matches!(base, "IMU" | "MAG" | "ATT" | "GPS" | "GPA" | "ARSP") {
            d.by_key.entry(k).or_default().push(e);
        }
    }
    d.position = reader.position();
    d.bytes_skipped = reader.bytes_skipped();
    d.gave_up = reader.gave_up();
    d
}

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
//!
//! GNSS: `sensor_msgs/msg/NavSatFix` (`--gnss-topic`, default the first; `latitude`,
//! `longitude` degrees, `altitude` m above the WGS-84 ellipsoid; `status.status` < 0, no fix,
//! is not a sample) and, with `--vel-topic`, `geometry_msgs/msg/TwistStamped` or
//! `TwistWithCovarianceStamped` (`twist.linear` = east, north, up in m/s, as GNSS drivers
//! publish it, e.g. `nmea_navsat_driver`'s `/vel`; the speed accuracy `√max(σ²_xx, σ²_yy)` from
//! the covariance where given). The header stamp is the time of validity (REP-145); the
//! arrival is it plus `--gnss-delay-s` (default 0). A position and a velocity with the same
//! stamp are one sample.

use super::{
    guard, span, FlightLog, GnssRow, ImuRow, LogFormat, LogOptions, MagRow, RefRow, Reference,
    ReferenceKind, StreamInfo,
};
use crate::ros2_msg::{
    Header, Imu, MagneticField, NavSatFix, TwistStamped, TwistWithCovarianceStamped, Vector3,
};
use anyhow::{anyhow, bail, Context, Result};
use attitude::geo::Geodetic;
use attitude::Vec3;
use mcap::parse_record;
use mcap::read::ChannelAccumulator;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

const IMU_TYPE: &str = "sensor_msgs/msg/Imu";
const MAG_TYPE: &str = "sensor_msgs/msg/MagneticField";
const NAVSAT_TYPE: &str = "sensor_msgs/msg/NavSatFix";
const TWIST_TYPE: &str = "geometry_msgs/msg/TwistStamped";
const TWIST_COV_TYPE: &str = "geometry_msgs/msg/TwistWithCovarianceStamped";

/// A GNSS velocity message: its stamp, ENU velocity and speed accuracy.
struct VelMsg {
    t_s: f64,
    vel_enu_m_s: Vec3<f64>,
    sigma_m_s: Option<f64>,
}

fn stamp_s(h: &Header) -> f64 {
    h.stamp.seconds()
}

fn v3(v: &Vector3) -> Vec3<f64> {
    v.into()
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
                Some(f) => {
                    let f = f.trim().trim_matches('\'').trim_matches('"');
                    // Relative to the folder and inside it (rosbag2 writes bare names): a
                    // listed `/dev/zero` or `../../x` is refused, never read.
                    let inside = Path::new(f)
                        .components()
                        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
                    if !inside {
                        bail!(
                            "{}/metadata.yaml lists '{f}', which is not a file in the bag folder",
                            path.display()
                        );
                    }
                    files.push(path.join(f));
                }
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
    for f in &files {
        if !f.is_file() {
            bail!(
                "{}: not a regular file (listed in the bag's metadata.yaml)",
                f.display()
            );
        }
    }
    Ok(files)
}

/// The topics and messages of a bag, as [`read`] collects them from its files.
#[derive(Default)]
struct Messages {
    /// topic → (type, count, stamps).
    topics: BTreeMap<String, Topic>,
    imu: BTreeMap<String, Vec<Imu>>,
    mag: BTreeMap<String, Vec<MagneticField>>,
    navsat: BTreeMap<String, Vec<NavSatFix>>,
    vel: BTreeMap<String, Vec<VelMsg>>,
    /// Messages of a known type that CDR could not decode, per topic.
    bad: BTreeMap<String, usize>,
    /// Messages whose channel was never defined (its record lost with a skipped chunk).
    unknown_channel: usize,
}

struct Topic {
    kind: String,
    count: usize,
    t: Vec<f64>,
}

impl Messages {
    fn add(&mut self, channel: &mcap::Channel, log_time: u64, data: &[u8]) {
        let kind = channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let topic = self.topics.entry(channel.topic.clone()).or_insert(Topic {
            kind: kind.clone(),
            count: 0,
            t: vec![],
        });
        topic.count += 1;
        let cdr_ok = channel.message_encoding == "cdr";
        match kind.as_str() {
            IMU_TYPE if cdr_ok => match cdr::deserialize::<Imu>(data) {
                Ok(v) => {
                    topic.t.push(stamp_s(&v.header));
                    self.imu.entry(channel.topic.clone()).or_default().push(v);
                }
                Err(_) => *self.bad.entry(channel.topic.clone()).or_default() += 1,
            },
            MAG_TYPE if cdr_ok => match cdr::deserialize::<MagneticField>(data) {
                Ok(v) => {
                    topic.t.push(stamp_s(&v.header));
                    self.mag.entry(channel.topic.clone()).or_default().push(v);
                }
                Err(_) => *self.bad.entry(channel.topic.clone()).or_default() += 1,
            },
            NAVSAT_TYPE if cdr_ok => match cdr::deserialize::<NavSatFix>(data) {
                Ok(v) => {
                    topic.t.push(stamp_s(&v.header));
                    self.navsat
                        .entry(channel.topic.clone())
                        .or_default()
                        .push(v);
                }
                Err(_) => *self.bad.entry(channel.topic.clone()).or_default() += 1,
            },
            TWIST_TYPE | TWIST_COV_TYPE if cdr_ok => {
                let v = if kind == TWIST_TYPE {
                    cdr::deserialize::<TwistStamped>(data).map(|m| VelMsg {
                        t_s: stamp_s(&m.header),
                        vel_enu_m_s: v3(&m.twist.linear),
                        sigma_m_s: None,
                    })
                } else {
                    cdr::deserialize::<TwistWithCovarianceStamped>(data).map(|m| {
                        let c = &m.twist.covariance.0;
                        VelMsg {
                            t_s: stamp_s(&m.header),
                            vel_enu_m_s: v3(&m.twist.twist.linear),
                            sigma_m_s: Some(c[0].max(c[7]).sqrt())
                                .filter(|s| s.is_finite() && *s > 0.0),
                        }
                    })
                };
                match v {
                    Ok(v) => {
                        topic.t.push(v.t_s);
                        self.vel.entry(channel.topic.clone()).or_default().push(v);
                    }
                    Err(_) => *self.bad.entry(channel.topic.clone()).or_default() += 1,
                }
            }
            _ => topic.t.push(log_time as f64 * 1e-9),
        }
    }
}

/// The GNSS samples of a bag (see the module docs): the NavSatFix topic's fixes and the
/// velocity topic's messages, one sample per stamp.
fn read_gnss(
    navsat: &BTreeMap<String, Vec<NavSatFix>>,
    vel: &BTreeMap<String, Vec<VelMsg>>,
    opts: &LogOptions,
    log: &mut FlightLog,
) -> Result<(Option<String>, Option<String>)> {
    let delay_s = opts.gnss_delay_s.unwrap_or(0.0);
    super::check_delay(delay_s, &log.path)?;
    let fix_topic = match opts.gnss_topic.as_deref() {
        Some("none") => None,
        Some(t) => {
            if !navsat.contains_key(t) {
                bail!("{}: no {NAVSAT_TYPE} messages on {t}", log.path.display());
            }
            Some(t.to_string())
        }
        None => navsat.keys().next().cloned(),
    };
    let vel_topic = match opts.vel_topic.as_deref() {
        None | Some("none") => None,
        Some(t) => {
            if !vel.contains_key(t) {
                bail!(
                    "{}: no {TWIST_TYPE} or {TWIST_COV_TYPE} messages on {t}",
                    log.path.display()
                );
            }
            Some(t.to_string())
        }
    };
    // One sample per stamp (ns), position and velocity merged.
    let mut by_stamp: BTreeMap<i64, GnssRow> = BTreeMap::new();
    let mut no_fix = 0;
    if let Some(t) = &fix_topic {
        for m in &navsat[t] {
            let p = Geodetic::new(m.latitude, m.longitude, m.altitude);
            if m.status.status < 0 || !p.is_valid_origin() {
                no_fix += 1;
                continue;
            }
            let t_s = stamp_s(&m.header);
            gnss_slot(&mut by_stamp, t_s, delay_s).pos = Some(p);
        }
    }
    let mut bad_vel = 0;
    if let Some(t) = &vel_topic {
        for m in &vel[t] {
            if !m.vel_enu_m_s.iter().all(|x| x.is_finite()) {
                bad_vel += 1;
                continue;
            }
            let g = gnss_slot(&mut by_stamp, m.t_s, delay_s);
            g.vel_enu_m_s = Some(m.vel_enu_m_s);
            g.vel_sigma_m_s = m.sigma_m_s;
        }
    }
    log.gnss = by_stamp.into_values().collect();
    if no_fix > 0 {
        log.notes.push(format!(
            "{no_fix} {NAVSAT_TYPE} messages without a fix (status < 0) or position skipped"
        ));
    }
    if bad_vel > 0 {
        log.notes.push(format!(
            "{bad_vel} velocity messages with a non-finite velocity skipped"
        ));
    }
    if !log.gnss.is_empty() {
        log.gnss_source = Some(
            [fix_topic.as_deref(), vel_topic.as_deref()]
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(" + "),
        );
    }
    Ok((fix_topic, vel_topic))
}

/// The sample of stamp `t_s` (created empty).
fn gnss_slot(by_stamp: &mut BTreeMap<i64, GnssRow>, t_s: f64, delay_s: f64) -> &mut GnssRow {
    by_stamp
        .entry((t_s * 1e9).round() as i64)
        .or_insert(GnssRow {
            t_s,
            t_arrival_s: t_s + delay_s,
            vel_enu_m_s: None,
            vel_sigma_m_s: None,
            pos: None,
        })
}

/// Reads a ROS 2 bag (see the module docs for the messages and conversions, and
/// [`mcap_file`] for cut and corrupt files).
pub fn read(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
    let files = mcap_files(path)?;
    let mut msgs = Messages::default();
    let mut notes = vec![];
    for f in &files {
        let buf = std::fs::read(f).with_context(|| format!("cannot read {}", f.display()))?;
        let name = f.file_name().unwrap_or_default().to_string_lossy();
        let stats = mcap_file(&buf, &mut msgs).map_err(|e| anyhow!("{}: {e}", f.display()))?;
        notes.extend(stats.notes().into_iter().map(|n| format!("{name}: {n}")));
    }
    if msgs.unknown_channel > 0 {
        notes.push(format!(
            "{} messages on a channel the bag does not define skipped (its definition missing, or \
             lost with a skipped chunk)",
            msgs.unknown_channel
        ));
    }
    let Messages {
        topics,
        imu: imu_msgs,
        mag: mag_msgs,
        navsat,
        vel,
        bad,
        ..
    } = msgs;
    let mut log = FlightLog::empty(path, LogFormat::Ros2);
    log.notes = notes;
    for (t, n) in &bad {
        log.notes.push(format!(
            "{n} messages of {t} could not be decoded (CDR) and were skipped"
        ));
    }
    let imu_topic = match &opts.imu_topic {
        Some(t) => t.clone(),
        None => imu_msgs.keys().next().cloned().ok_or_else(|| {
            anyhow!(
                "{}: no {IMU_TYPE} topic{}",
                path.display(),
                super::notes_suffix(&log.notes)
            )
        })?,
    };
    let imu = imu_msgs.get(&imu_topic).ok_or_else(|| {
        anyhow!(
            "{}: no {IMU_TYPE} messages on {imu_topic}{}",
            path.display(),
            super::notes_suffix(&log.notes)
        )
    })?;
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
    let (fix_topic, vel_topic) = read_gnss(&navsat, &vel, opts, &mut log)?;
    let gnss_role = |name: &str| {
        log.gnss_source.is_some()
            && (fix_topic.as_deref() == Some(name) || vel_topic.as_deref() == Some(name))
    };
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
            } else if gnss_role(&name) {
                Some("gnss")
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

/// How an MCAP file was read: messages, and where it was cut or corrupt.
#[derive(Debug, Default)]
struct McapStats {
    /// File length, bytes.
    len: usize,
    /// Messages read (every topic).
    messages: usize,
    /// Where the file ends inside a record: its offset, and the messages of that record (a
    /// chunk) read before the cut.
    cut: Option<(usize, usize)>,
    /// The file ends at a record boundary before its data-end record.
    no_data_end: bool,
    /// Chunks skipped (CRC mismatch, undecodable): how many, their bytes, the first's offset
    /// and why.
    bad_chunks: usize,
    bad_chunk_bytes: usize,
    first_bad_chunk: Option<(usize, String)>,
    /// Corrupt records outside chunks skipped: how many, bytes, the first's offset.
    corrupt: usize,
    corrupt_bytes: usize,
    first_corrupt: Option<usize>,
}

impl McapStats {
    fn notes(&self) -> Vec<String> {
        let mut v = vec![];
        if let Some((off, n)) = self.cut {
            v.push(format!(
                "the file ends at byte {} inside a record that starts at byte {off}: the {} \
                 messages before the cut are used ({n} of them from the cut chunk, whose CRC \
                 cannot be checked)",
                self.len, self.messages
            ));
        } else if self.no_data_end {
            v.push(format!(
                "the file ends at byte {} without its data-end record (a cut file): the {} \
                 messages of its complete records are used",
                self.len, self.messages
            ));
        }
        if let Some((off, why)) = &self.first_bad_chunk {
            v.push(format!(
                "{} chunks skipped ({} bytes; the first at byte {off}: {why}); the rest read",
                self.bad_chunks, self.bad_chunk_bytes
            ));
        }
        if let Some(off) = self.first_corrupt {
            v.push(format!(
                "{} corrupt records skipped ({} bytes, the first at byte {off}); reading resumed \
                 at the next valid record each time",
                self.corrupt, self.corrupt_bytes
            ));
        }
        v
    }
}

/// MCAP opcodes (MCAP spec, "Records").
mod op {
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const DATA_END: u8 = 0x0F;
}

/// The largest record the reader accepts, bytes: the file's size, at least 16 MiB (a record in
/// a compressed chunk may be larger than its compressed bytes). A crafted length cannot make
/// the reader allocate more.
fn record_limit(file_len: usize) -> usize {
    file_len.max(1 << 24)
}

/// Opcode and length of the record at `p`, when its 9-byte prefix is in `buf`.
fn prefix(buf: &[u8], p: usize) -> Option<(u8, u64)> {
    let b = buf.get(p..p.checked_add(9)?)?;
    Some((b[0], u64::from_le_bytes(b[1..9].try_into().ok()?)))
}

/// The end of the record at `p` when it is plausible (MCAP spec: a known opcode, a length within
/// the file and at least the record's fixed fields; a chunk's compression one the reader
/// knows). Only used to find where to resume after a corrupt record.
fn plausible(buf: &[u8], p: usize) -> Option<usize> {
    let (op, len) = prefix(buf, p)?;
    let end = (p + 9).checked_add(usize::try_from(len).ok()?)?;
    if end > buf.len() {
        return None;
    }
    let body = &buf[p + 9..end];
    let min = match op {
        op::SCHEMA => 2 + 4 + 4 + 4,
        op::CHANNEL => 2 + 2 + 4 + 4 + 4,
        op::MESSAGE => 2 + 4 + 8 + 8,
        op::CHUNK => {
            let clen = body.get(28..32)?;
            let clen = u32::from_le_bytes(clen.try_into().ok()?) as usize;
            let compression = body.get(32..32 + clen)?;
            if !matches!(compression, b"" | b"zstd" | b"lz4") {
                return None;
            }
            32 + clen + 8
        }
        0x07..=0x0E => 4,
        _ => return None,
    };
    (body.len() >= min).then_some(end)
}

/// The first offset after `from` where two plausible records follow each other (or one ends
/// the file).
fn resync(buf: &[u8], from: usize) -> Option<usize> {
    (from..buf.len())
        .find(|&q| plausible(buf, q).is_some_and(|e| e == buf.len() || plausible(buf, e).is_some()))
}

/// The records inside one chunk record (`bytes`: opcode, length and body, possibly cut), in
/// order, decompressed and parsed by the `mcap` crate; and the error that ended them, if any
/// (a CRC mismatch comes after the chunk's records; a cut chunk ends with an unexpected end).
fn chunk_records(
    bytes: &[u8],
    limit: usize,
) -> (Vec<mcap::records::Record<'static>>, Option<mcap::McapError>) {
    let mut r = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut out = vec![];
    let mut fed = 0;
    while let Some(ev) = r.next_event() {
        match ev {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let k = n.min(bytes.len() - fed);
                r.insert(k).copy_from_slice(&bytes[fed..fed + k]);
                r.notify_read(k);
                fed += k;
            }
            Ok(LinearReadEvent::Record { data, opcode }) => match parse_record(opcode, data) {
                Ok(rec) => out.push(rec.into_owned()),
                Err(e) => return (out, Some(e)),
            },
            Err(e) => return (out, Some(e)),
        }
    }
    (out, None)
}

/// Applies one record: schemas and channels to `acc`, messages to `msgs`.
fn apply(
    rec: mcap::records::Record<'_>,
    acc: &mut ChannelAccumulator<'static>,
    msgs: &mut Messages,
) -> mcap::McapResult<()> {
    use mcap::records::Record;
    match rec {
        Record::Schema { header, data } => acc.add_schema(header, Cow::Owned(data.into_owned())),
        Record::Channel(c) => acc.add_channel(c),
        Record::Message { header, data } => {
            match acc.get(header.channel_id) {
                Some(ch) => msgs.add(&ch, header.log_time, &data),
                None => msgs.unknown_channel += 1,
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Reads the messages of one MCAP file (MCAP spec: records of opcode, 64-bit length and body;
/// messages outside or inside chunks) into `msgs`, up to its data-end record.
///
/// Salvage, each case reported by [`McapStats::notes`]:
/// - a file cut inside a record (a recorder that was killed) gives every complete message
///   before the cut, those of a cut chunk included (decompressed as far as its bytes go);
/// - a chunk whose CRC does not match, or that does not decompress or parse, is skipped whole
///   (its records cannot be trusted) and counted; the rest is read;
/// - a corrupt record outside chunks (an impossible opcode or length) is skipped, and reading
///   resumes at the next plausible record ([`resync`]);
/// - a file that does not start with the MCAP magic is an error.
///
/// Records are bounded by [`record_limit`], so no length field makes it allocate more.
fn mcap_file(buf: &[u8], msgs: &mut Messages) -> Result<McapStats> {
    if !buf.starts_with(&super::MCAP_MAGIC) {
        bail!("not an MCAP file (no MCAP magic)");
    }
    let limit = record_limit(buf.len());
    let mut st = McapStats {
        len: buf.len(),
        ..McapStats::default()
    };
    let mut acc = ChannelAccumulator::default();
    let mut p = super::MCAP_MAGIC.len();
    let corrupt = |st: &mut McapStats, p: usize, next: usize| {
        st.corrupt += 1;
        st.corrupt_bytes += next - p;
        st.first_corrupt.get_or_insert(p);
    };
    loop {
        guard::at_offset(p as u64);
        if buf[p..] == super::MCAP_MAGIC[..] || p == buf.len() {
            st.no_data_end = true;
            break;
        }
        let Some((opcode, len)) = prefix(buf, p) else {
            st.cut = Some((p, 0));
            break;
        };
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| (p + 9).checked_add(l))
            .filter(|&e| e <= buf.len());
        let Some(end) = end else {
            if opcode == op::CHUNK {
                // Cut inside a chunk: its records as far as they go (unverified).
                let n0 = st.messages;
                let (recs, _) = chunk_records(&buf[p..], limit);
                for rec in recs {
                    let is_msg = matches!(rec, mcap::records::Record::Message { .. });
                    if apply(rec, &mut acc, msgs).is_ok() && is_msg {
                        st.messages += 1;
                    }
                }
                st.cut = Some((p, st.messages - n0));
                break;
            }
            match resync(buf, p + 1) {
                Some(q) => {
                    corrupt(&mut st, p, q);
                    p = q;
                    continue;
                }
                None => {
                    // Nothing plausible after it: the file was cut inside this record.
                    st.cut = Some((p, 0));
                    break;
                }
            }
        };
        match opcode {
            op::CHUNK => {
                let (recs, err) = chunk_records(&buf[p..end], limit);
                match err {
                    None => {
                        for rec in recs {
                            let is_msg = matches!(rec, mcap::records::Record::Message { .. });
                            if apply(rec, &mut acc, msgs).is_ok() && is_msg {
                                st.messages += 1;
                            }
                        }
                    }
                    Some(e) => {
                        st.bad_chunks += 1;
                        st.bad_chunk_bytes += end - p;
                        st.first_bad_chunk.get_or_insert((p, e.to_string()));
                    }
                }
            }
            op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                let ok = parse_record(opcode, &buf[p + 9..end]).and_then(|rec| {
                    let is_msg = matches!(rec, mcap::records::Record::Message { .. });
                    apply(rec, &mut acc, msgs).map(|()| is_msg)
                });
                match ok {
                    Ok(is_msg) => st.messages += usize::from(is_msg),
                    Err(_) => {
                        st.corrupt += 1;
                        st.corrupt_bytes += end - p;
                        st.first_corrupt.get_or_insert(p);
                    }
                }
            }
            op::DATA_END | op::FOOTER => break,
            0x00 | 0x10..=0x7F => {
                let next = resync(buf, p + 1);
                corrupt(&mut st, p, next.unwrap_or(buf.len()));
                match next {
                    Some(q) => {
                        p = q;
                        continue;
                    }
                    None => break,
                }
            }
            // Header, indexes, attachments, metadata, statistics, private records (≥ 0x80).
            _ => {}
        }
        p = end;
    }
    Ok(st)
}

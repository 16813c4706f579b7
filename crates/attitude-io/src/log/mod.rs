//! Flight logs of flight controllers and robots, read into one format-neutral [`FlightLog`]:
//! PX4 ULog (feature `ulog`), ArduPilot DataFlash `.bin` (feature `dataflash`) and ROS 2 bags
//! (MCAP storage, CDR messages; feature `ros2`).
//!
//! The format is found by content ([`detect`]): ULog files start with `ULog` `01 12 35`,
//! DataFlash records with `A3 95`, MCAP files with `89 M C A P 30 0D 0A`; a folder is a ROS 2 bag
//! when it holds `metadata.yaml`.
//!
//! Everything is converted at the boundary, so a [`FlightLog`] is in the project's conventions
//! (the crate docs of `attitude`): body axes FLU (x forward, y left, z up; PX4 and ArduPilot log
//! FRD, converted by `(x, y, z) → (x, −y, −z)`), navigation frame ENU (PX4 and ArduPilot log
//! NED: `q_enu_flu = q_enu_ned ⊗ q_ned_frd ⊗ q_frd_flu`), rad/s, m/s², the magnetic field in µT
//! (PX4 gauss × 100, ArduPilot milligauss × 0.1, ROS tesla × 10⁶), time in seconds on the log's
//! own clock (PX4 and ArduPilot: since boot; ROS: the header stamps).
//!
//! The magnetometer keeps its own time stamps ([`FlightLog::mag`]): a filter takes it as
//! separate updates at those times ([`FlightLog::events`], the order of the estimation
//! pipeline's events, [`crate::pipeline`]), not repeated or interpolated onto the IMU rows.
//!
//! GNSS ([`FlightLog::gnss`]: velocity ENU, WGS-84 position, the receiver's speed accuracy) and
//! airspeed ([`FlightLog::airspeed`]) samples keep their own times too. A GNSS sample has two:
//! its **time of validity** (when the receiver measured, [`GnssRow::t_s`]) and its **arrival**
//! (when the flight controller had it, [`GnssRow::t_arrival_s`]). The readers take the arrival
//! from the log's sample time stamp (PX4 `timestamp_sample` where logged, else `timestamp`;
//! ArduPilot `GPA.SMS` where logged, else `TimeUS`; a ROS 2 message's receive time) and the
//! validity as the arrival minus the receiver's latency ([`LogOptions::gnss_delay_s`], else the
//! log's parameter — PX4 `EKF2_GPS_DELAY`, ArduPilot `GPS_DELAY_MS` / `GPS1_DELAY_MS` when
//! not 0, else older firmware's `EK3_GPS_DELAY` / `EK2_GPS_DELAY` — else the autopilot's
//! default: PX4 110 ms, ArduPilot's generic 0.2 s), as the
//! autopilots' own estimators do (PX4 EKF2 subtracts `EKF2_GPS_DELAY` from the sample time,
//! ArduPilot's EKF the driver's lag). A ROS 2 `NavSatFix` / `TwistStamped` carries its time of
//! validity in its header stamp (REP-145). Only a 3D fix (fix type ≥ 3) is a sample; the others
//! are counted in [`FlightLog::notes`].

#[cfg(feature = "dataflash")]
pub mod dataflash;
#[cfg_attr(
    not(any(feature = "ulog", feature = "dataflash", feature = "ros2")),
    allow(dead_code)
)]
mod guard;
#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "ulog")]
pub mod ulog;

use anyhow::{bail, Context, Result};
use attitude::geo::Geodetic;
use attitude::rotation::quat_from_axis_angle;
use attitude::{Quat, Vec3};
use std::io::Read;
use std::path::{Path, PathBuf};

/// The log formats the project reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// CSV in `FORMAT.md`'s layout (plain or gzip): read by [`crate::RecordReader`].
    Csv,
    /// PX4 ULog (`.ulg`).
    Ulog,
    /// ArduPilot DataFlash (`.bin`).
    DataFlash,
    /// ROS 2 bag: a folder with `metadata.yaml`, or one `.mcap` file.
    Ros2,
}

impl LogFormat {
    /// A short name for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            LogFormat::Csv => "CSV",
            LogFormat::Ulog => "PX4 ULog",
            LogFormat::DataFlash => "ArduPilot DataFlash",
            LogFormat::Ros2 => "ROS 2 bag (MCAP)",
        }
    }
}

/// ULog file magic: `ULog` then `01 12 35` (the version byte follows).
pub const ULOG_MAGIC: [u8; 7] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35];
/// DataFlash record header.
pub const DATAFLASH_MAGIC: [u8; 2] = [0xA3, 0x95];
/// MCAP file magic.
pub const MCAP_MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', 0x30, b'\r', b'\n'];

/// Finds the format of `path` by its content (a folder: a ROS 2 bag when it holds
/// `metadata.yaml`); anything else is CSV (which the CSV reader then validates).
pub fn detect(path: &Path) -> Result<LogFormat> {
    if path.is_dir() {
        if path.join("metadata.yaml").is_file() {
            return Ok(LogFormat::Ros2);
        }
        return Ok(LogFormat::Csv);
    }
    let mut head = [0u8; 8];
    let mut f =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut n = 0;
    while n < head.len() {
        let k = f
            .read(&mut head[n..])
            .with_context(|| format!("cannot read {}", path.display()))?;
        if k == 0 {
            break;
        }
        n += k;
    }
    let head = &head[..n];
    Ok(if head.starts_with(&ULOG_MAGIC) {
        LogFormat::Ulog
    } else if head.starts_with(&MCAP_MAGIC) {
        LogFormat::Ros2
    } else if head.starts_with(&DATAFLASH_MAGIC) {
        LogFormat::DataFlash
    } else {
        LogFormat::Csv
    })
}

/// Whether `path` is a flight log by content (ULog, DataFlash, MCAP, a bag folder), not a CSV
/// ([`detect`]; unreadable: not a flight log, the CSV reader then says why).
pub fn is_flight_log(path: &Path) -> bool {
    detect(path).is_ok_and(|f| f != LogFormat::Csv)
}

/// Which streams of a log to use (each reader documents its default choice).
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct LogOptions {
    /// Flight logs: the sensor instance (PX4 multi-instance id, ArduPilot IMU/MAG number from 0)
    /// [default: 0].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", help_heading = "Flight logs")
    )]
    pub instance: Option<u32>,
    /// Flight logs: the IMU topic or message (ROS 2 `/imu`, PX4 `sensor_combined` or
    /// `vehicle_imu`, ArduPilot `IMU`) [default: the first that has data].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOPIC", help_heading = "Flight logs")
    )]
    pub imu_topic: Option<String>,
    /// Flight logs: the magnetometer topic or message (ROS 2 `/mag`, PX4 `vehicle_magnetometer`,
    /// `sensor_mag` or `sensor_combined`, ArduPilot `MAG`), or `none` [default: the first that
    /// has data].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOPIC", help_heading = "Flight logs")
    )]
    pub mag_topic: Option<String>,
    /// Flight logs: the GNSS topic or message (PX4 `vehicle_gps_position` or `sensor_gps`,
    /// ArduPilot `GPS`, ROS 2 a `sensor_msgs/NavSatFix` topic), or `none` [default: the first
    /// that has data].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOPIC", help_heading = "Flight logs")
    )]
    pub gnss_topic: Option<String>,
    /// ROS 2 bags: the GNSS velocity topic (`geometry_msgs/TwistStamped` or
    /// `TwistWithCovarianceStamped`, linear velocity in ENU) [default: none; a NavSatFix has no
    /// velocity].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOPIC", help_heading = "Flight logs")
    )]
    pub vel_topic: Option<String>,
    /// Flight logs: the airspeed topic or message (PX4 `airspeed_validated` or `airspeed`,
    /// ArduPilot `ARSP`), or `none` [default: the first that has data].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "TOPIC", help_heading = "Flight logs")
    )]
    pub airspeed_topic: Option<String>,
    /// Flight logs: the GNSS receiver's latency, s: a sample is valid this long before the log's
    /// time stamp of it [default: the log's parameter (PX4 `EKF2_GPS_DELAY`, ArduPilot
    /// `GPS_DELAY_MS`), else PX4's 0.11 s or ArduPilot's 0.2 s; ROS 2: 0, the header stamp is
    /// the time of validity].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "S", help_heading = "Flight logs")
    )]
    pub gnss_delay_s: Option<f64>,
}

impl LogOptions {
    /// The instance, default 0.
    pub fn instance(&self) -> u32 {
        self.instance.unwrap_or(0)
    }
}

/// One IMU sample (body FLU).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuRow {
    /// Time, s.
    pub t_s: f64,
    /// Angular rate, rad/s.
    pub gyr_rad_s: Vec3<f64>,
    /// Specific force, m/s².
    pub acc_m_s2: Vec3<f64>,
}

/// One magnetometer sample (body FLU) at its own time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagRow {
    /// Time, s.
    pub t_s: f64,
    /// Magnetic field, µT.
    pub mag_ut: Vec3<f64>,
}

/// One GNSS sample at its time of validity (navigation frame ENU; see the [module
/// docs](self) for the two times). Velocity and position may come alone (a ROS 2 `NavSatFix`
/// has no velocity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssRow {
    /// Time of validity (the receiver's measurement), s.
    pub t_s: f64,
    /// Arrival (when a filter running on board could first use it), s; `≥ t_s`.
    pub t_arrival_s: f64,
    /// Velocity over ground, m/s, ENU.
    pub vel_enu_m_s: Option<Vec3<f64>>,
    /// The receiver's reported 1σ speed accuracy, m/s.
    pub vel_sigma_m_s: Option<f64>,
    /// WGS-84 position (height above the ellipsoid).
    pub pos: Option<Geodetic>,
}

impl GnssRow {
    /// The latency, `t_arrival_s − t_s`, s.
    pub fn delay_s(&self) -> f64 {
        self.t_arrival_s - self.t_s
    }
}

/// One airspeed sample at its own time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirspeedRow {
    /// Time, s.
    pub t_s: f64,
    /// True airspeed along body x, m/s.
    pub airspeed_m_s: f64,
}

/// One reference attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefRow {
    /// Time, s.
    pub t_s: f64,
    /// `q_enu_flu` (against true north for an onboard estimate with declination).
    pub q_nav_body: Quat<f64>,
}

/// What the reference attitude is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum ReferenceKind {
    /// The vehicle's own estimator (PX4 `vehicle_attitude`, ArduPilot `ATT`, a bag's
    /// `Imu.orientation`): heading against true north, subject to the estimator's resets.
    Onboard,
    /// A simulator's exact attitude (PX4 `vehicle_attitude_groundtruth`): the better reference.
    Groundtruth,
}

impl ReferenceKind {
    /// A short name for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            ReferenceKind::Onboard => "onboard estimate",
            ReferenceKind::Groundtruth => "simulator ground truth",
        }
    }
}

/// A reference attitude series of a log.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Ground truth or onboard estimate.
    pub kind: ReferenceKind,
    /// The topic or message it came from.
    pub source: String,
    /// The attitudes, time increasing.
    pub rows: Vec<RefRow>,
}

/// A reset of the onboard estimator: its attitude jumped at `t_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct ResetEvent {
    /// Time, s.
    pub t_s: f64,
    /// How it was found (`quat_reset_counter`, or a jump the gyro does not confirm).
    pub source: String,
    /// Size of the jump, rad.
    pub angle_rad: f64,
}

/// One stream of a log, for `attitude info`.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamInfo {
    /// Topic or message name.
    pub name: String,
    /// Instance (PX4 multi id, ArduPilot instance; 0 otherwise).
    pub instance: u32,
    /// Message type (ROS 2) or empty.
    pub kind: String,
    /// Messages.
    pub count: usize,
    /// First and last time stamp, s (when the messages carry one).
    pub span_s: Option<(f64, f64)>,
    /// What `run` / `eval` use it for (`imu`, `mag`, `reference`, `gnss`, `airspeed`), if
    /// anything.
    pub role: Option<&'static str>,
}

impl StreamInfo {
    /// Mean rate, Hz (`(count − 1) / span`).
    pub fn rate_hz(&self) -> Option<f64> {
        let (a, b) = self.span_s?;
        (self.count > 1 && b > a).then(|| (self.count - 1) as f64 / (b - a))
    }
}

/// A flight log in the project's frames and units (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightLog {
    /// The file or bag folder.
    pub path: PathBuf,
    /// Its format.
    pub format: LogFormat,
    /// IMU samples, time strictly increasing.
    pub imu: Vec<ImuRow>,
    /// Where [`Self::imu`] came from.
    pub imu_source: String,
    /// Magnetometer samples at their own times, strictly increasing.
    pub mag: Vec<MagRow>,
    /// Where [`Self::mag`] came from (`None`: the log has no magnetometer, or `--mag-topic none`).
    pub mag_source: Option<String>,
    /// GNSS samples (3D fixes), time of validity strictly increasing.
    pub gnss: Vec<GnssRow>,
    /// Where [`Self::gnss`] came from (`None`: no GNSS, or `--gnss-topic none`).
    pub gnss_source: Option<String>,
    /// The UTC date of the first GNSS fix, when the log has the receiver's time (PX4
    /// `time_utc_usec`, ArduPilot `GWk`/`GMS`): the World Magnetic Model's date.
    pub gnss_date_unix_s: Option<f64>,
    /// Airspeed samples, time strictly increasing.
    pub airspeed: Vec<AirspeedRow>,
    /// Where [`Self::airspeed`] came from.
    pub airspeed_source: Option<String>,
    /// The best reference attitude of the log (ground truth over onboard estimate).
    pub reference: Option<Reference>,
    /// Magnetic declination (east positive), rad, and where it came from.
    pub declination: Option<(f64, String)>,
    /// Resets of the onboard estimator that the log records.
    pub resets: Vec<ResetEvent>,
    /// Every stream of the log (for `attitude info`).
    pub streams: Vec<StreamInfo>,
    /// What the reader did that a user should know (samples skipped and why).
    pub notes: Vec<String>,
}

impl FlightLog {
    /// Reads the flight log at `path` (format by [`detect`]). Errors for CSV (read those with
    /// [`crate::RecordReader`]) and for a format whose cargo feature is off.
    pub fn open(path: &Path, opts: &LogOptions) -> Result<Self> {
        let format = detect(path)?;
        let mut log = match format {
            LogFormat::Csv => bail!(
                "{}: not a flight log (ULog, DataFlash or ROS 2 bag)",
                path.display()
            ),
            LogFormat::Ulog => read_ulog(path, opts)?,
            LogFormat::DataFlash => read_dataflash(path, opts)?,
            LogFormat::Ros2 => read_ros2(path, opts)?,
        };
        log.finish();
        if log.imu.is_empty() {
            bail!(
                "{}: no IMU samples in {}{}",
                path.display(),
                log.imu_source,
                notes_suffix(&log.notes)
            );
        }
        Ok(log)
    }

    /// An empty log of `format` at `path` (for the readers).
    pub fn empty(path: &Path, format: LogFormat) -> Self {
        Self {
            path: path.to_path_buf(),
            format,
            imu: vec![],
            imu_source: String::new(),
            mag: vec![],
            mag_source: None,
            gnss: vec![],
            gnss_source: None,
            gnss_date_unix_s: None,
            airspeed: vec![],
            airspeed_source: None,
            reference: None,
            declination: None,
            resets: vec![],
            streams: vec![],
            notes: vec![],
        }
    }

    /// Sorts by time and removes samples whose time does not increase, counting them in
    /// [`Self::notes`]; adds the resets found from the gyro.
    fn finish(&mut self) {
        fn strictly_increasing<R>(rows: &mut Vec<R>, t: impl Fn(&R) -> f64) -> usize {
            let n0 = rows.len();
            rows.sort_by(|a, b| t(a).total_cmp(&t(b)));
            let mut last = f64::NEG_INFINITY;
            rows.retain(|r| {
                let ok = t(r).is_finite() && t(r) > last;
                if ok {
                    last = t(r);
                }
                ok
            });
            n0 - rows.len()
        }
        let d = strictly_increasing(&mut self.imu, |r| r.t_s);
        if d > 0 {
            self.notes.push(format!(
                "{d} IMU samples with a repeated or invalid time stamp skipped"
            ));
        }
        let d = strictly_increasing(&mut self.mag, |r| r.t_s);
        if d > 0 {
            self.notes.push(format!(
                "{d} magnetometer samples with a repeated or invalid time stamp skipped"
            ));
        }
        let d = strictly_increasing(&mut self.gnss, |r| r.t_s);
        if d > 0 {
            self.notes.push(format!(
                "{d} GNSS samples with a repeated or invalid time stamp skipped"
            ));
        }
        let d = strictly_increasing(&mut self.airspeed, |r| r.t_s);
        if d > 0 {
            self.notes.push(format!(
                "{d} airspeed samples with a repeated or invalid time stamp skipped"
            ));
        }
        if let Some(r) = &mut self.reference {
            let d = strictly_increasing(&mut r.rows, |r| r.t_s);
            if d > 0 {
                self.notes.push(format!(
                    "{d} reference attitudes with a repeated or invalid time stamp skipped"
                ));
            }
        }
        if self
            .reference
            .as_ref()
            .is_some_and(|r| r.kind == ReferenceKind::Onboard)
        {
            let found = unconfirmed_jumps(&self.imu, &self.reference.as_ref().unwrap().rows);
            for j in found {
                // A reset the log records is not reported twice: the jump seen is added to it.
                match self
                    .resets
                    .iter_mut()
                    .find(|r| (r.t_s - j.t_s).abs() < RESET_MATCH_S)
                {
                    Some(r) => {
                        r.source += &format!(
                            "; attitude jump the gyro does not confirm: {:.1}°",
                            j.angle_rad.to_degrees()
                        )
                    }
                    None => self.resets.push(j),
                }
            }
            self.resets.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        }
    }

    /// The samples in time order as filter events: every IMU row and magnetometer row at its
    /// own time, every airspeed sample at its time, every GNSS sample at its **arrival** (an
    /// online filter cannot use it earlier; it carries its time of validity). At equal times:
    /// IMU, magnetometer, airspeed, GNSS.
    pub fn events(&self) -> Vec<Event> {
        let n = self.imu.len() + self.mag.len() + self.gnss.len() + self.airspeed.len();
        let mut ev = Vec::with_capacity(n);
        ev.extend((0..self.imu.len()).map(|i| (self.imu[i].t_s, 0u8, Event::Imu(i))));
        ev.extend((0..self.mag.len()).map(|i| (self.mag[i].t_s, 1, Event::Mag(i))));
        ev.extend((0..self.airspeed.len()).map(|i| (self.airspeed[i].t_s, 2, Event::Airspeed(i))));
        ev.extend((0..self.gnss.len()).map(|i| (self.gnss[i].t_arrival_s, 3, Event::Gnss(i))));
        // Stable: each stream stays in its own order.
        ev.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        ev.into_iter().map(|(_, _, e)| e).collect()
    }

    /// The first GNSS sample with a position (the World Magnetic Model's place).
    pub fn first_fix(&self) -> Option<&GnssRow> {
        self.gnss.iter().find(|g| g.pos.is_some())
    }

    /// The time span of the IMU samples, s.
    pub fn duration_s(&self) -> f64 {
        match (self.imu.first(), self.imu.last()) {
            (Some(a), Some(b)) => b.t_s - a.t_s,
            _ => 0.0,
        }
    }
}

macro_rules! reader {
    ($fn:ident, $feature:literal, $module:ident, $name:literal) => {
        /// The reader, a panic in it an error naming the file and offset (`guard.rs`).
        #[cfg(feature = $feature)]
        fn $fn(path: &Path, opts: &LogOptions) -> Result<FlightLog> {
            guard::guarded(path, $name, || $module::read(path, opts))
        }
        #[cfg(not(feature = $feature))]
        fn $fn(path: &Path, _opts: &LogOptions) -> Result<FlightLog> {
            bail!(
                "{}: {} support is not compiled in (cargo feature `{}` of attitude-io)",
                path.display(),
                $name,
                $feature
            )
        }
    };
}
reader!(read_ulog, "ulog", ulog, "PX4 ULog");
reader!(
    read_dataflash,
    "dataflash",
    dataflash,
    "ArduPilot DataFlash"
);
reader!(read_ros2, "ros2", ros2, "ROS 2 bag");

/// One filter input of a [`FlightLog`], by index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// `FlightLog::imu[i]`.
    Imu(usize),
    /// `FlightLog::mag[i]`.
    Mag(usize),
    /// `FlightLog::gnss[i]` (at its arrival).
    Gnss(usize),
    /// `FlightLog::airspeed[i]`.
    Airspeed(usize),
}

/// Jumps of an onboard attitude that the gyro does not confirm: between consecutive reference
/// attitudes `q_a`, `q_b` the body-frame rotation `q_a⁻¹ ⊗ q_b` is compared with the gyro's
/// rotation over the same interval (the rates integrated sample by sample, `q ← q ⊗ exp(ω·dt)`);
/// a difference above [`JUMP_MIN_RAD`] is a reset. A gyro bias of `b` rad/s adds only `b·Δt`
/// over one interval (0.01 rad/s × 50 ms = 0.03°), so the threshold sits far above the gyro's
/// error and far below a heading reset.
pub fn unconfirmed_jumps(imu: &[ImuRow], reference: &[RefRow]) -> Vec<ResetEvent> {
    let mut out = vec![];
    if imu.len() < 2 {
        return out;
    }
    let mut k = 0; // first IMU row with t > t_a
    for w in reference.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if b.t_s - a.t_s > MAX_JUMP_INTERVAL_S {
            continue;
        }
        while k < imu.len() && imu[k].t_s <= a.t_s {
            k += 1;
        }
        if k == 0 || k >= imu.len() {
            continue;
        }
        // ∫ω over (t_a, t_b], each rate held over the interval that ends at its sample.
        let mut q = Quat::identity();
        let mut t = a.t_s;
        let mut j = k;
        while j < imu.len() && t < b.t_s {
            let t1 = imu[j].t_s.min(b.t_s);
            let dt = t1 - t;
            let w = imu[j].gyr_rad_s;
            if w.iter().all(|v| v.is_finite()) {
                q *= attitude::rotation::quat_from_rotvec(&(w * dt));
            }
            t = t1;
            j += 1;
        }
        let d_ref = a.q_nav_body.inverse() * b.q_nav_body;
        let diff = attitude::rotation::error_angle(&d_ref, &q);
        if diff > JUMP_MIN_RAD {
            out.push(ResetEvent {
                t_s: b.t_s,
                source: "jump the gyro does not confirm".into(),
                angle_rad: diff,
            });
        }
    }
    out
}

/// The smallest unconfirmed jump reported as a reset, rad (5°).
pub const JUMP_MIN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// A jump within this time of a logged reset is that reset, s.
const RESET_MATCH_S: f64 = 0.5;
/// Reference intervals longer than this are not checked for jumps, s.
const MAX_JUMP_INTERVAL_S: f64 = 0.5;

/// Body FRD → FLU (a rotation by π about x): `(x, y, z) → (x, −y, −z)`.
pub fn frd_to_flu(v: [f64; 3]) -> Vec3<f64> {
    Vec3::new(v[0], -v[1], -v[2])
}

/// A PX4 / ArduPilot attitude `q_ned_frd` (w, x, y, z) as `q_enu_flu`; `None` when it is not a
/// finite, non-zero quaternion.
pub fn ned_frd_wxyz_to_enu_flu(wxyz: [f64; 4]) -> Option<Quat<f64>> {
    let q = attitude::rotation::try_quat_from_wxyz(wxyz)?;
    Some(attitude::rotation::frames::ned_frd_to_enu_flu(&q))
}

/// Rotates an attitude against magnetic north into one against true north:
/// `q_true = R_z(−D) ⊗ q_mag` in ENU for a declination `D` (east positive): a body facing
/// magnetic north has the true heading `D`, clockwise from true north, a rotation by `−D` about
/// up.
pub fn magnetic_to_true(q_enu_body: &Quat<f64>, declination_rad: f64) -> Quat<f64> {
    quat_from_axis_angle(&Vec3::z(), -declination_rad) * q_enu_body
}

/// A GNSS latency must be finite, ≥ 0 and below 10 s (an error naming the file otherwise).
pub(crate) fn check_delay(delay_s: f64, path: &Path) -> Result<()> {
    if !(delay_s.is_finite() && (0.0..10.0).contains(&delay_s)) {
        bail!(
            "{}: GNSS delay {delay_s} s: expected a latency of 0 to 10 s",
            path.display()
        );
    }
    Ok(())
}

/// The reader's notes for an error message that ends a damaged log (`""` without notes): what
/// was cut or skipped often says why nothing is left.
pub(crate) fn notes_suffix(notes: &[String]) -> String {
    if notes.is_empty() {
        String::new()
    } else {
        format!(" ({})", notes.join("; "))
    }
}

/// First and last of a series of times.
#[cfg_attr(
    not(any(feature = "ulog", feature = "dataflash", feature = "ros2")),
    allow(dead_code)
)]
pub(crate) fn span(t: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut it = t.into_iter().filter(|v| v.is_finite());
    let first = it.next()?;
    let last = it.last().unwrap_or(first);
    Some((first, last))
}

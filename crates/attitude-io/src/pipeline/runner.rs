//! How a filter consumes the events: the one runner of every front end.
//!
//! - **online, per row** (Mahony, Madgwick): one [`OrientationFilter::update`] per IMU row;
//!   a separate magnetometer sample rides on the next IMU row (at most one IMU interval late;
//!   a second one within the same interval replaces the first);
//! - **online, robust**: the IMU row through [`OrientationFilter::update`] (with a CSV row's
//!   own magnetometer), each separate magnetometer sample as its own
//!   [`Robust::update_mag`] at its own stamp with its own `dt` (the time since the previous
//!   magnetometer sample), its status folded into the next row's; a sample before the first
//!   accelerometer update is held and applied right after that update (the latest one;
//!   an earlier held one is counted with an empty status);
//! - **offline** (the robust filter's whole-log smoother,
//!   [`attitude::filter::smoother::smooth_log`], docs/offline.md): the IMU rows collected as
//!   samples (a separate magnetometer sample on the next IMU row, as per row), a rejected row
//!   holding the attitude of the row before it; the rows are written after the smoother.
//!
//! - **GNSS and airspeed** ([`Event::Gnss`], [`Event::Airspeed`]): online, with
//!   [`RunSpec::aiding`] set (the default), each GNSS velocity and airspeed sample goes to the
//!   aiding stage ([`attitude::filter::aiding`], docs/vehicles.md) at its arrival, with its time
//!   of validity; the stage removes the body's known acceleration from every later row's
//!   specific force before the filter's inclination correction (the robust filter through
//!   [`Aiding::update_robust`], between its gyro and accelerometer steps; Mahony and Madgwick
//!   with the corrected specific force as their accelerometer sample). The stage's flags
//!   ([`AidStatus`]) ride on each row ([`EstimateRow::aid`]). Every sample is counted in
//!   [`RunReport::aiding`]: how many there were, with a velocity, matched as a reference,
//!   rejected. Offline, the runner collects them (with the index of the first IMU sample after
//!   their arrival) and, before the smoother, runs the aided online pass over the log: the
//!   smoother takes the corrected specific force (`Offline::aid`); GNSS velocity is not (yet)
//!   a measurement of the smoother's velocity state.
//!
//! Online, every output row goes to the [`Sink`] as soon as its input row has been processed:
//! nothing is buffered beyond one held magnetometer sample. A new event kind is one arm in
//! [`Runner::push`]: online filters that take it get an update call, the offline runner
//! collects it for the smoother.

use super::input::{AirspeedRow, Event, GnssRow, ImuEvent, MagEvent, RejectedRow};
use super::output::{EstimateRow, RowOutcome, Sink};
use crate::{ProblemCounts, ProblemKind};
use anyhow::{anyhow, bail, Result};
use attitude::filter::aiding::{gnss_sigma_m_s, nav_from_enu, AidStatus, Aiding, AidingParams};
use attitude::filter::madgwick::{Madgwick, MadgwickParams};
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::smoother::{SmootherParams, VelocityFix};
use attitude::filter::{ImuSample, OrientationFilter, Status};
use attitude::{ParamError, Quat, Real, Vec3};

/// The filters by name (`--filter`, Python's `filter=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum FilterName {
    /// The most accurate online filter of the project (see [`FilterName::resolve`]).
    Default,
    /// Mahony's PI complementary filter, the tutorial's (Kp 2, Ki = the tutorial's 0.001 per sample at 100 Hz).
    Mahony,
    /// Madgwick's gradient-descent filter (β 0.1 rad/s).
    Madgwick,
    /// The project's filter: gyro-bias Kalman filter, rest detection, accelerometer low-pass in
    /// an almost-inertial frame, magnetic-disturbance rejection (docs/robust_filter.md).
    Robust,
}

impl FilterName {
    /// Every concrete filter (not `default`).
    pub const ALL: [FilterName; 3] = [FilterName::Robust, FilterName::Madgwick, FilterName::Mahony];

    /// `default` names the most accurate online filter measured on BROAD (docs/accuracy.md).
    pub fn resolve(self) -> FilterName {
        match self {
            FilterName::Default => FilterName::Robust,
            other => other,
        }
    }

    /// The name as written on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            FilterName::Default => "default",
            FilterName::Mahony => "mahony",
            FilterName::Madgwick => "madgwick",
            FilterName::Robust => "robust",
        }
    }

    /// The filter of a name (`default`, `robust`, `mahony`, `madgwick`).
    pub fn from_name(name: &str) -> Option<Self> {
        [FilterName::Default]
            .into_iter()
            .chain(Self::ALL)
            .find(|f| f.as_str() == name)
    }
}

/// A filter and its parameters, validated: what a [`Runner`] builds its filter from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterSpec<T = f64> {
    /// The robust filter.
    Robust(RobustParams<T>),
    /// Mahony's filter.
    Mahony(MahonyParams<T>),
    /// Madgwick's filter.
    Madgwick(MadgwickParams<T>),
}

impl<T: Real + 'static> FilterSpec<T> {
    /// The named filter with its default parameters.
    pub fn default_for(name: FilterName) -> Self {
        match name.resolve() {
            FilterName::Mahony => FilterSpec::Mahony(MahonyParams::default()),
            FilterName::Madgwick => FilterSpec::Madgwick(MadgwickParams::default()),
            FilterName::Robust | FilterName::Default => FilterSpec::Robust(RobustParams::default()),
        }
    }

    /// Its name (`robust`, `mahony`, `madgwick`).
    pub fn name(&self) -> FilterName {
        match self {
            FilterSpec::Robust(_) => FilterName::Robust,
            FilterSpec::Mahony(_) => FilterName::Mahony,
            FilterSpec::Madgwick(_) => FilterName::Madgwick,
        }
    }

    /// Checks the parameters (each filter's `validate`).
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            FilterSpec::Robust(p) => p.validate(),
            FilterSpec::Mahony(p) => p.validate(),
            FilterSpec::Madgwick(p) => p.validate(),
        }
    }

    /// The filter behind the common trait (`bench`, `demo` and the bindings' speed probe; the
    /// runner keeps the robust filter's own type for its separate magnetometer updates).
    pub fn build(&self) -> Result<Box<dyn OrientationFilter<T> + Send>, ParamError> {
        Ok(match *self {
            FilterSpec::Robust(p) => Box::new(Robust::new(p)?),
            FilterSpec::Mahony(p) => Box::new(Mahony::new(p)?),
            FilterSpec::Madgwick(p) => Box::new(Madgwick::new(p)?),
        })
    }

    /// Whether the filter uses the magnetometer (`CommonParams::use_mag`).
    pub fn use_mag(&self) -> bool {
        match self {
            FilterSpec::Robust(p) => p.common.use_mag,
            FilterSpec::Mahony(p) => p.common.use_mag,
            FilterSpec::Madgwick(p) => p.common.use_mag,
        }
    }
}

impl Default for FilterSpec {
    /// The default filter (`robust`) with its default parameters.
    fn default() -> Self {
        Self::default_for(FilterName::Default)
    }
}

/// The offline smoother's settings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OfflineSpec {
    /// The smoother's parameters (`--offline-vel-sigma-m-s` is `vel_sigma_m_s`).
    pub smoother: SmootherParams,
    /// Measure the magnetometer latency from the log (unless `--mag-delay-s` gives it).
    pub measure_mag_delay: bool,
}

/// What to run over an input: the filter, for the offline smoother its settings, and the
/// aiding of the specific force by GNSS velocity and airspeed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSpec {
    /// The filter (offline: the robust filter of the smoother's online pass).
    pub filter: FilterSpec,
    /// `Some`: the whole-log smoother instead of the online filter.
    pub offline: Option<OfflineSpec>,
    /// `Some` (the default): online, the GNSS velocity and airspeed samples of the input aid
    /// the filter ([`attitude::filter::aiding`]); an input without them runs exactly as with
    /// `None` (the same bits). `None`: they are counted and not used (`--no-aiding`).
    pub aiding: Option<AidingParams<f64>>,
}

impl Default for RunSpec {
    /// The default filter online, with aiding.
    fn default() -> Self {
        Self::online(FilterSpec::default())
    }
}

/// Offline estimation asked of a filter that has none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoOffline(pub FilterName);

impl std::fmt::Display for NoOffline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "available for the robust filter (the default), not {}",
            self.0.as_str()
        )
    }
}

impl RunSpec {
    /// The online filter.
    pub fn online(filter: FilterSpec) -> Self {
        Self {
            filter,
            offline: None,
            aiding: Some(AidingParams::default()),
        }
    }

    /// The whole-log smoother with the robust filter `filter` for its online pass; any other
    /// filter is an error (the front end says which option asked for it).
    pub fn offline(filter: FilterSpec, offline: OfflineSpec) -> Result<Self, NoOffline> {
        match filter {
            FilterSpec::Robust(_) => Ok(Self {
                filter,
                offline: Some(offline),
                aiding: Some(AidingParams::default()),
            }),
            other => Err(NoOffline(other.name())),
        }
    }

    /// Checks every parameter (the filter's and the smoother's), before any input is read.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.filter.validate()?;
        if let Some(a) = &self.aiding {
            a.validate()?;
        }
        match &self.offline {
            Some(o) => o.smoother.validate(),
            None => Ok(()),
        }
    }
}

/// Counts of one run, for the summary lines.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunSummary {
    /// Rows (or samples) in.
    pub rows_in: u64,
    /// Rows written (one per row read).
    pub rows_out: u64,
    /// How many rows carried each filter status flag, in `Status` bit order.
    pub flag_counts: [u64; 16],
    /// The input's row problems (CSV): `row_invalid`, `dt_invalid` rows are not seen by the
    /// filter.
    pub problems: ProblemCounts,
}

impl RunSummary {
    /// Counts the flags of one status (the row counts are the caller's).
    pub fn count(&mut self, s: Status) {
        for (bit, c) in self.flag_counts.iter_mut().enumerate() {
            if s.0 & (1 << bit) != 0 {
                *c += 1;
            }
        }
    }

    /// The flags that occurred with their counts: `gyr N, acc N, ...`, then the rows the
    /// reader rejected.
    pub fn flags(&self) -> String {
        let mut parts = vec![];
        for (bit, c) in self.flag_counts.iter().enumerate() {
            if *c > 0 {
                parts.push(format!("{} {c}", Status(1 << bit)));
            }
        }
        for k in [ProblemKind::RowInvalid, ProblemKind::DtInvalid] {
            let n = self.problems.count(k);
            if n > 0 {
                parts.push(format!("{} {n}", k.as_str()));
            }
        }
        parts.join(", ")
    }

    /// `N rows in, N rows out; gyr N, acc N, ...` with every flag that occurred, and the row
    /// problems of the input.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} rows in, {} rows out; {}",
            self.rows_in,
            self.rows_out,
            self.flags()
        );
        if !self.problems.is_empty() {
            s += &format!("\n  input: {}", self.problems.describe());
        }
        s
    }
}

/// What a run did besides its rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Counts over the output rows.
    pub rows: RunSummary,
    /// Online: the status of each separate magnetometer sample (flight logs): the robust
    /// filter's update status (empty for a sample held before the first accelerometer update
    /// and then replaced by a later one), `mag` for a per-row filter (given with the next row).
    /// Offline: empty (the smoother reports per row only).
    pub mag_status: Vec<Status>,
    /// Offline: the separate magnetometer samples given with an IMU row.
    pub mag_on_rows: u64,
    /// Offline: the magnetometer latency measured from the log, s (`None`: not measured or no
    /// clear estimate).
    pub mag_delay_s: Option<f64>,
    /// Offline: the smoother's velocity bound in motion, m/s (the one given, or the one it chose
    /// from the log: `SmootherParams::vel_sigma_max_m_s`).
    pub vel_sigma_m_s: Option<f64>,
    /// The GNSS and airspeed samples of the input and what became of them.
    pub aiding: AidingSummary,
}

/// Counts of the aiding samples of one run (every one accounted for) and of the rows they
/// aided.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AidingSummary {
    /// GNSS samples that reached the runner.
    pub gnss: u64,
    /// Of them, with a velocity (the others are positions only: not used for aiding).
    pub gnss_vel: u64,
    /// Fixes matched at their time of validity as a new reference ([`AidStatus::GNSS_UPDATE`]).
    pub gnss_used: u64,
    /// Fixes refused by the jump gate ([`AidStatus::GNSS_REJECTED`]).
    pub gnss_rejected: u64,
    /// Fixes refused as non-finite or out of order, or whose window the IMU history did not
    /// cover ([`AidStatus::GNSS_INVALID`], [`AidStatus::GNSS_HISTORY_SHORT`]).
    pub gnss_invalid: u64,
    /// Airspeed samples that reached the runner.
    pub airspeed: u64,
    /// Rows whose specific force was corrected with a GNSS reference.
    pub rows_gnss: u64,
    /// Rows corrected with airspeed (no fresh GNSS).
    pub rows_airspeed: u64,
    /// Rows with a stale GNSS reference (an outage: [`AidStatus::GNSS_STALE`]).
    pub rows_stale: u64,
    /// Rows flagged [`AidStatus::GNSS_DELAY_SUSPECT`].
    pub rows_delay_suspect: u64,
    /// Why the samples were not used, when they were not (`--no-aiding`, offline).
    pub unused: Option<&'static str>,
}

impl AidingSummary {
    /// `GNSS N samples (N with velocity): N matched, N rejected, N invalid; airspeed N
    /// samples; rows aided: N by GNSS, N by airspeed, N stale`, or why none is used; `None`
    /// without any aiding sample.
    pub fn describe(&self) -> Option<String> {
        if self.gnss == 0 && self.airspeed == 0 {
            return None;
        }
        let mut parts = vec![];
        if self.gnss > 0 {
            let mut g = format!(
                "GNSS {} samples ({} with velocity)",
                self.gnss, self.gnss_vel
            );
            if self.unused.is_none() {
                g += &format!(
                    ": {} matched at their time of validity, {} rejected (jump), {} invalid",
                    self.gnss_used, self.gnss_rejected, self.gnss_invalid
                );
            }
            parts.push(g);
        }
        if self.airspeed > 0 {
            parts.push(format!("airspeed {} samples", self.airspeed));
        }
        let mut s = parts.join("; ");
        match self.unused {
            Some(why) => s += &format!(" (not used: {why})"),
            None => {
                s += &format!(
                    "; rows aided: {} by GNSS, {} by airspeed; {} with a stale GNSS reference",
                    self.rows_gnss, self.rows_airspeed, self.rows_stale
                );
                if self.rows_delay_suspect > 0 {
                    s += &format!(
                        ", {} flagged gnss_delay_suspect (check --gnss-delay-s)",
                        self.rows_delay_suspect
                    );
                }
            }
        }
        Some(s)
    }

    fn count(&mut self, ev: &Event) {
        match ev {
            Event::Gnss(g) => {
                self.gnss += 1;
                self.gnss_vel += u64::from(g.vel_enu_m_s.is_some());
            }
            Event::Airspeed(_) => self.airspeed += 1,
            _ => {}
        }
    }

    /// Counts one row's aiding flags.
    fn count_row(&mut self, aid: AidStatus) {
        let n = |f: AidStatus| u64::from(aid.contains(f));
        self.gnss_used += n(AidStatus::GNSS_UPDATE);
        self.gnss_rejected += n(AidStatus::GNSS_REJECTED);
        self.gnss_invalid += n(AidStatus::GNSS_INVALID) + n(AidStatus::GNSS_HISTORY_SHORT);
        self.rows_gnss += n(AidStatus::GNSS_USED);
        self.rows_airspeed += n(AidStatus::AIRSPEED_USED);
        self.rows_stale += n(AidStatus::GNSS_STALE);
        self.rows_delay_suspect += n(AidStatus::GNSS_DELAY_SUSPECT);
    }
}

impl RunReport {
    /// Counts over the separate magnetometer samples (their statuses).
    pub fn mag_summary(&self) -> RunSummary {
        let mut s = RunSummary::default();
        for st in &self.mag_status {
            s.rows_in += 1;
            s.rows_out += 1;
            s.count(*st);
        }
        s
    }
}

/// Consumes the events of one input and hands each output row to a [`Sink`] (see the
/// [module docs](self)). One per input: the filter's state is the input's.
pub struct Runner {
    mode: Mode,
    report: RunReport,
}

enum Mode {
    Online(Online),
    Offline(Box<Offline>),
}

enum OnlineFilter {
    Robust(Box<Robust<f64>>),
    PerRow(Box<dyn OrientationFilter<f64> + Send>),
}

struct Online {
    filter: OnlineFilter,
    /// The aiding stage ([`RunSpec::aiding`]).
    aiding: Option<Box<Aiding<f64>>>,
    /// Per row: the separate magnetometer sample for the next row.
    stash: Option<Vec3<f64>>,
    /// Robust: the status of the separate magnetometer updates since the previous row.
    pending: Status,
    /// Robust: an accelerometer update has happened (the heading needs an inclination).
    acc_seen: bool,
    /// Robust: a magnetometer sample that came before it.
    held: Option<MagEvent>,
}

/// A row of the offline output: a sample of the smoother, or a rejected row.
enum Slot {
    Sample(f64),
    Rejected(RejectedRow),
}

struct Offline {
    spec: OfflineSpec,
    robust: RobustParams<f64>,
    samples: Vec<ImuSample<f64>>,
    rows: Vec<Slot>,
    stash: Option<Vec3<f64>>,
    /// Separate magnetometer samples given with an IMU row.
    mag_on_rows: u64,
    /// The aiding stage's parameters ([`RunSpec::aiding`]).
    aiding: Option<AidingParams<f64>>,
    /// The GNSS samples, each with the index of the first IMU sample after its arrival (the
    /// first it can aid online).
    gnss: Vec<(usize, GnssRow)>,
    /// The airspeed samples, likewise.
    airspeed: Vec<(usize, AirspeedRow)>,
}

impl Runner {
    /// A runner for one input ([`RunSpec::validate`] has checked the parameters; a filter
    /// that refuses them is an error here too).
    pub fn new(spec: &RunSpec) -> Result<Self> {
        let invalid = |e: ParamError| anyhow!("{}: {e}", spec.filter.name().as_str());
        // Without the magnetometer the filter's heading is arbitrary: the aiding's yaw has no
        // prior at it and comes from the turns and accelerations alone (`yaw_prior_m2_s4`).
        let aiding = spec.aiding.map(|mut a| {
            if !spec.filter.use_mag() {
                a.yaw_prior_m2_s4 = 0.0;
            }
            a
        });
        let mode = match (spec.offline, spec.filter) {
            (Some(o), FilterSpec::Robust(p)) => Mode::Offline(Box::new(Offline {
                spec: o,
                robust: p,
                samples: vec![],
                rows: vec![],
                stash: None,
                mag_on_rows: 0,
                aiding,
                gnss: vec![],
                airspeed: vec![],
            })),
            (Some(_), other) => bail!("offline estimation is {}", NoOffline(other.name())),
            (None, FilterSpec::Robust(p)) => Mode::Online(Online::new(
                OnlineFilter::Robust(Box::new(Robust::new(p).map_err(invalid)?)),
                aiding,
            )?),
            (None, other) => Mode::Online(Online::new(
                OnlineFilter::PerRow(other.build().map_err(invalid)?),
                aiding,
            )?),
        };
        let mut report = RunReport::default();
        report.aiding.unused = match (&mode, spec.aiding) {
            (_, None) => Some("--no-aiding"),
            (_, Some(_)) => None,
        };
        Ok(Self { mode, report })
    }

    /// Takes one event; online, the row it completes goes to `sink` now.
    pub fn push(&mut self, ev: Event, sink: &mut dyn Sink) -> Result<()> {
        self.report.aiding.count(&ev);
        let row = match &mut self.mode {
            Mode::Online(o) => match ev {
                Event::Imu(e) => Some(o.imu(e, &mut self.report.mag_status)),
                Event::Mag(m) => {
                    o.mag(m, &mut self.report.mag_status);
                    None
                }
                Event::Gnss(g) => {
                    o.gnss(&g);
                    None
                }
                Event::Airspeed(a) => {
                    o.airspeed(&a);
                    None
                }
                Event::Rejected(r) => Some(o.rejected(r)),
            },
            Mode::Offline(o) => {
                o.push(ev);
                None
            }
        };
        if let Some(row) = row {
            count(&mut self.report.rows, &row);
            self.report.aiding.count_row(row.aid);
            sink.row(&row)?;
        }
        Ok(())
    }

    /// Completes the run: offline, smooths and writes every row; online, accounts for a
    /// magnetometer sample still held. Returns the counts; `problems` are the input's row
    /// problems (for the summary).
    pub fn finish(self, sink: &mut dyn Sink, problems: ProblemCounts) -> Result<RunReport> {
        let Runner { mode, mut report } = self;
        match mode {
            Mode::Online(o) => {
                if o.held.is_some() {
                    report.mag_status.push(Status::empty());
                }
            }
            Mode::Offline(o) => {
                let (rows, (mag_delay_s, vel_sigma_m_s), mag_on_rows) = o.finish()?;
                report.mag_delay_s = mag_delay_s;
                report.vel_sigma_m_s = Some(vel_sigma_m_s);
                report.mag_on_rows = mag_on_rows;
                for row in &rows {
                    count(&mut report.rows, row);
                    sink.row(row)?;
                }
            }
        }
        report.rows.problems = problems;
        Ok(report)
    }
}

/// Counts one output row and its status flags.
fn count(s: &mut RunSummary, row: &EstimateRow) {
    s.rows_in += 1;
    s.rows_out += 1;
    if let RowOutcome::Filter(st) = row.outcome {
        s.count(st);
    }
}

impl Online {
    fn new(filter: OnlineFilter, aiding: Option<AidingParams<f64>>) -> Result<Self> {
        let aiding = match aiding {
            Some(p) => Some(Box::new(
                Aiding::new(p).map_err(|e| anyhow!("aiding: {e}"))?,
            )),
            None => None,
        };
        Ok(Self {
            filter,
            aiding,
            stash: None,
            pending: Status::empty(),
            acc_seen: false,
            held: None,
        })
    }

    /// A GNSS sample: its velocity to the aiding stage, at its time of validity (a position
    /// alone is not used).
    fn gnss(&mut self, g: &GnssRow) {
        if let (Some(a), Some(v)) = (&mut self.aiding, &g.vel_enu_m_s) {
            a.push_gnss(g.t_s, v, g.vel_sigma_m_s.unwrap_or(f64::NAN));
        }
    }

    /// An airspeed sample, to the aiding stage.
    fn airspeed(&mut self, s: &AirspeedRow) {
        if let Some(a) = &mut self.aiding {
            a.push_airspeed(s.t_s, s.airspeed_m_s);
        }
    }

    fn dyn_filter(&self) -> &dyn OrientationFilter<f64> {
        match &self.filter {
            OnlineFilter::Robust(f) => f.as_ref(),
            OnlineFilter::PerRow(f) => f.as_ref(),
        }
    }

    fn row(&self, t_s: f64, outcome: RowOutcome, aid: AidStatus) -> EstimateRow {
        let f = self.dyn_filter();
        EstimateRow {
            t_s,
            q_nav_body: f.attitude(),
            sigma_rad: f.sigma_tilt_heading_rad(),
            outcome,
            aid,
        }
    }

    fn imu(&mut self, e: ImuEvent, mag_status: &mut Vec<Status>) -> EstimateRow {
        let mut sample = e.sample;
        let mut aid = AidStatus::empty();
        let st = match &mut self.filter {
            OnlineFilter::PerRow(f) => {
                if let Some(m) = self.stash.take() {
                    sample.mag = sample.mag.or(Some(m));
                }
                // The stage records every row's specific force (its history must cover a
                // fix's window when one arrives); the corrected force replaces the
                // accelerometer sample once a GNSS or airspeed sample has come. The attitude
                // is the filter's last estimate (one row old: ω·dt of heading, negligible).
                if let (Some(a), Some(acc)) = (&mut self.aiding, sample.acc_m_s2) {
                    let (f_corr, s) =
                        a.correct(e.t_s, &sample.gyr_rad_s, &acc, sample.dt_s, &f.attitude());
                    if a.has_inputs() {
                        sample.acc_m_s2 = Some(f_corr);
                        aid = s;
                    }
                }
                f.update(&sample)
            }
            OnlineFilter::Robust(f) => {
                let mut st = match &mut self.aiding {
                    Some(a) => {
                        let (st, s) = a.update_robust(f, e.t_s, &sample);
                        aid = s;
                        st
                    }
                    None => f.update(&sample),
                };
                self.acc_seen |= st.contains(Status::ACC_USED);
                if self.acc_seen {
                    if let Some(m) = self.held.take() {
                        let sm = f.update_mag(&m.mag, m.dt_s);
                        mag_status.push(sm);
                        st |= sm;
                    }
                }
                st | std::mem::replace(&mut self.pending, Status::empty())
            }
        };
        self.row(e.t_s, RowOutcome::Filter(st), aid)
    }

    fn mag(&mut self, m: MagEvent, mag_status: &mut Vec<Status>) {
        match &mut self.filter {
            OnlineFilter::PerRow(_) => {
                self.stash = Some(m.mag);
                mag_status.push(Status::MAG_USED);
            }
            OnlineFilter::Robust(_) if !self.acc_seen => {
                if self.held.replace(m).is_some() {
                    mag_status.push(Status::empty());
                }
            }
            OnlineFilter::Robust(f) => {
                let st = f.update_mag(&m.mag, m.dt_s);
                mag_status.push(st);
                self.pending |= st;
            }
        }
    }

    fn rejected(&mut self, r: RejectedRow) -> EstimateRow {
        self.row(r.t_s, RowOutcome::Rejected(r.row), AidStatus::empty())
    }
}

/// What the offline pass hands back: the rows, (the magnetometer latency measured, s; the
/// velocity bound used, m/s), and the separate magnetometer samples given with a row.
type OfflineFinished = (Vec<EstimateRow>, (Option<f64>, f64), u64);

impl Offline {
    fn push(&mut self, ev: Event) {
        match ev {
            Event::Imu(e) => {
                let mut sample = e.sample;
                if let Some(m) = self.stash.take() {
                    sample.mag = sample.mag.or(Some(m));
                    self.mag_on_rows += 1;
                }
                self.samples.push(sample);
                self.rows.push(Slot::Sample(e.t_s));
            }
            Event::Mag(m) => self.stash = Some(m.mag),
            Event::Gnss(g) => self.gnss.push((self.samples.len(), g)),
            Event::Airspeed(a) => self.airspeed.push((self.samples.len(), a)),
            Event::Rejected(r) => self.rows.push(Slot::Rejected(r)),
        }
    }

    /// With GNSS velocity in the log: the smoother's velocity measurements
    /// ([`VelocityFix`]), each at the first sample at or after its time of validity, turned
    /// from ENU into the filter's navigation frame by the yaw the aiding stage estimates
    /// ([`Aiding::nav_from_enu_yaw_rad`]) in an aided online pass over the log (each fix given
    /// at its arrival, as online), the estimate at the end of the log for every fix. The aiding flags per sample are that online pass's. Without GNSS velocity
    /// (or `--no-aiding`): no fixes, empty flags, and the smoother runs as it did.
    fn aid(&self) -> Result<(Vec<VelocityFix>, Vec<AidStatus>)> {
        let n = self.samples.len();
        let none = || (vec![], vec![AidStatus::empty(); n]);
        let Some(params) = self.aiding else {
            return Ok(none());
        };
        if self.gnss.iter().all(|(_, g)| g.vel_enu_m_s.is_none()) {
            return Ok(none());
        }
        let mut robust = Robust::new(self.robust).map_err(|e| anyhow!("robust: {e}"))?;
        // One yaw for the whole log: its estimate without forgetting (the least-squares angle
        // over every pair of references, not the last `yaw_tau_s` of them).
        let params = AidingParams {
            yaw_tau_s: 1e9,
            ..params
        };
        let mut aiding = Aiding::new(params).map_err(|e| anyhow!("aiding: {e}"))?;
        let times: Vec<f64> = self
            .rows
            .iter()
            .filter_map(|s| match s {
                Slot::Sample(t) => Some(*t),
                Slot::Rejected(_) => None,
            })
            .collect();
        let (mut g, mut a) = (0, 0);
        let mut flags = Vec::with_capacity(n);
        let mut fixes = Vec::with_capacity(self.gnss.len());
        let mut waiting: Vec<(usize, Vec3<f64>, f64)> = vec![];
        for (k, &t_s) in times.iter().enumerate() {
            while let Some((_, row)) = self.gnss.get(g).filter(|(i, _)| *i <= k) {
                if let Some(v) = &row.vel_enu_m_s {
                    let sigma = gnss_sigma_m_s(row.vel_sigma_m_s.unwrap_or(f64::NAN));
                    aiding.push_gnss(row.t_s, v, sigma);
                    let at = times.partition_point(|&t| t < row.t_s);
                    if at < n {
                        waiting.push((at, *v, sigma));
                    }
                }
                g += 1;
            }
            while let Some((_, row)) = self.airspeed.get(a).filter(|(i, _)| *i <= k) {
                aiding.push_airspeed(row.t_s, row.airspeed_m_s);
                a += 1;
            }
            let (_, aid) = aiding.update_robust(&mut robust, t_s, &self.samples[k]);
            flags.push(aid);
        }
        // Every fix in the filter's frame with one yaw, the estimate after the whole log: the
        // frames differ by a constant (9D: the declination when the heading references
        // magnetic north; 6D: the arbitrary initial heading, which the turns show), and the
        // smoother's own heading error takes up the filter's drift against it. Without an
        // estimate (6D, no turn or acceleration in the whole log) no fix is used.
        if let Some(yaw) = aiding.nav_from_enu_yaw_rad() {
            let rz = nav_from_enu(yaw);
            fixes.extend(waiting.drain(..).map(|(k, v, sigma_m_s)| VelocityFix {
                k,
                vel_nav_m_s: rz * v,
                sigma_m_s,
            }));
        }
        // Arrival order is validity order for one receiver; keep the smoother's contract.
        fixes.sort_by_key(|f| f.k);
        Ok((fixes, flags))
    }

    /// The rows, the latency measured and the velocity bound used, and the separate magnetometer
    /// samples given with a row.
    fn finish(self) -> Result<OfflineFinished> {
        let (fixes, aid) = self.aid()?;
        let smoothed = attitude::filter::smoother::smooth_log_with_velocity(
            &self.spec.smoother,
            self.robust,
            &self.samples,
            &fixes,
            self.spec.measure_mag_delay,
        )
        .map_err(|e| anyhow!("robust: {e}"))?;
        let e = smoothed.estimate;
        let n = self.samples.len();
        if [
            e.attitude.len(),
            e.status.len(),
            e.sigma_tilt_rad.len(),
            e.sigma_heading_rad.len(),
        ]
        .iter()
        .any(|&k| k != n)
        {
            bail!(
                "internal error: offline estimate has {} rows for {n} input rows",
                e.attitude.len()
            );
        }
        let mut out = Vec::with_capacity(self.rows.len());
        // A rejected row holds the attitude (and σ) of the row before it; identity and NaN
        // before the first.
        let mut q = Quat::identity();
        let mut sigma = (f64::NAN, f64::NAN);
        let mut k = 0;
        for slot in &self.rows {
            let (t_s, outcome, aid) = match slot {
                Slot::Sample(t) => {
                    q = e.attitude[k];
                    sigma = (e.sigma_tilt_rad[k], e.sigma_heading_rad[k]);
                    k += 1;
                    (*t, RowOutcome::Filter(e.status[k - 1]), aid[k - 1])
                }
                Slot::Rejected(r) => (r.t_s, RowOutcome::Rejected(r.row), AidStatus::empty()),
            };
            out.push(EstimateRow {
                t_s,
                q_nav_body: q,
                sigma_rad: Some(sigma),
                outcome,
                aid,
            });
        }
        let found = (smoothed.mag_delay_s, e.vel_sigma_m_s);
        Ok((out, found, self.mag_on_rows))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RowStatus;

    const DT: f64 = 0.01;

    fn imu(k: usize, mag: Option<Vec3<f64>>) -> Event {
        let t = k as f64 * DT;
        Event::Imu(ImuEvent {
            t_s: t,
            sample: ImuSample {
                dt_s: DT,
                gyr_rad_s: Vec3::new(0.3 * (0.5 * t).sin(), 0.1, -0.2),
                acc_m_s2: Some(Vec3::new(0.1, -0.2, 9.8)),
                mag: mag.map(|m| m + Vec3::new(0.0, 0.01 * k as f64, 0.0)),
            },
        })
    }

    fn field() -> Vec3<f64> {
        Vec3::new(20.0, 3.0, -40.0)
    }

    fn run(spec: &RunSpec, events: &[Event]) -> (Vec<EstimateRow>, RunReport) {
        let mut r = Runner::new(spec).unwrap();
        let mut out = vec![];
        for e in events {
            r.push(*e, &mut out).unwrap();
        }
        let report = r.finish(&mut out, ProblemCounts::default()).unwrap();
        (out, report)
    }

    /// A per-row filter sees a separate magnetometer sample as the next row's magnetometer:
    /// the same rows as a CSV row that carries it.
    #[test]
    fn a_separate_magnetometer_sample_rides_on_the_next_row() {
        for name in [FilterName::Mahony, FilterName::Madgwick] {
            let spec = RunSpec::online(FilterSpec::default_for(name));
            let (mut in_rows, mut separate) = (vec![], vec![]);
            for k in 0..300 {
                let m = (k % 3 == 0).then(field);
                in_rows.push(imu(k, m));
                if let (Some(_), Event::Imu(e)) = (m, imu(k, m)) {
                    separate.push(Event::Mag(MagEvent {
                        t_s: e.t_s - 0.002,
                        dt_s: 3.0 * DT,
                        mag: e.sample.mag.unwrap_or_default(),
                    }));
                }
                separate.push(imu(k, None));
            }
            let (a, _) = run(&spec, &in_rows);
            let (b, report) = run(&spec, &separate);
            assert_eq!(a, b, "{name:?}");
            assert_eq!(report.mag_status, vec![Status::MAG_USED; 100]);
        }
    }

    /// The robust filter holds a magnetometer sample that comes before the first
    /// accelerometer update and applies it right after that update, its status folded into
    /// that row's; every later one is an update of its own, folded into the next row.
    #[test]
    fn robust_holds_an_early_magnetometer_sample() {
        let spec = RunSpec::default();
        let mag = |t_s| {
            Event::Mag(MagEvent {
                t_s,
                dt_s: 0.05,
                mag: field(),
            })
        };
        let mut events = vec![mag(-0.01)];
        for k in 0..50 {
            events.push(imu(k, None));
            if k % 5 == 4 {
                events.push(mag(k as f64 * DT + 0.001));
            }
        }
        let (rows, report) = run(&spec, &events);
        assert_eq!(rows.len(), 50);
        assert_eq!(
            report.mag_status.len(),
            11,
            "every magnetometer sample accounted for"
        );
        let RowOutcome::Filter(first) = rows[0].outcome else {
            panic!("{:?}", rows[0].outcome)
        };
        assert!(first.contains(Status::ACC_USED), "{first}");
        assert!(first.contains(report.mag_status[0]));
        assert_ne!(report.mag_status[0], Status::empty());
        // The sample after row 4 shows in row 5's status, not row 4's.
        let st = |k: usize| rows[k].outcome.status();
        assert!(st(5).contains(report.mag_status[1]));
    }

    /// Offline, a rejected row holds the attitude and σ of the row before it (identity and
    /// NaN before the first) and keeps its verdict; every row comes out, in order.
    #[test]
    fn offline_keeps_every_row_and_holds_over_rejected_ones() {
        let spec = RunSpec::offline(FilterSpec::default(), OfflineSpec::default()).unwrap();
        let rejected = |t_s, row| Event::Rejected(RejectedRow { t_s, row });
        let mut events = vec![rejected(f64::NAN, RowStatus::RowInvalid)];
        for k in 0..400 {
            events.push(imu(k, Some(field())));
            if k == 200 {
                events.push(rejected(k as f64 * DT, RowStatus::DtInvalid));
            }
        }
        let (rows, _) = run(&spec, &events);
        assert_eq!(rows.len(), events.len());
        assert_eq!(rows[0].q_nav_body, Quat::identity());
        assert!(rows[0]
            .sigma_rad
            .is_some_and(|(t, h)| t.is_nan() && h.is_nan()));
        assert_eq!(rows[0].outcome, RowOutcome::Rejected(RowStatus::RowInvalid));
        let k = 1 + 201;
        assert_eq!(rows[k].outcome, RowOutcome::Rejected(RowStatus::DtInvalid));
        assert_eq!(rows[k].q_nav_body, rows[k - 1].q_nav_body);
        assert_eq!(rows[k].sigma_rad, rows[k - 1].sigma_rad);
        assert!(RunSpec::offline(
            FilterSpec::default_for(FilterName::Mahony),
            OfflineSpec::default()
        )
        .is_err());
    }
}

//! Inputs as one time-ordered stream of sensor [`Event`]s: a CSV log row by row (streaming,
//! [`crate::SampleRows`]), a flight log (read whole by its reader, [`FlightLog`]) sample by
//! sample in time order, or events already in memory ([`Input::from_events`]). The format is
//! found once, by content ([`crate::log::detect`]).

use crate::log::{self, FlightLog, LogFormat, LogOptions};
pub use crate::log::{AirspeedRow, GnssRow};
use crate::{InputOptions, ProblemCounts, RowStatus, SampleRow, SampleRows};
use anyhow::Result;
use attitude::filter::ImuSample;
use attitude::Vec3;
use std::collections::VecDeque;
use std::path::Path;

/// One sensor event of an input, in time order.
///
/// A new sensor joins the stream as a variant of its own (issue 25: GNSS velocity/position and
/// airspeed samples at their own time stamps); the readers emit it, the [`super::InputEdge`]
/// transforms it, and each [`super::Runner`] decides what its filter does with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// An IMU row: one output row. `sample.dt_s` is the time since the previous row's (the
    /// first row: the interval to the second); a CSV row carries its magnetometer cells in
    /// `sample.mag`, a flight log's magnetometer comes as [`Event::Mag`] at its own stamps.
    Imu(ImuEvent),
    /// A magnetometer sample at its own time stamp (flight logs; µT, body FLU).
    Mag(MagEvent),
    /// A GNSS sample (velocity ENU and/or WGS-84 position), emitted at its arrival and
    /// carrying its time of validity ([`GnssRow::t_s`]; see [`crate::log`] for where each
    /// format's two times come from, and [`Input`] for a CSV's).
    Gnss(GnssRow),
    /// An airspeed sample at its own time (true airspeed along body x, m/s).
    Airspeed(AirspeedRow),
    /// An input row the reader rejected ([`RowStatus::RowInvalid`], [`RowStatus::DtInvalid`]):
    /// an output row with no filter input (the attitude is held).
    Rejected(RejectedRow),
}

/// An IMU row ([`Event::Imu`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuEvent {
    /// Its time, s.
    pub t_s: f64,
    /// The filter sample (`dt_s`, gyro, accelerometer, a CSV row's magnetometer).
    pub sample: ImuSample<f64>,
}

/// A magnetometer sample at its own time ([`Event::Mag`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagEvent {
    /// Its time, s.
    pub t_s: f64,
    /// The time since the previous magnetometer sample, s (the first: the interval to the
    /// second), the `dt` of a separate magnetometer update.
    pub dt_s: f64,
    /// The field, µT, body frame.
    pub mag: Vec3<f64>,
}

/// A row the reader rejected ([`Event::Rejected`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RejectedRow {
    /// Its time as read, s (NaN when missing).
    pub t_s: f64,
    /// Why: `row_invalid` or `dt_invalid`.
    pub row: RowStatus,
}

impl From<&SampleRow> for Event {
    /// The row's IMU event (or its rejection); its GNSS and airspeed samples are events of
    /// their own ([`CsvEvents`]).
    fn from(r: &SampleRow) -> Self {
        match r.row {
            RowStatus::Ok => Event::Imu(ImuEvent {
                t_s: r.t_s,
                sample: r.sample,
            }),
            row => Event::Rejected(RejectedRow { t_s: r.t_s, row }),
        }
    }
}

/// A CSV's rows as events: every GNSS sample that arrived after the previous row and before
/// this row's time, then the row's IMU event, then its airspeed sample, then every GNSS sample
/// that arrived at the row's time (a sample of this row with no delay), each carrying its time
/// of validity: the order of a flight log's events. GNSS
/// samples still to arrive at the end of the file come after the last row.
struct CsvEvents {
    rows: Box<SampleRows>,
    ready: VecDeque<Event>,
    waiting: GnssArrivals,
}

/// GNSS samples waiting for their arrival, in arrival order: the rule that places a sample
/// among the IMU rows of a stream ([`Event::Gnss`] at its arrival, as `FlightLog::events`
/// orders a flight log's): one that arrived after the previous row and before a row's time
/// comes before that row ([`Self::before_row`]), one arriving at the row's time after it
/// ([`Self::by_row`]). The CSV source and the demo's simulated flight use it.
#[derive(Debug, Default)]
pub struct GnssArrivals(VecDeque<GnssRow>);

impl GnssArrivals {
    /// A sample, to come at its arrival (`t_arrival_s`, not before the ones pushed earlier).
    pub fn push(&mut self, g: GnssRow) {
        self.0.push_back(g);
    }

    /// The samples that arrived before an IMU row at `t_s`: the events before it.
    pub fn before_row(&mut self, t_s: f64) -> impl Iterator<Item = Event> + '_ {
        std::iter::from_fn(move || self.take_if(|g| g.t_arrival_s < t_s))
    }

    /// The samples that arrived by an IMU row at `t_s` (at its time): the events after it.
    pub fn by_row(&mut self, t_s: f64) -> impl Iterator<Item = Event> + '_ {
        std::iter::from_fn(move || self.take_if(|g| g.t_arrival_s <= t_s))
    }

    /// The next sample still waiting (after the last row).
    pub fn next_left(&mut self) -> Option<Event> {
        self.0.pop_front().map(Event::Gnss)
    }

    fn take_if(&mut self, arrived: impl Fn(&GnssRow) -> bool) -> Option<Event> {
        self.0
            .front()
            .is_some_and(arrived)
            .then(|| self.next_left())
            .flatten()
    }
}

impl CsvEvents {
    fn next(&mut self) -> Result<Option<Event>> {
        if let Some(e) = self.ready.pop_front() {
            return Ok(Some(e));
        }
        let Some(r) = self.rows.next().transpose()? else {
            return Ok(self.waiting.next_left());
        };
        let ok = r.row == RowStatus::Ok;
        if ok {
            self.ready.extend(self.waiting.before_row(r.t_s));
        }
        self.ready.push_back(Event::from(&r));
        if let Some(a) = r.airspeed {
            self.ready.push_back(Event::Airspeed(a));
        }
        if let Some(g) = r.gnss {
            self.waiting.push(g);
        }
        if ok {
            self.ready.extend(self.waiting.by_row(r.t_s));
        }
        Ok(self.ready.pop_front())
    }
}

/// The interval ending at sample `i` of a series of `n` times (sample 0: the first interval;
/// NaN for a single sample): `dt` of a flight log's IMU rows and magnetometer samples, the rule
/// [`SampleRows`] applies to a CSV's valid rows.
pub fn interval_s(t: impl Fn(usize) -> f64, n: usize, i: usize) -> f64 {
    if i > 0 {
        t(i) - t(i - 1)
    } else if n > 1 {
        t(1) - t(0)
    } else {
        f64::NAN
    }
}

/// An opened input: where its events come from.
pub struct Input {
    source: Source,
}

enum Source {
    /// A CSV log, streamed.
    Csv(CsvEvents),
    /// Events already in memory (a simulation, arrays from Python).
    Memory(std::vec::IntoIter<Event>),
    /// A flight log in memory, and the position in its time-ordered samples.
    Flight {
        log: Box<FlightLog>,
        order: Vec<log::Event>,
        next: usize,
    },
}

impl std::fmt::Debug for Input {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Input").field("path", &self.path()).finish()
    }
}

impl Input {
    /// Opens `path`, its format found by content: CSV (with `csv` options) or a flight log
    /// (with `logs` options).
    pub fn open(path: &Path, csv: &InputOptions, logs: &LogOptions) -> Result<Self> {
        Self::open_as(path, log::detect(path)?, csv, logs)
    }

    /// Opens `path` as `format` (found by [`crate::log::detect`] already, e.g. by a folder
    /// listing).
    pub fn open_as(
        path: &Path,
        format: LogFormat,
        csv: &InputOptions,
        logs: &LogOptions,
    ) -> Result<Self> {
        let source = match format {
            LogFormat::Csv => {
                let delay = logs.gnss_delay_s.unwrap_or(0.0);
                log::check_delay(delay, path)?;
                Source::Csv(CsvEvents {
                    rows: Box::new(SampleRows::open(path, csv, false)?.with_gnss_delay(delay)),
                    ready: VecDeque::new(),
                    waiting: GnssArrivals::default(),
                })
            }
            _ => Self::flight_source(FlightLog::open(path, logs)?),
        };
        Ok(Self { source })
    }

    /// Events already in memory, in time order (a simulated flight, Python's arrays): the same
    /// route as a file's from the edge on.
    pub fn from_events(events: Vec<Event>) -> Self {
        Self {
            source: Source::Memory(events.into_iter()),
        }
    }

    /// A live input ([`crate::live`]: standard input, a growing file, UDP or TCP lines, MAVLink
    /// over UDP): its CSV lines read by the one CSV reader as a file's rows are (MAVLink
    /// messages become such lines in SI units, so `csv` applies to CSV streams only), then the
    /// route of every input (`reader` from [`crate::live::open`]). Blocks until the header line
    /// arrives; ends at the end of the stream or when the stop flag of `open` is set.
    pub fn live(
        reader: crate::live::LiveReader,
        source: &crate::live::LiveSource,
        protocol: crate::live::Protocol,
        csv: &InputOptions,
    ) -> Result<Self> {
        let opts = match protocol {
            crate::live::Protocol::Csv => csv.clone(),
            crate::live::Protocol::Mavlink => InputOptions::default(),
        };
        let name = std::path::PathBuf::from(source.describe());
        let rows = SampleRows::from_reader(&name, Box::new(reader), &opts, false)
            .map_err(|e| e.context(format!("{}: no CSV header line", source.describe())))?;
        Ok(Self {
            source: Source::Csv(CsvEvents {
                rows: Box::new(rows),
                ready: VecDeque::new(),
                waiting: GnssArrivals::default(),
            }),
        })
    }

    /// A flight log already read, as an input.
    pub fn from_flight_log(log: FlightLog) -> Self {
        Self {
            source: Self::flight_source(log),
        }
    }

    fn flight_source(log: FlightLog) -> Source {
        Source::Flight {
            order: log.events(),
            log: Box::new(log),
            next: 0,
        }
    }

    /// The file (or bag folder).
    pub fn path(&self) -> &Path {
        match &self.source {
            Source::Csv(r) => r.rows.path(),
            Source::Flight { log, .. } => &log.path,
            Source::Memory(_) => Path::new("-"),
        }
    }

    /// The flight log, for a flight-log input (its reference attitude, declination, resets,
    /// streams and notes).
    pub fn flight_log(&self) -> Option<&FlightLog> {
        match &self.source {
            Source::Flight { log, .. } => Some(log),
            Source::Csv(_) | Source::Memory(_) => None,
        }
    }

    /// A CSV input's row problems so far (after the last event: of the whole file); empty for
    /// a flight log (its reader's notes say what it skipped).
    pub fn problems(&self) -> ProblemCounts {
        match &self.source {
            Source::Csv(r) => r.rows.problems().clone(),
            Source::Flight { .. } | Source::Memory(_) => ProblemCounts::default(),
        }
    }

    fn next_event(&mut self) -> Result<Option<Event>> {
        match &mut self.source {
            Source::Csv(rows) => rows.next(),
            Source::Memory(events) => Ok(events.next()),
            Source::Flight { log, order, next } => {
                let Some(ev) = order.get(*next) else {
                    return Ok(None);
                };
                *next += 1;
                Ok(Some(match *ev {
                    log::Event::Imu(i) => {
                        let r = &log.imu[i];
                        Event::Imu(ImuEvent {
                            t_s: r.t_s,
                            sample: ImuSample {
                                dt_s: interval_s(|k| log.imu[k].t_s, log.imu.len(), i),
                                gyr_rad_s: r.gyr_rad_s,
                                acc_m_s2: Some(r.acc_m_s2),
                                mag: None,
                            },
                        })
                    }
                    log::Event::Mag(m) => Event::Mag(MagEvent {
                        t_s: log.mag[m].t_s,
                        dt_s: interval_s(|k| log.mag[k].t_s, log.mag.len(), m),
                        mag: log.mag[m].mag_ut,
                    }),
                    log::Event::Gnss(g) => Event::Gnss(log.gnss[g]),
                    log::Event::Airspeed(a) => Event::Airspeed(log.airspeed[a]),
                }))
            }
        }
    }
}

impl Iterator for Input {
    type Item = Result<Event>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_event().transpose()
    }
}

//! The estimation pipeline: a log becomes events, a runner turns them into one estimate, row by
//! row. The one route of every front end (`attitude run`, `eval LOG`, `plot LOG`, Python's
//! `run_log`), for every input (CSV / gzip, PX4 ULog, ArduPilot DataFlash, ROS 2 bags).
//!
//! ```text
//!  file ──[input]──▶ Event ──[edge]──▶ Event ──[runner]──▶ EstimateRow ──[sink]──▶ CSV row / arrays
//!   CSV: RecordReader → SampleRows     units (reader),   online per row,    RUN_HEADER columns,
//!   flight log: FlightLog (reader)     --no-mag,         robust with its    written (and flushed
//!     → samples in time order          calibration,      own mag updates,   when live) as soon
//!                                      (mounting)        offline smoother   as computed
//! ```
//!
//! - [`Input`] ([`input`]): opens a file once, its format found by content, and yields one
//!   time-ordered stream of [`Event`]s: an IMU row ([`Event::Imu`]: `dt`, gyro, accelerometer,
//!   a CSV row's magnetometer), a magnetometer sample at its own stamp ([`Event::Mag`], flight
//!   logs), a row the reader rejected ([`Event::Rejected`]). CSV rows are streamed; a flight log
//!   is read whole by its reader, then streamed sample by sample.
//! - [`InputEdge`] ([`edge`]): what is done to every sample once, before any filter.
//! - [`Runner`] ([`runner`]): how the filter of a [`RunSpec`] consumes the events (per row; the
//!   robust filter's separate magnetometer updates; the offline smoother), one
//!   [`EstimateRow`] per IMU or rejected row.
//! - [`Sink`] ([`output`]): where the rows go — [`CsvSink`] (`attitude run`'s file, the columns
//!   [`RUN_HEADER`]), `McapSink` (`-o est.mcap`, feature `ros2`: the rows with the filter's
//!   input, which a sink sees through [`Sink::input`]) or a `Vec` (Python, `eval LOG`).
//!
//! Online the route is streaming: one event in, at most one row out, written before the next
//! event is read (a live input, issue 29, is one more [`Input`] source; [`CsvSink`] flushes
//! each row when asked). The offline smoother collects the samples and writes every row at
//! the end. A new sensor (issue 25: GNSS, airspeed) is an [`Event`] variant that its readers
//! emit and that [`Runner::push`] hands to the filters and the smoother that take it.
//!
//! The score of an estimate is [`crate::eval`] (which samples are compared) and
//! [`attitude::metrics::evaluate`] (the metric).

pub mod edge;
pub mod input;
pub mod output;
pub mod runner;

pub use edge::{InputEdge, MountingOptions, Mountings};
pub use input::{Event, GnssArrivals, ImuEvent, Input, MagEvent, RejectedRow};
#[cfg(feature = "ros2")]
pub use output::McapSink;
pub use output::{run_row, CsvSink, EstimateRow, RowOutcome, Sink, RUN_HEADER};
pub use runner::{
    FilterName, FilterSpec, NoOffline, OfflineSpec, RunReport, RunSpec, RunSummary, Runner,
};

use anyhow::Result;

/// Runs `spec` over `input`: every event through the edge into one [`Runner`], every row to
/// `sink` (online as soon as it is computed). Returns the counts (with the input's row
/// problems).
pub fn run(
    input: &mut Input,
    edge: &InputEdge,
    spec: &RunSpec,
    sink: &mut dyn Sink,
) -> Result<RunReport> {
    let mut runner = Runner::new(spec)?;
    let use_mag = spec.filter.use_mag();
    for ev in input.by_ref() {
        if let Some(ev) = edge.apply(ev?, use_mag) {
            sink.input(&ev)?;
            runner.push(ev, sink)?;
        }
    }
    runner.finish(sink, input.problems())
}

/// [`run`] into memory: the rows and the counts.
pub fn estimate(
    input: &mut Input,
    edge: &InputEdge,
    spec: &RunSpec,
) -> Result<(Vec<EstimateRow>, RunReport)> {
    let mut rows = vec![];
    let report = run(input, edge, spec, &mut rows)?;
    Ok((rows, report))
}

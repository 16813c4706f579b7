//! The estimate, row by row: one [`EstimateRow`] per input row, in `attitude run`'s columns
//! ([`RUN_HEADER`], [`EstimateRow::values`]), handed to a [`Sink`] as soon as it is computed.

use crate::{CsvWriter, RowStatus};
use anyhow::Result;
use attitude::filter::Status;
use attitude::rotation::frames::{convert_nav, NavFrame};
use attitude::Quat;

/// The columns of `attitude run`'s output, in order: [`run_row`]'s ten values, then the status.
/// The CLI writes them and Python's `attitude.run_log` names its arrays by them.
pub const RUN_HEADER: [&str; 11] = [
    "t",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "sigma_tilt_deg",
    "sigma_heading_deg",
    "status",
];

/// The values of one `attitude run` output row before its status ([`RUN_HEADER`]): `t, q_w,
/// q_x, q_y, q_z, roll_deg, pitch_deg, yaw_deg` of `q` (ZYX Euler angles in degrees) and
/// `sigma_tilt_deg, sigma_heading_deg` (NaN without a σ).
pub fn run_row(t_s: f64, q: &Quat<f64>, sigma_rad: Option<(f64, f64)>) -> [f64; 10] {
    let [w, x, y, z] = attitude::rotation::quat_to_wxyz(q);
    let [r, p, yaw] = attitude::rotation::EulerZyx::from_quat(q).to_degrees();
    let (st, sh) = sigma_rad.unwrap_or((f64::NAN, f64::NAN));
    [t_s, w, x, y, z, r, p, yaw, st.to_degrees(), sh.to_degrees()]
}

/// What became of an input row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowOutcome {
    /// The filter's status of the row (with those of the separate magnetometer updates since
    /// the previous row).
    Filter(Status),
    /// The reader rejected the row: the filter did not see it, the attitude is held.
    Rejected(RowStatus),
}

impl RowOutcome {
    /// The status column's text: the filter's flags joined by `|` ([`Status`]'s `Display`), or
    /// `row_invalid` / `dt_invalid` alone.
    pub fn text(&self) -> String {
        match self {
            RowOutcome::Filter(s) => s.to_string(),
            RowOutcome::Rejected(r) => r.as_str().unwrap_or_default().to_string(),
        }
    }

    /// The status bits: the filter's, or [`Status::DT_INVALID`] for a rejected row (what any
    /// filter answers to a row without a valid time).
    pub fn status(&self) -> Status {
        match self {
            RowOutcome::Filter(s) => *s,
            RowOutcome::Rejected(_) => Status::DT_INVALID,
        }
    }
}

/// One output row: the attitude after an input row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateRow {
    /// The input row's time, s.
    pub t_s: f64,
    /// `q_enu_body` after the row (magnetic north unless the filter has a declination).
    pub q_nav_body: Quat<f64>,
    /// The 1σ of inclination and heading, rad (`None` for a filter without an uncertainty
    /// model: Mahony, Madgwick).
    pub sigma_rad: Option<(f64, f64)>,
    /// What became of the row.
    pub outcome: RowOutcome,
}

impl EstimateRow {
    /// The row's values in `attitude run`'s columns with the attitude in `nav`
    /// ([`run_row`]; the status is [`RowOutcome::text`]).
    pub fn values(&self, nav: NavFrame) -> [f64; 10] {
        let q = convert_nav(&self.q_nav_body, NavFrame::Enu, nav);
        run_row(self.t_s, &q, self.sigma_rad)
    }
}

/// Where the rows go, each as soon as it is computed (online: one per input row; offline:
/// all after the smoother).
pub trait Sink {
    /// Takes one row.
    fn row(&mut self, r: &EstimateRow) -> Result<()>;
}

/// Collects the rows (Python, `eval LOG`, `plot LOG`).
impl Sink for Vec<EstimateRow> {
    fn row(&mut self, r: &EstimateRow) -> Result<()> {
        self.push(*r);
        Ok(())
    }
}

/// Writes `attitude run`'s file: [`RUN_HEADER`], one line per row, the attitude in `nav`.
#[derive(Debug)]
pub struct CsvSink {
    w: CsvWriter,
    nav: NavFrame,
    flush_each_row: bool,
}

impl CsvSink {
    /// Creates the file (atomically, [`CsvWriter`]); `flush_each_row`: each line leaves the
    /// process as soon as it is written (a live input's output), else buffered.
    pub fn create(path: &std::path::Path, nav: NavFrame, flush_each_row: bool) -> Result<Self> {
        Ok(Self {
            w: CsvWriter::create(path, &RUN_HEADER)?,
            nav,
            flush_each_row,
        })
    }

    /// A live input's output: `path` itself written (not renamed at the end,
    /// [`CsvWriter::create_live`]), each row flushed as soon as it is written.
    pub fn create_live(path: &std::path::Path, nav: NavFrame) -> Result<Self> {
        Ok(Self {
            w: CsvWriter::create_live(path, &RUN_HEADER)?,
            nav,
            flush_each_row: true,
        })
    }

    /// Completes the file ([`CsvWriter::finish`]).
    pub fn finish(self) -> Result<()> {
        self.w.finish()
    }
}

impl Sink for CsvSink {
    fn row(&mut self, r: &EstimateRow) -> Result<()> {
        self.w
            .write_row_text(&r.values(self.nav), &r.outcome.text())?;
        if self.flush_each_row {
            self.w.flush()?;
        }
        Ok(())
    }
}

//! The estimate, row by row: one [`EstimateRow`] per input row, in `attitude run`'s columns
//! ([`RUN_HEADER`], [`EstimateRow::values`]), handed to a [`Sink`] as soon as it is computed.

use super::Event;
use crate::{CsvWriter, RowStatus};
use anyhow::Result;
use attitude::filter::aiding::AidStatus;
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
    /// What the aiding stage did on the row (GNSS, airspeed; empty without them).
    pub aid: AidStatus,
}

impl EstimateRow {
    /// The row's values in `attitude run`'s columns with the attitude in `nav`
    /// ([`run_row`]; the status is [`RowOutcome::text`]).
    pub fn values(&self, nav: NavFrame) -> [f64; 10] {
        let q = convert_nav(&self.q_nav_body, NavFrame::Enu, nav);
        run_row(self.t_s, &q, self.sigma_rad)
    }

    /// The status column's text: [`RowOutcome::text`], then the aiding flags ([`AidStatus`]'s
    /// names, `gnss`, `gnss_update`, `airspeed`, …) joined by `|` when there are any. Without
    /// aiding it is exactly [`RowOutcome::text`].
    pub fn status_text(&self) -> String {
        let base = self.outcome.text();
        match (
            self.aid == AidStatus::empty(),
            self.outcome.status() == Status::empty(),
        ) {
            (true, _) => base,
            (false, true) => self.aid.to_string(),
            (false, false) => format!("{base}|{}", self.aid),
        }
    }
}

/// Where the rows go, each as soon as it is computed (online: one per input row; offline:
/// all after the smoother).
pub trait Sink {
    /// Takes one row.
    fn row(&mut self, r: &EstimateRow) -> Result<()>;

    /// Sees each event after the input edge, just before the runner takes it: the filter's
    /// input, for a sink that writes it beside the estimate ([`McapSink`]). The rows that
    /// follow are those of the [`Event::Imu`] and [`Event::Rejected`] events in their order,
    /// one each ([`super::Runner`]). By default nothing.
    fn input(&mut self, _ev: &Event) -> Result<()> {
        Ok(())
    }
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
            .write_row_text(&r.values(self.nav), &r.status_text())?;
        if self.flush_each_row {
            self.w.flush()?;
        }
        Ok(())
    }
}

/// Writes `attitude run -o est.mcap` ([`crate::mcap_out`]: `sensor_msgs/Imu` with the estimate,
/// the filter's input and the covariance of its σ, a `foxglove.FrameTransform`, every row as
/// JSON; a flight log's own IMU and reference attitude beside them, in time order).
#[cfg(feature = "ros2")]
#[derive(Debug)]
pub struct McapSink {
    out: crate::mcap_out::McapOut,
    nav: NavFrame,
    /// The filter inputs (rate, specific force) of the events whose rows are still to come;
    /// `None` for a rejected row. Online at most one or two; offline the whole log's, as the
    /// smoother collects it.
    inputs: std::collections::VecDeque<crate::mcap_out::FilterInput>,
    log_imu: Vec<crate::log::ImuRow>,
    log_ref: Vec<crate::log::RefRow>,
    /// The next of `log_imu` and `log_ref` to write.
    next: (usize, usize),
}

#[cfg(feature = "ros2")]
impl McapSink {
    /// Creates the file (atomically); the attitude in `nav`; with `log`, its IMU samples
    /// (`/log/imu`) and reference attitude (`/log/reference`) are written too.
    pub fn create(
        path: &std::path::Path,
        nav: NavFrame,
        log: Option<&crate::log::FlightLog>,
    ) -> Result<Self> {
        let frame = match nav {
            NavFrame::Enu => "enu",
            NavFrame::Ned => "ned",
        };
        Ok(Self {
            out: crate::mcap_out::McapOut::create(path, frame, log.is_some())?,
            nav,
            inputs: Default::default(),
            log_imu: log.map(|l| l.imu.clone()).unwrap_or_default(),
            log_ref: log
                .and_then(|l| l.reference.as_ref())
                .map(|r| r.rows.clone())
                .unwrap_or_default(),
            next: (0, 0),
        })
    }

    /// Writes the log's samples up to `t_s` (all of them for `+∞`), the two series merged in
    /// time order.
    fn log_until(&mut self, t_s: f64) -> Result<()> {
        loop {
            let imu = self
                .log_imu
                .get(self.next.0)
                .filter(|r| r.t_s <= t_s)
                .copied();
            let rf = self
                .log_ref
                .get(self.next.1)
                .filter(|r| r.t_s <= t_s)
                .copied();
            match (imu, rf) {
                (Some(i), r) if r.map_or(true, |r| i.t_s <= r.t_s) => {
                    self.out.log_imu(i.t_s, &i.gyr_rad_s, &i.acc_m_s2)?;
                    self.next.0 += 1;
                }
                (_, Some(r)) => {
                    let q = convert_nav(&r.q_nav_body, NavFrame::Enu, self.nav);
                    self.out.reference(r.t_s, &q)?;
                    self.next.1 += 1;
                }
                _ => return Ok(()),
            }
        }
    }

    /// Writes the log's remaining samples and completes the file.
    pub fn finish(mut self) -> Result<()> {
        self.log_until(f64::INFINITY)?;
        self.out.finish()
    }
}

#[cfg(feature = "ros2")]
impl Sink for McapSink {
    fn input(&mut self, ev: &Event) -> Result<()> {
        match ev {
            Event::Imu(e) => self
                .inputs
                .push_back(Some((e.sample.gyr_rad_s, e.sample.acc_m_s2))),
            Event::Rejected(_) => self.inputs.push_back(None),
            Event::Mag(_) | Event::Gnss(_) | Event::Airspeed(_) => {}
        }
        Ok(())
    }

    fn row(&mut self, r: &EstimateRow) -> Result<()> {
        if r.t_s.is_finite() {
            self.log_until(r.t_s)?;
        }
        let input = self.inputs.pop_front().ok_or_else(|| {
            anyhow::anyhow!("MCAP output: a row without its input event (a pipeline bug)")
        })?;
        let values = r.values(self.nav);
        let q = convert_nav(&r.q_nav_body, NavFrame::Enu, self.nav);
        self.out.estimate(&crate::mcap_out::McapRow {
            t_s: r.t_s,
            q_nav_body: q,
            sigma_rad: r.sigma_rad,
            input,
            values,
            status: &r.status_text(),
        })
    }
}

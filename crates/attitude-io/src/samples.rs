//! A log as filter samples: the one sample reader of the project (`attitude run`, `run
//! --offline`, `bench --input`, the benches and the bindings).

use super::{Group, InputOptions, ProblemCounts, Record, RecordReader};
use crate::log::{AirspeedRow, GnssRow};
use anyhow::{bail, Result};
use attitude::filter::ImuSample;
use attitude::Vec3;
use std::collections::VecDeque;
use std::path::Path;

/// What the reader says of a row as a whole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RowStatus {
    /// The row's time is valid (cells may still be missing: the filter flags those).
    #[default]
    Ok,
    /// The row has the wrong number of cells: no value is used, the attitude is held.
    RowInvalid,
    /// The time is missing or does not increase: the filter's state is left unchanged and the
    /// previous valid time is kept for the next row's `dt`.
    DtInvalid,
}

impl RowStatus {
    /// The status-column text of a row that the filter does not see (`row_invalid`,
    /// `dt_invalid`); `None` for [`RowStatus::Ok`].
    pub fn as_str(self) -> Option<&'static str> {
        match self {
            RowStatus::Ok => None,
            RowStatus::RowInvalid => Some("row_invalid"),
            RowStatus::DtInvalid => Some("dt_invalid"),
        }
    }
}

/// One row of a log as a filter sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// The row's time as read, s (NaN when missing).
    pub t_s: f64,
    /// 1-based line in the file.
    pub line: u64,
    /// The reader's verdict on the row.
    pub row: RowStatus,
    /// The filter sample. `dt_s` is the time since the previous valid row. A row that is not
    /// [`RowStatus::Ok`] has `dt_s` and every sensor NaN: any filter of the project rejects it
    /// with `dt_invalid` and leaves its state unchanged (callers may as well skip it).
    pub sample: ImuSample<f64>,
    /// A new GNSS sample in this row (FORMAT.md: valid at the row's time; velocity and / or
    /// position, with the speed accuracy): `t_arrival_s` is the row's time plus its
    /// `gnss_delay_s` cell where the file has one, else plus the reader's default delay
    /// ([`SampleRows::with_gnss_delay`], 0 unless set). `None` in a row that is not
    /// [`RowStatus::Ok`] (the row's values are not used).
    pub gnss: Option<GnssRow>,
    /// A new airspeed sample in this row (at the row's time).
    pub airspeed: Option<AirspeedRow>,
}

/// Streams a log as filter samples ([`SampleRow`]): `dt` of a row is its time minus the
/// previous valid row's, and the first valid row takes the interval to the next valid row (a
/// look-ahead). A sensor whose columns exist but whose value is missing in a row (empty, `NaN`,
/// not a number) is NaN for that row, so the filter skips it and says so; a sensor without
/// columns (or the magnetometer with `no_mag`) is absent. Every data row gives one item.
pub struct SampleRows {
    rows: RecordReader,
    has_acc: bool,
    has_mag: bool,
    prev_t: Option<f64>,
    ahead: VecDeque<Record>,
    gnss_delay_s: f64,
}

impl std::fmt::Debug for SampleRows {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampleRows")
            .field("rows", &self.rows)
            .finish()
    }
}

impl SampleRows {
    /// Opens `input`; errors when it has no gyro columns.
    pub fn open(input: &Path, opts: &InputOptions, no_mag: bool) -> Result<Self> {
        Self::from_records(RecordReader::open(input, opts)?, input, no_mag)
    }

    /// The rows of a live input's CSV stream ([`RecordReader::from_reader`]); `name` names it.
    pub fn from_reader(
        name: &Path,
        src: Box<dyn std::io::Read + Send>,
        opts: &InputOptions,
        no_mag: bool,
    ) -> Result<Self> {
        Self::from_records(RecordReader::from_reader(name, src, opts)?, name, no_mag)
    }

    fn from_records(mut rows: RecordReader, input: &Path, no_mag: bool) -> Result<Self> {
        rows.ignore(Group::Q);
        rows.ignore(Group::Dth);
        rows.ignore(Group::Movement);
        if !rows.has_gyr() {
            bail!("{}: no gyro columns", input.display());
        }
        let (has_acc, has_mag) = (rows.has_acc(), rows.has_mag() && !no_mag);
        Ok(Self {
            rows,
            has_acc,
            has_mag,
            prev_t: None,
            ahead: VecDeque::new(),
            gnss_delay_s: 0.0,
        })
    }

    /// GNSS samples arrive `delay_s` after their time of validity (the row's time) where a row
    /// has no `gnss_delay_s` cell (`--gnss-delay-s`; default 0).
    pub fn with_gnss_delay(mut self, delay_s: f64) -> Self {
        self.gnss_delay_s = delay_s;
        self
    }

    /// The reader's row problems so far (after the last row: of the whole file).
    pub fn problems(&self) -> &ProblemCounts {
        self.rows.problems()
    }

    /// The file name.
    pub fn path(&self) -> &Path {
        self.rows.path()
    }

    fn pull(&mut self) -> Result<Option<Record>> {
        match self.ahead.pop_front() {
            Some(r) => Ok(Some(r)),
            None => self.rows.next().transpose(),
        }
    }

    /// The time of the next valid row after the buffered ones (reading ahead as needed).
    fn next_valid_t(&mut self) -> Result<Option<f64>> {
        if let Some(r) = self.ahead.iter().find(|r| r.row_status() == RowStatus::Ok) {
            return Ok(Some(r.t_s));
        }
        while let Some(r) = self.rows.next().transpose()? {
            let ok = r.row_status() == RowStatus::Ok;
            let t = r.t_s;
            self.ahead.push_back(r);
            if ok {
                return Ok(Some(t));
            }
        }
        Ok(None)
    }

    fn step(&mut self) -> Result<Option<SampleRow>> {
        let Some(rec) = self.pull()? else {
            return Ok(None);
        };
        let row = rec.row_status();
        let nan3 = Vec3::repeat(f64::NAN);
        let (has_acc, has_mag) = (self.has_acc, self.has_mag);
        let sample = if row != RowStatus::Ok {
            ImuSample {
                dt_s: f64::NAN,
                gyr_rad_s: nan3,
                acc_m_s2: has_acc.then_some(nan3),
                mag: has_mag.then_some(nan3),
            }
        } else {
            let dt_s = match self.prev_t {
                Some(p) => rec.t_s - p,
                None => self.next_valid_t()?.map_or(f64::NAN, |n| n - rec.t_s),
            };
            self.prev_t = Some(rec.t_s);
            ImuSample {
                dt_s,
                gyr_rad_s: rec.gyr_rad_s.unwrap_or(nan3),
                acc_m_s2: has_acc.then(|| rec.acc_m_s2.unwrap_or(nan3)),
                mag: has_mag.then(|| rec.mag.unwrap_or(nan3)),
            }
        };
        let ok = row == RowStatus::Ok;
        let gnss = (ok && (rec.vel_enu_m_s.is_some() || rec.pos.is_some())).then(|| GnssRow {
            t_s: rec.t_s,
            t_arrival_s: rec.t_s + rec.gnss_delay_s.unwrap_or(self.gnss_delay_s).max(0.0),
            vel_enu_m_s: rec.vel_enu_m_s,
            vel_sigma_m_s: rec.vel_sigma_m_s.filter(|s| *s > 0.0),
            pos: rec.pos,
        });
        let airspeed = rec
            .airspeed_m_s
            .filter(|_| ok)
            .map(|airspeed_m_s| AirspeedRow {
                t_s: rec.t_s,
                airspeed_m_s,
            });
        Ok(Some(SampleRow {
            t_s: rec.t_s,
            line: rec.line,
            row,
            sample,
            gnss,
            airspeed,
        }))
    }

    /// Reads the whole log (one [`SampleRow`] per data row) and the row problems of the file.
    pub fn read_all(
        input: &Path,
        opts: &InputOptions,
        no_mag: bool,
    ) -> Result<(Vec<SampleRow>, ProblemCounts)> {
        let mut it = Self::open(input, opts, no_mag)?;
        let mut v = Vec::new();
        while let Some(r) = it.step()? {
            v.push(r);
        }
        Ok((v, it.problems().clone()))
    }
}

impl Iterator for SampleRows {
    type Item = Result<SampleRow>;
    fn next(&mut self) -> Option<Self::Item> {
        self.step().transpose()
    }
}

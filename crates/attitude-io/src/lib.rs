//! Reading IMU logs row by row, and writing result CSVs: the one log reader of the project,
//! shared by the `attitude` CLI, the benches and the language bindings.
//!
//! Formats: CSV in `FORMAT.md`'s layout (`.csv`, `.csv.gz`, gzip found by content), and flight
//! logs ([`log`]: PX4 ULog, ArduPilot DataFlash, ROS 2 bags; each behind a cargo feature) read
//! whole into a format-neutral [`log::FlightLog`].
//!
//! [`pipeline`] is the one estimation route over them (input → events → edge → runner → rows),
//! [`eval`] what an estimate is compared with (then `attitude::metrics::evaluate`).
//!
//! With the `clap` feature, [`InputOptions`] and the unit enums derive the command-line
//! arguments of the CLI (`--col-gyr`, `--gyr-unit`, …); without it they are plain structs.
//!
//! The default input format is `FORMAT.md` (columns found by name, extra columns ignored);
//! [`InputOptions`] adapts to other logs: column names or 0-based positions, units, time base.
//!
//! # Row rules: the reader never throws a row away
//!
//! Every data row of the file gives one [`Record`] (blank lines are not data rows). A missing
//! value (an empty field or `NaN`, FORMAT.md's way of writing one) makes its group of columns
//! `None` in that record. What is wrong with a row is data, [`Record::problems`]
//! ([`RowProblem`], grouped by [`ProblemKind`]):
//!
//! | problem | kind | the record |
//! |---|---|---|
//! | a cell that is not a number | `gyr_invalid`, `acc_invalid`, … (its group) | that group `None` |
//! | a row with another number of cells than the header | `row_invalid` | every group `None` |
//! | a time that is missing, not a number, or not after the previous valid time | `dt_invalid` | `t_s` as read (NaN when missing); the previous valid time is kept for the next row |
//!
//! The reader counts them ([`ProblemCounts`], with the first line numbers of each kind) for the
//! caller's summary. With [`InputOptions::strict`] the first problem is instead an error that
//! names file, line and column. A file that cannot be read (I/O error, a broken gzip stream) or
//! whose header lacks a required column is an error in both modes.
//! [`SampleRows`] turns records into filter samples with these rules.
//!
//! Writing: [`CsvWriter`] writes atomically (a temporary file beside the target, renamed by
//! [`CsvWriter::finish`]; dropped unfinished, it removes the temporary file), so a failed run
//! never leaves a file at the output path.

#[cfg(feature = "calib")]
pub mod calib;
pub mod csv;
pub mod eval;
pub mod live;
pub mod log;
#[cfg(feature = "mavlink")]
pub mod mav;
#[cfg(feature = "ros2")]
pub mod mcap_out;
#[cfg(feature = "params")]
pub mod params;
pub mod pipeline;
#[cfg(feature = "ros2")]
pub mod ros2_msg;
pub mod samples;
#[cfg(feature = "wmm")]
pub mod wmm;

pub use self::csv::{CsvWriter, Group, RecordReader};
pub use self::samples::{RowStatus, SampleRow, SampleRows};

use anyhow::{bail, Context, Result};
use attitude::{Quat, Vec3};
use std::path::{Path, PathBuf};

/// The log files of a folder (`*.csv`, `*.csv.gz`), sorted by name: the one folder listing of
/// the project (folder mode of `run`, `eval --truth-dir`, the benches).
pub fn log_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.to_string_lossy();
            p.is_file() && (n.ends_with(".csv") || n.ends_with(".csv.gz"))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// The trial name of a log: its file name without `.csv.gz` / `.csv`
/// (`dir/02_slow.csv.gz` → `02_slow`). Estimates are matched to truths by it.
pub fn trial_name(p: &Path) -> String {
    let n = p
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for ext in [".csv.gz", ".csv"] {
        if let Some(s) = n.strip_suffix(ext) {
            return s.to_string();
        }
    }
    n
}

/// The kind of a [`RowProblem`]: what the status column and the summary call it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ProblemKind {
    /// The row has another number of cells than the header: no value of it is used.
    RowInvalid,
    /// The time is missing, not a number, or does not increase.
    DtInvalid,
    /// A cell of this group is not a number: the group's value is missing in this row.
    CellInvalid(Group),
}

impl ProblemKind {
    /// `row_invalid`, `dt_invalid`, `gyr_invalid`, `acc_invalid`, `mag_invalid`, `q_invalid`,
    /// `dth_invalid`, `movement_invalid`, `vel_invalid`, `vel_sigma_invalid`, `pos_invalid`,
    /// `airspeed_invalid`, `gnss_delay_invalid`.
    pub fn as_str(self) -> &'static str {
        match self {
            ProblemKind::RowInvalid => "row_invalid",
            ProblemKind::DtInvalid => "dt_invalid",
            ProblemKind::CellInvalid(g) => match g {
                Group::Gyr => "gyr_invalid",
                Group::Acc => "acc_invalid",
                Group::Mag => "mag_invalid",
                Group::Q => "q_invalid",
                Group::Dth => "dth_invalid",
                Group::Movement => "movement_invalid",
                Group::Vel => "vel_invalid",
                Group::VelSigma => "vel_sigma_invalid",
                Group::Pos => "pos_invalid",
                Group::Airspeed => "airspeed_invalid",
                Group::GnssDelay => "gnss_delay_invalid",
            },
        }
    }
}

/// One thing wrong with a data row (the row is still returned; see the crate's row rules).
/// Columns are 0-based positions.
#[derive(Clone, Debug, PartialEq)]
pub enum RowProblem {
    /// A cell that is neither a number nor empty / `NaN`.
    NotANumber {
        /// The group the cell belongs to.
        group: Group,
        /// Its column.
        column: usize,
        /// The cell's text.
        text: String,
    },
    /// A GNSS group (velocity, position) only partly filled, or a position outside WGS-84's
    /// range: the sample is missing in this row.
    Incomplete {
        /// The group.
        group: Group,
        /// Its first missing (or out-of-range) column.
        column: usize,
    },
    /// The row has `cells` cells, the header `expected`.
    CellCount {
        /// Cells in this row.
        cells: usize,
        /// Cells of the header (without one: of the first data row).
        expected: usize,
    },
    /// The time cell is empty, `NaN`, infinite or not a number.
    TimeMissing {
        /// The time column.
        column: usize,
        /// The cell's text (empty when the cell is empty).
        text: String,
    },
    /// The time is not after the previous valid time.
    TimeNotIncreasing {
        /// The time column.
        column: usize,
        /// This row's time, s.
        t_s: f64,
        /// The previous valid time, s.
        prev_t_s: f64,
        /// The line of the previous valid time.
        prev_line: u64,
    },
}

impl RowProblem {
    /// Its kind.
    pub fn kind(&self) -> ProblemKind {
        match self {
            RowProblem::NotANumber { group, .. } | RowProblem::Incomplete { group, .. } => {
                ProblemKind::CellInvalid(*group)
            }
            RowProblem::CellCount { .. } => ProblemKind::RowInvalid,
            RowProblem::TimeMissing { .. } | RowProblem::TimeNotIncreasing { .. } => {
                ProblemKind::DtInvalid
            }
        }
    }

    /// The 0-based column it is about (for a wrong cell count: the first missing or extra
    /// cell).
    pub fn column(&self) -> Option<usize> {
        match self {
            RowProblem::NotANumber { column, .. }
            | RowProblem::Incomplete { column, .. }
            | RowProblem::TimeMissing { column, .. }
            | RowProblem::TimeNotIncreasing { column, .. } => Some(*column),
            RowProblem::CellCount { cells, expected } => Some(*cells.min(expected)),
        }
    }

    /// A sentence for messages; `header` names the columns (may be empty).
    pub fn describe(&self, header: &[String]) -> String {
        let col = |i: usize| match header.get(i) {
            Some(h) => format!("column {} ('{h}')", i + 1),
            None => format!("column {}", i + 1),
        };
        match self {
            RowProblem::NotANumber { column, text, .. } => {
                format!("{}: '{text}' is not a number", col(*column))
            }
            RowProblem::Incomplete { column, group } => format!(
                "{}: the {} sample is incomplete or out of range (the sample is missing in \
                 this row)",
                col(*column),
                group.as_str()
            ),
            RowProblem::CellCount { cells, expected } => {
                format!("the row has {cells} cells, the header {expected}")
            }
            RowProblem::TimeMissing { column, text } if text.is_empty() => {
                format!("{}: the time is missing", col(*column))
            }
            RowProblem::TimeMissing { column, text } => {
                format!("{}: time '{text}' is not a finite number", col(*column))
            }
            RowProblem::TimeNotIncreasing {
                column,
                t_s,
                prev_t_s,
                prev_line,
            } => format!(
                "{}: time {t_s} s is not after {prev_t_s} s on line {prev_line}: \
                 time must be strictly increasing",
                col(*column)
            ),
        }
    }
}

/// How many rows had each kind of problem, with the first line numbers of each: the summary a
/// reader keeps ([`RecordReader::problems`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ProblemCounts {
    /// Rows with at least one problem.
    pub rows: u64,
    /// Per kind (in [`ProblemKind`] order): rows with it, and its first
    /// [`ProblemCounts::FIRST_LINES`] line numbers.
    pub kinds: std::collections::BTreeMap<ProblemKind, (u64, Vec<u64>)>,
    /// What the reader noted about the file as a whole: a gzip stream cut short (where, and
    /// how many lines were read before the cut).
    pub notes: Vec<String>,
}

impl ProblemCounts {
    /// How many line numbers are kept per kind.
    pub const FIRST_LINES: usize = 5;

    /// Counts the problems of one record (each kind once per row).
    pub fn add(&mut self, r: &Record) {
        if r.problems.is_empty() {
            return;
        }
        self.rows += 1;
        let mut seen: Vec<ProblemKind> = Vec::new();
        for p in &r.problems {
            let k = p.kind();
            if seen.contains(&k) {
                continue;
            }
            seen.push(k);
            let (n, lines) = self.kinds.entry(k).or_default();
            *n += 1;
            if lines.len() < Self::FIRST_LINES {
                lines.push(r.line);
            }
        }
    }

    /// Rows that had a problem of this kind.
    pub fn count(&self, k: ProblemKind) -> u64 {
        self.kinds.get(&k).map_or(0, |(n, _)| *n)
    }

    /// No row had a problem, and nothing was noted.
    pub fn is_empty(&self) -> bool {
        self.rows == 0 && self.notes.is_empty()
    }

    /// `3 rows with problems, all kept: row_invalid 1 (line 7), dt_invalid 2 (lines 9, 12)`.
    pub fn describe(&self) -> String {
        let parts: Vec<String> = self
            .kinds
            .iter()
            .map(|(k, (n, lines))| {
                let l: Vec<String> = lines.iter().map(u64::to_string).collect();
                let more = if *n as usize > lines.len() {
                    ", …"
                } else {
                    ""
                };
                let s = if lines.len() == 1 { "" } else { "s" };
                format!("{} {n} (line{s} {}{more})", k.as_str(), l.join(", "))
            })
            .collect();
        let rows = format!(
            "{} row(s) with problems, all kept: {}",
            self.rows,
            parts.join(", ")
        );
        match (self.rows, self.notes.is_empty()) {
            (_, true) => rows,
            (0, false) => self.notes.join("; "),
            _ => format!("{rows}; {}", self.notes.join("; ")),
        }
    }
}

/// One way to name a column: by header name, or by 0-based position.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ColSpec {
    /// A header name (exact, after trimming spaces).
    Name(String),
    /// A 0-based position.
    Index(usize),
}

impl ColSpec {
    fn parse(s: &str) -> Self {
        let s = s.trim();
        match s.parse::<usize>() {
            Ok(i) => ColSpec::Index(i),
            Err(_) => ColSpec::Name(s.to_string()),
        }
    }
}

impl std::fmt::Display for ColSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ColSpec::Name(n) => write!(f, "'{n}'"),
            ColSpec::Index(i) => write!(f, "#{i}"),
        }
    }
}

/// Parses `a,b,c` into `n` column specs (names or 0-based positions).
pub fn parse_cols(s: &str, n: usize) -> Result<Vec<ColSpec>> {
    let v: Vec<ColSpec> = s.split(',').map(ColSpec::parse).collect();
    if v.len() != n {
        bail!(
            "expected {n} comma-separated column names or positions, got {} in '{s}'",
            v.len()
        );
    }
    Ok(v)
}

/// Gyro input unit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum GyrUnit {
    /// rad/s (FORMAT.md).
    #[default]
    #[cfg_attr(feature = "clap", value(name = "rad/s"))]
    RadS,
    /// deg/s.
    #[cfg_attr(feature = "clap", value(name = "deg/s"))]
    DegS,
}

/// Accelerometer input unit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum AccUnit {
    /// m/s² (FORMAT.md).
    #[default]
    #[cfg_attr(feature = "clap", value(name = "m/s2"))]
    MS2,
    /// Standard gravity g = 9.80665 m/s².
    #[cfg_attr(feature = "clap", value(name = "g"))]
    G,
}

/// Magnetometer input unit. The field is read into µT (FORMAT.md's unit, the one the flight-log
/// readers convert to); the filters use only its direction and the relative changes of its norm
/// and dip, but `calibrate`'s offsets, the robust filter's field-norm figures on stderr and
/// `SensorLimits::mag_full_scale` are in µT after this scale.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum MagUnit {
    /// Microtesla (FORMAT.md; also written `µT`).
    #[default]
    #[cfg_attr(feature = "clap", value(name = "uT", alias = "µT"))]
    MicroTesla,
    /// Millitesla (1 mT = 1000 µT).
    #[cfg_attr(feature = "clap", value(name = "mT"))]
    MilliTesla,
    /// Nanotesla (1 nT = 0.001 µT; geophysical magnetometers, the WMM's tables).
    #[cfg_attr(feature = "clap", value(name = "nT"))]
    NanoTesla,
    /// Gauss (1 G = 100 µT; e.g. HMC5883L/LSM303 datasheets).
    #[cfg_attr(feature = "clap", value(name = "G"))]
    Gauss,
    /// Milligauss (1 mG = 0.1 µT; MAVLink's `RAW_IMU`/`SCALED_IMU` magnetometer fields).
    #[cfg_attr(feature = "clap", value(name = "mG"))]
    MilliGauss,
}

impl MagUnit {
    /// The scale from this unit to µT.
    pub fn to_micro_tesla(self) -> f64 {
        match self {
            MagUnit::MicroTesla => 1.0,
            MagUnit::MilliTesla => 1e3,
            MagUnit::NanoTesla => 1e-3,
            MagUnit::Gauss => 100.0,
            MagUnit::MilliGauss => 0.1,
        }
    }

    /// The unit from its name on the command line (`uT` or `µT`, `mT`, `nT`, `G`, `mG`; the
    /// Python keyword `mag_unit` takes the same names).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "uT" | "µT" => MagUnit::MicroTesla,
            "mT" => MagUnit::MilliTesla,
            "nT" => MagUnit::NanoTesla,
            "G" => MagUnit::Gauss,
            "mG" => MagUnit::MilliGauss,
            _ => return None,
        })
    }
}

/// Time column unit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TimeUnit {
    /// Seconds (FORMAT.md).
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
}

/// How to read a user's log: column names/positions, units, time base. Shared by all subcommands
/// that read IMU logs (for `eval`, they apply to the `--truth` file).
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct InputOptions {
    /// Time column (name or 0-based position) [default: t].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "COL", help_heading = "Input format")
    )]
    pub col_t: Option<String>,
    /// Gyro columns x,y,z (names or 0-based positions) [default: gyr_x,gyr_y,gyr_z].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "X,Y,Z", help_heading = "Input format")
    )]
    pub col_gyr: Option<String>,
    /// Accelerometer columns x,y,z [default: acc_x,acc_y,acc_z].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "X,Y,Z", help_heading = "Input format")
    )]
    pub col_acc: Option<String>,
    /// Magnetometer columns x,y,z [default: mag_x,mag_y,mag_z, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "X,Y,Z", help_heading = "Input format")
    )]
    pub col_mag: Option<String>,
    /// Ground-truth quaternion columns in the order w,x,y,z [default: q_w,q_x,q_y,q_z, optional].
    /// For an x,y,z,w file give the columns in w,x,y,z order, e.g. `--col-q qw,qx,qy,qz`.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "W,X,Y,Z", help_heading = "Input format")
    )]
    pub col_q: Option<String>,
    /// Angle-increment columns x,y,z, rad [default: dth_x,dth_y,dth_z, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "X,Y,Z", help_heading = "Input format")
    )]
    pub col_dth: Option<String>,
    /// GNSS velocity columns east,north,up, m/s, valid at the row's time [default:
    /// vel_e,vel_n,vel_u, optional; empty on rows without a new sample].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "E,N,U", help_heading = "Input format")
    )]
    pub col_vel: Option<String>,
    /// GNSS position columns latitude,longitude (WGS-84 degrees),height above the ellipsoid
    /// (m) [default: lat_deg,lon_deg,alt_m, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "LAT,LON,ALT", help_heading = "Input format")
    )]
    pub col_pos: Option<String>,
    /// The receiver's 1σ speed accuracy column, m/s [default: vel_sigma_m_s, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "COL", help_heading = "Input format")
    )]
    pub col_vel_sigma: Option<String>,
    /// True airspeed column (along body x, m/s) [default: airspeed_m_s, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "COL", help_heading = "Input format")
    )]
    pub col_airspeed: Option<String>,
    /// Movement-mask column (1 = evaluated) [default: movement, optional].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "COL", help_heading = "Input format")
    )]
    pub col_movement: Option<String>,
    /// Gyro unit in the file.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_enum, default_value_t, help_heading = "Input format")
    )]
    pub gyr_unit: GyrUnit,
    /// Accelerometer unit in the file.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_enum, default_value_t, help_heading = "Input format")
    )]
    pub acc_unit: AccUnit,
    /// Magnetometer unit in the file (read into µT).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_enum, default_value_t, help_heading = "Input format")
    )]
    pub mag_unit: MagUnit,
    /// Time unit in the file.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_enum, default_value_t, help_heading = "Input format")
    )]
    pub time_unit: TimeUnit,
    /// Ignore the time column: sample k (0-based data row) is at t = k / RATE_HZ seconds.
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "RATE_HZ", help_heading = "Input format")
    )]
    pub rate_hz: Option<f64>,
    /// The file has no header line: columns are positions (defaults t=0, gyr=1,2,3,
    /// acc=4,5,6; mag, q, dth and movement only when given with --col-*).
    #[cfg_attr(feature = "clap", arg(long, help_heading = "Input format"))]
    pub no_header: bool,
    /// Refuse the file at the first row problem (a cell that is not a number, a row with the
    /// wrong number of cells, a time that is missing or does not increase), naming file, line
    /// and column. Without it such rows are kept, flagged and summarized on stderr. Empty cells
    /// and `NaN` are missing values (FORMAT.md), not problems.
    #[cfg_attr(feature = "clap", arg(long, help_heading = "Input format"))]
    pub strict: bool,
}

impl InputOptions {
    /// The scale from the file's gyro unit to rad/s.
    pub fn gyr_scale(&self) -> f64 {
        match self.gyr_unit {
            GyrUnit::RadS => 1.0,
            GyrUnit::DegS => std::f64::consts::PI / 180.0,
        }
    }
    /// The scale from the file's accelerometer unit to m/s².
    pub fn acc_scale(&self) -> f64 {
        match self.acc_unit {
            AccUnit::MS2 => 1.0,
            AccUnit::G => 9.80665,
        }
    }
    /// The scale from the file's magnetometer unit to µT.
    pub fn mag_scale(&self) -> f64 {
        self.mag_unit.to_micro_tesla()
    }
    /// The scale from the file's time unit to seconds.
    pub fn time_scale(&self) -> f64 {
        match self.time_unit {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
        }
    }
}

/// One data row of an IMU log, in SI units. A group is `None` when its columns are absent from
/// the file, any of its cells in this row is empty, NaN or not a number, or the row is
/// `row_invalid`.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// 1-based line number in the file (for messages).
    pub line: u64,
    /// 0-based data-row index.
    pub index: u64,
    /// Time, seconds, as read (NaN when missing). Finite and strictly increasing over the rows
    /// that are not [`Record::row_status`] `row_invalid` / `dt_invalid`.
    pub t_s: f64,
    /// Angular rate, rad/s.
    pub gyr_rad_s: Option<Vec3<f64>>,
    /// Specific force, m/s².
    pub acc_m_s2: Option<Vec3<f64>>,
    /// Magnetic field, µT (after [`InputOptions::mag_unit`]).
    pub mag: Option<Vec3<f64>>,
    /// Ground-truth attitude `q_nav_body` (normalized; `None` also when the norm is ~0).
    pub q: Option<Quat<f64>>,
    /// Angle increment over the interval ending at this row, rad.
    pub dth_rad: Option<Vec3<f64>>,
    /// Movement mask (`cell != 0`).
    pub movement: Option<bool>,
    /// GNSS velocity, ENU, m/s (a new sample in this row, valid at its time).
    pub vel_enu_m_s: Option<Vec3<f64>>,
    /// The receiver's 1σ speed accuracy, m/s.
    pub vel_sigma_m_s: Option<f64>,
    /// GNSS position (WGS-84).
    pub pos: Option<attitude::geo::Geodetic>,
    /// True airspeed along body x, m/s.
    pub airspeed_m_s: Option<f64>,
    /// The GNSS sample's latency (`gnss_delay_s`), s.
    pub gnss_delay_s: Option<f64>,
    /// What is wrong with this row (empty for a clean row); see the crate's row rules.
    pub problems: Vec<RowProblem>,
}

impl Record {
    /// The row as a whole: [`RowStatus::RowInvalid`] (no value usable),
    /// [`RowStatus::DtInvalid`] (no usable time), else [`RowStatus::Ok`] (cells may still be
    /// missing).
    pub fn row_status(&self) -> RowStatus {
        let has = |k| self.problems.iter().any(|p| p.kind() == k);
        if has(ProblemKind::RowInvalid) {
            RowStatus::RowInvalid
        } else if has(ProblemKind::DtInvalid) {
            RowStatus::DtInvalid
        } else {
            RowStatus::Ok
        }
    }
}

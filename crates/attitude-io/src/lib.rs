//! Reading IMU logs row by row, and writing result CSVs: the one log reader of the project,
//! shared by the `attitude` CLI, the benches and the language bindings.
//!
//! Formats: CSV in `FORMAT.md`'s layout (`.csv`, `.csv.gz`, gzip found by content).
//!
//! With the `clap` feature, [`InputOptions`] and the unit enums derive the command-line
//! arguments of the CLI (`--col-gyr`, `--gyr-unit`, …); without it they are plain structs.
//!
//! The default input format is `FORMAT.md` (columns found by name, extra columns ignored);
//! [`InputOptions`] adapts to other logs: column names or 0-based positions, units, time base.
//! A missing value (empty field or `NaN`) never is a parse error: the affected group of columns
//! is `None` in that [`Record`]. Malformed input (a cell that is not a number, a missing required
//! column, time not strictly increasing) is an error naming the file and the line.

pub mod csv;

pub use self::csv::{CsvWriter, Group, RecordReader};

use anyhow::{bail, Result};
use attitude::{Quat, Vec3};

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
/// the file or any of its cells in this row is empty or NaN.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// 1-based line number in the file (for messages).
    pub line: u64,
    /// 0-based data-row index.
    pub index: u64,
    /// Time, seconds (strictly increasing; always finite).
    pub t_s: f64,
    /// Angular rate, rad/s.
    pub gyr_rad_s: Option<Vec3<f64>>,
    /// Specific force, m/s².
    pub acc_m_s2: Option<Vec3<f64>>,
    /// Magnetic field (file unit).
    pub mag: Option<Vec3<f64>>,
    /// Ground-truth attitude `q_nav_body` (normalized; `None` also when the norm is ~0).
    pub q: Option<Quat<f64>>,
    /// Angle increment over the interval ending at this row, rad.
    pub dth_rad: Option<Vec3<f64>>,
    /// Movement mask (`cell != 0`).
    pub movement: Option<bool>,
}

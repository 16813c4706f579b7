//! `attitude calibrate LOG -o calib.toml`: the calibrations the log allows (the fits are in
//! [`crate::io::calib`]).

use crate::cli::CalibrateArgs;
use crate::io::calib::{calibrate, CalibInput};
use crate::io::log::FlightLog;
use anyhow::{bail, Context, Result};

/// A log's IMU series for the subcommands that analyse the raw samples (`calibrate`, `noise`):
/// times, rates, specific forces (NaN where a CSV row has none) and the magnetometer samples.
/// A CSV is read with the row rules; its rows without a valid time are left out (said on
/// stderr).
pub(crate) struct ImuSeries {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Rates, rad/s.
    pub gyr_rad_s: Vec<attitude::Vec3<f64>>,
    /// Specific forces, m/s².
    pub acc_m_s2: Vec<attitude::Vec3<f64>>,
    /// Magnetometer samples, µT (at their own times in a flight log, on their rows in a CSV).
    pub mag_ut: Vec<attitude::Vec3<f64>>,
}

/// Reads `input` (a flight log, found by content, or a CSV) into an [`ImuSeries`].
pub(crate) fn read_imu_series(
    input: &std::path::Path,
    input_opts: &crate::io::InputOptions,
    log_opts: &crate::io::log::LogOptions,
) -> Result<ImuSeries> {
    if crate::io::log::is_flight_log(input) {
        let log = FlightLog::open(input, log_opts)?;
        return Ok(ImuSeries {
            t_s: log.imu.iter().map(|r| r.t_s).collect(),
            gyr_rad_s: log.imu.iter().map(|r| r.gyr_rad_s).collect(),
            acc_m_s2: log.imu.iter().map(|r| r.acc_m_s2).collect(),
            mag_ut: log.mag.iter().map(|r| r.mag_ut).collect(),
        });
    }
    let (rows, problems) = crate::io::SampleRows::read_all(input, input_opts, false)?;
    if !problems.is_empty() {
        eprintln!(
            "{}: {}; rows without a valid time are not used",
            input.display(),
            problems.describe()
        );
    }
    let rows: Vec<_> = rows
        .into_iter()
        .filter(|r| r.row == crate::io::RowStatus::Ok)
        .collect();
    let nan = attitude::Vec3::repeat(f64::NAN);
    Ok(ImuSeries {
        t_s: rows.iter().map(|r| r.t_s).collect(),
        gyr_rad_s: rows.iter().map(|r| r.sample.gyr_rad_s).collect(),
        acc_m_s2: rows
            .iter()
            .map(|r| r.sample.acc_m_s2.unwrap_or(nan))
            .collect(),
        mag_ut: rows.iter().filter_map(|r| r.sample.mag).collect(),
    })
}

/// Runs `attitude calibrate`.
pub fn run(a: &CalibrateArgs) -> Result<()> {
    let s = read_imu_series(&a.input, &a.input_opts, &a.log_opts)?;
    let (t, g, acc, mag) = (s.t_s, s.gyr_rad_s, s.acc_m_s2, s.mag_ut);
    let (cal, rep) = calibrate(&CalibInput {
        t_s: &t,
        gyr_rad_s: &g,
        acc_m_s2: &acc,
        mag_ut: &mag,
    });
    for (sec, lines) in [("gyr", &rep.gyr), ("mag", &rep.mag), ("acc", &rep.acc)] {
        for l in lines {
            eprintln!("{}: [{sec}] {l}", a.input.display());
        }
    }
    if cal.gyr.is_none() && cal.mag.is_none() && cal.acc.is_none() {
        bail!(
            "{}: nothing could be calibrated (reasons above)",
            a.input.display()
        );
    }
    std::fs::write(&a.output, cal.to_toml(&rep))
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}

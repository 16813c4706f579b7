//! `attitude calibrate LOG -o calib.toml`: the calibrations the log allows (the fits are in
//! [`crate::io::calib`]).

use crate::cli::CalibrateArgs;
use crate::io::calib::{calibrate, CalibInput};
use crate::io::log::FlightLog;
use anyhow::{bail, Context, Result};

/// Runs `attitude calibrate`.
pub fn run(a: &CalibrateArgs) -> Result<()> {
    let (t, g, acc, mag) = if super::logs::is_flight_log(&a.input) {
        let log = FlightLog::open(&a.input, &a.log_opts)?;
        (
            log.imu.iter().map(|r| r.t_s).collect::<Vec<_>>(),
            log.imu.iter().map(|r| r.gyr_rad_s).collect::<Vec<_>>(),
            log.imu.iter().map(|r| r.acc_m_s2).collect::<Vec<_>>(),
            log.mag.iter().map(|r| r.mag_ut).collect::<Vec<_>>(),
        )
    } else {
        let (rows, problems) = crate::io::SampleRows::read_all(&a.input, &a.input_opts, false)?;
        if !problems.is_empty() {
            eprintln!(
                "{}: {}; rows without a valid time are not used",
                a.input.display(),
                problems.describe()
            );
        }
        let rows: Vec<_> = rows
            .into_iter()
            .filter(|r| r.row == crate::io::RowStatus::Ok)
            .collect();
        let nan = attitude::Vec3::repeat(f64::NAN);
        (
            rows.iter().map(|r| r.t_s).collect(),
            rows.iter().map(|r| r.sample.gyr_rad_s).collect(),
            rows.iter()
                .map(|r| r.sample.acc_m_s2.unwrap_or(nan))
                .collect(),
            rows.iter().filter_map(|r| r.sample.mag).collect(),
        )
    };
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

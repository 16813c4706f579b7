//! `attitude export LOG -o samples.csv`: a flight log's IMU and magnetometer samples as a
//! FORMAT.md CSV (after the frame and unit conversion), for tools that read CSV (the Python
//! peers in `bench/logs.sh`, spreadsheets).

use crate::cli::ExportArgs;
use crate::io::log::{Event, FlightLog};
use crate::io::CsvWriter;
use anyhow::Result;

/// The columns of `attitude export`.
pub const EXPORT_HEADER: [&str; 10] = [
    "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
];

/// Runs `attitude export`: one row per IMU sample; a magnetometer sample is written on the first
/// IMU row at or after its time (`NaN` on rows without a new one), so a reader that needs one
/// rate gets each magnetometer sample once. Two magnetometer samples within one IMU interval
/// cannot share a row: the earlier is left out, and counted on stderr.
pub fn run(a: &ExportArgs) -> Result<()> {
    let log = FlightLog::open(&a.input, &a.log_opts)?;
    let mut w = CsvWriter::create(&a.output, &EXPORT_HEADER)?;
    let mut mag = None;
    let (mut written, mut replaced) = (0usize, 0usize);
    // Magnetometer samples after the last IMU sample have no row.
    let mut after_last = 0usize;
    let mut rows = 0usize;
    for ev in log.events() {
        match ev {
            Event::Mag(m) => {
                if mag.replace(log.mag[m].mag_ut).is_some() {
                    replaced += 1;
                }
                if log.mag[m].t_s > log.imu.last().map_or(f64::INFINITY, |r| r.t_s) {
                    after_last += 1;
                }
            }
            Event::Imu(i) => {
                let r = &log.imu[i];
                let m = match mag.take() {
                    Some(m) => {
                        written += 1;
                        m
                    }
                    None => attitude::Vec3::repeat(f64::NAN),
                };
                w.write_row(&[
                    r.t_s,
                    r.gyr_rad_s.x,
                    r.gyr_rad_s.y,
                    r.gyr_rad_s.z,
                    r.acc_m_s2.x,
                    r.acc_m_s2.y,
                    r.acc_m_s2.z,
                    m.x,
                    m.y,
                    m.z,
                ])?;
                rows += 1;
            }
        }
    }
    w.finish()?;
    eprintln!(
        "{}: {rows} IMU rows ({}), {written} of {} magnetometer samples ({}) written; {replaced} \
         left out (a later one in the same IMU interval), {after_last} after the last IMU sample",
        a.output.display(),
        log.imu_source,
        log.mag.len(),
        log.mag_source.as_deref().unwrap_or("none")
    );
    Ok(())
}

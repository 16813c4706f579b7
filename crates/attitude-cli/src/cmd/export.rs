//! `attitude export LOG -o samples.csv`: a flight log's IMU, magnetometer, GNSS and airspeed
//! samples as a FORMAT.md CSV (after the frame and unit conversion), for tools that read CSV
//! (the Python peers in `bench/logs.sh`, spreadsheets).

use crate::cli::ExportArgs;
use crate::io::log::{Event, FlightLog, GnssRow};
use crate::io::CsvWriter;
use anyhow::Result;

/// The columns of `attitude export` (then [`EXPORT_GNSS_HEADER`] when the log has GNSS, and
/// `airspeed_m_s` when it has airspeed).
pub const EXPORT_HEADER: [&str; 10] = [
    "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
];

/// The GNSS columns of `attitude export` (FORMAT.md's, and `gnss_delay_s`: the sample's
/// latency, so that `attitude run` on the export gives the GNSS samples at their arrival as
/// on the log).
pub const EXPORT_GNSS_HEADER: [&str; 8] = [
    "vel_e",
    "vel_n",
    "vel_u",
    "vel_sigma_m_s",
    "lat_deg",
    "lon_deg",
    "alt_m",
    "gnss_delay_s",
];

/// One slower sensor's samples on the IMU rows: each on the first row at or after its time,
/// the earlier of two within one IMU interval left out and counted.
struct OnRows<'a, R> {
    rows: &'a [R],
    t: fn(&R) -> f64,
    next: usize,
    written: usize,
    replaced: usize,
}

impl<'a, R> OnRows<'a, R> {
    fn new(rows: &'a [R], t: fn(&R) -> f64) -> Self {
        Self {
            rows,
            t,
            next: 0,
            written: 0,
            replaced: 0,
        }
    }

    /// The sample for the IMU row at `t_s`: the last one at or before it not yet written.
    fn take(&mut self, t_s: f64) -> Option<&'a R> {
        let mut got = None;
        while let Some(r) = self.rows.get(self.next).filter(|r| (self.t)(r) <= t_s) {
            if got.replace(r).is_some() {
                self.replaced += 1;
            }
            self.next += 1;
        }
        self.written += usize::from(got.is_some());
        got
    }

    /// `N of M (source) written, N left out, N after the last IMU row`.
    fn describe(&self, what: &str, source: Option<&str>) -> String {
        format!(
            "{} of {} {what} samples ({}) written; {} left out (a later one in the same IMU \
             interval), {} after the last IMU sample",
            self.written,
            self.rows.len(),
            source.unwrap_or("none"),
            self.replaced,
            self.rows.len() - self.next
        )
    }
}

/// Runs `attitude export`: one row per IMU sample; a magnetometer, GNSS or airspeed sample is
/// written on the first IMU row at or after its time (GNSS: its time of validity; `NaN` / empty
/// on rows without a new one), so a reader that needs one rate gets each sample once. Two
/// samples of one sensor within one IMU interval cannot share a row: the earlier is left out,
/// and counted on stderr.
pub fn run(a: &ExportArgs) -> Result<()> {
    let log = FlightLog::open(&a.input, &a.log_opts)?;
    let (has_gnss, has_air) = (!log.gnss.is_empty(), !log.airspeed.is_empty());
    let mut header: Vec<&str> = EXPORT_HEADER.to_vec();
    if has_gnss {
        header.extend(EXPORT_GNSS_HEADER);
    }
    if has_air {
        header.push("airspeed_m_s");
    }
    let mut w = CsvWriter::create(&a.output, &header)?;
    let mut mag = None;
    let (mut written, mut replaced) = (0usize, 0usize);
    // Magnetometer samples after the last IMU sample have no row.
    let mut after_last = 0usize;
    let mut rows = 0usize;
    let mut gnss = OnRows::new(&log.gnss, |g: &GnssRow| g.t_s);
    let mut air = OnRows::new(&log.airspeed, |r| r.t_s);
    let mut cells: Vec<Option<f64>> = Vec::with_capacity(header.len());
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
                cells.clear();
                cells.push(Some(r.t_s));
                for v in [r.gyr_rad_s, r.acc_m_s2, m] {
                    cells.extend(v.iter().map(|x| Some(*x)));
                }
                if has_gnss {
                    let g = gnss.take(r.t_s);
                    let v = g.and_then(|g| g.vel_enu_m_s);
                    cells.extend([v.map(|v| v.x), v.map(|v| v.y), v.map(|v| v.z)]);
                    cells.push(g.and_then(|g| g.vel_sigma_m_s));
                    let p = g.and_then(|g| g.pos);
                    cells.extend([
                        p.map(|p| p.lat_deg),
                        p.map(|p| p.lon_deg),
                        p.map(|p| p.alt_m),
                    ]);
                    cells.push(g.map(GnssRow::delay_s));
                }
                if has_air {
                    cells.push(air.take(r.t_s).map(|a| a.airspeed_m_s));
                }
                // The magnetometer's missing cells are NaN (as before the GNSS columns), a
                // GNSS or airspeed cell without a new sample is empty (FORMAT.md).
                w.write_row_cells(&cells)?;
                rows += 1;
            }
            Event::Gnss(_) | Event::Airspeed(_) => {}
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
    if has_gnss {
        eprintln!("  {}", gnss.describe("GNSS", log.gnss_source.as_deref()));
    }
    if has_air {
        eprintln!(
            "  {}",
            air.describe("airspeed", log.airspeed_source.as_deref())
        );
    }
    Ok(())
}

//! Flight logs (PX4 ULog, ArduPilot DataFlash, ROS 2 bags) in `run`, `eval` and `plot`: the
//! filter fed with the magnetometer at its own time stamps, and the comparison with the log's
//! reference attitude (ground truth or onboard estimate), declination and estimator resets
//! handled.

use super::run::{smoother_params, RunSummary, RUN_HEADER};
use crate::io::calib::Calibration;
use crate::io::eval::{evaluate_reference, RefComparison};
use crate::io::log::estimate as log_estimate;
use crate::io::log::{magnetic_to_true, FlightLog};
use crate::io::CsvWriter;
use crate::registry::{self, FilterName, Tuning};
use anyhow::{bail, Result};
use attitude::filter::robust::Robust;
use attitude::filter::Status;
use attitude::Quat;
use std::path::Path;

/// Whether `path` is a flight log (by content), not a CSV.
pub fn is_flight_log(path: &Path) -> bool {
    crate::io::log::detect(path).is_ok_and(|f| f != crate::io::log::LogFormat::Csv)
}

/// The filter's output over a flight log: one attitude per IMU sample.
#[derive(Clone, Debug, Default)]
pub struct LogEstimate {
    /// IMU sample times, s.
    pub t_s: Vec<f64>,
    /// `q_enu_flu` after each IMU sample (magnetic north).
    pub q_nav_body: Vec<Quat<f64>>,
    /// Status of each row: the IMU sample's, with those of the magnetometer updates since the
    /// previous row.
    pub status: Vec<Status>,
    /// The filter's 1σ of inclination and heading after each row (rad; after the magnetometer
    /// updates folded into the row), `None` for a filter that does not model it
    /// ([`attitude::filter::OrientationFilter::sigma_tilt_heading_rad`]: Mahony, Madgwick).
    pub sigma_rad: Vec<Option<(f64, f64)>>,
    /// Counts over the IMU rows.
    pub imu: RunSummary,
    /// Counts over the magnetometer updates (each one its own update).
    pub mag: RunSummary,
}

/// Runs `filter` over a flight log, the magnetometer as separate updates at its own time
/// stamps for the robust filter ([`crate::io::log::estimate::estimate_robust`]: `update_mag(m,
/// dt_mag)` with `dt_mag` the time since the previous magnetometer sample; a sample before the
/// first accelerometer update is applied right after that update); Madgwick and Mahony take
/// one sample with all sensors, so there the magnetometer sample is given with the next IMU
/// sample ([`crate::io::log::estimate::estimate_per_row`]: at most one IMU interval late; a
/// second magnetometer sample within one IMU interval replaces the first and is counted as
/// `mag` in the summary all the same). `calib` is applied to every sample first. The filter
/// loops live in `attitude-io` so that Python's `attitude.run_log` runs the same code.
pub fn estimate(
    log: &FlightLog,
    filter: FilterName,
    tuning: &Tuning,
    calib: Option<&Calibration>,
) -> Result<LogEstimate> {
    let log = calibrated_log(log, calib);
    let log = &*log;
    let use_mag = !tuning.no_mag;
    let e = if filter.resolve() == FilterName::Robust {
        let f = Robust::<f64>::new(registry::robust_params::<f64>(tuning)?)
            .map_err(|e| anyhow::anyhow!("robust: {e}"))?;
        log_estimate::estimate_robust(log, f, use_mag)
    } else {
        let mut f = registry::build::<f64>(filter, tuning)?;
        log_estimate::estimate_per_row(log, f.as_mut(), use_mag)
    };
    let mut out = LogEstimate {
        t_s: e.t_s,
        q_nav_body: e.q_nav_body,
        status: e.status,
        sigma_rad: e.sigma_rad,
        ..LogEstimate::default()
    };
    for st in &out.status {
        tally(&mut out.imu, *st);
    }
    for st in &e.mag_status {
        tally(&mut out.mag, *st);
    }
    Ok(out)
}

/// `log` with `calib` applied to every gyro, accelerometer and magnetometer sample (a copy), or
/// `log` itself without a calibration.
pub fn calibrated_log<'a>(
    log: &'a FlightLog,
    calib: Option<&Calibration>,
) -> std::borrow::Cow<'a, FlightLog> {
    let Some(c) = calib else {
        return std::borrow::Cow::Borrowed(log);
    };
    let mut l = log.clone();
    for r in &mut l.imu {
        r.gyr_rad_s = c.gyr(&r.gyr_rad_s);
        r.acc_m_s2 = c.acc(&r.acc_m_s2);
    }
    for m in &mut l.mag {
        m.mag_ut = c.mag(&m.mag_ut);
    }
    std::borrow::Cow::Owned(l)
}

/// Counts one row (or magnetometer update) in and out with its status flags.
fn tally(s: &mut RunSummary, st: Status) {
    s.rows_in += 1;
    s.rows_out += 1;
    s.count(st);
}

/// `attitude run LOG -o OUT`: writes one row per IMU sample (RUN_HEADER columns).
pub fn run_log(a: &crate::cli::RunArgs, input: &Path, out: &Path) -> Result<RunSummary> {
    if a.offline && a.filter.resolve() != FilterName::Robust {
        bail!(
            "--offline is available for the robust filter (the default), not {}",
            a.filter.as_str()
        );
    }
    let log = FlightLog::open(input, &a.log_opts)?;
    for n in &log.notes {
        eprintln!("{}: {n}", input.display());
    }
    let calib = match &a.calibration {
        Some(p) => Some(Calibration::load(p)?),
        None => None,
    };
    if a.offline {
        return run_log_offline(a, &log, calib.as_ref(), out);
    }
    let est = estimate(&log, a.filter, &a.tuning, calib.as_ref())?;
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    // The filter's σ after the row (robust); NaN where the filter has none (Mahony, Madgwick),
    // as `run` on a CSV writes. `attitude.run_log` (Python) gives the same rows.
    let LogEstimate {
        t_s,
        q_nav_body,
        status,
        sigma_rad,
        imu,
        mag,
    } = est;
    let n_rows = t_s.len();
    let lib = log_estimate::LogEstimate {
        t_s,
        q_nav_body,
        status,
        sigma_rad,
        mag_status: vec![],
    };
    for (row, st) in log_estimate::output_rows(&lib, a.nav.into()) {
        w.write_row_text(&row, &st.to_string())?;
    }
    w.finish()?;
    let mag = if a.tuning.no_mag {
        "not used (--no-mag)".to_string()
    } else {
        let d = mag.describe();
        format!(
            "separate updates: {}",
            d.split_once("; ").map_or("", |p| p.1)
        )
    };
    eprintln!(
        "{}: {} IMU samples ({}) → {} rows; {} magnetometer samples ({}) {mag}",
        input.display(),
        log.imu.len(),
        log.imu_source,
        n_rows,
        log.mag.len(),
        log.mag_source.as_deref().unwrap_or("none"),
    );
    Ok(imu)
}

/// `attitude run LOG --offline -o OUT`: the whole-log smoother
/// ([`attitude::filter::smoother::smooth_log`], docs/offline.md) over the log's IMU rows. The
/// smoother takes one sample per row, so each magnetometer sample is given with the next IMU
/// row ([`log_estimate::samples_on_imu_rows`]: at most one IMU interval late, the CSV path's
/// `mag` on the IMU rows); the magnetometer latency the smoother measures from the log (unless
/// `--mag-delay-s`) then includes that wait. Same columns as online, the smoother's σ.
fn run_log_offline(
    a: &crate::cli::RunArgs,
    log: &FlightLog,
    calib: Option<&Calibration>,
    out: &Path,
) -> Result<RunSummary> {
    let log = calibrated_log(log, calib);
    let log = &*log;
    let input = &log.path;
    let use_mag = !a.tuning.no_mag;
    let (est, mag_delay_s) = log_estimate::estimate_offline(
        log,
        &smoother_params(a)?,
        registry::robust_params::<f64>(&a.tuning)?,
        use_mag,
        a.tuning.mag_delay_s.is_none(),
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(d) = mag_delay_s {
        eprintln!(
            "{}: magnetometer latency estimated from the log: {:.1} ms",
            input.display(),
            d * 1e3
        );
    }
    let n = est.t_s.len();
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    let mut summary = RunSummary::default();
    for (row, st) in log_estimate::output_rows(&est, a.nav.into()) {
        w.write_row_text(&row, &st.to_string())?;
        tally(&mut summary, st);
    }
    w.finish()?;
    let with_mag = if use_mag {
        log_estimate::samples_on_imu_rows(log, true)
            .iter()
            .filter(|s| s.mag.is_some())
            .count()
    } else {
        0
    };
    let mag = if a.tuning.no_mag {
        "not used (--no-mag)".to_string()
    } else {
        format!("{with_mag} given with the next IMU row (offline smoother)")
    };
    eprintln!(
        "{}: {} IMU samples ({}) → {} rows; {} magnetometer samples ({}) {mag}",
        input.display(),
        log.imu.len(),
        log.imu_source,
        n,
        log.mag.len(),
        log.mag_source.as_deref().unwrap_or("none"),
    );
    Ok(summary)
}

/// The report of a comparison: `eval`'s table, then the reference, declination, resets and the
/// heading per segment.
pub fn report(c: &RefComparison, t_origin_s: f64) -> String {
    let mut s = super::eval::table(&c.result);
    s += &format!("reference: {} ({})\n", c.source, c.kind.as_str());
    match &c.declination {
        Some((d, src)) => {
            s += &format!(
                "declination: {:.3}° applied to the estimate ({src})\n",
                d.to_degrees()
            )
        }
        None => s += "declination: none applied\n",
    }
    if c.resets.is_empty() {
        s += "onboard resets: none found\n";
    }
    for r in &c.resets {
        s += &format!(
            "onboard reset: t = {:.3} s ({:.3} s into the log), {:.1}° ({})\n",
            r.t_s,
            r.t_s - t_origin_s,
            r.angle_rad.to_degrees(),
            r.source
        );
    }
    s += "heading per segment between resets (degrees):\n";
    s += &format!(
        "{:>9} {:>9} {:>8} {:>11} {:>9} {:>16}\n",
        "from s", "to s", "samples", "RMSE as is", "offset", "RMSE offset-free"
    );
    for g in &c.segments {
        s += &format!(
            "{:>9.3} {:>9.3} {:>8} {:>11.3} {:>9.3} {:>16.3}\n",
            g.t0_s.max(t_origin_s) - t_origin_s,
            g.t1_s - t_origin_s,
            g.heading.count(),
            g.heading.rmse().unwrap_or(f64::NAN).to_degrees(),
            g.offset_rad.to_degrees(),
            g.heading_offset_removed
                .rmse()
                .unwrap_or(f64::NAN)
                .to_degrees()
        );
    }
    s
}

/// `attitude eval LOG` (the default filter run on the log) or `attitude eval EST --truth LOG`.
pub fn eval(a: &crate::cli::EvalArgs, log_path: &Path, est: Option<&Path>) -> Result<()> {
    let log = FlightLog::open(log_path, &a.log_opts)?;
    let (t, q, name) = match est {
        Some(p) => {
            let tr = super::plot::read_track(p, &Default::default())?;
            (tr.t_s, tr.q_nav_body, p.to_path_buf())
        }
        None => {
            let e = estimate(&log, FilterName::Default, &Tuning::default(), None)?;
            (e.t_s, e.q_nav_body, log_path.to_path_buf())
        }
    };
    let c = evaluate_reference(&log, &t, &q, &name, a.mode, a.declination_deg)?;
    let origin = log.imu.first().map_or(0.0, |r| r.t_s);
    use std::io::Write;
    let text = if a.csv {
        // The same columns as `eval --csv`; the reset segments are in the table form only.
        format!(
            "{}\n{}\n",
            super::eval::CSV_HEADER.join(","),
            super::eval::csv_row(&crate::io::trial_name(&name), &c.result)
        )
    } else {
        report(&c, origin)
    };
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

/// The reference of a log as a plot track.
pub fn reference_track(log: &FlightLog) -> Result<crate::plot::Track> {
    let Some(r) = &log.reference else {
        bail!("{}: the log has no reference attitude", log.path.display());
    };
    Ok(crate::plot::Track {
        name: format!("{} ({})", r.source, r.kind.as_str()),
        t_s: r.rows.iter().map(|r| r.t_s).collect(),
        q_nav_body: r.rows.iter().map(|r| r.q_nav_body).collect(),
    })
}

/// `attitude plot LOG [EST…] -o OUT`: the log's reference as the truth; without estimates, the
/// default filter's estimate on the log (declination applied, as `eval` does).
pub fn plot(a: &crate::cli::PlotArgs) -> Result<()> {
    let log = FlightLog::open(&a.input, &a.log_opts)?;
    let truth = reference_track(&log)?;
    let mut estimates = vec![];
    for e in &a.estimates {
        estimates.push(super::plot::read_track(e, &Default::default())?);
    }
    if estimates.is_empty() {
        let e = estimate(&log, FilterName::Default, &Tuning::default(), None)?;
        let d = log.declination.as_ref().map_or(0.0, |d| d.0);
        estimates.push(crate::plot::Track {
            name: "default filter".into(),
            t_s: e.t_s,
            q_nav_body: e
                .q_nav_body
                .iter()
                .map(|q| magnetic_to_true(q, d))
                .collect(),
        });
    }
    let title = a
        .title
        .clone()
        .unwrap_or_else(|| crate::io::trial_name(&a.input));
    crate::plot::plot_attitude(Some(&truth), &estimates, &a.output, &title)?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}

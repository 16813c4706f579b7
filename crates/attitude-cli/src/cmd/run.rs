//! `attitude run`: an orientation filter over IMU logs, one output row per input row.

use crate::cli::RunArgs;
use crate::io::{log_files, CsvWriter, ProblemCounts, RowStatus, SampleRows};
use crate::registry::{self, FilterName};
use anyhow::{bail, Context, Result};
use attitude::filter::{OrientationFilter, Status};
use attitude::rotation::frames::{convert_nav, NavFrame};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The columns of `attitude run`'s output.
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

/// A row of `RUN_HEADER` without the status: the attitude and its 1σ (NaN when the filter
/// does not model it).
pub(crate) fn run_row(
    t_s: f64,
    q: &attitude::Quat<f64>,
    sigma_rad: Option<(f64, f64)>,
) -> [f64; 10] {
    let a = super::quat_row(t_s, q);
    let (st, sh) = sigma_rad.unwrap_or((f64::NAN, f64::NAN));
    [
        a[0],
        a[1],
        a[2],
        a[3],
        a[4],
        a[5],
        a[6],
        a[7],
        st.to_degrees(),
        sh.to_degrees(),
    ]
}

/// What one run did, for the summary line.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunSummary {
    /// Data rows read.
    pub rows_in: u64,
    /// Rows written (one per data row read).
    pub rows_out: u64,
    /// How many rows carried each filter status flag, in `Status` bit order.
    pub flag_counts: [u64; 16],
    /// Rows the filter did not see: `row_invalid` (wrong number of cells) and `dt_invalid`
    /// (time missing or not increasing), counted by the reader with the other row problems.
    pub problems: ProblemCounts,
}

impl RunSummary {
    /// Counts the flags of one status (the row counts are the caller's).
    pub fn count(&mut self, s: Status) {
        for (bit, c) in self.flag_counts.iter_mut().enumerate() {
            if s.0 & (1 << bit) != 0 {
                *c += 1;
            }
        }
    }

    /// `N rows in, N rows out; gyr N, acc N, ...` with every flag that occurred, and the row
    /// problems of the input.
    pub fn describe(&self) -> String {
        let mut parts = vec![];
        for (bit, c) in self.flag_counts.iter().enumerate() {
            if *c > 0 {
                parts.push(format!("{} {c}", Status(1 << bit)));
            }
        }
        for k in [
            crate::io::ProblemKind::RowInvalid,
            crate::io::ProblemKind::DtInvalid,
        ] {
            let n = self.problems.count(k);
            if n > 0 {
                parts.push(format!("{} {n}", k.as_str()));
            }
        }
        let mut s = format!(
            "{} rows in, {} rows out; {}",
            self.rows_in,
            self.rows_out,
            parts.join(", ")
        );
        if !self.problems.is_empty() {
            s += &format!("\n  input: {}", self.problems.describe());
        }
        s
    }
}

/// Runs `attitude run`.
pub fn run(a: &RunArgs) -> Result<()> {
    // Validate the tuning once, before touching files.
    registry::build::<f64>(a.filter, &a.tuning)?;
    if a.input.is_dir() && !super::logs::is_flight_log(&a.input) {
        return run_folder(a);
    }
    let output = a.output.clone();
    let bar = progress(&a.input);
    let s = run_file(a, &a.input, &output, bar.as_ref())?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    eprintln!(
        "{} ({}): {}",
        a.input.display(),
        a.filter.resolve().as_str(),
        s.describe()
    );
    Ok(())
}

fn progress(input: &Path) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg}: {human_pos} rows, {per_sec}")
            .ok()?,
    );
    b.set_message(input.display().to_string());
    Some(b)
}

fn run_folder(a: &RunArgs) -> Result<()> {
    let files = log_files(&a.input)?;
    if files.is_empty() {
        bail!("{}: no .csv or .csv.gz files", a.input.display());
    }
    if a.output.exists() && !a.output.is_dir() {
        bail!(
            "{} is a file: with a folder as input, -o must name a folder",
            a.output.display()
        );
    }
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("cannot create {}", a.output.display()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let results: Vec<(PathBuf, Result<RunSummary>)> = pool.install(|| {
        files
            .par_iter()
            .map(|f| {
                let name = f.file_name().map(|n| n.to_os_string()).unwrap_or_default();
                let out = a.output.join(name);
                (f.clone(), run_file(a, f, &out, None))
            })
            .collect()
    });
    // The successes first, then every failure together at the end (their outputs were not
    // written: the writer is atomic).
    for (f, r) in &results {
        if let Ok(s) = r {
            eprintln!("{}: {}", f.display(), s.describe());
        }
    }
    let failed: Vec<_> = results
        .iter()
        .filter_map(|(f, r)| r.as_ref().err().map(|e| (f, e)))
        .collect();
    if !failed.is_empty() {
        eprintln!(
            "{} of {} files failed (no output written for them):",
            failed.len(),
            results.len()
        );
        for (f, e) in &failed {
            eprintln!("  {}: {e:#}", f.display());
        }
        bail!("{} of {} files failed", failed.len(), results.len());
    }
    Ok(())
}

/// Runs the filter of `a` over one file, writing `out` (atomically: nothing is left at `out`
/// when this fails).
pub fn run_file(
    a: &RunArgs,
    input: &Path,
    out: &Path,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<RunSummary> {
    if super::logs::is_flight_log(input) {
        return super::logs::run_log(a, input, out);
    }
    if a.offline {
        return run_file_offline(a, input, out);
    }
    let calib = match &a.calibration {
        Some(p) => Some(crate::io::calib::Calibration::load(p)?),
        None => None,
    };
    let mut filter = registry::build::<f64>(a.filter, &a.tuning)?;
    let mut rows = SampleRows::open(input, &a.input_opts, false)?;
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    let mut summary = RunSummary::default();
    let nav = a.nav.into();
    for row in rows.by_ref() {
        let row = row?;
        summary.rows_in += 1;
        // A row the reader rejected is not given to the filter: the attitude is held.
        let status = match row.row {
            RowStatus::Ok => {
                let mut sample = row.sample;
                if let Some(c) = &calib {
                    c.apply(&mut sample);
                }
                let s = filter.update(&sample);
                summary.count(s);
                s.to_string()
            }
            r => r.as_str().unwrap_or_default().to_string(),
        };
        write_attitude(&mut w, row.t_s, filter.as_ref(), nav, &status)?;
        summary.rows_out += 1;
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    w.finish()?;
    summary.problems = rows.problems().clone();
    Ok(summary)
}

fn run_file_offline(a: &RunArgs, input: &Path, out: &Path) -> Result<RunSummary> {
    if a.filter.resolve() != FilterName::Robust {
        bail!(
            "--offline is available for the robust filter (the default), not {}",
            a.filter.as_str()
        );
    }
    let params = registry::robust_params::<f64>(&a.tuning)?;
    let (rows, problems) = SampleRows::read_all(input, &a.input_opts, a.tuning.no_mag)?;
    // The smoother sees the rows with a valid time only (as if the rejected rows were not in
    // the file); a rejected row then holds the attitude of the row before it.
    let samples: Vec<_> = rows
        .iter()
        .filter(|r| r.row == RowStatus::Ok)
        .map(|r| r.sample)
        .collect();
    // Offline, the magnetometer's latency behind the gyro is measured from the log itself
    // (no ground truth needed) unless --mag-delay-s gives it.
    // The whole-log smoother (docs/offline.md).
    let smoothed = attitude::filter::smoother::smooth_log(
        &attitude::filter::smoother::SmootherParams::default(),
        params,
        &samples,
        a.tuning.mag_delay_s.is_none(),
    )
    .map_err(|e| anyhow::anyhow!("robust: {e}"))?;
    if let Some(d) = smoothed.mag_delay_s {
        eprintln!(
            "{}: magnetometer latency estimated from the log: {:.1} ms",
            input.display(),
            d * 1e3
        );
    }
    let est = smoothed.estimate;
    if est.attitude.len() != samples.len() || est.status.len() != samples.len() {
        bail!(
            "internal error: offline estimate has {} rows for {} input rows",
            est.attitude.len(),
            samples.len()
        );
    }
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    let mut summary = RunSummary::default();
    let nav = a.nav.into();
    let mut k = 0usize;
    let mut q = attitude::Quat::identity();
    let mut sigma = (f64::NAN, f64::NAN);
    for row in &rows {
        summary.rows_in += 1;
        let text = match row.row.as_str() {
            Some(t) => t.to_string(),
            None => {
                let status = est
                    .status
                    .get(k)
                    .context("internal error: offline estimate too short")?;
                q = est.attitude[k];
                sigma = (est.sigma_tilt_rad[k], est.sigma_heading_rad[k]);
                k += 1;
                summary.count(*status);
                status.to_string()
            }
        };
        let q_out = convert_nav(&q, NavFrame::Enu, nav);
        w.write_row_text(&run_row(row.t_s, &q_out, Some(sigma)), &text)?;
        summary.rows_out += 1;
    }
    w.finish()?;
    summary.problems = problems;
    Ok(summary)
}

fn write_attitude(
    w: &mut CsvWriter,
    t_s: f64,
    f: &(dyn OrientationFilter<f64> + Send),
    nav: NavFrame,
    status: &str,
) -> Result<()> {
    let q = convert_nav(&f.attitude(), NavFrame::Enu, nav);
    let row = run_row(t_s, &q, f.sigma_tilt_heading_rad());
    w.write_row_text(&row, status)
}

/// Used by tests and `demo`: the filter for a name with default tuning.
pub fn default_filter(name: FilterName) -> Result<Box<dyn OrientationFilter<f64> + Send>> {
    registry::build::<f64>(name, &registry::Tuning::default())
}

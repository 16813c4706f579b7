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

use crate::io::log::estimate::run_row;
/// The columns of `attitude run`'s output (one list, in attitude-io beside the row it names).
pub use crate::io::log::estimate::RUN_HEADER;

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

/// File-name endings of flight logs. A file so named whose content is not a flight log is not
/// skipped in folder mode: it is listed as failed (an empty or cut ULog would otherwise vanish
/// from the run without a word).
const FLIGHT_LOG_EXTENSIONS: [&str; 3] = ["ulg", "bin", "mcap"];

/// One input of `run DIR -o OUT`: the log and the name of its output in `OUT`, or why it gets
/// none.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FolderInput {
    /// The CSV file, flight-log file or ROS 2 bag folder.
    pub path: PathBuf,
    /// The output's file name in `OUT`, or why the input cannot be run.
    pub output: std::result::Result<String, String>,
}

/// The logs of a folder for `run DIR -o OUT`, sorted by path:
/// - every `.csv` / `.csv.gz` file ([`log_files`]), output `OUT/<same name>` (gzip stays gzip),
///   whatever its content (a ULog named `.csv` is run as a flight log, as the single-file path does);
/// - every other file that is a flight log by content ([`crate::io::log::detect`]: ULog,
///   DataFlash, MCAP), and every sub-folder holding `metadata.yaml` (a ROS 2 bag, one log),
///   output `OUT/<full name>.csv` (`a.ulg` → `a.ulg.csv`, `a.BIN` → `a.BIN.csv`, bag `b/` →
///   `b.csv`), so that two logs of the same stem in different formats never share an output;
/// - a file named `*.ulg`, `*.bin`, `*.mcap` (any case) whose content is none of these: failed,
///   with the reason.
///
/// Names starting with `.` are left out of the flight-log search (the writer's temporary files
/// are `.<name>.tmp-…`). A flight log whose `<name>.csv` is already the output of a CSV file of
/// the folder (`x.ulg` beside `x.ulg.csv`) fails with that reason instead of overwriting it.
pub fn folder_inputs(dir: &Path) -> Result<Vec<FolderInput>> {
    let csv = log_files(dir)?;
    let mut inputs: Vec<FolderInput> = csv
        .iter()
        .map(|f| FolderInput {
            path: f.clone(),
            output: Ok(f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()),
        })
        .collect();
    let taken: std::collections::HashSet<String> = inputs
        .iter()
        .filter_map(|i| i.output.clone().ok())
        .collect();
    let mut others: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| !csv.contains(p))
        .collect();
    others.sort();
    for path in others {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.starts_with('.') {
            continue;
        }
        let flight = if path.is_dir() {
            path.join("metadata.yaml").is_file()
        } else if path.is_file() {
            super::logs::is_flight_log(&path)
        } else {
            false
        };
        let output = if flight {
            let out = format!("{name}.csv");
            if taken.contains(&out) {
                Err(format!(
                    "its output {out} is also the output of the CSV file {out} of the folder; \
                     rename one of them"
                ))
            } else {
                Ok(out)
            }
        } else {
            let ext = path
                .extension()
                .map(|e| e.to_string_lossy().to_ascii_lowercase());
            match ext {
                Some(e) if path.is_file() && FLIGHT_LOG_EXTENSIONS.contains(&e.as_str()) => {
                    Err(format!(
                        "named .{e} but not a flight log by content (no ULog, DataFlash or MCAP \
                         header: empty or corrupt?)"
                    ))
                }
                _ => continue,
            }
        };
        inputs.push(FolderInput { path, output });
    }
    inputs.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(inputs)
}

fn run_folder(a: &RunArgs) -> Result<()> {
    let files = folder_inputs(&a.input)?;
    if files.is_empty() {
        bail!(
            "{}: no .csv or .csv.gz files and no flight logs (ULog, DataFlash, ROS 2 bag)",
            a.input.display()
        );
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
                let r = match &f.output {
                    Ok(name) => run_file(a, &f.path, &a.output.join(name), None),
                    Err(why) => Err(anyhow::anyhow!("{why}")),
                };
                (f.path.clone(), r)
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

/// The smoother's parameters of `run --offline`: the defaults, with the `--params` file's
/// `[offline]` section and then `--offline-vel-sigma-m-s` on top, validated before the log is
/// read (`SmootherParams::validate`; the error names the flag, `--offline-` and the field's name,
/// or the file and its key).
pub(crate) fn smoother_params(a: &RunArgs) -> Result<attitude::filter::smoother::SmootherParams> {
    let mut p = a
        .tuning
        .base::<attitude::filter::smoother::SmootherParams>()?;
    if let Some(v) = a.offline_vel_sigma_m_s {
        p.vel_sigma_m_s = v;
    }
    p.validate().map_err(|e| match &a.tuning.params {
        Some(file) if !(e.name == "vel_sigma_m_s" && a.offline_vel_sigma_m_s.is_some()) => {
            anyhow::anyhow!(
                "{}: [offline] {} = {} must be {}",
                file.display(),
                e.name,
                e.value,
                e.requirement
            )
        }
        _ => anyhow::anyhow!(
            "--offline-{} must be {}, got {}",
            e.name.replace('_', "-"),
            e.requirement,
            e.value
        ),
    })?;
    Ok(p)
}

fn run_file_offline(a: &RunArgs, input: &Path, out: &Path) -> Result<RunSummary> {
    if a.filter.resolve() != FilterName::Robust {
        bail!(
            "--offline is available for the robust filter (the default), not {}",
            a.filter.as_str()
        );
    }
    let params = registry::robust_params::<f64>(&a.tuning)?;
    let sp = smoother_params(a)?;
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
        &sp,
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

//! `attitude run`: an orientation filter over IMU logs, one output row per input row.

use crate::cli::RunArgs;
use crate::io::csv::{CsvWriter, Group, RecordReader};
use crate::registry::{self, FilterName};
use anyhow::{bail, Context, Result};
use attitude::filter::{ImuSample, OrientationFilter, Status};
use attitude::rotation::frames::{convert_nav, NavFrame};
use attitude::Vec3;
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The largest magnetometer latency `--offline` looks for, s.
pub const MAX_MAG_DELAY_S: f64 = 0.05;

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
fn run_row(t_s: f64, q: &attitude::Quat<f64>, sigma_rad: Option<(f64, f64)>) -> [f64; 10] {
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
    /// Input rows read (= output rows written).
    pub rows: u64,
    /// How many rows carried each status flag, in `Status` bit order.
    pub flag_counts: [u64; 16],
}

impl RunSummary {
    fn count(&mut self, s: Status) {
        self.rows += 1;
        for (bit, c) in self.flag_counts.iter_mut().enumerate() {
            if s.0 & (1 << bit) != 0 {
                *c += 1;
            }
        }
    }

    /// `rows N; gyr N, acc N, ...` with every flag that occurred.
    pub fn describe(&self) -> String {
        let mut parts = vec![];
        for (bit, c) in self.flag_counts.iter().enumerate() {
            if *c > 0 {
                parts.push(format!("{} {c}", Status(1 << bit)));
            }
        }
        format!(
            "{} rows in, {} rows out; {}",
            self.rows,
            self.rows,
            parts.join(", ")
        )
    }
}

/// Runs `attitude run`.
pub fn run(a: &RunArgs) -> Result<()> {
    // Validate the tuning once, before touching files.
    registry::build::<f64>(a.filter, &a.tuning)?;
    if a.input.is_dir() {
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

/// The log files of a folder (`*.csv`, `*.csv.gz`), sorted.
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
    let mut failed = 0;
    for (f, r) in &results {
        match r {
            Ok(s) => eprintln!("{}: {}", f.display(), s.describe()),
            Err(e) => {
                failed += 1;
                eprintln!("{}: error: {e:#}", f.display());
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} files failed", results.len());
    }
    Ok(())
}

/// Runs the filter of `a` over one file, writing `out`.
pub fn run_file(
    a: &RunArgs,
    input: &Path,
    out: &Path,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<RunSummary> {
    if a.offline {
        return run_file_offline(a, input, out);
    }
    let mut filter = registry::build::<f64>(a.filter, &a.tuning)?;
    let rows = SampleRows::open(input, &a.input_opts, false)?;
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    let mut summary = RunSummary::default();
    let nav = a.nav.into();
    for row in rows {
        let (t_s, sample) = row?;
        let status = filter.update(&sample);
        summary.count(status);
        write_attitude(&mut w, t_s, filter.as_ref(), nav, status)?;
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    w.finish()?;
    Ok(summary)
}

/// Streams a log as filter samples `(t_s, ImuSample)`: `dt` of row k is `t_k − t_(k−1)` and
/// row 0 takes the first interval's (one row of look-ahead). A sensor whose columns exist but
/// whose cells are empty in a row is NaN for that row (the filter skips it and says so); a sensor
/// without columns (or the magnetometer with `no_mag`) is absent.
pub struct SampleRows {
    rows: RecordReader,
    has_acc: bool,
    has_mag: bool,
    prev_t: Option<f64>,
    pending: Option<crate::io::Record>,
}

impl SampleRows {
    /// Opens `input`; errors when it has no gyro columns.
    pub fn open(input: &Path, opts: &crate::io::InputOptions, no_mag: bool) -> Result<Self> {
        let mut rows = RecordReader::open(input, opts)?;
        rows.ignore(Group::Q);
        rows.ignore(Group::Dth);
        rows.ignore(Group::Movement);
        if !rows.has_gyr() {
            bail!("{}: no gyro columns", input.display());
        }
        let (has_acc, has_mag) = (rows.has_acc(), rows.has_mag() && !no_mag);
        let pending = rows.next().transpose()?;
        Ok(Self {
            rows,
            has_acc,
            has_mag,
            prev_t: None,
            pending,
        })
    }

    fn step(&mut self) -> Result<Option<(f64, ImuSample<f64>)>> {
        let Some(rec) = self.pending.take() else {
            return Ok(None);
        };
        self.pending = self.rows.next().transpose()?;
        let dt_s = match (self.prev_t, &self.pending) {
            (Some(p), _) => rec.t_s - p,
            (None, Some(next)) => next.t_s - rec.t_s,
            (None, None) => f64::NAN,
        };
        self.prev_t = Some(rec.t_s);
        let nan3 = Vec3::repeat(f64::NAN);
        let sample = ImuSample {
            dt_s,
            gyr_rad_s: rec.gyr_rad_s.unwrap_or(nan3),
            acc_m_s2: self.has_acc.then(|| rec.acc_m_s2.unwrap_or(nan3)),
            mag: self.has_mag.then(|| rec.mag.unwrap_or(nan3)),
        };
        Ok(Some((rec.t_s, sample)))
    }
}

impl Iterator for SampleRows {
    type Item = Result<(f64, ImuSample<f64>)>;
    fn next(&mut self) -> Option<Self::Item> {
        self.step().transpose()
    }
}

/// Reads a whole log as filter samples and their times ([`SampleRows`], collected).
pub fn read_samples(
    input: &Path,
    opts: &crate::io::InputOptions,
    no_mag: bool,
) -> Result<(Vec<f64>, Vec<ImuSample<f64>>)> {
    let (mut t, mut s) = (vec![], vec![]);
    for row in SampleRows::open(input, opts, no_mag)? {
        let (t_s, sample) = row?;
        t.push(t_s);
        s.push(sample);
    }
    Ok((t, s))
}

fn run_file_offline(a: &RunArgs, input: &Path, out: &Path) -> Result<RunSummary> {
    if a.filter.resolve() != FilterName::Robust {
        bail!(
            "--offline is available for the robust filter (the default), not {}",
            a.filter.as_str()
        );
    }
    let mut params = registry::robust_params::<f64>(&a.tuning)?;
    let (t, samples) = read_samples(input, &a.input_opts, a.tuning.no_mag)?;
    // Offline, the magnetometer's latency behind the gyro is measured from the log itself
    // (no ground truth needed) unless --mag-delay-s gives it.
    if a.tuning.mag_delay_s.is_none() && samples.iter().any(|s| s.mag.is_some()) {
        if let Some(d) =
            attitude::filter::robust::offline::estimate_mag_delay_s(&samples, MAX_MAG_DELAY_S)
        {
            eprintln!(
                "{}: magnetometer latency estimated from the log: {:.1} ms",
                input.display(),
                d * 1e3
            );
            params.mag_delay_s = d;
        }
    }
    // The whole-log smoother (docs/offline.md); the latency was handled above.
    let sp = attitude::filter::smoother::SmootherParams {
        estimate_mag_delay: false,
        ..Default::default()
    };
    let est = attitude::filter::smoother::smooth(&sp, params, &samples)
        .map_err(|e| anyhow::anyhow!("robust: {e}"))?;
    let mut w = CsvWriter::create(out, &RUN_HEADER)?;
    let mut summary = RunSummary::default();
    let nav = a.nav.into();
    if est.attitude.len() != t.len() || est.status.len() != t.len() {
        bail!(
            "internal error: offline estimate has {} rows for {} input rows",
            est.attitude.len(),
            t.len()
        );
    }
    for (k, t_s) in t.iter().enumerate() {
        let q = convert_nav(&est.attitude[k], NavFrame::Enu, nav);
        let sigma = (est.sigma_tilt_rad[k], est.sigma_heading_rad[k]);
        summary.count(est.status[k]);
        w.write_row_text(&run_row(*t_s, &q, Some(sigma)), &est.status[k].to_string())?;
    }
    w.finish()?;
    Ok(summary)
}

fn write_attitude(
    w: &mut CsvWriter,
    t_s: f64,
    f: &(dyn OrientationFilter<f64> + Send),
    nav: NavFrame,
    status: Status,
) -> Result<()> {
    let q = convert_nav(&f.attitude(), NavFrame::Enu, nav);
    let row = run_row(t_s, &q, f.sigma_tilt_heading_rad());
    w.write_row_text(&row, &status.to_string())
}

/// Used by tests and `demo`: the filter for a name with default tuning.
pub fn default_filter(name: FilterName) -> Result<Box<dyn OrientationFilter<f64> + Send>> {
    registry::build::<f64>(name, &registry::Tuning::default())
}

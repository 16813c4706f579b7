//! `attitude run`: an orientation filter over IMU logs, one output row per input row: the
//! command line mapped onto the estimation pipeline ([`crate::io::pipeline`]: input, edge,
//! runner, sink), the summaries on stderr, folders in parallel.

use crate::cli::{OutputFormat, RunArgs};
use crate::io::live::{LiveSource, Protocol};
use crate::io::log::{self, LogFormat};
use crate::io::log_files;
use crate::io::pipeline::{
    self, CsvSink, EstimateRow, Input, InputEdge, OfflineSpec, RunReport, RunSpec, RunSummary, Sink,
};
use crate::registry;
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The columns of `attitude run`'s output (one list, in the pipeline beside the row it names).
pub use crate::io::pipeline::RUN_HEADER;

/// Runs `attitude run`.
pub fn run(a: &RunArgs) -> Result<()> {
    // The tuning validated and the calibration read once, before touching the inputs.
    a.tuning.warn_deprecations()?;
    let spec = run_spec(a)?;
    let edge = input_edge(a)?;
    if !edge.mountings.is_identity() {
        eprintln!("{}: {}", a.input.display(), edge.mountings.describe());
    }
    let protocol = if a.mavlink {
        Protocol::Mavlink
    } else {
        Protocol::Csv
    };
    if let Some(source) = LiveSource::parse(&a.input, a.follow)? {
        return run_live(a, &spec, &edge, &source, protocol);
    }
    if a.mavlink {
        bail!("--mavlink reads a live autopilot's datagrams: give udp://HOST:PORT as the input");
    }
    let format = log::detect(&a.input)?;
    if a.input.is_dir() && format == LogFormat::Csv {
        if a.format == Some(OutputFormat::Mcap) {
            bail!(
                "--format mcap writes one file: give one log as the input (a folder's outputs \
                 are CSV files)"
            );
        }
        return run_folder(a, &spec, &edge);
    }
    let output = a.output.clone();
    let bar = progress(&a.input);
    let s = run_file(a, &spec, &edge, &a.input, format, &output, bar.as_ref())?;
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

/// A live input (`-`, `--follow FILE`, `udp://`, `tcp://`, `--mavlink`): the pipeline of every
/// input with each row flushed as soon as it is computed, until the stream ends or Ctrl-C.
fn run_live(
    a: &RunArgs,
    spec: &RunSpec,
    edge: &InputEdge,
    source: &LiveSource,
    protocol: Protocol,
) -> Result<()> {
    if a.offline {
        bail!(
            "--offline smooths a whole log: it cannot run on a live input ({}); record the \
             stream to a file and run that",
            source.describe()
        );
    }
    if source.listens_on_every_interface() {
        eprintln!(
            "warning: {} listens on every interface: any host that reaches this machine can feed \
             the estimate (give 127.0.0.1 or the one interface the sender uses)",
            source.describe()
        );
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("cannot catch Ctrl-C")?;
    }
    let (reader, stats) = crate::io::live::open(source, protocol, stop)?;
    let local = stats.lock().ok().and_then(|s| s.local_addr);
    if let Some(addr) = local {
        eprintln!("{}: listening on udp://{addr}", source.describe());
    }
    let mut input = Input::live(reader, source, protocol, &a.input_opts)?;
    let mut sink = match output_format(a, &a.output) {
        OutputFormat::Csv => {
            FileSink::Csv(Box::new(CsvSink::create_live(&a.output, a.nav.into())?))
        }
        OutputFormat::Mcap => FileSink::mcap(&a.output, a, None)?,
    };
    let report = pipeline::run(&mut input, edge, spec, &mut sink);
    let finished = sink.finish();
    let stats = stats.lock().map(|s| s.describe()).unwrap_or_default();
    let report = report?;
    finished?;
    eprintln!(
        "{} ({}): {}; stream: {stats}",
        source.describe(),
        a.filter.resolve().as_str(),
        report.rows.describe()
    );
    Ok(())
}

/// What `a` runs: the filter of `--filter` with its tuning ([`registry::spec`], validated),
/// and with `--offline` the smoother's settings.
pub fn run_spec(a: &RunArgs) -> Result<RunSpec> {
    let filter = registry::spec::<f64>(a.filter, &a.tuning)?;
    let aiding = |mut spec: RunSpec| {
        if a.no_aiding {
            spec.aiding = None;
        }
        spec
    };
    if !a.offline {
        return Ok(aiding(RunSpec::online(filter)));
    }
    let offline = OfflineSpec {
        smoother: smoother_params(a)?,
        // Offline, the magnetometer's latency behind the gyro is measured from the log itself
        // (no ground truth needed) unless --mag-delay-s gives it.
        measure_mag_delay: a.tuning.mag_delay_s.is_none(),
    };
    RunSpec::offline(filter, offline)
        .map(aiding)
        .map_err(|e| anyhow::anyhow!("--offline is {e}"))
}

/// The input edge of `a`: the calibration of `--calibration`, read once, and the mountings of
/// `--imu-rotation` / `--mag-rotation`.
pub fn input_edge(a: &RunArgs) -> Result<InputEdge> {
    Ok(InputEdge {
        calibration: match &a.calibration {
            Some(p) => Some(crate::io::calib::Calibration::load(p)?),
            None => None,
        },
        mountings: a.mounting.mountings()?,
    })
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
    /// Its format when the listing found it by content (a flight log); `None` for a `.csv` /
    /// `.csv.gz` file, found when it is opened.
    pub format: Option<LogFormat>,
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
            format: None,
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
        let format = if path.is_dir() || path.is_file() {
            log::detect(&path).ok().filter(|f| *f != LogFormat::Csv)
        } else {
            None
        };
        let output = if format.is_some() {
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
        inputs.push(FolderInput {
            path,
            format,
            output,
        });
    }
    inputs.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(inputs)
}

fn run_folder(a: &RunArgs, spec: &RunSpec, edge: &InputEdge) -> Result<()> {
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
                    Ok(name) => {
                        let out = a.output.join(name);
                        match f.format {
                            Some(format) => run_file(a, spec, edge, &f.path, format, &out, None),
                            None => log::detect(&f.path).and_then(|format| {
                                run_file(a, spec, edge, &f.path, format, &out, None)
                            }),
                        }
                    }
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

/// Runs `spec` over one file of format `format`, writing `out` (atomically: nothing is left
/// at `out` when this fails); a flight log's summary line goes to stderr.
pub fn run_file(
    a: &RunArgs,
    spec: &RunSpec,
    edge: &InputEdge,
    input: &Path,
    format: LogFormat,
    out: &Path,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<RunSummary> {
    let mut input_log = Input::open_as(input, format, &a.input_opts, &a.log_opts)?;
    if let Some(log) = input_log.flight_log() {
        for n in &log.notes {
            eprintln!("{}: {n}", input.display());
        }
    }
    let mut sink = match output_format(a, out) {
        OutputFormat::Csv => FileSink::Csv(Box::new(CsvSink::create(out, a.nav.into(), false)?)),
        OutputFormat::Mcap => FileSink::mcap(out, a, input_log.flight_log())?,
    };
    let report = pipeline::run(
        &mut input_log,
        edge,
        spec,
        &mut Progress {
            inner: &mut sink,
            bar,
        },
    )?;
    sink.finish()?;
    if let Some(d) = report.mag_delay_s {
        eprintln!(
            "{}: magnetometer latency estimated from the log: {:.1} ms",
            input.display(),
            d * 1e3
        );
    }
    if let Some(v) = report.vel_sigma_m_s {
        eprintln!("{}: smoother's velocity bound: {v} m/s", input.display());
    }
    if let Some(log) = input_log.flight_log() {
        eprintln!("{}", flight_summary(log, spec, &report));
    }
    if let Some(s) = report.aiding.describe() {
        eprintln!("{}: {s}", input.display());
    }
    Ok(report.rows)
}

/// `LOG: N IMU samples (topic) → N rows; M magnetometer samples (topic) …`: what a flight log
/// gave and how its magnetometer was used.
fn flight_summary(log: &log::FlightLog, spec: &RunSpec, report: &RunReport) -> String {
    let mag = if !spec.filter.use_mag() {
        "not used (--no-mag)".to_string()
    } else if spec.offline.is_some() {
        format!(
            "{} given with the next IMU row (offline smoother)",
            report.mag_on_rows
        )
    } else {
        format!("separate updates: {}", report.mag_summary().flags())
    };
    format!(
        "{}: {} IMU samples ({}) → {} rows; {} magnetometer samples ({}) {mag}",
        log.path.display(),
        log.imu.len(),
        log.imu_source,
        report.rows.rows_out,
        log.mag.len(),
        log.mag_source.as_deref().unwrap_or("none"),
    )
}

/// The output format of `out`: `--format`, else by the name (`.mcap`, any case → MCAP), else CSV.
pub fn output_format(a: &RunArgs, out: &Path) -> OutputFormat {
    a.format.unwrap_or_else(|| {
        let mcap = out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
        if mcap {
            OutputFormat::Mcap
        } else {
            OutputFormat::Csv
        }
    })
}

/// `run`'s output file: CSV or MCAP.
enum FileSink {
    Csv(Box<CsvSink>),
    #[cfg(feature = "ros2")]
    Mcap(Box<crate::io::pipeline::McapSink>),
}

impl FileSink {
    /// The MCAP output of `a` at `out` (with a flight log: its own IMU and reference too).
    #[cfg(feature = "ros2")]
    fn mcap(out: &Path, a: &RunArgs, log: Option<&log::FlightLog>) -> Result<Self> {
        Ok(Self::Mcap(Box::new(crate::io::pipeline::McapSink::create(
            out,
            a.nav.into(),
            log,
        )?)))
    }

    #[cfg(not(feature = "ros2"))]
    fn mcap(out: &Path, _: &RunArgs, _: Option<&log::FlightLog>) -> Result<Self> {
        bail!(
            "{}: MCAP output needs the `ros2` feature of attitude-cli",
            out.display()
        )
    }

    fn finish(self) -> Result<()> {
        match self {
            Self::Csv(s) => s.finish(),
            #[cfg(feature = "ros2")]
            Self::Mcap(s) => s.finish(),
        }
    }
}

impl Sink for FileSink {
    fn row(&mut self, r: &EstimateRow) -> Result<()> {
        match self {
            Self::Csv(s) => s.row(r),
            #[cfg(feature = "ros2")]
            Self::Mcap(s) => s.row(r),
        }
    }

    fn input(&mut self, ev: &pipeline::Event) -> Result<()> {
        match self {
            Self::Csv(s) => s.input(ev),
            #[cfg(feature = "ros2")]
            Self::Mcap(s) => s.input(ev),
        }
    }
}

/// A sink that ticks the progress bar after each row.
struct Progress<'a> {
    inner: &'a mut dyn Sink,
    bar: Option<&'a indicatif::ProgressBar>,
}

impl Sink for Progress<'_> {
    fn input(&mut self, ev: &pipeline::Event) -> Result<()> {
        self.inner.input(ev)
    }

    fn row(&mut self, r: &EstimateRow) -> Result<()> {
        self.inner.row(r)?;
        if let Some(b) = self.bar {
            b.inc(1);
        }
        Ok(())
    }
}

/// The smoother's parameters of `run --offline`: the defaults, with the `--params` file's
/// `[offline]` section and then `--offline-vel-sigma-m-s` on top (a fixed bound: `vel_sigma_m_s` and
/// `vel_sigma_max_m_s`), validated before the log is
/// read (`SmootherParams::validate`; the error names the flag, `--offline-` and the field's name,
/// or the file and its key).
pub fn smoother_params(a: &RunArgs) -> Result<attitude::filter::smoother::SmootherParams> {
    let mut p = a
        .tuning
        .base::<attitude::filter::smoother::SmootherParams>()?;
    if let Some(v) = a.offline_vel_sigma_m_s {
        // Checked here, so that the error names the flag given (it sets two fields).
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("--offline-vel-sigma-m-s must be finite and > 0, got {v}");
        }
        // A bound given is the bound: no search from the log.
        p.vel_sigma_m_s = v;
        p.vel_sigma_max_m_s = v;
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

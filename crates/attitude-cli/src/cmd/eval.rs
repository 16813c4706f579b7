//! `attitude eval`: estimated attitudes against a ground truth with BROAD's metric.
//!
//! The metric lives in the core ([`attitude::metrics`]); this module matches rows by time,
//! applies the movement mask, accumulates, and prints.

use crate::cli::{EvalArgs, EvalMode};
use crate::io::RowStatus;
use crate::io::{log_files, trial_name, Group, InputOptions, ProblemCounts, Record, RecordReader};
use anyhow::{bail, Result};
use attitude::metrics::{
    error_quat, errors_of_error_quat, remove_heading_offset, AttitudeErrorStats, ErrorStats,
    HeadingOffset,
};
use attitude::Quat;
use std::io::Write;
use std::path::{Path, PathBuf};

/// How the truth's movement column is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaskMode {
    /// Use it when the truth has one (BROAD's metric).
    Auto,
    /// Require it.
    Require,
    /// Ignore it.
    Ignore,
}

/// Options of one evaluation.
#[derive(Clone, Debug)]
pub struct EvalOptions {
    /// Movement mask use.
    pub mask: MaskMode,
    /// 9D or 6D.
    pub mode: EvalMode,
    /// Matching tolerance, seconds (`None`: half the truth's local sample interval).
    pub time_tol_s: Option<f64>,
    /// How to read the truth file.
    pub truth_opts: InputOptions,
    /// How to read the estimate file.
    pub est_opts: InputOptions,
}

/// The result of one evaluation (errors in radians).
#[derive(Clone, Debug)]
pub struct EvalResult {
    /// Estimate file.
    pub est: PathBuf,
    /// Truth file.
    pub truth: PathBuf,
    /// 9D / 6D.
    pub mode: EvalMode,
    /// The movement mask was applied.
    pub mask_used: bool,
    /// Rows in the truth file.
    pub truth_rows: u64,
    /// Truth rows excluded by the movement mask (movement = 0 or empty).
    pub excluded: u64,
    /// Selected truth rows without a ground-truth attitude (empty / NaN).
    pub no_truth: u64,
    /// Selected truth rows with no estimate row within the tolerance.
    pub no_estimate: u64,
    /// Matched estimate rows with an empty / NaN quaternion.
    pub estimate_invalid: u64,
    /// Rows in the estimate file.
    pub estimate_rows: u64,
    /// Estimate rows not matched with any truth row.
    pub estimate_unmatched: u64,
    /// Truth rows rejected by the reader (`row_invalid`, `dt_invalid`): not evaluated.
    pub truth_rejected: u64,
    /// Estimate rows rejected by the reader (`row_invalid`, `dt_invalid`): never matched
    /// (included in `estimate_rows` and `estimate_unmatched`).
    pub estimate_rejected: u64,
    /// The truth file's row problems.
    pub truth_problems: ProblemCounts,
    /// The estimate file's row problems.
    pub estimate_problems: ProblemCounts,
    /// 6D: the heading offset removed, radians.
    pub heading_offset_rad: Option<f64>,
    /// Statistics over the evaluated samples.
    pub stats: AttitudeErrorStats<f64>,
}

impl EvalResult {
    /// Samples that entered the statistics.
    pub fn evaluated(&self) -> u64 {
        self.stats.total.count()
    }
}

/// Reads the next record with a valid time, counting every row in `n` and the rows the reader
/// rejected (`row_invalid`, `dt_invalid`: no time to match by) in `rejected`.
fn next_rec(it: &mut RecordReader, n: &mut u64, rejected: &mut u64) -> Result<Option<Record>> {
    for r in it.by_ref() {
        let r = r?;
        *n += 1;
        if r.row_status() == RowStatus::Ok {
            return Ok(Some(r));
        }
        *rejected += 1;
    }
    Ok(None)
}

/// Evaluates one estimate file against one truth file.
pub fn evaluate(est_path: &Path, truth_path: &Path, o: &EvalOptions) -> Result<EvalResult> {
    let mut truth = RecordReader::open(truth_path, &o.truth_opts)?;
    truth.require_q()?;
    let mut est = RecordReader::open(est_path, &o.est_opts)?;
    est.require_q()?;
    // Only t, q and movement are needed.
    for g in [Group::Gyr, Group::Acc, Group::Mag, Group::Dth] {
        truth.ignore(g);
        est.ignore(g);
    }
    est.ignore(Group::Movement);
    let mask_used = match o.mask {
        MaskMode::Ignore => false,
        MaskMode::Auto => truth.has_movement(),
        MaskMode::Require => {
            if !truth.has_movement() {
                bail!(
                    "{}: --movement-only, but there is no movement column (or --col-movement)",
                    truth_path.display()
                );
            }
            true
        }
    };
    if let Some(tol) = o.time_tol_s {
        if !(tol.is_finite() && tol >= 0.0) {
            bail!("--time-tol-s must be >= 0, got {tol}");
        }
    }
    let mut r = EvalResult {
        est: est_path.to_path_buf(),
        truth: truth_path.to_path_buf(),
        mode: o.mode,
        mask_used,
        truth_rows: 0,
        excluded: 0,
        no_truth: 0,
        no_estimate: 0,
        estimate_invalid: 0,
        estimate_rows: 0,
        estimate_unmatched: 0,
        truth_rejected: 0,
        estimate_rejected: 0,
        truth_problems: ProblemCounts::default(),
        estimate_problems: ProblemCounts::default(),
        heading_offset_rad: None,
        stats: AttitudeErrorStats::new(),
    };
    let mut six_d: Vec<Quat<f64>> = Vec::new();
    let mut offset = HeadingOffset::new();

    let mut est_cur: Option<Record> = None;
    let mut est_next = next_rec(&mut est, &mut r.estimate_rows, &mut r.estimate_rejected)?;
    let mut matched = 0u64;
    let mut last_matched: Option<u64> = None;

    let mut t_prev: Option<f64> = None;
    let mut cur = next_rec(&mut truth, &mut r.truth_rows, &mut r.truth_rejected)?;
    while let Some(tr) = cur {
        let next = next_rec(&mut truth, &mut r.truth_rows, &mut r.truth_rejected)?;
        let t = tr.t_s;
        let t_next = next.as_ref().map(|n| n.t_s);
        let tol = o.time_tol_s.unwrap_or_else(|| {
            let a = t_prev.map_or(f64::INFINITY, |p| t - p);
            let b = t_next.map_or(f64::INFINITY, |n| n - t);
            0.5 * a.min(b)
        });
        let strict = o.time_tol_s.is_none();
        t_prev = Some(t);
        cur = next;

        // Advance the estimate window so that cur.t <= t < next.t, and match (every truth row,
        // so that "unmatched estimate rows" means rows with no truth row at their time).
        while est_next.as_ref().is_some_and(|n| n.t_s <= t) {
            est_cur = est_next.take();
            est_next = next_rec(&mut est, &mut r.estimate_rows, &mut r.estimate_rejected)?;
        }
        let best = [est_cur.as_ref(), est_next.as_ref()]
            .into_iter()
            .flatten()
            .min_by(|a, b| (a.t_s - t).abs().total_cmp(&(b.t_s - t).abs()))
            .filter(|e| {
                let d = (e.t_s - t).abs();
                if strict {
                    d < tol
                } else {
                    d <= tol
                }
            });
        if let Some(e) = best {
            if last_matched != Some(e.index) {
                matched += 1;
                last_matched = Some(e.index);
            }
        }
        if mask_used && tr.movement != Some(true) {
            r.excluded += 1;
            continue;
        }
        let Some(q_gt) = tr.q else {
            r.no_truth += 1;
            continue;
        };
        let Some(e) = best else {
            r.no_estimate += 1;
            continue;
        };
        let Some(q_est) = e.q else {
            r.estimate_invalid += 1;
            continue;
        };
        let eq = error_quat(&q_est, &q_gt);
        match o.mode {
            EvalMode::NineD => r.stats.push(&errors_of_error_quat(&eq)),
            EvalMode::SixD => {
                offset.push(&eq);
                six_d.push(eq);
            }
        }
    }
    // Count (and validate) the rest of the estimate file.
    while next_rec(&mut est, &mut r.estimate_rows, &mut r.estimate_rejected)?.is_some() {}
    r.estimate_unmatched = r.estimate_rows - matched;
    r.truth_problems = truth.problems().clone();
    r.estimate_problems = est.problems().clone();
    if o.mode == EvalMode::SixD {
        let d = offset.offset_rad();
        r.heading_offset_rad = Some(d);
        for e in &six_d {
            r.stats
                .push(&errors_of_error_quat(&remove_heading_offset(e, d)));
        }
    }
    Ok(r)
}

fn options(a: &EvalArgs) -> EvalOptions {
    EvalOptions {
        mask: if a.all_samples {
            MaskMode::Ignore
        } else if a.movement_only {
            MaskMode::Require
        } else {
            MaskMode::Auto
        },
        mode: a.mode,
        time_tol_s: a.time_tol_s,
        truth_opts: a.input_opts.clone(),
        est_opts: InputOptions {
            col_t: a.est_col_t.clone(),
            col_q: a.est_col_q.clone(),
            // --strict applies to both files.
            strict: a.input_opts.strict,
            ..InputOptions::default()
        },
    }
}

/// Runs `attitude eval`.
pub fn run(a: &EvalArgs) -> Result<()> {
    let o = options(a);
    // Flight logs: the log's reference attitude is the truth.
    match (&a.est, &a.truth) {
        (Some(log), None) if super::logs::is_flight_log(log) => {
            return super::logs::eval(a, log, None)
        }
        (Some(est), Some(log)) if super::logs::is_flight_log(log) => {
            return super::logs::eval(a, log, Some(est))
        }
        _ => {}
    }
    match (&a.truth_dir, &a.est_dir, &a.est, &a.truth) {
        (Some(td), Some(ed), _, _) => batch(td, ed, &o, a),
        (_, _, Some(est), Some(truth)) => {
            let r = evaluate(est, truth, &o)?;
            report_problems(&r);
            if r.evaluated() == 0 {
                eprintln!(
                    "warning: no sample evaluated ({} truth rows: {} movement=0, {} without \
                     truth, {} without estimate, {} estimate NaN)",
                    r.truth_rows, r.excluded, r.no_truth, r.no_estimate, r.estimate_invalid
                );
            }
            let mut out = std::io::stdout().lock();
            if a.csv {
                writeln!(out, "{}", CSV_HEADER.join(","))?;
                writeln!(out, "{}", csv_row(&trial_name(est), &r))?;
            } else {
                write!(out, "{}", table(&r))?;
            }
            Ok(())
        }
        _ => bail!("give EST and --truth FILE, or --truth-dir DIR and --est-dir DIR"),
    }
}

/// The row problems of both files of one evaluation, on stderr (rows kept and counted).
fn report_problems(r: &EvalResult) {
    for (path, p) in [
        (&r.truth, &r.truth_problems),
        (&r.est, &r.estimate_problems),
    ] {
        if !p.is_empty() {
            eprintln!("{}: {}", path.display(), p.describe());
        }
    }
}

fn batch(truth_dir: &Path, est_dir: &Path, o: &EvalOptions, a: &EvalArgs) -> Result<()> {
    let truths = log_files(truth_dir)?;
    if truths.is_empty() {
        bail!("{}: no .csv or .csv.gz files", truth_dir.display());
    }
    let jobs: Vec<(String, PathBuf, Option<PathBuf>)> = truths
        .into_iter()
        .map(|t| {
            let name = trial_name(&t);
            let est = [".csv", ".csv.gz"]
                .iter()
                .map(|x| est_dir.join(format!("{name}{x}")))
                .find(|p| p.is_file());
            (name, t, est)
        })
        .collect();
    let n_threads = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len());
    let results = run_parallel(&jobs, n_threads, o);

    let mut out = std::io::stdout().lock();
    let mut ok: Vec<&EvalResult> = Vec::new();
    let mut failed = 0usize;
    let mut failures: Vec<String> = Vec::new();
    let mut missing = 0usize;
    if a.csv {
        writeln!(out, "{}", CSV_HEADER.join(","))?;
    } else {
        writeln!(
            out,
            "{:<44} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}   (errors in degrees)",
            "trial", "samples", "total", "heading", "incl", "tot max", "tot fin"
        )?;
    }
    for ((name, truth, _), res) in jobs.iter().zip(&results) {
        match res {
            None => {
                missing += 1;
                eprintln!(
                    "warning: no estimate {name}.csv[.gz] in {} for {}",
                    est_dir.display(),
                    truth.display()
                );
                if a.csv {
                    let mut c = vec![String::new(); CSV_HEADER.len()];
                    c[0] = quote(name);
                    c[2] = quote(&truth.display().to_string());
                    c[3] = mode_name(o.mode).into();
                    writeln!(out, "{}", c.join(","))?;
                } else {
                    writeln!(out, "{name:<44} {:>8}", "missing")?;
                }
            }
            Some(Err(e)) => {
                failed += 1;
                failures.push(format!("  {name}: {e:#}"));
                if !a.csv {
                    writeln!(out, "{name:<44} {:>8}", "error")?;
                }
            }
            Some(Ok(r)) => {
                report_problems(r);
                ok.push(r);
                if a.csv {
                    writeln!(out, "{}", csv_row(name, r))?;
                } else {
                    let s = &r.stats;
                    writeln!(
                        out,
                        "{name:<44} {:>8} {} {} {} {} {}",
                        r.evaluated(),
                        num(s.total.rmse()),
                        num(s.heading.rmse()),
                        num(s.inclination.rmse()),
                        num(s.total.max()),
                        num(s.total.last())
                    )?;
                }
            }
        }
    }
    let with_samples: Vec<&&EvalResult> = ok.iter().filter(|r| r.evaluated() > 0).collect();
    let mean = |f: &dyn Fn(&EvalResult) -> Option<f64>| -> Option<f64> {
        let v: Vec<f64> = with_samples.iter().filter_map(|r| f(r)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let m_total = mean(&|r| r.stats.total.rmse());
    let m_head = mean(&|r| r.stats.heading.rmse());
    let m_incl = mean(&|r| r.stats.inclination.rmse());
    if a.csv {
        let mut cells = vec![String::new(); CSV_HEADER.len()];
        cells[0] = "mean".into();
        cells[3] = mode_name(o.mode).into();
        for (name, v) in [
            ("total_rmse_deg", m_total),
            ("heading_rmse_deg", m_head),
            ("inclination_rmse_deg", m_incl),
        ] {
            if let Some(k) = CSV_HEADER.iter().position(|h| *h == name) {
                cells[k] = deg_cell(v);
            }
        }
        writeln!(out, "{}", cells.join(","))?;
    } else {
        writeln!(
            out,
            "{:<44} {:>8} {} {} {}",
            format!("mean RMSE over {} trials", with_samples.len()),
            "",
            num(m_total),
            num(m_head),
            num(m_incl)
        )?;
    }
    drop(out);
    // Every failure together at the end.
    if failed > 0 {
        eprintln!("{failed} of {} trial(s) failed:", jobs.len());
        for f in &failures {
            eprintln!("{f}");
        }
    }
    if failed > 0 || ok.is_empty() {
        bail!("{failed} trial(s) failed, {missing} without estimate");
    }
    Ok(())
}

type Slot = std::sync::Mutex<Option<Result<EvalResult>>>;

fn run_parallel(
    jobs: &[(String, PathBuf, Option<PathBuf>)],
    n_threads: usize,
    o: &EvalOptions,
) -> Vec<Option<Result<EvalResult>>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let next = AtomicUsize::new(0);
    let slots: Vec<Slot> = jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..n_threads {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some((_, truth, est)) = jobs.get(k) else {
                    break;
                };
                if let Some(est) = est {
                    let r = evaluate(est, truth, o);
                    if let Ok(mut slot) = slots[k].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_else(|p| p.into_inner()))
        .collect()
}

fn mode_name(m: EvalMode) -> &'static str {
    match m {
        EvalMode::NineD => "9d",
        EvalMode::SixD => "6d",
    }
}

/// Columns of `--csv` (angles in degrees; empty = not available).
pub const CSV_HEADER: [&str; 27] = [
    "trial",
    "est",
    "truth",
    "mode",
    "truth_rows",
    "evaluated",
    "excluded",
    "no_truth",
    "no_estimate",
    "estimate_invalid",
    "estimate_rows",
    "estimate_unmatched",
    "truth_rejected",
    "estimate_rejected",
    "heading_offset_deg",
    "total_rmse_deg",
    "total_mean_deg",
    "total_max_deg",
    "total_final_deg",
    "heading_rmse_deg",
    "heading_mean_deg",
    "heading_max_deg",
    "heading_final_deg",
    "inclination_rmse_deg",
    "inclination_mean_deg",
    "inclination_max_deg",
    "inclination_final_deg",
];

fn deg_cell(v: Option<f64>) -> String {
    v.map(|x| ryu::Buffer::new().format(x.to_degrees()).to_string())
        .unwrap_or_default()
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub(crate) fn csv_row(name: &str, r: &EvalResult) -> String {
    let mut c = vec![
        quote(name),
        quote(&r.est.display().to_string()),
        quote(&r.truth.display().to_string()),
        mode_name(r.mode).to_string(),
    ];
    for n in [
        r.truth_rows,
        r.evaluated(),
        r.excluded,
        r.no_truth,
        r.no_estimate,
        r.estimate_invalid,
        r.estimate_rows,
        r.estimate_unmatched,
        r.truth_rejected,
        r.estimate_rejected,
    ] {
        c.push(n.to_string());
    }
    c.push(deg_cell(r.heading_offset_rad));
    for s in [&r.stats.total, &r.stats.heading, &r.stats.inclination] {
        c.extend([s.rmse(), s.mean(), s.max(), s.last()].map(deg_cell));
    }
    c.join(",")
}

/// A number of degrees (given in radians) for the table, 9 characters wide.
fn num(v: Option<f64>) -> String {
    match v {
        None => format!("{:>9}", "-"),
        Some(x) => {
            let d = x.to_degrees();
            if d != 0.0 && d.abs() < 1e-3 {
                format!("{d:>9.2e}")
            } else {
                format!("{d:>9.4}")
            }
        }
    }
}

fn stats_line(name: &str, s: &ErrorStats<f64>) -> String {
    format!(
        "{name:<12} {} {} {} {}\n",
        num(s.rmse()),
        num(s.mean()),
        num(s.max()),
        num(s.last())
    )
}

/// The human-readable report of one evaluation.
pub fn table(r: &EvalResult) -> String {
    let mut s = String::new();
    s += &format!("estimate: {}\n", r.est.display());
    s += &format!(
        "truth:    {} (movement mask {})\n",
        r.truth.display(),
        if r.mask_used { "applied" } else { "not used" }
    );
    s += &format!(
        "samples:  {} evaluated of {} truth rows; skipped: {} movement=0, {} no truth, \
         {} no estimate, {} estimate NaN; {} of {} estimate rows unmatched\n",
        r.evaluated(),
        r.truth_rows,
        r.excluded,
        r.no_truth,
        r.no_estimate,
        r.estimate_invalid,
        r.estimate_unmatched,
        r.estimate_rows
    );
    if r.truth_rejected + r.estimate_rejected > 0 {
        s += &format!(
            "rejected: {} truth rows and {} estimate rows without a valid time \
             (row_invalid / dt_invalid; see stderr)\n",
            r.truth_rejected, r.estimate_rejected
        );
    }
    match r.heading_offset_rad {
        Some(d) => {
            s += &format!(
                "mode:     6d (heading offset {:.4}° removed: circular mean)\n",
                d.to_degrees()
            )
        }
        None => s += "mode:     9d\n",
    }
    s += &format!(
        "{:<12} {:>9} {:>9} {:>9} {:>9}   (degrees)\n",
        "error", "RMSE", "mean", "max", "final"
    );
    s += &stats_line("total", &r.stats.total);
    s += &stats_line("heading", &r.stats.heading);
    s += &stats_line("inclination", &r.stats.inclination);
    s
}

//! `attitude eval`: estimated attitudes against a ground truth with BROAD's metric.
//!
//! What is compared with what (time matching, the movement mask, the counts) is
//! [`crate::io::eval`], the metric [`attitude::metrics::evaluate`]; this module maps the
//! command line onto them, runs batches in parallel, and prints.

use crate::cli::{EvalArgs, EvalMode};
use crate::io::eval::{
    evaluate_files, evaluate_reference, EvalOptions, EvalResult, MaskMode, RefComparison,
};
use crate::io::log::{is_flight_log, FlightLog};
use crate::io::pipeline::{self, Input, InputEdge, RunSpec};
use crate::io::{log_files, trial_name, InputOptions};
use anyhow::{bail, Result};
use attitude::metrics::ErrorStats;
use attitude::Quat;
use std::io::Write;
use std::path::{Path, PathBuf};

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
        (Some(log), None) if is_flight_log(log) => return eval_log(a, log, None),
        (Some(est), Some(log)) if is_flight_log(log) => return eval_log(a, log, Some(est)),
        _ => {}
    }
    match (&a.truth_dir, &a.est_dir, &a.est, &a.truth) {
        (Some(td), Some(ed), _, _) => batch(td, ed, &o, a),
        (_, _, Some(est), Some(truth)) => {
            let r = evaluate_files(est, truth, &o)?;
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
                    c[3] = o.mode.as_str().into();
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
                    let s = &r.score.stats;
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
    let m_total = mean(&|r| r.score.stats.total.rmse());
    let m_head = mean(&|r| r.score.stats.heading.rmse());
    let m_incl = mean(&|r| r.score.stats.inclination.rmse());
    if a.csv {
        let mut cells = vec![String::new(); CSV_HEADER.len()];
        cells[0] = "mean".into();
        cells[3] = o.mode.as_str().into();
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
                    let r = evaluate_files(est, truth, o);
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

fn csv_row(name: &str, r: &EvalResult) -> String {
    let mut c = vec![
        quote(name),
        quote(&r.est.display().to_string()),
        quote(&r.truth.display().to_string()),
        r.score.mode.as_str().to_string(),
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
    c.push(deg_cell(r.score.heading_offset_rad));
    for s in [
        &r.score.stats.total,
        &r.score.stats.heading,
        &r.score.stats.inclination,
    ] {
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
    match r.score.heading_offset_rad {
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
    s += &stats_line("total", &r.score.stats.total);
    s += &stats_line("heading", &r.score.stats.heading);
    s += &stats_line("inclination", &r.score.stats.inclination);
    s
}

/// The default filter's estimate on a flight log (`eval LOG`, `plot LOG`): its times and
/// attitudes (ENU, magnetic north), through the pipeline as `attitude run LOG` makes it. The
/// log stays readable in `input` (its reference, declination and resets).
pub fn default_estimate(input: &mut Input) -> Result<(Vec<f64>, Vec<Quat<f64>>)> {
    let (rows, _) = pipeline::estimate(input, &InputEdge::default(), &RunSpec::default())?;
    Ok(rows.iter().map(|r| (r.t_s, r.q_nav_body)).unzip())
}

/// The declination of a flight log for `eval`, `plot` and `info` by the one rule
/// ([`crate::io::wmm::declination`]: `--declination-deg`, then the World Magnetic Model at
/// `--lat-deg/--lon-deg` or the log's first 3D GNSS fix, then the log's parameter, then 0), set
/// as the log's declination (what 9D scoring turns the estimate by).
pub fn resolve_declination(
    log: &mut FlightLog,
    option_deg: Option<f64>,
    geo: &crate::io::wmm::GeoArgs,
) -> Result<crate::io::wmm::Declination> {
    let d = crate::io::wmm::log_declination(
        log,
        option_deg,
        geo.position()?,
        geo.date,
        crate::io::wmm::today(),
    );
    crate::io::wmm::apply_to_log(log, &d);
    Ok(d)
}

/// `attitude eval LOG` (the default filter run on the log) or `attitude eval EST --truth LOG`.
/// 9D: the declination by [`resolve_declination`], said on stderr.
fn eval_log(a: &EvalArgs, log_path: &Path, est: Option<&Path>) -> Result<()> {
    let mut log = FlightLog::open(log_path, &a.log_opts)?;
    if a.mode == EvalMode::NineD {
        let d = resolve_declination(&mut log, a.declination_deg, &a.geo)?;
        eprintln!("{}: {}", log_path.display(), d.note);
    }
    let mut input = Input::from_flight_log(log);
    let (t, q, name) = match est {
        Some(p) => {
            let tr = super::plot::read_track(p, &Default::default())?;
            (tr.t_s, tr.q_nav_body, p.to_path_buf())
        }
        None => {
            let (t, q) = default_estimate(&mut input)?;
            (t, q, log_path.to_path_buf())
        }
    };
    let Some(log) = input.flight_log() else {
        bail!("internal error: {} is not a flight log", log_path.display());
    };
    let c = evaluate_reference(log, &t, &q, &name, a.mode, a.declination_deg)?;
    let origin = log.imu.first().map_or(0.0, |r| r.t_s);
    let text = if a.csv {
        // The same columns as `eval --csv`; the reset segments are in the table form only.
        format!(
            "{}\n{}\n",
            CSV_HEADER.join(","),
            csv_row(&trial_name(&name), &c.result)
        )
    } else {
        reference_report(&c, origin)
    };
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

/// The report of a comparison with a flight log's reference: the table, then the reference,
/// declination, resets and the heading per segment between resets.
pub fn reference_report(c: &RefComparison, t_origin_s: f64) -> String {
    let mut s = table(&c.result);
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

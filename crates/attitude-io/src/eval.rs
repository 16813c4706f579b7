//! An estimate against a reference: which samples are compared (time matching, the movement
//! mask, missing values, each counted), then the one metric, [`attitude::metrics::evaluate`].
//!
//! Two references, two matching rules:
//! - a truth **file** (FORMAT.md `q_*` columns, e.g. BROAD): [`evaluate_files`] streams both
//!   files and matches every truth row with the estimate row nearest in time, within half the
//!   truth's local sample interval (or `--time-tol-s`); the movement mask selects the rows;
//! - a flight log's **reference attitude** (simulator ground truth or the onboard estimate):
//!   [`evaluate_reference`] matches every reference attitude with the estimate nearest in time
//!   within 1.5 median estimate intervals, turns the estimate to true north by the declination
//!   (9D) and also scores the heading per segment between the onboard estimator's resets.
//!
//! `attitude eval` prints what these return; Python's `broad_errors` and the benches call
//! [`attitude::metrics::evaluate`] on samples that are already aligned.

use crate::log::{magnetic_to_true, FlightLog, Reference, ReferenceKind, ResetEvent};
use crate::{Group, InputOptions, ProblemCounts, Record, RecordReader, RowStatus};
use anyhow::{bail, Result};
use attitude::metrics::{evaluate, ErrorStats, EvalMode, Evaluation};
use attitude::Quat;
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

/// Options of one evaluation of an estimate file against a truth file.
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

/// The result of one evaluation: the score and what was compared (errors in radians).
#[derive(Clone, Debug)]
pub struct EvalResult {
    /// Estimate file.
    pub est: PathBuf,
    /// Truth file.
    pub truth: PathBuf,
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
    /// BROAD's metric over the evaluated samples ([`attitude::metrics::evaluate`]).
    pub score: Evaluation<f64>,
}

impl EvalResult {
    /// Samples that entered the statistics.
    pub fn evaluated(&self) -> u64 {
        self.score.evaluated()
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

/// Evaluates one estimate file against one truth file (see the [module docs](self)).
pub fn evaluate_files(est_path: &Path, truth_path: &Path, o: &EvalOptions) -> Result<EvalResult> {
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
        score: Evaluation::default(),
    };
    // The evaluated pairs, aligned.
    let (mut q_est, mut q_truth): (Vec<Quat<f64>>, Vec<Quat<f64>>) = (vec![], vec![]);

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
        let Some(q) = e.q else {
            r.estimate_invalid += 1;
            continue;
        };
        q_est.push(q);
        q_truth.push(q_gt);
    }
    // Count (and validate) the rest of the estimate file.
    while next_rec(&mut est, &mut r.estimate_rows, &mut r.estimate_rejected)?.is_some() {}
    r.estimate_unmatched = r.estimate_rows - matched;
    r.truth_problems = truth.problems().clone();
    r.estimate_problems = est.problems().clone();
    r.score = evaluate(&q_est, &q_truth, o.mode);
    Ok(r)
}

/// The heading of one stretch between onboard-estimator resets.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Start, s.
    pub t0_s: f64,
    /// End, s.
    pub t1_s: f64,
    /// Heading error as is (9D), rad.
    pub heading: ErrorStats<f64>,
    /// This segment's constant heading offset (circular mean), rad.
    pub offset_rad: f64,
    /// Heading error with that offset removed, rad.
    pub heading_offset_removed: ErrorStats<f64>,
}

/// An estimate compared with a flight log's reference.
#[derive(Clone, Debug)]
pub struct RefComparison {
    /// The BROAD-style summary (the estimate file is the log for `eval LOG`).
    pub result: EvalResult,
    /// Ground truth or onboard estimate.
    pub kind: ReferenceKind,
    /// Its topic.
    pub source: String,
    /// Declination applied to the estimate, rad, and where it came from.
    pub declination: Option<(f64, String)>,
    /// The onboard estimator's resets.
    pub resets: Vec<ResetEvent>,
    /// Heading per segment between resets (one segment when there is none).
    pub segments: Vec<Segment>,
}

/// Compares an estimate `(t_s, q_enu_body)` (magnetic north) with the log's reference: every
/// reference attitude is matched with the estimate nearest in time within 1.5 median estimate
/// intervals; in 9D the estimate is first turned to true north by the declination
/// (`declination_deg` overrides the log's; 0 turns it off); in 6D one heading offset over the
/// whole log is removed. The heading is also scored per segment between the onboard
/// estimator's resets, each with its own offset removed, so that a reset (the onboard heading
/// jumping to a new value) does not count as the estimate's error.
pub fn evaluate_reference(
    log: &FlightLog,
    est_t_s: &[f64],
    est_q: &[Quat<f64>],
    est_name: &Path,
    mode: EvalMode,
    declination_deg: Option<f64>,
) -> Result<RefComparison> {
    let Some(Reference { kind, source, rows }) = log.reference.clone() else {
        bail!(
            "{}: the log has no reference attitude (ground truth or onboard estimate); give --truth",
            log.path.display()
        );
    };
    let declination = match declination_deg {
        Some(d) => Some((d.to_radians(), format!("--declination-deg {d}"))),
        None => log.declination.clone(),
    }
    .filter(|_| mode == EvalMode::NineD);
    let mut dts: Vec<f64> = est_t_s.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    let tol = 1.5 * dts.get(dts.len() / 2).copied().unwrap_or(f64::INFINITY);
    // The matched pairs, aligned, with the reference's times.
    let (mut t, mut q_est, mut q_ref) = (vec![], vec![], vec![]);
    let (mut no_est, mut est_invalid) = (0u64, 0u64);
    let mut used = vec![false; est_t_s.len()];
    for r in &rows {
        let k = est_t_s.partition_point(|t| *t < r.t_s);
        let best = [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter(|&j| j < est_t_s.len())
            .min_by(|&a, &b| {
                (est_t_s[a] - r.t_s)
                    .abs()
                    .total_cmp(&(est_t_s[b] - r.t_s).abs())
            });
        let Some(j) = best.filter(|&j| (est_t_s[j] - r.t_s).abs() <= tol) else {
            no_est += 1;
            continue;
        };
        let q = est_q[j];
        if !q.coords.iter().all(|v| v.is_finite()) {
            est_invalid += 1;
            continue;
        }
        used[j] = true;
        t.push(r.t_s);
        q_est.push(match &declination {
            Some((d, _)) => magnetic_to_true(&q, *d),
            None => q,
        });
        q_ref.push(r.q_nav_body);
    }
    // Segments between resets.
    let mut bounds: Vec<f64> = log.resets.iter().map(|r| r.t_s).collect();
    bounds.push(f64::INFINITY);
    let mut segments = vec![];
    let mut start = 0;
    let mut t0 = t.first().copied().unwrap_or(0.0);
    for b in bounds {
        let end = start + t[start..].partition_point(|t| *t < b);
        let (e, r) = (&q_est[start..end], &q_ref[start..end]);
        if !e.is_empty() {
            let six = evaluate(e, r, EvalMode::SixD);
            segments.push(Segment {
                t0_s: t0,
                t1_s: t[end - 1],
                heading: evaluate(e, r, EvalMode::NineD).stats.heading,
                offset_rad: six.heading_offset_rad.unwrap_or(0.0),
                heading_offset_removed: six.stats.heading,
            });
        }
        start = end;
        t0 = b;
    }
    let result = EvalResult {
        est: est_name.to_path_buf(),
        truth: log.path.clone(),
        mask_used: false,
        truth_rows: rows.len() as u64,
        excluded: 0,
        no_truth: 0,
        no_estimate: no_est,
        estimate_invalid: est_invalid,
        estimate_rows: est_t_s.len() as u64,
        estimate_unmatched: used.iter().filter(|u| !**u).count() as u64,
        truth_rejected: 0,
        estimate_rejected: 0,
        truth_problems: Default::default(),
        estimate_problems: Default::default(),
        score: evaluate(&q_est, &q_ref, mode),
    };
    Ok(RefComparison {
        result,
        kind,
        source,
        declination,
        resets: log.resets.clone(),
        segments,
    })
}

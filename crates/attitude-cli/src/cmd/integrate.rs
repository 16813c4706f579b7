//! `attitude integrate`: gyro-only attitude propagation with one attitude-update method.

use crate::cli::{FamilyArg, IntegrateArgs};
use crate::cmd::{quat_row, ATTITUDE_HEADER};
use crate::io::{CsvWriter, Group, ProblemCounts, Record, RecordReader, RowStatus};
use anyhow::{anyhow, bail, Context, Result};
use attitude::kinematics::{
    AttitudeUpdate, ConingCoefficients, ConingFamily, GyroInterval, Integrator, Method, UpdateError,
};
use attitude::rotation::try_quat_from_wxyz;
use attitude::Quat;

/// What `integrate` did, for messages and tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Data rows read.
    pub rows: u64,
    /// Rows skipped before the first ground-truth attitude.
    pub skipped_before_start: u64,
    /// Attitude updates done (output rows − 1).
    pub updates: u64,
    /// Updates over which the attitude was held because a gyro value was missing.
    pub held_updates: u64,
    /// Rows at the end that did not fill a whole update.
    pub leftover_rows: u64,
    /// The increments came from the dth_* columns.
    pub used_dth: bool,
    /// Gyro intervals per update of the method.
    pub intervals_per_update: u64,
    /// The input's row problems (rows kept, see the row rules in `attitude_io`).
    pub problems: ProblemCounts,
}

/// Parses `--method` with `--samples` / `--family`.
pub fn parse_method(a: &IntegrateArgs) -> Result<Method> {
    let mut m: Method = a
        .method
        .parse()
        .map_err(|e| anyhow!("--method {}: {e}", a.method))?;
    match &mut m {
        Method::RotVec { samples, family } => {
            if let Some(n) = a.samples {
                if n == 0 {
                    bail!("--samples must be at least 1");
                }
                *samples = n;
            }
            if let Some(f) = a.family {
                *family = match f {
                    FamilyArg::Optimal => ConingFamily::ConingOptimal,
                    FamilyArg::Polynomial => ConingFamily::PolynomialFit,
                };
            }
            if ConingCoefficients::new(*samples, *family).is_none() {
                bail!(
                    "--method rotvec: {samples} samples per update with the {} family is not \
                     available (samples 1..=4)",
                    family.name()
                );
            }
        }
        _ => {
            if a.samples.is_some() || a.family.is_some() {
                bail!("--samples and --family apply to --method rotvec only");
            }
        }
    }
    Ok(m)
}

/// Runs `attitude integrate`.
pub fn run(a: &IntegrateArgs) -> Result<()> {
    let s = integrate(a)?;
    eprintln!(
        "{}: {} rows: {} skipped before the first ground truth, {} updates of {} interval(s), \
         {} left over; gyro input: {}",
        a.input.display(),
        s.rows,
        s.skipped_before_start,
        s.updates,
        s.intervals_per_update,
        s.leftover_rows,
        if s.used_dth {
            "dth_* increments"
        } else {
            "rates"
        }
    );
    if s.leftover_rows > 0 {
        eprintln!(
            "note: the last {} row(s) of {} do not fill a whole update and were not integrated",
            s.leftover_rows,
            a.input.display()
        );
    }
    if !s.problems.is_empty() {
        eprintln!(
            "{}: {}; the updates over row_invalid / dt_invalid rows held the attitude",
            a.input.display(),
            s.problems.describe()
        );
    }
    Ok(())
}

/// Integrates and returns what was done (the output file is complete on `Ok`).
pub fn integrate(a: &IntegrateArgs) -> Result<Summary> {
    let method = parse_method(a)?;
    let mut rows = RecordReader::open(&a.input, &a.input_opts)?;
    let path = a.input.display().to_string();
    let use_dth = method.uses_increment() && rows.has_dth() && !a.ignore_dth;
    let has_gyr = rows.has_gyr();
    if !has_gyr && !use_dth {
        bail!(
            "{path}: no gyro columns gyr_x,gyr_y,gyr_z (or --col-gyr){}; the header has: {}",
            if rows.has_dth() {
                " (dth_* columns are used by the increment methods exp, dcm and rotvec only)"
            } else {
                ""
            },
            rows.header().join(",")
        );
    }
    // Accelerometer and magnetometer are not used (not parsed); dth only by increment methods.
    rows.ignore(Group::Acc);
    rows.ignore(Group::Mag);
    rows.ignore(Group::Movement);
    if !use_dth {
        rows.ignore(Group::Dth);
    }
    let mut s = Summary {
        used_dth: use_dth,
        ..Summary::default()
    };

    // The initial attitude and the first row.
    let initial = match &a.initial {
        Some(txt) => Some(parse_quat(txt)?),
        None => None,
    };
    let from_truth = initial.is_none() && rows.has_q();
    let first = loop {
        let Some(r) = rows.next() else {
            if from_truth && s.rows > 0 {
                bail!("{path}: no row has a ground-truth attitude; give --initial w,x,y,z");
            }
            bail!("{path}: no data rows");
        };
        let r = r?;
        s.rows += 1;
        if r.row_status() != RowStatus::Ok {
            // No usable time: counted with the row problems, not a start.
            continue;
        }
        if !from_truth || r.q.is_some() {
            break r;
        }
        s.skipped_before_start += 1;
    };
    if s.skipped_before_start > 0 {
        eprintln!(
            "note: {} row(s) before the first ground-truth attitude (line {}) skipped",
            s.skipped_before_start, first.line
        );
    }
    let q0 = initial.or(first.q).unwrap_or_else(Quat::identity);

    let mut integ =
        Integrator::<f64>::new(method, q0).map_err(|e| anyhow::anyhow!("{method}: {e}"))?;
    let per_update = integ.intervals_per_update();
    s.intervals_per_update = per_update as u64;
    let mut out = CsvWriter::create(&a.output, &ATTITUDE_HEADER)?;
    out.write_row(&quat_row(first.t_s, &integ.attitude()))?;

    let mut buf: Vec<GyroInterval<f64>> = Vec::with_capacity(per_update);
    let mut bad_line: Option<u64> = None;
    let mut first_held_line: Option<u64> = None;
    let mut prev: Record = first;
    // A rejected row (row_invalid, dt_invalid) is skipped: the next interval runs from the
    // previous valid row (its time kept) and is held, since the motion over it is unknown.
    let mut over_rejected = false;
    for r in rows.by_ref() {
        let r = r?;
        s.rows += 1;
        if r.row_status() != RowStatus::Ok {
            over_rejected = true;
            continue;
        }
        let dt = r.t_s - prev.t_s;
        let held = std::mem::take(&mut over_rejected);
        let gyr = |g: Option<attitude::Vec3<f64>>| g.filter(|_| !held);
        let iv = match (
            use_dth,
            gyr(prev.gyr_rad_s),
            gyr(r.gyr_rad_s),
            gyr(r.dth_rad),
        ) {
            (true, Some(w0), Some(w1), Some(d)) => Some(GyroInterval {
                dtheta_rad: Some(d),
                ..GyroInterval::from_rates(dt, w0, w1)
            }),
            (true, _, _, Some(d)) => Some(GyroInterval::from_increment(dt, d)),
            (false, Some(w0), Some(w1), _) => Some(GyroInterval::from_rates(dt, w0, w1)),
            _ => None,
        };
        match iv {
            Some(iv) => buf.push(iv),
            None => {
                // Placeholder keeps the update's row count; the update is held.
                bad_line.get_or_insert(r.line);
                buf.push(GyroInterval::from_rates(
                    dt,
                    Default::default(),
                    Default::default(),
                ));
            }
        }
        if buf.len() == per_update {
            if let Some(l) = bad_line.take() {
                s.held_updates += 1;
                first_held_line.get_or_insert(l);
            } else if let Err(e) = integ.update(&buf) {
                // The output is not written (`out` is dropped unfinished).
                return Err(match e {
                    UpdateError::EulerSingularity { .. } => anyhow!(
                        "{path}:{}: {method}: {e} in the update from t = {} s to t = {} s \
                         (use a quaternion method); no output written",
                        r.line,
                        prev_update_t(&buf, r.t_s),
                        r.t_s
                    ),
                    _ => anyhow!(
                        "{path}:{}: {method}: update ending at t = {} s failed: {e}",
                        r.line,
                        r.t_s
                    ),
                });
            }
            s.updates += 1;
            out.write_row(&quat_row(r.t_s, &integ.attitude()))?;
            buf.clear();
        }
        prev = r;
    }
    s.leftover_rows = buf.len() as u64;
    s.problems = rows.problems().clone();
    out.finish()
        .with_context(|| format!("writing {}", a.output.display()))?;
    if s.held_updates > 0 {
        eprintln!(
            "warning: {} update(s) held the attitude because a gyro value was missing or a row \
             was rejected (first at line {})",
            s.held_updates,
            first_held_line.unwrap_or(0)
        );
    }
    Ok(s)
}

/// The time at the start of the current update.
fn prev_update_t(buf: &[GyroInterval<f64>], t_end: f64) -> f64 {
    t_end - buf.iter().map(|i| i.dt_s).sum::<f64>()
}

/// Parses `w,x,y,z` into a unit quaternion.
pub fn parse_quat(s: &str) -> Result<Quat<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| c.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("--initial '{s}': expected four numbers w,x,y,z"))?;
    let arr: [f64; 4] = v
        .try_into()
        .map_err(|_| anyhow!("--initial '{s}': expected four numbers w,x,y,z"))?;
    try_quat_from_wxyz(arr).ok_or_else(|| anyhow!("--initial '{s}': not a valid quaternion"))
}

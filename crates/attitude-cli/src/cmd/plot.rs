//! `attitude plot`: roll/pitch/yaw and error angle of estimates against the truth.

use crate::cli::PlotArgs;
use crate::io::csv::{Group, RecordReader};
use crate::io::log::{magnetic_to_true, FlightLog};
use crate::io::pipeline::Input;
use crate::io::{trial_name, InputOptions, RowStatus};
use crate::plot::{plot_attitude, Track};
use anyhow::{bail, Result};
use attitude::Quat;
use std::path::Path;

/// Reads the attitude track of a file (rows without a quaternion keep a NaN attitude so the
/// plot breaks its lines there).
pub fn read_track(path: &Path, opts: &InputOptions) -> Result<Track> {
    let mut rows = RecordReader::open(path, opts)?;
    for g in [
        Group::Gyr,
        Group::Acc,
        Group::Mag,
        Group::Dth,
        Group::Movement,
    ] {
        rows.ignore(g);
    }
    rows.require_q()?;
    let mut t_s = vec![];
    let mut q_nav_body = vec![];
    let nan = Quat::new_unchecked(nalgebra::Quaternion::new(
        f64::NAN,
        f64::NAN,
        f64::NAN,
        f64::NAN,
    ));
    for r in rows.by_ref() {
        let r = r?;
        // A row without a valid time has no place on the time axis (counted below).
        if r.row_status() != RowStatus::Ok {
            continue;
        }
        t_s.push(r.t_s);
        q_nav_body.push(r.q.unwrap_or(nan));
    }
    if !rows.problems().is_empty() {
        eprintln!(
            "{}: {}; rows without a valid time are not plotted",
            path.display(),
            rows.problems().describe()
        );
    }
    Ok(Track {
        name: trial_name(path),
        t_s,
        q_nav_body,
    })
}

/// Runs `attitude plot`.
pub fn run(a: &PlotArgs) -> Result<()> {
    if crate::io::log::is_flight_log(&a.input) {
        return plot_log(a);
    }
    let first = read_track(&a.input, &a.input_opts)?;
    let mut estimates = vec![];
    for e in &a.estimates {
        let o = InputOptions {
            strict: a.input_opts.strict,
            ..InputOptions::default()
        };
        estimates.push(read_track(e, &o)?);
    }
    let (truth, estimates) = if estimates.is_empty() {
        (None, vec![first])
    } else {
        let mut t = first;
        t.name = "truth".into();
        (Some(t), estimates)
    };
    if estimates.iter().all(|e| e.t_s.is_empty()) {
        bail!("nothing to plot: the files have no rows");
    }
    let title = a.title.clone().unwrap_or_else(|| trial_name(&a.input));
    plot_attitude(truth.as_ref(), &estimates, &a.output, &title)?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}

/// The reference of a flight log as a plot track.
pub fn reference_track(log: &FlightLog) -> Result<Track> {
    let Some(r) = &log.reference else {
        bail!("{}: the log has no reference attitude", log.path.display());
    };
    Ok(Track {
        name: format!("{} ({})", r.source, r.kind.as_str()),
        t_s: r.rows.iter().map(|r| r.t_s).collect(),
        q_nav_body: r.rows.iter().map(|r| r.q_nav_body).collect(),
    })
}

/// `attitude plot LOG [EST…] -o OUT`: the log's reference as the truth; without estimates, the
/// default filter's estimate on the log (declination applied, as `eval` does).
fn plot_log(a: &PlotArgs) -> Result<()> {
    let mut log = FlightLog::open(&a.input, &a.log_opts)?;
    // eval's declination (WMM at the log's fix, else its parameter), said on stderr.
    let d = super::eval::resolve_declination(&mut log, None, &Default::default())?;
    eprintln!("{}: {}", a.input.display(), d.note);
    let mut input = Input::from_flight_log(log);
    let Some(log) = input.flight_log() else {
        bail!("internal error: {} is not a flight log", a.input.display());
    };
    let truth = reference_track(log)?;
    let mut estimates = vec![];
    for e in &a.estimates {
        estimates.push(read_track(e, &Default::default())?);
    }
    if estimates.is_empty() {
        let (t_s, q) = super::eval::default_estimate(&mut input)?;
        let d = input
            .flight_log()
            .and_then(|l| l.declination.as_ref())
            .map_or(0.0, |d| d.0);
        estimates.push(Track {
            name: "default filter".into(),
            t_s,
            q_nav_body: q.iter().map(|q| magnetic_to_true(q, d)).collect(),
        });
    }
    let title = a.title.clone().unwrap_or_else(|| trial_name(&a.input));
    plot_attitude(Some(&truth), &estimates, &a.output, &title)?;
    eprintln!("wrote {}", a.output.display());
    Ok(())
}

//! `attitude info LOG`: what a flight log holds and what `run` would use.

use crate::cli::InfoArgs;
use crate::io::log::{FlightLog, ReferenceKind};
use anyhow::Result;

/// The report of `attitude info` for a read log.
pub fn describe(log: &FlightLog) -> String {
    let mut s = String::new();
    use std::fmt::Write;
    let _ = writeln!(s, "{}: {}", log.path.display(), log.format.as_str());
    let _ = writeln!(
        s,
        "{:<36} {:>4} {:>8} {:>9} {:>10}  used as",
        "topic / message", "inst", "count", "rate Hz", "duration s"
    );
    for st in &log.streams {
        let name = if st.kind.is_empty() {
            st.name.clone()
        } else {
            format!("{} ({})", st.name, st.kind)
        };
        let _ = writeln!(
            s,
            "{:<36} {:>4} {:>8} {:>9} {:>10}  {}",
            name,
            st.instance,
            st.count,
            st.rate_hz()
                .map(|r| format!("{r:.1}"))
                .unwrap_or("-".into()),
            st.span_s
                .map(|(a, b)| format!("{:.2}", b - a))
                .unwrap_or("-".into()),
            st.role.unwrap_or("")
        );
    }
    let _ = writeln!(s, "run would use:");
    let _ = writeln!(
        s,
        "  imu        {}: {} samples over {:.2} s (t = {:.3} … {:.3} s)",
        log.imu_source,
        log.imu.len(),
        log.duration_s(),
        log.imu.first().map_or(0.0, |r| r.t_s),
        log.imu.last().map_or(0.0, |r| r.t_s),
    );
    match &log.mag_source {
        Some(m) => {
            let _ = writeln!(
                s,
                "  mag        {m}: {} samples at their own time stamps (separate updates)",
                log.mag.len()
            );
        }
        None => {
            let _ = writeln!(s, "  mag        none (6D)");
        }
    }
    match &log.gnss_source {
        Some(g) => {
            let vel = log.gnss.iter().filter(|r| r.vel_enu_m_s.is_some()).count();
            let delay = log.gnss.first().map_or(0.0, |r| r.delay_s());
            let _ = writeln!(
                s,
                "  gnss       {g}: {} samples with a 3D fix ({vel} with velocity), valid {:.3} s \
                 before their arrival",
                log.gnss.len(),
                delay
            );
        }
        None => {
            let _ = writeln!(s, "  gnss       none");
        }
    }
    match &log.airspeed_source {
        Some(a) => {
            let _ = writeln!(s, "  airspeed   {a}: {} samples", log.airspeed.len());
        }
        None => {
            let _ = writeln!(s, "  airspeed   none");
        }
    }
    match &log.reference {
        Some(r) => {
            let _ = writeln!(
                s,
                "  reference  {} ({}): {} attitudes{}",
                r.source,
                r.kind.as_str(),
                r.rows.len(),
                if r.kind == ReferenceKind::Onboard {
                    ", heading against true north"
                } else {
                    ""
                }
            );
        }
        None => {
            let _ = writeln!(s, "  reference  none");
        }
    }
    match &log.declination {
        Some((d, src)) => {
            let _ = writeln!(s, "  declination {:.3}° ({src})", d.to_degrees());
        }
        None => {
            let _ = writeln!(s, "  declination not in the log (give --declination-deg)");
        }
    }
    if log.resets.is_empty() {
        let _ = writeln!(s, "  resets     none found");
    }
    for r in &log.resets {
        let _ = writeln!(
            s,
            "  reset      t = {:.3} s ({:.3} s into the log), {:.1}° ({})",
            r.t_s,
            r.t_s - log.imu.first().map_or(0.0, |i| i.t_s),
            r.angle_rad.to_degrees(),
            r.source
        );
    }
    for n in &log.notes {
        let _ = writeln!(s, "  note: {n}");
    }
    s
}

/// The report's line on the mountings `run` would apply with the same options.
pub fn mounting_line(m: &crate::io::pipeline::Mountings) -> String {
    if m.is_identity() {
        "  mounting   none (the log's axes are the body's; --imu-rotation, --mag-rotation)\n".into()
    } else {
        format!("  mounting   IMU {}, magnetometer {} (sensor axes to body axes, after any calibration)\n", m.imu, m.mag)
    }
}

/// Runs `attitude info`.
/// The declination line is `eval`'s (9D) by the one rule, with its source.
pub fn run(a: &InfoArgs) -> Result<()> {
    let mountings = a.mounting.mountings()?;
    use crate::io::wmm::DeclinationSource;
    let mut log = FlightLog::open(&a.input, &a.log_opts)?;
    let param = log.declination.clone();
    let d = super::eval::resolve_declination(&mut log, a.declination_deg, &a.geo)?;
    if let Some(x) = a.declination_deg {
        log.declination = Some((x.to_radians(), format!("--declination-deg {x}")));
    }
    if let (DeclinationSource::Wmm(_) | DeclinationSource::Option, Some((rad, what))) =
        (&d.source, param)
    {
        log.notes.push(format!(
            "the log's declination {:.3}° ({what}) is not used: --declination-deg, then the World \
             Magnetic Model at the log's first GNSS fix, come before it",
            rad.to_degrees()
        ));
    }
    let mut report = describe(&log);
    report += &mounting_line(&mountings);
    use std::io::Write;
    std::io::stdout().lock().write_all(report.as_bytes())?;
    Ok(())
}

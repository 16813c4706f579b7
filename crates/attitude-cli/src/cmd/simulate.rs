//! `attitude simulate coning|faults`: synthetic logs with exact ground truth.

use crate::cli::{ConingArgs, FaultsArgs, MotionCmd, SimulateArgs};
use crate::io::CsvWriter;
use anyhow::{bail, Result};
use attitude::rotation::{quat_to_wxyz, up_in_body};
use attitude::sim::{Coning, Motion};
use attitude::Vec3;

pub use attitude::sim::{GRAVITY_M_S2, MAG_ENU_UT};

/// Runs `attitude simulate`.
pub fn run(a: &SimulateArgs) -> Result<()> {
    match &a.motion {
        MotionCmd::Coning(c) => coning(c),
        MotionCmd::Faults(f) => faults(f),
    }
}

fn faults(a: &FaultsArgs) -> Result<()> {
    use attitude::sim::faults::{Quantity, Scenario};
    if a.list {
        for s in Scenario::all() {
            let checks: Vec<String> = s
                .checks()
                .iter()
                .map(|c| {
                    let q = match c.quantity {
                        Quantity::Total => "total",
                        Quantity::Inclination => "incl",
                        Quantity::Heading => "heading",
                    };
                    let to = if c.to_s > 1e8 {
                        "end".to_string()
                    } else {
                        format!("{}", c.to_s)
                    };
                    format!("{q} < {}° in [{}, {to}) s", c.limit_deg, c.from_s)
                })
                .collect();
            println!("{}\t{} s\t{}", s.name(), s.duration_s(), checks.join("; "));
        }
        return Ok(());
    }
    let name = a.scenario.as_deref().unwrap_or_default();
    let Some(sc) = Scenario::from_name(name) else {
        let names: Vec<&str> = Scenario::all().map(|s| s.name()).collect();
        bail!("unknown scenario `{name}`; one of: {}", names.join(", "));
    };
    if !(a.rate_hz.is_finite() && a.rate_hz >= 1.0 && a.rate_hz <= 1e5) {
        bail!("--rate-hz must be within 1 ..= 100000");
    }
    let Some(out) = &a.output else {
        bail!("-o/--output is required");
    };
    let header = [
        "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
        "q_w", "q_x", "q_y", "q_z", "t_true", "fault",
    ];
    let mut w = CsvWriter::create(out, &header)?;
    let mut row = Vec::with_capacity(header.len());
    for r in sc.rows::<f64>(a.rate_hz) {
        row.clear();
        row.push(r.t_s);
        row.extend(r.gyr_rad_s.iter());
        row.extend(r.acc_m_s2.iter());
        row.extend(r.mag_ut.iter());
        row.extend(quat_to_wxyz(&r.q_nav_body));
        row.push(r.t_true_s);
        row.push(if r.faulty { 1.0 } else { 0.0 });
        w.write_row(&row)?;
    }
    w.finish()
}

fn coning(a: &ConingArgs) -> Result<()> {
    let checks = [
        (
            a.half_angle_deg.is_finite(),
            "--half-angle-deg must be finite",
        ),
        (a.freq_hz.is_finite(), "--freq-hz must be finite"),
        (
            a.rate_hz.is_finite() && a.rate_hz > 0.0,
            "--rate-hz must be > 0",
        ),
        (
            a.duration_s.is_finite() && a.duration_s >= 0.0,
            "--duration-s must be >= 0",
        ),
    ];
    for (ok, msg) in checks {
        if !ok {
            bail!("{msg}");
        }
    }
    let n_f = (a.duration_s * a.rate_hz + 1e-9).floor() + 1.0;
    if n_f > 1e8 {
        bail!("{n_f} samples is too many (limit 1e8)");
    }
    let n = n_f as u64;
    let motion = Coning {
        half_angle_rad: a.half_angle_deg.to_radians(),
        freq_hz: a.freq_hz,
    };
    write_motion(&motion, a.rate_hz, n, a.mag, &a.output)
}

/// Writes `n` samples at `t = k / rate_hz` of a motion with closed-form truth.
pub fn write_motion(
    motion: &impl Motion<f64>,
    rate_hz: f64,
    n: u64,
    mag: bool,
    out: &std::path::Path,
) -> Result<()> {
    let mut header = vec!["t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"];
    if mag {
        header.extend(["mag_x", "mag_y", "mag_z"]);
    }
    header.extend(["q_w", "q_x", "q_y", "q_z", "dth_x", "dth_y", "dth_z"]);
    let mut w = CsvWriter::create(out, &header)?;
    let m_nav = Vec3::from(MAG_ENU_UT);
    let mut row = Vec::with_capacity(header.len());
    for k in 0..n {
        let t = k as f64 / rate_hz;
        let t_prev = (k as f64 - 1.0) / rate_hz;
        let q = motion.attitude(t);
        let gyr = motion.rate_body(t);
        let acc = up_in_body(&q) * GRAVITY_M_S2;
        let dth = motion.increment_body(t_prev, t);
        row.clear();
        row.push(t);
        row.extend(gyr.iter());
        row.extend(acc.iter());
        if mag {
            row.extend((q.inverse() * m_nav).iter());
        }
        row.extend(quat_to_wxyz(&q));
        row.extend(dth.iter());
        w.write_row(&row)?;
    }
    w.finish()
}

/// The CSV header of [`write_flight_csv`] (FORMAT.md columns, plus the angle increments).
pub const FLIGHT_CSV_HEADER: [&str; 17] = [
    "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z", "q_w",
    "q_x", "q_y", "q_z", "dth_x", "dth_y", "dth_z",
];

/// Writes a simulated flight as CSV (FORMAT.md columns `t, gyr_*, acc_*, mag_*, q_w..q_z`, then
/// `dth_*`), every value with full `f64` precision (shortest round-trip representation), through
/// the project's one writer (gzip by name, atomic).
pub fn write_flight_csv(
    samples: &[attitude::sim::flight::FlightSample],
    path: &std::path::Path,
) -> Result<()> {
    let mut w = CsvWriter::create(path, &FLIGHT_CSV_HEADER)?;
    let mut row: Vec<f64> = Vec::with_capacity(FLIGHT_CSV_HEADER.len());
    for s in samples {
        row.clear();
        row.push(s.t_s);
        for v in [&s.gyr_rad_s, &s.acc_m_s2, &s.mag_ut] {
            row.extend(v.iter());
        }
        row.extend(quat_to_wxyz(&s.q_nav_body_true));
        row.extend(s.dtheta_rad.iter());
        w.write_row(&row)?;
    }
    w.finish()
}

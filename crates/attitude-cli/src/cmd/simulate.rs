//! `attitude simulate coning`: a synthetic log with exact ground truth.

use crate::cli::{ConingArgs, MotionCmd, SimulateArgs};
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
    }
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

//! `attitude-bench`: runs the Rust peer crates on recorded logs so that their accuracy can be
//! measured with the same evaluation (`attitude eval`) as attitude's own filters.
//!
//! ```text
//! cargo run --release -p attitude-bench -- broad-peers [--data DIR] [--out DIR] [--kp 2] [--ki K] [--beta 0.1]
//! ```
//! writes `OUT/<peer>/<trial>.csv` (`t,q_w,q_x,q_y,q_z`, one row per input row, ENU) for:
//!
//! | name | crate | configuration |
//! |---|---|---|
//! | `ahrs_mahony_{9d,6d}` | `ahrs` 0.8 `Mahony` | `--kp`, `--ki` (default: the tutorial's gains as our Mahony's defaults) |
//! | `ahrs_madgwick_{9d,6d}` | `ahrs` 0.8 `Madgwick` | `--beta` (default 0.1) |
//! | `vqf_rs_6d` | `vqf` 0.4 `Vqf` | default parameters; the crate has no magnetometer update |
//! | `imu_fusion_{9d,6d}` | `imu-fusion` 0.2 | ENU, gain 0.5, gyro range 2000 °/s, rejection 10°/10°, recovery 5 s, gyro offset estimator |
//!
//! The `ahrs` crate's filters use an NWU earth frame (magnetic reference `(b_x, 0, b_z)`): their
//! output is turned into ENU by `q_enu = q_z(+90°) ⊗ q_nwu`, as BROAD's own case study does.
//! All peers start from their own initial state (identity); BROAD's metric excludes the initial
//! rest phase, which is there for initialization.

use anyhow::{bail, Context, Result};
use attitude_io::{log_files, trial_name, CsvWriter, InputOptions, RecordReader};
use std::path::{Path, PathBuf};

/// The columns a peer needs from a log (a missing value is NaN; rows with problems are kept,
/// as `attitude run` keeps them, and reported on stderr).
struct Log {
    t: Vec<f64>,
    gyr: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    mag: Vec<[f64; 3]>,
}

fn read_log(path: &Path) -> Result<Log> {
    let mut rows = RecordReader::open(path, &InputOptions::default())?;
    for (has, what) in [
        (rows.has_gyr(), "gyr"),
        (rows.has_acc(), "acc"),
        (rows.has_mag(), "mag"),
    ] {
        if !has {
            bail!("{}: no {what}_x,{what}_y,{what}_z columns", path.display());
        }
    }
    let mut log = Log {
        t: vec![],
        gyr: vec![],
        acc: vec![],
        mag: vec![],
    };
    let a = |v: Option<attitude::Vec3<f64>>| v.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]);
    for r in rows.by_ref() {
        let r = r?;
        log.t.push(r.t_s);
        log.gyr.push(a(r.gyr_rad_s));
        log.acc.push(a(r.acc_m_s2));
        log.mag.push(a(r.mag));
    }
    if !rows.problems().is_empty() {
        eprintln!("{}: {}", path.display(), rows.problems().describe());
    }
    Ok(log)
}

fn write_est(path: &Path, t: &[f64], q: &[[f64; 4]]) -> Result<()> {
    std::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))?;
    let mut w = CsvWriter::create(path, &["t", "q_w", "q_x", "q_y", "q_z"])?;
    for (t, q) in t.iter().zip(q) {
        w.write_row(&[*t, q[0], q[1], q[2], q[3]])?;
    }
    w.finish()
}

/// `q_enu_body = q_z(+90°) ⊗ q_nwu_body`, in `[w, x, y, z]`.
fn nwu_to_enu(q: [f64; 4]) -> [f64; 4] {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    // (h, 0, 0, h) ⊗ (w, x, y, z)
    [h * (w - z), h * (x - y), h * (y + x), h * (z + w)]
}

fn run_ahrs(log: &Log, kp: f64, ki: f64, beta: f64) -> Vec<(&'static str, Vec<[f64; 4]>)> {
    use ahrs::{Ahrs, Madgwick, Mahony};
    use nalgebra034::Vector3;
    let dt = (log.t[log.t.len() - 1] - log.t[0]) / (log.t.len() - 1) as f64;
    let v = |a: &[f64; 3]| Vector3::new(a[0], a[1], a[2]);
    let mut out = vec![];
    for nine in [true, false] {
        let mut mahony = Mahony::new(dt, kp, ki);
        let mut madgwick = Madgwick::new(dt, beta);
        let (mut qa, mut qb) = (vec![], vec![]);
        for k in 0..log.t.len() {
            let (g, a, m) = (v(&log.gyr[k]), v(&log.acc[k]), v(&log.mag[k]));
            // On an error (zero-norm vector) the crate leaves its state unchanged.
            if nine {
                let _ = mahony.update(&g, &a, &m);
                let _ = madgwick.update(&g, &a, &m);
            } else {
                let _ = mahony.update_imu(&g, &a);
                let _ = madgwick.update_imu(&g, &a);
            }
            let q = mahony.quat;
            qa.push(nwu_to_enu([q.w, q.i, q.j, q.k]));
            let q = madgwick.quat;
            qb.push(nwu_to_enu([q.w, q.i, q.j, q.k]));
        }
        if nine {
            out.push(("ahrs_mahony_9d", qa));
            out.push(("ahrs_madgwick_9d", qb));
        } else {
            out.push(("ahrs_mahony_6d", qa));
            out.push(("ahrs_madgwick_6d", qb));
        }
    }
    out
}

fn run_vqf_rs(log: &Log) -> Vec<(&'static str, Vec<[f64; 4]>)> {
    use nalgebra033::Vector3;
    let dt = (log.t[log.t.len() - 1] - log.t[0]) / (log.t.len() - 1) as f64;
    let d = std::time::Duration::from_secs_f64(dt);
    let mut f = vqf::Vqf::new(d, d, vqf::VqfParameters::default());
    let v = |a: &[f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let mut q6 = vec![];
    for k in 0..log.t.len() {
        f.update(v(&log.gyr[k]), v(&log.acc[k]));
        let q = f.orientation();
        q6.push([q.w as f64, q.i as f64, q.j as f64, q.k as f64]);
    }
    vec![("vqf_rs_6d", q6)]
}

fn run_imu_fusion(log: &Log) -> Vec<(&'static str, Vec<[f64; 4]>)> {
    use imu_fusion::{
        FusionAhrs, FusionAhrsSettings, FusionConvention, FusionGyrOffset, FusionVector,
    };
    let dt = (log.t[log.t.len() - 1] - log.t[0]) / (log.t.len() - 1) as f64;
    let rate = (1.0 / dt).round() as u32;
    let mut out = vec![];
    for nine in [true, false] {
        let mut s = FusionAhrsSettings::new();
        s.convention = FusionConvention::ENU;
        s.gain = 0.5;
        s.gyr_range = 2000.0;
        s.acc_rejection = 10.0;
        s.mag_rejection = 10.0;
        s.recovery_trigger_period = 5 * rate as i32;
        let mut ahrs = FusionAhrs::new();
        ahrs.update_settings(s);
        let mut offset = FusionGyrOffset::new(rate);
        let mut q = vec![];
        let deg = 180.0 / std::f64::consts::PI;
        for k in 0..log.t.len() {
            let g = log.gyr[k];
            let a = log.acc[k];
            let m = log.mag[k];
            let gyr = offset.update(FusionVector::new(
                (g[0] * deg) as f32,
                (g[1] * deg) as f32,
                (g[2] * deg) as f32,
            ));
            let acc = FusionVector::new(
                (a[0] / 9.81) as f32,
                (a[1] / 9.81) as f32,
                (a[2] / 9.81) as f32,
            );
            if nine {
                let mag = FusionVector::new(m[0] as f32, m[1] as f32, m[2] as f32);
                ahrs.update(gyr, acc, mag, dt as f32);
            } else {
                ahrs.update_no_mag(gyr, acc, dt as f32);
            }
            let p = ahrs.quaternion;
            q.push([p.w as f64, p.x as f64, p.y as f64, p.z as f64]);
        }
        out.push((
            if nine {
                "imu_fusion_9d"
            } else {
                "imu_fusion_6d"
            },
            q,
        ));
    }
    out
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) != Some("broad-peers") {
        bail!("usage: attitude-bench broad-peers [--data DIR] [--out DIR] [--kp 2] [--ki K] [--beta 0.1]");
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut data = std::env::var_os("ATTITUDE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/data"));
    let mut out = root.join("out/peers");
    let (mut kp, mut ki, mut beta) = (2.0, attitude_default_ki(), 0.1);
    let mut it = args[1..].iter();
    while let Some(a) = it.next() {
        let mut val = || it.next().cloned().context("missing value");
        match a.as_str() {
            "--data" => data = PathBuf::from(val()?),
            "--out" => out = PathBuf::from(val()?),
            "--kp" => kp = val()?.parse()?,
            "--ki" => ki = val()?.parse()?,
            "--beta" => beta = val()?.parse()?,
            _ => bail!("unknown option {a}"),
        }
    }
    let broad = data.join("broad");
    if !broad.is_dir() {
        println!(
            "BROAD data not found at {} (set ATTITUDE_DATA); nothing to do",
            broad.display()
        );
        return Ok(());
    }
    for f in log_files(&broad)? {
        let trial = trial_name(&f);
        let log = read_log(&f)?;
        let mut est = run_ahrs(&log, kp, ki, beta);
        est.extend(run_vqf_rs(&log));
        est.extend(run_imu_fusion(&log));
        for (name, q) in est {
            write_est(&out.join(name).join(format!("{trial}.csv")), &log.t, &q)?;
        }
        eprintln!("{trial}: {} samples", log.t.len());
    }
    Ok(())
}

/// The Ki of attitude's Mahony defaults, so the `ahrs` crate's Mahony runs with the same gains.
fn attitude_default_ki() -> f64 {
    // The tutorial's per-sample Ki = 0.001 at 100 Hz, in 1/s (see attitude::filter::mahony).
    0.1
}

//! Evaluates `Robust` (online 9D / 6D and offline) on the BROAD trials with the BROAD metric
//! (`shared/data/broad/README.md`):
//!
//! ```text
//! e = q_est ⊗ q_gt⁻¹;  total 2·acos|e_w|;  heading 2·atan|e_z/e_w|;  inclination 2·acos√(e_w²+e_z²)
//! per trial: RMSE over samples with movement = 1 and ground truth present; mean over trials.
//! 6D: one constant heading offset (circular mean of the signed heading error over the
//! evaluated samples) is removed before the total error is computed.
//! ```
//!
//! ```text
//! cargo run --release -p attitude --example broad_eval [-- --est-dir DIR] [--trial SUBSTR]
//!                                                      [--no-offline] [--set NAME=VALUE]...
//!                                                      [--out-dir DIR] [--f32]
//! ```
//! `--f32` runs the online filter in `f32` (default parameters). `--est-dir DIR` evaluates estimates `DIR/<trial>.csv` (columns `t,q_w,q_x,q_y,q_z`) instead of
//! running the filter (9D and 6D metrics). Data: `$ATTITUDE_DATA/broad`, else
//! `../shared/data/broad` relative to the workspace root.

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::rotation::quat_from_wxyz;
use attitude::{Quat, Vec3};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

struct Trial {
    name: String,
    t: Vec<f64>,
    gyr: Vec<Vec3<f64>>,
    acc: Vec<Vec3<f64>>,
    mag: Vec<Vec3<f64>>,
    gt: Vec<Option<Quat<f64>>>,
    movement: Vec<bool>,
}

fn parse_f(s: &str) -> f64 {
    // Tolerate numbers written as `np.float64(x)` by a peer script.
    let s = s.trim();
    let s = s
        .strip_prefix("np.float64(")
        .and_then(|r| r.strip_suffix(')'))
        .unwrap_or(s);
    if s.is_empty() {
        f64::NAN
    } else {
        s.parse().unwrap_or(f64::NAN)
    }
}

fn read_trial(path: &Path) -> std::io::Result<Trial> {
    let f = std::fs::File::open(path)?;
    let r = BufReader::new(flate2::read::GzDecoder::new(f));
    let mut lines = r.lines();
    let header = lines.next().transpose()?.unwrap_or_default();
    let cols: Vec<&str> = header.split(',').map(|c| c.trim()).collect();
    let idx = |n: &str| cols.iter().position(|c| *c == n).expect("column missing");
    let ix = [
        "t", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y", "mag_z",
        "q_w", "q_x", "q_y", "q_z", "movement",
    ]
    .map(idx);
    let name = path
        .file_name()
        .unwrap()
        .to_string_lossy()
        .trim_end_matches(".csv.gz")
        .to_string();
    let mut tr = Trial {
        name,
        t: vec![],
        gyr: vec![],
        acc: vec![],
        mag: vec![],
        gt: vec![],
        movement: vec![],
    };
    for line in lines {
        let line = line?;
        let v: Vec<f64> = line.split(',').map(parse_f).collect();
        let g = |i: usize| v[ix[i]];
        tr.t.push(g(0));
        tr.gyr.push(Vec3::new(g(1), g(2), g(3)));
        tr.acc.push(Vec3::new(g(4), g(5), g(6)));
        tr.mag.push(Vec3::new(g(7), g(8), g(9)));
        let q = [g(10), g(11), g(12), g(13)];
        tr.gt.push(if q.iter().all(|c| c.is_finite()) {
            Some(quat_from_wxyz(q))
        } else {
            None
        });
        tr.movement.push(g(14) == 1.0);
    }
    Ok(tr)
}

/// Per-trial RMSE in degrees: (total, heading, inclination, total with one heading offset removed).
fn metric(tr: &Trial, est: &[Quat<f64>]) -> [f64; 4] {
    let errs: Vec<Quat<f64>> = (0..tr.t.len())
        .filter(|&i| tr.movement[i] && tr.gt[i].is_some())
        .map(|i| est[i] * tr.gt[i].unwrap().inverse())
        .collect();
    let n = errs.len() as f64;
    let rms = |f: &dyn Fn(&Quat<f64>) -> f64| {
        (errs.iter().map(|e| f(e).powi(2)).sum::<f64>() / n)
            .sqrt()
            .to_degrees()
    };
    let total = |e: &Quat<f64>| 2.0 * e.w.abs().clamp(0.0, 1.0).acos();
    let heading = |e: &Quat<f64>| 2.0 * (e.k / e.w).atan().abs();
    let incl = |e: &Quat<f64>| 2.0 * (e.w * e.w + e.k * e.k).sqrt().clamp(0.0, 1.0).acos();
    let (mut ss, mut cs) = (0.0, 0.0);
    for e in &errs {
        let h = 2.0 * (e.k / e.w).atan();
        ss += h.sin();
        cs += h.cos();
    }
    let off = ss.atan2(cs);
    let rz = Quat::from_axis_angle(&Vec3::z_axis(), -off);
    let total6 = |e: &Quat<f64>| total(&(rz * e));
    [rms(&total), rms(&heading), rms(&incl), rms(&total6)]
}

/// The same run in `f32` (inputs rounded to f32, output widened), for `--f32`.
fn run_online_f32(tr: &Trial, use_mag: bool) -> Vec<Quat<f64>> {
    let mut f = Robust::<f32>::new(RobustParams::default()).expect("params");
    let c = |v: &Vec3<f64>| v.map(|x| x as f32);
    let mut out = Vec::with_capacity(tr.t.len());
    for i in 0..tr.t.len() {
        let dt = if i == 0 {
            tr.t[1] - tr.t[0]
        } else {
            tr.t[i] - tr.t[i - 1]
        };
        f.update(&ImuSample {
            dt_s: dt as f32,
            gyr_rad_s: c(&tr.gyr[i]),
            acc_m_s2: Some(c(&tr.acc[i])),
            mag: if use_mag { Some(c(&tr.mag[i])) } else { None },
        });
        let q = f.attitude();
        out.push(quat_from_wxyz([q.w, q.i, q.j, q.k].map(|x| x as f64)));
    }
    out
}

fn run_online(tr: &Trial, p: RobustParams<f64>, use_mag: bool) -> Vec<Quat<f64>> {
    let mut f = Robust::new(p).expect("params");
    let mut out = Vec::with_capacity(tr.t.len());
    let mut sig = Vec::with_capacity(tr.t.len());
    for i in 0..tr.t.len() {
        let dt = if i == 0 {
            tr.t[1] - tr.t[0]
        } else {
            tr.t[i] - tr.t[i - 1]
        };
        let s = ImuSample {
            dt_s: dt,
            gyr_rad_s: tr.gyr[i],
            acc_m_s2: Some(tr.acc[i]),
            mag: if use_mag { Some(tr.mag[i]) } else { None },
        };
        f.update(&s);
        out.push(f.attitude());
        let (st, sh) = f.sigma_tilt_heading_rad();
        let u = f.state().unc;
        sig.push((st, sh, u.tilt_var_rad2.sqrt(), u.tilt_bias_var_rad2.sqrt()));
    }
    let (mut inc, mut hd, mut cnt) = (0usize, 0usize, 0usize);
    for i in 0..tr.t.len() {
        if let (true, Some(gt)) = (tr.movement[i], tr.gt[i]) {
            let er = out[i] * gt.inverse();
            let incl = 2.0 * (er.w * er.w + er.k * er.k).sqrt().clamp(0.0, 1.0).acos();
            let head = 2.0 * (er.k / er.w).atan().abs();
            cnt += 1;
            inc += (incl <= 2.0 * sig[i].0) as usize;
            if use_mag && std::env::var_os("SIGDBG").is_some() && i % 2000 == 0 {
                eprintln!(
                    "{} incl {:.3} sig {:.3} tv {:.3} tb {:.3}",
                    tr.name,
                    incl.to_degrees(),
                    sig[i].0.to_degrees(),
                    sig[i].2.to_degrees(),
                    sig[i].3.to_degrees()
                );
            }
            hd += (head <= 2.0 * sig[i].1) as usize;
        }
    }
    if use_mag {
        COVER_ON.with(|c| {
            c.borrow_mut()
                .push([inc as f64 / cnt as f64, hd as f64 / cnt as f64])
        });
    }
    out
}

fn read_est(path: &Path) -> std::io::Result<Vec<Quat<f64>>> {
    let s = std::fs::read_to_string(path)?;
    let mut out = vec![];
    for line in s.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(parse_f).collect();
        let q = [v[1], v[2], v[3], v[4]];
        out.push(if q.iter().all(|c| c.is_finite()) {
            quat_from_wxyz(q)
        } else {
            Quat::identity()
        });
    }
    Ok(out)
}

fn write_est(path: &Path, t: &[f64], est: &[Quat<f64>]) {
    use std::io::Write;
    std::fs::create_dir_all(path.parent().unwrap()).expect("create output dir");
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).expect("create file"));
    writeln!(w, "t,q_w,q_x,q_y,q_z").unwrap();
    for (t, q) in t.iter().zip(est) {
        writeln!(w, "{t},{},{},{},{}", q.w, q.i, q.j, q.k).unwrap();
    }
}

fn set_param(p: &mut RobustParams<f64>, kv: &str) {
    let (k, v) = kv.split_once('=').expect("--set NAME=VALUE");
    let b = v == "true" || v == "1";
    let x: f64 = v.parse().unwrap_or(f64::NAN);
    let deg = x.to_radians();
    match k {
        "tau_acc_s" => p.tau_acc_s = x,
        "tau_mag_s" => p.tau_mag_s = x,
        "tau_acc_rest_s" => p.tau_acc_rest_s = x,
        "motion_bias_estimation" => p.motion_bias_estimation = b,
        "rest_bias_estimation" => p.rest_bias_estimation = b,
        "mag_bias_estimation" => p.mag_bias_estimation = b,
        "bias_sigma_init_dps" => p.bias_sigma_init_rad_s = deg,
        "bias_rw_dps_sqrt_s" => p.bias_rw_rad_s_sqrt_s = deg,
        "bias_clip_dps" => p.bias_clip_rad_s = deg,
        "bias_sigma_motion_dps" => p.bias_sigma_motion_rad_s = deg,
        "bias_sigma_mag_dps" => p.bias_sigma_mag_rad_s = deg,
        "bias_sigma_rest_dps" => p.bias_sigma_rest_rad_s = deg,
        "rest_th_gyr_dps" => p.rest_th_gyr_rad_s = deg,
        "rest_th_acc_m_s2" => p.rest_th_acc_m_s2 = x,
        "rest_min_time_s" => p.rest_min_time_s = x,
        "mag_dist_rejection" => p.mag_dist_rejection = b,
        "mag_delay_s" => p.mag_delay_s = x,
        "mag_norm_th" => p.mag_norm_th = x,
        "mag_dip_th_deg" => p.mag_dip_th_rad = deg,
        "mag_new_time_s" => p.mag_new_time_s = x,
        "mag_ref_tau_s" => p.mag_ref_tau_s = x,
        "mag_rejection_factor" => p.mag_rejection_factor = x,
        "mag_min_undisturbed_time_s" => p.mag_min_undisturbed_time_s = x,
        _ => panic!("unknown parameter {k}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut est_dir: Option<PathBuf> = None;
    let mut filt: Option<String> = None;
    let mut offline = true;
    let mut use_f32 = false;
    let mut out_dir: Option<PathBuf> = None;
    let mut params = RobustParams::<f64>::default();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--est-dir" => {
                est_dir = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            "--trial" => {
                filt = Some(args[i + 1].clone());
                i += 1;
            }
            "--no-offline" => offline = false,
            "--smoother" => SMOOTHER.with(|c| c.set(true)),
            "--sset" => {
                SPARAMS.with(|c| set_sparam(&mut c.borrow_mut(), &args[i + 1]));
                i += 1;
            }
            "--f32" => use_f32 = true,
            "--out-dir" => {
                out_dir = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            "--set" => {
                set_param(&mut params, &args[i + 1]);
                i += 1;
            }
            a => panic!("unknown argument {a}"),
        }
        i += 1;
    }
    #[cfg(not(feature = "alloc"))]
    {
        offline = false;
    }
    let dir = match std::env::var_os("ATTITUDE_DATA") {
        Some(d) => PathBuf::from(d).join("broad"),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad"),
    };
    let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.to_string_lossy().ends_with(".csv.gz"))
            .collect(),
        Err(_) => vec![],
    };
    files.sort();
    if let Some(f) = &filt {
        files.retain(|p| p.to_string_lossy().contains(f.as_str()));
    }
    if files.is_empty() {
        println!(
            "broad_eval: no BROAD data found in {} — skipping",
            dir.display()
        );
        return;
    }
    let cols = if use_f32 {
        vec!["f32 on 9D", "f32 on 6D"]
    } else if est_dir.is_some() {
        vec!["est (as is)", "est (1 heading offset)"]
    } else if offline {
        vec!["on 9D", "on 6D", "off 9D", "off 6D"]
    } else {
        vec!["on 9D", "on 6D"]
    };
    print!("{:<44}", "trial");
    for c in &cols {
        print!(" | {c:^23}");
    }
    println!();
    print!("{:<44}", "(deg RMSE)");
    for _ in &cols {
        print!(" | {:>7}{:>8}{:>8}", "total", "head", "incl");
    }
    println!();
    let mut sums = vec![[0.0f64; 4]; cols.len()];
    let mut count = 0.0;
    for path in &files {
        let tr = read_trial(path).expect("read trial");
        let mut res: Vec<[f64; 4]> = vec![];
        if use_f32 {
            res.push(metric(&tr, &run_online_f32(&tr, true)));
            let m6 = metric(&tr, &run_online_f32(&tr, false));
            res.push([m6[3], m6[1], m6[2], m6[3]]);
        } else if let Some(d) = &est_dir {
            let est = read_est(&d.join(format!("{}.csv", tr.name))).expect("estimate file");
            assert_eq!(est.len(), tr.t.len(), "estimate length mismatch");
            let m = metric(&tr, &est);
            res.push(m);
            res.push([m[3], m[1], m[2], m[3]]);
        } else {
            let est9 = run_online(&tr, params, true);
            res.push(metric(&tr, &est9));
            if let Some(d) = &out_dir {
                write_est(&d.join(format!("{}.csv", tr.name)), &tr.t, &est9);
            }
            let m6 = metric(&tr, &run_online(&tr, params, false));
            res.push([m6[3], m6[1], m6[2], m6[3]]);
            #[cfg(feature = "alloc")]
            if offline {
                res.extend(run_offline(&tr, params, out_dir.as_deref()));
            }
        }
        print!("{:<44}", tr.name);
        for (k, r) in res.iter().enumerate() {
            print!(" | {:>7.2}{:>8.2}{:>8.2}", r[0], r[1], r[2]);
            for j in 0..4 {
                sums[k][j] += r[j];
            }
        }
        println!();
        count += 1.0;
    }
    print!("{:<44}", format!("MEAN over {count} trials"));
    for s in &sums {
        print!(
            " | {:>7.3}{:>8.3}{:>8.3}",
            s[0] / count,
            s[1] / count,
            s[2] / count
        );
    }
    println!();
    MAG_DELAYS.with(|v| {
        let mut v = v.borrow().clone();
        if !v.is_empty() {
            v.sort_by(f64::total_cmp);
            println!(
                "offline: magnetometer latency estimated per trial from the IMU data: median {:.2} ms (min {:.2}, max {:.2})",
                v[v.len() / 2] * 1e3,
                v[0] * 1e3,
                v[v.len() - 1] * 1e3
            );
        }
    });
    TIMING.with(|c| {
        let c = c.borrow();
        if c.1 > 0 {
            println!(
                "smoother: {:.3} µs per sample (incl. the online pass and the latency estimate)",
                c.0 / c.1 as f64 * 1e6
            );
        }
    });
    COVER_ON.with(|c| {
        let v = c.borrow();
        if !v.is_empty() {
            let n = v.len() as f64;
            println!(
                "online 9D: share within 2σ, mean over trials: inclination {:.3}, heading {:.3}",
                v.iter().map(|x| x[0]).sum::<f64>() / n,
                v.iter().map(|x| x[1]).sum::<f64>() / n
            );
        }
    });
    COVER.with(|c| {
        let v = c.borrow();
        if !v.is_empty() {
            let n = v.len() as f64;
            println!(
                "smoother 9D: share within 2σ, mean over trials: inclination {:.3}, heading {:.3}",
                v.iter().map(|x| x[0]).sum::<f64>() / n,
                v.iter().map(|x| x[1]).sum::<f64>() / n
            );
        }
    });
    println!("(6D columns: total after removing one constant heading offset; head = heading error without that removal)");
}

thread_local! {
    static SMOOTHER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static SPARAMS: std::cell::RefCell<attitude::filter::smoother::SmootherParams> =
        std::cell::RefCell::new(Default::default());
    static TIMING: std::cell::RefCell<(f64, usize)> = const { std::cell::RefCell::new((0.0, 0)) };
    static COVER_ON: std::cell::RefCell<Vec<[f64; 2]>> = const { std::cell::RefCell::new(Vec::new()) };
    static COVER: std::cell::RefCell<Vec<[f64; 2]>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn set_sparam(p: &mut attitude::filter::smoother::SmootherParams, kv: &str) {
    let (k, v) = kv.split_once('=').expect("--sset NAME=VALUE");
    let x: f64 = v.parse().expect("number");
    let deg = x.to_radians();
    match k {
        "gyr_noise_dps_sqrt_hz" => p.gyr_noise_rad_s_sqrt_hz = deg,
        "gyr_scale_sigma" => p.gyr_scale_sigma = x,
        "gyr_scale_tau_s" => p.gyr_scale_tau_s = x,
        "bias_rw_dps_sqrt_s" => p.bias_rw_rad_s_sqrt_s = deg,
        "acc_noise" => p.acc_noise_m_s2_sqrt_hz = x,
        "vel_sigma" => p.vel_sigma_m_s = x,
        "vel_tau_s" => p.vel_tau_s = x,
        "rest_vel_sigma" => p.rest_vel_sigma_m_s = x,
        "mag_sigma_deg" => p.mag_sigma_rad = deg,
        "mag_tau_s" => p.mag_tau_s = x,
        "huber_k" => p.huber_k = x,
        "estimate_mag_delay" => p.estimate_mag_delay = x != 0.0,
        _ => panic!("unknown smoother parameter {k}"),
    }
}

thread_local! {
    static MAG_DELAYS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

#[cfg(feature = "alloc")]
fn run_offline(tr: &Trial, p: RobustParams<f64>, out_dir: Option<&Path>) -> Vec<[f64; 4]> {
    use attitude::filter::robust::offline::{estimate_mag_delay_s, estimate_offline};
    let mut out = vec![];
    let mut p = p;
    for use_mag in [true, false] {
        let samples: Vec<ImuSample<f64>> = (0..tr.t.len())
            .map(|i| ImuSample {
                dt_s: if i == 0 {
                    tr.t[1] - tr.t[0]
                } else {
                    tr.t[i] - tr.t[i - 1]
                },
                gyr_rad_s: tr.gyr[i],
                acc_m_s2: Some(tr.acc[i]),
                mag: if use_mag { Some(tr.mag[i]) } else { None },
            })
            .collect();
        if use_mag {
            // Offline, the magnetometer latency is estimated from the log itself (no ground truth).
            let d = estimate_mag_delay_s(&samples, 0.05).unwrap_or(0.0);
            MAG_DELAYS.with(|v| v.borrow_mut().push(d));
            p.mag_delay_s = d;
        }
        let est = if SMOOTHER.with(|c| c.get()) {
            let sp = SPARAMS.with(|c| *c.borrow());
            let t0 = std::time::Instant::now();
            let e = attitude::filter::smoother::smooth(&sp, p, &samples).expect("params");
            TIMING.with(|c| {
                let mut c = c.borrow_mut();
                c.0 += t0.elapsed().as_secs_f64();
                c.1 += samples.len();
            });
            // Calibration: share of movement samples whose error is within 2σ.
            let (mut inc, mut hd, mut cnt) = (0usize, 0usize, 0usize);
            for i in 0..tr.t.len() {
                if let (true, Some(gt)) = (tr.movement[i], tr.gt[i]) {
                    let er = e.attitude[i] * gt.inverse();
                    let incl = 2.0 * (er.w * er.w + er.k * er.k).sqrt().clamp(0.0, 1.0).acos();
                    let head = 2.0 * (er.k / er.w).atan().abs();
                    cnt += 1;
                    inc += (incl <= 2.0 * e.sigma_tilt_rad[i]) as usize;
                    hd += (head <= 2.0 * e.sigma_heading_rad[i]) as usize;
                }
            }
            if use_mag {
                COVER.with(|c| {
                    c.borrow_mut()
                        .push([inc as f64 / cnt as f64, hd as f64 / cnt as f64])
                });
            }
            attitude::filter::robust::offline::OfflineEstimate {
                attitude: e.attitude,
                bias_rad_s: e.bias_rad_s,
                status: e.status,
            }
        } else {
            estimate_offline(p, &samples).expect("params")
        };
        let m = metric(tr, &est.attitude);
        if let (Some(d), true) = (out_dir, use_mag) {
            write_est(
                &d.join(format!("{}_offline.csv", tr.name)),
                &tr.t,
                &est.attitude,
            );
        }
        out.push(if use_mag { m } else { [m[3], m[1], m[2], m[3]] });
    }
    out
}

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
//! cargo run --release -p attitude-bench --example broad_eval [-- --est-dir DIR] [--trial SUBSTR]
//!                                                            [--no-offline] [--set NAME=VALUE]...
//!                                                            [--out-dir DIR] [--f32]
//!                                                            [--smoother] [--sset NAME=VALUE]...
//!                                                            [--data DIR]
//! ```
//! `--data DIR` evaluates another folder of logs with truth in the same way, e.g.
//! `../shared/data/tyrex` (a log without a movement column is evaluated on every row with truth;
//! `python3 bench/tyrex_table.py --broad-eval OUT.txt` gives its per-group means).
//! `--smoother` runs the whole-log smoother (`filter::smoother`, the pipeline of `attitude run
//! --offline`) in the offline columns instead of the forward–backward estimator, prints its share
//! of 9D samples within 2σ, its cost per sample, and the gyro scale-factor error per body axis and
//! the accelerometer latency it estimated per trial; `--sset` sets one of its parameters.
//! `--f32` runs the online filter in `f32` (default parameters). `--est-dir DIR` evaluates
//! estimates `DIR/<trial>.csv` (columns `t,q_w,q_x,q_y,q_z`) instead of running the filter (9D
//! and 6D metrics). Data: `$ATTITUDE_DATA/broad`, else `../shared/data/broad` relative to the
//! workspace root. The logs are read by `attitude-io` (the project's one reader: samples as
//! `attitude run` sees them), the errors are `attitude::metrics` (as `attitude eval`).

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::smoother::SmootherParams;
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::metrics::{evaluate, EvalMode};
use attitude::{Quat, Real, Vec3};
use attitude_io::{log_files, trial_name, CsvWriter, InputOptions, RecordReader, SampleRows};
use std::path::{Path, PathBuf};

struct Trial {
    name: String,
    t: Vec<f64>,
    /// 9D samples, one per row (`attitude run`'s view of the log).
    samples: Vec<ImuSample<f64>>,
    gt: Vec<Option<Quat<f64>>>,
    movement: Vec<bool>,
}

impl Trial {
    /// The samples without the magnetometer (6D).
    fn samples_6d(&self) -> Vec<ImuSample<f64>> {
        self.samples
            .iter()
            .map(|s| ImuSample { mag: None, ..*s })
            .collect()
    }
}

fn read_trial(path: &Path) -> anyhow::Result<Trial> {
    let o = InputOptions::default();
    let (rows, problems) = SampleRows::read_all(path, &o, false)?;
    if !problems.is_empty() {
        eprintln!("{}: {}", path.display(), problems.describe());
    }
    let (mut gt, mut movement) = (vec![], vec![]);
    for r in RecordReader::open(path, &o)? {
        let r = r?;
        gt.push(r.q);
        // No movement column (a log other than BROAD's): every row with truth counts.
        movement.push(r.movement.unwrap_or(true));
    }
    Ok(Trial {
        name: trial_name(path),
        t: rows.iter().map(|r| r.t_s).collect(),
        samples: rows.into_iter().map(|r| r.sample).collect(),
        gt,
        movement,
    })
}

/// Per-trial RMSE in degrees: (total, heading, inclination, total with one heading offset
/// removed), over the samples with movement = 1 and a ground truth.
fn metric(tr: &Trial, est: &[Quat<f64>]) -> [f64; 4] {
    let (e, gt): (Vec<Quat<f64>>, Vec<Quat<f64>>) = (0..tr.t.len())
        .filter_map(|i| Some((est[i], tr.gt[i].filter(|_| tr.movement[i])?)))
        .unzip();
    let s9 = evaluate(&e, &gt, EvalMode::NineD).stats;
    let total6 = evaluate(&e, &gt, EvalMode::SixD).stats.total;
    let deg = |x: Option<f64>| x.unwrap_or(f64::NAN).to_degrees();
    [
        deg(s9.total.rmse()),
        deg(s9.heading.rmse()),
        deg(s9.inclination.rmse()),
        deg(total6.rmse()),
    ]
}

/// The online filter over the samples in `T` (inputs rounded to `T`, output widened).
fn run_online<T: Real>(samples: &[ImuSample<f64>], p: RobustParams<T>) -> Vec<Quat<f64>> {
    let mut f = Robust::<T>::new(p).expect("params");
    let c = |v: &Vec3<f64>| v.map(T::lit);
    let out = samples
        .iter()
        .map(|s| {
            f.update(&ImuSample {
                dt_s: T::lit(s.dt_s),
                gyr_rad_s: c(&s.gyr_rad_s),
                acc_m_s2: s.acc_m_s2.as_ref().map(c),
                mag: s.mag.as_ref().map(c),
            });
            let q = f.attitude();
            attitude::rotation::quat_from_wxyz([q.w, q.i, q.j, q.k].map(|x| x.to_f64()))
        })
        .collect();
    let st = f.state();
    if samples.iter().any(|s| s.mag.is_some()) && st.mag_delay.n > T::zero() {
        ONLINE_MAG_DELAYS.with(|v| v.borrow_mut().push(st.mag_delay.delay_s.to_f64()));
    }
    out
}

thread_local! {
    /// The online filter's final magnetometer-latency estimate per 9D trial, s.
    static ONLINE_MAG_DELAYS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// An estimate file's attitudes (identity where a row has none).
fn read_est(path: &Path) -> anyhow::Result<Vec<Quat<f64>>> {
    let r = RecordReader::open(path, &InputOptions::default())?;
    r.require_q()?;
    r.map(|x| x.map(|x| x.q.unwrap_or_else(Quat::identity)))
        .collect()
}

fn write_est(path: &Path, t: &[f64], est: &[Quat<f64>]) {
    std::fs::create_dir_all(path.parent().unwrap()).expect("create output dir");
    let mut w = CsvWriter::create(path, &["t", "q_w", "q_x", "q_y", "q_z"]).expect("create file");
    for (t, q) in t.iter().zip(est) {
        w.write_row(&[*t, q.w, q.i, q.j, q.k]).expect("write");
    }
    w.finish().expect("write");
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
        "gyr_scale_error_sigma" => p.gyr_scale_error_sigma = x,
        "rest_th_gyr_dps" => p.rest_th_gyr_rad_s = deg,
        "rest_th_acc_m_s2" => p.rest_th_acc_m_s2 = x,
        "rest_min_time_s" => p.rest_min_time_s = x,
        "mag_dist_rejection" => p.mag_dist_rejection = b,
        "mag_delay_s" => p.mag_delay_s = x,
        "mag_delay_sigma_s" => p.mag_delay_sigma_s = x,
        "mag_norm_th" => p.mag_norm_th = x,
        "mag_dip_th_deg" => p.mag_dip_th_rad = deg,
        "mag_new_time_s" => p.mag_new_time_s = x,
        "mag_ref_tau_s" => p.mag_ref_tau_s = x,
        "mag_rejection_factor" => p.mag_rejection_factor = x,
        "mag_min_undisturbed_time_s" => p.mag_min_undisturbed_time_s = x,
        "acc_gate" => p.acc_gate = b,
        "acc_gate_velocity_m_s" => p.acc_gate_velocity_m_s = x,
        "acc_gate_displacement_m" => p.acc_gate_displacement_m = x,
        "acc_gate_min_time_s" => p.acc_gate_min_time_s = x,
        "acc_gate_max_time_s" => p.acc_gate_max_time_s = x,
        "acc_gate_angle_deg" => p.acc_gate_angle_rad = deg,
        "acc_gate_tau_s" => p.acc_gate_tau_s = x,
        "acc_gate_drift_deg_s" => p.acc_gate_drift_rad_s = deg,
        "acc_gate_drift_sigmas" => p.acc_gate_drift_sigmas = x,
        "acc_gate_agree_time_s" => p.acc_gate_agree_time_s = x,
        "acc_outlier_deg" => p.acc_outlier_rad = deg,
        "acc_clip_detection" => p.acc_clip_detection = b,
        "motion_bias_noise_matching" => p.motion_bias_noise_matching = b,
        "mag_max_rejection_s" => p.mag_max_rejection_s = x,
        "mag_bias_heading_sigma_deg" => p.mag_bias_heading_sigma_rad = deg,
        "mag_bias_heading_tau_s" => p.mag_bias_heading_tau_s = x,
        "acc_range_g" => p.common.limits.acc_full_scale_m_s2 = Some(x * 9.80665),
        "gyr_range_dps" => p.common.limits.gyr_full_scale_rad_s = Some(deg),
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
    let mut data: Option<PathBuf> = None;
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
            "--data" => {
                data = Some(PathBuf::from(&args[i + 1]));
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
    let dir = match (data, std::env::var_os("ATTITUDE_DATA")) {
        (Some(d), _) => d,
        (None, Some(d)) => PathBuf::from(d).join("broad"),
        (None, None) => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad"),
    };
    let mut files: Vec<PathBuf> = log_files(&dir).unwrap_or_default();
    if let Some(f) = &filt {
        files.retain(|p| p.to_string_lossy().contains(f.as_str()));
    }
    if files.is_empty() {
        println!("broad_eval: no logs found in {} — skipping", dir.display());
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
            let p = RobustParams::<f32>::default();
            res.push(metric(&tr, &run_online(&tr.samples, p)));
            let m6 = metric(&tr, &run_online(&tr.samples_6d(), p));
            res.push([m6[3], m6[1], m6[2], m6[3]]);
        } else if let Some(d) = &est_dir {
            let est = read_est(&d.join(format!("{}.csv", tr.name))).expect("estimate file");
            assert_eq!(est.len(), tr.t.len(), "estimate length mismatch");
            let m = metric(&tr, &est);
            res.push(m);
            res.push([m[3], m[1], m[2], m[3]]);
        } else {
            let est9 = run_online(&tr.samples, params);
            res.push(metric(&tr, &est9));
            if let Some(d) = &out_dir {
                write_est(&d.join(format!("{}.csv", tr.name)), &tr.t, &est9);
            }
            let m6 = metric(&tr, &run_online(&tr.samples_6d(), params));
            res.push([m6[3], m6[1], m6[2], m6[3]]);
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
    let print_delays = |label: &str, v: &std::cell::RefCell<Vec<f64>>| {
        let mut v = v.borrow().clone();
        if !v.is_empty() {
            v.sort_by(f64::total_cmp);
            println!(
                "{label}: magnetometer latency estimated per trial from the IMU data: median {:.2} ms (min {:.2}, max {:.2})",
                v[v.len() / 2] * 1e3,
                v[0] * 1e3,
                v[v.len() - 1] * 1e3
            );
        }
    };
    ONLINE_MAG_DELAYS.with(|v| print_delays("online (at each trial's end)", v));
    MAG_DELAYS.with(|v| print_delays("offline", v));
    TIMING.with(|c| {
        let c = c.borrow();
        if c.1 > 0 {
            println!(
                "smoother: {:.3} µs per sample (incl. the online pass and the latency estimate)",
                c.0 / c.1 as f64 * 1e6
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
    SCALE.with(|c| {
        let v = c.borrow();
        if !v.is_empty() {
            let cells: Vec<String> = v
                .iter()
                .map(|(t, k, s, ..)| {
                    let axes: Vec<String> = (0..3)
                        .map(|i| format!("{:+.2}±{:.2}", k[i] * 100.0, s[i] * 100.0))
                        .collect();
                    format!("{t} {}", axes.join("/"))
                })
                .collect();
            println!(
                "smoother 9D: gyro scale-factor error estimated per trial, x/y/z, % ± 1σ: {}",
                cells.join(", ")
            );
            let cells: Vec<String> = v
                .iter()
                .map(|(t, .., d, s)| format!("{t} {:+.1}±{:.1}", d * 1e3, s * 1e3))
                .collect();
            println!(
                "smoother 9D: accelerometer latency estimated per trial, ms ± 1σ: {}",
                cells.join(", ")
            );
        }
    });
    println!("(6D columns: total after removing one constant heading offset; head = heading error without that removal)");
}

thread_local! {
    static SMOOTHER: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static SPARAMS: std::cell::RefCell<SmootherParams> = std::cell::RefCell::new(Default::default());
    static TIMING: std::cell::RefCell<(f64, usize)> = const { std::cell::RefCell::new((0.0, 0)) };
    static COVER: std::cell::RefCell<Vec<[f64; 2]>> = const { std::cell::RefCell::new(Vec::new()) };
    static SCALE: std::cell::RefCell<Vec<TrialConsts>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Per trial: its number, the scale-factor error per axis and its σ, the accelerometer latency
/// and its σ.
type TrialConsts = (String, Vec3<f64>, Vec3<f64>, f64, f64);

fn set_sparam(p: &mut SmootherParams, kv: &str) {
    let (k, v) = kv.split_once('=').expect("--sset NAME=VALUE");
    let x: f64 = v.parse().expect("number");
    let deg = x.to_radians();
    match k {
        "gyr_noise_dps_sqrt_hz" => p.gyr_noise_rad_s_sqrt_hz = deg,
        "gyr_scale_sigma" => p.gyr_scale_sigma = x,
        "gyr_scale_tau_s" => p.gyr_scale_tau_s = x,
        "bias_rw_dps_sqrt_s" => p.bias_rw_rad_s_sqrt_s = deg,
        "bias_sigma_init_dps" => p.bias_sigma_init_rad_s = deg,
        "acc_noise" => p.acc_noise_m_s2_sqrt_hz = x,
        "vel_sigma" => p.vel_sigma_m_s = x,
        "vel_sigma_max" => p.vel_sigma_max_m_s = x,
        "vel_sigma_rms_factor" => p.vel_sigma_rms_factor = x,
        "vel_rms_hand_max" => p.vel_rms_hand_max_m_s = x,
        "gravity_sigma" => p.gravity_sigma_m_s2 = x,
        "vel_tau_s" => p.vel_tau_s = x,
        "rest_vel_sigma" => p.rest_vel_sigma_m_s = x,
        "mag_sigma_deg" => p.mag_sigma_rad = deg,
        "mag_tau_s" => p.mag_tau_s = x,
        "huber_k" => p.huber_k = x,
        "gyr_scale_error_sigma" => p.gyr_scale_error_sigma = x,
        "gyr_scale_axis_sigma" => p.gyr_scale_axis_sigma = x,
        "acc_delay_sigma_s" => p.acc_delay_sigma_s = x,
        "acc_delay_s" => p.acc_delay_s = x,
        "cov_step_s" => p.cov_step_s = x,
        _ => panic!("unknown smoother parameter {k}"),
    }
}

/// The smoother's estimate of one log, with its 9D coverage (share of movement samples whose
/// inclination / heading error is within 2σ) recorded.
fn run_smoother(
    tr: &Trial,
    p: RobustParams<f64>,
    samples: &[ImuSample<f64>],
    use_mag: bool,
) -> (Vec<Quat<f64>>, Option<f64>) {
    let sp = SPARAMS.with(|c| *c.borrow());
    let t0 = std::time::Instant::now();
    let s = attitude::filter::smoother::smooth_log(&sp, p, samples, true).expect("params");
    TIMING.with(|c| {
        let mut c = c.borrow_mut();
        c.0 += t0.elapsed().as_secs_f64();
        c.1 += samples.len();
    });
    let e = s.estimate;
    if use_mag {
        let (mut inc, mut hd, mut cnt) = (0usize, 0usize, 0usize);
        for i in 0..tr.t.len() {
            if let (true, Some(gt)) = (tr.movement[i], tr.gt[i]) {
                let er = attitude::metrics::attitude_errors(&e.attitude[i], &gt);
                cnt += 1;
                inc += (er.inclination_rad <= 2.0 * e.sigma_tilt_rad[i]) as usize;
                hd += (er.heading_rad <= 2.0 * e.sigma_heading_rad[i]) as usize;
            }
        }
        COVER.with(|c| {
            c.borrow_mut()
                .push([inc as f64 / cnt as f64, hd as f64 / cnt as f64])
        });
        SCALE.with(|c| {
            c.borrow_mut().push((
                tr.name.chars().take(2).collect(),
                e.gyr_scale_error,
                e.gyr_scale_error_sigma,
                e.acc_delay_s,
                e.acc_delay_sigma_s,
            ))
        });
    }
    (e.attitude, s.mag_delay_s)
}

thread_local! {
    static MAG_DELAYS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn run_offline(tr: &Trial, p: RobustParams<f64>, out_dir: Option<&Path>) -> Vec<[f64; 4]> {
    use attitude::filter::robust::offline::forward_backward_log;
    let mut out = vec![];
    for use_mag in [true, false] {
        let samples = if use_mag {
            tr.samples.clone()
        } else {
            tr.samples_6d()
        };
        // Offline, the magnetometer latency is estimated from the log itself (no ground truth).
        // With `--smoother` the log goes through the whole-log smoother of `attitude run
        // --offline`; without it, through the earlier forward–backward pipeline.
        let (att, delay) = if SMOOTHER.with(|c| c.get()) {
            run_smoother(tr, p, &samples, use_mag)
        } else {
            let s = forward_backward_log(p, &samples, true).expect("params");
            (s.estimate.attitude, s.mag_delay_s)
        };
        if use_mag {
            MAG_DELAYS.with(|v| v.borrow_mut().push(delay.unwrap_or(0.0)));
        }
        let m = metric(tr, &att);
        if let (Some(d), true) = (out_dir, use_mag) {
            write_est(&d.join(format!("{}_offline.csv", tr.name)), &tr.t, &att);
        }
        out.push(if use_mag { m } else { [m[3], m[1], m[2], m[3]] });
    }
    out
}

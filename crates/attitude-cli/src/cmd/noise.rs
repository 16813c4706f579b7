//! `attitude noise STATIC_LOG... [-o noise.toml] [--plot allan.png]`: the overlapping Allan
//! deviation of each gyro and accelerometer axis of a static recording, the noise terms read off
//! it (the computation is the core's [`attitude::noise`]), and the filter parameters they imply.
//!
//! The implied parameters (written as `[robust]` and `[offline]` sections that
//! `attitude run --params noise.toml` reads; docs/cli.md, "noise"):
//!
//! | parameter | from | why |
//! |---|---|---|
//! | `robust.bias_rw_rad_s_sqrt_s`, `offline.bias_rw_rad_s_sqrt_s` | the largest axis's gyro RRW `K` | the filters model the bias as a random walk whose variance grows by `σ²·dt`: its density is `K` (σ²(τ) = K²τ/3 is that walk's Allan variance) |
//! | `robust.bias_sigma_rest_rad_s` | the largest axis's gyro `σ(τ = 1 s)` | the rest measurement is the gyro averaged over 1 s; its noise is the Allan deviation at 1 s (for white noise `N/√1 s`) |
//! | `offline.gyr_noise_rad_s_sqrt_hz` | the largest axis's gyro ARW `N` | the smoother's white rate noise density |
//!
//! A term the recording cannot determine (a random walk that never dominates: an upper bound) is
//! written as a comment, not as a parameter; so is the accelerometer's white noise, because the
//! smoother's `acc_noise_m_s2_sqrt_hz` also covers vibration in motion, which a static recording
//! does not have. Mahony's and Madgwick's gains set a bandwidth, not a noise level, and no noise
//! figure implies them.

use crate::cli::NoiseArgs;
use anyhow::{bail, Context, Result};
use attitude::noise::{
    allan_deviation, cluster_sizes, noise_terms, nominal_interval, uniform_runs, AllanPoint,
    NoiseTerms,
};
use attitude::Vec3;
use std::fmt::Write as _;
use std::path::Path;

/// The two sensors analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// The gyroscope, rad/s.
    Gyr,
    /// The accelerometer, m/s².
    Acc,
}

impl Sensor {
    /// The TOML section and column prefix.
    pub fn name(self) -> &'static str {
        match self {
            Sensor::Gyr => "gyr",
            Sensor::Acc => "acc",
        }
    }
    /// The unit of the samples.
    pub fn unit(self) -> &'static str {
        match self {
            Sensor::Gyr => "rad/s",
            Sensor::Acc => "m/s²",
        }
    }
}

/// One sensor's analysis: its segments and, per axis, the curve and its noise terms.
#[derive(Clone, Debug)]
pub struct SensorNoise {
    /// Which sensor.
    pub sensor: Sensor,
    /// Segments used and their total samples.
    pub segments: usize,
    /// Samples in the segments.
    pub samples: usize,
    /// The Allan deviation per axis.
    pub curves: [Vec<AllanPoint>; 3],
    /// The noise terms per axis.
    pub terms: [NoiseTerms; 3],
    /// `σ(τ = 1 s)` per axis (NaN when no segment lasts 2 s).
    pub adev_1s: [f64; 3],
}

/// The analysis of all inputs.
#[derive(Clone, Debug)]
pub struct NoiseReport {
    /// The nominal sample interval, s.
    pub dt_s: f64,
    /// Gyroscope and accelerometer (a sensor without a usable sample is left out).
    pub sensors: Vec<SensorNoise>,
}

/// Index ranges of `runs` that lie inside one of `rest` (both sorted, end exclusive).
fn intersect(runs: &[(usize, usize)], rest: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for &(a, b) in runs {
        for &(c, d) in rest {
            let (lo, hi) = (a.max(c), b.min(d));
            if hi >= lo + 3 {
                out.push((lo, hi));
            }
        }
    }
    out
}

/// Analyses the inputs (see [`run`]).
pub fn analyse(a: &NoiseArgs) -> Result<NoiseReport> {
    let mut series = Vec::new();
    for input in &a.inputs {
        let s = super::calibrate::read_imu_series(input, &a.input_opts, &a.log_opts)?;
        let dt = nominal_interval(&s.t_s).with_context(|| {
            format!("{}: no two samples with increasing times", input.display())
        })?;
        series.push((input, s, dt));
    }
    let dt_s = series[0].2;
    for (input, _, dt) in &series {
        if (dt / dt_s - 1.0).abs() > 0.02 {
            bail!(
                "{} is sampled at {:.3} Hz, {} at {:.3} Hz: give the logs of one sensor at one \
                 rate",
                series[0].0.display(),
                1.0 / dt_s,
                input.display(),
                1.0 / dt
            );
        }
    }
    let mut sensors = Vec::new();
    for sensor in [Sensor::Gyr, Sensor::Acc] {
        let mut segs: [Vec<Vec<f64>>; 3] = Default::default();
        for (input, s, _) in &series {
            let v: &[Vec3<f64>] = match sensor {
                Sensor::Gyr => &s.gyr_rad_s,
                Sensor::Acc => &s.acc_m_s2,
            };
            let usable: Vec<bool> = v.iter().map(|x| x.iter().all(|c| c.is_finite())).collect();
            let mut runs = uniform_runs(&s.t_s, &usable, dt_s);
            if a.rest {
                let rest = crate::io::calib::rest_segments(&s.t_s, &s.gyr_rad_s, &s.acc_m_s2);
                if rest.is_empty() && sensor == Sensor::Gyr {
                    eprintln!("{}: no rest segment", input.display());
                }
                let r: Vec<(usize, usize)> = rest.iter().map(|r| r.range).collect();
                runs = intersect(&runs, &r);
            }
            for (i, seg) in segs.iter_mut().enumerate() {
                seg.extend(
                    runs.iter()
                        .map(|&(p, q)| v[p..q].iter().map(|x| x[i]).collect()),
                );
            }
        }
        let samples: usize = segs[0].iter().map(Vec::len).sum();
        if samples == 0 {
            eprintln!("{}: no usable samples", sensor.name());
            continue;
        }
        let longest = segs[0].iter().map(Vec::len).max().unwrap_or(0);
        let sizes = cluster_sizes(longest, a.per_decade);
        let one_s = [((1.0 / dt_s).round() as usize).max(1)];
        let axis = |i: usize| {
            let refs: Vec<&[f64]> = segs[i].iter().map(Vec::as_slice).collect();
            let c = allan_deviation(&refs, dt_s, &sizes);
            let t = noise_terms(&c);
            let at1 = allan_deviation(&refs, dt_s, &one_s)[0].adev;
            (c, t, at1)
        };
        let [x, y, z] = [0, 1, 2].map(axis);
        sensors.push(SensorNoise {
            sensor,
            segments: segs[0].len(),
            samples,
            adev_1s: [x.2, y.2, z.2],
            terms: [x.1, y.1, z.1],
            curves: [x.0, y.0, z.0],
        });
    }
    if sensors.is_empty() {
        bail!("no usable gyro or accelerometer samples");
    }
    Ok(NoiseReport { dt_s, sensors })
}

/// `x`, `≤ x` for an upper bound, `-` when absent.
fn fmt_term(v: Option<(f64, f64, bool)>) -> String {
    match v {
        Some((x, _, true)) => format!("≤ {x:.3e}"),
        Some((x, e, _)) => format!("{x:.3e} ± {:.1} %", 100.0 * e),
        None => "-".into(),
    }
}

fn white(t: &NoiseTerms) -> Option<(f64, f64, bool)> {
    t.white.map(|s| (s.coefficient, s.rel_error, s.upper_bound))
}
fn bias(t: &NoiseTerms) -> Option<(f64, f64, bool)> {
    t.bias_instability
        .map(|m| (m.bias_instability, m.rel_error, m.upper_bound))
}
fn walk(t: &NoiseTerms) -> Option<(f64, f64, bool)> {
    t.random_walk
        .map(|s| (s.coefficient, s.rel_error, s.upper_bound))
}

/// The table printed by `attitude noise`.
pub fn summary(r: &NoiseReport) -> String {
    let mut s = String::new();
    for sn in &r.sensors {
        let (white_name, u_white, u_walk) = match sn.sensor {
            Sensor::Gyr => ("ARW rad/s/√Hz", "rad/s", "RRW rad/s²/√Hz"),
            Sensor::Acc => ("VRW m/s²/√Hz", "m/s²", "RRW m/s³/√Hz"),
        };
        let taus = sn.curves[0]
            .iter()
            .filter(|p| p.adev.is_finite())
            .map(|p| p.tau_s);
        let (lo, hi) = taus.fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
        let _ = writeln!(
            s,
            "{} ({}): {} segments, {} samples ({:.1} s) at {:.2} Hz; τ {:.3} … {:.1} s",
            sn.sensor.name(),
            sn.sensor.unit(),
            sn.segments,
            sn.samples,
            sn.samples as f64 * r.dt_s,
            1.0 / r.dt_s,
            lo,
            hi
        );
        let _ = writeln!(
            s,
            "  axis  {white_name:<22} {:<34} {u_walk}",
            format!("bias instability {u_white} (τ)")
        );
        for (i, t) in sn.terms.iter().enumerate() {
            let b = match t.bias_instability {
                Some(m) => format!("{} ({:.2} s)", fmt_term(bias(t)), m.tau_s),
                None => "-".into(),
            };
            let _ = writeln!(
                s,
                "  {}     {:<22} {:<34} {}",
                ['x', 'y', 'z'][i],
                fmt_term(white(t)),
                b,
                fmt_term(walk(t))
            );
        }
    }
    s
}

/// `[x, y, z]` in TOML (`nan` for a missing value).
fn arr(v: [f64; 3]) -> String {
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.6e}")
        } else {
            "nan".into()
        }
    };
    format!("[{}, {}, {}]", f(v[0]), f(v[1]), f(v[2]))
}

fn per_axis(sn: &SensorNoise, f: impl Fn(&NoiseTerms) -> Option<f64>) -> [f64; 3] {
    [0, 1, 2].map(|i| f(&sn.terms[i]).unwrap_or(f64::NAN))
}

/// The largest of three values when all are finite and positive.
fn largest(v: [f64; 3]) -> Option<f64> {
    v.iter()
        .all(|x| x.is_finite() && *x > 0.0)
        .then(|| v.iter().fold(0.0f64, |a, b| a.max(*b)))
}

/// The noise file (see the module docs for the sections).
pub fn to_toml(r: &NoiseReport, inputs: &[&Path]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Sensor noise written by `attitude noise`: overlapping Allan deviation (IEEE Std 952-1997\n\
         # Annex C; El-Sheimy, Hou & Niu, IEEE TIM 57(1), 2008). Sample rate {:.3} Hz. From:",
        1.0 / r.dt_s
    );
    for p in inputs {
        let _ = writeln!(s, "#   {}", p.display());
    }
    let _ = writeln!(
        s,
        "# *_rel_error: 1σ relative error, 1/√(2(N/m − 1)) for N samples in clusters of m.\n\
         # *_upper_bound = true: the curve never shows the term, the value bounds it from above."
    );
    for sn in &r.sensors {
        let (white_key, b_key, k_key) = match sn.sensor {
            Sensor::Gyr => (
                "arw_rad_s_sqrt_hz",
                "bias_instability_rad_s",
                "rrw_rad_s2_sqrt_hz",
            ),
            Sensor::Acc => (
                "vrw_m_s2_sqrt_hz",
                "bias_instability_m_s2",
                "rrw_m_s3_sqrt_hz",
            ),
        };
        let white_err = format!("{}_rel_error", &white_key[..3]);
        let flag = |f: &dyn Fn(&NoiseTerms) -> bool| {
            let b = [0, 1, 2].map(|i| f(&sn.terms[i]));
            format!("[{}, {}, {}]", b[0], b[1], b[2])
        };
        let rows: [(&str, String); 13] = [
            ("samples", sn.samples.to_string()),
            ("segments", sn.segments.to_string()),
            ("rate_hz", (1.0 / r.dt_s).to_string()),
            (white_key, arr(per_axis(sn, |t| white(t).map(|x| x.0)))),
            (&white_err, arr(per_axis(sn, |t| white(t).map(|x| x.1)))),
            (b_key, arr(per_axis(sn, |t| bias(t).map(|x| x.0)))),
            (
                "bias_instability_tau_s",
                arr(per_axis(sn, |t| t.bias_instability.map(|m| m.tau_s))),
            ),
            (
                "bias_instability_rel_error",
                arr(per_axis(sn, |t| bias(t).map(|x| x.1))),
            ),
            (
                "bias_instability_upper_bound",
                flag(&|t| t.bias_instability.is_some_and(|m| m.upper_bound)),
            ),
            (k_key, arr(per_axis(sn, |t| walk(t).map(|x| x.0)))),
            ("rrw_rel_error", arr(per_axis(sn, |t| walk(t).map(|x| x.1)))),
            (
                "rrw_upper_bound",
                flag(&|t| t.random_walk.is_none_or(|k| k.upper_bound)),
            ),
            ("adev_1s", arr(sn.adev_1s)),
        ];
        let _ = writeln!(s, "\n[{}]", sn.sensor.name());
        for (key, value) in &rows {
            let _ = writeln!(s, "{key} = {value}");
        }
    }
    s += &implied_params(r);
    s
}

/// The `[robust]` and `[offline]` sections (see the module docs).
fn implied_params(r: &NoiseReport) -> String {
    let gyr = r.sensors.iter().find(|s| s.sensor == Sensor::Gyr);
    let acc = r.sensors.iter().find(|s| s.sensor == Sensor::Acc);
    let mut s = String::from(
        "\n# The filter parameters these figures imply (`attitude run --params FILE` reads them;\n\
         # docs/cli.md, \"noise\"). The largest axis is taken: the filters model one noise level.\n",
    );
    let (k, n, a1) = match gyr {
        Some(g) => {
            let k = [0, 1, 2].map(|i| match g.terms[i].random_walk {
                Some(w) if !w.upper_bound => w.coefficient,
                _ => f64::NAN,
            });
            (
                largest(k),
                largest(per_axis(g, |t| white(t).map(|x| x.0))),
                largest(g.adev_1s),
            )
        }
        None => (None, None, None),
    };
    let line = |name: &str, v: Option<f64>, why: &str| match v {
        Some(x) => format!("{name} = {x:.6e}  # {why}\n"),
        None => format!("# {name}: not determined by this recording ({why})\n"),
    };
    s += "\n[robust]\n";
    s += &line("bias_rw_rad_s_sqrt_s", k, "gyro RRW");
    s += &line("bias_sigma_rest_rad_s", a1, "gyro Allan deviation at 1 s");
    s += "\n[offline]\n";
    s += &line("gyr_noise_rad_s_sqrt_hz", n, "gyro ARW");
    s += &line("bias_rw_rad_s_sqrt_s", k, "gyro RRW");
    if let Some(v) = acc.and_then(|a| largest(per_axis(a, |t| white(t).map(|x| x.0)))) {
        let _ = writeln!(
            s,
            "# acc_noise_m_s2_sqrt_hz: the accelerometer's static floor is {v:.6e} m/s²/√Hz (VRW);\n\
             # the smoother's value also covers vibration in motion, so it is not set from it."
        );
    }
    s
}

/// The curve as CSV: `tau_s`, then `adev` and `rel_error` of each axis of each sensor.
pub fn curve_csv(r: &NoiseReport) -> String {
    let mut s = String::from("sensor,axis,cluster_size,tau_s,adev,rel_error,clusters\n");
    for sn in &r.sensors {
        for (i, c) in sn.curves.iter().enumerate() {
            for p in c {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{},{}",
                    sn.sensor.name(),
                    ['x', 'y', 'z'][i],
                    p.cluster_size,
                    p.tau_s,
                    p.adev,
                    p.rel_error,
                    p.clusters
                );
            }
        }
    }
    s
}

/// Runs `attitude noise`.
pub fn run(a: &NoiseArgs) -> Result<()> {
    let r = analyse(a)?;
    print!("{}", summary(&r));
    let inputs: Vec<&Path> = a.inputs.iter().map(|p| p.as_path()).collect();
    if let Some(out) = &a.output {
        std::fs::write(out, to_toml(&r, &inputs))
            .with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(out) = &a.curve {
        std::fs::write(out, curve_csv(&r))
            .with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(out) = &a.plot {
        let title = match a.inputs.len() {
            1 => format!("Allan deviation: {}", a.inputs[0].display()),
            n => format!(
                "Allan deviation: {} and {} more",
                a.inputs[0].display(),
                n - 1
            ),
        };
        crate::plot_allan::plot_allan(&r, out, &title)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

//! A bit-exact fingerprint of Mahony's and Madgwick's outputs, to show that a speed change does
//! not change results: every sample's status and attitude (and Mahony's gyro bias), their bit
//! patterns hashed (FNV-1a 64) per workload, in `f32` and `f64`, 6D and 9D, with the default
//! parameters, the tutorial's configuration (first-order Runge-Kutta, the tutorial's gains) and
//! variants that reach the other paths (RK2, RK4, declination, acceleration rejection, the
//! fast-convergence phase, sensor limits off), over the bench's seeded input, every fault
//! scenario and (when present) the BROAD trials.
//!
//! ```text
//! cargo run --release -p attitude-bench --example simple_digest > before.txt
//! # change the filter
//! cargo run --release -p attitude-bench --example simple_digest > after.txt && diff before.txt after.txt
//! ```
//! `--no-broad` skips the BROAD logs (`$ATTITUDE_DATA/broad`, else `../shared/data/broad`).

use attitude::filter::madgwick::{Madgwick, MadgwickParams};
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::{CommonParams, ImuSample, OrientationFilter, Propagation, SensorLimits};
use attitude::sim::faults::Scenario;
use attitude::{Real, Vec3};
use attitude_io::{log_files, trial_name, InputOptions, SampleRows};
use std::path::PathBuf;

struct Fnv(u64);

impl Fnv {
    fn put(&mut self, x: u64) {
        for b in x.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
    fn real<T: Real>(&mut self, x: T) {
        self.put(x.to_f64().to_bits());
    }
}

/// The common blocks of the variants.
fn commons<T: Real>() -> Vec<(&'static str, CommonParams<T>)> {
    let d = CommonParams::<T>::default();
    let with = |propagation| CommonParams { propagation, ..d };
    vec![
        ("default", d),
        ("rk1", with(Propagation::Rk1)),
        ("rk2", with(Propagation::Rk2)),
        ("rk4", with(Propagation::Rk4)),
        (
            "decl_rej_init",
            CommonParams {
                declination_rad: T::lit(0.2),
                acc_rejection_m_s2: Some(T::lit(2.0)),
                init_period_s: T::lit(1.0),
                ..d
            },
        ),
        (
            "rk1_no_limits",
            CommonParams {
                limits: SensorLimits::off(),
                ..with(Propagation::Rk1)
            },
        ),
    ]
}

/// A named constructor of one filter variant.
type Make<T> = (String, Box<dyn Fn() -> Box<dyn Filter<T>>>);

fn filters<T: Real + 'static>() -> Vec<Make<T>> {
    let mut out: Vec<Make<T>> = vec![];
    for (name, c) in commons::<T>() {
        out.push((
            format!("mahony_{name}"),
            Box::new(move || {
                Box::new(
                    Mahony::new(MahonyParams {
                        common: c,
                        ..attitude_bench::mahony_tutorial()
                    })
                    .expect("params"),
                )
            }),
        ));
        out.push((
            format!("mahony_ki05_{name}"),
            Box::new(move || {
                Box::new(
                    Mahony::new(MahonyParams {
                        ki: T::lit(0.5),
                        common: c,
                        ..MahonyParams::default()
                    })
                    .expect("params"),
                )
            }),
        ));
        out.push((
            format!("madgwick_{name}"),
            Box::new(move || {
                Box::new(
                    Madgwick::new(MadgwickParams {
                        common: c,
                        ..MadgwickParams::default()
                    })
                    .expect("params"),
                )
            }),
        ));
    }
    out
}

/// A filter and whatever state of its own it has beside the attitude.
trait Filter<T: Real>: OrientationFilter<T> {
    fn extra(&self) -> Vec3<T>;
}
impl<T: Real> Filter<T> for Mahony<T> {
    fn extra(&self) -> Vec3<T> {
        self.gyr_bias_rad_s()
    }
}
impl<T: Real> Filter<T> for Madgwick<T> {
    fn extra(&self) -> Vec3<T> {
        Vec3::zeros()
    }
}

fn digest<T: Real>(f: &mut dyn Filter<T>, samples: &[ImuSample<f64>], nine: bool) -> u64 {
    let c = |v: &Vec3<f64>| v.map(T::lit);
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for s in samples {
        let st = f.update(&ImuSample {
            dt_s: T::lit(s.dt_s),
            gyr_rad_s: c(&s.gyr_rad_s),
            acc_m_s2: s.acc_m_s2.as_ref().map(c),
            mag: if nine { s.mag.as_ref().map(c) } else { None },
        });
        h.put(st.0 as u64);
        let q = f.attitude();
        for x in [q.w, q.i, q.j, q.k] {
            h.real(x);
        }
        for x in f.extra().iter() {
            h.real(*x);
        }
    }
    h.0
}

fn run(name: &str, samples: &[ImuSample<f64>]) {
    fn one<T: Real + 'static>(name: &str, samples: &[ImuSample<f64>], prec: &str) {
        for nine in [false, true] {
            let d = if nine { "9d" } else { "6d" };
            for (v, make) in filters::<T>() {
                let mut f = make();
                println!(
                    "{name} {d} {prec} {v} {:016x}",
                    digest(&mut *f, samples, nine)
                );
            }
        }
    }
    one::<f32>(name, samples, "f32");
    one::<f64>(name, samples, "f64");
}

fn main() -> anyhow::Result<()> {
    let no_broad = std::env::args().any(|a| a == "--no-broad");
    run(
        "bench",
        &attitude_bench::samples::<f64>(&attitude_bench::raw(), true),
    );
    for sc in Scenario::all() {
        for rate in [100.0, 400.0] {
            let mut t_prev: Option<f64> = None;
            let s: Vec<ImuSample<f64>> = sc
                .rows::<f64>(rate)
                .map(|r| {
                    let dt = t_prev.map_or(1.0 / rate, |t| r.t_s - t);
                    if r.t_s.is_finite() {
                        t_prev = Some(r.t_s);
                    }
                    ImuSample {
                        dt_s: dt,
                        gyr_rad_s: r.gyr_rad_s,
                        acc_m_s2: Some(r.acc_m_s2),
                        mag: Some(r.mag_ut),
                    }
                })
                .collect();
            run(&format!("{}@{rate}", sc.name()), &s);
        }
    }
    if !no_broad {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = std::env::var_os("ATTITUDE_DATA")
            .map(|d| PathBuf::from(d).join("broad"))
            .unwrap_or_else(|| root.join("../shared/data/broad"));
        if dir.is_dir() {
            for path in log_files(&dir)? {
                let (rows, _) = SampleRows::read_all(&path, &InputOptions::default(), false)?;
                let s: Vec<_> = rows.into_iter().map(|r| r.sample).collect();
                run(&trial_name(&path), &s);
            }
        }
    }
    Ok(())
}

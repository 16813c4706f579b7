//! A bit-exact fingerprint of `Robust`'s outputs, to show that a speed change does not change
//! results: every sample's status, attitude, 1σ, bias and bias covariance (their bit patterns)
//! are hashed (FNV-1a 64) per workload, in `f32` and `f64`, 6D and 9D, with the default
//! parameters and a few variants that reach the other paths (magnetometer bias, latency,
//! declination, RK propagation, the accelerometer gate off), over the bench's seeded input,
//! every fault scenario and (when present) the BROAD trials.
//!
//! ```text
//! cargo run --release -p attitude-bench --example robust_digest > before.txt
//! # change the filter
//! cargo run --release -p attitude-bench --example robust_digest > after.txt && diff before.txt after.txt
//! ```
//! `--no-broad` skips the BROAD logs (`$ATTITUDE_DATA/broad`, else `../shared/data/broad`);
//! `--no-sigma` leaves the 1σ out of the hash (to check that a change touched only the σ).

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter, Propagation};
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

fn variants<T: Real>() -> Vec<(&'static str, RobustParams<T>)> {
    let d = RobustParams::<T>::default();
    let mut magbias = d;
    magbias.mag_bias_estimation = true;
    let mut delay = d;
    delay.mag_delay_s = T::lit(0.02);
    delay.common.declination_rad = T::lit(0.1);
    let mut rk = d;
    rk.common.propagation = Propagation::Rk2;
    let mut no_gate = d;
    no_gate.acc_gate = false;
    vec![
        ("default", d),
        ("mag_bias", magbias),
        ("delay_decl", delay),
        ("rk2", rk),
        ("no_gate", no_gate),
    ]
}

fn digest<T: Real>(p: RobustParams<T>, samples: &[ImuSample<f64>], nine: bool, sigma: bool) -> u64 {
    let mut f = Robust::<T>::new(p).expect("params");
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
        if sigma {
            let (a, b) = f.sigma_tilt_heading_rad();
            h.real(a);
            h.real(b);
        }
        for x in f.bias_rad_s().iter().chain(f.bias_covariance().iter()) {
            h.real(*x);
        }
    }
    h.0
}

fn run(name: &str, samples: &[ImuSample<f64>]) {
    let sigma = !std::env::args().any(|a| a == "--no-sigma");
    for nine in [false, true] {
        let d = if nine { "9d" } else { "6d" };
        for (v, p) in variants::<f32>() {
            println!(
                "{name} {d} f32 {v} {:016x}",
                digest(p, samples, nine, sigma)
            );
        }
        for (v, p) in variants::<f64>() {
            println!(
                "{name} {d} f64 {v} {:016x}",
                digest(p, samples, nine, sigma)
            );
        }
    }
}

fn main() -> anyhow::Result<()> {
    let no_broad = std::env::args().any(|a| a == "--no-broad");
    run(
        "bench",
        &attitude_bench::samples::<f64>(&attitude_bench::raw(), true),
    );
    for sc in Scenario::all() {
        for rate in [100.0, 400.0] {
            let s: Vec<ImuSample<f64>> = {
                let mut t_prev: Option<f64> = None;
                sc.rows::<f64>(rate)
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
                    .collect()
            };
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

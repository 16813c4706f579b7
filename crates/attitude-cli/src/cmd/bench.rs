//! `attitude bench`: ns per update of the filters on a log's samples (or a seeded simulated
//! flight), in f32 and f64, 6D and 9D. CSV on stdout: `filter,precision,mode,ns_per_update`.
//!
//! What is timed: `OrientationFilter::update` through a trait object over samples already in
//! memory (no I/O, no parsing), repeated until at least `--min-time-s` has passed, after one
//! warm-up pass; the best of `--repeats` measurements is reported (the least disturbed by other
//! processes). It includes the virtual call (about 1 ns) and the input validation every update
//! does. For statistically careful numbers use the criterion benches (docs/performance.md).

use crate::cli::BenchArgs;
use crate::registry::{self, FilterName, Tuning};
use anyhow::{bail, Result};
use attitude::filter::ImuSample;
use attitude::sim::flight::{imu_samples, simulate_flight, FlightConfig};
use attitude::{Real, Vec3};
use std::hint::black_box;
use std::time::Instant;

fn load(a: &BenchArgs) -> Result<Vec<ImuSample<f64>>> {
    let mut out = vec![];
    match &a.input {
        None => out = imu_samples(&simulate_flight(&FlightConfig::default()), true),
        Some(path) => {
            // Every data row, as `run` sees it (rejected rows included: dt NaN).
            let (rows, problems) = crate::io::SampleRows::read_all(path, &a.input_opts, false)?;
            if !problems.is_empty() {
                eprintln!("{}: {}", path.display(), problems.describe());
            }
            out = rows.into_iter().map(|r| r.sample).collect();
        }
    }
    if out.is_empty() {
        bail!("no samples to time");
    }
    Ok(out)
}

fn convert<T: Real>(s: &[ImuSample<f64>], nine_d: bool) -> Vec<ImuSample<T>> {
    let c = |v: Vec3<f64>| Vec3::new(T::lit(v.x), T::lit(v.y), T::lit(v.z));
    s.iter()
        .map(|x| ImuSample {
            dt_s: T::lit(x.dt_s),
            gyr_rad_s: c(x.gyr_rad_s),
            acc_m_s2: x.acc_m_s2.map(c),
            mag: if nine_d { x.mag.map(c) } else { None },
        })
        .collect()
}

/// ns per update of one filter, precision and mode.
fn time<T: registry::FileReal + 'static>(
    name: FilterName,
    samples: &[ImuSample<f64>],
    nine_d: bool,
    a: &BenchArgs,
) -> Result<f64> {
    let tuning = Tuning {
        no_mag: !nine_d,
        params: a.params.clone(),
        ..Tuning::default()
    };
    let data = convert::<T>(samples, nine_d);
    let mut f = registry::build::<T>(name, &tuning)?;
    for s in &data {
        black_box(f.update(black_box(s)));
    }
    let mut best = f64::INFINITY;
    for _ in 0..a.repeats.max(1) {
        let start = Instant::now();
        let mut n = 0u64;
        while start.elapsed().as_secs_f64() < a.min_time_s || n == 0 {
            f.reset();
            for s in &data {
                black_box(f.update(black_box(s)));
            }
            n += data.len() as u64;
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    Ok(best)
}

/// Runs `attitude bench`.
pub fn run(a: &BenchArgs) -> Result<()> {
    let tuning = Tuning {
        params: a.params.clone(),
        ..Tuning::default()
    };
    tuning.warn_deprecations()?;
    let samples = load(a)?;
    let names: Vec<FilterName> = match a.filter {
        Some(f) => vec![f],
        None => FilterName::ALL.to_vec(),
    };
    let has_mag = samples.iter().any(|s| s.mag.is_some());
    println!("filter,precision,mode,ns_per_update");
    for name in names {
        let modes: &[bool] = if has_mag { &[false, true] } else { &[false] };
        for &nine in modes {
            let mode = if nine { "9d" } else { "6d" };
            let ns = time::<f32>(name, &samples, nine, a)?;
            println!("{},f32,{mode},{ns:.1}", name.as_str());
            let ns = time::<f64>(name, &samples, nine, a)?;
            println!("{},f64,{mode},{ns:.1}", name.as_str());
        }
    }
    Ok(())
}

//! `attitude bench`: ns per update of the filters on a log's samples (or a seeded simulated
//! flight), in f32 and f64, 6D and 9D. CSV on stdout: `filter,precision,mode,ns_per_update`.
//!
//! What is timed: `OrientationFilter::update` through a trait object over samples already in
//! memory (no I/O, no parsing), repeated until at least `--min-time-s` has passed, after one
//! warm-up pass; the best of `--repeats` measurements is reported (the least disturbed by other
//! processes). It includes the virtual call (about 1 ns) and the input validation every update
//! does. For statistically careful numbers use the criterion benches (docs/performance.md).
//!
//! The filters are built from the tuning options exactly as `run` builds them
//! ([`registry::build`] over the same [`Tuning`]): `attitude bench -f mahony --method rk1 --ki
//! 0.2` times the configuration that `attitude run -f mahony --method rk1 --ki 0.2` runs.

use crate::cli::BenchArgs;
use crate::io::pipeline::FilterSpec;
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

/// The timed filter's specification: `run`'s mapping ([`registry::spec`]) of the tuning
/// options, 6D (`--no-mag`) unless `nine_d` and the options allow the magnetometer.
fn spec<T: registry::FileReal + 'static>(
    name: FilterName,
    nine_d: bool,
    a: &BenchArgs,
) -> Result<FilterSpec<T>> {
    let tuning = Tuning {
        no_mag: a.tuning.no_mag || !nine_d,
        ..a.tuning.clone()
    };
    registry::spec::<T>(name, &tuning)
}

/// ns per update of one filter, precision and mode.
fn time<T: registry::FileReal + 'static>(
    name: FilterName,
    samples: &[ImuSample<f64>],
    nine_d: bool,
    a: &BenchArgs,
) -> Result<f64> {
    let data = convert::<T>(samples, nine_d);
    let mut f = spec::<T>(name, nine_d, a)?
        .build()
        .map_err(|e| anyhow::anyhow!("{}: {e}", name.resolve().as_str()))?;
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

/// The filters to time: `--filter`, else every filter that takes the given options (a
/// filter-specific option such as `--kp` belongs to one filter); an error when none does.
fn filters(a: &BenchArgs) -> Result<Vec<FilterName>> {
    if let Some(f) = a.filter {
        return Ok(vec![f]);
    }
    let mut names = vec![];
    let mut refused = None;
    for name in FilterName::ALL {
        match a.tuning.check_owner(name) {
            Ok(()) => names.push(name),
            Err(e) => refused = Some(e),
        }
    }
    match (names.is_empty(), refused) {
        (true, Some(e)) => Err(e),
        _ => Ok(names),
    }
}

/// Runs `attitude bench`.
pub fn run(a: &BenchArgs) -> Result<()> {
    a.tuning.warn_deprecations()?;
    let samples = load(a)?;
    let names = filters(a)?;
    let has_mag = samples.iter().any(|s| s.mag.is_some()) && !a.tuning.no_mag;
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

#[cfg(test)]
mod tests {
    use super::*;
    use attitude::filter::common::Propagation;
    use attitude::filter::mahony::{Mahony, MahonyParams};
    use attitude::filter::OrientationFilter;
    use clap::Parser;

    fn args(extra: &[&str]) -> BenchArgs {
        let argv = ["attitude", "bench"]
            .into_iter()
            .chain(extra.iter().copied());
        match crate::cli::Cli::try_parse_from(argv).unwrap().command {
            crate::cli::Command::Bench(a) => a,
            _ => unreachable!(),
        }
    }

    /// The options change what is timed: `bench --method rk1 --kp 2 --ki 0.2` builds the
    /// Mahony filter `run` would (the parameters set field by field here), and that filter's
    /// estimates differ from the default configuration's on the timed samples.
    #[test]
    fn options_change_the_timed_filter() {
        let a = args(&[
            "-f", "mahony", "--method", "rk1", "--kp", "2.5", "--ki", "0.2",
        ]);
        let d = MahonyParams::<f32>::default();
        let want = MahonyParams {
            kp: 2.5,
            ki: 0.2,
            common: attitude::filter::CommonParams {
                propagation: Propagation::Rk1,
                use_mag: false,
                ..d.common
            },
            ..d
        };
        assert_eq!(
            spec::<f32>(FilterName::Mahony, false, &a).unwrap(),
            FilterSpec::Mahony(want)
        );
        let default = spec::<f32>(FilterName::Mahony, false, &args(&[])).unwrap();
        assert_ne!(default, FilterSpec::Mahony(want));

        let samples = convert::<f32>(&load(&a).unwrap(), false);
        let run = |s: FilterSpec<f32>| -> Vec<attitude::Quat<f32>> {
            let mut f = s.build().unwrap();
            samples
                .iter()
                .map(|x| {
                    f.update(x);
                    f.attitude()
                })
                .collect()
        };
        let tuned = run(spec::<f32>(FilterName::Mahony, false, &a).unwrap());
        let mut direct = Mahony::<f32>::new(want).unwrap();
        let direct: Vec<attitude::Quat<f32>> = samples
            .iter()
            .map(|x| {
                direct.update(x);
                direct.attitude()
            })
            .collect();
        assert_eq!(
            tuned, direct,
            "bench's filter is the one the options describe"
        );
        assert_ne!(tuned, run(default), "the options change the estimates");
    }

    /// `--no-mag` and a filter-specific option narrow what is timed; options of two filters
    /// together leave nothing and are refused.
    #[test]
    fn options_choose_the_timed_filters() {
        assert_eq!(filters(&args(&[])).unwrap(), FilterName::ALL.to_vec());
        assert_eq!(
            filters(&args(&["--kp", "3"])).unwrap(),
            vec![FilterName::Mahony]
        );
        assert_eq!(
            filters(&args(&["--no-acc-gate"])).unwrap(),
            vec![FilterName::Robust]
        );
        assert!(filters(&args(&["--kp", "3", "--beta", "0.2"])).is_err());
        let s = spec::<f64>(FilterName::Robust, true, &args(&["--no-mag"])).unwrap();
        assert!(matches!(s, FilterSpec::Robust(p) if !p.common.use_mag));
    }
}

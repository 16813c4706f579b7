//! Cost per sample of the whole-log smoother (`filter::smoother::smooth`) beside the previous
//! offline estimator (`robust::offline::estimate_offline`, three online passes) in the same run,
//! on a seeded 60 s log at 200 Hz (5 s rest, then coning with a gyro bias).
//!
//! `smoother_log/9d` is the whole pipeline of `attitude run --offline` on the 9D log
//! (`smooth_log`: the magnetometer-latency search, then `smooth`).
//!
//! `cargo bench -p attitude --bench smoother` (criterion reports time per log; `Throughput`
//! gives samples/s, i.e. 1/(µs per sample)). On a loaded machine, wall time overstates the cost;
//! the group `offline_cpu` times the same calls by this thread's CPU time (Linux
//! `/proc/thread-self/schedstat`, nanoseconds on the CPU; skipped where it is not readable), which
//! other processes on a shared machine do not inflate.
use attitude::filter::robust::offline::estimate_offline;
use attitude::filter::robust::RobustParams;
use attitude::filter::smoother::{smooth, smooth_log, SmootherParams};
use attitude::filter::ImuSample;
use attitude::rotation::up_in_body;
use attitude::sim::{Coning, Motion};
use attitude::{Quat, Vec3};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 12_000;

fn log(nine_d: bool) -> Vec<ImuSample<f64>> {
    let m = Coning {
        half_angle_rad: 20f64.to_radians(),
        freq_hz: 0.5,
    };
    let dt = 1.0 / 200.0;
    let bias = Vec3::new(0.01, -0.02, 0.005);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    // Deterministic broadband "noise" (incommensurate sines), enough to exercise every branch.
    let noise = |k: usize, s: f64| {
        let x = k as f64;
        Vec3::new((x * 1.7).sin(), (x * 2.3).sin(), (x * 3.1).sin()) * s
    };
    (0..N)
        .map(|k| {
            let t = (k as f64 * dt - 5.0).max(0.0);
            let (q, w) = if k as f64 * dt < 5.0 {
                (m.attitude(0.0), Vec3::zeros())
            } else {
                (m.attitude(t), m.rate_body(t))
            };
            let q: Quat<f64> = q;
            ImuSample {
                dt_s: dt,
                gyr_rad_s: w + bias + noise(k, 0.005),
                acc_m_s2: Some(up_in_body(&q) * 9.81 + noise(k + 7, 0.05)),
                mag: nine_d.then(|| q.inverse_transform_vector(&mag_nav) + noise(k + 13, 0.3)),
            }
        })
        .collect()
}

/// This thread's time on the CPU (Linux `/proc/thread-self/schedstat`, first field, ns).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// The estimators compared, by name: `(name, nine_d, run)`.
type Case = (&'static str, bool, fn(&[ImuSample<f64>]));

const CASES: [Case; 5] = [
    ("smoother/6d", false, |d| {
        black_box(smooth(
            &SmootherParams::default(),
            RobustParams::default(),
            d,
        ))
        .ok();
    }),
    ("forward_backward/6d", false, |d| {
        black_box(estimate_offline(RobustParams::default(), d)).ok();
    }),
    ("smoother/9d", true, |d| {
        black_box(smooth(
            &SmootherParams::default(),
            RobustParams::default(),
            d,
        ))
        .ok();
    }),
    ("smoother_log/9d", true, |d| {
        black_box(smooth_log(
            &SmootherParams::default(),
            RobustParams::default(),
            d,
            true,
        ))
        .ok();
    }),
    ("forward_backward/9d", true, |d| {
        black_box(estimate_offline(RobustParams::default(), d)).ok();
    }),
];

fn offline(c: &mut Criterion) {
    let logs = [log(false), log(true)];
    let mut g = c.benchmark_group("offline");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(10);
    for (name, nine, run) in CASES {
        let data = &logs[nine as usize];
        g.bench_function(name, |b| b.iter(|| run(black_box(data))));
    }
    g.finish();
    if thread_cpu_ns().is_none() {
        return;
    }
    let mut g = c.benchmark_group("offline_cpu");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(10);
    for (name, nine, run) in CASES {
        let data = &logs[nine as usize];
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let t0 = thread_cpu_ns().unwrap_or(0);
                for _ in 0..iters {
                    run(black_box(data));
                }
                Duration::from_nanos(thread_cpu_ns().unwrap_or(0).saturating_sub(t0))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, offline);
criterion_main!(benches);

//! ns per update of every filter (Mahony, Madgwick, robust), f32 and f64, 6D and 9D, on seeded realistic inputs
//! (coning motion + white noise + gyro bias).
//!
//! `cargo bench -p attitude --bench filters`
use attitude::filter::madgwick::{Madgwick, MadgwickParams};
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::rotation::up_in_body;
use attitude::sim::{rng::SplitMix64, Coning, Motion};
use attitude::{Real, Vec3};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

const N: usize = 4096;

/// Seeded samples in f64; converted per precision.
pub fn samples<T: Real>(nine_d: bool) -> Vec<ImuSample<T>> {
    let m = Coning {
        half_angle_rad: 20f64.to_radians(),
        freq_hz: 0.5,
    };
    let mut rng = SplitMix64::new(0x9E37_79B9_7F4A_7C15);
    let dt = 1.0 / 200.0;
    let bias = Vec3::new(0.01, -0.02, 0.005);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let c = |v: Vec3<f64>| Vec3::new(T::lit(v.x), T::lit(v.y), T::lit(v.z));
    (0..N)
        .map(|k| {
            let t = k as f64 * dt;
            let q = m.attitude(t);
            let gyr = m.rate_body(t) + bias + rng.uniform3(0.01);
            let acc = up_in_body(&q) * 9.81 + rng.uniform3(0.1);
            let mag = q.inverse_transform_vector(&mag_nav) + rng.uniform3(0.5);
            ImuSample {
                dt_s: T::lit(dt),
                gyr_rad_s: c(gyr),
                acc_m_s2: Some(c(acc)),
                mag: nine_d.then(|| c(mag)),
            }
        })
        .collect()
}

fn run<T: Real, F: OrientationFilter<T>>(
    c: &mut Criterion,
    group: &str,
    name: &str,
    make: impl Fn() -> F,
) {
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(N as u64));
    for (mode, nine) in [("6d", false), ("9d", true)] {
        let data = samples::<T>(nine);
        g.bench_function(format!("{name}/{mode}"), |b| {
            let mut f = make();
            b.iter(|| {
                f.reset();
                for s in &data {
                    black_box(f.update(black_box(s)));
                }
                black_box(f.attitude())
            })
        });
    }
    g.finish();
}

fn filters(c: &mut Criterion) {
    run::<f32, _>(c, "filters/f32", "mahony", || {
        Mahony::new(MahonyParams::default()).expect("default params are valid")
    });
    run::<f64, _>(c, "filters/f64", "mahony", || {
        Mahony::new(MahonyParams::default()).expect("default params are valid")
    });
    run::<f32, _>(c, "filters/f32", "madgwick", || {
        Madgwick::new(MadgwickParams::default()).expect("default params are valid")
    });
    run::<f64, _>(c, "filters/f64", "madgwick", || {
        Madgwick::new(MadgwickParams::default()).expect("default params are valid")
    });
    run::<f32, _>(c, "filters/f32", "robust", || {
        Robust::new(RobustParams::default()).expect("default params are valid")
    });
    run::<f64, _>(c, "filters/f64", "robust", || {
        Robust::new(RobustParams::default()).expect("default params are valid")
    });
}

criterion_group!(benches, filters);
criterion_main!(benches);

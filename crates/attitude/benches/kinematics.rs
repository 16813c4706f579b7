//! ns per attitude update of every kinematics method, f32 and f64, on seeded coning data.
//!
//! `cargo bench -p attitude --bench kinematics`
use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::sim::{Coning, Motion};
use attitude::{Quat, Real};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

const N: usize = 4096;

fn intervals<T: Real>() -> Vec<GyroInterval<T>> {
    let m = Coning {
        half_angle_rad: T::lit(5f64.to_radians()),
        freq_hz: T::lit(2.0),
    };
    let dt = 1.0 / 200.0;
    (0..N)
        .map(|k| m.increment_interval(T::lit(k as f64 * dt), T::lit((k + 1) as f64 * dt)))
        .collect()
}

fn bench_precision<T: Real>(c: &mut Criterion, name: &str) {
    let ivs = intervals::<T>();
    let mut g = c.benchmark_group(format!("kinematics/{name}"));
    g.throughput(Throughput::Elements(N as u64));
    for method in Method::ALL {
        let mut integ = Integrator::<T>::new(method, Quat::identity()).expect("Method::ALL");
        let n = integ.intervals_per_update();
        g.bench_function(BenchmarkId::from_parameter(method), |b| {
            b.iter(|| {
                integ.set_attitude(&Quat::identity());
                for chunk in ivs.chunks_exact(n) {
                    // Pitch stays far from ±90° on this motion: the Euler ODE never stops.
                    let _ = integ.update(black_box(chunk));
                }
                black_box(integ.attitude())
            })
        });
    }
    g.finish();
}

fn kinematics(c: &mut Criterion) {
    bench_precision::<f32>(c, "f32");
    bench_precision::<f64>(c, "f64");
}

criterion_group!(benches, kinematics);
criterion_main!(benches);

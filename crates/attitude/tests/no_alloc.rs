//! No update allocates: a counting global allocator (per thread, so the other test threads do
//! not count) around every filter × propagation × precision × 6D/9D, the multi-IMU bank and every
//! kinematics method,
//! over input with NaNs, infinities, zero vectors, missing sensors and bad time steps.
//!
//! (The core forbids `unsafe`; this test crate needs it only for the `GlobalAlloc` impl.)

use attitude::filter::CommonParams;
use attitude::filter::{
    ImuSample, Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Propagation,
    Status,
};
use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::{Quat, Real, Vec3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

#[path = "support/imu.rs"]
mod imu;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc_zeroed(l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

/// The faulty input plus extremes (infinities, huge and tiny values, absurd rates).
fn input<T: Real>() -> Vec<ImuSample<T>> {
    let mut v = imu::faulty::<T>();
    let big = T::lit(1e30);
    let inf = T::lit(f64::INFINITY);
    let tiny = T::lit(1e-30);
    let extremes = [
        (
            Vec3::new(inf, T::zero(), T::zero()),
            Some(Vec3::new(big, big, big)),
        ),
        (Vec3::new(big, -big, big), Some(Vec3::new(tiny, tiny, tiny))),
        (Vec3::zeros(), Some(Vec3::new(T::zero(), T::zero(), inf))),
        (Vec3::new(T::lit(1e3), T::zero(), T::zero()), None),
    ];
    for (k, (g, a)) in extremes.into_iter().enumerate() {
        let mut s = v[100 + k];
        s.gyr_rad_s = g;
        s.acc_m_s2 = a;
        s.mag = a;
        v.insert(100 + k, s);
    }
    v
}

fn filters<T: Real + 'static>() -> Vec<Box<dyn OrientationFilter<T>>> {
    let mut out: Vec<Box<dyn OrientationFilter<T>>> = vec![];
    for prop in [
        Propagation::Exp,
        Propagation::Rk1,
        Propagation::Rk2,
        Propagation::Rk4,
    ] {
        for use_mag in [false, true] {
            out.push(Box::new(
                Mahony::new(MahonyParams {
                    common: CommonParams {
                        propagation: prop,
                        use_mag,
                        init_period_s: T::lit(0.2),
                        ..Default::default()
                    },
                    ..Default::default()
                })
                .unwrap(),
            ));
            out.push(Box::new(
                Madgwick::new(MadgwickParams {
                    common: CommonParams {
                        propagation: prop,
                        use_mag,
                        init_period_s: T::lit(0.2),
                        ..Default::default()
                    },
                    ..Default::default()
                })
                .unwrap(),
            ));
        }
    }
    out
}

fn filters_do_not_allocate<T: Real + 'static>() {
    let data = input::<T>();
    let mut fs = filters::<T>();
    let mut q = vec![Quat::identity(); data.len()];
    let mut st = vec![Status::empty(); data.len()];
    for f in fs.iter_mut() {
        let n = allocations(|| {
            for s in &data {
                std::hint::black_box(f.update(s));
            }
            f.reset();
            f.update_batch(&data, &mut q, &mut st);
            f.set_attitude(&Quat::identity());
        });
        assert_eq!(n, 0, "an update allocated");
    }
}

#[test]
fn filter_updates_do_not_allocate_f32() {
    filters_do_not_allocate::<f32>();
}

#[test]
fn filter_updates_do_not_allocate_f64() {
    filters_do_not_allocate::<f64>();
}

#[test]
fn bank_updates_do_not_allocate() {
    use attitude::filter::multi::{BankSamples, MahonyBank};
    let data = input::<f32>();
    let lanes: Vec<BankSamples<f32, 8>> = data
        .windows(8)
        .map(|w| {
            let ax = |f: &dyn Fn(&ImuSample<f32>) -> Option<Vec3<f32>>| {
                [0, 1, 2].map(|a| core::array::from_fn(|i| f(&w[i]).map_or(f32::NAN, |v| v[a])))
            };
            BankSamples {
                dt_s: core::array::from_fn(|i| w[i].dt_s),
                gyr_rad_s: ax(&|s| Some(s.gyr_rad_s)),
                acc_m_s2: ax(&|s| s.acc_m_s2),
                mag: Some(ax(&|s| s.mag)),
            }
        })
        .collect();
    for p in [
        MahonyParams::default(),
        MahonyParams {
            common: CommonParams {
                propagation: Propagation::Rk4,
                use_mag: false,
                ..Default::default()
            },
            ..Default::default()
        },
    ] {
        let mut bank = MahonyBank::<f32, 8>::new(p).unwrap();
        let mut st = [Status::empty(); 8];
        let n = allocations(|| {
            for s in &lanes {
                bank.update(s, &mut st);
            }
        });
        assert_eq!(n, 0, "a bank update allocated");
    }
}

#[test]
fn kinematics_updates_do_not_allocate() {
    let data = input::<f64>();
    let mut ivs: Vec<GyroInterval<f64>> = data
        .windows(2)
        .map(|w| GyroInterval::from_rates(w[1].dt_s, w[0].gyr_rad_s, w[1].gyr_rad_s))
        .collect();
    // Some delivered increments, including a NaN one.
    ivs[10].dtheta_rad = Some(Vec3::new(0.01, 0.0, 0.0));
    ivs[11].dtheta_rad = Some(Vec3::new(f64::NAN, 0.0, 0.0));
    for method in Method::ALL {
        let mut m = Integrator::<f64>::new(method, Quat::identity()).unwrap();
        let k = m.intervals_per_update();
        let n = allocations(|| {
            for chunk in ivs.chunks(k) {
                let _ = std::hint::black_box(m.update(chunk)); // errors are fine, allocating is not
            }
            let _ = m.update(&[]);
        });
        assert_eq!(n, 0, "{method} allocated");
    }
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
}

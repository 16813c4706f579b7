//! A small fixed workload for instruction counts (callgrind is stable on a shared machine where
//! wall-clock time is not):
//!
//! ```text
//! cargo build --release -p attitude-bench --bin probe
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='probe::run_*' \
//!     target/release/probe NAME [REPEATS]
//! ```
//! runs filter `NAME` over the seeded inputs (`attitude_bench::raw`, 4096 samples) `REPEATS`
//! times (default 4) and prints the number of updates; callgrind's `Ir` total divided by that is
//! instructions per update. Only the `run_*` loop is collected, so input generation is excluded.
//! Names: `mahony6`, `mahony9`, `madgwick6`, `madgwick9` (f32), `mahony6_f64`, `madgwick6_f64`,
//! `mahony6_rk1`, `mahony9_rk1`, `madgwick6_rk1`, `madgwick9_rk1` (f32, the tutorial's
//! configuration: [`attitude_bench::mahony_tutorial`], [`attitude_bench::madgwick_tutorial`]),
//! `mahony6_batch` (f32 `update_batch`), `madgwick9_f64_batch`, `kinematics` (every method, f64),
//! `bank6`, `bank9` (`MahonyBank<f32, 8>`; prints the number of filter updates),
//! `ahrs_mahony6`, `ahrs_madgwick6`, `ahrs_mahony9`, `ahrs_madgwick9`,
//! `ahrs_mahony6_tutorial`, `ahrs_mahony9_tutorial` (Kp 2, Ki = the tutorial's at 200 Hz), `imu_fusion6`, `vqf6`,
//! `dcmimu6`.

use attitude::filter::madgwick::{Madgwick, MadgwickParams};
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::Real;
use attitude_bench::{raw, samples, Raw, DT_S};
use std::hint::black_box;

#[inline(never)]
fn run_ours<T: Real, F: OrientationFilter<T>>(f: &mut F, s: &[ImuSample<T>], reps: usize) {
    for _ in 0..reps {
        f.reset();
        for x in s {
            black_box(f.update(black_box(x)));
        }
    }
    black_box(f.attitude());
}

#[inline(never)]
fn run_batch<T: Real, F: OrientationFilter<T>>(f: &mut F, s: &[ImuSample<T>], reps: usize) {
    let mut q = vec![attitude::Quat::identity(); s.len()];
    let mut st = vec![attitude::filter::Status::empty(); s.len()];
    for _ in 0..reps {
        f.reset();
        black_box(f.update_batch(black_box(s), &mut q, &mut st));
    }
    black_box((&q, &st));
}

/// Every kinematics method over intervals formed from the samples' rates (links them all, for
/// the panic-path check).
#[inline(never)]
fn run_kinematics(d: &[Raw], reps: usize) -> usize {
    use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
    use attitude::Vec3;
    let v = |a: [f64; 3]| Vec3::new(a[0], a[1], a[2]);
    let ivs: Vec<_> = d
        .windows(2)
        .map(|w| GyroInterval::from_rates(DT_S, v(w[0].gyr), v(w[1].gyr)))
        .collect();
    let mut n = 0;
    for _ in 0..reps {
        for m in Method::ALL {
            let Ok(mut it) = Integrator::<f64>::new(m, attitude::Quat::identity()) else {
                continue;
            };
            for c in ivs.chunks(it.intervals_per_update()) {
                let _ = black_box(it.update(black_box(c)));
                n += 1;
            }
            let Ok(mut it) = Integrator::<f32>::new(m, attitude::Quat::identity()) else {
                continue;
            };
            let _ = black_box(it.update(&[]));
        }
    }
    n
}

/// Inputs for `MahonyBank<f32, 8>`: 8 IMUs (the seeded input, shifted by 64 samples per lane).
fn bank_input(d: &[Raw], nine: bool) -> Vec<attitude::filter::multi::BankSamples<f32, 8>> {
    (0..d.len() - 8 * 64)
        .map(|k| {
            let lane = |i: usize| &d[k + 64 * i];
            let ax = |f: &dyn Fn(&Raw) -> [f64; 3]| {
                [0, 1, 2].map(|a| core::array::from_fn(|i| f(lane(i))[a] as f32))
            };
            attitude::filter::multi::BankSamples {
                dt_s: [DT_S as f32; 8],
                gyr_rad_s: ax(&|r| r.gyr),
                acc_m_s2: ax(&|r| r.acc),
                mag: nine.then(|| ax(&|r| r.mag)),
            }
        })
        .collect()
}

/// `MahonyBank<f32, 8>` over `batch`, `reps` passes; returns the number of filter updates.
#[inline(never)]
fn run_bank(batch: &[attitude::filter::multi::BankSamples<f32, 8>], reps: usize) -> usize {
    use attitude::filter::multi::MahonyBank;
    use attitude::filter::Status;
    let mut bank = MahonyBank::<f32, 8>::new(MahonyParams::default()).expect("valid");
    let mut st = [Status::empty(); 8];
    for _ in 0..reps {
        bank.reset();
        for s in batch {
            bank.update(black_box(s), &mut st);
            black_box(&st);
        }
    }
    reps * batch.len() * 8
}

#[inline(never)]
fn run_ahrs<F: ahrs::Ahrs<f32>>(mk: impl Fn() -> F, d: &[Raw], nine: bool, reps: usize) {
    use nalgebra034::Vector3;
    let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let d: Vec<_> = d.iter().map(|r| (v(r.gyr), v(r.acc), v(r.mag))).collect();
    ahrs_loop(mk, &d, nine, reps);
}

#[inline(never)]
#[allow(clippy::type_complexity)]
fn ahrs_loop<F: ahrs::Ahrs<f32>>(
    mk: impl Fn() -> F,
    d: &[(
        nalgebra034::Vector3<f32>,
        nalgebra034::Vector3<f32>,
        nalgebra034::Vector3<f32>,
    )],
    nine: bool,
    reps: usize,
) {
    for _ in 0..reps {
        let mut f = mk();
        for (g, a, m) in d {
            if nine {
                let _ = black_box(f.update(black_box(g), black_box(a), black_box(m)));
            } else {
                let _ = black_box(f.update_imu(black_box(g), black_box(a)));
            }
        }
    }
}

#[inline(never)]
fn run_imu_fusion(d: &[Raw], reps: usize) {
    use imu_fusion::{FusionAhrs, FusionAhrsSettings, FusionConvention, FusionVector};
    let deg = 180.0 / std::f64::consts::PI;
    for _ in 0..reps {
        let mut f = FusionAhrs::new();
        let mut s = FusionAhrsSettings::new();
        s.convention = FusionConvention::ENU;
        f.update_settings(s);
        for r in d {
            let g = FusionVector::new(
                (r.gyr[0] * deg) as f32,
                (r.gyr[1] * deg) as f32,
                (r.gyr[2] * deg) as f32,
            );
            let a = FusionVector::new(
                (r.acc[0] / 9.81) as f32,
                (r.acc[1] / 9.81) as f32,
                (r.acc[2] / 9.81) as f32,
            );
            f.update_no_mag(black_box(g), black_box(a), DT_S as f32);
        }
        black_box(f.quaternion);
    }
}

#[inline(never)]
fn run_vqf(d: &[Raw], reps: usize) {
    use nalgebra033::Vector3;
    let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let p = std::time::Duration::from_secs_f64(DT_S);
    for _ in 0..reps {
        let mut f = vqf::Vqf::new(p, p, vqf::VqfParameters::default());
        for r in d {
            f.update(black_box(v(r.gyr)), black_box(v(r.acc)));
        }
        black_box(f.orientation());
    }
}

#[inline(never)]
fn run_dcmimu(d: &[Raw], reps: usize) {
    let t = |a: [f64; 3]| (a[0] as f32, a[1] as f32, a[2] as f32);
    for _ in 0..reps {
        let mut f = dcmimu::DCMIMU::new();
        for r in d {
            f.update_only(black_box(t(r.gyr)), black_box(t(r.acc)), DT_S as f32);
        }
        black_box(f.to_euler_angles());
    }
}

/// The `ahrs` crate's Mahony with the gains of [`attitude_bench::mahony_tutorial`] (its `ki`
/// multiplies `∫e dt`, so it is our `Ki` in s⁻²).
fn ahrs_mahony_tutorial() -> ahrs::Mahony<f32> {
    let p = attitude_bench::mahony_tutorial::<f32>();
    ahrs::Mahony::new(DT_S as f32, p.kp, p.ki)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "mahony6".into());
    let reps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(4);
    let d = raw();
    fn mahony<T: Real>() -> Mahony<T> {
        Mahony::new(MahonyParams::default()).expect("valid")
    }
    fn madgwick<T: Real>() -> Madgwick<T> {
        Madgwick::new(MadgwickParams::default()).expect("valid")
    }
    fn mahony_tutorial<T: Real>() -> Mahony<T> {
        Mahony::new(attitude_bench::mahony_tutorial()).expect("valid")
    }
    fn madgwick_tutorial<T: Real>() -> Madgwick<T> {
        Madgwick::new(attitude_bench::madgwick_tutorial()).expect("valid")
    }
    fn robust<T: Real>() -> attitude::filter::robust::Robust<T> {
        attitude::filter::robust::Robust::new(attitude::filter::robust::RobustParams::default())
            .expect("valid")
    }
    match name.as_str() {
        "robust6" => run_ours::<f32, _>(&mut robust(), &samples(&d, false), reps),
        "robust9" => run_ours::<f32, _>(&mut robust(), &samples(&d, true), reps),
        "mahony6" => run_ours::<f32, _>(&mut mahony(), &samples(&d, false), reps),
        "mahony9" => run_ours::<f32, _>(&mut mahony(), &samples(&d, true), reps),
        "madgwick6" => run_ours::<f32, _>(&mut madgwick(), &samples(&d, false), reps),
        "madgwick9" => run_ours::<f32, _>(&mut madgwick(), &samples(&d, true), reps),
        "mahony6_rk1" => run_ours::<f32, _>(&mut mahony_tutorial(), &samples(&d, false), reps),
        "mahony9_rk1" => run_ours::<f32, _>(&mut mahony_tutorial(), &samples(&d, true), reps),
        "madgwick6_rk1" => run_ours::<f32, _>(&mut madgwick_tutorial(), &samples(&d, false), reps),
        "madgwick9_rk1" => run_ours::<f32, _>(&mut madgwick_tutorial(), &samples(&d, true), reps),
        "mahony6_batch" => run_batch::<f32, _>(&mut mahony(), &samples(&d, false), reps),
        "madgwick9_f64_batch" => run_batch::<f64, _>(&mut madgwick(), &samples(&d, true), reps),
        "bank6" => {
            println!("{}", run_bank(&bank_input(&d, false), reps));
            return;
        }
        "bank9" => {
            println!("{}", run_bank(&bank_input(&d, true), reps));
            return;
        }
        "kinematics" => {
            println!("{}", run_kinematics(&d, reps));
            return;
        }
        "mahony6_f64" => run_ours::<f64, _>(&mut mahony(), &samples(&d, false), reps),
        "madgwick6_f64" => run_ours::<f64, _>(&mut madgwick(), &samples(&d, false), reps),
        "ahrs_mahony6" => run_ahrs(|| ahrs::Mahony::new(DT_S as f32, 2.0, 0.1), &d, false, reps),
        "ahrs_mahony9" => run_ahrs(|| ahrs::Mahony::new(DT_S as f32, 2.0, 0.1), &d, true, reps),
        "ahrs_mahony6_tutorial" => run_ahrs(ahrs_mahony_tutorial, &d, false, reps),
        "ahrs_mahony9_tutorial" => run_ahrs(ahrs_mahony_tutorial, &d, true, reps),
        "ahrs_madgwick6" => run_ahrs(|| ahrs::Madgwick::new(DT_S as f32, 0.1), &d, false, reps),
        "ahrs_madgwick9" => run_ahrs(|| ahrs::Madgwick::new(DT_S as f32, 0.1), &d, true, reps),
        "imu_fusion6" => run_imu_fusion(&d, reps),
        "vqf6" => run_vqf(&d, reps),
        "dcmimu6" => run_dcmimu(&d, reps),
        other => {
            eprintln!("unknown probe {other}");
            std::process::exit(2);
        }
    }
    println!("{}", reps * d.len());
}

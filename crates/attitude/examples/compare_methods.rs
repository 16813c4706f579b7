//! Compares every attitude-update method on coning motions and a smooth manoeuvre.
//!
//! Run with `cargo run --release -p attitude --example compare_methods`.
//! Prints markdown tables: the attitude error after 60 s (as a drift in deg/h) from exact angle
//! increments and from rate samples (increments then formed by the trapezoid rule), and the cost
//! per gyro sample in ns (std::time::Instant over all samples, f64, release build).

use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::rotation::{error_angle, EulerZyx};
use attitude::sim::{Coning, Motion};
use attitude::{Quat, Vec3};
use std::time::Instant;

const RATE_HZ: f64 = 200.0;
const T_S: f64 = 60.0;

/// A smooth tumbling manoeuvre: ZYX angles φ = 0.6 sin(1.3t), θ = 0.4 sin(0.9t + 0.5),
/// ψ = 0.8 t + 0.5 sin(2.1t). Body rate from the Euler-rate relation; increments by 8-point
/// Gauss–Legendre quadrature per interval (error ≪ 1e-15 rad at 200 Hz).
struct Tumble;

impl Tumble {
    fn angles(t: f64) -> ([f64; 3], [f64; 3]) {
        let e = [
            0.6 * (1.3 * t).sin(),
            0.4 * (0.9 * t + 0.5).sin(),
            0.8 * t + 0.5 * (2.1 * t).sin(),
        ];
        let d = [
            0.78 * (1.3 * t).cos(),
            0.36 * (0.9 * t + 0.5).cos(),
            0.8 + 1.05 * (2.1 * t).cos(),
        ];
        (e, d)
    }
}

impl Motion<f64> for Tumble {
    fn attitude(&self, t: f64) -> Quat<f64> {
        let (e, _) = Self::angles(t);
        EulerZyx::new(e[0], e[1], e[2]).to_quat()
    }
    fn rate_body(&self, t: f64) -> Vec3<f64> {
        let ([r, p, _], [dr, dp, dy]) = Self::angles(t);
        Vec3::new(
            dr - p.sin() * dy,
            r.cos() * dp + r.sin() * p.cos() * dy,
            -r.sin() * dp + r.cos() * p.cos() * dy,
        )
    }
    fn increment_body(&self, t0: f64, t1: f64) -> Vec3<f64> {
        const X: [f64; 4] = [
            0.183_434_642_495_649_8,
            0.525_532_409_916_329,
            0.796_666_477_413_626_7,
            0.960_289_856_497_536_3,
        ];
        const W: [f64; 4] = [
            0.362_683_783_378_362,
            0.313_706_645_877_887_3,
            0.222_381_034_453_374_5,
            0.101_228_536_290_376_3,
        ];
        let (m, h) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        let mut s = Vec3::zeros();
        for (x, w) in X.iter().zip(W) {
            s += (self.rate_body(m + h * x) + self.rate_body(m - h * x)) * w;
        }
        s * h
    }
}

fn intervals<M: Motion<f64>>(m: &M, exact: bool) -> Vec<GyroInterval<f64>> {
    let h = 1.0 / RATE_HZ;
    let n = (T_S * RATE_HZ).round() as usize;
    (0..n)
        .map(|k| {
            let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
            if exact {
                m.increment_interval(t0, t1)
            } else {
                m.rate_interval(t0, t1)
            }
        })
        .collect()
}

/// Final error (rad) and ns per gyro sample.
fn run<M: Motion<f64>>(method: Method, m: &M, ivs: &[GyroInterval<f64>]) -> (f64, f64) {
    let mut integ = Integrator::new(method, m.attitude(0.0)).expect("Method::ALL has integrators");
    let n = integ.intervals_per_update();
    let start = Instant::now();
    let mut used = 0;
    for chunk in ivs.chunks_exact(n) {
        if integ.update(chunk).is_err() {
            return (f64::NAN, f64::NAN);
        }
        used += n;
    }
    let ns = start.elapsed().as_nanos() as f64 / used as f64;
    let q = std::hint::black_box(integ.attitude());
    (error_angle(&q, &m.attitude(used as f64 / RATE_HZ)), ns)
}

fn main() {
    let cases: [(&str, Coning<f64>); 3] = [
        (
            "slow α=1°, 1 Hz",
            Coning {
                half_angle_rad: 1f64.to_radians(),
                freq_hz: 1.0,
            },
        ),
        (
            "fast α=5°, 10 Hz",
            Coning {
                half_angle_rad: 5f64.to_radians(),
                freq_hz: 10.0,
            },
        ),
        (
            "high-freq α=0.1°, 50 Hz",
            Coning {
                half_angle_rad: 0.1f64.to_radians(),
                freq_hz: 50.0,
            },
        ),
    ];
    let to_deg_h = |e: f64| e.to_degrees() / (T_S / 3600.0);
    println!(
        "Sampling {RATE_HZ} Hz, {T_S} s. Error after {T_S} s expressed as deg/h (error / T).\n"
    );
    let mut header = String::from("| method |");
    let mut sep = String::from("|---|");
    for (name, _) in &cases {
        header += &format!(" {name}, Δθ | {name}, rates |");
        sep += "---:|---:|";
    }
    header += " tumble, Δθ (deg) | tumble, rates (deg) | ns/sample |";
    sep += "---:|---:|---:|";
    println!("{header}\n{sep}");
    let data: Vec<[Vec<GyroInterval<f64>>; 2]> = cases
        .iter()
        .map(|(_, c)| [intervals(c, true), intervals(c, false)])
        .collect();
    let tumble = [intervals(&Tumble, true), intervals(&Tumble, false)];
    for method in Method::ALL {
        let mut row = format!("| `{method}` |");
        let mut cost = Vec::new();
        for ((_, c), d) in cases.iter().zip(&data) {
            for ivs in d {
                let (e, ns) = run(method, c, ivs);
                cost.push(ns);
                row += &format!(" {:.3e} |", to_deg_h(e));
            }
        }
        for ivs in &tumble {
            let (e, ns) = run(method, &Tumble, ivs);
            cost.push(ns);
            row += &format!(" {:.3e} |", e.to_degrees());
        }
        cost.sort_by(|a, b| a.partial_cmp(b).unwrap());
        row += &format!(" {:.0} |", cost[cost.len() / 2]);
        println!("{row}");
    }
    println!(
        "\nns/sample: median over the 8 runs of 12000 samples each (std::time::Instant, f64)."
    );
}

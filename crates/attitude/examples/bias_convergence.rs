//! Gyro-bias estimation against the truth on synthetic data with a known bias, and the
//! convergence time of the attitude after start, for the robust filter (and Mahony's integral
//! for comparison).
//!
//! `cargo run --release -p attitude --example bias_convergence`
//!
//! Data (200 Hz, seeded white noise σ = 0.005 rad/s gyro, 0.05 m/s² acc, 0.5 µT mag; bias
//! (0.010, −0.008, 0.006) rad/s = (0.57, −0.46, 0.34) °/s):
//! - `rest`: the IMU lies still, tilted (roll 20°, pitch −10°);
//! - `motion`: 30° coning at 0.2 Hz with no rest at all (bias only observable in motion).
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::rotation::{error_angle, up_in_body, EulerZyx};
use attitude::sim::{rng::SplitMix64, Coning, ConstantRate, Motion};
use attitude::Vec3;

const RATE_HZ: f64 = 200.0;
const BIAS: [f64; 3] = [0.010, -0.008, 0.006];

fn samples(motion: &dyn Motion<f64>, duration_s: f64) -> Vec<(f64, ImuSample<f64>)> {
    let mut n = SplitMix64::new(0x1234_5678_9ABC_DEF1);
    let m_nav = Vec3::new(0.0, 20.0, -40.0);
    let dt = 1.0 / RATE_HZ;
    (0..(duration_s * RATE_HZ) as usize)
        .map(|k| {
            let t = k as f64 * dt;
            let q = motion.attitude(t);
            (
                t,
                ImuSample {
                    dt_s: dt,
                    gyr_rad_s: motion.rate_body(t) + Vec3::from(BIAS) + n.normal3(0.005),
                    acc_m_s2: Some(up_in_body(&q) * 9.81 + n.normal3(0.05)),
                    mag: Some(q.inverse_transform_vector(&m_nav) + n.normal3(0.5)),
                },
            )
        })
        .collect()
}

/// First time after which `err(t) < tol` holds until the end.
fn settle(ts: &[f64], err: &[f64], tol: f64) -> Option<f64> {
    let last_bad = err.iter().rposition(|e| *e >= tol);
    match last_bad {
        None => Some(ts[0]),
        Some(i) if i + 1 < ts.len() => Some(ts[i + 1]),
        _ => None,
    }
}

fn report(name: &str, motion: &dyn Motion<f64>, duration_s: f64) {
    let data = samples(motion, duration_s);
    let ts: Vec<f64> = data.iter().map(|d| d.0).collect();
    let truth = Vec3::from(BIAS);
    let deg = 180.0 / std::f64::consts::PI;
    println!("\n{name} ({duration_s} s)\n");
    println!("| filter | bias error at end (°/s) | reported 1σ at end (°/s) | bias within 0.05 °/s after | attitude within 1° after | attitude RMSE after 10 s (°) |");
    println!("|---|---:|---:|---:|---:|---:|");
    // Robust: bias estimate and its uncertainty.
    let mut f = Robust::<f64>::new(RobustParams::default()).expect("defaults are valid");
    let (mut be, mut ae) = (vec![], vec![]);
    let mut sq = (0.0, 0usize);
    for (t, s) in &data {
        f.update(s);
        // The filter's bias b̂ is what it subtracts from the gyro: compare with the true bias.
        be.push((f.bias_rad_s() - truth).norm() * deg);
        let e = error_angle(&f.attitude(), &motion.attitude(*t)) * deg;
        ae.push(e);
        if *t >= 10.0 {
            sq = (sq.0 + e * e, sq.1 + 1);
        }
    }
    let sd = f.bias_std_rad_s() * deg;
    let fmt = |x: Option<f64>| x.map_or("never".to_string(), |v| format!("{v:.2} s"));
    println!(
        "| robust | {:.4} | ({:.4}, {:.4}, {:.4}) | {} | {} | {:.3} |",
        be.last().unwrap_or(&f64::NAN),
        sd.x,
        sd.y,
        sd.z,
        fmt(settle(&ts, &be, 0.05)),
        fmt(settle(&ts, &ae, 1.0)),
        (sq.0 / sq.1.max(1) as f64).sqrt()
    );
    // Mahony: its integral term is a bias estimate too.
    let mut f = Mahony::<f64>::new(MahonyParams::default()).expect("defaults are valid");
    let (mut be, mut ae) = (vec![], vec![]);
    let mut sq = (0.0, 0usize);
    for (t, s) in &data {
        f.update(s);
        be.push((f.gyr_bias_rad_s() - truth).norm() * deg);
        let e = error_angle(&f.attitude(), &motion.attitude(*t)) * deg;
        ae.push(e);
        if *t >= 10.0 {
            sq = (sq.0 + e * e, sq.1 + 1);
        }
    }
    println!(
        "| mahony (Kp 2, Ki 0.1) | {:.4} | — | {} | {} | {:.3} |",
        be.last().unwrap_or(&f64::NAN),
        fmt(settle(&ts, &be, 0.05)),
        fmt(settle(&ts, &ae, 1.0)),
        (sq.0 / sq.1.max(1) as f64).sqrt()
    );
}

fn main() {
    let rest = ConstantRate {
        q0: EulerZyx::new(20f64.to_radians(), -10f64.to_radians(), 0.5).to_quat(),
        w_body_rad_s: Vec3::zeros(),
    };
    report("rest", &rest, 60.0);
    let coning = Coning {
        half_angle_rad: 30f64.to_radians(),
        freq_hz: 0.2,
    };
    report("motion: 30° coning at 0.2 Hz, no rest", &coning, 120.0);
}

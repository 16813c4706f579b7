//! Simulates the default flight and plots the truth against pure gyro integration: one track with
//! the biased gyro as measured (it drifts) and one with the bias removed (noise and vibration only).
//!
//! `cargo run -p attitude-cli --example plot_demo [OUT.png|OUT.svg]`, default
//! `docs/img/flight_demo.png` (relative to the workspace root).
use attitude::rotation::quat_from_rotvec;
use attitude::sim::flight::{simulate_flight, FlightConfig};
use attitude::{Quat, Vec3};
use attitude_cli::plot::{plot_attitude, Track};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/img/flight_demo.png")
        });
    let cfg = FlightConfig::default();
    let samples = simulate_flight(&cfg);
    anyhow::ensure!(!samples.is_empty(), "the flight has no sample");
    let dt = 1.0 / cfg.rate_hz;
    let bias = Vec3::from(cfg.gyro_bias_rad_s);

    let truth = Track {
        name: "truth".into(),
        t_s: samples.iter().map(|s| s.t_s).collect(),
        q_nav_body: samples.iter().map(|s| s.q_nav_body_true).collect(),
    };
    // Integrate the angle increments: q_k = q_{k-1} ⊗ exp(Δθ_k), from the true initial attitude.
    let integrate = |remove_bias: bool| -> Vec<Quat<f64>> {
        let mut q = samples[0].q_nav_body_true;
        let mut out = vec![q];
        for s in &samples[1..] {
            let d = if remove_bias {
                s.dtheta_rad - bias * dt
            } else {
                s.dtheta_rad
            };
            q *= quat_from_rotvec(&d);
            out.push(q);
        }
        out
    };
    let biased = Track {
        name: "gyro integration (biased gyro)".into(),
        t_s: truth.t_s.clone(),
        q_nav_body: integrate(false),
    };
    let unbiased = Track {
        name: "gyro integration (bias removed)".into(),
        t_s: truth.t_s.clone(),
        q_nav_body: integrate(true),
    };
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    plot_attitude(
        Some(&truth),
        &[biased, unbiased],
        &out,
        "Simulated quadcopter flight (200 Hz): truth vs gyro integration",
    )?;
    println!("wrote {}", out.display());
    Ok(())
}

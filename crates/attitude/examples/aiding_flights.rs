//! The aiding stage on the simulated vehicle flights: the robust filter online (9D) without
//! aiding, with GNSS velocity, with airspeed only, and with both, scored against the exact truth.
//!
//! Run with `cargo run --release -p attitude --example aiding_flights` (docs/vehicles.md,
//! "GNSS and airspeed aiding online"). Turns: the rows where the true yaw rate is at least
//! 0.1 rad/s, in segments of 3 s or more; *after*: the largest inclination error 5–15 s after
//! each turn ends; RMSE over the whole flight.

use attitude::filter::aiding::AidingParams;
use attitude::filter::RobustParams;
use attitude::metrics::attitude_errors;
use attitude::sim::flight::online::{run_aided, AidInputs};
use attitude::sim::flight::{Flight, FlightConfig};

struct Score {
    turn_mean: f64,
    turn_max: f64,
    after_max: f64,
    total_rmse: f64,
    incl_rmse: f64,
    incl_max: f64,
}

/// The turn segments `[start, end)` in sample indices.
fn turns(flight: &Flight, t: &[f64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &ti) in t.iter().enumerate() {
        let tr = flight.truth_at(ti);
        let yaw_rate = (tr.q_nav_body * tr.omega_body_rad_s).z;
        match (yaw_rate.abs() >= 0.1, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if ti - t[s] >= 3.0 {
                    out.push((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        if t[t.len() - 1] - t[s] >= 3.0 {
            out.push((s, t.len()));
        }
    }
    out
}

fn score(cfg: &FlightConfig, inputs: AidInputs) -> Score {
    let flight = Flight::new(cfg.clone()).expect("a preset is valid");
    let samples = flight.samples();
    let rows = run_aided(
        &samples,
        RobustParams::<f64>::default(),
        AidingParams::default(),
        inputs,
    )
    .expect("defaults are valid");
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let e: Vec<_> = rows
        .iter()
        .zip(&samples)
        .map(|(r, s)| attitude_errors(&r.q_nav_body, &s.q_nav_body_true))
        .collect();
    let incl: Vec<f64> = e.iter().map(|e| e.inclination_rad.to_degrees()).collect();
    let segs = turns(&flight, &t);
    let mut in_turn = Vec::new();
    let mut after: f64 = 0.0;
    for &(a, b) in &segs {
        in_turn.extend_from_slice(&incl[a..b]);
        let t_end = t[b - 1];
        for (i, &ti) in t.iter().enumerate() {
            if ti >= t_end + 5.0 && ti <= t_end + 15.0 {
                after = after.max(incl[i]);
            }
        }
    }
    let rms = |x: &mut dyn Iterator<Item = f64>| {
        let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
        (s / n.max(1) as f64).sqrt()
    };
    Score {
        turn_mean: in_turn.iter().sum::<f64>() / in_turn.len().max(1) as f64,
        turn_max: in_turn.iter().cloned().fold(0.0, f64::max),
        after_max: after,
        total_rmse: rms(&mut e.iter().map(|e| e.total_rad.to_degrees())),
        incl_rmse: rms(&mut incl.iter().cloned()),
        incl_max: incl.iter().cloned().fold(0.0, f64::max),
    }
}

fn main() {
    let modes: [(&str, AidInputs); 4] = [
        (
            "none",
            AidInputs {
                gnss: false,
                airspeed: false,
                ..Default::default()
            },
        ),
        (
            "GNSS",
            AidInputs {
                airspeed: false,
                ..Default::default()
            },
        ),
        (
            "airspeed",
            AidInputs {
                gnss: false,
                ..Default::default()
            },
        ),
        ("GNSS + airspeed", AidInputs::default()),
    ];
    println!("| flight | aiding | inclination during turns, mean / max ° | inclination 5–15 s after, max ° | inclination max ° | total RMSE ° | inclination RMSE ° |");
    println!("|---|---|---|---|---|---|---|");
    for name in ["fixed-wing-turn", "fixed-wing", "multirotor", "car"] {
        let cfg = FlightConfig::preset(name).expect("a preset");
        for (mode, inputs) in modes {
            if mode != "none" && mode != "GNSS" && cfg.airspeed.is_none() {
                continue; // no airspeed sensor on this vehicle
            }
            let s = score(&cfg, inputs);
            println!(
                "| {name} | {mode} | {:.2} / {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                s.turn_mean, s.turn_max, s.after_max, s.incl_max, s.total_rmse, s.incl_rmse
            );
        }
    }
}

//! `attitude demo`: the README's main job. Simulates a quadcopter flight with realistic sensor
//! errors ([`attitude::sim::flight`]: noise, gyro bias, motor vibration, banked turns, a fast manoeuvre,
//! sustained linear acceleration, a magnetic disturbance), runs every filter (6D and 9D) and every
//! gyro-only attitude-update method on it, prints a table of errors against the exact truth and
//! writes a plot.

use crate::cli::DemoArgs;
use crate::cmd::simulate::write_flight_csv;
use crate::io::log::GnssRow;
use crate::io::pipeline::{
    self, Event, GnssArrivals, ImuEvent, Input, InputEdge, OfflineSpec, RunSpec,
};
use crate::plot::{plot_attitude, Track};
use crate::registry::{self, FilterName, Tuning};
use anyhow::Result;
use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::metrics::EvalMode;
use attitude::sim::flight::{imu_samples, simulate_flight, FlightConfig, FlightSample};
use attitude::{Quat, Vec3};

/// One row of the demo's table.
#[derive(Clone, Debug)]
pub struct DemoRow {
    /// What ran (`mahony 9d`, `gyro-only exp`, ...).
    pub name: String,
    /// Total error RMSE, degrees.
    pub total_rmse_deg: f64,
    /// Inclination (tilt) error RMSE, degrees.
    pub inclination_rmse_deg: f64,
    /// Heading error RMSE, degrees.
    pub heading_rmse_deg: f64,
    /// Largest total error, degrees.
    pub total_max_deg: f64,
    /// Total error at the end, degrees.
    pub total_final_deg: f64,
    /// The attitude track (for the plot).
    pub track: Track,
}

/// Scores one attitude track; `six_d`: the heading is unobservable, so one constant heading
/// offset is removed first, as `attitude eval --mode 6d` does (BROAD's 6D convention).
fn row(name: String, samples: &[FlightSample], q: Vec<Quat<f64>>, six_d: bool) -> DemoRow {
    let truth: Vec<Quat<f64>> = samples.iter().map(|s| s.q_nav_body_true).collect();
    let mode = if six_d {
        EvalMode::SixD
    } else {
        EvalMode::NineD
    };
    let stats = attitude::metrics::evaluate(&q, &truth, mode).stats;
    let total = &stats.total;
    let deg = |x: Option<f64>| x.unwrap_or(f64::NAN).to_degrees();
    DemoRow {
        total_rmse_deg: deg(stats.total.rmse()),
        inclination_rmse_deg: deg(stats.inclination.rmse()),
        heading_rmse_deg: deg(stats.heading.rmse()),
        total_max_deg: deg(total.max()),
        total_final_deg: deg(total.last()),
        track: Track {
            name: name.clone(),
            t_s: samples.iter().map(|s| s.t_s).collect(),
            q_nav_body: q,
        },
        name,
    }
}

/// Gyro-only propagation with one method; `bias`: subtracted from rates and increments.
fn gyro_only(
    samples: &[FlightSample],
    method: Method,
    bias: Option<Vec3<f64>>,
    label: &str,
) -> Result<DemoRow> {
    let b = bias.unwrap_or_else(Vec3::zeros);
    let mut integ = Integrator::<f64>::new(method, samples[0].q_nav_body_true)
        .map_err(|e| anyhow::anyhow!("{method}: {e}"))?;
    let n = integ.intervals_per_update();
    // Scored at the update instants only (every n-th sample for multi-sample methods): a
    // method has no attitude between its updates.
    let mut at = vec![samples[0]];
    let mut q = vec![integ.attitude()];
    let mut k = 0;
    while k + n < samples.len() {
        let ivs: Vec<GyroInterval<f64>> = (k..k + n)
            .map(|i| {
                let (a, c) = (&samples[i], &samples[i + 1]);
                let dt = c.t_s - a.t_s;
                let mut iv = GyroInterval::from_rates(dt, a.gyr_rad_s - b, c.gyr_rad_s - b);
                iv.dtheta_rad = Some(c.dtheta_rad - b * dt);
                iv
            })
            .collect();
        // On an error (Euler-angle singularity) the method holds its attitude.
        let _ = integ.update(&ivs);
        k += n;
        at.push(samples[k]);
        q.push(integ.attitude());
    }
    Ok(row(label.to_string(), &at, q, false))
}

/// Runs every filter and method on the flight and returns the table rows. `cfg_bias` is the
/// simulated gyro bias (rad/s), removed for the method comparison.
pub fn evaluate(samples: &[FlightSample], cfg_bias: [f64; 3]) -> Result<Vec<DemoRow>> {
    let mut rows = vec![];
    // The flight as `attitude run` runs its `--log`: its samples as the pipeline's events (the
    // 6D runs drop the magnetometer at the input edge, as `--no-mag` does), each GNSS velocity
    // after the first IMU row at or after its arrival, carrying its time of validity (as the
    // CSV reader emits it), the runner of `--filter NAME` (online, the GNSS velocity aids every
    // filter; the `no GNSS` rows are `--no-aiding`), and for the offline rows the whole-log
    // smoother of `run --offline` (docs/offline.md; the magnetometer latency measured from the
    // log).
    let events = flight_events(samples);
    let run = |spec: RunSpec| -> Result<Vec<Quat<f64>>> {
        let mut input = Input::from_events(events.clone());
        let (est, _) = pipeline::estimate(&mut input, &InputEdge::default(), &spec)?;
        Ok(est.iter().map(|r| r.q_nav_body).collect())
    };
    let tuning = |nine_d: bool| Tuning {
        no_mag: !nine_d,
        ..Tuning::default()
    };
    let six_nine = |nine_d: bool| if nine_d { "9d" } else { "6d" };
    // The GNSS velocity as `attitude run` takes it by default, and with `--no-aiding`.
    let gnss = |mut spec: RunSpec, aided: bool| {
        if !aided {
            spec.aiding = None;
        }
        spec
    };
    let suffix = |aided: bool| if aided { "" } else { " no GNSS" };
    for name in FilterName::ALL {
        let aidings: &[bool] = if name == FilterName::Robust {
            &[true, false]
        } else {
            &[true]
        };
        for &aided in aidings {
            for nine_d in [true, false] {
                let spec = gnss(
                    RunSpec::online(registry::spec(name, &tuning(nine_d))?),
                    aided,
                );
                let label = format!("{} {}{}", name.as_str(), six_nine(nine_d), suffix(aided));
                rows.push(row(label, samples, run(spec)?, !nine_d));
            }
        }
    }
    for aided in [true, false] {
        for nine_d in [true, false] {
            let spec = RunSpec::offline(
                registry::spec(FilterName::Robust, &tuning(nine_d))?,
                OfflineSpec {
                    measure_mag_delay: true,
                    ..OfflineSpec::default()
                },
            )
            .map_err(|e| anyhow::anyhow!("offline estimation is {e}"))?;
            let label = format!("robust offline {}{}", six_nine(nine_d), suffix(aided));
            rows.push(row(label, samples, run(gnss(spec, aided))?, !nine_d));
        }
    }
    // Gyro-only propagation from the true initial attitude: the attitude-update methods of the
    // tutorial without any correction. Once with the measured (biased) gyro, to show the drift the
    // filters remove; then every method with the true bias subtracted, so the differences
    // between the methods (noise, vibration, coning) are what remains.
    rows.push(gyro_only(
        samples,
        Method::Exp,
        None,
        "gyro-only exp (biased gyro)",
    )?);
    let bias = Vec3::from(cfg_bias);
    for method in Method::ALL {
        let label = format!("gyro-only {method} (bias removed)");
        rows.push(gyro_only(samples, method, Some(bias), &label)?);
    }
    Ok(rows)
}

/// The flight's samples as the pipeline's events, in the CSV reader's order
/// ([`GnssArrivals`]): each GNSS velocity (valid at its own row's time) placed at its arrival,
/// `delay` later, among the IMU rows.
fn flight_events(samples: &[FlightSample]) -> Vec<Event> {
    let mut events = Vec::with_capacity(samples.len() + samples.len() / 10);
    let mut waiting = GnssArrivals::default();
    for (s, sample) in samples.iter().zip(imu_samples(samples, true)) {
        events.extend(waiting.before_row(s.t_s));
        events.push(Event::Imu(ImuEvent { t_s: s.t_s, sample }));
        if let Some(g) = s.gnss {
            waiting.push(GnssRow {
                t_s: g.t_valid_s,
                t_arrival_s: g.t_arrival_s,
                vel_enu_m_s: Some(g.vel_enu_m_s),
                vel_sigma_m_s: Some(g.vel_sigma_m_s),
                pos: None,
            });
        }
        events.extend(waiting.by_row(s.t_s));
    }
    events.extend(std::iter::from_fn(|| waiting.next_left()));
    events
}

/// The table as aligned text.
pub fn table(rows: &[DemoRow]) -> String {
    let mut s = format!(
        "{:<42} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
        "estimator", "total", "tilt", "heading", "max", "final"
    );
    s.push_str(&format!(
        "{:<42} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
        "", "RMSE °", "RMSE °", "RMSE °", "°", "°"
    ));
    for r in rows {
        s.push_str(&format!(
            "{:<42} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3}\n",
            r.name,
            r.total_rmse_deg,
            r.inclination_rmse_deg,
            r.heading_rmse_deg,
            r.total_max_deg,
            r.total_final_deg
        ));
    }
    s
}

/// Runs `attitude demo`.
pub fn run(a: &DemoArgs) -> Result<()> {
    let cfg = FlightConfig {
        seed: a.seed,
        ..FlightConfig::default()
    };
    cfg.validate()?;
    let samples = simulate_flight(&cfg);
    eprintln!(
        "simulated flight: {:.0} s at {:.0} Hz ({} samples), gyro bias {:?} rad/s, \
         noise, vibration, banked turns, a fast manoeuvre, linear acceleration, a magnetic disturbance",
        cfg.duration_s,
        cfg.rate_hz,
        samples.len(),
        cfg.gyro_bias_rad_s
    );
    if let Some(p) = &a.log {
        write_flight_csv(
            &samples,
            p,
            crate::cmd::simulate::GnssCells {
                stamp: crate::cli::GnssStamp::Validity,
                positions: false,
            },
        )?;
        eprintln!("wrote the simulated log to {}", p.display());
    }
    let rows = evaluate(&samples, cfg.gyro_bias_rad_s)?;
    println!(
        "Errors against the exact truth over the whole flight (BROAD's metric; 6d: one constant\n\
         heading offset removed first; gyro-only: started from the true attitude):\n"
    );
    print!("{}", table(&rows));
    if a.csv {
        println!("\nestimator,total_rmse_deg,inclination_rmse_deg,heading_rmse_deg,total_max_deg,total_final_deg");
        for r in &rows {
            println!(
                "{},{},{},{},{},{}",
                r.name,
                r.total_rmse_deg,
                r.inclination_rmse_deg,
                r.heading_rmse_deg,
                r.total_max_deg,
                r.total_final_deg
            );
        }
    }
    let truth = Track {
        name: "truth".into(),
        t_s: samples.iter().map(|s| s.t_s).collect(),
        q_nav_body: samples.iter().map(|s| s.q_nav_body_true).collect(),
    };
    // The 9D filters and the tutorial's gyro-only quaternion update, to keep the plot readable.
    let shown: Vec<Track> = rows
        .iter()
        .filter(|r| r.name.ends_with("9d") || r.name == "gyro-only exp (biased gyro)")
        .map(|r| r.track.clone())
        .collect();
    plot_attitude(
        Some(&truth),
        &shown,
        &a.output,
        "attitude demo: simulated quadcopter flight",
    )?;
    println!("\nwrote the plot to {}", a.output.display());
    Ok(())
}

//! Issue 8's targets against exact truth: every fault scenario of `attitude::sim::faults`,
//! at 100 Hz and 400 Hz, through the default filter (`robust`, 9D), and the single-sample and
//! over-range cases through Mahony and Madgwick.

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter};
use attitude::sim::faults::{evaluate, Scenario};

const RATES_HZ: [f64; 2] = [100.0, 400.0];

fn report(name: &str, sc: &Scenario, rate: f64, w: &attitude::sim::faults::Worst) -> String {
    let mut s = format!("{name} {} @ {rate} Hz:", sc.name());
    for (c, d) in sc.checks().iter().zip(w.deg.iter()) {
        s += &format!(" [{}: {d:.3}° (< {}°)]", c.label, c.limit_deg);
    }
    s
}

fn check_all(
    name: &str,
    make: impl Fn() -> Box<dyn OrientationFilter<f64>>,
    only: impl Fn(&Scenario) -> bool,
) {
    let mut failed = Vec::new();
    for sc in Scenario::all().filter(|s| only(s)) {
        for rate in RATES_HZ {
            let mut f = make();
            let w = evaluate(f.as_mut(), &sc, rate, true);
            let line = report(name, &sc, rate, &w);
            println!("{line}");
            if !w.passed(&sc) {
                failed.push(line);
            }
        }
    }
    assert!(failed.is_empty(), "targets missed:\n{}", failed.join("\n"));
}

#[test]
fn robust_meets_every_target() {
    check_all(
        "robust",
        || Box::new(Robust::<f64>::new(RobustParams::default()).unwrap()),
        |_| true,
    );
}

/// The gyro single-sample and over-range cases (issue 8: "mahony and madgwick must pass the
/// single-sample and over-range cases too").
fn gyro_faults(s: &Scenario) -> bool {
    s.is_few_sample()
}

#[test]
fn mahony_meets_the_few_sample_targets() {
    check_all(
        "mahony",
        || Box::new(Mahony::<f64>::new(MahonyParams::default()).unwrap()),
        gyro_faults,
    );
}

#[test]
fn madgwick_meets_the_few_sample_targets() {
    check_all(
        "madgwick",
        || Box::new(Madgwick::<f64>::new(MadgwickParams::default()).unwrap()),
        gyro_faults,
    );
}

#[test]
#[ignore]
fn scratch_series() {
    use attitude::metrics::attitude_errors;
    let name = std::env::var("SC").unwrap_or("clean".into());
    let sc = Scenario::from_name(&name).unwrap();
    let mut f = Robust::<f64>::new(RobustParams::default()).unwrap();
    let mut tp: Option<f64> = None;
    for (i, r) in sc.rows::<f64>(100.0).enumerate() {
        let dt = tp.map(|t| r.t_s - t).unwrap_or(0.01);
        if r.t_s.is_finite() {
            tp = Some(r.t_s);
        }
        let st = f.update(&attitude::filter::ImuSample {
            dt_s: dt,
            gyr_rad_s: r.gyr_rad_s,
            acc_m_s2: Some(r.acc_m_s2),
            mag: Some(r.mag_ut),
        });
        let e = attitude_errors(&f.attitude(), &r.q_nav_body);
        if i % 50 == 0 || r.faulty {
            println!(
                "{:.2} tot {:.3} inc {:.3} hd {:.3} bias {:?} {st}",
                r.t_true_s,
                e.total_rad.to_degrees(),
                e.inclination_rad.to_degrees(),
                e.heading_rad.to_degrees(),
                (f.bias_rad_s() * 57.3).as_slice()
            );
        }
    }
}

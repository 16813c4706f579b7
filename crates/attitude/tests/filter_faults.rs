//! Issue 8's targets against exact truth: every fault scenario of `attitude::sim::faults`,
//! at 100 Hz and 400 Hz, through the default filter (`robust`, 9D, with and without its
//! accelerometer gate), and the single-sample and over-range cases through Mahony and Madgwick;
//! and the gate against the tilt an unlearned gyro bias builds in motion.

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{
    ImuSample, Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Status,
};
use attitude::sim::faults::Scenario;

#[path = "support/fault_targets.rs"]
mod fault_targets;
use attitude::Vec3;
use fault_targets::{checks, evaluate, Worst};

const RATES_HZ: [f64; 2] = [100.0, 400.0];

fn report(name: &str, sc: &Scenario, rate: f64, w: &Worst) -> String {
    let mut s = format!("{name} {} @ {rate} Hz:", sc.name());
    for (c, d) in checks(sc).iter().zip(w.deg.iter()) {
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

/// The sustained linear-acceleration bursts, which only the accelerometer gate meets.
fn bursts(s: &Scenario) -> bool {
    matches!(s, Scenario::AccBursts | Scenario::AccBurstNormG)
}

/// The default filter (its accelerometer gate on) meets every target, the linear-acceleration
/// bursts included (the gate rewinds the inclination to the start of a disagreement whose
/// velocity change grows beyond a hand's, so nothing of the burst is left 3 s after it;
/// docs/robustness.md).
#[test]
fn robust_meets_every_target() {
    check_all(
        "robust",
        || Box::new(Robust::<f64>::new(RobustParams::default()).unwrap()),
        |_| true,
    );
}

/// With the gate off (VQF's design: the inertial-frame low-pass alone), every target but the
/// bursts, whose velocity change of ~10 m/s the low-pass cannot average out.
#[test]
fn robust_without_the_accelerometer_gate_meets_every_target_but_the_bursts() {
    check_all(
        "robust-gate",
        || {
            let p = RobustParams {
                acc_gate: false,
                ..Default::default()
            };
            Box::new(Robust::<f64>::new(p).unwrap())
        },
        |s| !bursts(s),
    );
}

/// The tutorial's flight-controller loop (`examples/c/flight_loop.c`): 1 kHz, a hovering, wobbling
/// attitude (sums of sines), a gyro bias of (1.15, −0.57, 0.86) °/s that the filter has not
/// learned, white noise and motor vibration. The unlearned bias makes the inclination low-pass
/// lag the drifting frame by a few degrees for tens of seconds, which looks like a one-way push
/// of `g·ε`; the gate's drift envelope must not take it for one. Returns the statuses or'ed
/// over the run and the attitudes.
fn flight_loop(p: RobustParams<f64>) -> (Status, Vec<attitude::Quat<f64>>) {
    let mut f = Robust::<f64>::new(p).unwrap();
    let mut rng: u64 = 0x853c_49e6_748f_ea9b;
    let mut gauss = || {
        let mut s = 0.0;
        for _ in 0..12 {
            rng ^= rng >> 12;
            rng ^= rng << 25;
            rng ^= rng >> 27;
            s += (rng.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / 9_007_199_254_740_992.0;
        }
        s - 6.0
    };
    let bias = [0.020, -0.010, 0.015];
    let (mut all, mut qs) = (Status::empty(), Vec::new());
    let dt = 1e-3;
    for tick in 0..60_000 {
        let t = tick as f64 * dt;
        // Roll and pitch (the yaw enters only through its rate).
        let (r, p_) = (0.30 * (1.1 * t).sin(), 0.20 * (0.7 * t + 0.5).sin());
        let (dr, dp, dy) = (
            0.33 * (1.1 * t).cos(),
            0.14 * (0.7 * t + 0.5).cos(),
            0.15 * (0.3 * t).cos(),
        );
        let (sr, cr, sp, cp) = (r.sin(), r.cos(), p_.sin(), p_.cos());
        let w = [
            dr - dy * sp,
            dp * cr + dy * cp * sr,
            -dp * sr + dy * cp * cr,
        ];
        let up = [-sp, cp * sr, cp * cr];
        let mut gyr = Vec3::zeros();
        let mut acc = Vec3::zeros();
        for k in 0..3 {
            gyr[k] = w[k] + bias[k] + 0.003 * gauss();
            let vibration = 0.3 * (2.0 * std::f64::consts::PI * 180.0 * t + k as f64).sin();
            acc[k] = 9.81 * up[k] + vibration + 0.05 * gauss();
        }
        all |= f.update(&ImuSample {
            dt_s: dt,
            gyr_rad_s: gyr,
            acc_m_s2: Some(acc),
            mag: None,
        });
        qs.push(f.attitude());
    }
    (all, qs)
}

#[test]
fn the_gate_does_not_lock_in_the_tilt_of_an_unlearned_gyro_bias() {
    let (status, with_gate) = flight_loop(RobustParams::default());
    assert!(
        !status.contains(Status::ACC_REJECTED),
        "the gate closed on the drift of an unlearned bias"
    );
    let off = RobustParams {
        acc_gate: false,
        ..Default::default()
    };
    let (_, without) = flight_loop(off);
    assert!(with_gate == without, "the gate changed the estimate");
    // The envelope is what keeps it open: without it (a drift bound of 1e-9 rad/s, no σ share
    // and no scale-factor share; the rates must be > 0) the same run closes the gate (before the envelope, the C example's RMS tilt error
    // went from 1.35° to 4.76° with the gate on).
    let no_envelope = RobustParams {
        acc_gate_drift_rad_s: 1e-9,
        acc_gate_drift_sigmas: 0.0,
        acc_gate_scale_factor: 1e-9,
        ..Default::default()
    };
    let (status, _) = flight_loop(no_envelope);
    assert!(
        status.contains(Status::ACC_REJECTED),
        "the test no longer sees the drift"
    );
}

/// The single-sample and over-range cases (issue 8: "mahony and madgwick must pass the
/// single-sample and over-range cases too"): one bad row of any sensor, the all-NaN row, the
/// 3-row gyro burst. (The 3-row accelerometer flips are in docs/robustness.md: Mahony's
/// correction takes them at 100 Hz.)
fn gyro_faults(s: &Scenario) -> bool {
    matches!(
        s,
        Scenario::Single(..) | Scenario::NanRow | Scenario::GyrOverrangeBurst
    )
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

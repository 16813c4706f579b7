//! The aiding stage (`attitude::filter::aiding`): closed forms of a coordinated turn, and the
//! simulated flights with exact truth (issue 26's reference turn, outages, jumps, the demo's
//! multirotor), through the robust filter online.

use attitude::filter::aiding::{AidStatus, Aiding, AidingParams};
use attitude::filter::{ImuSample, OrientationFilter, Robust, RobustParams};
use attitude::metrics::attitude_errors;
use attitude::rotation::quat_from_rotvec;
use attitude::sim::flight::online::{run_aided, AidInputs, AidedRow};
use attitude::sim::flight::{simulate_flight, FlightConfig, FlightSample, GnssConfig};
use attitude::{Quat, Vec3};

const G: f64 = 9.81;

/// A level coordinated turn at `rate` rad/s and `v` m/s, exactly: heading `ψ(t) = ψ0 + rate·t`,
/// bank `φ = atan(v·rate/g)` (left turn, rate > 0: roll −φ), body rate constant in the body,
/// specific force `(0, 0, √(g² + (v·rate)²))`, velocity `v·(cos ψ, sin ψ, 0)`.
struct Turn {
    v: f64,
    rate: f64,
    psi0: f64,
}

impl Turn {
    fn q(&self, t: f64) -> Quat<f64> {
        let phi = (self.v * self.rate / G).atan();
        Quat::from_axis_angle(&Vec3::z_axis(), self.psi0 + self.rate * t)
            * Quat::from_axis_angle(&Vec3::x_axis(), -phi)
    }
    fn omega_body(&self) -> Vec3<f64> {
        self.q(0.0)
            .inverse_transform_vector(&Vec3::new(0.0, 0.0, self.rate))
    }
    fn f_body(&self) -> Vec3<f64> {
        Vec3::new(0.0, 0.0, (G * G + (self.v * self.rate).powi(2)).sqrt())
    }
    fn vel(&self, t: f64) -> Vec3<f64> {
        let psi = self.psi0 + self.rate * t;
        Vec3::new(self.v * psi.cos(), self.v * psi.sin(), 0.0)
    }
}

/// The closed form: with the true attitude, GNSS at 10 Hz delivered `delay` late, the stage's
/// output is the gravity seen in the body, `C_nav_bodyᵀ·(0, 0, g)`: the centripetal
/// acceleration `ω × v` removed exactly, whatever the delay and the window (only the
/// trapezoidal rule of the history is approximate: O(dt²)).
#[test]
fn coordinated_turn_centripetal_acceleration_is_removed_exactly() {
    let turn = Turn {
        v: 20.0,
        rate: 0.2,
        psi0: 0.7,
    };
    let dt = 0.01;
    for (window_s, delay_s) in [(0.5, 0.1), (0.1, 0.0), (0.3, 0.35), (0.8, 0.2)] {
        let mut stage = Aiding::new(AidingParams {
            window_s,
            ..Default::default()
        })
        .unwrap();
        let mut worst: f64 = 0.0;
        let mut used = 0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            // A fix valid at every 0.1 s, arriving `delay_s` later.
            let k_valid = ((t - delay_s) / 0.1 + 1e-9).floor();
            if k_valid >= 0.0 && ((t - delay_s) / 0.1 - k_valid).abs() < 1e-6 {
                let tv = k_valid * 0.1;
                stage.push_gnss(tv, &turn.vel(tv), 0.1);
            }
            let (f, st) = stage.correct(t, &turn.omega_body(), &turn.f_body(), dt, &turn.q(t));
            if st.contains(AidStatus::GNSS_USED) {
                used += 1;
                let g_body = turn.q(t).inverse_transform_vector(&Vec3::new(0.0, 0.0, G));
                worst = worst.max((f - g_body).norm());
            }
        }
        assert!(
            used > 2850,
            "window {window_s} delay {delay_s}: {used} rows aided"
        );
        // Without the correction the error would be v·rate = 4 m/s².
        assert!(
            worst < 2e-4,
            "window {window_s} delay {delay_s}: {worst} m/s²"
        );
    }
}

/// Airspeed only: `f − ω × (V, 0, 0)` is the gravity in the body, exactly, in a coordinated
/// turn without wind.
#[test]
fn airspeed_centripetal_term_is_exact_in_a_coordinated_turn() {
    let turn = Turn {
        v: 25.0,
        rate: -0.15,
        psi0: 0.0,
    };
    let mut stage = Aiding::<f64>::new(AidingParams::default()).unwrap();
    for k in 0..500 {
        let t = k as f64 * 0.01;
        stage.push_airspeed(t, turn.v);
        let (f, st) = stage.correct(t, &turn.omega_body(), &turn.f_body(), 0.01, &turn.q(t));
        assert!(st.contains(AidStatus::AIRSPEED_USED));
        let g_body = turn.q(t).inverse_transform_vector(&Vec3::new(0.0, 0.0, G));
        assert!((f - g_body).norm() < 1e-12, "{}", (f - g_body).norm());
    }
}

/// Without any aiding input the stage changes nothing: `correct` returns the sample's bits and
/// `update_robust` is the robust filter's own update, bit for bit.
#[test]
fn without_inputs_the_filter_is_bit_identical() {
    let samples = simulate_flight(&FlightConfig::fixed_wing_turn());
    let mut a = Robust::<f64>::new(RobustParams::default()).unwrap();
    let mut b = Robust::<f64>::new(RobustParams::default()).unwrap();
    let mut stage = Aiding::new(AidingParams::default()).unwrap();
    for (k, s) in samples.iter().enumerate().take(4000) {
        let imu = ImuSample {
            dt_s: 0.01,
            gyr_rad_s: s.gyr_rad_s,
            acc_m_s2: Some(s.acc_m_s2),
            mag: Some(s.mag_ut),
        };
        let sa = a.update(&imu);
        let (sb, aid) = stage.update_robust(&mut b, s.t_s, &imu);
        assert_eq!(sa, sb, "row {k}");
        assert_eq!(aid, AidStatus::empty());
        assert_eq!(a.attitude(), b.attitude(), "row {k}");
    }
    let mut fresh = Aiding::new(AidingParams::default()).unwrap();
    let acc = Vec3::new(0.1, -0.2, 9.7);
    let (f, st) = fresh.correct(
        1.0,
        &Vec3::new(0.3, 0.0, 0.1),
        &acc,
        0.01,
        &Quat::identity(),
    );
    assert_eq!((f, st), (acc, AidStatus::empty()));
}

fn incl_deg(rows: &[AidedRow<f64>], samples: &[FlightSample]) -> Vec<f64> {
    rows.iter()
        .zip(samples)
        .map(|(r, s)| {
            attitude_errors(&r.q_nav_body, &s.q_nav_body_true)
                .inclination_rad
                .to_degrees()
        })
        .collect()
}

fn run(samples: &[FlightSample], inputs: AidInputs) -> Vec<AidedRow<f64>> {
    run_aided(
        samples,
        RobustParams::default(),
        AidingParams::default(),
        inputs,
    )
    .unwrap()
}

const GNSS_ONLY: AidInputs = AidInputs {
    gnss: true,
    airspeed: false,
    mag: true,
    assumed_delay_s: None,
};
const NONE: AidInputs = AidInputs {
    gnss: false,
    airspeed: false,
    mag: true,
    assumed_delay_s: None,
};

/// Issue 26's reference turn (20 m/s, 60 s at 0.2 rad/s, 22° bank; 10 Hz GNSS, 0.1 m/s,
/// 0.1 s delay): the online inclination within 1° at every sample of the turn (31–89 s), where
/// the filter without aiding is 15–22° off.
#[test]
fn reference_turn_with_gnss_stays_within_one_degree() {
    let samples = simulate_flight(&FlightConfig::fixed_wing_turn());
    let in_turn = |s: &FlightSample| s.t_s >= 31.0 && s.t_s <= 89.0;
    let aided = incl_deg(&run(&samples, GNSS_ONLY), &samples);
    let plain = incl_deg(&run(&samples, NONE), &samples);
    let max = |e: &[f64]| {
        e.iter()
            .zip(&samples)
            .filter(|(_, s)| in_turn(s))
            .map(|(e, _)| *e)
            .fold(0.0, f64::max)
    };
    let (m_aided, m_plain) = (max(&aided), max(&plain));
    assert!(m_aided <= 1.0, "aided: {m_aided:.3}°");
    assert!(m_plain > 15.0, "without aiding: {m_plain:.3}°");
}

/// A GNSS outage in the middle of the turn (50–65 s): flagged `GNSS_STALE` within a second, the
/// estimate then falls back to the plain filter's; at no sample worse than the filter without
/// GNSS by more than 0.75° (the margin is the GNSS noise in straight, unaccelerated flight,
/// where the plain filter is right: 0.1 m/s fixes over the 1 s window); aided again after the
/// outage, and from 80 s to the end of the turn better than without GNSS (the recovery is slow:
/// the filter's heading is 13° off when GNSS returns, see docs/vehicles.md).
#[test]
fn gnss_outage_is_flagged_and_no_worse_than_without_gnss() {
    let mut cfg = FlightConfig::fixed_wing_turn();
    cfg.gnss = Some(GnssConfig {
        outages_s: vec![[50.0, 65.0]],
        ..GnssConfig::default()
    });
    let samples = simulate_flight(&cfg);
    let rows = run(&samples, GNSS_ONLY);
    let aided = incl_deg(&rows, &samples);
    let plain = incl_deg(&run(&samples, NONE), &samples);
    let worse = (0..samples.len())
        .map(|k| aided[k] - plain[k])
        .fold(f64::MIN, f64::max);
    assert!(worse <= 0.75, "worse by {worse}°");
    for (k, s) in samples.iter().enumerate() {
        if s.t_s > 51.2 && s.t_s < 65.0 {
            assert!(rows[k].aid.contains(AidStatus::GNSS_STALE), "{}", s.t_s);
        }
        if s.t_s >= 80.0 && s.t_s <= 89.0 {
            assert!(rows[k].aid.contains(AidStatus::GNSS_USED), "{}", s.t_s);
            assert!(
                aided[k] < plain[k],
                "{}: {} vs {}",
                s.t_s,
                aided[k],
                plain[k]
            );
        }
    }
}

/// GNSS outliers (a single fix 5 m/s off) and a persistent 2 m/s step: the outliers are rejected
/// (`GNSS_REJECTED`), the step accepted after the restart (`GNSS_RESET`); the inclination stays
/// within 1.5° during the turn.
#[test]
fn gnss_jumps_are_rejected_and_a_persistent_step_is_taken_after_a_restart() {
    let mut samples = simulate_flight(&FlightConfig::fixed_wing_turn());
    for s in samples.iter_mut() {
        if let Some(g) = s.gnss.as_mut() {
            let t = g.t_valid_s;
            if (t - 40.0).abs() < 1e-6 || (t - 45.3).abs() < 1e-6 {
                g.vel_enu_m_s += Vec3::new(5.0, -3.0, 1.0);
            }
            if t >= 60.0 - 1e-6 {
                g.vel_enu_m_s += Vec3::new(2.0, 0.0, 0.0);
            }
        }
    }
    let rows = run(&samples, GNSS_ONLY);
    let flag = |f: AidStatus| rows.iter().filter(|r| r.aid.contains(f)).count();
    assert!(flag(AidStatus::GNSS_REJECTED) >= 2);
    assert!(flag(AidStatus::GNSS_RESET) >= 1);
    let e = incl_deg(&rows, &samples);
    for (k, s) in samples.iter().enumerate() {
        if s.t_s >= 31.0 && s.t_s <= 89.0 {
            assert!(e[k] <= 1.5, "{}: {}", s.t_s, e[k]);
        }
    }
}

/// The demo's multirotor flight (sustained 35–40° tilts, a dash with 2.3 m/s²) with its GNSS:
/// the online inclination RMSE and the 9D total RMSE below 1° (without aiding 2.6° and 3.2°).
#[test]
fn multirotor_with_gnss_inclination_within_one_degree() {
    let samples = simulate_flight(&FlightConfig::multirotor());
    let rms = |e: &[f64]| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let rows = run(&samples, GNSS_ONLY);
    let total: Vec<f64> = rows
        .iter()
        .zip(&samples)
        .map(|(r, s)| {
            attitude_errors(&r.q_nav_body, &s.q_nav_body_true)
                .total_rad
                .to_degrees()
        })
        .collect();
    assert!(rms(&total) <= 1.0, "total {:.3}°", rms(&total));
    let aided = rms(&incl_deg(&rows, &samples));
    let plain = rms(&incl_deg(&run(&samples, NONE), &samples));
    assert!(aided <= 1.0, "aided {aided:.3}°");
    assert!(plain > 2.0, "without aiding {plain:.3}°");
}

/// The stage in f32 (the firmware's type) on the reference turn: within 1° during the turn.
#[test]
fn reference_turn_in_f32() {
    let samples = simulate_flight(&FlightConfig::fixed_wing_turn());
    let rows = run_aided(
        &samples,
        RobustParams::<f32>::default(),
        AidingParams::default(),
        GNSS_ONLY,
    )
    .unwrap();
    for (r, s) in rows.iter().zip(&samples) {
        if s.t_s >= 31.0 && s.t_s <= 89.0 {
            let q = r.q_nav_body;
            let q64 = Quat::new_normalize(nalgebra::Quaternion::new(
                q.w as f64, q.i as f64, q.j as f64, q.k as f64,
            ));
            let e = attitude_errors(&q64, &s.q_nav_body_true)
                .inclination_rad
                .to_degrees();
            assert!(e <= 1.0, "{}: {e}", s.t_s);
        }
    }
}

/// Bad input never panics or leaks NaN: non-finite fixes are flagged, out-of-order fixes too.
#[test]
fn bad_fixes_are_flagged_not_used() {
    let mut stage = Aiding::<f64>::new(AidingParams::default()).unwrap();
    let w = Vec3::new(0.0, 0.0, 0.1);
    let f = Vec3::new(0.0, 0.0, 9.81);
    let q = quat_from_rotvec(&Vec3::new(0.1, 0.0, 0.0));
    stage.push_gnss(f64::NAN, &Vec3::zeros(), 0.1);
    let (out, st) = stage.correct(0.01, &w, &f, 0.01, &q);
    assert!(st.contains(AidStatus::GNSS_INVALID));
    assert_eq!(out, f);
    stage.push_gnss(0.0, &Vec3::new(1.0, f64::INFINITY, 0.0), 0.1);
    let (_, st) = stage.correct(0.02, &w, &f, 0.01, &q);
    assert!(st.contains(AidStatus::GNSS_INVALID));
    for k in 3..200 {
        let t = k as f64 * 0.01;
        if k % 10 == 0 {
            stage.push_gnss(t, &Vec3::new(1.0, 2.0, 0.0), 0.1);
        }
        if k % 10 == 5 {
            // Older than the fix already taken in: out of order.
            stage.push_gnss(t - 0.1, &Vec3::new(1.0, 2.0, 0.0), 0.1);
        }
        let (out, st) = stage.correct(t, &w, &f, 0.01, &q);
        assert!(out.iter().all(|x| x.is_finite()));
        if k % 10 == 5 && k > 10 {
            assert!(st.contains(AidStatus::GNSS_INVALID), "{k}");
        }
    }
    assert!(AidingParams::<f64> {
        window_s: 0.0,
        ..Default::default()
    }
    .validate()
    .is_err());
}

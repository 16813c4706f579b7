//! The simulated vehicle flights are self-consistent (checked against independent quadratures,
//! finite differences and closed-form relations, not against snapshots) and deterministic.

use attitude::geo::Geodetic;
use attitude::rotation::{error_angle, up_in_body, EulerZyx};
use attitude::sim::flight::{
    presets::PRESET_NAMES, simulate_flight, try_simulate_flight, Flight, FlightConfig,
    FlightSample, Profile, Side, Vehicle,
};
use attitude::{Quat, Vec3};
use nalgebra::Quaternion;

/// A preset with every sensor error switched off (GNSS and airspeed noise too).
fn noiseless(mut cfg: FlightConfig) -> FlightConfig {
    cfg.gyro_noise_rad_s = 0.0;
    cfg.gyro_bias_rad_s = [0.0; 3];
    cfg.acc_noise_m_s2 = 0.0;
    cfg.mag_noise_ut = 0.0;
    cfg.vibration.acc_amplitude_m_s2 = 0.0;
    cfg.vibration.gyr_amplitude_rad_s = 0.0;
    if let Some(g) = &mut cfg.gnss {
        g.vel_noise_m_s = 0.0;
        g.pos_noise_m = 0.0;
        g.alt_noise_m = 0.0;
    }
    if let Some(a) = &mut cfg.airspeed {
        a.noise_m_s = 0.0;
    }
    cfg
}

fn presets() -> impl Iterator<Item = (&'static str, FlightConfig)> {
    PRESET_NAMES
        .iter()
        .map(|n| (*n, FlightConfig::preset(n).unwrap()))
}

fn flight(cfg: FlightConfig) -> Flight {
    Flight::new(cfg).unwrap()
}

/// `∫_a^b f dt` by the composite Simpson rule on `n` (even) panels: an independent quadrature.
fn simpson(a: f64, b: f64, n: usize, f: impl Fn(f64) -> Vec3<f64>) -> Vec3<f64> {
    let h = (b - a) / n as f64;
    let mut sum = Vec3::zeros();
    for j in 0..=n {
        let w = match j {
            0 => 1.0,
            j if j == n => 1.0,
            j if j % 2 == 1 => 4.0,
            _ => 2.0,
        };
        sum += f(a + j as f64 * h) * w;
    }
    sum * (h / 3.0)
}

/// `dq/dt = ½ q ⊗ [0, ω]`.
fn qdot(q: &Quaternion<f64>, w: &Vec3<f64>) -> Quaternion<f64> {
    q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5
}

/// RK4 on `q̇ = ½ q ⊗ ω(t)` with 1 ms steps over the whole flight stays on the exact attitude.
#[test]
fn every_vehicles_body_rate_integrates_to_its_attitude() {
    for (name, cfg) in presets() {
        let f = flight(cfg);
        let h = 1e-3;
        let mut q = f.truth_at(0.0).q_nav_body.into_inner();
        let mut worst = 0.0_f64;
        let steps = (f.config().duration_s / h).round() as usize;
        for k in 0..steps {
            let t = k as f64 * h;
            let k1 = qdot(&q, &f.omega_at(t));
            let wm = f.omega_at(t + h / 2.0);
            let k2 = qdot(&(q + k1 * (h / 2.0)), &wm);
            let k3 = qdot(&(q + k2 * (h / 2.0)), &wm);
            let k4 = qdot(&(q + k3 * h), &f.omega_at(t + h));
            q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            q = q.normalize();
            if (k + 1) % 50 == 0 {
                let truth = f.truth_at((k + 1) as f64 * h).q_nav_body;
                worst = worst.max(error_angle(&truth, &Quat::new_unchecked(q)));
            }
        }
        assert!(
            worst < 1e-8,
            "{name}: integrated attitude off by {worst} rad"
        );
    }
}

/// `ω = 2 vec(q* ⊗ q̇)` with `q̇` from central differences of the attitude.
#[test]
fn rate_is_twice_the_vector_part_of_conj_q_times_qdot() {
    for (name, cfg) in presets() {
        let f = flight(cfg);
        let h = 1e-5;
        let n = 400;
        for i in 0..n {
            let t = f.config().duration_s * (i as f64 + 0.37) / n as f64;
            let tr = f.truth_at(t);
            assert_eq!(tr.omega_body_rad_s, f.omega_at(t));
            let qa = f.truth_at(t - h).q_nav_body.into_inner();
            let mut qb = f.truth_at(t + h).q_nav_body.into_inner();
            if qa.dot(&qb) < 0.0 {
                qb = -qb;
            }
            let dq = (qb - qa) / (2.0 * h);
            let w = tr.q_nav_body.into_inner().conjugate() * dq * 2.0;
            let diff = (Vec3::new(w.i, w.j, w.k) - tr.omega_body_rad_s).norm();
            assert!(diff < 1e-6, "{name} t = {t}: ω mismatch {diff}");
        }
    }
}

/// Velocity is the derivative of the position, acceleration that of the velocity (central
/// differences), and the noiseless accelerometer reads `C_nav_bodyᵀ·(a − g_nav)` with `a` the
/// second difference of the position: the trajectory's centripetal and tangential acceleration
/// are in the specific force.
#[test]
fn specific_force_is_the_trajectorys_acceleration_minus_gravity_in_the_body() {
    for (name, cfg) in presets() {
        let f = flight(noiseless(cfg));
        let g = f.config().gravity_m_s2;
        let samples = f.samples();
        let h = 1e-3;
        let mut worst = [0.0_f64; 3];
        for s in samples.iter().step_by(53).filter(|s| s.t_s > h) {
            let t = s.t_s;
            let (pm, p0, pp) = (
                f.truth_at(t - h).pos_nav_m,
                f.truth_at(t).pos_nav_m,
                f.truth_at(t + h).pos_nav_m,
            );
            let tr = f.truth_at(t);
            let v_fd = (pp - pm) / (2.0 * h);
            let a_fd = (pp - p0 * 2.0 + pm) / (h * h);
            let a_fd_v =
                (f.truth_at(t + h).vel_nav_m_s - f.truth_at(t - h).vel_nav_m_s) / (2.0 * h);
            worst[0] = worst[0].max((v_fd - tr.vel_nav_m_s).norm());
            worst[1] = worst[1].max((a_fd_v - tr.acc_nav_m_s2).norm());
            let f_fd = tr
                .q_nav_body
                .inverse_transform_vector(&(a_fd + Vec3::new(0.0, 0.0, g)));
            worst[2] = worst[2].max((s.acc_m_s2 - f_fd).norm());
        }
        assert!(worst[0] < 1e-3, "{name}: velocity vs dp/dt {}", worst[0]);
        assert!(
            worst[1] < 1e-2,
            "{name}: acceleration vs dv/dt {}",
            worst[1]
        );
        assert!(
            worst[2] < 1e-2,
            "{name}: specific force vs d²p/dt² {}",
            worst[2]
        );
    }
}

/// The noiseless sensors are the truth: rate, specific force, field, and `Δθ` against an
/// independent composite Simpson rule with 200 panels; the airspeed is the body-x component of
/// the air-relative velocity.
#[test]
fn noiseless_sensors_match_the_truth() {
    for (name, cfg) in presets() {
        let f = flight(noiseless(cfg));
        let samples = f.samples();
        assert_eq!(samples.len(), f.config().sample_count());
        let dt = 1.0 / f.config().rate_hz;
        let g = f.config().gravity_m_s2;
        let wind = Vec3::from(f.config().wind_enu_m_s);
        for s in samples.iter().step_by(97) {
            let tr = f.truth_at(s.t_s);
            assert!((s.gyr_rad_s - tr.omega_body_rad_s).norm() < 1e-15);
            let fb = tr
                .q_nav_body
                .inverse_transform_vector(&(tr.acc_nav_m_s2 + Vec3::new(0.0, 0.0, g)));
            assert!((s.acc_m_s2 - fb).norm() < 1e-12);
            let m = tr.q_nav_body.inverse_transform_vector(&tr.mag_nav_ut);
            assert!((s.mag_ut - m).norm() < 1e-12);
            let simpson = simpson(s.t_s - dt, s.t_s, 200, |t| f.omega_at(t));
            let err = (s.dtheta_rad - simpson).norm();
            assert!(err < 1e-12, "{name} t = {}: Δθ off by {err}", s.t_s);
            if let Some(a) = s.airspeed_m_s {
                let v_air = tr
                    .q_nav_body
                    .inverse_transform_vector(&(tr.vel_nav_m_s - wind));
                assert!((a - v_air.x).abs() < 1e-12);
            }
        }
    }
}

/// GNSS: one sample at each multiple of `1/rate_hz` (none inside an outage), valid at its row's
/// time, arriving `delay_s` later, the exact velocity when noiseless, a position (WGS-84, back to
/// ENU by the flat-earth conversion) whose central difference is that velocity.
#[test]
fn gnss_velocity_is_the_derivative_of_its_position() {
    for (name, cfg) in presets() {
        let mut cfg = noiseless(cfg);
        cfg.gnss.as_mut().unwrap().outages_s = vec![[19.95, 24.95]];
        let f = flight(cfg.clone());
        let gc = cfg.gnss.as_ref().unwrap();
        let samples = f.samples();
        let fixes: Vec<_> = samples
            .iter()
            .filter_map(|s| s.gnss.map(|g| (s, g)))
            .collect();
        let expected = (cfg.duration_s * gc.rate_hz).floor() as usize + 1 - 50;
        assert_eq!(fixes.len(), expected, "{name}");
        assert!(fixes
            .iter()
            .all(|(_, g)| !(19.95..24.95).contains(&g.t_valid_s)));
        for (s, g) in &fixes {
            assert_eq!(g.t_valid_s, s.t_s);
            assert_eq!(g.t_arrival_s, s.t_s + gc.delay_s);
            let tr = f.truth_at(s.t_s);
            assert!((g.vel_enu_m_s - tr.vel_nav_m_s).norm() < 1e-12);
            let enu = cfg.origin.to_enu_m(&g.pos);
            assert!(
                (enu - tr.pos_nav_m).norm() < 1e-6,
                "{name}: {enu} vs {}",
                tr.pos_nav_m
            );
        }
        // Between consecutive fixes the position moves by the integral of the velocity
        // (composite Simpson, 100 panels, on the exact velocity that the fixes sample).
        let mut worst = 0.0_f64;
        for w in fixes.windows(2) {
            let (a, b) = (&w[0].1, &w[1].1);
            let dp = cfg.origin.to_enu_m(&b.pos) - cfg.origin.to_enu_m(&a.pos);
            let int = simpson(a.t_valid_s, b.t_valid_s, 100, |t| f.truth_at(t).vel_nav_m_s);
            worst = worst.max((dp - int).norm());
        }
        assert!(
            worst < 1e-6,
            "{name}: GNSS Δposition vs ∫ velocity dt: {worst} m"
        );
    }
}

/// The fixed-wing flies coordinated: never a lateral specific force; in the steady part of the
/// reference turn the bank is `atan(Vω/g)`, the pitch zero, the specific force `√(g² + (Vω)²)`
/// along body z and the airspeed exact.
#[test]
fn coordinated_turns_have_no_lateral_specific_force() {
    for cfg in [FlightConfig::fixed_wing(), FlightConfig::fixed_wing_turn()] {
        let f = flight(noiseless(cfg));
        for s in f.samples() {
            assert!(
                s.acc_m_s2.y.abs() < 1e-9,
                "t = {}: f_y = {}",
                s.t_s,
                s.acc_m_s2.y
            );
        }
    }
    let f = flight(noiseless(FlightConfig::fixed_wing_turn()));
    let (v, w, g) = (20.0_f64, 0.2_f64, 9.81_f64);
    let bank = (v * w / g).atan();
    assert!((bank.to_degrees() - 22.18).abs() < 0.01);
    for i in 0..100 {
        let t = 33.0 + 0.5 * i as f64;
        let tr = f.truth_at(t);
        let e = EulerZyx::from_quat(&tr.q_nav_body);
        assert!(
            (e.roll_rad + bank).abs() < 1e-9,
            "t = {t}: roll {}",
            e.roll_rad
        );
        assert!(e.pitch_rad.abs() < 1e-9);
        let fb = tr.specific_force_body_m_s2;
        assert!((fb - Vec3::new(0.0, 0.0, g.hypot(v * w))).norm() < 1e-9);
        assert!((tr.airspeed_m_s - v).abs() < 1e-12);
        // The body rate of a steady turn: ω_nav = w ẑ seen in the body.
        let w_body = tr
            .q_nav_body
            .inverse_transform_vector(&Vec3::new(0.0, 0.0, w));
        assert!((tr.omega_body_rad_s - w_body).norm() < 1e-9);
    }
    // Heading: 58 s at 0.2 rad/s plus two ramps of half their area.
    let psi = |t: f64| EulerZyx::from_quat(&f.truth_at(t).q_nav_body).yaw_rad;
    let turned = (0.2_f64 * 58.0) % std::f64::consts::TAU;
    let d = (psi(100.0) - psi(10.0) - turned).rem_euclid(std::f64::consts::TAU);
    assert!(d.min(std::f64::consts::TAU - d) < 1e-9, "{d}");
}

/// The road heights of the car preset, written again from the documentation: `b(u) = 64u³(1−u)³`.
fn road_height(bumps: &[attitude::sim::flight::Bump], left: bool, s: f64) -> f64 {
    bumps
        .iter()
        .filter(|b| match b.side {
            Side::Both => true,
            Side::Left => left,
            Side::Right => !left,
        })
        .map(|b| {
            let u = (s - b.s_start_m) / b.length_m;
            if u > 0.0 && u < 1.0 {
                b.height_m * 64.0 * (u * (1.0 - u)).powi(3)
            } else {
                0.0
            }
        })
        .sum()
}

/// The car follows the road: its height is the mean of the four wheel contacts, its pitch and
/// roll the slopes between the axles and between the sides; no sideslip; at rest the
/// accelerometer reads `g` up; on flat road the lateral specific force is `v ψ̇` (cornering),
/// the longitudinal one `v̇` (braking).
#[test]
fn the_car_follows_the_road() {
    let cfg = noiseless(FlightConfig::car());
    let Vehicle::Ground(car) = cfg.vehicle.clone() else {
        unreachable!()
    };
    let f = flight(cfg);
    let (l, w) = (car.wheelbase_m, car.track_m);
    let mut pitched = 0.0_f64;
    let mut rolled = 0.0_f64;
    let (mut flat, mut cornering, mut braking) = (0, 0.0_f64, 0.0_f64);
    for k in 0..15_000 {
        let t = k as f64 * 0.01;
        let tr = f.truth_at(t);
        let s = car.speed_m_s.integral(t);
        let h = |left, ds: f64| road_height(&car.bumps, left, s + ds);
        let (fl, rl, fr, rr) = (
            h(true, l / 2.0),
            h(true, -l / 2.0),
            h(false, l / 2.0),
            h(false, -l / 2.0),
        );
        let e = EulerZyx::from_quat(&tr.q_nav_body);
        let pitch = -(((fl + fr) - (rl + rr)) / (2.0 * l)).atan();
        let roll = (((fl + rl) - (fr + rr)) / (2.0 * w)).atan();
        assert!((e.pitch_rad - pitch).abs() < 1e-12, "t = {t}");
        assert!((e.roll_rad - roll).abs() < 1e-12, "t = {t}");
        assert!((tr.pos_nav_m.z - (fl + rl + fr + rr) / 4.0).abs() < 1e-12);
        pitched = pitched.max(pitch.abs());
        rolled = rolled.max(roll.abs());
        // No sideslip: the velocity points along the heading (ZYX yaw).
        let (v, dv, _) = car.speed_m_s.at(t);
        if v > 0.1 {
            let course = tr.vel_nav_m_s.y.atan2(tr.vel_nav_m_s.x);
            let d = (course - e.yaw_rad).rem_euclid(std::f64::consts::TAU);
            assert!(
                d.min(std::f64::consts::TAU - d) < 1e-9,
                "t = {t}: sideslip {d}"
            );
        }
        let (dpsi, _, _) = car.yaw_rate_rad_s.at(t);
        if e.pitch_rad == 0.0 && e.roll_rad == 0.0 && tr.acc_nav_m_s2.z == 0.0 {
            let fb = tr.specific_force_body_m_s2;
            let expected = Vec3::new(dv, v * dpsi, 9.81);
            assert!((fb - expected).norm() < 1e-9, "t = {t}: {fb} vs {expected}");
            flat += 1;
            cornering = cornering.max((v * dpsi).abs());
            braking = braking.min(dv);
        }
    }
    assert!(
        flat > 10_000 && cornering > 3.5 && braking < -8.0,
        "{flat} {cornering} {braking}"
    );
    // The road moved the car: the hill's grade (≈ 4°) and the bumps' roll.
    assert!(
        pitched.to_degrees() > 3.0 && pitched.to_degrees() < 6.0,
        "{pitched}"
    );
    assert!(rolled.to_degrees() > 0.5, "{rolled}");
    // At rest at the start and at the end.
    for t in [1.0, 112.0, 149.0] {
        let tr = f.truth_at(t);
        assert!(tr.vel_nav_m_s.norm() < 1e-12);
        assert!((tr.specific_force_body_m_s2 - up_in_body(&tr.q_nav_body) * 9.81).norm() < 1e-12);
    }
}

#[test]
fn noiseless_multirotor_at_hover_feels_gravity_up() {
    let samples = simulate_flight(&noiseless(FlightConfig::multirotor()));
    // Hover between take-off (ends 9 s) and the first turn (starts 15 s).
    let hover: Vec<_> = samples
        .iter()
        .filter(|s| s.t_s > 9.5 && s.t_s < 14.5)
        .collect();
    assert!(hover.len() > 900);
    for s in hover {
        let expected = up_in_body(&s.q_nav_body_true) * 9.81;
        assert!((s.acc_m_s2 - expected).norm() < 1e-12, "t = {}", s.t_s);
        assert!(s.gyr_rad_s.norm() < 1e-12);
    }
    assert!((samples[0].acc_m_s2 - Vec3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
    assert_eq!(samples.len(), 18001);
}

#[test]
fn the_multirotor_flight_is_realistic() {
    let cfg = FlightConfig::default();
    let f = flight(cfg.clone());
    let samples = f.samples();
    let max_tilt = samples
        .iter()
        .map(|s| {
            let e = EulerZyx::from_quat(&s.q_nav_body_true);
            e.roll_rad.abs().max(e.pitch_rad.abs()).to_degrees()
        })
        .fold(0.0, f64::max);
    assert!(max_tilt > 30.0 && max_tilt < 70.0, "max tilt {max_tilt}°");
    // Sustained linear acceleration (a multirotor's tilt-driven m/s²), zero mean (ends at rest).
    let dt = 1.0 / cfg.rate_hz;
    let mut v = Vec3::zeros();
    let mut max_a = 0.0_f64;
    for s in &samples {
        let a = f.truth_at(s.t_s).acc_nav_m_s2;
        max_a = max_a.max(a.norm());
        v += a * dt;
    }
    assert!(max_a > 2.0, "max acceleration {max_a}");
    assert!(v.norm() < 1e-6, "end velocity {v}");
    assert!(
        f.truth_at(cfg.duration_s).pos_nav_m.z.abs() < 1e-12,
        "lands where it took off"
    );
    let calm = f.truth_at(60.0).mag_nav_ut.norm();
    let disturbed = f.truth_at(69.5).mag_nav_ut.norm();
    assert!((disturbed - calm).abs() > 5.0);
    let bias = Vec3::from(cfg.gyro_bias_rad_s);
    assert!((samples[100].gyr_rad_s - bias).norm() < 0.05);
}

fn imu(s: &FlightSample) -> [Vec3<f64>; 4] {
    [s.gyr_rad_s, s.acc_m_s2, s.mag_ut, s.dtheta_rad]
}

/// Same seed, same flight; another seed, other noise; GNSS and airspeed draw from their own
/// stream, so switching them on or off leaves the IMU samples bit-identical.
#[test]
fn same_seed_same_flight_and_gnss_does_not_touch_the_imu_stream() {
    for (name, cfg) in presets() {
        let cfg = FlightConfig {
            duration_s: 5.0,
            ..cfg
        };
        let a = simulate_flight(&cfg);
        assert_eq!(a, simulate_flight(&cfg), "{name}");
        let other = simulate_flight(&FlightConfig {
            seed: 2,
            ..cfg.clone()
        });
        assert_ne!(a[10].gyr_rad_s, other[10].gyr_rad_s);
        assert_eq!(a[10].q_nav_body_true, other[10].q_nav_body_true);
        let bare = simulate_flight(&FlightConfig {
            gnss: None,
            airspeed: None,
            ..cfg.clone()
        });
        assert!(bare
            .iter()
            .all(|s| s.gnss.is_none() && s.airspeed_m_s.is_none()));
        assert!(a.iter().zip(&bare).all(|(x, y)| imu(x) == imu(y)), "{name}");
        assert!(a.iter().any(|s| s.gnss.is_some()));
    }
}

/// The noisy GNSS has the configured spread (velocity, horizontal and vertical position).
#[test]
fn gnss_noise_has_the_configured_spread() {
    let cfg = FlightConfig::fixed_wing();
    let f = flight(cfg.clone());
    let g = cfg.gnss.clone().unwrap();
    let (mut sv, mut sh, mut su, mut n) = (0.0, 0.0, 0.0, 0.0);
    for s in f.samples() {
        if let Some(x) = s.gnss {
            let tr = f.truth_at(s.t_s);
            sv += (x.vel_enu_m_s - tr.vel_nav_m_s).norm_squared() / 3.0;
            let d = x.pos_enu_m - tr.pos_nav_m;
            sh += (d.x * d.x + d.y * d.y) / 2.0;
            su += d.z * d.z;
            n += 1.0;
            assert_eq!(x.vel_sigma_m_s, g.vel_noise_m_s);
        }
    }
    for (got, want) in [
        ((sv / n).sqrt(), g.vel_noise_m_s),
        ((sh / n).sqrt(), g.pos_noise_m),
        ((su / n).sqrt(), g.alt_noise_m),
    ] {
        assert!((got / want - 1.0).abs() < 0.1, "{got} vs {want}");
    }
}

#[test]
fn invalid_configs_are_errors_not_panics() {
    let d = FlightConfig::default;
    let mut bad = vec![
        FlightConfig {
            rate_hz: 0.0,
            ..d()
        },
        FlightConfig {
            duration_s: f64::NAN,
            ..d()
        },
        FlightConfig {
            acc_noise_m_s2: -1.0,
            ..d()
        },
        FlightConfig {
            duration_s: 1e12,
            ..d()
        },
        FlightConfig {
            dtheta_substeps: 0,
            ..d()
        },
        FlightConfig {
            origin: Geodetic::new(90.0, 0.0, 0.0),
            ..d()
        },
    ];
    let mut c = d();
    c.gnss.as_mut().unwrap().rate_hz = 0.0;
    bad.push(c);
    // A fixed-wing pushed over so hard that its lift would be negative.
    let mut c = FlightConfig::fixed_wing_turn();
    if let Vehicle::FixedWing(p) = &mut c.vehicle {
        p.climb_angle_rad = Profile::constant(0.0).ramp(10.0, 0.5, -0.5);
    }
    bad.push(c);
    let mut c = FlightConfig::fixed_wing_turn();
    if let Vehicle::FixedWing(p) = &mut c.vehicle {
        p.airspeed_m_s = Profile::constant(20.0).ramp(10.0, 5.0, -25.0);
    }
    bad.push(c);
    let mut c = FlightConfig::car();
    if let Vehicle::Ground(g) = &mut c.vehicle {
        g.speed_m_s = g.speed_m_s.clone().ramp(50.0, 2.0, -40.0);
    }
    bad.push(c);
    for cfg in &bad {
        assert!(try_simulate_flight(cfg).is_err(), "{cfg:?}");
        assert!(simulate_flight(cfg).is_empty());
    }
}

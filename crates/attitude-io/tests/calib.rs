//! Calibration fits on simulated sensors with known errors (exact truth): the errors are
//! recovered within the stated tolerances, and poor coverage is refused with a reason.

use attitude::rotation::quat_from_rotvec;
use attitude::{Quat, Vec3};
use attitude_io::calib::{
    calibrate, fit_ellipsoid, rest_segments, CalibInput, Calibration, EllipsoidModel, G_M_S2,
};
use nalgebra::Matrix3;

/// xorshift64* uniform in [0, 1), and a standard normal by Box-Muller (seeded, reproducible).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
    fn vec(&mut self, sigma: f64) -> Vec3<f64> {
        Vec3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
    /// A uniformly random rotation (a normalized 4-D Gaussian).
    fn rotation(&mut self) -> Quat<f64> {
        let q =
            nalgebra::Quaternion::new(self.normal(), self.normal(), self.normal(), self.normal());
        Quat::new_normalize(q)
    }
}

/// Earth field in ENU, µT (48 µT, dip 60°).
fn field_enu() -> Vec3<f64> {
    let (b, dip) = (48.0_f64, 60f64.to_radians());
    Vec3::new(0.0, b * dip.cos(), -b * dip.sin())
}

/// The true soft iron (symmetric, up to 15 % scale and 5 % cross terms) and hard iron.
fn mag_truth() -> (Matrix3<f64>, Vec3<f64>) {
    let s = Matrix3::new(1.15, 0.05, -0.03, 0.05, 0.90, 0.04, -0.03, 0.04, 1.02);
    (s, Vec3::new(30.0, -12.0, 45.0))
}

/// Raw magnetometer samples at the attitudes `qs`: `m_raw = S_true⁻¹·(q⁻¹ B) + o + noise`.
fn raw_mag(qs: &[Quat<f64>], rng: &mut Rng) -> Vec<Vec3<f64>> {
    let (s, o) = mag_truth();
    let si = s.try_inverse().unwrap();
    qs.iter()
        .map(|q| si * (q.inverse() * field_enu()) + o + rng.vec(0.1))
        .collect()
}

#[test]
fn mag_hard_and_soft_iron_recovered_and_field_constant_on_new_orientations() {
    let mut rng = Rng(7);
    let fit_q: Vec<Quat<f64>> = (0..400).map(|_| rng.rotation()).collect();
    let fit = fit_ellipsoid(&raw_mag(&fit_q, &mut rng), EllipsoidModel::Full).unwrap();
    let (s_true, o_true) = mag_truth();
    // Offset within 0.3 µT (noise 0.1 µT per axis, 400 samples).
    assert!(
        (fit.offset - o_true).norm() < 0.3,
        "offset {:?}",
        fit.offset
    );
    // S is recovered up to its scale (the radius convention): S_fit / k = S_true.
    let k = fit.matrix.determinant().cbrt() / s_true.determinant().cbrt();
    assert!(
        (fit.matrix / k - s_true).norm() < 0.01,
        "{}",
        fit.matrix / k
    );
    assert!(fit.residual_rel < 0.01 && fit.coverage > 0.8);
    // Orientations not used in the fit: the calibrated magnitude is constant within 1 %.
    let test_q: Vec<Quat<f64>> = (0..200).map(|_| rng.rotation()).collect();
    let cal = Calibration {
        mag: Some(attitude_io::calib::MagCal {
            offset: fit.offset.into(),
            soft_iron: [0, 1, 2].map(|i| [0, 1, 2].map(|j| fit.matrix[(i, j)])),
        }),
        ..Default::default()
    };
    let norms: Vec<f64> = raw_mag(&test_q, &mut rng)
        .iter()
        .map(|m| cal.mag(m).norm())
        .collect();
    let mean = norms.iter().sum::<f64>() / norms.len() as f64;
    let worst = norms
        .iter()
        .map(|n| (n / mean - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "largest deviation {:.3} %", worst * 100.0);
    // Uncalibrated, the same samples vary by far more than 1 %.
    let raw: Vec<f64> = raw_mag(&test_q, &mut rng)
        .iter()
        .map(|m| m.norm())
        .collect();
    let rm = raw.iter().sum::<f64>() / raw.len() as f64;
    assert!(raw.iter().any(|n| (n / rm - 1.0).abs() > 0.2));
}

#[test]
fn mag_fit_refused_when_only_yawing() {
    let mut rng = Rng(3);
    // Level, heading only: the field directions form one cone, the vertical axis is unknown.
    let qs: Vec<Quat<f64>> = (0..300)
        .map(|_| quat_from_rotvec(&(Vec3::z() * (rng.uniform() * std::f64::consts::TAU))))
        .collect();
    let e = fit_ellipsoid(&raw_mag(&qs, &mut rng), EllipsoidModel::Full).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("coverage") || msg.contains("ellipsoid") || msg.contains("degenerate"),
        "{msg}"
    );
}

#[test]
fn mag_fit_refused_for_a_resting_sensor() {
    let mut rng = Rng(5);
    let q = rng.rotation();
    let qs = vec![q; 300];
    assert!(fit_ellipsoid(&raw_mag(&qs, &mut rng), EllipsoidModel::Full).is_err());
}

/// An IMU log: rest segments at the attitudes `rests` (each `rest_s` long) joined by 1 s
/// rotations at 1 rad/s, 200 Hz; gyro `ω + b_g + noise`, accelerometer `A⁻¹·f + b_a + noise`.
struct Sim {
    t: Vec<f64>,
    g: Vec<Vec3<f64>>,
    a: Vec<Vec3<f64>>,
}

fn simulate(
    rests: &[Quat<f64>],
    rest_s: f64,
    b_g: Vec3<f64>,
    a_true: Matrix3<f64>,
    b_a: Vec3<f64>,
    rng: &mut Rng,
) -> Sim {
    let dt = 0.005;
    let ai = a_true.try_inverse().unwrap();
    let mut s = Sim {
        t: vec![],
        g: vec![],
        a: vec![],
    };
    let mut t = 0.0;
    for q in rests {
        for k in 0..((rest_s + 1.0) / dt) as usize {
            let moving = k as f64 * dt >= rest_s;
            let w = if moving {
                Vec3::new(0.6, -0.5, 0.62)
            } else {
                Vec3::zeros()
            };
            let f = q.inverse() * Vec3::new(0.0, 0.0, G_M_S2);
            s.t.push(t);
            s.g.push(w + b_g + rng.vec(0.003));
            s.a.push(
                ai * f + b_a + rng.vec(0.02) + if moving { rng.vec(0.5) } else { Vec3::zeros() },
            );
            t += dt;
        }
    }
    s
}

#[test]
fn gyro_bias_from_rest_and_acc_from_twelve_orientations() {
    let mut rng = Rng(11);
    let b_g = Vec3::new(0.01, -0.02, 0.005);
    let a_true = Matrix3::new(1.02, 0.01, -0.005, 0.01, 0.98, 0.008, -0.005, 0.008, 1.01);
    let b_a = Vec3::new(0.1, -0.2, 0.15);
    let rests: Vec<Quat<f64>> = (0..12).map(|_| rng.rotation()).collect();
    let s = simulate(&rests, 3.0, b_g, a_true, b_a, &mut rng);
    let segs = rest_segments(&s.t, &s.g, &s.a);
    assert_eq!(segs.len(), 12, "one rest segment per orientation");
    let (cal, rep) = calibrate(&CalibInput {
        t_s: &s.t,
        gyr_rad_s: &s.g,
        acc_m_s2: &s.a,
        mag_ut: &[],
    });
    // Gyro: 12 × ~2.5 s × 200 Hz samples of σ 3 mrad/s: the mean is within 0.2 mrad/s.
    let g = cal.gyr.clone().unwrap();
    assert!(
        (Vec3::from(g.bias) - b_g).norm() < 2e-4,
        "{:?} {:?}",
        g.bias,
        rep.gyr
    );
    // Accelerometer: bias within 0.01 m/s², matrix within 0.002, so |a_cal| = g within 0.2 %
    // at 50 new orientations.
    let a = cal.acc.clone().unwrap();
    assert!(
        (Vec3::from(a.bias) - b_a).norm() < 0.01,
        "{:?} {:?}",
        a.bias,
        rep.acc
    );
    let m = Matrix3::from_fn(|i, j| a.matrix[i][j]);
    assert!((m - a_true).norm() < 2e-3, "{m}");
    for q in (0..50).map(|_| rng.rotation()) {
        let f = q.inverse() * Vec3::new(0.0, 0.0, G_M_S2);
        let raw = a_true.try_inverse().unwrap() * f + b_a;
        let e = (cal.acc(&raw).norm() / G_M_S2 - 1.0).abs();
        assert!(e < 2e-3, "|a_cal|/g − 1 = {e}");
    }
    assert!(cal.mag.is_none() && rep.mag[0].contains("no magnetometer"));
}

#[test]
fn acc_six_position_diagonal_model() {
    let mut rng = Rng(13);
    let a_true = Matrix3::from_diagonal(&Vec3::new(1.03, 0.97, 1.01));
    let b_a = Vec3::new(-0.15, 0.12, 0.2);
    // Each axis up and down.
    let half = std::f64::consts::FRAC_PI_2;
    let rests = [
        Quat::identity(),
        quat_from_rotvec(&(Vec3::x() * 2.0 * half)),
        quat_from_rotvec(&(Vec3::x() * half)),
        quat_from_rotvec(&(Vec3::x() * -half)),
        quat_from_rotvec(&(Vec3::y() * half)),
        quat_from_rotvec(&(Vec3::y() * -half)),
    ];
    let s = simulate(&rests, 3.0, Vec3::zeros(), a_true, b_a, &mut rng);
    let (cal, rep) = calibrate(&CalibInput {
        t_s: &s.t,
        gyr_rad_s: &s.g,
        acc_m_s2: &s.a,
        mag_ut: &[],
    });
    let a = cal.acc.unwrap_or_else(|| panic!("{:?}", rep.acc));
    assert!(rep.acc[0].contains("AxisAligned"));
    assert!((Vec3::from(a.bias) - b_a).norm() < 0.01, "{:?}", a.bias);
    for i in 0..3 {
        assert!(
            (a.matrix[i][i] - a_true[(i, i)]).abs() < 2e-3,
            "{:?}",
            a.matrix
        );
    }
}

#[test]
fn fewer_than_six_orientations_leave_acc_out_with_the_reason() {
    let mut rng = Rng(17);
    let rests = [Quat::identity(), rng.rotation()];
    let s = simulate(
        &rests,
        2.0,
        Vec3::zeros(),
        Matrix3::identity(),
        Vec3::zeros(),
        &mut rng,
    );
    let (cal, rep) = calibrate(&CalibInput {
        t_s: &s.t,
        gyr_rad_s: &s.g,
        acc_m_s2: &s.a,
        mag_ut: &[],
    });
    assert!(cal.acc.is_none());
    assert!(
        rep.acc[0].contains("2 distinct rest orientations"),
        "{:?}",
        rep.acc
    );
}

#[test]
fn calibration_file_round_trips_through_toml() {
    let cal = Calibration {
        gyr: Some(attitude_io::calib::GyrCal {
            bias: [1e-3, -2e-3, 3.5e-4],
        }),
        mag: Some(attitude_io::calib::MagCal {
            offset: [30.0, -12.5, 45.25],
            soft_iron: [[1.1, 0.05, 0.0], [0.05, 0.9, 0.01], [0.0, 0.01, 1.0]],
        }),
        acc: None,
    };
    let dir = std::env::temp_dir().join(format!("attitude-calib-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("c.toml");
    let text = cal.to_toml(&Default::default());
    for key in [
        "[gyr]",
        "bias = ",
        "[mag]",
        "offset = ",
        "soft_iron = ",
        "rad/s",
        "µT",
    ] {
        assert!(text.contains(key), "{key} missing in\n{text}");
    }
    std::fs::write(&p, &text).unwrap();
    assert_eq!(Calibration::load(&p).unwrap(), cal);
    std::fs::write(&p, "[gyr]\nbias = [1, 2]\n").unwrap();
    assert!(
        Calibration::load(&p).is_err(),
        "a bias with two values is an error"
    );
    std::fs::write(&p, "# nothing\n").unwrap();
    assert!(Calibration::load(&p).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

//! The whole-log smoother (`filter::smoother`) and the reported uncertainty of `Robust`, against
//! closed-form truth: a coning motion with a known gyro bias, and a translation whose linear
//! acceleration is known exactly.
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::smoother::{smooth, SmoothedEstimate, SmootherParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::sim::{Coning, Motion};
use attitude::{Quat, Vec3};

/// Seeded uniform values in [−0.5, 0.5), from the project's generator.
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut rng = attitude::sim::rng::SplitMix64::new(seed);
    move || 0.5 * rng.uniform_pm1()
}
const DT: f64 = 0.005;

/// Inclination and heading of the global error `e = q_est ⊗ q_true⁻¹` (BROAD's definitions), rad.
fn incl_head(est: &Quat<f64>, truth: &Quat<f64>) -> (f64, f64) {
    let e = est * truth.inverse();
    let incl = 2.0 * (e.w * e.w + e.k * e.k).sqrt().clamp(0.0, 1.0).acos();
    let head = 2.0 * (e.k / e.w).atan().abs();
    (incl, head)
}

/// 5 s rest, then coning; the body also moves along x with `v(t) = −A·ω·sin(ω t)`, `ω = 2π·0.7 Hz`
/// (linear acceleration `−A·ω²·cos(ω t)`, which a gravity-only accelerometer model would read as tilt).
/// Seeded noise; gyro bias `bias`.
fn log(
    n: usize,
    bias: Vec3<f64>,
    nine_d: bool,
    amp_m: f64,
) -> (Vec<ImuSample<f64>>, Vec<Quat<f64>>) {
    let m = Coning {
        half_angle_rad: 15f64.to_radians(),
        freq_hz: 0.3,
    };
    let mut rnd = uniform(0x2545_F491_4F6C_DD1D);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let (mut s, mut truth) = (vec![], vec![]);
    for k in 0..n {
        let t = k as f64 * DT;
        let tm = (t - 5.0).max(0.0);
        let (q, w) = if t < 5.0 {
            (m.attitude(0.0), Vec3::zeros())
        } else {
            (m.attitude(tm), m.rate_body(tm))
        };
        let om = 2.0 * std::f64::consts::PI * 0.7;
        let a_nav =
            Vec3::new(-amp_m * om * om * (om * tm).cos(), 0.0, 0.0) * (t >= 5.0) as u8 as f64;
        let f_body = q.inverse_transform_vector(&(a_nav + Vec3::new(0.0, 0.0, 9.81)));
        let noise = |r: &mut dyn FnMut() -> f64, sd: f64| Vec3::new(r(), r(), r()) * sd;
        s.push(ImuSample {
            dt_s: DT,
            gyr_rad_s: w + bias + noise(&mut rnd, 0.004),
            acc_m_s2: Some(f_body + noise(&mut rnd, 0.04)),
            mag: nine_d.then(|| q.inverse_transform_vector(&mag_nav) + noise(&mut rnd, 0.2)),
        });
        truth.push(q);
    }
    (s, truth)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// RMS inclination and heading error (degrees) from sample 1000 on (after the first 5 s).
fn rms_after_1000_deg(e: &SmoothedEstimate, truth: &[Quat<f64>]) -> (f64, f64) {
    let (i, h): (Vec<f64>, Vec<f64>) = e.attitude[1_000..]
        .iter()
        .zip(&truth[1_000..])
        .map(|(a, b)| incl_head(a, b))
        .unzip();
    (rms(&i).to_degrees(), rms(&h).to_degrees())
}

#[test]
fn smoother_tracks_coning_with_linear_acceleration_and_learns_the_bias() {
    let bias = Vec3::new(0.3, -0.2, 0.1).map(f64::to_radians);
    let (s, truth) = log(10_000, bias, true, 0.3);
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    assert_eq!(e.attitude.len(), s.len());
    assert_eq!(e.sigma_tilt_rad.len(), s.len());
    let (incl, head): (Vec<f64>, Vec<f64>) = e
        .attitude
        .iter()
        .zip(&truth)
        .map(|(a, b)| incl_head(a, b))
        .unzip();
    let (ri, rh) = (rms(&incl).to_degrees(), rms(&head).to_degrees());
    // The online filter on the same log, for comparison (same inputs, same metric).
    let mut f = Robust::new(RobustParams::default()).unwrap();
    let on: Vec<f64> = s
        .iter()
        .zip(&truth)
        .map(|(x, q)| {
            f.update(x);
            incl_head(&f.attitude(), q).0
        })
        .collect();
    let ro = rms(&on).to_degrees();
    assert!(
        ri < 0.5 && rh < 1.0,
        "smoother inclination {ri:.3}°, heading {rh:.3}°"
    );
    assert!(ri < ro, "smoother {ri:.3}° not better than online {ro:.3}°");
    // Bias: within 0.05 °/s of the truth over the last half.
    let b_err = (e.bias_rad_s[s.len() / 2] - bias).norm().to_degrees();
    assert!(b_err < 0.05, "bias error {b_err:.4} °/s");
    // The velocity estimate follows the true sinusoid (amplitude 0.3·2π·0.7 = 1.3 m/s).
    let om = 2.0 * std::f64::consts::PI * 0.7;
    let verr: Vec<f64> = (2_000..s.len())
        .map(|k| {
            let tm = (k as f64 * DT - 5.0).max(0.0);
            (e.vel_m_s[k].x - (-0.3 * om * (om * tm).sin())).abs()
        })
        .collect();
    assert!(rms(&verr) < 0.3, "velocity RMS error {:.3} m/s", rms(&verr));
    assert!(e.vel_m_s.iter().all(|v| v.iter().all(|c| c.is_finite())));
}

#[test]
fn reported_sigma_covers_the_error_and_6d_heading_sigma_grows() {
    let bias = Vec3::new(0.2, 0.1, -0.3).map(f64::to_radians);
    let (s, truth) = log(10_000, bias, true, 0.2);
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    let inside = e
        .attitude
        .iter()
        .zip(&truth)
        .zip(&e.sigma_tilt_rad)
        .filter(|((a, b), sg)| incl_head(a, b).0 <= 2.0 * **sg)
        .count() as f64
        / s.len() as f64;
    assert!(inside > 0.9, "only {inside:.3} of the samples within 2σ");
    assert!(e.sigma_tilt_rad.iter().all(|x| x.is_finite() && *x > 0.0));

    // 6D: the online filter's and the smoother's heading σ grow with time.
    let (s6, _) = log(10_000, bias, false, 0.2);
    let mut f = Robust::new(RobustParams::default()).unwrap();
    let mut sig = vec![];
    for x in &s6 {
        f.update(x);
        sig.push(f.sigma_tilt_heading_rad().1);
    }
    // (It grows by √(uᵀP_b u)·t: how fast depends on the bias prior, 2 °/s by default, which the
    // filter has partly used up by sample 2000; a 1.5× growth held with the earlier 0.5 °/s.)
    assert!(
        sig[9_500] > sig[5_000] && sig[5_000] > sig[2_000],
        "online 6D heading σ {} → {} → {}",
        sig[2_000],
        sig[5_000],
        sig[9_500]
    );
    let e6 = smooth(&SmootherParams::default(), RobustParams::default(), &s6).unwrap();
    let h = &e6.sigma_heading_rad;
    assert!(
        h[9_500] > h[2_000],
        "smoothed 6D heading σ {} → {}",
        h[2_000],
        h[9_500]
    );
}

#[test]
fn invalid_samples_are_carried_and_never_nan() {
    let (mut s, _) = log(4_000, Vec3::zeros(), true, 0.0);
    for k in (100..4_000).step_by(97) {
        s[k].gyr_rad_s = Vec3::repeat(f64::NAN);
    }
    for k in (150..4_000).step_by(89) {
        s[k].acc_m_s2 = Some(Vec3::new(f64::INFINITY, 0.0, 0.0));
        s[k].mag = Some(Vec3::repeat(f64::NAN));
    }
    s[500].dt_s = f64::NAN;
    s[501].dt_s = -1.0;
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    assert_eq!(e.attitude.len(), s.len());
    assert!(e
        .attitude
        .iter()
        .all(|q| [q.w, q.i, q.j, q.k].iter().all(|c| c.is_finite())));
    assert!(e
        .sigma_tilt_rad
        .iter()
        .chain(&e.sigma_heading_rad)
        .all(|x| x.is_finite()));
    let p = SmootherParams::default();
    let empty = smooth(&p, RobustParams::default(), &[]).unwrap();
    assert!(empty.attitude.is_empty());
    // Nothing measured: the constants keep their prior.
    let prior_k = (p.gyr_scale_error_sigma.powi(2) + p.gyr_scale_axis_sigma.powi(2)).sqrt();
    assert_eq!(empty.gyr_scale_error, Vec3::zeros());
    assert!((empty.gyr_scale_error_sigma - Vec3::repeat(prior_k)).amax() < 1e-15);
    assert_eq!(
        (empty.acc_delay_s, empty.acc_delay_sigma_s),
        (p.acc_delay_s, p.acc_delay_sigma_s)
    );
}

/// `n` samples at `DT` of the closed-form attitude `att`, with seeded noise and a gyro bias: the
/// gyro reads the mean body rate over the sample interval `(t − dt, t]` (the increment it
/// integrates, the numerical derivative of `att`) divided per body axis by `1 + k_true` (a
/// scale-factor error per axis); the accelerometer the specific force of time `t − d_true` (a latency; gravity only);
/// the magnetometer, when `mag`, a field of 20 north and 40 down.
fn closed_form_log(
    att: impl Fn(f64) -> Quat<f64>,
    n: usize,
    seed: u64,
    k_true: Vec3<f64>,
    d_true: f64,
    mag: bool,
) -> (Vec<ImuSample<f64>>, Vec<Quat<f64>>) {
    use attitude::rotation::rotvec_from_quat;
    let mut rnd = uniform(seed);
    let bias = Vec3::new(0.2, -0.1, 0.3).map(f64::to_radians);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let (mut s, mut truth) = (vec![], vec![]);
    for k in 0..n {
        let t = k as f64 * DT;
        let q = att(t);
        let w = rotvec_from_quat(&(att(t - DT).inverse() * q)) / DT;
        let noise = |r: &mut dyn FnMut() -> f64, sd: f64| Vec3::new(r(), r(), r()) * sd;
        let f = att(t - d_true).inverse_transform_vector(&Vec3::new(0.0, 0.0, 9.81));
        s.push(ImuSample {
            dt_s: DT,
            gyr_rad_s: w.component_div(&k_true.add_scalar(1.0)) + bias + noise(&mut rnd, 0.004),
            acc_m_s2: Some(f + noise(&mut rnd, 0.04)),
            mag: mag.then(|| q.inverse_transform_vector(&mag_nav) + noise(&mut rnd, 0.2)),
        });
        truth.push(q);
    }
    (s, truth)
}

/// 5 s rest, then a turn about the vertical at 90 °/s with a ±20° tilt wobble at 0.25 Hz (60 s
/// in all), 9D, the gyro with a scale-factor error `k_true` per body axis ([`closed_form_log`]).
fn turning_log(k_true: Vec3<f64>) -> (Vec<ImuSample<f64>>, Vec<Quat<f64>>) {
    use attitude::rotation::quat_from_rotvec;
    let att = |t: f64| {
        let tm = (t - 5.0).max(0.0);
        let yaw = 90f64.to_radians() * tm;
        let tilt = 20f64.to_radians() * (2.0 * std::f64::consts::PI * 0.25 * tm).sin();
        quat_from_rotvec(&Vec3::new(0.0, 0.0, yaw)) * quat_from_rotvec(&Vec3::new(tilt, 0.0, 0.0))
    };
    closed_form_log(att, 12_000, 0x9E37_79B9_7F4A_7C15, k_true, 0.0, true)
}

#[test]
fn smoother_estimates_the_gyro_scale_factor_and_removes_its_heading_drift() {
    let heading_rms = |e: &SmoothedEstimate, truth: &[Quat<f64>]| rms_after_1000_deg(e, truth).1;
    let k_true = Vec3::new(-0.004, 0.0, 0.005);
    let (s, truth) = turning_log(k_true);
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    let (k, sk) = (e.gyr_scale_error, e.gyr_scale_error_sigma);
    eprintln!("scale-factor error per axis {k:.5} ± {sk:.5}, true {k_true:.5}");
    // The one-way turn about z informs k_z; the wobble about x (±20°) and y (none) hardly
    // inform theirs.
    for i in 0..3 {
        assert!(
            (k[i] - k_true[i]).abs() < 3.0 * sk[i],
            "axis {i}: scale-factor error {:.5} ± {:.5}, true {:.5}",
            k[i],
            sk[i],
            k_true[i]
        );
    }
    assert!(sk.z < 0.002, "σ {sk:.5}");
    let off = SmootherParams {
        gyr_scale_error_sigma: 0.0,
        gyr_scale_axis_sigma: 0.0,
        ..SmootherParams::default()
    };
    let e0 = smooth(&off, RobustParams::default(), &s).unwrap();
    assert_eq!(e0.gyr_scale_error, Vec3::zeros());
    let (h, h0) = (heading_rms(&e, &truth), heading_rms(&e0, &truth));
    assert!(
        h < 0.5 * h0,
        "heading RMS {h:.3}° with the scale-factor estimate, {h0:.3}° without"
    );
    // Without a scale-factor error the estimate stays at zero within its σ.
    let (s, _) = turning_log(Vec3::zeros());
    let e = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    let (k, sk) = (e.gyr_scale_error, e.gyr_scale_error_sigma);
    assert!(
        (0..3).all(|i| k[i].abs() < 3.0 * sk[i]),
        "scale-factor error {k:.5} ± {sk:.5}, true 0"
    );
}

/// The prior of the per-axis scale factor, `σ_k²·𝟙𝟙ᵀ + σ_axis²·I`: with `σ_axis = 0` it is one
/// common factor (rank one, so every update moves the three axes alike), the model before the
/// per-axis state; with both parts the axis that turns most is estimated on its own.
#[test]
fn the_scale_factor_prior_without_a_per_axis_part_is_one_common_factor() {
    let k_true = Vec3::new(0.0, 0.0, 0.005);
    let (s, _) = turning_log(k_true);
    let common = SmootherParams {
        gyr_scale_axis_sigma: 0.0,
        ..SmootherParams::default()
    };
    let e = smooth(&common, RobustParams::default(), &s).unwrap();
    let k = e.gyr_scale_error;
    assert!(
        (k.x - k.z).abs() < 1e-12 && (k.y - k.z).abs() < 1e-12,
        "one common factor: {k:.6}"
    );
    // The turn about z sees the common factor; the other axes carry it along although they
    // have none, so the per-axis prior is closer to the truth on them.
    let e2 = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    let k2 = e2.gyr_scale_error;
    assert!(
        (k.z - 0.005).abs() < 3.0 * e.gyr_scale_error_sigma.z,
        "{k:.5}"
    );
    assert!(
        (k2.z - 0.005).abs() < 3.0 * e2.gyr_scale_error_sigma.z,
        "{k2:.5}"
    );
    assert!(
        k2.x.abs() < k.x.abs() && k2.y.abs() < k.y.abs(),
        "per axis {k2:.5} against common {k:.5}, true {k_true:.5}"
    );
}

/// 5 s rest, then a roll at 2 rad/s about the body's x axis while that axis turns at 10 °/s
/// about the vertical (40 s in all), 6D, the accelerometer lagging the gyro by `d_true`
/// ([`closed_form_log`]). The latency turns gravity by `ω·d` about the rotation axis, a
/// horizontal acceleration `ω g d` (0.16 m/s² for 8 ms) that turns with the axis: the velocity
/// bound sees it, while a constant inclination error would not turn.
fn tilting_log(d_true: f64) -> (Vec<ImuSample<f64>>, Vec<Quat<f64>>) {
    use attitude::rotation::quat_from_rotvec;
    let att = |t: f64| {
        let tm = (t - 5.0).max(0.0);
        let yaw = 10f64.to_radians() * tm;
        let tilt = 2.0 * tm;
        quat_from_rotvec(&Vec3::new(0.0, 0.0, yaw)) * quat_from_rotvec(&Vec3::new(tilt, 0.0, 0.0))
    };
    closed_form_log(
        att,
        8_000,
        0xD1B5_4A32_D192_ED03,
        Vec3::zeros(),
        d_true,
        false,
    )
}

#[test]
fn smoother_estimates_the_accelerometer_latency_and_removes_its_tilt_error() {
    let incl_rms = |e: &SmoothedEstimate, truth: &[Quat<f64>]| rms_after_1000_deg(e, truth).0;
    let prior = SmootherParams {
        acc_delay_sigma_s: 0.01,
        ..SmootherParams::default()
    };
    let (s, truth) = tilting_log(0.008);
    let e = smooth(&prior, RobustParams::default(), &s).unwrap();
    let (d, sd) = (e.acc_delay_s, e.acc_delay_sigma_s);
    assert!(
        (d - 0.008).abs() < 3.0 * sd && sd < 0.003,
        "accelerometer latency {:.2} ± {:.2} ms, true 8 ms",
        d * 1e3,
        sd * 1e3
    );
    let off = SmootherParams {
        acc_delay_sigma_s: 0.0,
        ..SmootherParams::default()
    };
    let e0 = smooth(&off, RobustParams::default(), &s).unwrap();
    assert_eq!(e0.acc_delay_s, 0.0);
    let (i, i0) = (incl_rms(&e, &truth), incl_rms(&e0, &truth));
    assert!(
        i < 0.5 * i0,
        "inclination RMS {i:.3}° with the latency estimate, {i0:.3}° without"
    );
    // Without a latency the estimate stays at zero within its σ.
    let (s, _) = tilting_log(0.0);
    let e = smooth(&prior, RobustParams::default(), &s).unwrap();
    let (d, sd) = (e.acc_delay_s, e.acc_delay_sigma_s);
    assert!(
        d.abs() < 3.0 * sd,
        "accelerometer latency {:.2} ± {:.2} ms, true 0",
        d * 1e3,
        sd * 1e3
    );
}

/// Mean of `x` over the samples from 1000 on.
fn mean_after_1000(x: &[f64]) -> f64 {
    x[1_000..].iter().sum::<f64>() / (x.len() - 1_000) as f64
}

#[test]
fn covariance_steps_of_several_samples_lose_no_accuracy_against_the_truth() {
    // The coning log with linear acceleration at 200 Hz: the default combines `m` samples per
    // covariance step (six of 5 ms in 33 ms); `cov_step_s = 0` runs a step per sample. Both
    // against the truth.
    let bias = Vec3::new(0.3, -0.2, 0.1).map(f64::to_radians);
    let m = (SmootherParams::default().cov_step_s / DT * (1.0 + 1e-6)).floor() as usize;
    assert!(m > 1, "the default combines samples at 200 Hz");
    for nine_d in [true, false] {
        let (s, truth) = log(10_000, bias, nine_d, 0.3);
        let per_sample = SmootherParams {
            cov_step_s: 0.0,
            ..SmootherParams::default()
        };
        let e1 = smooth(&per_sample, RobustParams::default(), &s).unwrap();
        let e4 = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
        assert_eq!(e4.attitude.len(), s.len());
        let (i1, h1) = rms_after_1000_deg(&e1, &truth);
        let (i4, h4) = rms_after_1000_deg(&e4, &truth);
        assert!(
            i4 < 1.02 * i1 + 0.002,
            "{nine_d}: inclination RMS {i4:.4}° in steps of {m}, {i1:.4}° per sample"
        );
        if nine_d {
            assert!(
                h4 < 1.02 * h1 + 0.002,
                "heading RMS {h4:.4}° in steps of {m}, {h1:.4}° per sample"
            );
        }
        // The same uncertainty (the information per second does not depend on the step).
        let (t1, t4) = (
            mean_after_1000(&e1.sigma_tilt_rad),
            mean_after_1000(&e4.sigma_tilt_rad),
        );
        assert!(
            (t4 / t1 - 1.0).abs() < 0.02,
            "{nine_d}: mean σ_tilt {t4:.6} in steps of {m}, {t1:.6} rad per sample"
        );
        // The samples inside a step get the smoothed error of its end on their own nominal
        // state, and are as close to the truth as its last.
        let incl: Vec<f64> = (1_000..s.len())
            .map(|k| incl_head(&e4.attitude[k], &truth[k]).0.to_degrees())
            .collect();
        let at = |r: usize| {
            let v: Vec<f64> = incl.iter().skip(r).step_by(m).copied().collect();
            rms(&v)
        };
        let worst = (0..m).map(at).fold(0.0, f64::max);
        let best = (0..m).map(at).fold(f64::INFINITY, f64::min);
        assert!(
            worst < 1.02 * best + 0.001,
            "{nine_d}: inclination RMS by position in the step {best:.4}° … {worst:.4}°"
        );
    }
}

#[test]
fn a_magnetometer_at_a_lower_rate_than_the_imu_carries_the_same_information_per_second() {
    // The turning log (9D, 200 Hz) with the field on every sample, and on every 40th (5 Hz,
    // as flight logs record it): each field stands for the time since the one before, so the
    // heading σ and error stay those of the full rate, instead of growing by √40.
    let (s, truth) = turning_log(Vec3::zeros());
    let mut sparse = s.clone();
    for (k, x) in sparse.iter_mut().enumerate() {
        if k % 40 != 0 {
            x.mag = None;
        }
    }
    let full = smooth(&SmootherParams::default(), RobustParams::default(), &s).unwrap();
    let few = smooth(&SmootherParams::default(), RobustParams::default(), &sparse).unwrap();
    let (sf, ss) = (
        mean_after_1000(&full.sigma_heading_rad),
        mean_after_1000(&few.sigma_heading_rad),
    );
    assert!(
        ss < 1.5 * sf,
        "mean heading σ {:.3}° with the field at 5 Hz, {:.3}° at 200 Hz",
        ss.to_degrees(),
        sf.to_degrees()
    );
    let (hf, hs) = (
        rms_after_1000_deg(&full, &truth).1,
        rms_after_1000_deg(&few, &truth).1,
    );
    assert!(
        hs < 2.0 * hf + 0.05,
        "heading RMS {hs:.3}° with the field at 5 Hz, {hf:.3}° at 200 Hz"
    );
}

/// `SmootherParams::validate`: the defaults are valid; a NaN in any field, and a zero where the
/// parameter divides or is the only information, is an error naming the field, from `smooth` and
/// `smooth_log` alike (before any work: never a NaN in the estimate).
#[test]
fn invalid_smoother_parameters_are_errors_naming_the_field() {
    let ok = SmootherParams::default();
    assert_eq!(ok.validate(), Ok(()));
    let (s, _) = turning_log(Vec3::zeros());
    let s = &s[..2_000];
    type Set = fn(&mut SmootherParams, f64);
    let fields: [(&str, Set); 6] = [
        ("vel_sigma_m_s", |p, v| p.vel_sigma_m_s = v),
        ("mag_tau_s", |p, v| p.mag_tau_s = v),
        ("huber_k", |p, v| p.huber_k = v),
        ("gyr_noise_rad_s_sqrt_hz", |p, v| {
            p.gyr_noise_rad_s_sqrt_hz = v
        }),
        ("cov_step_s", |p, v| p.cov_step_s = v),
        ("acc_delay_s", |p, v| p.acc_delay_s = v),
    ];
    for (name, set) in fields {
        let mut p = ok;
        set(&mut p, f64::NAN);
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, name);
        assert_eq!(
            smooth(&p, RobustParams::default(), s).unwrap_err().name,
            name
        );
        assert_eq!(
            attitude::filter::smoother::smooth_log(&p, RobustParams::default(), s, true)
                .unwrap_err()
                .name,
            name
        );
    }
    // Zero: an error where it divides (the velocity bound), allowed where it switches a term off.
    let mut p = ok;
    p.vel_sigma_m_s = 0.0;
    assert_eq!(p.validate().unwrap_err().name, "vel_sigma_m_s");
    let mut p = ok;
    (p.cov_step_s, p.gyr_scale_error_sigma, p.acc_delay_sigma_s) = (0.0, 0.0, 0.0);
    assert_eq!(p.validate(), Ok(()));
}

/// A log without rest (coning from the first sample, so the smoother cannot take gravity from
/// it) taken where the specific force at rest is 9.70 m/s² (a gravity 1 % below 9.81): with
/// `common.gravity_m_s2 = 9.70` the smoother's velocity stays at zero; with the default 9.81 the
/// 0.11 m/s² it reads as vertical acceleration moves the vertical velocity (mean |v_z| 0.001 vs
/// 1.05 m/s; with the fallback fixed at 9.81, as before, both were 1.05 m/s).
#[test]
fn without_rest_the_smoother_takes_gravity_from_the_parameters() {
    let g = 9.70;
    let m = Coning {
        half_angle_rad: 15f64.to_radians(),
        freq_hz: 0.3,
    };
    let mut rnd = uniform(7);
    let s: Vec<ImuSample<f64>> = (0..8_000)
        .map(|k| {
            let t = k as f64 * DT;
            let q = m.attitude(t);
            let noise = |r: &mut dyn FnMut() -> f64, sd: f64| Vec3::new(r(), r(), r()) * sd;
            ImuSample {
                dt_s: DT,
                gyr_rad_s: m.rate_body(t) + noise(&mut rnd, 0.004),
                acc_m_s2: Some(
                    q.inverse_transform_vector(&Vec3::new(0.0, 0.0, g)) + noise(&mut rnd, 0.04),
                ),
                mag: None,
            }
        })
        .collect();
    let mean_vz = |gravity_m_s2: f64| {
        let mut r = RobustParams::default();
        r.common.gravity_m_s2 = gravity_m_s2;
        let e = smooth(&SmootherParams::default(), r, &s).unwrap();
        assert!(e
            .status
            .iter()
            .all(|st| !st.contains(attitude::filter::Status::REST)));
        e.vel_m_s[1_000..].iter().map(|v| v.z.abs()).sum::<f64>() / (s.len() - 1_000) as f64
    };
    let (matched, default) = (mean_vz(g), mean_vz(9.81));
    assert!(
        matched < 0.5 * default,
        "mean |v_z| with gravity 9.70: {matched:.4} m/s, with 9.81: {default:.4} m/s"
    );
}

#[test]
fn with_a_declination_the_smoothed_heading_is_referenced_to_true_north() {
    // The field points 10° east of true north (the navigation frame's y axis): magnetic
    // north is not the reference. With the declination given, the smoothed heading is the true
    // one (as the online filter's); without it, off by the declination.
    let decl = 10f64.to_radians();
    let (mut s, truth) = log(
        6_000,
        Vec3::new(0.2, -0.1, 0.3).map(f64::to_radians),
        true,
        0.3,
    );
    let m_nav = Vec3::new(20.0 * decl.sin(), 20.0 * decl.cos(), -40.0);
    for (x, q) in s.iter_mut().zip(&truth) {
        x.mag = Some(q.inverse_transform_vector(&m_nav));
    }
    let heading = |decl_rad: f64| {
        let mut rp = RobustParams::default();
        rp.common.declination_rad = decl_rad;
        let e = smooth(&SmootherParams::default(), rp, &s).unwrap();
        rms_after_1000_deg(&e, &truth).1
    };
    let (with, without) = (heading(decl), heading(0.0));
    assert!(with < 1.0, "heading RMS with the declination {with:.2}°");
    assert!(
        (without - 10.0).abs() < 1.5,
        "heading RMS without it {without:.2}° (10° expected)"
    );
}

/// A runner's impacts on a ±2 g accelerometer (closed form): the body is tilted 35° about x,
/// wobbles ±10° about y at 0.4 Hz, turns slowly about the vertical, and bounces vertically at
/// 2.8 Hz with impacts of up to 2.6 g above gravity (zero mean, so the velocity stays bounded);
/// each accelerometer axis is clipped at ±2 g. 9D.
fn clipped_running_log() -> (Vec<ImuSample<f64>>, Vec<Quat<f64>>) {
    use attitude::rotation::{quat_from_rotvec, rotvec_from_quat};
    let g = 9.80665;
    let fs = 2.0 * g;
    let att = |t: f64| {
        let wob = 10f64.to_radians() * (2.0 * std::f64::consts::PI * 0.4 * t).sin();
        quat_from_rotvec(&Vec3::new(0.0, 0.0, 0.3 * t))
            * quat_from_rotvec(&Vec3::new(35f64.to_radians(), 0.0, 0.0))
            * quat_from_rotvec(&Vec3::new(0.0, wob, 0.0))
    };
    // Impacts: (max(0, sin φ))⁸ has the mean 35/256·... over a cycle; subtract it numerically.
    let pulse = |t: f64| {
        (2.0 * std::f64::consts::PI * 2.8 * t)
            .sin()
            .max(0.0)
            .powi(8)
    };
    let mean: f64 = (0..10_000).map(|i| pulse(i as f64 / 28_000.0)).sum::<f64>() / 10_000.0;
    let mut rnd = uniform(0xC11F);
    let mag_nav = Vec3::new(0.0, 20.0, -40.0);
    let (mut s, mut truth) = (vec![], vec![]);
    for k in 0..12_000 {
        let t = k as f64 * DT;
        let q = att(t);
        let w = rotvec_from_quat(&(att(t - DT).inverse() * q)) / DT;
        let a_nav = Vec3::new(0.0, 0.0, 2.6 * g * (pulse(t) - mean));
        let noise = |r: &mut dyn FnMut() -> f64, sd: f64| Vec3::new(r(), r(), r()) * sd;
        let f =
            q.inverse_transform_vector(&(a_nav + Vec3::new(0.0, 0.0, g))) + noise(&mut rnd, 0.04);
        s.push(ImuSample {
            dt_s: DT,
            gyr_rad_s: w + noise(&mut rnd, 0.004),
            acc_m_s2: Some(f.map(|c| c.clamp(-fs, fs))),
            mag: Some(q.inverse_transform_vector(&mag_nav) + noise(&mut rnd, 0.2)),
        });
        truth.push(q);
    }
    (s, truth)
}

#[test]
fn clipped_accelerometer_rows_are_flagged_and_do_not_tilt_the_smoother() {
    use attitude::filter::limits::SATURATION_FRACTION;
    use attitude::filter::Status;
    let (s, truth) = clipped_running_log();
    let g = 9.80665;
    let count = |at: f64| {
        s.iter()
            .filter(|x| x.acc_m_s2.unwrap().iter().any(|c| c.abs() >= at))
            .count()
    };
    // At the range's flag threshold, and pinned at the range itself.
    let (clipped, pinned) = (count(SATURATION_FRACTION * 2.0 * g), count(2.0 * g));
    assert!(pinned > 1_000, "{pinned} clipped rows");
    let run = |range_g: Option<f64>, detect: bool| {
        let mut rp = RobustParams::default();
        rp.common.limits.acc_full_scale_m_s2 = range_g.map(|r| r * g);
        // The velocity bound fixed at its hand-held value (no search from the log), so that
        // the comparison isolates what the clip model does.
        let sp = SmootherParams {
            vel_sigma_max_m_s: 0.0,
            ..SmootherParams::default()
        };
        rp.acc_clip_detection = detect;
        let e = smooth(&sp, rp, &s).unwrap();
        let flagged = e
            .status
            .iter()
            .filter(|st| st.contains(Status::ACC_SATURATED))
            .count();
        (rms_after_1000_deg(&e, &truth).0, flagged)
    };
    let (incl_known, flagged) = run(Some(2.0), false);
    let (incl_unknown, none) = run(None, false);
    let (incl_detected, detected) = run(None, true);
    assert_eq!(flagged, clipped, "every clipped row flagged");
    assert_eq!(none, 0);
    // Detected from the data: every pinned row but the first two on each axis and side.
    assert!(
        detected <= pinned && detected + 6 >= pinned,
        "{detected} of {pinned} pinned rows detected"
    );
    // Taken in as true readings, the lost part of each impact tilts the estimate (measured
    // 1.35°); as unknown inputs along their clipped axes it does not (0.037°).
    assert!(
        incl_known < 0.1 && incl_known < 0.1 * incl_unknown,
        "inclination RMS with the range {incl_known:.3}°, without {incl_unknown:.3}°"
    );
    assert!(
        incl_detected < 0.1,
        "inclination RMS with the clipping detected {incl_detected:.3}°"
    );
}

/// `smooth_log_with_velocity`: no fixes is `smooth_log` bit for bit; fixes out of sample order,
/// beyond the log, non-finite or with σ ≤ 0 are an error before any work; fixes that agree
/// with the truth (zero velocity on this log) leave the estimate as good as without them.
#[test]
fn velocity_fixes_are_checked_and_without_them_the_smoother_is_unchanged() {
    use attitude::filter::smoother::{smooth_log, smooth_log_with_velocity, VelocityFix};
    let (s, truth) = turning_log(Vec3::zeros());
    let s = &s[..4_000];
    let p = SmootherParams::default();
    let r = RobustParams::default();
    let plain = smooth_log(&p, r, s, false).unwrap();
    let none = smooth_log_with_velocity(&p, r, s, &[], false).unwrap();
    assert_eq!(plain, none);
    let fix = |k: usize, v: f64, sigma: f64| VelocityFix {
        k,
        vel_nav_m_s: Vec3::new(v, 0.0, 0.0),
        sigma_m_s: sigma,
    };
    for bad in [
        vec![fix(10, 0.0, 0.1), fix(5, 0.0, 0.1)],
        vec![fix(s.len(), 0.0, 0.1)],
        vec![fix(10, f64::NAN, 0.1)],
        vec![fix(10, 0.0, 0.0)],
        vec![fix(10, 0.0, f64::NAN)],
    ] {
        let e = smooth_log_with_velocity(&p, r, s, &bad, false).unwrap_err();
        assert_eq!(e.name, "velocity fixes");
    }
    // The log does not move: 10 Hz fixes of zero velocity (0.05 m/s) agree with it.
    let fixes: Vec<VelocityFix> = (0..s.len())
        .step_by(20)
        .map(|k| fix(k, 0.0, 0.05))
        .collect();
    let with = smooth_log_with_velocity(&p, r, s, &fixes, false).unwrap();
    let err = |e: &SmoothedEstimate| {
        let incl: Vec<f64> = e
            .attitude
            .iter()
            .zip(&truth)
            .map(|(q, t)| incl_head(q, t).0)
            .collect();
        rms(&incl)
    };
    assert!(
        err(&with.estimate) < err(&plain.estimate) + 0.2f64.to_radians(),
        "{} vs {}",
        err(&with.estimate).to_degrees(),
        err(&plain.estimate).to_degrees()
    );
}

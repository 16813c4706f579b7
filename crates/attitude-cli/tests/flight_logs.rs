//! Flight logs measured (PX4 ULog, ArduPilot DataFlash, ROS 2 bag): the real files of
//! `../shared/testdata/logs` (provenance and traps in its README), or `$ATTITUDE_TESTDATA`.
//! Without them each test prints a line and passes. The bounds are the targets
//! (issue 12); the values measured when they were written are in docs/logs.md.

use attitude::rotation::error_angle;
use attitude_cli::cli::EvalMode;
use attitude_cli::io::eval::{evaluate_reference, RefComparison};
use attitude_cli::io::log::{FlightLog, LogFormat, LogOptions, ReferenceKind};
use attitude_cli::io::pipeline::{self, EstimateRow, Input, InputEdge, RunReport, RunSpec};
use attitude_cli::registry::{self, FilterName, Tuning};
mod common;
use common::testdata;

fn open(p: &std::path::Path) -> FlightLog {
    FlightLog::open(p, &LogOptions::default()).unwrap()
}

/// The default filter over a log through the pipeline, as `attitude run LOG` runs it.
fn estimate(log: &FlightLog, no_mag: bool) -> (Vec<EstimateRow>, RunReport) {
    let tuning = Tuning {
        no_mag,
        ..Tuning::default()
    };
    let spec = RunSpec::online(registry::spec(FilterName::Default, &tuning).unwrap());
    let mut input = Input::from_flight_log(log.clone());
    pipeline::estimate(&mut input, &InputEdge::default(), &spec).unwrap()
}

fn run_and_compare(log: &FlightLog, mode: EvalMode, no_mag: bool) -> RefComparison {
    let (rows, report) = estimate(log, no_mag);
    assert_eq!(rows.len(), log.imu.len(), "one output row per IMU sample");
    assert_eq!(report.rows.rows_in as usize, log.imu.len());
    if !no_mag {
        assert_eq!(
            report.mag_status.len(),
            log.mag.len(),
            "every magnetometer sample an update"
        );
    }
    let (t, q): (Vec<f64>, Vec<_>) = rows.iter().map(|r| (r.t_s, r.q_nav_body)).unzip();
    evaluate_reference(log, &t, &q, &log.path, mode, None).unwrap()
}

fn deg(x: Option<f64>) -> f64 {
    x.unwrap().to_degrees()
}

/// Physics at the boundary: at rest the specific force points up in FLU (+z ≈ +g), and the
/// field magnitude is the Earth's (25–65 µT).
fn check_units(log: &FlightLog) {
    let n = log.imu.len().min(200);
    let acc = log.imu[..n]
        .iter()
        .fold(attitude::Vec3::zeros(), |a, r| a + r.acc_m_s2)
        / n as f64;
    assert!(
        acc.z > 8.0 && (acc.norm() - 9.81).abs() < 1.0,
        "{}: mean specific force of the first samples {acc:?} is not up in FLU",
        log.path.display()
    );
    for m in &log.mag {
        let b = m.mag_ut.norm();
        assert!(
            (15.0..80.0).contains(&b),
            "{}: |B| = {b} µT",
            log.path.display()
        );
    }
}

#[test]
fn px4_sample_against_onboard_estimate() {
    let Some(p) = testdata("px4/sample.ulg") else {
        return;
    };
    let log = open(&p);
    assert_eq!(log.format, LogFormat::Ulog);
    check_units(&log);
    // The old layout: magnetometer inside sensor_combined, a new sample per new time stamp.
    assert_eq!(log.imu.len(), 17070);
    assert_eq!(log.mag.len(), 6759);
    assert_eq!(log.mag_source.as_deref(), Some("sensor_combined[0]"));
    let c = run_and_compare(&log, EvalMode::NineD, false);
    assert_eq!(c.kind, ReferenceKind::Onboard);
    let (total, incl) = (
        deg(c.result.score.stats.total.rmse()),
        deg(c.result.score.stats.inclination.rmse()),
    );
    println!("sample.ulg 9D vs vehicle_attitude: total {total:.3}°, inclination {incl:.3}°");
    assert!(total <= 1.0, "total RMSE {total}° > 1°");
    assert!(incl <= 0.5, "inclination RMSE {incl}° > 0.5°");
    assert!(c.resets.is_empty(), "no reset in this log: {:?}", c.resets);
}

#[test]
fn px4_sitl_against_groundtruth() {
    let Some(p) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let log = open(&p);
    check_units(&log);
    let r = log.reference.as_ref().unwrap();
    assert_eq!(
        r.kind,
        ReferenceKind::Groundtruth,
        "ground truth preferred over vehicle_attitude"
    );
    // timestamp_sample is 0 in this log: the times must be the real ones.
    assert!(r.rows[0].t_s > 0.1);
    let c = run_and_compare(&log, EvalMode::NineD, false);
    let incl = deg(c.result.score.stats.inclination.rmse());
    println!("sitl 9D vs groundtruth: inclination {incl:.3}°");
    assert!(incl <= 0.5, "inclination RMSE {incl}° > 0.5°");
    assert!(c.result.no_estimate == 0);
}

#[test]
fn px4_small_yaw_reset_is_reported_and_scored_per_segment() {
    let Some(p) = testdata("px4/sample-small.ulg") else {
        return;
    };
    let log = open(&p);
    let t0 = log.imu[0].t_s;
    assert_eq!(log.resets.len(), 1, "{:?}", log.resets);
    let r = &log.resets[0];
    println!("reset at {:.3} s into the log: {}", r.t_s - t0, r.source);
    assert!(
        (r.t_s - t0 - 10.55).abs() < 0.15,
        "reset at {} s",
        r.t_s - t0
    );
    assert!(r.source.contains("quat_reset_counter"));
    // delta_q_reset and the jump seen against the gyro agree: ≈ 120° (the testdata README).
    assert!(
        (r.angle_rad.to_degrees() - 120.0).abs() < 3.0,
        "{}",
        r.angle_rad.to_degrees()
    );
    assert!(r.source.contains("gyro does not confirm"));
    // 6D: the heading from the gyro alone, so the reference's jump is the only heading change
    // the estimate does not share.
    let c = run_and_compare(&log, EvalMode::SixD, true);
    assert_eq!(c.segments.len(), 2);
    let whole = deg(c.result.score.stats.heading.rmse());
    let seg: Vec<f64> = c
        .segments
        .iter()
        .map(|s| deg(s.heading_offset_removed.rmse()))
        .collect();
    let jump = (c.segments[1].offset_rad - c.segments[0].offset_rad).to_degrees();
    println!("sample-small 6D heading: whole log {whole:.2}°, per segment {seg:?}°, offset step {jump:.1}°");
    // Without segments the reset dominates the heading error …
    assert!(whole > 30.0);
    // … with them, before the reset the heading agrees to within a degree, after it within 6°
    // (the onboard heading keeps converging after its reset).
    assert!(seg[0] < 1.0, "{seg:?}");
    assert!(seg[1] < 6.0, "{seg:?}");
    // The step between the segments' offsets is the size of the onboard jump (≈ 107–120°).
    assert!((95.0..130.0).contains(&jump.abs()), "offset step {jump}°");
}

#[test]
fn ardupilot_every_imu_and_mag_message_and_att_comparison() {
    let Some(p) = testdata("ardupilot/test.BIN") else {
        return;
    };
    let log = open(&p);
    assert_eq!(log.format, LogFormat::DataFlash);
    check_units(&log);
    let count = |name: &str| {
        log.streams
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.count)
            .unwrap_or(0)
    };
    assert_eq!(log.imu.len(), count("IMU"), "every IMU message read");
    assert_eq!(log.mag.len(), count("MAG"), "every MAG message read");
    assert!(log.imu.len() >= 40 && log.mag.len() >= 8);
    // Instances: IMU2 / MAG2 as --instance 1.
    let log2 = FlightLog::open(
        &p,
        &LogOptions {
            instance: Some(1),
            ..LogOptions::default()
        },
    )
    .unwrap();
    assert_eq!(log2.imu_source, "IMU2[0]");
    assert_eq!(log2.imu.len(), count("IMU2"));
    assert_eq!(log2.mag.len(), count("MAG2"));
    let c = run_and_compare(&log, EvalMode::NineD, false);
    assert_eq!(c.source, "ATT");
    assert_eq!(c.result.evaluated(), count("ATT") as u64);
    let incl = deg(c.result.score.stats.inclination.rmse());
    println!(
        "test.BIN vs ATT: total {:.2}°, inclination {incl:.2}° over {} ATT rows",
        deg(c.result.score.stats.total.rmse()),
        c.result.evaluated()
    );
    // One second from a cold start: reported, bounded loosely (the start-up transient).
    assert!(incl < 10.0);
}

#[test]
fn ros2_bag_same_samples_and_estimates_as_its_ulog() {
    let (Some(bag), Some(ulg)) = (testdata("ros2/sample_imu_mag"), testdata("px4/sample.ulg"))
    else {
        return;
    };
    let b = open(&bag);
    let u = open(&ulg);
    assert_eq!(b.format, LogFormat::Ros2);
    assert!(
        b.reference.is_none(),
        "orientation_covariance[0] = -1: no orientation"
    );
    let mcap = open(&bag.join("sample_imu_mag.mcap"));
    assert_eq!(
        mcap.imu, b.imu,
        "the folder and its .mcap file read the same"
    );
    assert_eq!(b.imu.len(), u.imu.len());
    assert_eq!(b.mag.len(), u.mag.len());
    for (x, y) in b.imu.iter().zip(&u.imu) {
        assert!((x.t_s - y.t_s).abs() < 1e-9);
        assert_eq!(x.gyr_rad_s, y.gyr_rad_s);
        assert_eq!(x.acc_m_s2, y.acc_m_s2);
    }
    for (x, y) in b.mag.iter().zip(&u.mag) {
        assert!((x.t_s - y.t_s).abs() < 1e-9);
        // gauss → tesla (× 10⁻⁴, in the converter) → µT, against gauss → µT: rounding only.
        assert!((x.mag_ut - y.mag_ut).norm() < 1e-9 * y.mag_ut.norm());
    }
    let (eb, _) = estimate(&b, false);
    let (eu, _) = estimate(&u, false);
    let ms = eb
        .iter()
        .zip(&eu)
        .map(|(a, b)| error_angle(&a.q_nav_body, &b.q_nav_body).powi(2))
        .sum::<f64>()
        / eb.len() as f64;
    let rmse = ms.sqrt().to_degrees();
    println!("bag vs ULog estimates: RMSE {rmse:.2e}°");
    assert!(rmse <= 0.05, "{rmse}°");
}

#[test]
fn cli_info_calibrate_and_run_with_calibration() {
    let Some(p) = testdata("px4/sample.ulg") else {
        return;
    };
    let bin = env!("CARGO_BIN_EXE_attitude");
    let o = std::process::Command::new(bin)
        .arg("info")
        .arg(&p)
        .output()
        .unwrap();
    assert!(o.status.success());
    let info = String::from_utf8_lossy(&o.stdout);
    for s in [
        "sensor_combined",
        "17070",
        "imu+mag",
        "vehicle_attitude",
        "reference",
        "ATT_MAG_DECL",
    ] {
        assert!(info.contains(s), "{s} missing in\n{info}");
    }
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("calib.toml");
    let o = std::process::Command::new(bin)
        .arg("calibrate")
        .arg(&p)
        .arg("-o")
        .arg(&cal)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // This flight rotates mostly about the vertical: the magnetometer fit is refused, with why.
    assert!(
        err.contains("[mag] fit refused: orientation coverage"),
        "{err}"
    );
    let c = attitude_cli::io::calib::Calibration::load(&cal).unwrap();
    assert!(c.gyr.is_some() && c.mag.is_none() && c.acc.is_none());
    let est = dir.path().join("est.csv");
    let o = std::process::Command::new(bin)
        .arg("run")
        .arg(&p)
        .arg("--calibration")
        .arg(&cal)
        .arg("-o")
        .arg(&est)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = std::fs::read_to_string(&est).unwrap().lines().count();
    assert_eq!(rows, 17070 + 1, "one row per IMU sample and the header");
    let o = std::process::Command::new(bin)
        .arg("eval")
        .arg(&est)
        .arg("--truth")
        .arg(&p)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("vehicle_attitude (onboard estimate)"),
        "{out}"
    );
    let o = std::process::Command::new(bin)
        .args(["eval", "--csv"])
        .arg(&p)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.starts_with("trial,est,truth,mode"),
        "{out}"
    );
    assert_eq!(out.lines().count(), 2);
}

#[test]
fn cli_runs_a_bag_folder_as_one_log() {
    let Some(bag) = testdata("ros2/sample_imu_mag") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let est = dir.path().join("bag.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_attitude"))
        .arg("run")
        .arg(&bag)
        .arg("-o")
        .arg(&est)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("6759 magnetometer samples (/mag)"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&est).unwrap().lines().count(),
        17070 + 1
    );
}

/// The `sigma_tilt_deg`, `sigma_heading_deg` columns of `attitude run LOG -o OUT.csv`, parsed
/// exactly (the CLI writes shortest round-trip decimals, `NaN` for a missing value).
fn run_sigma_deg(log: &std::path::Path, extra: &[&str]) -> Vec<(f64, f64)> {
    let dir = tempfile::tempdir().unwrap();
    let est = dir.path().join("est.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_attitude"))
        .arg("run")
        .arg(log)
        .args(extra)
        .arg("-o")
        .arg(&est)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&est).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (ct, ch) = (col("sigma_tilt_deg"), col("sigma_heading_deg"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[ct].parse().unwrap(), c[ch].parse().unwrap())
        })
        .collect()
}

#[test]
fn run_log_writes_the_filters_sigma() {
    let Some(p) = testdata("px4/sample.ulg") else {
        return;
    };
    let log = open(&p);
    for no_mag in [false, true] {
        let mut args = vec![];
        if no_mag {
            args.push("--no-mag");
        }
        let cli = run_sigma_deg(&p, &args);
        assert_eq!(cli.len(), log.imu.len(), "one row per IMU sample");
        // Robust (the default) reports its σ on every row: finite, positive, and the filter's
        // own value after the row (the same run through the library).
        let (e, _) = estimate(&log, no_mag);
        assert_eq!(e.len(), cli.len());
        for (k, ((t, h), s)) in cli.iter().zip(e.iter().map(|r| r.sigma_rad)).enumerate() {
            assert!(t.is_finite() && *t > 0.0, "row {k}: sigma_tilt_deg {t}");
            assert!(h.is_finite() && *h >= 0.0, "row {k}: sigma_heading_deg {h}");
            let (st, sh) = s.expect("robust models its sigma");
            assert_eq!((*t, *h), (st.to_degrees(), sh.to_degrees()), "row {k}");
        }
        if no_mag {
            // 6D: nothing corrects the heading, so its σ never falls and grows over the log.
            assert!(cli.windows(2).all(|w| w[1].1 >= w[0].1));
            assert!(cli[cli.len() - 1].1 > cli[cli.len() / 10].1);
        }
        println!(
            "sample.ulg {}: last row sigma_tilt_deg {:.3}, sigma_heading_deg {:.3}",
            if no_mag { "6D" } else { "9D" },
            cli[cli.len() - 1].0,
            cli[cli.len() - 1].1
        );
    }
    // Mahony and Madgwick model no σ: NaN, as `run` on a CSV writes.
    for f in ["mahony", "madgwick"] {
        let cli = run_sigma_deg(&p, &["--filter", f]);
        assert_eq!(cli.len(), log.imu.len());
        assert!(cli.iter().all(|(t, h)| t.is_nan() && h.is_nan()), "{f}");
    }
}

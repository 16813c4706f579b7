//! End-to-end tests of `attitude run`, `plot` and `demo`.

mod common;

use common::{lines, p, run, run_ok, stderr};
use std::path::Path;

/// `total_rmse_deg` of `eval EST --truth TRUTH --csv` (the last row).
fn eval_total_rmse(est: &str, truth: &str) -> f64 {
    eval_total_rmse_with(est, truth, &[])
}

/// [`eval_total_rmse`] with more `eval` arguments (e.g. `--mode 6d`).
fn eval_total_rmse_with(est: &str, truth: &str, extra: &[&str]) -> f64 {
    let mut args = vec!["eval", est, "--truth", truth, "--csv"];
    args.extend_from_slice(extra);
    let o = run_ok(&args);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut it = text.lines();
    let header: Vec<&str> = it.next().unwrap().split(',').collect();
    let row: Vec<&str> = it.last().unwrap().split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == "total_rmse_deg")
        .expect("total_rmse_deg column");
    row[i].parse().unwrap()
}

fn coning(dir: &Path) -> String {
    let f = p(dir, "coning.csv");
    run_ok(&[
        "simulate",
        "coning",
        "--half-angle-deg",
        "20",
        "--freq-hz",
        "0.3",
        "--rate-hz",
        "100",
        "--duration-s",
        "20",
        "--mag",
        "-o",
        &f,
    ]);
    f
}

#[test]
fn run_writes_one_row_per_input_row_and_tracks_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let input = coning(dir.path());
    for filter in ["mahony", "madgwick", "default"] {
        for extra in [&[][..], &["--no-mag"][..]] {
            let out = p(dir.path(), &format!("{filter}.csv"));
            let mut args = vec!["run", "-f", filter, input.as_str(), "-o", out.as_str()];
            args.extend_from_slice(extra);
            run_ok(&args);
            let l = lines(&out);
            assert_eq!(l[0], "t,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg,sigma_tilt_deg,sigma_heading_deg,status");
            assert_eq!(
                l.len(),
                lines(&input).len(),
                "{filter}: one row per input row"
            );
            assert!(l[1].ends_with("init"), "first row initializes: {}", l[1]);
            // Exact coning data: no linear acceleration, so the filters follow the truth closely
            // (6D: the heading comes from the initial magnetometer-free alignment and the gyro).
            let rmse = eval_total_rmse(&out, &input);
            let bound = if extra.is_empty() { 0.5 } else { 2.0 };
            assert!(rmse < bound, "{filter} {extra:?}: total RMSE {rmse}°");
        }
    }
}

#[test]
fn run_accounts_for_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let f = p(dir.path(), "bad.csv");
    let mut text = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..50 {
        let t = k as f64 * 0.01;
        let row = match k {
            10 => format!("{t},NaN,0,0,0,0,9.81"),
            20 => format!("{t},0,0,0,,,"),
            30 => format!("{t},0,0,0,0,0,0"),
            40 => format!("{t},0.1,0,0,1e300,0,9.81"),
            _ => format!("{t},0.1,0,0,0,0,9.81"),
        };
        text.push_str(&row);
        text.push('\n');
    }
    std::fs::write(&f, text).unwrap();
    let out = p(dir.path(), "out.csv");
    let o = run_ok(&[
        "run",
        "-f",
        "mahony",
        "--acc-rejection-m-s2",
        "2",
        &f,
        "-o",
        &out,
    ]);
    let l = lines(&out);
    assert_eq!(l.len(), 51, "every input row has an output row");
    // A gyro gap holds the whole sample (the attitude cannot be propagated).
    assert!(l[11].ends_with(",gyr_invalid"), "{}", l[11]);
    assert!(l[21].contains("acc_invalid"), "{}", l[21]);
    assert!(l[31].contains("acc_zero"), "{}", l[31]);
    // 1e300 m/s² is beyond the accelerometer's full scale (16 g): saturated, not used.
    assert!(l[41].contains("acc_saturated"), "{}", l[41]);
    for row in &l[1..] {
        let q: Vec<f64> = row.split(',').take(5).map(|c| c.parse().unwrap()).collect();
        let n = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3] + q[4] * q[4]).sqrt();
        assert!((n - 1.0).abs() < 1e-12, "unit attitude in {row}");
    }
    assert!(String::from_utf8_lossy(&o.stderr).contains("50 rows in, 50 rows out"));
}

#[test]
fn run_folder_equals_one_file_at_a_time_and_ned_is_a_frame_change() {
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    std::fs::create_dir(&logs).unwrap();
    let a = coning(dir.path());
    std::fs::copy(&a, logs.join("a.csv")).unwrap();
    std::fs::copy(&a, logs.join("b.csv")).unwrap();
    let out_dir = p(dir.path(), "out");
    run_ok(&[
        "run",
        &logs.to_string_lossy(),
        "-o",
        &out_dir,
        "--jobs",
        "2",
    ]);
    let single = p(dir.path(), "single.csv");
    run_ok(&["run", &a, "-o", &single]);
    for n in ["a.csv", "b.csv"] {
        assert_eq!(
            std::fs::read(Path::new(&out_dir).join(n)).unwrap(),
            std::fs::read(&single).unwrap(),
            "{n}: folder run equals single run"
        );
    }
    // NED: the same body attitude in another navigation frame, q_ned_body = q_ned_enu ⊗ q_enu_body.
    let ned = p(dir.path(), "ned.csv");
    run_ok(&["run", &a, "-o", &ned, "--nav", "ned"]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (le, ln) in lines(&single).iter().zip(lines(&ned)).skip(1).step_by(97) {
        let e: Vec<f64> = le
            .split(',')
            .skip(1)
            .take(4)
            .map(|c| c.parse().unwrap())
            .collect();
        let n: Vec<f64> = ln
            .split(',')
            .skip(1)
            .take(4)
            .map(|c| c.parse().unwrap())
            .collect();
        // q_ned = (0, h, h, 0) ⊗ q_enu
        let (w, x, y, z) = (e[0], e[1], e[2], e[3]);
        let expect = [h * (-x - y), h * (w + z), h * (w - z), h * (y - x)];
        for k in 0..4 {
            assert!((expect[k] - n[k]).abs() < 1e-12, "{expect:?} vs {n:?}");
        }
    }
}

#[test]
fn run_rejects_bad_tuning_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let a = coning(dir.path());
    let out = p(dir.path(), "o.csv");
    let o = run(&["run", "-f", "mahony", "--kp", "-1", &a, "-o", &out]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("kp"));
    let o = run(&["run", "-f", "madgwick", "--kp", "1", &a, "-o", &out]);
    assert!(!o.status.success());
}

#[test]
fn plot_writes_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let a = coning(dir.path());
    let est = p(dir.path(), "est.csv");
    run_ok(&["run", &a, "-o", &est]);
    for ext in ["png", "svg"] {
        let out = p(dir.path(), &format!("plot.{ext}"));
        run_ok(&["plot", &a, &est, "-o", &out]);
        assert!(std::fs::metadata(&out).unwrap().len() > 1000);
    }
}

#[test]
fn demo_runs_every_filter_and_method_and_filters_beat_gyro_only_at_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let png = p(dir.path(), "demo.png");
    let o = run_ok(&["demo", "-o", &png, "--csv"]);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    // The README shows this table as the first command prints it: every row of the text table
    // (seeded flight, so the same digits on every run) is in the README's text block.
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md"))
        .expect("README.md");
    let rows: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("estimator,"))
        .filter(|l| {
            ["robust ", "madgwick ", "mahony ", "gyro-only "]
                .iter()
                .any(|n| l.starts_with(n))
        })
        .collect();
    assert!(rows.len() > 10, "table rows: {rows:?}");
    for r in rows {
        assert!(
            readme.lines().any(|l| l == r),
            "README's demo table lacks this row of `attitude demo`: {r:?}"
        );
    }
    let csv: Vec<Vec<&str>> = text
        .lines()
        .skip_while(|l| !l.starts_with("estimator,"))
        .skip(1)
        .take_while(|l| !l.is_empty())
        .map(|l| l.split(',').collect())
        .collect();
    let names: Vec<&str> = csv.iter().map(|r| r[0]).collect();
    for n in [
        "mahony 9d",
        "mahony 6d",
        "madgwick 9d",
        "madgwick 6d",
        "robust 9d",
        "robust 6d",
        "robust offline 9d",
        "gyro-only exp (biased gyro)",
        "gyro-only rk1 (bias removed)",
        "gyro-only rotvec:4:poly (bias removed)",
        "gyro-only euler-angles (bias removed)",
        "gyro-only dcm (bias removed)",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let final_err =
        |n: &str| -> f64 { csv.iter().find(|r| r[0] == n).unwrap()[5].parse().unwrap() };
    // The gyro is biased: pure integration drifts, the 9D filters learn or correct it.
    let drift = final_err("gyro-only exp (biased gyro)");
    for f in ["mahony 9d", "madgwick 9d", "robust 9d", "robust offline 9d"] {
        assert!(
            final_err(f) < 0.1 * drift,
            "{f}: final {} vs gyro-only {drift}",
            final_err(f)
        );
    }
}

/// `run --offline --offline-vel-sigma-m-s`: the demo's multirotor flight moves at several m/s for
/// seconds, far beyond the smoother's default velocity bound (0.5 m/s, handheld motion), which
/// then pulls the attitude (and the gyro scale factor) to explain a velocity the vehicle really
/// has. With a bound of the vehicle's scale the smoother follows the exact truth much closer, in
/// 9D and in 6D, and the default (the bound chosen from the log) does as well without the flag. Invalid values are errors, and the option needs `--offline`.
#[test]
fn offline_velocity_bound_of_the_vehicles_scale_follows_the_flight() {
    let dir = tempfile::tempdir().unwrap();
    let log = p(dir.path(), "flight.csv");
    run_ok(&["demo", "-o", &p(dir.path(), "demo.png"), "--log", &log]);
    let total = |mode: &str, extra: &[&str]| -> f64 {
        let est = p(dir.path(), "est.csv");
        // The bound is the model without GNSS: the flight's GNSS velocity is not used here.
        let mut args = vec![
            "run",
            log.as_str(),
            "--offline",
            "--no-aiding",
            "-o",
            est.as_str(),
        ];
        if mode == "6d" {
            args.push("--no-mag");
        }
        args.extend_from_slice(extra);
        run_ok(&args);
        eval_total_rmse_with(&est, &log, &["--mode", mode])
    };
    for mode in ["9d", "6d"] {
        let (handheld, vehicle, default) = (
            total(mode, &["--offline-vel-sigma-m-s", "0.5"]),
            total(mode, &["--offline-vel-sigma-m-s", "5"]),
            total(mode, &[]),
        );
        println!(
            "{mode}: total RMSE {handheld:.3}° with 0.5 m/s, {vehicle:.3}° with 5 m/s, \
             {default:.3}° with the bound chosen from the log"
        );
        assert!(
            vehicle < 0.5 * handheld && vehicle < 0.5,
            "{mode}: {vehicle}° with 5 m/s, {handheld}° with 0.5 m/s"
        );
        // The default chooses the bound from the log (docs/offline.md): as good as the
        // vehicle's bound given by hand, without the flag.
        assert!(
            default < 0.5 * handheld && default < 1.2 * vehicle,
            "{mode}: {default}° by default, {vehicle}° with 5 m/s, {handheld}° with 0.5 m/s"
        );
    }
    for bad in ["0", "-1", "nan", "inf"] {
        let arg = format!("--offline-vel-sigma-m-s={bad}");
        let o = run(&[
            "run",
            &log,
            "--offline",
            &arg,
            "-o",
            &p(dir.path(), "bad.csv"),
        ]);
        assert!(!o.status.success(), "{bad} accepted");
        assert!(
            stderr(&o).contains("--offline-vel-sigma-m-s must be finite and > 0"),
            "{bad}: {}",
            stderr(&o)
        );
    }
    let o = run(&[
        "run",
        &log,
        "--offline-vel-sigma-m-s",
        "5",
        "-o",
        &p(dir.path(), "online.csv"),
    ]);
    assert!(!o.status.success(), "accepted without --offline");
}

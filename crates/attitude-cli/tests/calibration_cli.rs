//! `attitude run --calibration` on a CSV: a log whose gyro carries a known bias, run with a
//! calibration file holding that bias, gives the attitudes of the unbiased log, online and
//! with `--offline` (which once returned before the calibration was read, issue 23).

use std::process::Command;

fn attitude(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let o = Command::new(env!("CARGO_BIN_EXE_attitude"))
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn quats(path: &std::path::Path) -> Vec<[f64; 4]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l
                .split(',')
                .skip(1)
                .take(4)
                .map(|v| v.parse().unwrap())
                .collect();
            [c[0], c[1], c[2], c[3]]
        })
        .collect()
}

#[test]
fn gyro_bias_in_the_calibration_file_is_removed() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).into_os_string();
    attitude(&[
        "simulate".as_ref(),
        "coning".as_ref(),
        "--half-angle-deg".as_ref(),
        "5".as_ref(),
        "--freq-hz".as_ref(),
        "0.5".as_ref(),
        "--rate-hz".as_ref(),
        "100".as_ref(),
        "--duration-s".as_ref(),
        "10".as_ref(),
        "-o".as_ref(),
        &d("clean.csv"),
    ]);
    // The same log with the gyro biased by b (columns gyr_x, gyr_y, gyr_z).
    let bias = [0.02, -0.01, 0.03];
    let text = std::fs::read_to_string(dir.path().join("clean.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let cols: Vec<&str> = header.split(',').collect();
    let gi = ["gyr_x", "gyr_y", "gyr_z"].map(|n| cols.iter().position(|c| *c == n).unwrap());
    let mut biased = format!("{header}\n");
    for l in lines {
        let mut v: Vec<String> = l.split(',').map(String::from).collect();
        for (k, &i) in gi.iter().enumerate() {
            v[i] = (v[i].parse::<f64>().unwrap() + bias[k]).to_string();
        }
        biased += &(v.join(",") + "\n");
    }
    std::fs::write(dir.path().join("biased.csv"), biased).unwrap();
    std::fs::write(
        dir.path().join("calib.toml"),
        format!(
            "[gyr]\nbias = [{}, {}, {}]  # rad/s\n",
            bias[0], bias[1], bias[2]
        ),
    )
    .unwrap();
    for mode in [&[][..], &["--offline"][..]] {
        let run = |input: &str, calib: bool, out: &str| {
            let mut args: Vec<std::ffi::OsString> = vec!["run".into(), d(input)];
            args.extend(mode.iter().map(|m| m.into()));
            if calib {
                args.extend(["--calibration".into(), d("calib.toml")]);
            }
            args.extend(["-o".into(), d(out)]);
            let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
            attitude(&args);
            quats(&dir.path().join(out))
        };
        let a = run("clean.csv", false, "a.csv");
        let b = run("biased.csv", true, "b.csv");
        let c = run("biased.csv", false, "c.csv");
        assert_eq!(a.len(), b.len());
        let diff = |x: &[[f64; 4]], y: &[[f64; 4]]| {
            x.iter()
                .zip(y)
                .map(|(p, q)| (0..4).map(|i| (p[i] - q[i]).abs()).fold(0.0, f64::max))
                .fold(0.0, f64::max)
        };
        // Calibrated: the clean log's attitudes up to rounding of (g + b) − b.
        assert!(diff(&a, &b) < 1e-9, "{mode:?}: {}", diff(&a, &b));
        // Uncalibrated, the bias shows (the test can fail).
        assert!(diff(&a, &c) > 1e-4, "{mode:?}: {}", diff(&a, &c));
    }
}

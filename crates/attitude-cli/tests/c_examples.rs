//! The C examples (`bash examples/c/build.sh`) against the CLI: `run_csv` gives the quaternions of
//! `attitude run` with the same filter (double: within 1e-12, float: within 1e-5 per component) on
//! a simulated log with gaps, NaN cells and a magnetometer at a quarter of the rate, and on a
//! BROAD trial when the data is present (`../shared/data/broad` or `$ATTITUDE_DATA/broad`;
//! skipped with a printed line otherwise); `flight_loop` runs the tutorial's 1 kHz loop and its tilt
//! errors are those of a working filter (a gyro with its simulated bias alone drifts by tens of
//! degrees in the 60 s).

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Builds the examples once per test binary (the script runs cargo for the static library).
fn examples() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let status = Command::new("bash")
                .arg(root().join("examples/c/build.sh"))
                .status()
                .expect("bash runs examples/c/build.sh");
            assert!(status.success(), "examples/c/build.sh failed");
            root().join("examples/c/build")
        })
        .clone()
}

/// A simulated log in FORMAT.md's layout, with an extra column the readers ignore.
fn simulated_log(path: &Path) {
    let mut s = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,extra\n");
    for k in 0..3000 {
        let t = 0.005 * k as f64 + if k > 1500 { 0.2 } else { 0.0 }; // a 0.2 s gap
        let (r, p) = (0.4 * (0.9 * t).sin(), 0.3 * (0.6 * t).cos());
        let acc = [
            -9.81 * p.sin(),
            9.81 * p.cos() * r.sin(),
            9.81 * p.cos() * r.cos(),
        ];
        let gyr = [
            0.36 * (0.9 * t).cos() + 0.01,
            -0.18 * (0.6 * t).sin(),
            0.2 * (0.1 * t).sin(),
        ];
        let mag = if k % 4 == 0 {
            format!(
                "{},{},{}",
                20.0 * (0.1 * t).cos(),
                20.0 * (0.1 * t).sin(),
                -40.0
            )
        } else {
            ",,".into()
        };
        let acc_s = if k % 211 == 0 {
            "NaN,,".to_string()
        } else {
            format!("{},{},{}", acc[0], acc[1], acc[2])
        };
        s.push_str(&format!(
            "{t},{},{},{},{acc_s},{mag},{k}\n",
            gyr[0], gyr[1], gyr[2]
        ));
    }
    std::fs::write(path, s).unwrap();
}

/// The q_w..q_z columns of a CSV file, by header name.
fn quaternions(path: &Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let idx = [col("q_w"), col("q_x"), col("q_y"), col("q_z")];
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            idx.map(|i| f[i].parse::<f64>().unwrap())
        })
        .collect()
}

/// Largest component difference between `attitude run` and `run_csv` (both in this order).
fn compare(input: &Path, filter: &str, double: bool, dir: &Path) -> f64 {
    let cli_out = dir.join(format!("cli_{filter}.csv"));
    let status = Command::new(env!("CARGO_BIN_EXE_attitude"))
        .args(["run", "--filter", filter])
        .arg(input)
        .arg("-o")
        .arg(&cli_out)
        .status()
        .unwrap();
    assert!(status.success(), "attitude run failed");
    let c_out = dir.join(format!("c_{filter}_{double}.csv"));
    let mut c = Command::new(examples().join("run_csv"));
    c.arg(input).arg(&c_out).args(["--filter", filter]);
    if double {
        c.arg("--double");
    }
    assert!(c.status().unwrap().success(), "run_csv failed");
    let (a, b) = (quaternions(&cli_out), quaternions(&c_out));
    assert_eq!(a.len(), b.len(), "{filter}: one row per input row in both");
    a.iter()
        .zip(&b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).abs()))
        .fold(0.0, f64::max)
}

fn check_log(input: &Path, what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut d = vec![];
    for filter in ["robust", "mahony", "madgwick"] {
        let d64 = compare(input, filter, true, dir.path());
        let d32 = compare(input, filter, false, dir.path());
        println!("{what}: {filter}: max |q_cli - q_c| double {d64:.3e}, float {d32:.3e}");
        d.push((filter, d64, d32));
    }
    for (filter, d64, d32) in d {
        assert!(
            d64 <= 1e-12,
            "{what}: {filter} --double differs from the CLI by {d64:e}"
        );
        if filter == "robust" {
            // The robust filter makes discrete decisions (rest, magnetic disturbance, acceptance
            // of a new field) at thresholds; in float a decision can fall on another sample than
            // in the CLI's double, which steps the estimate (on the simulated log: 1.4e-3 at the
            // row where the magnetometer is first accepted, 7.8e-6 before). Its float build is
            // checked bit for bit against the Rust f32 filter in crates/attitude-c/tests/c_api.rs;
            // here the float estimate must be the same attitude within 0.5° (a largest component
            // difference d bounds ‖q₁ − q₂‖ by 2d, so the rotation between them by 4·asin(d)).
            let angle_deg = (4.0 * d32.min(1.0).asin()).to_degrees();
            assert!(
                angle_deg <= 0.5,
                "{what}: robust (float) is {angle_deg}° from the CLI"
            );
        } else {
            assert!(
                d32 <= 1e-5,
                "{what}: {filter} (float) differs from the CLI by {d32:e}"
            );
        }
    }
}

#[test]
fn run_csv_matches_the_cli_on_a_simulated_log() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("sim.csv");
    simulated_log(&input);
    check_log(&input, "simulated log");
}

#[test]
fn run_csv_matches_the_cli_on_a_broad_trial() {
    let Some(gz) = common::broad_trial("02_undisturbed_slow_rotation_B") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(&gz).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    let input = dir.path().join("broad.csv"); // run_csv reads plain CSV
    std::fs::write(&input, text).unwrap();
    check_log(&input, "BROAD 02");
}

#[test]
fn flight_loop_tracks_the_tilt() {
    let out = Command::new(examples().join("flight_loop"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for filter in ["robust", "mahony"] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{filter}: tilt error")))
            .unwrap_or_else(|| panic!("no {filter} summary in:\n{text}"));
        println!("{line}");
        let rms: f64 = line
            .split("RMS ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            rms.is_finite() && rms < 3.0,
            "{filter}: tilt RMS {rms}° in the tutorial's loop"
        );
    }
}

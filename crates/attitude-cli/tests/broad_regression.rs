//! Accuracy regression on real data: the robust filter, Madgwick and Mahony on three BROAD
//! trials, 9D and 6D, through `attitude run` and `attitude eval`.
//! Bounds: the values measured on 2026-12-25 (this test's printout, `cargo test --release -p
//! attitude-cli --test broad_regression -- --nocapture`; the outputs are deterministic) plus
//! [`MARGIN`]: a change that makes a filter 3 % less accurate on one of them fails here (an
//! intended one updates the table, with its reason in the commit).
//! Needs the BROAD data (`../shared/data/broad` beside the workspace, or `$ATTITUDE_DATA/broad`);
//! without it the test prints a line and passes, or fails under `ATTITUDE_STRICT=1` (CI).

mod common;

use std::process::Command;

/// The relative margin of the bounds over the measured values.
const MARGIN: f64 = 1.03;

/// (total RMSE, inclination RMSE) in degrees of one filter on one trial.
fn measure(input: &std::path::Path, filter: &str, six_d: bool) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let est = dir.path().join("est.csv");
    let mut run = Command::new(env!("CARGO_BIN_EXE_attitude"));
    run.args(["run", "-f", filter])
        .arg(input)
        .arg("-o")
        .arg(&est);
    if six_d {
        run.arg("--no-mag");
    }
    let o = run.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(env!("CARGO_BIN_EXE_attitude"))
        .arg("eval")
        .arg(&est)
        .arg("--truth")
        .arg(input)
        .args(["--mode", if six_d { "6d" } else { "9d" }, "--csv"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let get = |name: &str| -> f64 {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].parse().unwrap()
    };
    (get("total_rmse_deg"), get("inclination_rmse_deg"))
}

#[test]
fn broad_accuracy_does_not_regress() {
    // (trial, filter, 6D?, total RMSE, inclination RMSE measured), degrees.
    let cases = [
        (
            "02_undisturbed_slow_rotation_B",
            "robust",
            false,
            1.115,
            0.344,
        ),
        (
            "10_undisturbed_slow_translation_A",
            "robust",
            false,
            1.923,
            0.302,
        ),
        ("24_disturbed_tapping_A", "robust", false, 1.392, 0.617),
        (
            "10_undisturbed_slow_translation_A",
            "robust",
            true,
            1.081,
            0.302,
        ),
        (
            "02_undisturbed_slow_rotation_B",
            "madgwick",
            false,
            1.766,
            0.901,
        ),
        ("24_disturbed_tapping_A", "madgwick", false, 2.118, 1.188),
        (
            "10_undisturbed_slow_translation_A",
            "madgwick",
            true,
            3.812,
            2.784,
        ),
        (
            "02_undisturbed_slow_rotation_B",
            "mahony",
            false,
            1.552,
            0.692,
        ),
        ("24_disturbed_tapping_A", "mahony", true, 3.945, 1.215),
    ];
    let mut failures = vec![];
    for (trial, filter, six_d, total, incl) in cases {
        let Some(input) = common::broad_trial(trial) else {
            return;
        };
        let (t, i) = measure(&input, filter, six_d);
        let mode = if six_d { "6d" } else { "9d" };
        println!("{trial} {filter} {mode}: total {t:.3}° (bound {:.3}), inclination {i:.3}° (bound {:.3})", total * MARGIN, incl * MARGIN);
        if t > total * MARGIN || i > incl * MARGIN {
            failures.push(format!(
                "{trial} {filter} {mode}: total {t:.3}°, inclination {i:.3}°"
            ));
        }
    }
    assert!(failures.is_empty(), "accuracy regressed: {failures:#?}");
}

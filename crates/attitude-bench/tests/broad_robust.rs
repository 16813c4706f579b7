//! BROAD regression of the core's `Robust` filter (real IMU data, optical ground truth), called
//! directly (the CLI's regression, `crates/attitude-cli/tests/broad_regression.rs`, goes through
//! `attitude run` / `eval`). 9D total and inclination RMSE over the movement phase of two trials
//! with BROAD's metric (`attitude::metrics`). The logs are read by `attitude-io` (it lives here,
//! not in the core's tests, because the core cannot depend on the reader). Bounds: the values
//! measured on 2026-12-25 (this test's printout, `cargo test --release -p attitude-bench --test
//! broad_robust -- --nocapture`, the same as `examples/broad_eval.rs`; deterministic) plus
//! [`MARGIN_DEG`]. Skipped (with a printed line) when the data is absent; a failure under
//! `ATTITUDE_STRICT=1` (CI).

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::OrientationFilter;
use attitude::metrics::{attitude_errors, AttitudeErrorStats};
use attitude_io::{InputOptions, RecordReader, SampleRows};
use std::path::PathBuf;

/// The margin of the bounds over the measured values, degrees (2–3 % of them).
const MARGIN_DEG: f64 = 0.03;

/// `ATTITUDE_STRICT` is set (to anything but empty or `0`): missing data fails the test.
fn strict() -> bool {
    std::env::var_os("ATTITUDE_STRICT").is_some_and(|v| !v.is_empty() && v != "0")
}

fn broad_dir() -> PathBuf {
    match std::env::var_os("ATTITUDE_DATA") {
        Some(d) => PathBuf::from(d).join("broad"),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/broad"),
    }
}

#[test]
fn broad_regression() {
    let dir = broad_dir();
    // (trial, measured 9D total, measured inclination), degrees.
    let cases = [
        ("02_undisturbed_slow_rotation_B", 1.115, 0.344),
        ("32_disturbed_attached_magnet_1cm", 1.425, 0.533),
    ];
    for (trial, total_deg, incl_deg) in cases {
        let path = dir.join(format!("{trial}.csv.gz"));
        if !path.is_file() {
            assert!(
                !strict(),
                "{} not found, and ATTITUDE_STRICT is set",
                path.display()
            );
            println!("broad_regression: {} not found — skipped", path.display());
            return;
        }
        let o = InputOptions::default();
        let (rows, problems) = SampleRows::read_all(&path, &o, false).unwrap();
        assert!(problems.is_empty(), "{}", problems.describe());
        let truth: Vec<_> = RecordReader::open(&path, &o)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(truth.len(), rows.len());
        let mut f = Robust::new(RobustParams::<f64>::default()).unwrap();
        let mut stats = AttitudeErrorStats::new();
        for (row, tr) in rows.iter().zip(&truth) {
            f.update(&row.sample);
            if let (Some(gt), Some(true)) = (tr.q, tr.movement) {
                stats.push(&attitude_errors(&f.attitude(), &gt));
            }
        }
        let tot = stats.total.rmse().unwrap().to_degrees();
        let inc = stats.inclination.rmse().unwrap().to_degrees();
        println!("broad_regression {trial}: total {tot:.3}°, inclination {inc:.3}°");
        assert!(tot < total_deg + MARGIN_DEG, "{trial}: total {tot}");
        assert!(inc < incl_deg + MARGIN_DEG, "{trial}: inclination {inc}");
    }
}

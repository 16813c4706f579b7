//! `--acc-range-g` and `--gyr-range-dps` (issue 28): a reading at the given full scale is
//! flagged saturated, one below it is not, and the default ranges (16 g, 2000 °/s) do not flag
//! a phone's 2 g (the robust filter's clipping detector flags the third identical reading pinned
//! there).

mod common;

use common::{lines, p, run, run_ok};

/// A level log at rest, 100 Hz: row `k` has `acc_z = 2 g` for `k` in 100..103 and a gyro x of
/// 250 °/s for `k` = 150.
fn log(path: &str) {
    let mut s = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..300 {
        let acc_z = if (100..103).contains(&k) {
            2.0 * 9.80665
        } else {
            9.81
        };
        let gyr_x = if k == 150 { 250f64.to_radians() } else { 0.0 };
        s += &format!("{},{gyr_x},0,0,0,0,{acc_z}\n", k as f64 * 0.01);
    }
    std::fs::write(path, s).unwrap();
}

/// The status column of each output row.
fn statuses(out: &str) -> Vec<String> {
    lines(out)[1..]
        .iter()
        .map(|l| l.rsplit(',').next().unwrap().to_string())
        .collect()
}

#[test]
fn the_sensor_ranges_flag_readings_at_full_scale() {
    let d = tempfile::tempdir().unwrap();
    let (input, out) = (p(d.path(), "rest.csv"), p(d.path(), "est.csv"));
    log(&input);
    for filter in ["robust", "mahony", "madgwick"] {
        run_ok(&[
            "run",
            "-f",
            filter,
            &input,
            "-o",
            &out,
            "--acc-range-g",
            "2",
            "--gyr-range-dps",
            "250",
        ]);
        let st = statuses(&out);
        for (k, s) in st.iter().enumerate() {
            let acc = s.split('|').any(|f| f == "acc_saturated");
            let gyr = s.split('|').any(|f| f == "gyr_saturated");
            assert_eq!(acc, (100..103).contains(&k), "{filter} row {k}: {s}");
            assert_eq!(gyr, k == 150, "{filter} row {k}: {s}");
        }
        // The defaults (16 g, 2000 °/s) and 0 (no check) flag no reading by the range. The
        // robust filter still finds the three identical 2 g rows pinned at one extreme
        // (`acc_clip_detection`: every pinned row after the first two), and nothing else.
        for extra in [&[][..], &["--acc-range-g", "0", "--gyr-range-dps", "0"][..]] {
            let mut args = vec!["run", "-f", filter, &input, "-o", &out];
            args.extend_from_slice(extra);
            run_ok(&args);
            let flagged: Vec<usize> = statuses(&out)
                .iter()
                .enumerate()
                .filter(|(_, s)| s.contains("saturated"))
                .map(|(k, _)| k)
                .collect();
            let want: &[usize] = if filter == "robust" { &[102] } else { &[] };
            assert_eq!(flagged, want, "{filter} {extra:?}");
        }
    }
    // A negative range is refused with a clear error.
    let o = run(&["run", &input, "-o", &out, "--acc-range-g", "-2"]);
    assert!(!o.status.success());
    assert!(
        common::stderr(&o).contains("acc_full_scale_m_s2"),
        "{}",
        common::stderr(&o)
    );
}

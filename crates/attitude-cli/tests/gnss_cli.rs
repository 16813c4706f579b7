//! GNSS and airspeed through the CLI (issue 25): `info` marks the streams, `export` writes
//! FORMAT.md's columns, `run` reads them back and accounts for every sample, and a run's
//! estimate does not change with GNSS in the input (no filter takes it yet). The real logs of
//! `../shared/testdata` (or `$ATTITUDE_TESTDATA`); counts from pyulog / pymavlink, as in
//! attitude-io's tests/gnss.rs.

mod common;
use common::{lines, p, run_ok, stderr, testdata};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn info_marks_the_gnss_stream() {
    for (rel, stream, n) in [
        ("px4/sitl_with_groundtruth.ulg", "vehicle_gps_position", 30),
        ("px4/sample-small.ulg", "vehicle_gps_position", 36),
        ("ardupilot/test.BIN", "GPS", 5),
    ] {
        let Some(f) = testdata(rel) else {
            return;
        };
        let out = stdout(&run_ok(&["info", f.to_str().unwrap()]));
        let line = out
            .lines()
            .find(|l| l.starts_with(stream))
            .unwrap_or_else(|| panic!("{rel}: no {stream} line:\n{out}"));
        assert!(line.trim_end().ends_with("gnss"), "{rel}: {line}");
        assert!(
            out.contains(&format!(
                "  gnss       {stream}[0]: {n} samples with a 3D fix"
            )),
            "{rel}:\n{out}"
        );
        assert!(out.contains("  airspeed   none"), "{rel}:\n{out}");
    }
    let Some(f) = testdata("px4/sample.ulg") else {
        return;
    };
    let out = stdout(&run_ok(&["info", f.to_str().unwrap()]));
    assert!(out.contains("  gnss       none"), "{out}");
}

#[test]
fn export_writes_format_columns_and_run_reads_them_back() {
    let Some(f) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let csv = p(d.path(), "sitl.csv");
    let e = run_ok(&["export", f.to_str().unwrap(), "-o", &csv]);
    assert!(
        stderr(&e).contains("30 of 30 GNSS samples (vehicle_gps_position[0]) written"),
        "{}",
        stderr(&e)
    );
    let l = lines(&csv);
    let header: Vec<&str> = l[0].split(',').collect();
    assert_eq!(
        header,
        [
            "t",
            "gyr_x",
            "gyr_y",
            "gyr_z",
            "acc_x",
            "acc_y",
            "acc_z",
            "mag_x",
            "mag_y",
            "mag_z",
            "vel_e",
            "vel_n",
            "vel_u",
            "vel_sigma_m_s",
            "lat_deg",
            "lon_deg",
            "alt_m",
            "gnss_delay_s"
        ]
    );
    let with_gnss: Vec<Vec<&str>> = l[1..]
        .iter()
        .map(|r| r.split(',').collect::<Vec<_>>())
        .filter(|c| !c[10].is_empty())
        .collect();
    assert_eq!(with_gnss.len(), 30, "each sample once");
    // The first 3D fix arrived at 9.536 s and was valid 110 ms before: on the first IMU row
    // at or after 9.426 s.
    let first: Vec<f64> = with_gnss[0].iter().map(|c| c.parse().unwrap()).collect();
    let t_rows: Vec<f64> = l[1..]
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    let k = t_rows.partition_point(|t| *t < 9.536 - 0.110);
    assert_eq!(first[0], t_rows[k]);
    assert_eq!(&first[13..17], &[0.25, 47.3977419, 8.5455939, 488.01]);
    assert!((first[17] - 0.110).abs() < 1e-9);
    // The rows without a sample have empty GNSS cells (FORMAT.md), not NaN.
    assert!(l[1].ends_with(",,,,,,,,"), "{}", l[1]);

    // run reads the export's GNSS columns (every sample accounted for) and the fixes aid the
    // filter (issue 26; that the log and its export take the same route, GNSS included:
    // tests/pipeline_routes.rs); without the GNSS stream (`--gnss-topic none`) the log runs as
    // with `--no-aiding`.
    let out_csv = p(d.path(), "est_csv.csv");
    let r = run_ok(&["run", &csv, "-o", &out_csv]);
    let err = stderr(&r);
    assert!(
        err.contains("GNSS 30 samples (30 with velocity): ")
            && err.contains("matched at their time of validity"),
        "{err}"
    );
    let out_log = p(d.path(), "est_log.csv");
    let out_none = p(d.path(), "est_none.csv");
    let out_noaid = p(d.path(), "est_noaid.csv");
    let r = run_ok(&["run", f.to_str().unwrap(), "-o", &out_log]);
    assert!(stderr(&r).contains("GNSS 30 samples"), "{}", stderr(&r));
    let f = f.to_str().unwrap();
    run_ok(&["run", f, "--gnss-topic", "none", "-o", &out_none]);
    run_ok(&["run", f, "--no-aiding", "-o", &out_noaid]);
    let values = |path: &str| -> Vec<String> {
        lines(path)
            .iter()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(values(&out_none), values(&out_noaid));
    assert_ne!(
        values(&out_log),
        values(&out_none),
        "the fixes aid the filter"
    );
}

#[test]
fn a_csv_without_gnss_runs_as_before() {
    let Some(f) = testdata("px4/sample.ulg") else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let csv = p(d.path(), "s.csv");
    run_ok(&["export", f.to_str().unwrap(), "-o", &csv]);
    let l = lines(&csv);
    assert_eq!(
        l[0], "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z",
        "no GNSS columns without GNSS"
    );
    let r = run_ok(&["run", &csv, "-o", &p(d.path(), "e.csv")]);
    assert!(!stderr(&r).contains("GNSS"), "{}", stderr(&r));
}

/// The heading RMSE of `attitude eval LOG ARGS` (its table's `heading` line, degrees).
fn eval_heading(log: &str, args: &[&str]) -> (f64, String) {
    let mut a = vec!["eval", log];
    a.extend_from_slice(args);
    let o = run_ok(&a);
    let out = stdout(&o);
    let line = out.lines().find(|l| l.starts_with("heading ")).unwrap();
    let rmse = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    (rmse, stderr(&o))
}

/// 9D heading against the simulator's exact truth: the World Magnetic Model's declination at
/// the log's first 3D fix (3.129° ± 0.368°, WMM2020, 2022-04-29) is the default; without a
/// declination the heading is off by about the declination.
#[test]
fn eval_scores_9d_heading_with_wmm_at_the_first_fix() {
    let Some(f) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let f = f.to_str().unwrap();
    let (wmm, err) = eval_heading(f, &[]);
    assert!(
        err.contains("declination 3.129° ± 0.368° from WMM2020 at 47.39774°, 8.54559°, 488 m (the log's first GNSS fix) on 2022-04-29"),
        "{err}"
    );
    let (none, _) = eval_heading(f, &["--declination-deg", "0"]);
    println!("sitl 9D heading RMSE: WMM {wmm:.3}°, none {none:.3}°");
    assert!(wmm <= 0.3, "heading with WMM {wmm}°");
    assert!(none > 2.5, "heading without declination {none}°");
    // A position given instead of the fix (the other hemisphere: another declination).
    let (_, err) = eval_heading(f, &["--lat-deg", "-35.36", "--lon-deg", "149.17"]);
    assert!(err.contains("(--lat-deg/--lon-deg)"), "{err}");
    // info shows the same, and says the log's parameter comes after it.
    let out = stdout(&run_ok(&["info", f]));
    assert!(
        out.contains("  declination 3.129° (± 0.368° from WMM2020"),
        "{out}"
    );
    assert!(out.contains("EKF2_MAG_DECL = 2.981°) is not used"), "{out}");
}

/// A log whose GNSS date is outside the model (test.BIN, 2017) keeps its parameter, and says
/// why.
#[test]
fn eval_falls_back_to_the_log_parameter_outside_the_model() {
    let Some(f) = testdata("ardupilot/test.BIN") else {
        return;
    };
    let (_, err) = eval_heading(f.to_str().unwrap(), &[]);
    assert!(
        err.contains("declination 11.811° from the log's parameter COMPASS_DEC")
            && err.contains("outside of model validity"),
        "{err}"
    );
    // With a date inside the model, WMM at the log's fix (Canberra: about 12°).
    let (_, err) = eval_heading(f.to_str().unwrap(), &["--date", "2025-06-01"]);
    assert!(
        err.contains("from WMM2025 at -35.36263°, 149.16530°"),
        "{err}"
    );
}

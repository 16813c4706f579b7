//! One route for every input (issue 23): a flight log and the CSV `attitude export` writes from
//! it (the same samples, each magnetometer sample on the first IMU row at or after it) give the
//! same estimate through `attitude run`, for a per-row filter and for the offline smoother,
//! whose rule for a separate magnetometer sample (on the next IMU row) is the CSV's layout.
//! The robust filter online takes a flight log's magnetometer at its own stamps instead, so
//! there the two differ (the test shows it can).

mod common;
use common::{p, run_ok, testdata};

/// The output's values without the status column (a CSV row without a magnetometer sample has
/// empty cells, which the filters flag `mag_invalid`; a flight log's IMU row has no
/// magnetometer field at all).
fn values(path: &str) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(v, _)| v).to_string())
        .collect()
}

#[test]
fn a_flight_log_and_its_csv_export_take_the_same_route() {
    let Some(log) = testdata("px4/sample-small.ulg") else {
        return;
    };
    let log = log.to_string_lossy().into_owned();
    let dir = tempfile::tempdir().unwrap();
    let csv = p(dir.path(), "export.csv");
    run_ok(&["export", &log, "-o", &csv]);
    for (name, args) in [
        ("mahony", &["-f", "mahony"][..]),
        ("madgwick-ned", &["-f", "madgwick", "--nav", "ned"][..]),
        ("offline", &["--offline"][..]),
        ("offline-6d", &["--offline", "--no-mag"][..]),
        ("robust-6d", &["--no-mag"][..]),
    ] {
        let (a, b) = (
            p(dir.path(), &format!("{name}-log.csv")),
            p(dir.path(), &format!("{name}-csv.csv")),
        );
        run_ok(&[&["run", &log, "-o", &a][..], args].concat());
        run_ok(&[&["run", &csv, "-o", &b][..], args].concat());
        let (va, vb) = (values(&a), values(&b));
        assert_eq!(
            va.len(),
            3628,
            "{name}: one row per IMU sample and the header"
        );
        assert!(va == vb, "{name}: the flight log and its CSV differ");
    }
    // Online, the robust filter updates the heading at the magnetometer's own stamps from the
    // flight log, at the IMU rows from the CSV.
    let (a, b) = (p(dir.path(), "r-log.csv"), p(dir.path(), "r-csv.csv"));
    run_ok(&["run", &log, "-o", &a]);
    run_ok(&["run", &csv, "-o", &b]);
    assert!(values(&a) != values(&b));
}

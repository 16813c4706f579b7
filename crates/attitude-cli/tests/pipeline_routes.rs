//! One route for every input (issue 23): a flight log and the CSV `attitude export` writes from
//! it (the same samples, each magnetometer sample on the first IMU row at or after it) give the
//! same estimate through `attitude run`, for a per-row filter and for the offline smoother,
//! whose rule for a separate magnetometer sample (on the next IMU row) is the CSV's layout.
//! The robust filter online takes a flight log's magnetometer at its own stamps instead, so
//! there the two differ (the test shows it can).

mod common;
use common::{p, run_ok, stderr, testdata};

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
    // `--no-aiding`: the export puts each GNSS fix on the IMU row at or after its time of
    // validity (FORMAT.md's GNSS columns), a rounding of up to one IMU interval that the fixes
    // in use would show; the route is what this compares (with the fixes: below).
    for (name, args) in [
        ("mahony", &["-f", "mahony", "--no-aiding"][..]),
        (
            "madgwick-ned",
            &["-f", "madgwick", "--nav", "ned", "--no-aiding"][..],
        ),
        ("offline", &["--offline", "--no-aiding"][..]),
        ("offline-6d", &["--offline", "--no-mag", "--no-aiding"][..]),
        ("robust-6d", &["--no-mag", "--no-aiding"][..]),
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
    // With the fixes in use both routes take every one of them, and the estimates agree to
    // within the rounding of the fixes' validity to the export's rows.
    let (a, b) = (p(dir.path(), "g-log.csv"), p(dir.path(), "g-csv.csv"));
    let ea = stderr(&run_ok(&["run", &log, "-f", "mahony", "-o", &a]));
    let eb = stderr(&run_ok(&["run", &csv, "-f", "mahony", "-o", &b]));
    for e in [&ea, &eb] {
        assert!(
            e.contains("GNSS 36 samples (36 with velocity): 34 matched"),
            "{e}"
        );
    }
    let q = |path: &str| -> Vec<[f64; 4]> {
        values(path)[1..]
            .iter()
            .map(|l| {
                let c: Vec<f64> = l
                    .split(',')
                    .skip(1)
                    .take(4)
                    .map(|x| x.parse().unwrap())
                    .collect();
                [c[0], c[1], c[2], c[3]]
            })
            .collect()
    };
    let worst = q(&a)
        .iter()
        .zip(q(&b))
        .map(|(x, y)| {
            let dot: f64 = x.iter().zip(y).map(|(u, v)| u * v).sum();
            2.0 * dot.abs().min(1.0).acos().to_degrees()
        })
        .fold(0.0, f64::max);
    assert!(worst < 0.5, "the routes differ by {worst}°"); // 0.22° measured
                                                           // Online, the robust filter updates the heading at the magnetometer's own stamps from the
                                                           // flight log, at the IMU rows from the CSV.
    let (a, b) = (p(dir.path(), "r-log.csv"), p(dir.path(), "r-csv.csv"));
    run_ok(&["run", &log, "-o", &a]);
    run_ok(&["run", &csv, "-o", &b]);
    assert!(values(&a) != values(&b));
}

//! `attitude simulate flight`: the vehicles' CSV (FORMAT.md's GNSS and airspeed columns, the
//! World Magnetic Model's field at the origin), `run` reads it, bad options are errors.

mod common;
use common::{p, run, run_ok, stderr};

fn read(path: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn every_vehicle_writes_the_format_and_run_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    for v in ["fixed-wing", "fixed-wing-turn", "multirotor", "car"] {
        let f = p(dir.path(), &format!("{v}.csv"));
        let o = run_ok(&[
            "simulate",
            "flight",
            "--vehicle",
            v,
            "--duration-s",
            "3",
            "-o",
            &f,
        ]);
        let err = stderr(&o);
        assert!(
            err.contains("WMM2025") && err.contains("declination 3.547°"),
            "{err}"
        );
        let (header, rows) = read(&f);
        let col = |n: &str| header.iter().position(|h| h == n).unwrap();
        let rate = if v == "multirotor" { 200 } else { 100 };
        assert_eq!(rows.len(), 3 * rate + 1, "{v}");
        let fixes: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| !r[col("vel_e")].is_empty())
            .collect();
        assert_eq!(fixes.len(), 31, "{v}: 10 Hz GNSS");
        for r in &fixes {
            let lat: f64 = r[col("lat_deg")].parse().unwrap();
            assert!((lat - 47.397742).abs() < 0.01, "{v}: {lat}");
            assert_eq!(r[col("gnss_delay_s")], "0.1");
            assert_eq!(r[col("vel_sigma_m_s")], "0.1");
        }
        let airspeed = rows
            .iter()
            .filter(|r| !r[col("airspeed_m_s")].is_empty())
            .count();
        assert_eq!(
            airspeed,
            if v.starts_with("fixed-wing") { 61 } else { 0 },
            "{v}"
        );
        // The field at rest or in level flight: WMM's 48.36 µT.
        let m: Vec<f64> = ["mag_x", "mag_y", "mag_z"]
            .iter()
            .map(|c| rows[0][col(c)].parse().unwrap())
            .collect();
        let norm = m.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 48.36).abs() < 3.0, "{v}: |m| = {norm}");
        let est = p(dir.path(), &format!("{v}_est.csv"));
        run_ok(&["run", &f, "--declination-deg", "3.547", "-o", &est]);
        assert_eq!(read(&est).1.len(), rows.len());
    }
}

#[test]
fn options_reach_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let f = p(dir.path(), "f.csv");
    let args = [
        "simulate",
        "flight",
        "--vehicle",
        "car",
        "--duration-s",
        "2",
        "--rate-hz",
        "50",
        "--gnss-hz",
        "5",
        "--gnss-delay-s",
        "0.2",
        "--gnss-stamp",
        "arrival",
        "--airspeed-hz",
        "10",
        "--lat-deg",
        "-33.9",
        "--lon-deg",
        "151.2",
        "--alt-m",
        "20",
        "--date",
        "2027-07-02",
        "--wind-enu-m-s",
        "1,-2,0",
        "-o",
        &f,
    ];
    let o = run_ok(&args);
    assert!(stderr(&o).contains("-33.9"), "{}", stderr(&o));
    let (header, rows) = read(&f);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    assert_eq!(rows.len(), 101);
    let fix_rows: Vec<usize> = (0..rows.len())
        .filter(|&k| !rows[k][col("vel_e")].is_empty())
        .collect();
    // 5 Hz at 50 Hz, valid at rows 0, 10, …, 100; arriving 0.2 s (10 rows) later: 10 … 100.
    assert_eq!(fix_rows, (10..=100).step_by(10).collect::<Vec<_>>());
    let lat: f64 = rows[10][col("lat_deg")].parse().unwrap();
    assert!((lat + 33.9).abs() < 1e-4);
    assert_eq!(
        rows.iter()
            .filter(|r| !r[col("airspeed_m_s")].is_empty())
            .count(),
        21
    );
    // At rest in a 2.2 m/s wind the airspeed along body x (east) is −1.
    let a: f64 = rows[0][col("airspeed_m_s")].parse().unwrap();
    assert!((a + 1.0).abs() < 1.5, "{a}");
    // No GNSS, a field given.
    run_ok(&[
        "simulate",
        "flight",
        "--vehicle",
        "fixed-wing",
        "--duration-s",
        "1",
        "--gnss-hz",
        "0",
        "--mag-enu-ut",
        "0,20,-40",
        "-o",
        &f,
    ]);
    let (header, rows) = read(&f);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    assert!(rows
        .iter()
        .all(|r| r[col("vel_e")].is_empty() && r[col("lat_deg")].is_empty()));
    let m: f64 = rows[0][col("mag_z")].parse().unwrap();
    assert!((m + 40.0).abs() < 3.0, "{m}");
}

#[test]
fn bad_options_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = p(dir.path(), "f.csv");
    let base = ["simulate", "flight", "--duration-s", "1", "-o", f.as_str()];
    for (extra, msg) in [
        (vec!["--vehicle", "boat"], "boat"),
        (
            vec!["--vehicle", "car", "--lat-deg", "10"],
            "--lat-deg and --lon-deg go together",
        ),
        (
            vec!["--vehicle", "car", "--date", "2026-02-30"],
            "YYYY-MM-DD",
        ),
        (vec!["--vehicle", "car", "--date", "2019-06-01"], "validity"),
        (
            vec!["--vehicle", "car", "--lat-deg", "95", "--lon-deg", "0"],
            "latitude",
        ),
        (
            vec![
                "--vehicle",
                "car",
                "--lat-deg",
                "95",
                "--lon-deg",
                "0",
                "--mag-enu-ut",
                "0,20,-40",
            ],
            "origin",
        ),
        (vec!["--vehicle", "car", "--gnss-hz=-1"], "gnss.rate_hz"),
        (vec!["--vehicle", "car", "--rate-hz", "nan"], "rate_hz"),
        (
            vec!["--vehicle", "car", "--wind-enu-m-s", "1,2"],
            "three values",
        ),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra.iter().copied());
        let o = run(&args);
        assert!(!o.status.success(), "{extra:?} accepted");
        assert!(stderr(&o).contains(msg), "{extra:?}: {}", stderr(&o));
    }
    assert!(!dir.path().join("f.csv").exists());
}

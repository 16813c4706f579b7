//! `attitude run` with GNSS velocity and airspeed in the input (issue 26): the aiding of the
//! specific force through the one pipeline, scored against the simulated flights' exact truth
//! (`attitude simulate flight`), against the same run with `--no-aiding`, and without any aiding
//! input (the same bytes).

mod common;
use common::{lines, p, run_ok, stderr};
use std::collections::HashMap;

/// `attitude eval EST --truth TRUTH --csv [--mode M]`: the row as name → number.
fn eval(est: &str, truth: &str, mode: &str) -> HashMap<String, f64> {
    let o = run_ok(&["eval", est, "--truth", truth, "--mode", mode, "--csv"]);
    let text = String::from_utf8(o.stdout).unwrap();
    let mut it = text.lines();
    let h: Vec<&str> = it.next().unwrap().split(',').collect();
    let v: Vec<&str> = it.last().unwrap().split(',').collect();
    h.iter()
        .zip(v)
        .filter_map(|(a, b)| Some((a.to_string(), b.parse().ok()?)))
        .collect()
}

/// The reference turn of issue 26 (20 m/s, 60 s at 0.2 rad/s, 22° of bank; 10 Hz GNSS
/// velocity with 0.1 m/s noise and 0.1 s delay; 20 Hz airspeed), shortened to 30 s straight,
/// 60 s of turn, 30 s straight as simulated.
fn turn(dir: &std::path::Path) -> String {
    let f = p(dir, "turn.csv");
    run_ok(&[
        "simulate",
        "flight",
        "--vehicle",
        "fixed-wing-turn",
        "-o",
        &f,
    ]);
    f
}

/// Rewrites `src` with the cells of `cols` emptied on the rows whose time is in `[t0, t1)`.
fn blank(src: &str, dst: &str, cols: &[&str], t0: f64, t1: f64) {
    let mut r = csv::Reader::from_path(src).unwrap();
    let h = r.headers().unwrap().clone();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| h.iter().position(|x| x == *c).unwrap())
        .collect();
    let mut w = csv::Writer::from_path(dst).unwrap();
    w.write_record(&h).unwrap();
    for rec in r.records() {
        let mut rec: Vec<String> = rec.unwrap().iter().map(String::from).collect();
        let t: f64 = rec[0].parse().unwrap();
        if (t0..t1).contains(&t) {
            for &i in &idx {
                rec[i].clear();
            }
        }
        w.write_record(&rec).unwrap();
    }
    w.flush().unwrap();
}

const GNSS_COLS: [&str; 8] = [
    "vel_e",
    "vel_n",
    "vel_u",
    "vel_sigma_m_s",
    "lat_deg",
    "lon_deg",
    "alt_m",
    "gnss_delay_s",
];

/// The closed-form coordinated turn: GNSS velocity takes the centripetal acceleration out of
/// the specific force, so the default filter keeps the vertical through the whole turn (9D and
/// 6D) where it leans by the bank angle without it; every row is accounted for, and the rows
/// say what the aiding did.
#[test]
fn gnss_keeps_the_vertical_through_a_coordinated_turn() {
    let dir = tempfile::tempdir().unwrap();
    let truth = turn(dir.path());
    let est = p(dir.path(), "est.csv");
    let plain = p(dir.path(), "plain.csv");
    let o = run_ok(&["run", &truth, "--declination-deg", "3.547", "-o", &est]);
    let err = stderr(&o);
    assert!(
        err.contains("1201 samples (1201 with velocity)")
            && err.contains("matched at their time of validity"),
        "{err}"
    );
    run_ok(&[
        "run",
        &truth,
        "--declination-deg",
        "3.547",
        "--no-aiding",
        "-o",
        &plain,
    ]);
    let aided = eval(&est, &truth, "9d");
    let unaided = eval(&plain, &truth, "9d");
    // Without aiding the filter follows the specific force towards the bank angle (22°).
    assert!(unaided["inclination_max_deg"] > 15.0, "{unaided:?}");
    assert!(aided["inclination_rmse_deg"] < 0.4, "{aided:?}");
    assert!(aided["inclination_max_deg"] < 2.0, "{aided:?}");
    assert!(aided["total_rmse_deg"] < 0.5, "{aided:?}");
    // 6D: the yaw between the filter's frame and ENU comes from the turn itself.
    let est6 = p(dir.path(), "est6.csv");
    run_ok(&["run", &truth, "--no-mag", "-o", &est6]);
    let six = eval(&est6, &truth, "6d");
    assert!(six["inclination_rmse_deg"] < 0.5, "{six:?}");
    // One row per input row; after the first fixes every row is corrected (`gnss`), and the
    // status text still starts with the filter's own flags.
    let rows = lines(&est);
    let input_rows = lines(&truth).len();
    assert_eq!(rows.len(), input_rows);
    let aided_rows = rows[1..]
        .iter()
        .filter(|l| l.ends_with("|gnss") || l.contains("|gnss|"))
        .count();
    assert!(
        aided_rows > (input_rows - 1) * 9 / 10,
        "{aided_rows} of {input_rows}"
    );
    assert!(rows[1..]
        .iter()
        .all(|l| l.rsplit(',').next().unwrap().starts_with("gyr")));
}

/// An outage in the middle of the turn: the rows say so (`gnss_stale`), airspeed takes over
/// the centripetal term (the fixed-wing flies with it), and once the fixes return the vertical
/// comes back; without airspeed as well the outage is as bad as no aiding at most, and the rest
/// of the flight keeps its gain.
#[test]
fn a_gnss_outage_in_a_turn_is_flagged_and_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let truth = turn(dir.path());
    let outage = p(dir.path(), "outage.csv");
    blank(&truth, &outage, &GNSS_COLS, 50.0, 65.0);
    let est = p(dir.path(), "est.csv");
    let o = run_ok(&["run", &outage, "--declination-deg", "3.547", "-o", &est]);
    let err = stderr(&o);
    assert!(err.contains("with a stale GNSS reference"), "{err}");
    let rows = lines(&est);
    let stale: Vec<f64> = rows[1..]
        .iter()
        .filter(|l| l.contains("gnss_stale"))
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    // Stale from about max_age_s (1 s) after the last fix until the first new reference.
    assert!(!stale.is_empty());
    assert!(
        stale.iter().all(|&t| (50.0..67.0).contains(&t)),
        "{stale:?}"
    );
    let airspeed_rows = rows[1..].iter().filter(|l| l.contains("|airspeed")).count();
    assert!(airspeed_rows > 1000, "{airspeed_rows}");
    let with_airspeed = eval(&est, &truth, "9d");
    assert!(
        with_airspeed["inclination_rmse_deg"] < 1.5,
        "{with_airspeed:?}"
    );
    assert!(
        with_airspeed["inclination_final_deg"] < 0.5,
        "{with_airspeed:?}"
    );

    // No airspeed either: during the outage the filter is on its own.
    let bare = p(dir.path(), "bare.csv");
    let both = p(dir.path(), "both.csv");
    blank(&truth, &bare, &["airspeed_m_s"], 0.0, 1e9);
    blank(&bare, &both, &GNSS_COLS, 50.0, 65.0);
    let est2 = p(dir.path(), "est2.csv");
    let plain = p(dir.path(), "plain.csv");
    run_ok(&["run", &both, "--declination-deg", "3.547", "-o", &est2]);
    run_ok(&[
        "run",
        &both,
        "--declination-deg",
        "3.547",
        "--no-aiding",
        "-o",
        &plain,
    ]);
    let aided = eval(&est2, &truth, "9d");
    let unaided = eval(&plain, &truth, "9d");
    assert!(
        aided["inclination_rmse_deg"] < 0.5 * unaided["inclination_rmse_deg"],
        "{aided:?} vs {unaided:?}"
    );
    assert!(aided["inclination_final_deg"] < 0.5, "{aided:?}");
}

/// A log whose GNSS and airspeed columns are there but empty runs exactly as with
/// `--no-aiding`, for every filter, online and offline: the stage is in the route but changes
/// no bit.
#[test]
fn without_aiding_samples_every_filter_writes_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let full = p(dir.path(), "car.csv");
    run_ok(&[
        "simulate",
        "flight",
        "--vehicle",
        "car",
        "--duration-s",
        "20",
        "-o",
        &full,
    ]);
    let f = p(dir.path(), "bare.csv");
    let mut cols = GNSS_COLS.to_vec();
    cols.push("airspeed_m_s");
    blank(&full, &f, &cols, f64::NEG_INFINITY, f64::INFINITY);
    let runs: [&[&str]; 4] = [
        &["-f", "robust"],
        &["-f", "mahony"],
        &["-f", "madgwick"],
        &["--offline"],
    ];
    for args in runs {
        let a = p(dir.path(), "a.csv");
        let b = p(dir.path(), "b.csv");
        let mut with = vec!["run", f.as_str(), "-o", a.as_str()];
        with.extend_from_slice(args);
        run_ok(&with);
        let mut without = vec!["run", f.as_str(), "--no-aiding", "-o", b.as_str()];
        without.extend_from_slice(args);
        run_ok(&without);
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{args:?}"
        );
    }
}

/// Offline, the GNSS velocity is a measurement of the smoother's velocity state: the turn's
/// inclination within 0.3° RMS (9D and 6D), where the smoother without it leans in the turn.
#[test]
fn offline_gnss_velocity_holds_the_vertical_through_the_turn() {
    let dir = tempfile::tempdir().unwrap();
    let truth = turn(dir.path());
    let modes: [(&str, &[&str]); 2] = [
        ("9d", &["--declination-deg", "3.547"]),
        ("6d", &["--no-mag"]),
    ];
    for (mode, args) in modes {
        let a = p(dir.path(), &format!("{mode}_a.csv"));
        let b = p(dir.path(), &format!("{mode}_b.csv"));
        let mut with = vec!["run", truth.as_str(), "--offline", "-o", a.as_str()];
        with.extend_from_slice(args);
        run_ok(&with);
        let mut without = with.clone();
        without[4] = b.as_str();
        without.push("--no-aiding");
        run_ok(&without);
        let aided = eval(&a, &truth, mode);
        let unaided = eval(&b, &truth, mode);
        assert!(aided["inclination_rmse_deg"] < 0.3, "{mode}: {aided:?}");
        assert!(
            unaided["inclination_rmse_deg"] > 2.0 * aided["inclination_rmse_deg"],
            "{mode}: {aided:?} vs {unaided:?}"
        );
        assert_eq!(lines(&a).len(), lines(&truth).len());
    }
}

/// Mahony and Madgwick take the corrected specific force too: in the turn they no longer lean
/// by the bank angle.
#[test]
fn the_per_row_filters_are_aided_as_well() {
    let dir = tempfile::tempdir().unwrap();
    let truth = turn(dir.path());
    for filter in ["mahony", "madgwick"] {
        let a = p(dir.path(), &format!("{filter}_a.csv"));
        let b = p(dir.path(), &format!("{filter}_b.csv"));
        run_ok(&[
            "run",
            "-f",
            filter,
            &truth,
            "--declination-deg",
            "3.547",
            "-o",
            &a,
        ]);
        run_ok(&[
            "run",
            "-f",
            filter,
            &truth,
            "--declination-deg",
            "3.547",
            "--no-aiding",
            "-o",
            &b,
        ]);
        let aided = eval(&a, &truth, "9d");
        let unaided = eval(&b, &truth, "9d");
        assert!(
            aided["inclination_rmse_deg"] < 0.25 * unaided["inclination_rmse_deg"],
            "{filter}: {aided:?} vs {unaided:?}"
        );
    }
}

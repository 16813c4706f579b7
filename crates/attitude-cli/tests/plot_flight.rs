//! The simulated flight's CSV has the format's columns; plots are written. (The flights' own
//! consistency is tested in the core: `crates/attitude/tests/sim_flight.rs`.)

use attitude::rotation::{quat_to_wxyz, EulerZyx};
use attitude::sim::flight::{simulate_flight, FlightConfig};
use attitude::{Quat, Vec3};
use attitude_cli::cli::GnssStamp;
use attitude_cli::cmd::simulate::{write_flight_csv, GnssCells, FLIGHT_CSV_HEADER as CSV_HEADER};
use attitude_cli::plot::{plot_attitude, Track};
use nalgebra::Quaternion;

#[test]
fn csv_has_the_format_columns_at_full_precision() {
    let cfg = FlightConfig {
        duration_s: 1.0,
        ..FlightConfig::default()
    };
    let samples = simulate_flight(&cfg);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flight.csv");
    let cells = |stamp, positions| GnssCells { stamp, positions };
    let late = write_flight_csv(&samples, &path, cells(GnssStamp::Validity, true)).unwrap();
    assert_eq!(late, 0);
    let mut r = csv::Reader::from_path(&path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, CSV_HEADER);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), samples.len());
    let s = &samples[37];
    let row = &rows[37];
    let val = |i: usize| row[i].parse::<f64>().unwrap();
    assert_eq!(val(0), s.t_s);
    assert_eq!(val(col("gyr_x")), s.gyr_rad_s.x);
    assert_eq!(val(col("acc_z")), s.acc_m_s2.z);
    assert_eq!(val(col("mag_y")), s.mag_ut.y);
    assert_eq!(
        [
            val(col("q_w")),
            val(col("q_x")),
            val(col("q_y")),
            val(col("q_z"))
        ],
        quat_to_wxyz(&s.q_nav_body_true)
    );
    assert_eq!(val(col("dth_z")), s.dtheta_rad.z);
    // GNSS (10 Hz at 200 Hz: every 20th row), on the rows of its time of validity, empty
    // elsewhere; the multirotor has no airspeed.
    for (k, (s, row)) in samples.iter().zip(&rows).enumerate() {
        assert_eq!(s.gnss.is_some(), k % 20 == 0, "row {k}");
        assert!(row[col("airspeed_m_s")].is_empty());
        match s.gnss {
            Some(g) => {
                assert_eq!(row[col("vel_n")].parse::<f64>().unwrap(), g.vel_enu_m_s.y);
                assert_eq!(row[col("lat_deg")].parse::<f64>().unwrap(), g.pos.lat_deg);
                assert_eq!(row[col("gnss_delay_s")].parse::<f64>().unwrap(), 0.1);
                assert_eq!(
                    row[col("vel_sigma_m_s")].parse::<f64>().unwrap(),
                    g.vel_sigma_m_s
                );
            }
            None => {
                for c in ["vel_e", "vel_u", "lat_deg", "alt_m", "gnss_delay_s"] {
                    assert!(row[col(c)].is_empty(), "row {k} {c}");
                }
            }
        }
    }
    // At arrival: 0.1 s (20 rows) later; the last sample (valid at 1.0 s) arrives after the
    // end and is not written (counted). Without positions: velocity only.
    write_flight_csv(&samples, &path, cells(GnssStamp::Arrival, false)).unwrap();
    let rows: Vec<csv::StringRecord> = csv::Reader::from_path(&path)
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect();
    let with_gnss: Vec<usize> = (0..rows.len())
        .filter(|&k| !rows[k][col("vel_e")].is_empty())
        .collect();
    assert_eq!(with_gnss, (20..=200).step_by(20).collect::<Vec<_>>());
    assert_eq!(
        rows[40][col("vel_e")].parse::<f64>().unwrap(),
        samples[20].gnss.unwrap().vel_enu_m_s.x
    );
    assert!(rows.iter().all(|r| r[col("lat_deg")].is_empty()));
    assert_eq!(
        write_flight_csv(&samples, &path, cells(GnssStamp::Arrival, true)).unwrap(),
        1
    );
    // An unwritable path is an error.
    let bad = dir.path().join("no/such/dir/x.csv");
    assert!(write_flight_csv(&samples, &bad, cells(GnssStamp::Validity, true)).is_err());
}

fn tracks(duration_s: f64) -> (Track, Track) {
    let cfg = FlightConfig {
        duration_s,
        ..FlightConfig::default()
    };
    let samples = simulate_flight(&cfg);
    let truth = Track {
        name: "truth".into(),
        t_s: samples.iter().map(|s| s.t_s).collect(),
        q_nav_body: samples.iter().map(|s| s.q_nav_body_true).collect(),
    };
    let mut q = samples[0].q_nav_body_true;
    let mut est = vec![q];
    for s in &samples[1..] {
        q *= attitude::rotation::quat_from_rotvec(&s.dtheta_rad);
        est.push(q);
    }
    let est = Track {
        name: "gyro".into(),
        t_s: truth.t_s.clone(),
        q_nav_body: est,
    };
    (truth, est)
}

#[test]
fn plots_a_short_flight_as_png_and_svg() {
    let (truth, est) = tracks(20.0);
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("a.png");
    let svg = dir.path().join("a.SVG");
    plot_attitude(
        Some(&truth),
        std::slice::from_ref(&est),
        &png,
        "short flight",
    )
    .unwrap();
    plot_attitude(
        Some(&truth),
        std::slice::from_ref(&est),
        &svg,
        "short flight",
    )
    .unwrap();
    let png_bytes = std::fs::read(&png).unwrap();
    assert!(png_bytes.len() > 10_000);
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.contains("<svg") && svg_text.contains("short flight"));
    // Without truth: three panels, still fine.
    plot_attitude(None, &[est], &dir.path().join("b.png"), "no truth").unwrap();
}

#[test]
fn plot_handles_missing_truth_and_many_estimates() {
    let (mut truth, est) = tracks(10.0);
    // A missing stretch of truth (NaN quaternions) and a NaN estimate sample.
    let nan = Quat::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    for q in &mut truth.q_nav_body[300..500] {
        *q = nan;
    }
    let mut many = Vec::new();
    for i in 0..12 {
        let mut e = est.clone();
        e.name = format!("estimate {i}");
        e.q_nav_body[100 + i] = nan;
        // Spread the tracks apart a little.
        let off = Quat::from_axis_angle(&Vec3::z_axis(), 0.02 * i as f64);
        for q in &mut e.q_nav_body {
            *q *= off;
        }
        many.push(e);
    }
    let dir = tempfile::tempdir().unwrap();
    plot_attitude(Some(&truth), &many, &dir.path().join("m.png"), "many").unwrap();
}

#[test]
fn plot_rejects_bad_input_with_errors() {
    let (truth, est) = tracks(1.0);
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    assert!(plot_attitude(Some(&truth), &[], &dir.path().join("x.jpg"), "t").is_err());
    assert!(plot_attitude(Some(&truth), &[], &dir.path().join("noext"), "t").is_err());
    let mut short = est.clone();
    short.t_s.pop();
    assert!(plot_attitude(Some(&truth), &[short], &png, "t").is_err());
    assert!(plot_attitude(None, &[], &png, "t").is_err());
    let empty = Track {
        name: "e".into(),
        t_s: vec![],
        q_nav_body: vec![],
    };
    assert!(plot_attitude(Some(&empty), std::slice::from_ref(&empty), &png, "t").is_err());
    let mut backwards = truth.clone();
    backwards.t_s.reverse();
    assert!(plot_attitude(Some(&backwards), std::slice::from_ref(&est), &png, "t").is_err());
    let all_nan_t = Track {
        name: "n".into(),
        t_s: vec![f64::NAN; 3],
        q_nav_body: vec![Quat::identity(); 3],
    };
    assert!(plot_attitude(None, &[all_nan_t], &png, "t").is_err());
    assert!(plot_attitude(
        Some(&truth),
        &[est],
        &dir.path().join("no/such/dir/x.png"),
        "t"
    )
    .is_err());
}

#[test]
fn a_million_samples_plot_quickly() {
    // 10⁶ samples take about 0.8 s in a release build; unoptimized, a smaller track keeps the suite
    // quick while exercising the same decimation path.
    let n = if cfg!(debug_assertions) {
        200_000
    } else {
        1_000_000
    };
    let t_s: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let q_nav_body: Vec<Quat<f64>> = t_s
        .iter()
        .map(|&t| EulerZyx::new(0.3 * (0.5 * t).sin(), 0.1 * t.cos(), 0.4 * t).to_quat())
        .collect();
    let truth = Track {
        name: "truth".into(),
        t_s: t_s.clone(),
        q_nav_body: q_nav_body.clone(),
    };
    let est = Track {
        name: "est".into(),
        t_s,
        q_nav_body: q_nav_body
            .iter()
            .map(|q| q * Quat::from_axis_angle(&Vec3::x_axis(), 0.01))
            .collect(),
    };
    let dir = tempfile::tempdir().unwrap();
    let start = std::time::Instant::now();
    plot_attitude(Some(&truth), &[est], &dir.path().join("big.svg"), "1e6").unwrap();
    let elapsed = start.elapsed();
    eprintln!("{n} samples (two tracks) → SVG in {elapsed:?}");
    let size = std::fs::metadata(dir.path().join("big.svg")).unwrap().len();
    assert!(size < 5_000_000, "decimated SVG is {size} bytes");
}

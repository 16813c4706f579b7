//! GNSS and airspeed in every front end (issue 25): the flight-log readers on the real logs of
//! `../shared/testdata` (or `$ATTITUDE_TESTDATA`; absent: skipped, a failure under
//! `ATTITUDE_STRICT=1`), a ROS 2 bag written here, FORMAT.md's CSV columns, and the pipeline's
//! time order (GNSS at its arrival, carrying its time of validity).
//!
//! The expected values of the real logs were read with independent tools, not this project's
//! readers: pyulog 1.2 (`ULog(f).data_list`, topic `vehicle_gps_position`: `fix_type`,
//! `timestamp`, `lat`, `lon`, `alt_ellipsoid`, `vel_*_m_s`, `s_variance_m_s`, `time_utc_usec`;
//! `initial_parameters['EKF2_GPS_DELAY']`) and pymavlink 2.4 (`mavutil.mavlink_connection(
//! 'test.BIN').recv_match(type=['GPS', 'GPA', 'PARM'])`).

use attitude::Vec3;
use attitude_io::log::{Event as LogEvent, FlightLog, LogOptions};
use attitude_io::pipeline::{Event, Input};
use attitude_io::{Group, InputOptions, ProblemKind, RecordReader};
use std::path::Path;

mod support;
use support::bag::{gnss_fix, write_gnss_bag};
use support::data::testdata;

fn open(p: &Path, o: &LogOptions) -> FlightLog {
    FlightLog::open(p, o).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Every GNSS event of an input, in the order the pipeline gives them, with the time of the
/// IMU event before each.
fn gnss_after_imu(input: Input) -> Vec<(f64, attitude_io::log::GnssRow)> {
    let mut last_imu = f64::NEG_INFINITY;
    let mut out = vec![];
    for ev in input {
        match ev.unwrap() {
            Event::Imu(e) => last_imu = e.t_s,
            Event::Gnss(g) => out.push((last_imu, g)),
            _ => {}
        }
    }
    out
}

#[test]
fn px4_sitl_vehicle_gps_position_3d_fixes_only() {
    let Some(p) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let log = open(&p, &LogOptions::default());
    assert_eq!(log.gnss_source.as_deref(), Some("vehicle_gps_position[0]"));
    // pyulog: 190 messages, 30 with fix_type ≥ 3 (the others are not samples).
    assert_eq!(log.gnss.len(), 30);
    assert!(log
        .notes
        .iter()
        .any(|n| n.contains("30 samples with a 3D fix, 160 without")));
    let g = &log.gnss[0];
    // timestamp_sample is not logged: arrival = timestamp 9.536 s, valid EKF2_GPS_DELAY =
    // 110 ms before.
    assert!(close(g.t_arrival_s, 9.536, 1e-9), "{g:?}");
    assert!(close(g.delay_s(), 0.110, 1e-9), "{g:?}");
    let pos = g.pos.unwrap();
    assert!(close(pos.lat_deg, 47.3977419, 1e-9) && close(pos.lon_deg, 8.5455939, 1e-9));
    assert!(
        close(pos.alt_m, 488.010, 1e-6),
        "alt_ellipsoid mm → m: {pos:?}"
    );
    assert_eq!(g.vel_enu_m_s, Some(Vec3::zeros()));
    assert_eq!(g.vel_sigma_m_s, Some(0.25));
    // time_utc_usec 1651221936482000 of the first 3D fix.
    assert!(close(
        log.gnss_date_unix_s.unwrap(),
        1_651_221_936.482,
        1e-6
    ));
    assert_eq!(log.first_fix().unwrap(), g);
    for w in log.gnss.windows(2) {
        assert!(w[1].t_s > w[0].t_s);
    }
    let role = |name: &str| {
        log.streams
            .iter()
            .find(|s| s.name == name && s.instance == 0)
            .and_then(|s| s.role)
    };
    assert_eq!(role("vehicle_gps_position"), Some("gnss"));
    assert_eq!(role("sensor_gps"), None);

    // sensor_gps chosen: 11 messages, 2 with a 3D fix (pyulog); a delay given.
    let o = LogOptions {
        gnss_topic: Some("sensor_gps".into()),
        gnss_delay_s: Some(0.2),
        ..LogOptions::default()
    };
    let l2 = open(&p, &o);
    assert_eq!(l2.gnss.len(), 2);
    assert!(close(l2.gnss[0].t_arrival_s, 10.004, 1e-9));
    assert!(close(l2.gnss[0].delay_s(), 0.2, 1e-9));
    // None, a bad topic, a bad delay.
    let none = LogOptions {
        gnss_topic: Some("none".into()),
        ..LogOptions::default()
    };
    let l3 = open(&p, &none);
    assert!(l3.gnss.is_empty() && l3.gnss_source.is_none());
    assert_eq!(l3.imu, log.imu, "GNSS does not change the IMU rows");
    let bad = LogOptions {
        gnss_topic: Some("gps".into()),
        ..LogOptions::default()
    };
    assert!(FlightLog::open(&p, &bad).is_err());
    for d in [-0.1, f64::NAN, 20.0] {
        let o = LogOptions {
            gnss_delay_s: Some(d),
            ..LogOptions::default()
        };
        let e = FlightLog::open(&p, &o).unwrap_err().to_string();
        assert!(e.contains("GNSS delay"), "{e}");
    }
}

#[test]
fn px4_small_velocity_ned_to_enu() {
    let Some(p) = testdata("px4/sample-small.ulg") else {
        return;
    };
    let log = open(&p, &LogOptions::default());
    // pyulog: 36 vehicle_gps_position messages, all with fix_type ≥ 3; timestamp_sample is
    // logged but 0, so the arrival is timestamp.
    assert_eq!(log.gnss.len(), 36);
    let g = &log.gnss[0];
    assert!(close(g.t_arrival_s, 3025.213566, 1e-9), "{g:?}");
    // vel_n 0.010, vel_e −0.009, vel_d −0.007 (float32) → ENU (−0.009, 0.010, 0.007).
    let v = g.vel_enu_m_s.unwrap();
    assert!(close(v.x, -0.009, 1e-6) && close(v.y, 0.010, 1e-6) && close(v.z, 0.007, 1e-6));
    let pos = g.pos.unwrap();
    assert!(close(pos.lat_deg, 20.0381115, 1e-9) && close(pos.lon_deg, 110.3144552, 1e-9));
    assert!(close(pos.alt_m, -3.734, 1e-9));
    assert!(log.airspeed.is_empty() && log.airspeed_source.is_none());
}

#[test]
fn px4_sample_has_no_gnss() {
    let Some(p) = testdata("px4/sample.ulg") else {
        return;
    };
    let log = open(&p, &LogOptions::default());
    assert!(log.gnss.is_empty() && log.gnss_source.is_none() && log.first_fix().is_none());
    // The events are the IMU and magnetometer rows alone.
    assert_eq!(log.events().len(), log.imu.len() + log.mag.len());
}

#[test]
fn dataflash_gps_with_gpa() {
    let Some(p) = testdata("ardupilot/test.BIN") else {
        return;
    };
    let log = open(&p, &LogOptions::default());
    assert_eq!(log.gnss_source.as_deref(), Some("GPS[0]"));
    // pymavlink: 5 GPS records, Status 3.
    assert_eq!(log.gnss.len(), 5);
    let g = &log.gnss[0];
    // GPA.SMS = 81855 ms is the arrival; GPS_DELAY_MS is 0, EK2_GPS_DELAY = 220 ms.
    assert!(close(g.t_arrival_s, 81.855, 1e-9), "{g:?}");
    assert!(close(g.delay_s(), 0.220, 1e-9), "{g:?}");
    // Spd 0.2 m/s along GCrs 36.8699°, VZ 0.35 m/s down.
    let v = g.vel_enu_m_s.unwrap();
    assert!(close(v.x, 0.12, 1e-6) && close(v.y, 0.16, 1e-6) && close(v.z, -0.35, 1e-6));
    assert!(close(g.vel_sigma_m_s.unwrap(), 0.51, 1e-6));
    let pos = g.pos.unwrap();
    assert!(close(pos.lat_deg, -35.3626277, 1e-9) && close(pos.lon_deg, 149.1653034, 1e-9));
    assert!(close(pos.alt_m, 588.82, 1e-4));
    // GWk 1973, GMS 6448000: GPS epoch + 1973 weeks + 6448 s.
    assert!(close(
        log.gnss_date_unix_s.unwrap(),
        315_964_800.0 + 1973.0 * 604_800.0 + 6448.0,
        1e-6
    ));
    let gps = log.streams.iter().find(|s| s.name == "GPS").unwrap();
    assert_eq!(gps.role, Some("gnss"));
}

#[test]
fn flight_log_events_deliver_gnss_at_arrival_in_time_order() {
    let Some(p) = testdata("px4/sitl_with_groundtruth.ulg") else {
        return;
    };
    let log = open(&p, &LogOptions::default());
    let ev = log.events();
    assert_eq!(
        ev.len(),
        log.imu.len() + log.mag.len() + log.gnss.len() + log.airspeed.len(),
        "every sample an event"
    );
    let t = |e: &LogEvent| match *e {
        LogEvent::Imu(i) => log.imu[i].t_s,
        LogEvent::Mag(i) => log.mag[i].t_s,
        LogEvent::Gnss(i) => log.gnss[i].t_arrival_s,
        LogEvent::Airspeed(i) => log.airspeed[i].t_s,
    };
    for w in ev.windows(2) {
        assert!(t(&w[0]) <= t(&w[1]), "{w:?}");
    }
    // Through the pipeline's input: each GNSS sample after the IMU rows up to its arrival,
    // before the next one.
    let got = gnss_after_imu(Input::from_flight_log(log.clone()));
    assert_eq!(got.len(), 30);
    for (t_imu, g) in &got {
        assert!(*t_imu <= g.t_arrival_s, "{t_imu} {g:?}");
        let next = log.imu.iter().find(|r| r.t_s > *t_imu).unwrap();
        assert!(next.t_s > g.t_arrival_s, "delivered late: {t_imu} {g:?}");
        assert!(g.t_s < g.t_arrival_s);
    }
}

#[test]
fn ros2_navsatfix_and_velocity_topics() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("g.mcap");
    write_gnss_bag(&p);
    // NavSatFix alone (no velocity topic chosen): 9 of 10 (message 3 has no fix).
    let log = open(&p, &LogOptions::default());
    assert_eq!(log.gnss_source.as_deref(), Some("/fix"));
    assert_eq!(log.gnss.len(), 9);
    assert!(log.gnss.iter().all(|g| g.vel_enu_m_s.is_none()));
    assert!(log
        .notes
        .iter()
        .any(|n| n.contains("1 sensor_msgs/msg/NavSatFix")));
    // Header stamp = time of validity, no delay by default.
    let (t4, p4, _) = gnss_fix(4);
    let g = log.gnss.iter().find(|g| close(g.t_s, t4, 1e-9)).unwrap();
    assert_eq!(g.delay_s(), 0.0);
    let pos = g.pos.unwrap();
    assert_eq!([pos.lat_deg, pos.lon_deg, pos.alt_m], p4);
    assert!(!log.gnss.iter().any(|g| close(g.t_s, gnss_fix(3).0, 1e-9)));

    // With --vel-topic: the velocity joins its fix (one sample per stamp); message 3's
    // velocity is a sample without position.
    for (topic, sigma) in [("/vel", None), ("/vel_cov", Some(0.3))] {
        let o = LogOptions {
            vel_topic: Some(topic.into()),
            gnss_delay_s: Some(0.05),
            ..LogOptions::default()
        };
        let log = open(&p, &o);
        assert_eq!(log.gnss.len(), 10, "{topic}");
        assert_eq!(
            log.gnss_source.as_deref(),
            Some(&*format!("/fix + {topic}"))
        );
        for (k, g) in log.gnss.iter().enumerate() {
            let (t, pk, v) = gnss_fix(k as u64);
            assert!(close(g.t_s, t, 1e-9) && close(g.delay_s(), 0.05, 1e-9));
            assert_eq!(g.vel_enu_m_s, Some(Vec3::new(v[0], v[1], v[2])));
            assert_eq!(
                g.pos.map(|p| [p.lat_deg, p.lon_deg, p.alt_m]),
                (k != 3).then_some(pk)
            );
            match sigma {
                Some(s) => assert!(close(g.vel_sigma_m_s.unwrap(), s, 1e-12)),
                None => assert_eq!(g.vel_sigma_m_s, None),
            }
        }
        let role = |n: &str| log.streams.iter().find(|s| s.name == n).unwrap().role;
        assert_eq!((role("/fix"), role(topic)), (Some("gnss"), Some("gnss")));
    }
    let bad = LogOptions {
        vel_topic: Some("/nothing".into()),
        ..LogOptions::default()
    };
    assert!(FlightLog::open(&p, &bad).is_err());
}

const FORMAT_HDR: &str = "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,vel_e,vel_n,vel_u,\
                          vel_sigma_m_s,lat_deg,lon_deg,alt_m,airspeed_m_s";

#[test]
fn csv_format_columns_empty_nan_and_partial_cells() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("g.csv");
    std::fs::write(
        &f,
        format!(
            "{FORMAT_HDR}\n\
             0.00,0,0,0,0,0,9.8,1,2,3,0.4,47.5,8.5,500,12\n\
             0.01,0,0,0,0,0,9.8,,,,,,,,\n\
             0.02,0,0,0,0,0,9.8,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n\
             0.03,0,0,0,0,0,9.8,1,,3,,47.5,8.5,500,\n\
             0.04,0,0,0,0,0,9.8,,,,,95,8.5,500,x\n"
        ),
    )
    .unwrap();
    let rows: Vec<_> = RecordReader::open(&f, &InputOptions::default())
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(rows[0].vel_enu_m_s, Some(Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(rows[0].vel_sigma_m_s, Some(0.4));
    let p = rows[0].pos.unwrap();
    assert_eq!([p.lat_deg, p.lon_deg, p.alt_m], [47.5, 8.5, 500.0]);
    assert_eq!(rows[0].airspeed_m_s, Some(12.0));
    assert!(rows[0].problems.is_empty());
    // Empty and NaN: no sample, no problem.
    for r in &rows[1..3] {
        assert!(r.vel_enu_m_s.is_none() && r.pos.is_none() && r.airspeed_m_s.is_none());
        assert!(r.problems.is_empty(), "{:?}", r.problems);
    }
    // A partial velocity: missing and flagged; the position of that row is a sample.
    assert!(rows[3].vel_enu_m_s.is_none() && rows[3].pos.is_some());
    let kinds: Vec<_> = rows[3].problems.iter().map(|p| p.kind()).collect();
    assert_eq!(kinds, vec![ProblemKind::CellInvalid(Group::Vel)]);
    // A latitude past 90° and a text airspeed: missing and flagged, the IMU row still good.
    let kinds: Vec<_> = rows[4].problems.iter().map(|p| p.kind()).collect();
    assert_eq!(
        kinds,
        vec![
            ProblemKind::CellInvalid(Group::Pos),
            ProblemKind::CellInvalid(Group::Airspeed)
        ]
    );
    assert_eq!(rows[4].row_status(), attitude_io::RowStatus::Ok);
    assert_eq!(ProblemKind::CellInvalid(Group::Vel).as_str(), "vel_invalid");
}

#[test]
fn csv_column_options_and_delay() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("o.csv");
    // Other names and order; a gnss_delay_s column on the first sample only.
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,ve,vn,vu,lat,lon,h,tas,gnss_delay_s\n");
    for k in 0..50 {
        let t = k as f64 * 0.01;
        let gnss = if k % 10 == 0 {
            format!("{k},1,0,47.1,8.2,400,")
        } else {
            ",,,,,,".to_string()
        };
        let delay = if k == 0 { "0.105" } else { "" };
        text += &format!(
            "{t},0,0,0,0,0,9.8,{gnss}{}{delay}\n",
            if k == 7 { "20.5," } else { "," }
        );
    }
    std::fs::write(&f, text).unwrap();
    let csv = InputOptions {
        col_gyr: Some("gx,gy,gz".into()),
        col_acc: Some("ax,ay,az".into()),
        col_vel: Some("ve,vn,vu".into()),
        col_pos: Some("lat,lon,h".into()),
        col_airspeed: Some("tas".into()),
        ..InputOptions::default()
    };
    let logs = LogOptions {
        gnss_delay_s: Some(0.03),
        ..LogOptions::default()
    };
    let input = Input::open(&f, &csv, &logs).unwrap();
    let mut airspeed = vec![];
    let mut gnss = vec![];
    let mut last_imu = f64::NEG_INFINITY;
    let mut n_imu = 0;
    for ev in input {
        match ev.unwrap() {
            Event::Imu(e) => {
                last_imu = e.t_s;
                n_imu += 1;
            }
            Event::Airspeed(a) => airspeed.push(a),
            Event::Gnss(g) => gnss.push((last_imu, g)),
            e => panic!("{e:?}"),
        }
    }
    assert_eq!(n_imu, 50);
    assert_eq!(airspeed.len(), 1);
    assert!(close(airspeed[0].t_s, 0.07, 1e-12) && airspeed[0].airspeed_m_s == 20.5);
    assert_eq!(gnss.len(), 5);
    for (k, (t_imu, g)) in gnss.iter().enumerate() {
        assert!(close(g.t_s, k as f64 * 0.1, 1e-12));
        assert_eq!(g.vel_enu_m_s, Some(Vec3::new((k * 10) as f64, 1.0, 0.0)));
        assert_eq!(g.pos.unwrap().alt_m, 400.0);
        // The row's delay cell where it has one, else --gnss-delay-s.
        let delay = if k == 0 { 0.105 } else { 0.03 };
        assert!(close(g.delay_s(), delay, 1e-12), "{g:?}");
        // Delivered after the last IMU row at or before its arrival (before the first row after
        // it), as a flight log's events are ordered.
        assert!(
            *t_imu <= g.t_arrival_s + 1e-12 && *t_imu > g.t_arrival_s - 0.01 - 1e-12,
            "{t_imu} {g:?}"
        );
    }
    // A file without GNSS columns has none; with the columns removed by name the reader says so.
    let r = RecordReader::open(&f, &csv).unwrap();
    assert!(r.has_gnss() && r.has_airspeed());
}

#[test]
fn csv_gnss_still_to_arrive_at_the_end_comes_after_the_last_row() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("e.csv");
    std::fs::write(
        &f,
        "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,vel_e,vel_n,vel_u,gnss_delay_s\n\
         0.0,0,0,0,0,0,9.8,,,,\n\
         0.1,0,0,0,0,0,9.8,1,1,1,0.5\n\
         0.2,0,0,0,0,0,9.8,,,,\n",
    )
    .unwrap();
    let input = Input::open(&f, &InputOptions::default(), &LogOptions::default()).unwrap();
    let ev: Vec<Event> = input.map(|e| e.unwrap()).collect();
    assert_eq!(ev.len(), 4, "every sample an event: {ev:?}");
    assert!(matches!(ev[3], Event::Gnss(g) if close(g.t_arrival_s, 0.6, 1e-12)));
}

//! `attitude run -o est.mcap`'s sink (`pipeline::McapSink`) read back with the `mcap` crate's
//! reader and CDR decoded into message structs of this file (not the library's
//! `ros2_msg`, so that a layout error in one shows): every row is there, the orientation is
//! the pipeline's estimate bit for bit, the rates and specific force are the filter's input,
//! the covariance is the documented mapping of the σ (`diag(σ_tilt²/2, σ_tilt²/2, σ_heading²)`,
//! −1 in element 0 without a σ), and a flight log's own IMU and reference come beside ours in
//! time order. Python's `mcap`/`mcap-ros2-support` read the CLI's file in
//! python/tests/test_mcap_out.py (an independent reader that parses the schema text).

use attitude::rotation::{frames::convert_nav, quat_to_wxyz, NavFrame};
use attitude_io::log::{FlightLog, LogFormat, LogOptions};
use attitude_io::pipeline::{
    self, EstimateRow, FilterName, FilterSpec, Input, InputEdge, McapSink, RowOutcome, RunSpec,
};
use attitude_io::InputOptions;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

mod support;
use support::bag::{write_bag, BagLayout};

#[derive(Deserialize, Debug)]
struct Stamp {
    sec: i32,
    nanosec: u32,
}
#[derive(Deserialize, Debug)]
struct Hdr {
    stamp: Stamp,
    frame_id: String,
}
#[derive(Deserialize, Debug, PartialEq)]
struct V {
    x: f64,
    y: f64,
    z: f64,
}
#[derive(Deserialize, Debug)]
struct ImuMsg {
    header: Hdr,
    orientation: [f64; 4], // x, y, z, w
    orientation_covariance: [f64; 9],
    angular_velocity: V,
    angular_velocity_covariance: [f64; 9],
    linear_acceleration: V,
    linear_acceleration_covariance: [f64; 9],
}

/// A message as read: its log time and bytes.
struct Msg {
    log_time: u64,
    data: Vec<u8>,
}

/// Every message by topic, and the log times in file order; checks each channel's schema and
/// encodings.
fn read_mcap(path: &Path) -> (BTreeMap<String, Vec<Msg>>, Vec<u64>) {
    let buf = std::fs::read(path).unwrap();
    let mut by_topic: BTreeMap<String, Vec<Msg>> = BTreeMap::new();
    let mut order = vec![];
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().expect("a schema");
        let (name, enc, msg_enc) = match m.channel.topic.as_str() {
            "/attitude/imu" | "/log/imu" => ("sensor_msgs/msg/Imu", "ros2msg", "cdr"),
            "/attitude/transform" | "/log/reference" => {
                ("foxglove.FrameTransform", "jsonschema", "json")
            }
            "/attitude/estimate" => ("attitude.Estimate", "jsonschema", "json"),
            t => panic!("unexpected topic {t}"),
        };
        assert_eq!(
            (schema.name.as_str(), schema.encoding.as_str()),
            (name, enc)
        );
        assert_eq!(m.channel.message_encoding, msg_enc);
        order.push(m.log_time);
        by_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(Msg {
                log_time: m.log_time,
                data: m.data.into_owned(),
            });
    }
    (by_topic, order)
}

fn imu(m: &Msg) -> ImuMsg {
    cdr::deserialize::<ImuMsg>(&m.data).expect("a CDR sensor_msgs/Imu")
}

fn json(m: &Msg) -> serde_json::Value {
    serde_json::from_slice(&m.data).expect("JSON")
}

/// The number of `key` after `after` in a JSON message, parsed from its text by Rust's exact
/// decimal parser (serde_json's default parser may be off by an ulp; the writer's shortest
/// round-trip decimals are exact for JavaScript's `JSON.parse`, which Foxglove uses).
fn num(m: &Msg, after: &str, key: &str) -> f64 {
    let s = std::str::from_utf8(&m.data).unwrap();
    let s = &s[s.find(after).unwrap() + after.len()..];
    let k = format!("\"{key}\":");
    let s = &s[s.find(&k).unwrap() + k.len()..];
    let end = s.find([',', '}']).unwrap();
    s[..end].parse().unwrap()
}

/// Runs `filter` over `log` in `format`: the rows into memory, and the same run into an MCAP
/// file at `out`.
fn run_both(
    log: &Path,
    format: LogFormat,
    filter: FilterName,
    nav: NavFrame,
    out: &Path,
) -> Vec<EstimateRow> {
    let spec = RunSpec::online(FilterSpec::default_for(filter));
    let edge = InputEdge::default();
    let open = || {
        Input::open_as(
            log,
            format,
            &InputOptions::default(),
            &LogOptions::default(),
        )
        .unwrap()
    };
    let (rows, _) = pipeline::estimate(&mut open(), &edge, &spec).unwrap();
    let mut input = open();
    let mut sink = McapSink::create(out, nav, input.flight_log()).unwrap();
    pipeline::run(&mut input, &edge, &spec, &mut sink).unwrap();
    sink.finish().unwrap();
    rows
}

fn xyzw(q: &attitude::Quat<f64>) -> [f64; 4] {
    let [w, x, y, z] = quat_to_wxyz(q);
    [x, y, z, w]
}

#[test]
fn flight_log_estimate_input_covariance_and_the_logs_own_imu_and_reference() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("b.mcap");
    write_bag(&bag, BagLayout::default());
    let log = FlightLog::open(&bag, &LogOptions::default()).unwrap();
    let out = dir.path().join("est.mcap");
    let rows = run_both(
        &bag,
        LogFormat::Ros2,
        FilterName::Robust,
        NavFrame::Enu,
        &out,
    );
    assert_eq!(rows.len(), log.imu.len());
    let (t, order) = read_mcap(&out);
    assert!(
        order.windows(2).all(|w| w[0] <= w[1]),
        "the messages are written in time order"
    );
    let est = &t["/attitude/estimate"];
    let ours = &t["/attitude/imu"];
    let tf = &t["/attitude/transform"];
    assert_eq!(est.len(), rows.len(), "every row");
    assert_eq!(ours.len(), rows.len(), "every row had a sample");
    assert_eq!(tf.len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        let m = imu(&ours[k]);
        assert_eq!(m.orientation, xyzw(&r.q_nav_body), "row {k}: bit for bit");
        let stamp = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
        assert!((stamp - r.t_s).abs() < 1e-9 && m.header.frame_id == "body");
        assert_eq!(ours[k].log_time, (r.t_s * 1e9).round() as u64);
        // The filter's input: the log's sample (no calibration, no mounting here).
        let s = &log.imu[k];
        assert_eq!(
            (
                m.angular_velocity.x,
                m.angular_velocity.y,
                m.angular_velocity.z
            ),
            (s.gyr_rad_s.x, s.gyr_rad_s.y, s.gyr_rad_s.z)
        );
        assert_eq!(m.linear_acceleration.z, s.acc_m_s2.z);
        assert_eq!(m.angular_velocity_covariance, [0.0; 9]);
        assert_eq!(m.linear_acceleration_covariance, [0.0; 9]);
        // The σ mapping: the tilt's variance (the sum of the two horizontal axes') shared
        // by x and y, the heading's on z; the trace is σ_tilt² + σ_heading².
        let (st, sh) = r.sigma_rad.expect("the robust filter has a σ");
        let c = m.orientation_covariance;
        assert!(st > 0.0 && sh > 0.0);
        assert_eq!(c[0], st * st / 2.0);
        assert_eq!(c[4], c[0]);
        assert_eq!(c[8], sh * sh);
        assert!(((c[0] + c[4] + c[8]) - (st * st + sh * sh)).abs() <= 1e-15 * (st * st + sh * sh));
        for i in [1, 2, 3, 5, 6, 7] {
            assert_eq!(c[i], 0.0);
        }
        let j = json(&tf[k]);
        assert_eq!(j["parent_frame_id"], "enu");
        assert_eq!(j["child_frame_id"], "body");
        let q = xyzw(&r.q_nav_body);
        for (i, a) in ["x", "y", "z", "w"].iter().enumerate() {
            assert_eq!(num(&tf[k], "\"rotation\"", a), q[i]);
        }
        let e = json(&est[k]);
        assert_eq!(num(&est[k], "{", "q_w"), q[3]);
        assert_eq!(e["status"], r.outcome.text());
        assert!((e["sigma_tilt_deg"].as_f64().unwrap() - st.to_degrees()).abs() < 1e-12);
    }
    // The log's own IMU: every sample, no orientation (−1), its own values.
    let own = &t["/log/imu"];
    assert_eq!(own.len(), log.imu.len());
    for (m, s) in own.iter().zip(&log.imu) {
        let m = imu(m);
        assert_eq!(m.orientation_covariance[0], -1.0);
        assert_eq!(m.angular_velocity.z, s.gyr_rad_s.z);
    }
    // The reference: the bag's orientation (90° about z), beside ours.
    let refs = &t["/log/reference"];
    let r = log.reference.as_ref().unwrap();
    assert_eq!(refs.len(), r.rows.len());
    for (m, r) in refs.iter().zip(&r.rows) {
        let j = json(m);
        assert_eq!(j["child_frame_id"], "body_reference");
        let q = xyzw(&r.q_nav_body);
        assert_eq!(num(m, "\"rotation\"", "z"), q[2]);
        assert!((q[2] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert_eq!(m.log_time, (r.t_s * 1e9).round() as u64);
    }
}

#[test]
fn no_sigma_is_minus_one_ned_frames_and_a_csv_without_log_channels() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("l.csv");
    let mut text = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..50 {
        let t = k as f64 * 0.01;
        if k == 20 {
            text.push_str("x,0,0,0,0,0,9.81\n"); // no time: rejected, held, no sample
        } else if k == 30 {
            text.push_str(&format!("{t},,0.02,0.3,0.5,0.1,9.7\n")); // the gyro missing (NaN)
        } else {
            text.push_str(&format!("{t},0.01,0.02,0.3,0.5,0.1,9.7\n"));
        }
    }
    std::fs::write(&csv, text).unwrap();
    for filter in [FilterName::Mahony, FilterName::Madgwick, FilterName::Robust] {
        let out = dir.path().join(format!("{filter:?}.mcap"));
        let rows = run_both(&csv, LogFormat::Csv, filter, NavFrame::Ned, &out);
        assert_eq!(rows.len(), 50);
        let (t, _) = read_mcap(&out);
        assert!(!t.contains_key("/log/imu") && !t.contains_key("/log/reference"));
        assert_eq!(
            t["/attitude/estimate"].len(),
            50,
            "every row, the rejected one too"
        );
        let with_sample: Vec<&EstimateRow> = rows
            .iter()
            .filter(|r| matches!(r.outcome, RowOutcome::Filter(_)))
            .collect();
        assert_eq!(with_sample.len(), 49);
        let ours = &t["/attitude/imu"];
        assert_eq!(ours.len(), 49, "no Imu message for the rejected row");
        for (k, (m, r)) in ours.iter().zip(&with_sample).enumerate() {
            let m = imu(m);
            let q = xyzw(&convert_nav(&r.q_nav_body, NavFrame::Enu, NavFrame::Ned));
            assert_eq!(m.orientation, q, "the attitude in --nav ned");
            if k == 29 {
                // Row 30 (the 30th with a sample): no rate, −1 in its covariance.
                assert_eq!(
                    m.angular_velocity,
                    V {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0
                    }
                );
                assert_eq!(m.angular_velocity_covariance[0], -1.0);
                assert!(m.orientation_covariance[0] != 0.0);
                continue;
            }
            assert_eq!(m.angular_velocity_covariance, [0.0; 9]);
            assert_eq!(
                m.angular_velocity,
                V {
                    x: 0.01,
                    y: 0.02,
                    z: 0.3
                }
            );
            assert_eq!(
                m.linear_acceleration,
                V {
                    x: 0.5,
                    y: 0.1,
                    z: 9.7
                }
            );
            let c = m.orientation_covariance;
            match r.sigma_rad {
                None => assert_eq!(c, [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
                Some((st, sh)) => {
                    assert_eq!((c[0], c[4], c[8]), (st * st / 2.0, st * st / 2.0, sh * sh))
                }
            }
        }
        assert_eq!(
            rows[0].sigma_rad.is_none(),
            filter != FilterName::Robust,
            "Mahony and Madgwick model no σ"
        );
        let j = json(&t["/attitude/transform"][0]);
        assert_eq!(j["parent_frame_id"], "ned");
        let e = json(&t["/attitude/estimate"][20]);
        assert_eq!(e["status"], rows[20].outcome.text());
        assert!(matches!(rows[20].outcome, RowOutcome::Rejected(_)));
    }
}

#[test]
fn mcap_output_is_atomic_and_refuses_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("est.mcap");
    assert!(McapSink::create(Path::new("-"), NavFrame::Enu, None).is_err());
    let sink = McapSink::create(&out, NavFrame::Enu, None).unwrap();
    assert!(!out.exists(), "nothing at the path before finish");
    drop(sink);
    assert!(!out.exists(), "a dropped, unfinished sink leaves nothing");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no temporary file left"
    );
}

/// The log's IMU and reference series have their own stamps (a reference before the first IMU
/// sample, at other rates, after the last): the file holds them merged with the rows in time
/// order, every sample once.
#[test]
fn log_series_are_merged_in_time_order() {
    use attitude::filter::{ImuSample, Status};
    use attitude_io::log::{ImuRow, RefRow, Reference, ReferenceKind};
    use attitude_io::pipeline::{Event, ImuEvent, Sink};
    let dir = tempfile::tempdir().unwrap();
    let mut log = FlightLog::empty(&dir.path().join("x.ulg"), LogFormat::Ulog);
    let z = attitude::Vec3::zeros();
    let q = attitude::Quat::identity();
    log.imu = (0..20)
        .map(|k| ImuRow {
            t_s: 1.0 + 0.01 * k as f64,
            gyr_rad_s: z,
            acc_m_s2: attitude::Vec3::new(0.0, 0.0, 9.81),
        })
        .collect();
    log.reference = Some(Reference {
        kind: ReferenceKind::Onboard,
        source: "vehicle_attitude".into(),
        rows: (0..9)
            .map(|k| RefRow {
                t_s: 0.985 + 0.027 * k as f64, // from before the first IMU sample to after the last
                q_nav_body: q,
            })
            .collect(),
    });
    let out = dir.path().join("m.mcap");
    let mut sink = McapSink::create(&out, NavFrame::Enu, Some(&log)).unwrap();
    for r in &log.imu[..15] {
        let sample = ImuSample {
            dt_s: 0.01,
            gyr_rad_s: r.gyr_rad_s,
            acc_m_s2: Some(r.acc_m_s2),
            mag: None,
        };
        sink.input(&Event::Imu(ImuEvent { t_s: r.t_s, sample }))
            .unwrap();
        sink.row(&EstimateRow {
            t_s: r.t_s,
            q_nav_body: q,
            sigma_rad: None,
            outcome: RowOutcome::Filter(Status::GYR_USED),
            aid: attitude::filter::aiding::AidStatus::empty(),
        })
        .unwrap();
    }
    sink.finish().unwrap();
    let (t, order) = read_mcap(&out);
    assert!(order.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
    assert_eq!(
        t["/log/imu"].len(),
        20,
        "the samples after the last row too"
    );
    assert_eq!(t["/log/reference"].len(), 9);
    assert_eq!(t["/attitude/imu"].len(), 15);
    assert_eq!(order[0], 985_000_000, "the early reference first");
}

//! Live inputs (`attitude_io::live`, `attitude_io::mav`): bounded line framing, UDP over
//! loopback, the stop flag, MAVLink messages to CSV lines with their units and axes.

use attitude_io::live::{
    open, LineFramer, LiveSource, Protocol, MAX_DATAGRAM_BYTES, MAX_LINE_BYTES, OVERLONG_LINE,
};
use attitude_io::mav::{csv_line, frames, imu_of, BAD_DATAGRAM, HEADER};
use mavlink::dialects::common::{
    HighresImuUpdatedFlags, MavMessage, HEARTBEAT_DATA, HIGHRES_IMU_DATA, RAW_IMU_DATA,
    SCALED_IMU2_DATA, SCALED_IMU_DATA,
};
use mavlink::{MavHeader, MavlinkVersion};
use std::io::Read;
use std::net::UdpSocket;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn framed(chunks: &[&[u8]]) -> Vec<Vec<u8>> {
    let mut f = LineFramer::default();
    let mut out = vec![];
    for c in chunks {
        f.push(c, &mut |l, _| out.push(l));
    }
    f.flush(&mut |l, _| out.push(l));
    out
}

/// Lines split across reads are joined, `\r\n` and `\r` end lines, the last line without an
/// end is kept, and a line over the limit is one marker whatever its length.
#[test]
fn framing_is_bounded() {
    let out = framed(&[b"t,a\n1,", b"2\r\n3,4\r5,6"]);
    assert_eq!(out, [&b"t,a\n"[..], b"1,2\n", b"\n", b"3,4\n", b"5,6\n"]);
    let long = vec![b'7'; 10 * MAX_LINE_BYTES];
    let out = framed(&[b"1,2\n", &long, &long, b"\n8,9\n"]);
    assert_eq!(out, [&b"1,2\n"[..], OVERLONG_LINE, b"8,9\n"]);
    let just = vec![b'1'; MAX_LINE_BYTES];
    assert_eq!(framed(&[&just]).len(), 1);
    assert_eq!(framed(&[&just])[0].len(), MAX_LINE_BYTES + 1);
}

/// Addresses: a host is required, every interface is said, --follow takes files only.
#[test]
fn addresses() {
    let p = |s: &str, f| LiveSource::parse(Path::new(s), f);
    assert!(p("udp://:14550", false).is_err());
    assert!(p("udp://14550", false).is_err());
    assert!(p("tcp://:5760", false).is_err());
    let any = p("udp://0.0.0.0:14550", false).unwrap().unwrap();
    assert!(any.listens_on_every_interface());
    let lo = p("udp://127.0.0.1:14550", false).unwrap().unwrap();
    assert!(!lo.listens_on_every_interface() && lo.describe() == "udp://127.0.0.1:14550");
    assert_eq!(p("-", false).unwrap(), Some(LiveSource::Stdin));
    assert!(p("-", true).is_err() && p("udp://127.0.0.1:1", true).is_err());
    assert_eq!(p("log.csv", false).unwrap(), None);
    assert!(matches!(
        p("log.csv", true).unwrap(),
        Some(LiveSource::Follow(_))
    ));
}

/// Reads the stream until `want` lines came or a few seconds passed.
fn read_lines(r: &mut impl Read, want: usize) -> Vec<String> {
    let mut text = String::new();
    let mut buf = [0u8; 4096];
    let start = Instant::now();
    while text.lines().count() < want && start.elapsed() < Duration::from_secs(10) {
        match r.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => text.push_str(&String::from_utf8_lossy(&buf[..n])),
            Err(e) => panic!("{e}"),
        }
    }
    text.lines().map(str::to_string).collect()
}

/// UDP over loopback: datagrams of lines, a datagram over the limit is one marker line, and
/// the stop flag ends the stream.
#[test]
fn udp_lines_and_stop() {
    let stop = Arc::new(AtomicBool::new(false));
    let src = LiveSource::Udp("127.0.0.1:0".parse().unwrap());
    let (mut r, stats) = open(&src, Protocol::Csv, stop.clone()).unwrap();
    let addr = stats.lock().unwrap().local_addr.unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.send_to(b"t,gyr_x\n0,1", addr).unwrap();
    tx.send_to(&vec![b'x'; MAX_DATAGRAM_BYTES + 1], addr)
        .unwrap();
    tx.send_to(b"0.01,2\n0.02,3\n", addr).unwrap();
    let lines = read_lines(&mut r, 5);
    assert_eq!(
        lines,
        ["t,gyr_x", "0,1", "line_too_long", "0.01,2", "0.02,3"]
    );
    stop.store(true, Ordering::Relaxed);
    let t0 = Instant::now();
    let mut rest = vec![];
    assert_eq!(r.read_to_end(&mut rest).unwrap(), 0);
    assert!(t0.elapsed() < Duration::from_secs(2));
    let s = stats.lock().unwrap().clone();
    assert_eq!(
        (s.datagrams, s.overlong_datagrams, s.ended_by.as_str()),
        (3, 1, "stopped")
    );
}

fn frame(v: MavlinkVersion, sys: u8, m: &MavMessage) -> Vec<u8> {
    let h = MavHeader {
        system_id: sys,
        component_id: 1,
        sequence: 0,
    };
    let mut b = vec![];
    mavlink::write_versioned_msg(&mut b, v, h, m).unwrap();
    b
}

/// The units and axes of each message (FRD → FLU, gauss and mgauss → µT, mG → m/s², mrad/s →
/// rad/s), the line's numbers are the message's bit for bit, a magnetometer of zeros or
/// without its `fields_updated` bits is missing.
#[test]
fn mavlink_messages_to_samples() {
    let hr = HIGHRES_IMU_DATA {
        time_usec: 1_234_567,
        xacc: 0.1,
        yacc: -0.2,
        zacc: -9.8,
        xgyro: 0.01,
        ygyro: 0.02,
        zgyro: -0.03,
        xmag: 0.2,
        ymag: -0.05,
        zmag: 0.4,
        fields_updated: HighresImuUpdatedFlags::from_bits_truncate(0x1ff),
        ..Default::default()
    };
    let s = imu_of(&MavMessage::HIGHRES_IMU(hr.clone())).unwrap();
    assert_eq!(s.t_s, 1.234567);
    assert_eq!(s.acc_m_s2, [0.1f32 as f64, 0.2f32 as f64, 9.8f32 as f64]);
    assert_eq!(
        s.gyr_rad_s,
        [0.01f32 as f64, -(0.02f32 as f64), 0.03f32 as f64]
    );
    assert_eq!(
        s.mag_ut.unwrap(),
        [
            0.2f32 as f64 * 100.0,
            0.05f32 as f64 * 100.0,
            -(0.4f32 as f64) * 100.0
        ]
    );
    let line = String::from_utf8(csv_line(&s)).unwrap();
    let cells: Vec<f64> = line.trim().split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(cells[1..4], s.gyr_rad_s);
    assert_eq!(cells[4..7], s.acc_m_s2);
    let no_mag = HIGHRES_IMU_DATA {
        fields_updated: HighresImuUpdatedFlags::from_bits_truncate(0x3f),
        ..hr
    };
    let line = csv_line(&imu_of(&MavMessage::HIGHRES_IMU(no_mag)).unwrap());
    assert!(line.ends_with(b",,,\n"));
    let sc = SCALED_IMU_DATA {
        time_boot_ms: 2500,
        xacc: 1000,
        yacc: 0,
        zacc: -1000,
        xgyro: 100,
        ygyro: -50,
        zgyro: 0,
        xmag: 200,
        ymag: 0,
        zmag: -400,
    };
    let s = imu_of(&MavMessage::SCALED_IMU(sc)).unwrap();
    assert_eq!(s.t_s, 2.5);
    assert_eq!(s.acc_m_s2, [9.80665, -0.0, 9.80665]);
    assert_eq!(s.gyr_rad_s, [0.1, 0.05, -0.0]);
    assert_eq!(s.mag_ut.unwrap(), [20.0, -0.0, 40.0]);
    let raw = RAW_IMU_DATA {
        time_usec: 10,
        xacc: 1000,
        ..Default::default()
    };
    let s = imu_of(&MavMessage::RAW_IMU(raw)).unwrap();
    assert_eq!(
        (s.kind, s.acc_m_s2[0], s.mag_ut),
        ("RAW_IMU", 9.80665, None)
    );
    assert!(imu_of(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())).is_none());
}

/// MAVLink over loopback UDP: MAVLink 1 and 2 frames of one system, a second system and a
/// second IMU ignored, a heartbeat ignored, garbage and a corrupt frame each one flagged line,
/// then the stop flag.
#[test]
fn mavlink_over_udp() {
    let stop = Arc::new(AtomicBool::new(false));
    let src = LiveSource::Udp("127.0.0.1:0".parse().unwrap());
    let (mut r, stats) = open(&src, Protocol::Mavlink, stop.clone()).unwrap();
    let addr = stats.lock().unwrap().local_addr.unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let imu = |ms| {
        MavMessage::SCALED_IMU(SCALED_IMU_DATA {
            time_boot_ms: ms,
            zacc: -1000,
            ..Default::default()
        })
    };
    let mut two = frame(MavlinkVersion::V2, 1, &imu(10));
    two.extend(frame(MavlinkVersion::V1, 1, &imu(20)));
    tx.send_to(&two, addr).unwrap();
    tx.send_to(&frame(MavlinkVersion::V2, 2, &imu(30)), addr)
        .unwrap();
    let imu2 = MavMessage::SCALED_IMU2(SCALED_IMU2_DATA::default());
    tx.send_to(&frame(MavlinkVersion::V2, 1, &imu2), addr)
        .unwrap();
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
    tx.send_to(&frame(MavlinkVersion::V2, 1, &hb), addr)
        .unwrap();
    tx.send_to(b"\xfd\x01garbage", addr).unwrap();
    let mut bad = frame(MavlinkVersion::V2, 1, &imu(40));
    let last = bad.len() - 1;
    bad[last] ^= 0xff; // CRC broken
    tx.send_to(&bad, addr).unwrap();
    tx.send_to(&frame(MavlinkVersion::V2, 1, &imu(50)), addr)
        .unwrap();
    let lines = read_lines(&mut r, 6);
    let head = String::from_utf8(HEADER.to_vec()).unwrap();
    let bad_line = String::from_utf8(BAD_DATAGRAM.to_vec()).unwrap();
    assert_eq!(lines[0], head.trim());
    assert!(
        lines[1].starts_with("0.01,") && lines[2].starts_with("0.02,"),
        "{lines:?}"
    );
    assert_eq!(lines[3], bad_line.trim());
    assert_eq!(lines[4], bad_line.trim());
    assert!(lines[5].starts_with("0.05,"), "{lines:?}");
    stop.store(true, Ordering::Relaxed);
    let mut rest = vec![];
    r.read_to_end(&mut rest).unwrap();
    let s = stats.lock().unwrap().clone();
    assert_eq!(s.mavlink_imu, [("SCALED_IMU".to_string(), 3)]);
    assert_eq!((s.mavlink_ignored, s.mavlink_bad_datagrams), (3, 2));
    assert_eq!(frames(b"").unwrap().len(), 0);
}

/// Random bytes and mutated frames (truncated, bits flipped, stray start bytes, frames glued
/// together) never make the decoder panic: `frames` catches a panic as `Err`, which fails here.
#[test]
fn mavlink_decoder_survives_bad_bytes() {
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let good: Vec<Vec<u8>> = [MavlinkVersion::V1, MavlinkVersion::V2]
        .iter()
        .flat_map(|&v| {
            [
                frame(
                    v,
                    1,
                    &MavMessage::SCALED_IMU(SCALED_IMU_DATA {
                        time_boot_ms: 7,
                        zacc: -1000,
                        ..Default::default()
                    }),
                ),
                frame(v, 1, &MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA::default())),
                frame(v, 1, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())),
            ]
        })
        .collect();
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut panicked = 0;
    for i in 0..20_000 {
        let r = next();
        let mut d = good[(r % good.len() as u64) as usize].clone();
        match i % 5 {
            0 => d = (0..(r % 300)).map(|_| next() as u8).collect(),
            1 => d.truncate((r as usize / 7) % d.len()),
            2 => {
                for _ in 0..1 + r % 4 {
                    let k = (next() as usize) % d.len();
                    d[k] ^= 1 << (next() % 8);
                }
            }
            3 => {
                let k = (next() as usize) % d.len();
                d[k] = if r & 1 == 0 { 0xfd } else { 0xfe };
            }
            _ => {
                let other = good[(next() % good.len() as u64) as usize].clone();
                let cut = (next() as usize) % d.len();
                d.truncate(cut);
                d.extend(other);
            }
        }
        if frames(&d).is_err() {
            panicked += 1;
        }
    }
    std::panic::set_hook(prev);
    assert_eq!(
        panicked, 0,
        "the MAVLink decoder panicked on {panicked} inputs"
    );
}

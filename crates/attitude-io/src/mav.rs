//! MAVLink IMU messages from a live autopilot (feature `mavlink`, the `mavlink` crate's common
//! dialect): UDP datagrams → FORMAT.md CSV lines for the one CSV reader ([`crate::live`]).
//!
//! | message | time | gyro | accelerometer | magnetometer |
//! |---|---|---|---|---|
//! | `HIGHRES_IMU` (105; PX4) | `time_usec`, µs | rad/s | m/s² | gauss (× 100 → µT); only when `fields_updated` has its bits |
//! | `SCALED_IMU` (26), `SCALED_IMU2` (116), `SCALED_IMU3` (129) | `time_boot_ms`, ms | mrad/s (× 10⁻³) | mG (× 9.80665·10⁻³ m/s²) | mgauss (× 0.1 µT) |
//! | `RAW_IMU` (27; ArduPilot) | `time_usec`, µs | as `SCALED_IMU` | as `SCALED_IMU` | as `SCALED_IMU` |
//!
//! The message definitions give the units (MAVLink common.xml); `RAW_IMU` is "raw sensor
//! values" by definition, and ArduPilot, its sender in practice, fills it in `SCALED_IMU`'s
//! units (its `GCS_MAVLINK::send_raw_imu`: accelerometer in milli-g, gyro in mrad/s, field in
//! milligauss), which is what is read here. The body axes are FRD (MAVLink's), turned to the
//! project's FLU as every flight-log reader does: `(x, −y, −z)`. A magnetometer of 0, 0, 0 (a
//! `SCALED_IMU` sender without a compass) is a missing field.
//!
//! **One IMU.** The first IMU message fixes the system, component and message kind that are
//! read; IMU messages of any other (a second vehicle, a second IMU's `SCALED_IMU2`) and every
//! other message (HEARTBEAT, ATTITUDE, …) are counted ([`LiveStats::mavlink_ignored`]), not
//! rows. A datagram without a single CRC-valid frame is one flagged row ([`BAD_DATAGRAM`]).
//!
//! **Bad bytes.** The `mavlink` crate's reader returns errors for bad frames; in case a byte
//! pattern makes it panic all the same, [`frames`] runs it under `catch_unwind` and a datagram
//! whose decoding panicked is a flagged row like garbage (never a dead input thread), and its
//! loop is bounded by the datagram's length (a reader that stops advancing cannot spin).
//! `tests/live.rs` feeds it random bytes and mutated frames (truncated, bit flips, stray start
//! bytes) and fails on a panic caught here, so a panic of the crate is seen, not hidden.
//!
//! [`LiveStats::mavlink_ignored`]: crate::live::LiveStats::mavlink_ignored

use crate::live::{is_retry, MavFeed, MAX_DATAGRAM_BYTES, OVERLONG_LINE};
use mavlink::dialects::common::MavMessage;
use std::io::Cursor;
use std::net::UdpSocket;

/// The header of the CSV lines the messages become.
pub const HEADER: &[u8] = b"t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
/// The line of a datagram without a valid MAVLink frame: one cell, a `row_invalid` row.
pub const BAD_DATAGRAM: &[u8] = b"no_mavlink_frame\n";

/// Standard gravity, m/s² per g.
const G: f64 = 9.80665;

/// One IMU sample of a message, FLU, SI, µT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuMessage {
    /// The message's name.
    pub kind: &'static str,
    /// Time, s.
    pub t_s: f64,
    /// Rate, rad/s.
    pub gyr_rad_s: [f64; 3],
    /// Specific force, m/s².
    pub acc_m_s2: [f64; 3],
    /// Field, µT (`None` when the message has none).
    pub mag_ut: Option<[f64; 3]>,
}

/// FRD → FLU.
fn flu(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// The IMU sample of a message, `None` for any other message.
pub fn imu_of(msg: &MavMessage) -> Option<ImuMessage> {
    let scaled = |kind, t_s, a: [i16; 3], g: [i16; 3], m: [i16; 3]| {
        let f = |v: [i16; 3], s: f64| {
            flu([
                f64::from(v[0]) * s,
                f64::from(v[1]) * s,
                f64::from(v[2]) * s,
            ])
        };
        ImuMessage {
            kind,
            t_s,
            gyr_rad_s: f(g, 1e-3),
            acc_m_s2: f(a, G * 1e-3),
            mag_ut: (m != [0, 0, 0]).then(|| f(m, 0.1)),
        }
    };
    Some(match msg {
        MavMessage::HIGHRES_IMU(d) => {
            let bits = d.fields_updated.bits();
            let f = |x: f32, y: f32, z: f32| flu([f64::from(x), f64::from(y), f64::from(z)]);
            ImuMessage {
                kind: "HIGHRES_IMU",
                t_s: d.time_usec as f64 * 1e-6,
                gyr_rad_s: f(d.xgyro, d.ygyro, d.zgyro),
                acc_m_s2: f(d.xacc, d.yacc, d.zacc),
                mag_ut: (bits & 0b1_1100_0000 == 0b1_1100_0000).then(|| {
                    let m = f(d.xmag, d.ymag, d.zmag);
                    [m[0] * 100.0, m[1] * 100.0, m[2] * 100.0]
                }),
            }
        }
        MavMessage::SCALED_IMU(d) => scaled(
            "SCALED_IMU",
            f64::from(d.time_boot_ms) * 1e-3,
            [d.xacc, d.yacc, d.zacc],
            [d.xgyro, d.ygyro, d.zgyro],
            [d.xmag, d.ymag, d.zmag],
        ),
        MavMessage::SCALED_IMU2(d) => scaled(
            "SCALED_IMU2",
            f64::from(d.time_boot_ms) * 1e-3,
            [d.xacc, d.yacc, d.zacc],
            [d.xgyro, d.ygyro, d.zgyro],
            [d.xmag, d.ymag, d.zmag],
        ),
        MavMessage::SCALED_IMU3(d) => scaled(
            "SCALED_IMU3",
            f64::from(d.time_boot_ms) * 1e-3,
            [d.xacc, d.yacc, d.zacc],
            [d.xgyro, d.ygyro, d.zgyro],
            [d.xmag, d.ymag, d.zmag],
        ),
        MavMessage::RAW_IMU(d) => scaled(
            "RAW_IMU",
            d.time_usec as f64 * 1e-6,
            [d.xacc, d.yacc, d.zacc],
            [d.xgyro, d.ygyro, d.zgyro],
            [d.xmag, d.ymag, d.zmag],
        ),
        _ => return None,
    })
}

/// The CSV line of a sample ([`HEADER`]'s columns; shortest round-trip decimals, empty
/// magnetometer cells without a field).
pub fn csv_line(m: &ImuMessage) -> Vec<u8> {
    let mut b = ryu::Buffer::new();
    let mut s = String::with_capacity(200);
    let mut cell = |s: &mut String, v: f64| {
        if !s.is_empty() {
            s.push(',');
        }
        s.push_str(if v.is_finite() { b.format(v) } else { "NaN" });
    };
    cell(&mut s, m.t_s);
    for v in m.gyr_rad_s.iter().chain(&m.acc_m_s2) {
        cell(&mut s, *v);
    }
    match m.mag_ut {
        Some(f) => f.iter().for_each(|v| cell(&mut s, *v)),
        None => s.push_str(",,,"),
    }
    s.push('\n');
    s.into_bytes()
}

/// The messages of one datagram: `(system, component, message)` of every CRC-valid frame;
/// `Err` when the decoder panicked on these bytes (see the module docs).
pub fn frames(datagram: &[u8]) -> Result<Vec<(u8, u8, MavMessage)>, DecoderPanicked> {
    std::panic::catch_unwind(|| {
        let mut r = mavlink::MavlinkReader::new(Cursor::new(datagram));
        let mut out = Vec::new();
        // Each message or error consumes at least one byte: at most one step per byte.
        for _ in 0..=datagram.len() {
            match r.read_any_message::<MavMessage>() {
                Ok((h, m)) => out.push((h.system_id, h.component_id, m)),
                Err(mavlink::error::MessageReadError::Io(_)) => break,
                // A frame with a valid CRC whose payload does not parse: not a message.
                Err(_) => {}
            }
        }
        out
    })
    .map_err(|_| DecoderPanicked)
}

/// The MAVLink decoder panicked on a datagram (it is then a flagged row).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecoderPanicked;

/// Reads datagrams until the stop flag (see the module docs).
pub(crate) fn read_udp(s: &UdpSocket, feed: &MavFeed) {
    if !feed.send(HEADER.to_vec()) {
        return;
    }
    let mut buf = vec![0u8; 65536];
    let mut source: Option<(u8, u8, &'static str)> = None;
    loop {
        if feed.stopped() {
            return feed.end("stopped");
        }
        let n = match s.recv(&mut buf) {
            Ok(n) => n,
            Err(e) if is_retry(&e) => continue,
            Err(e) => return feed.end(&format!("socket error: {e}")),
        };
        feed.stats().datagrams += 1;
        let mut lines: Vec<Vec<u8>> = Vec::new();
        if n > MAX_DATAGRAM_BYTES {
            feed.stats().overlong_datagrams += 1;
            lines.push(OVERLONG_LINE.to_vec());
        } else {
            let msgs = frames(&buf[..n]).unwrap_or_default();
            if msgs.is_empty() {
                feed.stats().mavlink_bad_datagrams += 1;
                lines.push(BAD_DATAGRAM.to_vec());
            }
            for (sys, comp, m) in &msgs {
                match imu_of(m) {
                    Some(imu) if source.map_or(true, |k| k == (*sys, *comp, imu.kind)) => {
                        source = Some((*sys, *comp, imu.kind));
                        let mut st = feed.stats();
                        match st.mavlink_imu.iter_mut().find(|(k, _)| k == imu.kind) {
                            Some((_, c)) => *c += 1,
                            None => st.mavlink_imu.push((imu.kind.to_string(), 1)),
                        }
                        drop(st);
                        lines.push(csv_line(&imu));
                    }
                    _ => feed.stats().mavlink_ignored += 1,
                }
            }
        }
        for l in lines {
            if !feed.send(l) {
                return;
            }
        }
    }
}

//! Crafted flight logs, each aimed at one place where a reader (or a crate under it) panicked,
//! looped or allocated from a length field before the fixes of `patches/` and `log/*.rs`
//! (docs/robustness.md): every one is now an error or a log with a note, never a panic, and
//! the reader's peak allocation stays bounded (a length field of 4 GB does not allocate 4 GB).

#[path = "support/peak_alloc.rs"]
mod peak_alloc;
mod support;

use attitude_io::log::{FlightLog, LogOptions};
use std::path::Path;
use support::data::scratch;
use support::ulog::{sensor_combined, Ulog, SENSOR_COMBINED};

/// The most a reader may allocate at once on these small files, bytes.
const BOUND: usize = 64 << 20;

/// Opens `bytes` written to `dir/name`: the result and the peak allocation.
fn open_bytes(dir: &Path, name: &str, bytes: &[u8]) -> (anyhow::Result<FlightLog>, usize) {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    peak_alloc::peak_bytes(|| FlightLog::open(&p, &LogOptions::default()))
}

fn ok_rows(r: &anyhow::Result<FlightLog>) -> usize {
    r.as_ref().map_or(0, |l| l.imu.len())
}

fn ulog_with(defs: impl FnOnce(&mut Ulog)) -> Vec<u8> {
    let mut u = Ulog::default();
    u.format(SENSOR_COMBINED);
    defs(&mut u);
    u.subscribe(0, 0, "sensor_combined");
    for k in 0..3u64 {
        u.data(
            0,
            &sensor_combined(1_000_000 + k * 10_000, [0.0; 3], [0.0, 0.0, -9.81]),
        );
    }
    u.bytes
}

#[test]
fn ulog_parameter_key_past_its_record() {
    let dir = scratch("crafted-ulog-param");
    // key_len 200 in a 3-byte parameter record (px4-ulog: "range start index … out of range").
    let b = ulog_with(|u| {
        u.record(b'P', &[200, b'f', b'l']);
    });
    let (r, peak) = open_bytes(&dir, "p.ulg", &b);
    assert_eq!(ok_rows(&r), 3, "{:?}", r.as_ref().map(|l| &l.notes));
    assert!(peak < BOUND, "{peak} bytes");
    // An empty parameter record and an add-logged record of 1 byte, in the data section.
    let mut b = ulog_with(|u| {
        u.record(b'P', &[]);
    });
    let mut tail = Ulog { bytes: vec![] };
    tail.record(b'A', &[0]);
    tail.data(0, &sensor_combined(1_030_000, [0.0; 3], [0.0, 0.0, -9.81]));
    b.extend_from_slice(&tail.bytes);
    let (r, _) = open_bytes(&dir, "a.ulg", &b);
    let log = r.unwrap();
    assert_eq!(log.imu.len(), 4);
    assert!(
        log.notes.join(" ").contains("2 corrupt records skipped"),
        "{:?}",
        log.notes
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ulog_nested_format_definitions_are_bounded() {
    let dir = scratch("crafted-ulog-nested");
    // 1000 × 1000 nested instances of a message without fields: no offset progress, 10⁶
    // flattening steps per definition (unbounded before: a hang).
    let b = ulog_with(|u| {
        u.format("bomb_c:");
        u.format("bomb_b:bomb_c[1000] y;");
        u.format("bomb_a:bomb_b[1000] x;");
    });
    let (r, peak) = open_bytes(&dir, "bomb.ulg", &b);
    let e = r.unwrap_err();
    assert!(format!("{e:#}").contains("too many fields"), "{e:#}");
    assert!(peak < BOUND, "{peak} bytes");
    // A chain of 10 000 nested definitions (recursion once per level: a stack overflow).
    let b = ulog_with(|u| {
        for k in 0..10_000 {
            u.format(&format!("chain_{k}:chain_{} x;", k + 1));
        }
        u.format("chain_10000:uint8_t v;");
    });
    let (r, peak) = open_bytes(&dir, "chain.ulg", &b);
    let e = r.unwrap_err();
    assert!(format!("{e:#}").contains("nested too deep"), "{e:#}");
    assert!(peak < BOUND, "{peak} bytes");
    // 60 000 subscriptions of one 4 096-field message (each clones the flattened format).
    let b = {
        let mut u = Ulog::default();
        u.format(SENSOR_COMBINED);
        u.format("wide:uint8_t[4096] v;");
        u.subscribe(0, 0, "sensor_combined");
        for id in 1..60_000u16 {
            u.subscribe(0, id, "wide");
        }
        u.data(0, &sensor_combined(1_000_000, [0.0; 3], [0.0, 0.0, -9.81]));
        u.bytes
    };
    let (r, peak) = open_bytes(&dir, "wide.ulg", &b);
    let log = r.unwrap();
    assert!(
        log.notes.join(" ").contains("corrupt records skipped"),
        "{:?}",
        log.notes
    );
    assert!(peak < 4 * BOUND, "{peak} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dataflash_fmt_records_with_impossible_lengths() {
    let dir = scratch("crafted-dataflash");
    let fmt = |typ: u8, len: u8, name: &[u8], format: &[u8], labels: &[u8]| {
        let mut r = vec![0xA3, 0x95, 0x80, typ, len];
        let mut field = |b: &[u8], n: usize| {
            let mut v = b.to_vec();
            v.resize(n, 0);
            r.extend_from_slice(&v);
        };
        field(name, 4);
        field(format, 16);
        field(labels, 64);
        r
    };
    let mut b = fmt(
        0x80,
        89,
        b"FMT",
        b"BBnNZ",
        b"Type,Length,Name,Format,Labels",
    );
    // IMU: TimeUS, GyrX..Z, AccX..Z (Q ffffff: 8 + 24 bytes + 3 header).
    b.extend(fmt(
        10,
        35,
        b"IMU",
        b"Qffffff",
        b"TimeUS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ",
    ));
    // Lengths below the 3-byte header (the crate's `msg_len - 3` panic) and a FMT-of-FMT of
    // another length.
    b.extend(fmt(11, 2, b"BAD", b"B", b"x"));
    b.extend(fmt(12, 0, b"BAD2", b"", b""));
    b.extend(fmt(0x80, 10, b"FMT", b"BB", b"a,b"));
    for k in 0..5u64 {
        b.extend_from_slice(&[0xA3, 0x95, 10]);
        b.extend_from_slice(&(1_000_000 + k * 10_000).to_le_bytes());
        for v in [0f32, 0.0, 0.0, 0.0, 0.0, -9.81] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&[0xA3, 0x95, 11, 0xA3, 0x95, 12]);
    }
    let (r, peak) = open_bytes(&dir, "fmt.bin", &b);
    assert_eq!(ok_rows(&r), 5, "{:?}", r.as_ref().err());
    assert!(peak < BOUND, "{peak} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

/// An MCAP record.
fn record(op: u8, body: &[u8]) -> Vec<u8> {
    let mut r = vec![op];
    r.extend_from_slice(&(body.len() as u64).to_le_bytes());
    r.extend_from_slice(body);
    r
}

#[test]
fn mcap_lengths_of_4_gb_do_not_allocate_4_gb() {
    let dir = scratch("crafted-mcap");
    let magic = attitude_io::log::MCAP_MAGIC;
    // A schema whose name claims 0xFFFFFFF0 bytes (binrw reserved them: 1.7 GB from 2 KB).
    let mut schema = 1u16.to_le_bytes().to_vec();
    schema.extend_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    schema.extend_from_slice(b"sensor_msgs/msg/Imu");
    let mut b = magic.to_vec();
    b.extend(record(0x03, &schema));
    b.extend(&magic);
    let (r, peak) = open_bytes(&dir, "schema.mcap", &b);
    assert!(r.is_err());
    assert!(peak < BOUND, "{peak} bytes");
    // A top-level record and a chunk claiming 2⁶⁴ − 1 bytes.
    let mut b = magic.to_vec();
    b.push(0x05);
    b.extend_from_slice(&u64::MAX.to_le_bytes());
    b.extend_from_slice(&[0; 64]);
    let (r, peak) = open_bytes(&dir, "len.mcap", &b);
    assert!(r.is_err());
    assert!(peak < BOUND, "{peak} bytes");
    // A zstd chunk whose record inside claims 2⁴⁰ bytes (mcap's decompressor reserved the
    // record's length before decompressing).
    let inner = record(0x05, &[0; 30]);
    let mut inner = inner.clone();
    inner[1..9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let compressed = zstd_frame(&inner);
    let mut chunk = vec![];
    for v in [0u64, 0, inner.len() as u64] {
        chunk.extend_from_slice(&v.to_le_bytes());
    }
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&4u32.to_le_bytes());
    chunk.extend_from_slice(b"zstd");
    chunk.extend_from_slice(&(compressed.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&compressed);
    let mut b = magic.to_vec();
    b.extend(record(0x06, &chunk));
    b.extend(&magic);
    let (r, peak) = open_bytes(&dir, "chunk.mcap", &b);
    assert!(r.is_err());
    assert!(peak < BOUND, "{peak} bytes");
    // An uncompressed chunk whose record is longer than the chunk (mcap's reader subtracted
    // past zero: a panic, which the readers' last guard would report as an internal error).
    let inner = record(0x05, &[0; 100]);
    let mut chunk = vec![];
    for v in [0u64, 0, 30] {
        chunk.extend_from_slice(&v.to_le_bytes());
    }
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&30u64.to_le_bytes());
    chunk.extend_from_slice(&inner[..30]);
    let mut b = magic.to_vec();
    b.extend(record(0x06, &chunk));
    b.extend(record(0x06, &chunk));
    // The same chunk cut (its record runs past the end of the file), more bytes after it.
    let mut cut = record(0x06, &chunk);
    cut[1..9].copy_from_slice(&10_000u64.to_le_bytes());
    b.extend(cut);
    b.extend_from_slice(&[0x55; 200]);
    let (r, _) = open_bytes(&dir, "overlong.mcap", &b);
    let e = format!("{:#}", r.unwrap_err());
    assert!(!e.contains("internal error"), "{e}");
    assert!(e.contains("2 chunks skipped"), "{e}");
    assert!(e.contains("inside a record that starts at byte"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `data` as one zstd frame of raw blocks (RFC 8878: magic, a frame header with the content
/// size, raw blocks of at most 128 KiB), written here so that the test needs no compressor.
fn zstd_frame(data: &[u8]) -> Vec<u8> {
    let mut f = vec![0x28, 0xB5, 0x2F, 0xFD];
    // Frame header: single segment, 8-byte content size (FCS flag 3).
    f.push(0b1110_0000);
    f.extend_from_slice(&(data.len() as u64).to_le_bytes());
    let blocks: Vec<&[u8]> = data.chunks(1 << 17).collect();
    for (i, blk) in blocks.iter().enumerate() {
        let last = (i + 1 == blocks.len()) as u32;
        let header = last | ((blk.len() as u32) << 3); // raw block (type 0)
        f.extend_from_slice(&header.to_le_bytes()[..3]);
        f.extend_from_slice(blk);
    }
    f
}

#[test]
fn cdr_string_length_of_4_gb_does_not_allocate_4_gb() {
    let dir = scratch("crafted-cdr");
    let p = dir.join("frame_id.mcap");
    support::bag::write_bag(
        &p,
        support::bag::BagLayout {
            n_imu: 10,
            chunk_size: None,
            ..Default::default()
        },
    );
    // The frame_id length of every Imu message: CDR header (4 bytes), stamp (8), then the u32.
    let mut b = std::fs::read(&p).unwrap();
    let needle = 9u32.to_le_bytes(); // "imu_link\0"
    let mut n = 0;
    let mut i = 0;
    while i + 13 < b.len() {
        if b[i..i + 4] == needle && &b[i + 4..i + 12] == b"imu_link" {
            b[i..i + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
            n += 1;
        }
        i += 1;
    }
    assert!(n >= 20, "{n} frame ids");
    let (r, peak) = open_bytes(&dir, "frame_id.mcap", &b);
    assert!(r.is_err(), "no Imu message decodes");
    assert!(peak < BOUND, "{peak} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bag_metadata_listing_a_device_or_a_path_outside_is_refused() {
    let dir = scratch("crafted-metadata");
    let bag = dir.join("bag");
    std::fs::create_dir_all(&bag).unwrap();
    support::bag::write_bag(&bag.join("b.mcap"), Default::default());
    for (list, why) in [
        ("/dev/zero", "not a file in the bag folder"),
        ("../b.mcap", "not a file in the bag folder"),
        (".", "not a regular file"),
    ] {
        let meta = format!(
            "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n  - {list}\n"
        );
        std::fs::write(bag.join("metadata.yaml"), meta).unwrap();
        let e = FlightLog::open(&bag, &LogOptions::default()).unwrap_err();
        assert!(format!("{e:#}").contains(why), "{list}: {e:#}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

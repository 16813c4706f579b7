//! Salvage (docs/robustness.md): a flight log cut anywhere gives every complete sample before
//! the cut, in order and unchanged, and a note that says where the file ends and how much was
//! read; a corrupt record or chunk is skipped and counted and the rest read; a file cut before
//! its data (ULog header and definitions, DataFlash format records) is a clear error. On logs
//! written here with known rows (every run), and on the real logs of `../shared/testdata`
//! (skipped without them, a failure under `ATTITUDE_STRICT`).

mod support;

use attitude_io::log::{FlightLog, ImuRow, LogOptions};
use std::path::{Path, PathBuf};
use support::bag::{write_bag, BagLayout};
use support::data::{scratch, testdata};
use support::ulog::small_log;

fn open(p: &Path) -> anyhow::Result<FlightLog> {
    FlightLog::open(p, &LogOptions::default())
}

/// `bytes[..n]` written to `dir/name`.
fn write_cut(dir: &Path, name: &str, bytes: &[u8], n: usize) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, &bytes[..n]).unwrap();
    p
}

/// The rows of `cut` are the first rows of `full`, bit for bit.
fn assert_prefix(cut: &[ImuRow], full: &[ImuRow], what: &str) {
    assert!(
        cut.len() <= full.len(),
        "{what}: {} rows of {}",
        cut.len(),
        full.len()
    );
    for (k, (a, b)) in cut.iter().zip(full).enumerate() {
        assert_eq!(a, b, "{what}: row {k} differs");
    }
}

fn notes(log: &FlightLog) -> String {
    log.notes.join("\n")
}

/// Offsets where the records of a ULog file end (from the 16-byte header on).
fn ulog_boundaries(b: &[u8]) -> Vec<usize> {
    let mut v = vec![16];
    let mut p = 16;
    while p + 3 <= b.len() {
        p += 3 + u16::from_le_bytes([b[p], b[p + 1]]) as usize;
        v.push(p);
    }
    v
}

/// Offset of the first data record of a ULog file.
fn ulog_first_data(b: &[u8]) -> usize {
    let mut p = 16;
    while b[p + 2] != b'D' {
        p += 3 + u16::from_le_bytes([b[p], b[p + 1]]) as usize;
    }
    p
}

#[test]
fn ulog_cut_anywhere_gives_the_rows_before_the_cut() {
    let dir = scratch("salvage-ulog-cut");
    let bytes = small_log(300).bytes;
    let full = open(&write_cut(&dir, "full.ulg", &bytes, bytes.len())).unwrap();
    assert_eq!(full.imu.len(), 300);
    assert!(full.notes.is_empty(), "{:?}", full.notes);
    let bounds = ulog_boundaries(&bytes);
    let d0 = ulog_first_data(&bytes);
    let first_row_end = d0 + 3 + 34;
    // small_log: header, flag bits, format, parameter, then the subscription.
    let a_end = bounds[4];
    assert_eq!(bytes[bounds[3] + 2], b'A');
    let mut last = 0;
    for n in (16..bytes.len()).step_by(7) {
        let p = write_cut(&dir, "cut.ulg", &bytes, n);
        match open(&p) {
            Ok(log) => {
                assert!(n > d0, "a log from a cut at {n}, before the data at {d0}");
                assert_prefix(&log.imu, &full.imu, &format!("cut at {n}"));
                assert!(log.imu.len() >= last, "fewer rows from a longer file");
                last = log.imu.len();
                // Every complete data record before the cut is there.
                let complete = bounds.iter().filter(|&&e| e <= n && e > d0).count();
                assert!(log.imu.len() <= complete, "cut at {n}");
                if bounds.binary_search(&n).is_err() {
                    let note = notes(&log);
                    assert!(
                        note.contains(&format!("the file ends at byte {n} inside a record")),
                        "cut at {n}: {note}"
                    );
                }
            }
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(msg.contains("cut.ulg"), "{msg}");
                // Only a cut before the first data row is an error: before the data section
                // (which the first subscription starts) a clear one, after it "no IMU samples".
                assert!(
                    n < first_row_end,
                    "cut at {n} (a row complete at {first_row_end}): {msg}"
                );
                if n < a_end {
                    assert!(msg.contains("before its data section"), "{msg}");
                }
            }
        }
    }
    assert_eq!(last, 299, "the last cut leaves all rows but the cut one");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ulog_corrupt_records_are_skipped_and_reading_resumes() {
    let dir = scratch("salvage-ulog-corrupt");
    let bytes = small_log(400).bytes;
    let bounds = ulog_boundaries(&bytes);
    let d0 = ulog_first_data(&bytes);
    let mid = *bounds
        .iter()
        .find(|&&b| b > d0 + (bytes.len() - d0) / 2)
        .unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("a record's size field", {
            let mut b = bytes.clone();
            b[mid] = 0xFF;
            b[mid + 1] = 0xFF;
            b
        }),
        ("a record's type byte", {
            let mut b = bytes.clone();
            b[mid + 2] = 0;
            b
        }),
        ("a zeroed stretch of 200 bytes", {
            let mut b = bytes.clone();
            b[mid..mid + 200].fill(0);
            b
        }),
        ("a stretch of 0xFF", {
            let mut b = bytes.clone();
            b[mid + 1..mid + 100].fill(0xFF);
            b
        }),
    ];
    for (what, b) in cases {
        let log = open(&write_cut(&dir, "bad.ulg", &b, b.len())).unwrap();
        // Every row read is a row that was written (gyro x = k·10⁻³ at t = 1 + k·0.01 s), and
        // at most the rows the corrupt bytes touch are lost.
        for r in &log.imu {
            let k = ((r.t_s - 1.0) / 0.01).round();
            assert!(
                (r.gyr_rad_s.x - k * 1e-3).abs() < 1e-6,
                "{what}: a row not written: {r:?}"
            );
        }
        assert!(
            log.imu.len() >= 400 - 8,
            "{what}: {} rows of 400",
            log.imu.len()
        );
        assert!(log.imu.len() < 400, "{what}: nothing lost?");
        let note = notes(&log);
        assert!(
            note.contains("corrupt records skipped")
                || note.contains("records of a type ULog does not define skipped"),
            "{what}: {note}"
        );
    }
    // Corrupt definitions: a parameter whose key length runs past its record (the crate's
    // former panic) is skipped; a broken header is an error.
    let mut u = support::ulog::Ulog::default();
    u.format(support::ulog::SENSOR_COMBINED);
    u.record(b'P', &[200, b'f', b'l']);
    u.subscribe(0, 0, "sensor_combined");
    let p = support::ulog::sensor_combined(1_000_000, [0.0; 3], [0.0, 0.0, -9.81]);
    u.data(0, &p);
    let p2 = support::ulog::sensor_combined(1_010_000, [0.0; 3], [0.0, 0.0, -9.81]);
    u.data(0, &p2);
    let log = open(&write_cut(&dir, "p.ulg", &u.bytes, u.bytes.len())).unwrap();
    assert_eq!(log.imu.len(), 2);
    assert!(
        notes(&log).contains("1 corrupt records skipped"),
        "{:?}",
        log.notes
    );
    let mut b = bytes.clone();
    b[7] = 0x7F; // an unknown version is fine; a broken flag-bits record is not
    b[16 + 3 + 8] = 0x80; // an incompatible flag bit
    let e = open(&write_cut(&dir, "flags.ulg", &b, b.len())).unwrap_err();
    assert!(format!("{e:#}").contains("flags.ulg"), "{e:#}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn real_ulogs_cut_in_the_data_give_a_prefix_and_in_the_definitions_an_error() {
    let dir = scratch("salvage-ulog-real");
    for name in [
        "sample-small.ulg",
        "sample.ulg",
        "sitl_with_groundtruth.ulg",
    ] {
        let Some(src) = testdata(&format!("px4/{name}")) else {
            continue;
        };
        let bytes = std::fs::read(&src).unwrap();
        let full = open(&src).unwrap();
        let d0 = ulog_first_data(&bytes);
        for f in [0.1, 0.5, 0.9] {
            let n = d0 + ((bytes.len() - d0) as f64 * f) as usize;
            let log = open(&write_cut(&dir, name, &bytes, n)).unwrap();
            assert_prefix(&log.imu, &full.imu, &format!("{name} cut at {n}"));
            // The rows are spread over the data section about evenly.
            let share = log.imu.len() as f64 / full.imu.len() as f64;
            assert!(
                (share - f).abs() < 0.1,
                "{name} cut at {f}: {share:.3} of the rows"
            );
            assert!(
                notes(&log).contains(&format!("the file ends at byte {n}")),
                "{name}: {:?}",
                log.notes
            );
        }
        let e = open(&write_cut(&dir, name, &bytes, d0 / 2)).unwrap_err();
        assert!(
            format!("{e:#}").contains("before its data section"),
            "{name}: {e:#}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dataflash_cut_anywhere_gives_a_prefix_and_in_the_formats_an_error() {
    let Some(src) = testdata("ardupilot/test.BIN") else {
        return;
    };
    let dir = scratch("salvage-dataflash");
    let bytes = std::fs::read(&src).unwrap();
    let full = open(&src).unwrap();
    let mut last = 0;
    for k in 1..40 {
        let n = bytes.len() * k / 40 + k; // not on record boundaries, mostly
        let p = write_cut(&dir, "cut.bin", &bytes, n);
        match open(&p) {
            Ok(log) => {
                assert_prefix(&log.imu, &full.imu, &format!("cut at {n}"));
                assert!(log.imu.len() >= last);
                last = log.imu.len();
                // A cut between two records leaves a valid shorter log: nothing to say then.
                let between = bytes[n..].starts_with(&[0xA3, 0x95]);
                let note = notes(&log);
                assert!(
                    between || note.contains(&format!("the file ends at byte {n} inside a record")),
                    "cut at {n}: {note}"
                );
            }
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(msg.contains("cut.bin"), "{msg}");
                assert!(last == 0, "an error after a cut that gave rows: {msg}");
            }
        }
    }
    assert!(
        last as f64 > 0.9 * full.imu.len() as f64,
        "{last} of {}",
        full.imu.len()
    );
    // Inside the format records: a clear error.
    let e = open(&write_cut(&dir, "fmt.bin", &bytes, 1000)).unwrap_err();
    assert!(format!("{e:#}").contains("no data records"), "{e:#}");
    // A corrupt stretch in the middle: skipped, counted, the rest read.
    let mut b = bytes.clone();
    let m = b.len() / 2;
    b[m..m + 300].fill(0x55);
    let log = open(&write_cut(&dir, "mid.bin", &b, b.len())).unwrap();
    assert!(
        log.imu.len() >= full.imu.len() - 6,
        "{} of {}",
        log.imu.len(),
        full.imu.len()
    );
    assert!(
        notes(&log).contains("could not be decoded"),
        "{:?}",
        log.notes
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Offsets and lengths of the top-level chunk records of an MCAP file.
fn mcap_chunks(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = vec![];
    let mut p = 8;
    while p + 9 <= b.len() {
        let len = u64::from_le_bytes(b[p + 1..p + 9].try_into().unwrap()) as usize;
        if b[p] == 0x06 {
            v.push((p, 9 + len));
        }
        p += 9 + len;
    }
    v
}

#[test]
fn mcap_cut_anywhere_gives_the_messages_before_the_cut() {
    let dir = scratch("salvage-mcap-cut");
    for zstd in [false, true] {
        let p = dir.join("full.mcap");
        let layout = BagLayout {
            n_imu: 300,
            chunk_size: Some(8192),
            zstd,
            ..BagLayout::default()
        };
        write_bag(&p, layout);
        let bytes = std::fs::read(&p).unwrap();
        let full = open(&p).unwrap();
        assert_eq!(full.imu.len(), 300);
        assert!(mcap_chunks(&bytes).len() > 3, "several chunks");
        let mut last = 0;
        for k in 1..60 {
            let n = bytes.len() * k / 60;
            match open(&write_cut(&dir, "cut.mcap", &bytes, n)) {
                Ok(log) => {
                    assert_prefix(&log.imu, &full.imu, &format!("zstd {zstd}, cut at {n}"));
                    assert!(log.imu.len() >= last, "zstd {zstd}, cut at {n}");
                    last = log.imu.len();
                    // A cut in the summary after the data leaves all the data.
                    let note = notes(&log);
                    assert!(
                        log.imu.len() == 300 || note.contains(&format!("ends at byte {n}")),
                        "zstd {zstd}, cut at {n}: {note}"
                    );
                }
                Err(e) => assert!(last == 0, "zstd {zstd}, cut at {n}: {e:#}"),
            }
        }
        // The summary after the data is a few percent of the file: nearly every row is there
        // from a cut at 59/60.
        assert!(
            last >= 280,
            "zstd {zstd}: {last} rows of 300 at the last cut"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mcap_chunk_with_a_bad_crc_is_skipped_and_counted() {
    let dir = scratch("salvage-mcap-crc");
    let p = dir.join("full.mcap");
    let layout = BagLayout {
        n_imu: 300,
        chunk_size: Some(8192),
        ..BagLayout::default()
    };
    write_bag(&p, layout);
    let bytes = std::fs::read(&p).unwrap();
    let full = open(&p).unwrap();
    let chunks = mcap_chunks(&bytes);
    let (off, len) = chunks[1];
    let mut b = bytes.clone();
    b[off + len - 20] ^= 0x01; // inside the last message of the second chunk
    let log = open(&write_cut(&dir, "crc.mcap", &b, b.len())).unwrap();
    let note = notes(&log);
    assert!(
        note.contains(&format!(
            "1 chunks skipped ({len} bytes; the first at byte {off}"
        )),
        "{note}"
    );
    assert!(note.contains("crc") || note.contains("CRC"), "{note}");
    // The rows of the other chunks are all there, in order.
    let lost = full.imu.len() - log.imu.len();
    assert!(
        lost > 0 && lost < 60,
        "{lost} rows lost with one chunk of {}",
        chunks.len()
    );
    let mut j = 0;
    for r in &log.imu {
        while full.imu[j] != *r {
            j += 1;
        }
        j += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn real_bag_cut_at_90_percent_gives_at_least_85_percent_of_the_rows() {
    let Some(src) = testdata("ros2/sample_imu_mag/sample_imu_mag.mcap") else {
        return;
    };
    let dir = scratch("salvage-mcap-real");
    let bytes = std::fs::read(&src).unwrap();
    let full = open(&src).unwrap();
    let n = bytes.len() * 9 / 10;
    let log = open(&write_cut(&dir, "cut.mcap", &bytes, n)).unwrap();
    let share = log.imu.len() as f64 / full.imu.len() as f64;
    assert!(
        share >= 0.85,
        "{} of {} rows",
        log.imu.len(),
        full.imu.len()
    );
    assert_prefix(&log.imu, &full.imu, "cut at 90 %");
    let note = notes(&log);
    assert!(
        note.contains(&format!("the file ends at byte {n} inside a record")),
        "{note}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn gzip_csv_cut_mid_stream_gives_every_complete_row_and_a_note() {
    use attitude_io::{InputOptions, RecordReader};
    use std::io::Write;
    let dir = scratch("salvage-gzip");
    let mut text = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..3000 {
        text += &format!(
            "{:.3},{:.6},0,0,0,0,9.81\n",
            k as f64 * 0.01,
            k as f64 * 1e-4
        );
    }
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(text.as_bytes()).unwrap();
    let bytes = gz.finish().unwrap();
    let rows = |p: &Path| -> (Vec<attitude_io::Record>, attitude_io::ProblemCounts) {
        let mut r = RecordReader::open(p, &InputOptions::default()).unwrap();
        let v: Vec<_> = r.by_ref().map(|x| x.unwrap()).collect();
        (v, r.problems().clone())
    };
    let (full, problems) = rows(&write_cut(&dir, "full.csv.gz", &bytes, bytes.len()));
    assert_eq!(full.len(), 3000);
    assert!(problems.is_empty());
    let mut last = 0;
    for k in 1..20 {
        let n = bytes.len() * k / 20;
        let p = write_cut(&dir, "cut.csv.gz", &bytes, n);
        let (cut, problems) = rows(&p);
        // Every complete row, unchanged; none after the cut.
        assert!(
            cut.len() < 3000 && cut.len() >= last,
            "cut at {n}: {} rows",
            cut.len()
        );
        for (a, b) in cut.iter().zip(&full) {
            assert_eq!((a.t_s, a.gyr_rad_s), (b.t_s, b.gyr_rad_s), "cut at {n}");
        }
        last = cut.len();
        let note = problems.describe();
        assert!(
            note.contains(&format!(
                "the gzip stream ends early, at byte {n} of the file"
            )) && note.contains(&format!("the {} complete lines", cut.len() + 1)),
            "cut at {n}: {note}"
        );
        // Without salvage the cut is an error after the complete lines.
        let mut s = String::new();
        let e = std::io::Read::read_to_string(
            &mut attitude_io::csv::open_maybe_gz(&p).unwrap(),
            &mut s,
        )
        .unwrap_err();
        assert!(e.to_string().contains("ends early"), "{e}");
        assert!(s.ends_with('\n') && s.lines().count() == cut.len() + 1);
    }
    assert!(last > 2500, "{last} rows at the last cut");
    std::fs::remove_dir_all(&dir).ok();
}

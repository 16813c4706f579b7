//! Fuzz target: the log reader (`attitude_io`), on arbitrary file contents (plain or gzip, found
//! by content) with one of a few input-option sets (first byte), through both of its layers:
//! `RecordReader` (rows as records) and `SampleRows` (rows as filter samples, as `attitude run`
//! reads them), the samples fed to the robust filter. The contract (the crate's row rules):
//!
//! - it never panics, and every data row is either a sample or a reported skip: without an error
//!   each layer yields exactly one item per data row (counted independently with the `csv` crate
//!   over the same bytes, which also skips blank lines); the reader's problem counts agree with
//!   the problems of its records; an error (a broken file, or the first problem with `strict`)
//!   ends the stream, names the file, and comes after no more items than there are rows; a file
//!   the `csv` crate cannot read is never accepted without an error; a gzip stream cut short
//!   gives the rows of its complete lines and a note in the problem counts, exactly when it is
//!   cut;
//! - every record is sane: consecutive `index`, strictly increasing line numbers, finite sensor
//!   vectors, a unit quaternion; the rows without `row_invalid`/`dt_invalid` have finite,
//!   strictly increasing times; with `strict` no record has a problem;
//! - a sample of a skipped row has a NaN `dt` (so every filter leaves its state unchanged), a
//!   valid row's `dt` is positive (or NaN for a lone first valid row), and the robust filter's
//!   attitude stays a finite unit quaternion.
#![no_main]

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{OrientationFilter, Status};
use attitude_io::{
    AccUnit, GyrUnit, InputOptions, ProblemCounts, RecordReader, RowStatus, SampleRows, TimeUnit,
};
use libfuzzer_sys::fuzz_target;
use std::io::Read;
use std::path::{Path, PathBuf};

fn options(k: u8) -> InputOptions {
    let d = InputOptions::default();
    match k % 7 {
        0 => d,
        1 => InputOptions {
            no_header: true,
            ..d
        },
        2 => InputOptions {
            rate_hz: Some(100.0),
            ..d
        },
        3 => InputOptions {
            time_unit: TimeUnit::Ms,
            gyr_unit: GyrUnit::DegS,
            acc_unit: AccUnit::G,
            ..d
        },
        4 => InputOptions {
            col_t: Some("0".into()),
            col_gyr: Some("1,2,3".into()),
            col_acc: Some("4,5,6".into()),
            col_mag: Some("7,8,9".into()),
            ..d
        },
        5 => InputOptions {
            no_header: true,
            col_mag: Some("7,8,9".into()),
            col_q: Some("10,11,12,13".into()),
            rate_hz: Some(200.0),
            ..d
        },
        _ => InputOptions { strict: true, ..d },
    }
}

/// Data rows as the `csv` crate counts them with the reader's settings (`None`: it cannot read
/// the file), over the same text as the reader: a gzip stream cut short ends after its last
/// complete line (the reader notes the cut, [`check_records`] checks that it does).
fn count_rows(path: &Path, no_header: bool) -> Option<usize> {
    let (src, _) = attitude_io::csv::open_maybe_gz_salvaging(path).ok()?;
    let src: Box<dyn Read> = src;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(src);
    let mut rec = csv::ByteRecord::new();
    let mut n = 0usize;
    while rdr.read_byte_record(&mut rec).ok()? {
        n += 1;
    }
    Some(if no_header { n } else { n.checked_sub(1)? })
}

/// The file is a gzip stream cut short (read to its end through the salvaging opener).
fn gzip_is_cut(path: &Path) -> bool {
    let Ok((mut src, cut)) = attitude_io::csv::open_maybe_gz_salvaging(path) else {
        return false;
    };
    let _ = std::io::copy(&mut src, &mut std::io::sink());
    cut.note().is_some()
}

/// The file the input is written to: in memory (`/dev/shm`) where there is one (3× more
/// inputs per second than `/tmp` here), one per process.
fn temp_path() -> PathBuf {
    let shm = Path::new("/dev/shm");
    let dir = if shm.is_dir() {
        shm.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    dir.join(format!("attitude-fuzz-csv-{}.csv", std::process::id()))
}

/// An error that ends a stream must name the file.
fn check_error(e: &anyhow::Error, name: &str) {
    let msg = format!("{e:#}");
    assert!(
        msg.contains(name),
        "an error that does not name the file: {msg}"
    );
}

/// The records: counted, sane, problems as the counts say. Returns (items, ended by an error).
fn check_records(
    path: &Path,
    opts: &InputOptions,
    rows: Option<usize>,
    name: &str,
) -> (usize, bool) {
    let Ok(mut reader) = RecordReader::open(path, opts) else {
        return (0, true); // the whole file refused, with a reason (header, options)
    };
    let (mut n, mut err) = (0usize, false);
    let mut prev_line = 0;
    let mut prev_t: Option<f64> = None;
    let mut counts = ProblemCounts::default();
    for item in reader.by_ref() {
        let r = match item {
            Ok(r) => r,
            Err(e) => {
                check_error(&e, name);
                err = true;
                break;
            }
        };
        if let Some(rows) = rows {
            assert!(n < rows, "more records than the {rows} data rows");
        }
        assert_eq!(r.index as usize, n, "index");
        // Strictly: every record starts on a later line, whatever the line ends (`\r`-only files
        // once put every row on line 1: found by this target, fuzz/README.md).
        assert!(r.line > prev_line, "line {} after {prev_line}", r.line);
        prev_line = r.line;
        if opts.strict {
            assert!(
                r.problems.is_empty(),
                "strict, yet a record with problems: {r:?}"
            );
        }
        if r.row_status() == RowStatus::Ok {
            assert!(r.t_s.is_finite(), "time {}", r.t_s);
            if let Some(t) = prev_t {
                assert!(r.t_s > t, "time {} after {t}", r.t_s);
            }
            prev_t = Some(r.t_s);
        }
        for v in [r.gyr_rad_s, r.acc_m_s2, r.mag, r.dth_rad].iter().flatten() {
            assert!(v.iter().all(|c| c.is_finite()), "{v:?}");
        }
        if let Some(q) = r.q {
            assert!((q.coords.norm() - 1.0).abs() < 1e-9, "{q:?}");
        }
        counts.add(&r);
        n += 1;
    }
    if !err {
        let p = reader.problems();
        assert_eq!(
            (p.rows, &p.kinds),
            (counts.rows, &counts.kinds),
            "problem counts"
        );
        assert_eq!(
            p.notes.iter().any(|n| n.contains("gzip stream ends early")),
            gzip_is_cut(path),
            "a cut gzip stream not noted, or a note without a cut: {:?}",
            p.notes
        );
    }
    (n, err)
}

/// The samples, as `attitude run` reads them, through the robust filter.
fn check_samples(path: &Path, opts: &InputOptions, name: &str) -> (usize, bool) {
    let Ok(rows) = SampleRows::open(path, opts, false) else {
        return (0, true);
    };
    let mut filter = Robust::<f64>::new(RobustParams::default()).unwrap();
    let (mut n, mut valid) = (0usize, 0usize);
    for item in rows {
        let r = match item {
            Ok(r) => r,
            Err(e) => {
                check_error(&e, name);
                return (n, true);
            }
        };
        let st = filter.update(&r.sample);
        if r.row == RowStatus::Ok {
            let dt = r.sample.dt_s;
            assert!(
                dt > 0.0 || (valid == 0 && dt.is_nan()),
                "dt {dt} at line {}",
                r.line
            );
            valid += 1;
        } else {
            assert!(
                r.sample.dt_s.is_nan(),
                "a skipped row with dt {}",
                r.sample.dt_s
            );
            assert_eq!(st, Status::DT_INVALID);
        }
        let q = filter.attitude();
        assert!(q.coords.iter().all(|c| c.is_finite()), "{q:?}");
        assert!((q.coords.norm() - 1.0).abs() < 1e-12, "{q:?}");
        n += 1;
    }
    (n, false)
}

fuzz_target!(|data: &[u8]| {
    let Some((&k, file)) = data.split_first() else {
        return;
    };
    let opts = options(k);
    let path = temp_path();
    std::fs::write(&path, file).unwrap();
    let rows = count_rows(&path, opts.no_header);
    let name = path.display().to_string();
    for (n, err) in [
        check_records(&path, &opts, rows, &name),
        check_samples(&path, &opts, &name),
    ] {
        match rows {
            Some(rows) if !err => assert_eq!(n, rows, "rows dropped without an error"),
            None => assert!(err, "an unreadable file accepted without an error"),
            Some(_) => {}
        }
    }
});

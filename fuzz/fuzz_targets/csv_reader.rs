//! Fuzz target: the log reader (`attitude_io::RecordReader`), on arbitrary file contents (plain
//! or gzip, found by content) with one of a few input-option sets (first byte). The contract:
//!
//! - it never panics, and every data row is either a sample (an `Ok(Record)`) or accounted for
//!   by a reported error: without an error the reader yields exactly one record per data row
//!   (counted independently with the `csv` crate over the same bytes); with errors, it yields no
//!   more items than rows, every error names the file, and a file that the `csv` crate cannot
//!   read at all is never accepted silently;
//! - every record is sane: consecutive `index`, non-decreasing line numbers, finite and strictly
//!   increasing time, finite sensor vectors, a unit quaternion;
//! - the records, turned into samples as `attitude run` does, keep the default filter's attitude
//!   a finite unit quaternion.
//!
//! When the row rules change (bad cells as missing values, short rows as `row_invalid`), the
//! counting assertion stays: a skipped row must be reported, not dropped.
#![no_main]

use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude_io::{AccUnit, GyrUnit, InputOptions, RecordReader, TimeUnit};
use libfuzzer_sys::fuzz_target;
use std::io::Read;
use std::path::{Path, PathBuf};

fn options(k: u8) -> InputOptions {
    let d = InputOptions::default();
    match k % 6 {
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
        _ => InputOptions {
            no_header: true,
            col_mag: Some("7,8,9".into()),
            col_q: Some("10,11,12,13".into()),
            rate_hz: Some(200.0),
            ..d
        },
    }
}

/// Data rows as the `csv` crate counts them with the reader's settings (`None`: it cannot read
/// the file).
fn count_rows(path: &Path, no_header: bool) -> Option<usize> {
    let src: Box<dyn Read> = attitude_io::csv::open_maybe_gz(path).ok()?;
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

fuzz_target!(|data: &[u8]| {
    let Some((&k, file)) = data.split_first() else {
        return;
    };
    let opts = options(k);
    let path = temp_path();
    std::fs::write(&path, file).unwrap();
    let rows = count_rows(&path, opts.no_header);
    let name = path.display().to_string();
    let reader = match RecordReader::open(&path, &opts) {
        Ok(r) => r,
        Err(e) => {
            let msg = format!("{e:#}");
            assert!(!msg.is_empty());
            return; // the whole file refused, with a reason
        }
    };
    let mut filter = Robust::<f64>::new(RobustParams::default()).unwrap();
    let (mut oks, mut errs) = (0usize, 0usize);
    let mut prev: Option<(f64, u64)> = None;
    for item in reader {
        if let Some(n) = rows {
            assert!(oks + errs <= n, "more items than the {n} data rows");
        }
        match item {
            Ok(r) => {
                assert_eq!(r.index as usize, oks, "index");
                assert!(r.t_s.is_finite(), "time {}", r.t_s);
                let dt = match prev {
                    Some((t, line)) => {
                        assert!(r.t_s > t, "time {} after {t}", r.t_s);
                        // Not strictly: the `csv` crate counts lines by `\n`, so with `\r`-only
                        // line ends every row is on line 1 (found by this target; see
                        // fuzz/README.md).
                        assert!(r.line >= line, "line {} after {line}", r.line);
                        r.t_s - t
                    }
                    None => 0.01,
                };
                prev = Some((r.t_s, r.line));
                for v in [r.gyr_rad_s, r.acc_m_s2, r.mag, r.dth_rad].iter().flatten() {
                    assert!(v.iter().all(|c| c.is_finite()), "{v:?}");
                }
                if let Some(q) = r.q {
                    assert!((q.coords.norm() - 1.0).abs() < 1e-9, "{q:?}");
                }
                let nan = attitude::Vec3::repeat(f64::NAN);
                let s = ImuSample {
                    dt_s: dt,
                    gyr_rad_s: r.gyr_rad_s.unwrap_or(nan),
                    acc_m_s2: r.acc_m_s2,
                    mag: r.mag,
                };
                filter.update(&s);
                let q = filter.attitude();
                assert!(q.coords.iter().all(|c| c.is_finite()), "{q:?}");
                assert!((q.coords.norm() - 1.0).abs() < 1e-12, "{q:?}");
                oks += 1;
            }
            Err(e) => {
                let msg = format!("{e:#}");
                assert!(
                    msg.contains(&name),
                    "an error that does not name the file: {msg}"
                );
                errs += 1;
            }
        }
    }
    match rows {
        Some(n) if errs == 0 => assert_eq!(oks, n, "rows dropped without an error"),
        None => assert!(errs > 0, "an unreadable file accepted without an error"),
        Some(_) => {}
    }
});

//! `attitude run -o est.mcap` / `--format mcap`: the output chosen by the name or the flag (the
//! same bytes either way), CSV otherwise, and the refusals. What the file holds is checked by
//! reading it back: `crates/attitude-io/tests/mcap_out.rs` (the `mcap` crate) and
//! `python/tests/test_mcap_out.py` (Python's `mcap` and `mcap-ros2-support`).

mod common;
use common::{p, run, run_ok, stderr};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[test]
fn mcap_by_extension_or_flag_and_refusals() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = p(d, "car.csv");
    run_ok(&[
        "simulate",
        "flight",
        "--vehicle",
        "car",
        "--duration-s",
        "2",
        "-o",
        &log,
    ]);
    let by_name = p(d, "est.mcap");
    let by_upper = p(d, "est2.MCAP");
    let by_flag = p(d, "est.out");
    let csv = p(d, "est.csv");
    run_ok(&["run", &log, "-o", &by_name]);
    run_ok(&["run", &log, "-o", &by_upper]);
    run_ok(&["run", &log, "--format", "mcap", "-o", &by_flag]);
    run_ok(&["run", &log, "-o", &csv]);
    let a = std::fs::read(&by_name).unwrap();
    assert!(
        a.starts_with(MAGIC) && a.ends_with(MAGIC),
        "an MCAP file, complete"
    );
    assert_eq!(std::fs::read(&by_upper).unwrap(), a);
    assert_eq!(std::fs::read(&by_flag).unwrap(), a, "the flag = the name");
    let c = std::fs::read(&csv).unwrap();
    assert!(c.starts_with(b"t,q_w,"), "CSV otherwise");
    // --format csv wins over the name.
    let forced = p(d, "forced.mcap");
    run_ok(&["run", &log, "--format", "csv", "-o", &forced]);
    assert_eq!(std::fs::read(&forced).unwrap(), c);
    // Standard output cannot take an MCAP file; a folder's outputs are CSV files.
    let o = run(&["run", &log, "--format", "mcap", "-o", "-"]);
    assert!(
        !o.status.success() && stderr(&o).contains("needs a file"),
        "{}",
        stderr(&o)
    );
    let folder = d.join("logs");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(&log, folder.join("car.csv")).unwrap();
    let o = run(&[
        "run",
        folder.to_str().unwrap(),
        "--format",
        "mcap",
        "-o",
        &p(d, "out"),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("one file"),
        "{}",
        stderr(&o)
    );
}

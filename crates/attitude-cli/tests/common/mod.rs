//! Helpers shared by the end-to-end tests: run the `attitude` binary, read its output.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `attitude ARGS`.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_attitude"))
        .args(args)
        .output()
        .expect("run attitude")
}

/// Runs `attitude ARGS` and fails the test (with its stderr) unless it succeeds.
pub fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(
        o.status.success(),
        "attitude {args:?} failed:\n{}",
        stderr(&o)
    );
    o
}

/// The stderr of a run as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `dir/name` as a string argument.
pub fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_string_lossy().into_owned()
}

/// The lines of a text file.
pub fn lines(path: &str) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

/// `ATTITUDE_STRICT` is set (to anything but empty or `0`): a data set a test needs that is
/// missing fails the test instead of skipping it. CI sets it (`.ci/run`), where the clone sits
/// beside `../shared`; the Python suite's switch is `ATTITUDE_PY_STRICT`.
pub fn strict() -> bool {
    std::env::var_os("ATTITUDE_STRICT").is_some_and(|v| !v.is_empty() && v != "0")
}

/// A data set at `path` that a test needs is missing (`hint`: where it is looked for): a
/// failure under [`strict`], else a printed line and `None` (the test returns: skipped).
pub fn missing<T>(path: &Path, hint: &str) -> Option<T> {
    assert!(
        !strict(),
        "{} not found ({hint}), and ATTITUDE_STRICT is set",
        path.display()
    );
    println!("{} not found ({hint}): skipping", path.display());
    None
}

/// `logs/REL` of the real flight logs (`../shared/testdata`, or `$ATTITUDE_TESTDATA`), or
/// [`missing`] when it is not there.
pub fn testdata(rel: &str) -> Option<PathBuf> {
    let base = std::env::var_os("ATTITUDE_TESTDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata")
        });
    let p = base.join("logs").join(rel);
    if p.exists() {
        Some(p)
    } else {
        missing(&p, "../shared/testdata or $ATTITUDE_TESTDATA")
    }
}

/// The BROAD trial `NAME.csv.gz` (`../shared/data/broad`, or `$ATTITUDE_DATA/broad`), or
/// [`missing`] when it is not there.
pub fn broad_trial(name: &str) -> Option<PathBuf> {
    let base = std::env::var_os("ATTITUDE_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"));
    let p = base.join("broad").join(format!("{name}.csv.gz"));
    if p.is_file() {
        Some(p)
    } else {
        missing(&p, "../shared/data/broad or $ATTITUDE_DATA/broad")
    }
}

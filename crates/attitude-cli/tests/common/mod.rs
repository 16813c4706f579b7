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

/// `logs/REL` of the real flight logs (`../shared/testdata`, or `$ATTITUDE_TESTDATA`), or `None`
/// with a line saying the test is skipped when it is not there.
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
        println!(
            "{} not found (../shared/testdata or $ATTITUDE_TESTDATA): skipping",
            p.display()
        );
        None
    }
}

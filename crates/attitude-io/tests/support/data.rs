//! The real flight logs of `../shared/testdata` (or `$ATTITUDE_TESTDATA`), for tests that need
//! them: absent, a test skips with a line saying so, unless `ATTITUDE_STRICT` is set (CI), where
//! absent data is a failure, never a silent skip.
#![allow(dead_code)]

use std::path::PathBuf;

/// `ATTITUDE_STRICT` is set to something other than `0` or nothing.
pub fn strict() -> bool {
    std::env::var_os("ATTITUDE_STRICT").is_some_and(|v| !v.is_empty() && v != "0")
}

/// The testdata folder.
pub fn testdata_dir() -> PathBuf {
    std::env::var_os("ATTITUDE_TESTDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/testdata")
        })
}

/// `logs/REL` of the testdata, or `None` (the test skips; under `ATTITUDE_STRICT` it fails).
pub fn testdata(rel: &str) -> Option<PathBuf> {
    let p = testdata_dir().join("logs").join(rel);
    if p.exists() {
        return Some(p);
    }
    assert!(
        !strict(),
        "{} not found (../shared/testdata or $ATTITUDE_TESTDATA) and ATTITUDE_STRICT is set",
        p.display()
    );
    println!("{} not found: skipping", p.display());
    None
}

/// A directory of its own for one test, removed and made again.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("attitude-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

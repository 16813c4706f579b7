//! The last guard at a flight-log reader's boundary: a panic inside a reader (a bug, ours or a
//! decoder crate's, that a fuzzer has not found yet) becomes an error that names the file and
//! the byte offset the reader had reached, instead of ending the process (the CLI) or raising a
//! `PanicException` (Python).
//!
//! It is not the fix: every panic found is fixed where it happens (the crate copies in
//! `patches/`, docs/robustness.md). The default panic hook still prints its message to stderr,
//! so a panic caught here is visible in every test and fuzz run.

use anyhow::{anyhow, Result};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

thread_local! {
    /// Byte offset of the record the reader of this thread is decoding.
    static OFFSET: Cell<u64> = const { Cell::new(0) };
}

/// Tells the guard where the reader is: the byte offset of the record being decoded.
pub(crate) fn at_offset(offset: u64) {
    OFFSET.with(|o| o.set(offset));
}

/// Runs `read` for the file `path`; a panic becomes an error naming the file and the last
/// offset given to [`at_offset`].
pub(crate) fn guarded<T>(path: &Path, format: &str, read: impl FnOnce() -> Result<T>) -> Result<T> {
    at_offset(0);
    catch_unwind(AssertUnwindSafe(read)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(anyhow!(
            "{}: the {format} reader failed at or after byte {} (an internal error; please \
             report it with the file): {what}",
            path.display(),
            OFFSET.with(Cell::get)
        ))
    })
}

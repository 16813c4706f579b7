//! Fuzz target: the ArduPilot DataFlash reader (`attitude_io::log::dataflash`, the
//! `ardupilot-binlog` crate's decoder under it) on arbitrary bytes after the record magic
//! `A3 95`; the third input byte (the first record's type) is kept, the first chooses the log
//! options. The contract: `common/mod.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let dir = common::work_dir("dataflash");
    let path = dir.join("input.bin");
    std::fs::write(
        &path,
        common::with_magic(&attitude_io::log::DATAFLASH_MAGIC, data),
    )
    .unwrap();
    common::check_open(&path, &common::options(data.first().copied().unwrap_or(0)));
});

//! Fuzz target: the PX4 ULog reader (`attitude_io::log::ulog`, the `px4-ulog` crate's parser
//! under it) on arbitrary bytes after the ULog magic; the first input byte chooses the log
//! options. The contract: `common/mod.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

fuzz_target!(|data: &[u8]| {
    let dir = common::work_dir("ulog");
    let path = dir.join("input.ulg");
    std::fs::write(
        &path,
        common::with_magic(&attitude_io::log::ULOG_MAGIC, data),
    )
    .unwrap();
    common::check_open(&path, &common::options(data.first().copied().unwrap_or(0)));
});

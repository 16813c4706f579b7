//! Fuzz target: the ROS 2 bag reader on one MCAP file (`attitude_io::log::ros2`: the `mcap`
//! crate's records, the `cdr` crate's messages) on arbitrary bytes after the MCAP magic. The
//! first input byte chooses the log options and whether the chunk CRCs are kept: with an even
//! first byte every chunk's CRC field (and the data section's) is set to 0, "not computed" in
//! the MCAP spec, so that mutations inside a chunk reach its records and the CDR decoder instead
//! of only the CRC check. The contract: `common/mod.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;

mod common;

/// Sets the CRC fields of the top-level chunk (op 0x06) and data-end (op 0x0F) records to 0.
fn zero_crcs(b: &mut [u8]) {
    let mut p = 8usize;
    while p + 9 <= b.len() {
        let op = b[p];
        let len = u64::from_le_bytes(b[p + 1..p + 9].try_into().unwrap());
        let body = p + 9;
        match op {
            // Chunk: start, end, uncompressed size (u64 each), then the u32 CRC.
            0x06 if body + 28 <= b.len() => b[body + 24..body + 28].fill(0),
            0x0F if body + 4 <= b.len() => b[body..body + 4].fill(0),
            _ => {}
        }
        let Some(next) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)) else {
            return;
        };
        p = next;
    }
}

fuzz_target!(|data: &[u8]| {
    let dir = common::work_dir("mcap");
    let path = dir.join("input.mcap");
    let k = data.first().copied().unwrap_or(0);
    let mut bytes = common::with_magic(&attitude_io::log::MCAP_MAGIC, data);
    if k % 2 == 0 {
        zero_crcs(&mut bytes);
    }
    std::fs::write(&path, bytes).unwrap();
    common::check_open(&path, &common::options(k / 2));
});

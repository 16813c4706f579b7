//! Fuzz target: a ROS 2 bag folder whose `metadata.yaml` is the input (the reader's parse of
//! the storage identifier and `relative_file_paths`, `attitude_io::log::ros2`), next to a small
//! valid bag file `bag_0.mcap` written once per process. The contract: `common/mod.rs`; a file
//! list that names something outside the folder, or not a regular file (`/dev/zero`), is an
//! error, never read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

#[path = "../../crates/attitude-io/tests/support/bag.rs"]
mod bag;
mod common;

fn bag_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = common::work_dir("ros2-metadata").join("bag");
        std::fs::create_dir_all(&d).unwrap();
        bag::write_bag(
            &d.join("bag_0.mcap"),
            bag::BagLayout {
                n_imu: 20,
                ..Default::default()
            },
        );
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let dir = bag_dir();
    std::fs::write(dir.join("metadata.yaml"), data).unwrap();
    common::check_open(dir, &Default::default());
});

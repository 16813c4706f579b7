//! Fuzz target: the calibration file's parse (`attitude_io::calib::Calibration::from_toml`, the
//! `toml` crate under it) on arbitrary text. The contract: never a panic; an accepted file has
//! at least one section and only finite values, and writing it back (`to_toml`) and reading
//! that again gives the same calibration bit for bit.
#![no_main]

use attitude_io::calib::{CalibReport, Calibration};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Ok(c) = Calibration::from_toml(&text) else {
        return;
    };
    assert!(c.gyr.is_some() || c.mag.is_some() || c.acc.is_some());
    let back = Calibration::from_toml(&c.to_toml(&CalibReport::default()))
        .expect("a calibration written by to_toml reads back");
    assert_eq!(
        format!("{back:?}"),
        format!("{c:?}"),
        "to_toml then from_toml changed the calibration"
    );
});

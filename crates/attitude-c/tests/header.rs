//! `include/attitude.h` is what cbindgen generates from this crate: the test regenerates it and
//! fails when the checked-in file differs (`ATTITUDE_BLESS=1` rewrites it).

use std::path::Path;

#[test]
fn header_is_up_to_date() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config =
        cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("utf-8 header");
    let path = crate_dir.join("include/attitude.h");
    if std::env::var_os("ATTITUDE_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write include/attitude.h");
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/attitude.h is out of date: regenerate it with \
         `ATTITUDE_BLESS=1 cargo test -p attitude-c --test header` and commit it"
    );
}

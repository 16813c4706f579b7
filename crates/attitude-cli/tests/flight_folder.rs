//! `attitude run DIR -o OUT` over a folder that mixes CSV logs and flight logs (copies of the
//! real files of `../shared/testdata/logs`, or `$ATTITUDE_TESTDATA`; without them each test
//! prints a line and passes): flight logs found by content, a bag folder as one log, output
//! names that do not collide, the same outputs as one file at a time, and a cut or empty
//! flight log listed as failed with no output while the others succeed.

mod common;
use common::{run, run_ok, stderr, testdata};
use std::path::Path;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// A small CSV log at rest (FORMAT.md columns), 50 rows at 100 Hz.
fn small_csv(path: &Path) {
    let mut s = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n");
    for k in 0..50 {
        s += &format!("{},0,0,0,0,0,9.81,0,20,-40\n", k as f64 * 0.01);
    }
    std::fs::write(path, s).unwrap();
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

#[test]
fn folder_runs_flight_logs_beside_csv_and_lists_the_broken_ones() {
    let (Some(ulg), Some(bin), Some(bag), Some(small)) = (
        testdata("px4/sitl_with_groundtruth.ulg"),
        testdata("ardupilot/test.BIN"),
        testdata("ros2/sample_imu_mag"),
        testdata("px4/sample-small.ulg"),
    ) else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("in");
    std::fs::create_dir(&dir).unwrap();
    // Same stem, two formats: flight.ulg and flight.BIN must get two outputs.
    std::fs::copy(&ulg, dir.join("flight.ulg")).unwrap();
    std::fs::copy(&bin, dir.join("flight.BIN")).unwrap();
    // A DataFlash log under a name that says nothing: found by its content.
    std::fs::copy(&bin, dir.join("no_extension")).unwrap();
    copy_dir(&bag, &dir.join("bag"));
    small_csv(&dir.join("a.csv"));
    // Broken flight logs: a ULog cut after its first 3000 bytes (header, no data), and an
    // empty .bin; both must fail without output, the others succeed.
    let head = std::fs::read(&small).unwrap();
    std::fs::write(dir.join("cut.ulg"), &head[..3000]).unwrap();
    std::fs::write(dir.join("empty.bin"), b"").unwrap();
    // Neither CSV nor flight log: ignored, as before. A sub-folder without metadata.yaml too.
    std::fs::write(dir.join("README.md"), "notes\n").unwrap();
    std::fs::create_dir(dir.join("not_a_bag")).unwrap();

    let out = d.path().join("out");
    let o = run(&["run", &s(&dir), "-o", &s(&out)]);
    let e = stderr(&o);
    assert!(
        !o.status.success(),
        "a failed file makes the exit non-zero: {e}"
    );
    let tail = &e[e.find("2 of 7 files failed").expect(&e)..];
    assert!(
        tail.contains("cut.ulg:") && tail.contains("empty.bin: named .bin but not a flight log"),
        "failures listed at the end: {e}"
    );
    for ok in ["flight.ulg", "flight.BIN", "no_extension", "bag", "a.csv"] {
        assert!(!tail.contains(&format!("{ok}:")), "{ok} did not fail: {e}");
    }
    assert_eq!(
        names(&out),
        [
            "a.csv",
            "bag.csv",
            "flight.BIN.csv",
            "flight.ulg.csv",
            "no_extension.csv"
        ],
        "one output per good log, none for the broken ones, no temporary file"
    );
    // Each output is the single-file run's, byte for byte.
    let single = d.path().join("single");
    std::fs::create_dir(&single).unwrap();
    for (input, output) in [
        ("flight.ulg", "flight.ulg.csv"),
        ("flight.BIN", "flight.BIN.csv"),
        ("no_extension", "no_extension.csv"),
        ("bag", "bag.csv"),
        ("a.csv", "a.csv"),
    ] {
        let one = single.join(output);
        run_ok(&["run", &s(&dir.join(input)), "-o", &s(&one)]);
        assert_eq!(
            std::fs::read(out.join(output)).unwrap(),
            std::fs::read(&one).unwrap(),
            "{input}: folder run equals single run"
        );
    }
    let rows = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count() - 1;
    assert_eq!(rows(&out.join("bag.csv")), 17070, "one row per IMU sample");
    assert_eq!(rows(&out.join("flight.BIN.csv")), 45);
    assert_eq!(rows(&out.join("a.csv")), 50);

    // Without the broken ones the folder succeeds (exit 0).
    std::fs::remove_file(dir.join("cut.ulg")).unwrap();
    std::fs::remove_file(dir.join("empty.bin")).unwrap();
    let o = run(&["run", &s(&dir), "-o", &s(&d.path().join("out2"))]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A flight log whose `<name>.csv` is also a CSV file of the folder does not overwrite that
/// CSV's output: it fails with the reason, the CSV is run.
#[test]
fn folder_refuses_an_output_name_that_a_csv_already_has() {
    let Some(bin) = testdata("ardupilot/test.BIN") else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("in");
    std::fs::create_dir(&dir).unwrap();
    std::fs::copy(&bin, dir.join("x.BIN")).unwrap();
    small_csv(&dir.join("x.BIN.csv"));
    let out = d.path().join("out");
    let o = run(&["run", &s(&dir), "-o", &s(&out)]);
    let e = stderr(&o);
    assert!(!o.status.success(), "{e}");
    let tail = &e[e.find("1 of 2 files failed").expect(&e)..];
    assert!(
        tail.contains("x.BIN: its output x.BIN.csv is also the output of the CSV file"),
        "{e}"
    );
    assert_eq!(names(&out), ["x.BIN.csv"]);
    assert_eq!(
        std::fs::read_to_string(out.join("x.BIN.csv"))
            .unwrap()
            .lines()
            .count(),
        51,
        "the CSV's output (50 rows), not the flight log's (45)"
    );
}

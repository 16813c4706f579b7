//! `--imu-rotation` / `--mag-rotation` at the pipeline's input edge: a log rewritten under each
//! of the 24 right-angle alignments and run with the matching option gives the original
//! estimate bit for bit (online and offline, the IMU and a magnetometer mounted apart); roll,
//! pitch, yaw in quarter turns are the same alignments; flight logs take the same edge; bad
//! names are errors that say why.

mod common;

use attitude::rotation::mounting::AxisAlignment;
use attitude::Vec3;
use common::{p, run, run_ok, stderr, testdata};

/// The coning log of `simulate` with a magnetometer.
fn coning(dir: &std::path::Path) -> String {
    let f = p(dir, "coning.csv");
    run_ok(&[
        "simulate",
        "coning",
        "--half-angle-deg",
        "25",
        "--freq-hz",
        "0.4",
        "--rate-hz",
        "100",
        "--duration-s",
        "4",
        "--mag",
        "-o",
        &f,
    ]);
    f
}

/// The log with its gyro and accelerometer written in the axes of a sensor mounted by `imu`
/// and its magnetometer by `mag` (`v_sensor = C_sensor_body · v_body`: each cell is ± one
/// original cell, written in the shortest form that reads back to the same number).
fn rewrite(src: &str, dst: &str, imu: &AxisAlignment, mag: &AxisAlignment) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let groups = [
        ("gyr", imu.inverse()),
        ("acc", imu.inverse()),
        ("mag", mag.inverse()),
    ];
    let mut out = header.join(",") + "\n";
    for l in lines {
        let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
        for (g, a) in &groups {
            let idx = [
                col(&format!("{g}_x")),
                col(&format!("{g}_y")),
                col(&format!("{g}_z")),
            ];
            let v: Vec<f64> = idx.iter().map(|&i| cells[i].parse().unwrap()).collect();
            let w = a.apply(&Vec3::new(v[0], v[1], v[2]));
            for (k, &i) in idx.iter().enumerate() {
                cells[i] = format!("{}", w[k]);
            }
        }
        out += &(cells.join(",") + "\n");
    }
    std::fs::write(dst, out).unwrap();
}

fn run_out(args: &[&str], out: &str) -> String {
    run_ok(&[args, &["-o", out]].concat());
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn each_of_the_24_alignments_gives_the_original_estimate_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let want = run_out(&["run", &log], &p(d.path(), "want.csv"));
    let want_off = run_out(&["run", &log, "--offline"], &p(d.path(), "want-off.csv"));
    for (k, a) in AxisAlignment::all().iter().enumerate() {
        let name = a.to_string();
        let rot = p(d.path(), &format!("rot{k}.csv"));
        rewrite(&log, &rot, a, a);
        let got = run_out(
            &["run", &rot, &format!("--imu-rotation={name}")],
            &p(d.path(), &format!("got{k}.csv")),
        );
        assert!(got == want, "{name}: the estimate differs");
        if k % 6 == 5 {
            let got = run_out(
                &["run", &rot, "--offline", "--imu-rotation", &name],
                &p(d.path(), &format!("off{k}.csv")),
            );
            assert!(got == want_off, "{name} offline: the estimate differs");
        }
        // Without the option the estimate is another (except for the identity).
        if k > 0 && k % 6 == 1 {
            let other = run_out(&["run", &rot], &p(d.path(), &format!("no{k}.csv")));
            assert!(other != want, "{name}: the rotation changed nothing");
        }
    }
}

/// A magnetometer mounted apart: the IMU one way, the compass another, each undone by its own
/// option; roll, pitch, yaw in quarter turns are the named alignment, bit for bit.
#[test]
fn a_magnetometer_apart_and_angles() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let want = run_out(&["run", &log], &p(d.path(), "want.csv"));
    let imu = AxisAlignment::from_name("-Y+X+Z").unwrap();
    let mag = AxisAlignment::from_name("+X-Y-Z").unwrap();
    let rot = p(d.path(), "apart.csv");
    rewrite(&log, &rot, &imu, &mag);
    let o = run(&[
        "run",
        &rot,
        "--imu-rotation",
        "0,0,90",
        "--mag-rotation",
        "180,0,0",
        "-o",
        &p(d.path(), "got.csv"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(p(d.path(), "got.csv")).unwrap() == want);
    assert!(
        stderr(&o).contains("mounting applied: IMU -Y+X+Z, magnetometer +X-Y-Z"),
        "{}",
        stderr(&o)
    );
    // With the IMU's rotation only, the magnetometer is turned the IMU's way: not this log's.
    let wrong = run_out(
        &["run", &rot, "--imu-rotation", "-Y+X+Z"],
        &p(d.path(), "w.csv"),
    );
    assert!(wrong != want);
    // Any other angle is a rotation in f64: it runs and says so.
    let o = run(&[
        "run",
        &log,
        "--imu-rotation",
        "0,0,10",
        "-o",
        &p(d.path(), "r.csv"),
    ]);
    assert!(o.status.success() && stderr(&o).contains("roll 0°, pitch 0°, yaw 10°"));
    for (bad, why) in [
        ("+X+Y-Z", "mirror"),
        ("+X+X+Z", "twice"),
        ("north-up", "expected where body x, y, z point"),
        ("0,0", "expected"),
    ] {
        let o = run(&[
            "run",
            &log,
            &format!("--imu-rotation={bad}"),
            "-o",
            "/dev/null",
        ]);
        assert!(!o.status.success(), "{bad}");
        let e = stderr(&o);
        assert!(
            e.contains("--imu-rotation") && e.contains(why),
            "{bad}: {e}"
        );
    }
}

/// A flight log goes through the same edge: a ULog and its CSV export rotated the same way give
/// the same estimate (per-row filter and smoother), and not the unrotated one.
#[test]
fn flight_logs_take_the_same_edge() {
    let Some(log) = testdata("px4/sample-small.ulg") else {
        return;
    };
    let log = log.to_string_lossy().into_owned();
    let d = tempfile::tempdir().unwrap();
    let csv = p(d.path(), "export.csv");
    run_ok(&["export", &log, "-o", &csv]);
    let values = |path: &str| -> Vec<String> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(v, _)| v).to_string())
            .collect()
    };
    // `--no-aiding`: the export puts each GNSS fix on the IMU row at or after its time of
    // validity (FORMAT.md), so with the fixes in use the log and its CSV differ by that
    // rounding; the edge is what this compares.
    for (name, args) in [
        ("mahony", &["-f", "mahony", "--no-aiding"][..]),
        ("offline", &["--offline", "--no-aiding"][..]),
    ] {
        let rot = ["--imu-rotation", "+Y-X+Z", "--mag-rotation", "-X-Y+Z"];
        let (a, b, c) = (
            p(d.path(), &format!("{name}-log.csv")),
            p(d.path(), &format!("{name}-csv.csv")),
            p(d.path(), &format!("{name}-plain.csv")),
        );
        run_ok(&[&["run", &log, "-o", &a][..], args, &rot].concat());
        run_ok(&[&["run", &csv, "-o", &b][..], args, &rot].concat());
        run_ok(&[&["run", &log, "-o", &c][..], args].concat());
        assert!(values(&a) == values(&b), "{name}: log and CSV differ");
        assert!(
            values(&a) != values(&c),
            "{name}: the rotation changed nothing"
        );
    }
    // `attitude info` says what run would apply with the same options, and that nothing is
    // applied without them.
    let o = run(&["info", &log, "--imu-rotation", "+Y-X+Z"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("mounting   IMU +Y-X+Z, magnetometer +Y-X+Z"),
        "{out}"
    );
    let out = String::from_utf8_lossy(&run_ok(&["info", &log]).stdout).into_owned();
    assert!(out.contains("mounting   none"), "{out}");
    // The run's stderr names the mounting.
    let o = run(&[
        "run",
        &log,
        "--mag-rotation",
        "-X-Y+Z",
        "-o",
        &p(d.path(), "m.csv"),
    ]);
    assert!(
        stderr(&o).contains("mounting applied: IMU +X+Y+Z, magnetometer -X-Y+Z"),
        "{}",
        stderr(&o)
    );
}

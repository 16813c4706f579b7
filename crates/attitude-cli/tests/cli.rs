//! End-to-end tests of the `attitude` binary on small generated files.

use attitude::sim::{ConstantRate, Motion};
use attitude::{Quat, Vec3};
use std::collections::HashMap;
use std::path::Path;
use std::process::Output;

mod common;

use common::{p, run, run_ok, stderr};

/// Reads a plain numeric CSV: header and rows.
fn read_csv(path: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `attitude eval ... --csv`: the last row as name → cell.
fn eval_csv(args: &[&str]) -> HashMap<String, String> {
    let mut a = vec!["eval"];
    a.extend_from_slice(args);
    a.push("--csv");
    let o = run_ok(&a);
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let h: Vec<&str> = lines.next().unwrap().split(',').collect();
    let v: Vec<&str> = lines.last().unwrap().split(',').collect();
    h.iter()
        .zip(v)
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

fn num(m: &HashMap<String, String>, k: &str) -> f64 {
    m[k].parse()
        .unwrap_or_else(|_| panic!("{k} = '{}' not a number", m[k]))
}

fn simulate(dir: &Path, name: &str, rate: &str, dur: &str) -> String {
    let f = p(dir, name);
    run_ok(&[
        "simulate",
        "coning",
        "--half-angle-deg",
        "10",
        "--freq-hz",
        "1",
        "--rate-hz",
        rate,
        "--duration-s",
        dur,
        "--mag",
        "-o",
        &f,
    ]);
    f
}

fn integrate(input: &str, out: &str, method: &[&str]) -> Output {
    let mut a = vec!["integrate", "--method"];
    a.extend_from_slice(method);
    a.extend_from_slice(&[input, "-o", out]);
    run_ok(&a)
}

#[test]
fn simulate_writes_format_columns_and_exact_truth() {
    let d = tempfile::tempdir().unwrap();
    let f = simulate(d.path(), "sim.csv", "100", "1");
    let (h, rows) = read_csv(&f);
    assert_eq!(
        h.join(","),
        "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,q_w,q_x,q_y,q_z,dth_x,dth_y,dth_z"
    );
    assert_eq!(rows.len(), 101);
    for r in &rows {
        // |acc| = 9.81 and |q| = 1.
        let acc = (r[4] * r[4] + r[5] * r[5] + r[6] * r[6]).sqrt();
        assert!((acc - 9.81).abs() < 1e-12);
        let qn = (r[10..14].iter().map(|x| x * x).sum::<f64>()).sqrt();
        assert!((qn - 1.0).abs() < 1e-12);
        // acc is up in the body frame: q ⊗ acc ⊗ q* = (0, 0, 9.81).
        let q = attitude::rotation::quat_from_wxyz([r[10], r[11], r[12], r[13]]);
        let up = q * Vec3::new(r[4], r[5], r[6]);
        assert!((up - Vec3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
    }
    // Row 0 carries the increment over (-1/R, 0]: z part = -Ω(1 - cos α)/R.
    let om = std::f64::consts::TAU;
    let a = 10f64.to_radians();
    assert!((rows[0][16] + om * (1.0 - a.cos()) / 100.0).abs() < 1e-15);
}

#[test]
fn coning_round_trip_exp_rk1_rotvec() {
    let d = tempfile::tempdir().unwrap();
    let sim = simulate(d.path(), "sim.csv", "200", "2");
    let mut rmse = HashMap::new();
    for (name, m) in [
        ("exp", &["exp"][..]),
        ("rk1", &["rk1"][..]),
        ("rotvec", &["rotvec", "--samples", "2"][..]),
    ] {
        let out = p(d.path(), &format!("{name}.csv"));
        integrate(&sim, &out, m);
        let (h, rows) = read_csv(&out);
        assert_eq!(h.join(","), "t,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg");
        assert_eq!(rows[0][0], 0.0);
        let r = eval_csv(&[&out, "--truth", &sim]);
        rmse.insert(name, num(&r, "total_rmse_deg"));
    }
    // exp on exact ∫ω dt still has the (small) coning error; rk1 is far worse; the two-sample
    // rotation vector removes most of the coning error.
    assert!(rmse["exp"] < 5e-3, "{rmse:?}");
    assert!(rmse["rk1"] > 20.0 * rmse["exp"], "{rmse:?}");
    assert!(rmse["rotvec"] < 1e-2 * rmse["exp"], "{rmse:?}");
}

/// Writes a constant-rate log with exact increments (exp is exact on it).
fn constant_rate_file(path: &str, w: Vec3<f64>, rate_hz: f64, n: u64) {
    let m = ConstantRate {
        q0: Quat::from_euler_angles(0.1, 0.2, 0.3),
        w_body_rad_s: w,
    };
    attitude_cli::cmd::simulate::write_motion(&m, rate_hz, n, false, Path::new(path)).unwrap();
    // sanity: the motion's increment is ω·dt
    assert!((m.increment_body(0.0, 0.5) - w * 0.5).norm() < 1e-15);
}

#[test]
fn exp_from_exact_increments_is_exact() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "const.csv");
    constant_rate_file(&f, Vec3::new(0.3, -1.2, 2.0), 100.0, 501);
    let out = p(d.path(), "exp.csv");
    integrate(&f, &out, &["exp"]);
    let r = eval_csv(&[&out, "--truth", &f]);
    assert_eq!(num(&r, "evaluated"), 501.0);
    assert!(num(&r, "total_max_deg") < 1e-9, "{r:?}");
    let out1 = p(d.path(), "rk1.csv");
    integrate(&f, &out1, &["rk1"]);
    let r1 = eval_csv(&[&out1, "--truth", &f]);
    assert!(num(&r1, "total_max_deg") > 1e-3, "{r1:?}");
}

#[test]
fn gz_read_write_and_magic_bytes() {
    let d = tempfile::tempdir().unwrap();
    let plain = simulate(d.path(), "sim.csv", "100", "1");
    let gz = simulate(d.path(), "sim.csv.gz", "100", "1");
    let bytes = std::fs::read(&gz).unwrap();
    assert_eq!(&bytes[..2], &[0x1f, 0x8b]);
    // A gzip file with a .csv name is recognized by its magic bytes.
    let disguised = p(d.path(), "disguised.csv");
    std::fs::write(&disguised, &bytes).unwrap();
    let o1 = p(d.path(), "o1.csv");
    let o2 = p(d.path(), "o2.csv.gz");
    let o3 = p(d.path(), "o3.csv");
    integrate(&plain, &o1, &["rk2"]);
    integrate(&gz, &o2, &["rk2"]);
    integrate(&disguised, &o3, &["rk2"]);
    assert_eq!(std::fs::read(&o2).unwrap()[..2], [0x1f, 0x8b]);
    let a = eval_csv(&[&o1, "--truth", &plain]);
    let b = eval_csv(&[&o2, "--truth", &gz]);
    assert_eq!(a["total_rmse_deg"], b["total_rmse_deg"]);
    assert_eq!(std::fs::read(&o1).unwrap(), std::fs::read(&o3).unwrap());
}

/// Rewrites a FORMAT.md file with other names, deg/s, g, milliseconds and a column order.
fn to_user_format(src: &str, dst: &str) {
    let (h, rows) = read_csv(src);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let mut s = String::from("time_ms,ax,ay,az,extra,wx,wy,wz,qw,qx,qy,qz\n");
    for r in rows {
        let deg = 180.0 / std::f64::consts::PI;
        s += &format!(
            "{},{},{},{},hello,{},{},{},{},{},{},{}\n",
            r[col("t")] * 1000.0,
            r[col("acc_x")] / 9.80665,
            r[col("acc_y")] / 9.80665,
            r[col("acc_z")] / 9.80665,
            r[col("gyr_x")] * deg,
            r[col("gyr_y")] * deg,
            r[col("gyr_z")] * deg,
            r[col("q_w")],
            r[col("q_x")],
            r[col("q_y")],
            r[col("q_z")],
        );
    }
    std::fs::write(dst, s).unwrap();
}

#[test]
fn unit_and_column_options_give_the_same_result() {
    let d = tempfile::tempdir().unwrap();
    let sim = simulate(d.path(), "sim.csv", "100", "1");
    let user = p(d.path(), "user.csv");
    to_user_format(&sim, &user);
    let a = p(d.path(), "a.csv");
    let b = p(d.path(), "b.csv");
    integrate(&sim, &a, &["rk4"]);
    run_ok(&[
        "integrate",
        "--method",
        "rk4",
        &user,
        "-o",
        &b,
        "--col-t",
        "time_ms",
        "--time-unit",
        "ms",
        "--col-gyr",
        "wx,wy,wz",
        "--gyr-unit",
        "deg/s",
        "--col-acc",
        "1,2,3",
        "--acc-unit",
        "g",
        "--col-q",
        "qw,qx,qy,qz",
    ]);
    let (_, ra) = read_csv(&a);
    let (_, rb) = read_csv(&b);
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x[0] - y[0]).abs() < 1e-12);
        for k in 1..5 {
            assert!((x[k] - y[k]).abs() < 1e-12, "{x:?} vs {y:?}");
        }
    }
    // No header, positions, fixed rate: t = k / 100.
    let nh = p(d.path(), "nh.csv");
    let text = std::fs::read_to_string(&user).unwrap();
    std::fs::write(&nh, text.split_once('\n').unwrap().1).unwrap();
    let c = p(d.path(), "c.csv");
    run_ok(&[
        "integrate",
        "--method",
        "rk4",
        &nh,
        "-o",
        &c,
        "--no-header",
        "--rate-hz",
        "100",
        "--col-gyr",
        "5,6,7",
        "--gyr-unit",
        "deg/s",
        "--col-acc",
        "1,2,3",
        "--col-q",
        "8,9,10,11",
    ]);
    let (_, rc) = read_csv(&c);
    for (x, y) in ra.iter().zip(&rc) {
        for k in 0..5 {
            assert!((x[k] - y[k]).abs() < 1e-12, "{x:?} vs {y:?}");
        }
    }
}

/// `--mag-unit`: a coning log with its field in mG, G or nT, read with the matching unit, is
/// the µT log: `calibrate` reports the same field norm in µT (44.721 µT, the simulator's
/// (0, 20, −40) µT), and `run` gives the same estimate (to rounding; the filters use only the
/// field's direction and relative norm changes, so this part holds for any scale); an unknown
/// unit is refused by name.
#[test]
fn mag_unit_gives_the_same_estimate() {
    let d = tempfile::tempdir().unwrap();
    let sim = p(d.path(), "sim.csv");
    run_ok(&[
        "simulate",
        "coning",
        "--half-angle-deg",
        "20",
        "--freq-hz",
        "0.5",
        "--rate-hz",
        "100",
        "--duration-s",
        "4",
        "--mag",
        "-o",
        &sim,
    ]);
    let est_ut = p(d.path(), "ut.csv");
    run_ok(&["run", &sim, "-o", &est_ut]);
    let (_, want) = read_csv(&est_ut);
    let (header, rows) = read_csv(&sim);
    let mag: Vec<usize> = ["mag_x", "mag_y", "mag_z"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    for (unit, per_ut) in [("mG", 10.0), ("G", 0.01), ("nT", 1000.0)] {
        let f = p(d.path(), &format!("{unit}.csv"));
        let mut text = header.join(",") + "\n";
        for r in &rows {
            let cells: Vec<String> = r
                .iter()
                .enumerate()
                .map(|(k, v)| if mag.contains(&k) { v * per_ut } else { *v }.to_string())
                .collect();
            text += &(cells.join(",") + "\n");
        }
        std::fs::write(&f, text).unwrap();
        let est = p(d.path(), &format!("{unit}.est.csv"));
        run_ok(&["run", &f, "-o", &est, "--mag-unit", unit]);
        let (_, got) = read_csv(&est);
        let o = run(&[
            "calibrate",
            &f,
            "-o",
            &p(d.path(), "c.toml"),
            "--mag-unit",
            unit,
        ]);
        assert!(
            stderr(&o).contains("|m| = 44.721 µT"),
            "{unit}: {}",
            stderr(&o)
        );
        assert_eq!(got.len(), want.len());
        for (x, y) in got.iter().zip(&want) {
            for k in 1..5 {
                assert!((x[k] - y[k]).abs() < 1e-9, "{unit}: {x:?} vs {y:?}");
            }
        }
    }
    let o = run(&["run", &sim, "-o", &est_ut, "--mag-unit", "gauss"]);
    assert!(!o.status.success() && stderr(&o).contains("--mag-unit"));
}

/// A header without a required column is an error in every mode (the row rules, and
/// `--strict`, are tested in `rows.rs`).
#[test]
fn missing_columns_are_errors() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "no_gyr_z.csv");
    std::fs::write(&f, "t,gyr_x,gyr_y,acc_x\n0,0,0,0\n").unwrap();
    let out = p(d.path(), "o.csv");
    let o = run(&["integrate", "--method", "rk1", &f, "-o", &out]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("no_gyr_z.csv") && e.contains("missing column 'gyr_z'"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    // A missing column given by override names it too.
    let o = run(&[
        "integrate",
        "--method",
        "rk1",
        &f,
        "-o",
        &out,
        "--col-gyr",
        "wx,wy,wz",
    ]);
    assert!(stderr(&o).contains("missing column 'wx'"), "{}", stderr(&o));
    assert!(!Path::new(&out).exists());
}

#[test]
fn nan_and_empty_cells_are_missing_values() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "gaps.csv");
    std::fs::write(
        &f,
        "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,q_w,q_x,q_y,q_z,movement,note\n\
         0.00,0,0,0.1,0,0,9.8,1,0,0,0,1,a\n\
         0.01,0,0,0.1,,,,1,0,0,0,1,b\n\
         0.02,0,NaN,0.1,0,0,9.8,,,,,1,c\n\
         0.03,0,0,0.1,0,0,9.8,NaN,0,0,0,0,d\n\
         0.04,0,0,0.1,0,0,9.8,1,0,0,0,1,e\n",
    )
    .unwrap();
    let out = p(d.path(), "o.csv");
    let o = integrate(&f, &out, &["rk1"]);
    // The gyro NaN on row 0.02 makes the updates into and out of it hold.
    assert!(stderr(&o).contains("2 update(s) held"), "{}", stderr(&o));
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 5);
    assert_eq!(rows[2][1..5], rows[1][1..5]);
    assert_eq!(rows[3][1..5], rows[2][1..5]);
    let r = eval_csv(&[&out, "--truth", &f]);
    assert_eq!(r["truth_rows"], "5");
    assert_eq!(r["excluded"], "1");
    assert_eq!(r["no_truth"], "1");
    assert_eq!(r["evaluated"], "3");
}

#[test]
fn leftover_rows_reported() {
    let d = tempfile::tempdir().unwrap();
    let sim = simulate(d.path(), "sim.csv", "100", "0.1"); // 11 rows = 10 intervals
    let out = p(d.path(), "o.csv");
    let o = integrate(&sim, &out, &["rotvec", "--samples", "3"]);
    assert!(
        stderr(&o).contains("last 1 row(s)") && stderr(&o).contains("not integrated"),
        "{}",
        stderr(&o)
    );
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 4); // t0 + 3 updates of 3 intervals
    assert!((rows[3][0] - 0.09).abs() < 1e-15);
}

#[test]
fn euler_singularity_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "pitch.csv");
    let m = ConstantRate {
        q0: Quat::identity(),
        w_body_rad_s: Vec3::new(0.0, 2.0, 0.0),
    };
    attitude_cli::cmd::simulate::write_motion(&m, 100.0, 101, false, Path::new(&f)).unwrap();
    let o = run(&[
        "integrate",
        "--method",
        "euler-angles",
        &f,
        "-o",
        &p(d.path(), "o.csv"),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("pitch.csv:") && e.contains("t = 0.") && e.contains("singular"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    // A failed run leaves no file at the output path, nor a temporary beside it.
    assert!(!d.path().join("o.csv").exists());
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
}

/// Writes a truth file and an estimate file with `est = Rz(offset) ⊗ Ry(tilt) ⊗ gt`.
fn offset_files(dir: &Path, heading_deg: f64, tilt_deg: f64) -> (String, String) {
    let truth = p(dir, "truth.csv");
    let est = p(dir, "est.csv");
    let mut t = String::from("t,q_w,q_x,q_y,q_z\n");
    let mut e = String::from("t,q_w,q_x,q_y,q_z\n");
    let off = Quat::from_axis_angle(&Vec3::z_axis(), heading_deg.to_radians())
        * Quat::from_axis_angle(&Vec3::y_axis(), tilt_deg.to_radians());
    for k in 0..50 {
        let tk = k as f64 * 0.01;
        let gt = Quat::from_euler_angles(0.3 * tk, -0.2, 2.0 * tk);
        let es = off * gt;
        t += &format!("{tk},{},{},{},{}\n", gt.w, gt.i, gt.j, gt.k);
        e += &format!("{tk},{},{},{},{}\n", es.w, es.i, es.j, es.k);
    }
    std::fs::write(&truth, t).unwrap();
    std::fs::write(&est, e).unwrap();
    (est, truth)
}

#[test]
fn metric_pure_heading_and_pure_tilt() {
    let d = tempfile::tempdir().unwrap();
    let (est, truth) = offset_files(d.path(), 10.0, 0.0);
    let r = eval_csv(&[&est, "--truth", &truth]);
    for k in ["total_rmse_deg", "total_max_deg", "heading_rmse_deg"] {
        assert!((num(&r, k) - 10.0).abs() < 1e-9, "{k}: {r:?}");
    }
    assert!(num(&r, "inclination_rmse_deg") < 1e-9);
    // 6D removes the offset.
    let r6 = eval_csv(&[&est, "--truth", &truth, "--mode", "6d"]);
    assert!(
        (num(&r6, "heading_offset_deg") - 10.0).abs() < 1e-9,
        "{r6:?}"
    );
    assert!(num(&r6, "total_max_deg") < 1e-9, "{r6:?}");

    let d2 = tempfile::tempdir().unwrap();
    let (est, truth) = offset_files(d2.path(), 0.0, 3.0);
    let r = eval_csv(&[&est, "--truth", &truth]);
    assert!((num(&r, "total_rmse_deg") - 3.0).abs() < 1e-9);
    assert!((num(&r, "inclination_rmse_deg") - 3.0).abs() < 1e-9);
    assert!(num(&r, "heading_rmse_deg") < 1e-9);
    let r6 = eval_csv(&[&est, "--truth", &truth, "--mode", "6d"]);
    assert!((num(&r6, "total_rmse_deg") - 3.0).abs() < 1e-9);
}

#[test]
fn eval_table_and_time_matching() {
    let d = tempfile::tempdir().unwrap();
    let (est, truth) = offset_files(d.path(), 5.0, 0.0);
    // Thin the estimate to every other row and jitter its times by 1 ms (< half of 10 ms).
    let text = std::fs::read_to_string(&est).unwrap();
    let mut thin = String::from("t,q_w,q_x,q_y,q_z\n");
    for (k, l) in text.lines().skip(1).enumerate() {
        if k % 2 == 0 {
            let (t, rest) = l.split_once(',').unwrap();
            thin += &format!("{},{rest}\n", t.parse::<f64>().unwrap() + 0.001);
        }
    }
    let thin_f = p(d.path(), "thin.csv");
    std::fs::write(&thin_f, thin).unwrap();
    let r = eval_csv(&[&thin_f, "--truth", &truth]);
    assert_eq!(r["evaluated"], "25");
    assert_eq!(r["no_estimate"], "25");
    assert_eq!(r["estimate_unmatched"], "0");
    let o = run_ok(&["eval", &thin_f, "--truth", &truth]);
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("25 evaluated of 50 truth rows"), "{s}");
    assert!(s.contains("total") && s.contains("5.0000"), "{s}");
    // --movement-only needs the column.
    let o = run(&["eval", &thin_f, "--truth", &truth, "--movement-only"]);
    assert!(!o.status.success() && stderr(&o).contains("movement"));
}

#[test]
fn eval_batch_over_directories() {
    let d = tempfile::tempdir().unwrap();
    let tdir = d.path().join("truth");
    let edir = d.path().join("est");
    std::fs::create_dir_all(&tdir).unwrap();
    std::fs::create_dir_all(&edir).unwrap();
    let a = simulate(&tdir, "a.csv.gz", "100", "1");
    let b = simulate(&tdir, "b.csv", "50", "1");
    integrate(&a, &p(&edir, "a.csv"), &["exp"]);
    integrate(&b, &p(&edir, "b.csv.gz"), &["rk1"]);
    let o = run_ok(&[
        "eval",
        "--truth-dir",
        tdir.to_str().unwrap(),
        "--est-dir",
        edir.to_str().unwrap(),
        "--csv",
        "--jobs",
        "2",
    ]);
    let s = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = s.lines().collect();
    assert_eq!(lines.len(), 4, "{s}");
    assert!(
        lines[1].starts_with("a,") && lines[2].starts_with("b,") && lines[3].starts_with("mean,")
    );
    let col = lines[0]
        .split(',')
        .position(|h| h == "total_rmse_deg")
        .unwrap();
    let v: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!((v[2] - 0.5 * (v[0] + v[1])).abs() < 1e-12);
    let o = run_ok(&[
        "eval",
        "--truth-dir",
        tdir.to_str().unwrap(),
        "--est-dir",
        edir.to_str().unwrap(),
    ]);
    assert!(String::from_utf8(o.stdout)
        .unwrap()
        .contains("mean RMSE over 2 trials"));
}

#[test]
fn broad_truth_against_itself() {
    let Some(f) = common::broad_trial("01_undisturbed_slow_rotation_A") else {
        return;
    };
    let f = f.to_str().unwrap();
    let r = eval_csv(&[f, "--truth", f]);
    assert_eq!(r["truth_rows"], "56940");
    assert!(num(&r, "total_max_deg") < 1e-10, "{r:?}");
    // movement samples with truth: a real subset of the rows.
    let n = num(&r, "evaluated");
    assert!(n > 30000.0 && n < 56940.0, "{r:?}");
}

#[test]
fn eval_estimate_column_options() {
    let d = tempfile::tempdir().unwrap();
    let (est, truth) = offset_files(d.path(), 4.0, 0.0);
    // Rename the estimate's columns and swap to x,y,z,w order.
    let text = std::fs::read_to_string(&est).unwrap();
    let mut s = String::from("time,qx,qy,qz,qw\n");
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        s += &format!("{},{},{},{},{}\n", c[0], c[2], c[3], c[4], c[1]);
    }
    let other = p(d.path(), "other.csv");
    std::fs::write(&other, s).unwrap();
    let r = eval_csv(&[
        &other,
        "--truth",
        &truth,
        "--est-col-t",
        "time",
        "--est-col-q",
        "qw,qx,qy,qz",
    ]);
    assert!((num(&r, "heading_rmse_deg") - 4.0).abs() < 1e-9, "{r:?}");
}

#[test]
fn integrate_to_stdout_and_no_sample_warning() {
    let d = tempfile::tempdir().unwrap();
    let sim = simulate(d.path(), "sim.csv", "10", "1");
    let o = run_ok(&["integrate", "-m", "exp", &sim, "-o", "-"]);
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(out.starts_with("t,q_w,q_x,q_y,q_z,roll_deg,pitch_deg,yaw_deg\n"));
    assert_eq!(out.lines().count(), 12);
    assert!(stderr(&o).contains("11 rows"), "{}", stderr(&o));
    // An estimate at other times: nothing matches, a warning says why.
    let est = p(d.path(), "late.csv");
    std::fs::write(&est, "t,q_w,q_x,q_y,q_z\n100,1,0,0,0\n").unwrap();
    let o = run_ok(&["eval", &est, "--truth", &sim]);
    assert!(stderr(&o).contains("no sample evaluated"), "{}", stderr(&o));
}

#[test]
fn increment_methods_use_dth_columns_when_present() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "const.csv");
    constant_rate_file(&f, Vec3::new(0.3, -1.2, 2.0), 100.0, 101);
    // Zero the gyro columns: only dth still describes the motion.
    let (h, rows) = read_csv(&f);
    let mut s = h.join(",") + "\n";
    for r in rows {
        let mut r = r;
        r[1..4].copy_from_slice(&[0.0; 3]);
        s += &r
            .iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",");
        s += "\n";
    }
    let z = p(d.path(), "zero_gyr.csv");
    std::fs::write(&z, s).unwrap();
    let a = p(d.path(), "a.csv");
    let b = p(d.path(), "b.csv");
    let o = integrate(&z, &a, &["exp"]);
    assert!(stderr(&o).contains("gyro input: dth_* increments"));
    run_ok(&["integrate", "-m", "exp", "--ignore-dth", &z, "-o", &b]);
    let ra = eval_csv(&[&a, "--truth", &f]);
    let rb = eval_csv(&[&b, "--truth", &f]);
    assert!(num(&ra, "total_max_deg") < 1e-9, "{ra:?}");
    assert!(num(&rb, "total_max_deg") > 10.0, "{rb:?}");
    // dcm is an increment method too: from dth alone it gives what it gives from the rates of
    // the original file (for a constant rate the trapezoid increment is exact), and its own
    // error stays the method's, |ω|³h²/3 per second (2.36 rad/s, h = 0.01 s: 0.025° after 1 s).
    let c = p(d.path(), "c.csv");
    let o = integrate(&z, &c, &["dcm"]);
    assert!(stderr(&o).contains("gyro input: dth_* increments"));
    let r = p(d.path(), "r.csv");
    run_ok(&["integrate", "-m", "dcm", "--ignore-dth", &f, "-o", &r]);
    let (rc, rr) = (
        eval_csv(&[&c, "--truth", &f]),
        eval_csv(&[&r, "--truth", &f]),
    );
    let (ec, er) = (num(&rc, "total_max_deg"), num(&rr, "total_max_deg"));
    assert!(
        (ec - er).abs() < 1e-9 && ec < 0.03 && ec > 0.01,
        "{rc:?} {rr:?}"
    );
}

/// The help speaks to users: no "(issue N)" in any subcommand's help, and `run --help` lists
/// every status flag of the status column (each bit's name as `Status` prints it), with the
/// tuning defaults taken from Rust (Mahony's kp = 2.0 shown as `[default: 2]`).
#[test]
fn help_names_every_status_flag_and_no_issue_numbers() {
    let subs = [
        "simulate",
        "integrate",
        "run",
        "eval",
        "plot",
        "bench",
        "demo",
        "info",
        "calibrate",
        "export",
        "noise",
    ];
    for sub in subs {
        let o = run(&[sub, "--help"]);
        if !o.status.success() {
            continue; // a subcommand this build does not have
        }
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(!help.contains("(issue "), "{sub} --help: {help}");
    }
    for sub in [["simulate", "faults"], ["simulate", "flight"]] {
        let o = run_ok(&[sub[0], sub[1], "--help"]);
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(!help.contains("(issue "), "{sub:?} --help: {help}");
    }
    let o = run_ok(&["run", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for bit in 0..16 {
        let name = attitude::filter::Status(1 << bit).to_string();
        let listed = help
            .lines()
            .any(|l| l.trim_start().split([' ', ',']).any(|w| w == name));
        assert!(listed, "run --help does not list `{name}`");
    }
    assert!(help.contains("[default: 2]"), "{help}");
    assert!(
        !help.contains("--acc-gate "),
        "the deprecated flag is hidden"
    );
}

/// `attitude bench` takes `run`'s tuning options: they reach the filter's construction (an
/// invalid value is refused by the filter's validation, naming the field), a filter-specific
/// option restricts the timing to its filter, and `--no-mag` times 6D only.
#[test]
fn bench_takes_the_filters_options() {
    let quick = ["--min-time-s", "0.001", "--repeats", "1"];
    let bench = |extra: &[&str]| {
        let mut a = vec!["bench"];
        a.extend_from_slice(&quick);
        a.extend_from_slice(extra);
        run(&a)
    };
    let rows = |o: &Output| -> Vec<Vec<String>> {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    // The tutorial's configuration (rk1, Kp 2, Ki 0.001 per sample at 100 Hz) times mahony only.
    let o = bench(&["--method", "rk1", "--kp", "2", "--ki", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = rows(&o);
    assert_eq!(r.len(), 4, "f32/f64 × 6d/9d: {r:?}");
    assert!(r
        .iter()
        .all(|c| c[0] == "mahony" && c[3].parse::<f64>().unwrap() > 0.0));
    // --beta: madgwick only; --no-mag: 6d only.
    let r = rows(&bench(&["--beta", "0.2", "--no-mag"]));
    assert_eq!(r.len(), 2, "{r:?}");
    assert!(r.iter().all(|c| c[0] == "madgwick" && c[2] == "6d"));
    // Values reach the validation; options of another filter are refused.
    let o = bench(&["-f", "mahony", "--kp", "-1"]);
    assert!(
        !o.status.success() && stderr(&o).contains("kp"),
        "{}",
        stderr(&o)
    );
    let o = bench(&["-f", "robust", "--beta", "0.2"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--beta"),
        "{}",
        stderr(&o)
    );
    let o = bench(&["--kp", "2", "--beta", "0.2"]);
    assert!(!o.status.success(), "{}", stderr(&o));
    // A common option applies to every filter.
    let r = rows(&bench(&["--method", "rk2", "--no-mag"]));
    assert_eq!(r.len(), 6, "{r:?}");
}

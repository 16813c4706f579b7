//! `attitude noise`: a simulated static log of known noise densities, the TOML keys users'
//! scripts read, the plot and curve files, `--rest`, and the errors.

mod common;

use attitude::sim::rng::SplitMix64;
use common::{p, run, run_ok, stderr};
use std::fmt::Write as _;

const GYR_N: f64 = 0.0005; // rad/s/√Hz
const ACC_N: f64 = 0.005; // m/s²/√Hz
const FS: f64 = 100.0;

/// A static log (FORMAT.md columns): white noise of the densities above on a gyro bias and on
/// gravity, `n` rows at `FS` from `t0`; rows in `moving` rotate at 1 rad/s about x instead.
fn static_log(seed: u64, n: usize, t0: f64, moving: std::ops::Range<usize>) -> String {
    let mut rng = SplitMix64::new(seed);
    let (sg, sa) = (GYR_N * FS.sqrt(), ACC_N * FS.sqrt());
    let mut s = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    for k in 0..n {
        let spin = if moving.contains(&k) { 1.0 } else { 0.0 };
        let ang = spin * (k - moving.start.min(k)) as f64 / FS;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            t0 + k as f64 / FS,
            0.01 + spin + sg * rng.normal(),
            -0.02 + sg * rng.normal(),
            0.005 + sg * rng.normal(),
            sa * rng.normal(),
            9.81 * ang.sin() + sa * rng.normal(),
            9.81 * ang.cos() + sa * rng.normal(),
        );
    }
    s
}

fn table<'a>(doc: &'a toml::Table, sec: &str) -> &'a toml::Table {
    doc[sec].as_table().unwrap_or_else(|| panic!("[{sec}]"))
}

fn xyz(t: &toml::Table, key: &str) -> [f64; 3] {
    let a = t[key].as_array().unwrap_or_else(|| panic!("{key}"));
    assert_eq!(a.len(), 3, "{key}");
    [0, 1, 2].map(|i| a[i].as_float().unwrap())
}

/// 5 minutes at 100 Hz of white noise: the file has every documented key, ARW and VRW within
/// 10 % of the simulated densities on each axis (and within their stated error ×3), the Allan
/// deviation at 1 s (the robust filter's rest-bias noise) is N too, the random walk is only an
/// upper bound (none was simulated), so the implied bias random walk is left as a comment;
/// `run --params` is not needed to read it as TOML.
#[test]
fn white_noise_log_gives_its_densities() {
    let d = tempfile::tempdir().unwrap();
    let log = p(d.path(), "static.csv");
    std::fs::write(&log, static_log(1, 30_000, 0.0, 0..0)).unwrap();
    let (toml_path, png, svg, csv) = (
        p(d.path(), "noise.toml"),
        p(d.path(), "allan.png"),
        p(d.path(), "allan.svg"),
        p(d.path(), "curve.csv"),
    );
    let o = run_ok(&[
        "noise", &log, "-o", &toml_path, "--plot", &png, "--curve", &csv,
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("gyr (rad/s): 1 segments, 30000 samples"),
        "{out}"
    );
    let text = std::fs::read_to_string(&toml_path).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let (g, a) = (table(&doc, "gyr"), table(&doc, "acc"));
    for (t, white_key, truth) in [
        (g, "arw_rad_s_sqrt_hz", GYR_N),
        (a, "vrw_m_s2_sqrt_hz", ACC_N),
    ] {
        let w = xyz(t, white_key);
        let e = xyz(t, &format!("{}_rel_error", &white_key[..3]));
        for i in 0..3 {
            let rel = w[i] / truth - 1.0;
            assert!(
                rel.abs() < 0.1 && rel.abs() < 3.0 * e[i] + 0.01,
                "{white_key}[{i}] {rel}"
            );
        }
    }
    for key in ["bias_instability_rad_s", "rrw_rad_s2_sqrt_hz", "adev_1s"] {
        assert!(xyz(g, key).iter().all(|x| *x > 0.0), "{key}");
    }
    for key in ["bias_instability_m_s2", "rrw_m_s3_sqrt_hz"] {
        assert!(xyz(a, key).iter().all(|x| *x > 0.0), "{key}");
    }
    assert_eq!(g["rrw_upper_bound"].as_array().unwrap().len(), 3);
    assert!(g["rrw_upper_bound"]
        .as_array()
        .unwrap()
        .iter()
        .all(|b| b.as_bool() == Some(true)));
    let rest = table(&doc, "robust")["bias_sigma_rest_rad_s"]
        .as_float()
        .unwrap();
    assert!((rest / GYR_N - 1.0).abs() < 0.1, "{rest}");
    assert!(!table(&doc, "robust").contains_key("bias_rw_rad_s_sqrt_s"));
    let gn = table(&doc, "offline")["gyr_noise_rad_s_sqrt_hz"]
        .as_float()
        .unwrap();
    assert!((gn / GYR_N - 1.0).abs() < 0.1, "{gn}");
    // The plot (PNG signature; SVG text) and the curve (6 axes, τ from one sample).
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    run_ok(&["noise", &log, "--plot", &svg]);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let c = std::fs::read_to_string(&csv).unwrap();
    assert!(c.starts_with("sensor,axis,cluster_size,tau_s,adev,rel_error,clusters\n"));
    for axis in ["\ngyr,x,1,0.0", "\ngyr,z,1,0.0", "\nacc,y,1,0.0"] {
        assert!(c.contains(axis), "{axis}");
    }
}

/// `--rest` keeps only the rest segments: a log with 20 s of rotation between two rests gives
/// two segments and the white-noise densities of the rests; without it the rotation is one
/// uniform run (and ruins the curve). Two files pool their segments.
#[test]
fn rest_segments_and_pooled_files() {
    let d = tempfile::tempdir().unwrap();
    let log = p(d.path(), "moving.csv");
    std::fs::write(&log, static_log(2, 20_000, 0.0, 8_000..10_000)).unwrap();
    let o = run_ok(&["noise", &log, "--rest"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("gyr (rad/s): 2 segments"), "{out}");
    let o = run_ok(&["noise", &log]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("gyr (rad/s): 1 segments"));
    let second = p(d.path(), "second.csv");
    std::fs::write(&second, static_log(3, 5_000, 100.0, 0..0)).unwrap();
    let toml_path = p(d.path(), "n.toml");
    let o = run_ok(&["noise", &log, &second, "--rest", "-o", &toml_path]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("gyr (rad/s): 3 segments"));
    let doc: toml::Table = std::fs::read_to_string(&toml_path)
        .unwrap()
        .parse()
        .unwrap();
    let w = xyz(table(&doc, "gyr"), "arw_rad_s_sqrt_hz");
    assert!(w.iter().all(|x| (x / GYR_N - 1.0).abs() < 0.1), "{w:?}");
}

/// Logs at different rates, a log without samples, and a bad plot name are errors that say why.
#[test]
fn errors_say_why() {
    let d = tempfile::tempdir().unwrap();
    let a = p(d.path(), "a.csv");
    std::fs::write(&a, static_log(4, 2_000, 0.0, 0..0)).unwrap();
    let b = p(d.path(), "b.csv");
    let half: String = static_log(5, 2_000, 0.0, 0..0)
        .lines()
        .enumerate()
        .filter(|(k, _)| *k == 0 || k % 2 == 1)
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    std::fs::write(&b, half).unwrap();
    let o = run(&["noise", &a, &b]);
    assert!(
        !o.status.success() && stderr(&o).contains("one rate"),
        "{}",
        stderr(&o)
    );
    let empty = p(d.path(), "empty.csv");
    std::fs::write(&empty, "t,gyr_x,gyr_y,gyr_z\n").unwrap();
    let o = run(&["noise", &empty]);
    assert!(
        !o.status.success() && stderr(&o).contains("empty.csv"),
        "{}",
        stderr(&o)
    );
    let o = run(&["noise", &a, "--plot", &p(d.path(), "x.jpg")]);
    assert!(!o.status.success() && stderr(&o).contains(".png or .svg"));
    assert!(!stderr(&o).contains("panicked"));
}

//! The C API seen from C: compiles `tests/c/test_api.c` with the system C compiler (`cc`, or
//! `$CC`) against the static library cargo built for this test, runs it (it checks every function
//! and bad argument itself, see the file), and compares the filter outputs it writes with the Rust
//! filters run on the same samples: status and quaternion bit for bit, in `double` and in `float`,
//! and the robust filter's per-sample 1σ (`att_robust_*_get_sigma`) bit for bit with the core's
//! `Robust::sigma_tilt_heading_rad`.

use std::path::{Path, PathBuf};
use std::process::Command;

use attitude::filter::madgwick::{Madgwick, MadgwickParams};
use attitude::filter::mahony::{Mahony, MahonyParams};
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::rotation::quat_to_wxyz;
use attitude::{Quat, Real, Vec3};

/// One input row (f64; the float runs round each value to nearest, as C's `(float)` does).
struct Row {
    dt_s: f64,
    gyr: [f64; 3],
    acc: Option<[f64; 3]>,
    mag: Option<[f64; 3]>,
}

/// A deterministic flight: smooth body rates, a gyro bias, sensor noise, and the events a real
/// log has — a missing accelerometer sample, a magnetometer at a quarter of the rate, NaN
/// magnetometer readings, a zero and a large time step.
fn rows() -> Vec<Row> {
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut noise = move |sigma: f64| {
        // xorshift64*, then a sum of four uniforms (approximately Gaussian).
        let mut s = 0.0;
        for _ in 0..4 {
            seed ^= seed >> 12;
            seed ^= seed << 25;
            seed ^= seed >> 27;
            let u = (seed.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
            s += u - 0.5;
        }
        s * sigma * (3.0f64).sqrt()
    };
    let (g_nav, m_nav) = (Vec3::new(0.0, 0.0, 9.81), Vec3::new(0.0, 20.0, -40.0));
    let bias = Vec3::new(0.01, -0.005, 0.003);
    let mut q = Quat::<f64>::identity();
    let mut out = Vec::new();
    for k in 0..4000 {
        let t = k as f64 * 0.01;
        let w = Vec3::new(
            0.8 * (0.5 * t).sin(),
            0.6 * (0.3 * t).cos(),
            0.4 * (0.2 * t + 1.0).sin(),
        );
        q *= Quat::from_scaled_axis(w * 0.01);
        let acc = q.inverse_transform_vector(&g_nav);
        let mag = q.inverse_transform_vector(&m_nav);
        let gyr = w + bias;
        let n3 = |v: Vec3<f64>, s: f64, n: &mut dyn FnMut(f64) -> f64| {
            [v.x + n(s), v.y + n(s), v.z + n(s)]
        };
        let mut row = Row {
            dt_s: match k {
                1000 => 0.0,
                2000 => 0.5,
                _ => 0.01,
            },
            gyr: n3(gyr, 0.002, &mut noise),
            acc: Some(n3(acc, 0.05, &mut noise)),
            mag: (k % 4 == 0).then(|| n3(mag, 0.3, &mut noise)),
        };
        if k % 97 == 0 {
            row.acc = None;
        }
        if k % 131 == 0 {
            row.mag = Some([f64::NAN; 3]);
        }
        out.push(row);
    }
    out
}

fn write_rows(path: &Path, rows: &[Row]) {
    let mut s = String::new();
    for r in rows {
        let mut v = vec![r.dt_s];
        v.extend(r.gyr);
        v.extend(r.acc.unwrap_or([0.0; 3]));
        v.extend(r.mag.unwrap_or([0.0; 3]));
        for x in v {
            s.push_str(&format!("{:016x} ", x.to_bits()));
        }
        s.push_str(&format!(
            "{} {}\n",
            r.acc.is_some() as u8,
            r.mag.is_some() as u8
        ));
    }
    std::fs::write(path, s).unwrap();
}

/// The Rust filter's rows: status and the quaternion's bits, formatted like the C program's.
fn expected<T: Real, F: OrientationFilter<T>>(
    mut f: F,
    rows: &[Row],
    bits: fn(T) -> String,
) -> Vec<String> {
    let v = |a: [f64; 3]| Vec3::new(T::lit(a[0]), T::lit(a[1]), T::lit(a[2]));
    rows.iter()
        .map(|r| {
            let st = f.update(&ImuSample {
                dt_s: T::lit(r.dt_s),
                gyr_rad_s: v(r.gyr),
                acc_m_s2: r.acc.map(v),
                mag: r.mag.map(v),
            });
            let q = quat_to_wxyz(&f.attitude());
            format!(
                "{} {} {} {} {}",
                st.0,
                bits(q[0]),
                bits(q[1]),
                bits(q[2]),
                bits(q[3])
            )
        })
        .collect()
}

/// The core's `Robust::sigma_tilt_heading_rad` after each row, as the bits the C program writes.
fn expected_sigma<T: Real>(mut f: Robust<T>, rows: &[Row], bits: fn(T) -> String) -> Vec<String> {
    let v = |a: [f64; 3]| Vec3::new(T::lit(a[0]), T::lit(a[1]), T::lit(a[2]));
    rows.iter()
        .map(|r| {
            f.update(&ImuSample {
                dt_s: T::lit(r.dt_s),
                gyr_rad_s: v(r.gyr),
                acc_m_s2: r.acc.map(v),
                mag: r.mag.map(v),
            });
            let (tilt, heading) = f.sigma_tilt_heading_rad();
            format!("{} {}", bits(tilt), bits(heading))
        })
        .collect()
}

fn bits32(x: f32) -> String {
    format!("{:08x}", x.to_bits())
}

fn bits64(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

/// `target/<profile>`: the test binary is `target/<profile>/deps/c_api-<hash>`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().to_path_buf()
}

/// Compiles a C program against the static library; returns the executable.
pub fn compile_c(sources: &[&Path], out: &Path) -> PathBuf {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    // `cargo build` puts the library in target/<profile>; `cargo test` alone leaves it in deps/.
    // The newer of the two: a `cargo build` before a change leaves a stale copy in the first.
    let lib = [profile_dir(), profile_dir().join("deps")]
        .into_iter()
        .map(|d| d.join("libattitude_c.a"))
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .max()
        .map(|(_, p)| p)
        .unwrap_or_else(|| profile_dir().join("libattitude_c.a"));
    assert!(
        lib.exists(),
        "{} not built (cargo builds it with this test)",
        lib.display()
    );
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args([
            "-std=c99",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
        ])
        .arg("-I")
        .arg(crate_dir.join("include"))
        .args(sources)
        .arg(&lib)
        .args(["-lm", "-lpthread", "-ldl"])
        .arg("-o")
        .arg(out)
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(status.success(), "the C compiler failed on {sources:?}");
    out.to_path_buf()
}

#[test]
fn c_tests_pass_and_match_the_rust_filters() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("attitude-c-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let exe = compile_c(
        &[&crate_dir.join("tests/c/test_api.c")],
        &dir.join("test_api"),
    );
    let rows = rows();
    let input = dir.join("samples.txt");
    write_rows(&input, &rows);

    let out = Command::new(&exe).arg(&input).arg(&dir).output().unwrap();
    print!("{}", String::from_utf8_lossy(&out.stdout));
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the C tests failed (see above)");

    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "robust_f32",
            expected(
                Robust::<f32>::new(RobustParams::default()).unwrap(),
                &rows,
                bits32,
            ),
        ),
        (
            "robust_f64",
            expected(
                Robust::<f64>::new(RobustParams::default()).unwrap(),
                &rows,
                bits64,
            ),
        ),
        (
            "mahony_f32",
            expected(
                Mahony::<f32>::new(MahonyParams::default()).unwrap(),
                &rows,
                bits32,
            ),
        ),
        (
            "mahony_f64",
            expected(
                Mahony::<f64>::new(MahonyParams::default()).unwrap(),
                &rows,
                bits64,
            ),
        ),
        (
            "madgwick_f32",
            expected(
                Madgwick::<f32>::new(MadgwickParams::default()).unwrap(),
                &rows,
                bits32,
            ),
        ),
        (
            "madgwick_f64",
            expected(
                Madgwick::<f64>::new(MadgwickParams::default()).unwrap(),
                &rows,
                bits64,
            ),
        ),
        (
            "robust_sigma_f32",
            expected_sigma(
                Robust::<f32>::new(RobustParams::default()).unwrap(),
                &rows,
                bits32,
            ),
        ),
        (
            "robust_sigma_f64",
            expected_sigma(
                Robust::<f64>::new(RobustParams::default()).unwrap(),
                &rows,
                bits64,
            ),
        ),
    ];
    for (name, want) in cases {
        let got = std::fs::read_to_string(dir.join(format!("{name}.txt"))).unwrap();
        let got: Vec<&str> = got.lines().collect();
        assert_eq!(
            got.len(),
            rows.len(),
            "{name}: one output row per input row"
        );
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                *g, w,
                "{name}: row {k} differs between C and Rust (status q_w q_x q_y q_z bits, \
                 or sigma_tilt_rad sigma_heading_rad bits)"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

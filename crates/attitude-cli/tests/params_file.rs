//! `--params FILE`: a TOML section per filter (the Rust field names) under the flags; the file
//! `attitude noise -o` writes; errors that name the file and the key.

mod common;

use common::{p, run, run_ok, stderr};

fn coning(dir: &std::path::Path) -> String {
    let f = p(dir, "coning.csv");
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
        "6",
        "--mag",
        "-o",
        &f,
    ]);
    f
}

/// `attitude run ARGS -o OUT`, the output text.
fn est(dir: &std::path::Path, name: &str, args: &[&str]) -> String {
    let out = p(dir, name);
    let mut a = vec!["run"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["-o", &out]);
    run_ok(&a);
    std::fs::read_to_string(out).unwrap()
}

/// A file's section gives the same estimate, bit for bit, as the flag of the same parameter
/// (every filter; a common field too); a flag given beside the file wins.
#[test]
fn file_sections_equal_the_flags_and_flags_win() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let file = p(d.path(), "params.toml");
    std::fs::write(
        &file,
        "[robust]\ntau_acc_s = 5.0\n\n[mahony]\nkp = 1.5\nki = 0.2\n\n[madgwick]\nbeta_rad_s = 0.05\nuse_mag = false\n",
    )
    .unwrap();
    let plain = est(d.path(), "plain.csv", &[&log]);
    let by_file = est(d.path(), "file.csv", &[&log, "--params", &file]);
    let by_flag = est(d.path(), "flag.csv", &[&log, "--tau-acc-s", "5"]);
    assert!(by_file == by_flag, "by_file != by_flag");
    assert!(by_file != plain, "by_file == plain");
    let flag_wins = est(
        d.path(),
        "wins.csv",
        &[&log, "--params", &file, "--tau-acc-s", "3"],
    );
    assert!(flag_wins == plain, "--tau-acc-s 3 is the default");
    let m_file = est(
        d.path(),
        "mf.csv",
        &[&log, "-f", "mahony", "--params", &file],
    );
    let m_flag = est(
        d.path(),
        "mg.csv",
        &[&log, "-f", "mahony", "--kp", "1.5", "--ki", "0.2"],
    );
    assert!(m_file == m_flag, "m_file != m_flag");
    let g_file = est(
        d.path(),
        "gf.csv",
        &[&log, "-f", "madgwick", "--params", &file],
    );
    let g_flag = est(
        d.path(),
        "gg.csv",
        &[&log, "-f", "madgwick", "--beta", "0.05", "--no-mag"],
    );
    assert!(g_file == g_flag, "g_file != g_flag");
    // An `Option` field whose default is none (the rejection gate) is set by a number.
    let gate = p(d.path(), "gate.toml");
    std::fs::write(&gate, "[robust]\nacc_rejection_m_s2 = 2.0\n").unwrap();
    let gate_file = est(d.path(), "gatef.csv", &[&log, "--params", &gate]);
    let gate_flag = est(d.path(), "gateg.csv", &[&log, "--acc-rejection-m-s2", "2"]);
    assert!(gate_file == gate_flag, "acc_rejection_m_s2");
    // The offline smoother's section.
    let off = p(d.path(), "off.toml");
    std::fs::write(
        &off,
        "[offline]\nvel_sigma_m_s = 5\nvel_sigma_max_m_s = 5\n",
    )
    .unwrap();
    let o_file = est(d.path(), "of.csv", &[&log, "--offline", "--params", &off]);
    let o_flag = est(
        d.path(),
        "og.csv",
        &[&log, "--offline", "--offline-vel-sigma-m-s", "5"],
    );
    assert!(o_file == o_flag, "o_file != o_flag");
    // bench reads the file too.
    run_ok(&[
        "bench",
        "--input",
        &log,
        "--params",
        &file,
        "--min-time-s",
        "0.001",
        "--repeats",
        "1",
        "-f",
        "mahony",
    ]);
}

/// The deprecated no-ops still run, with a warning on stderr and the estimate unchanged bit for
/// bit: `acc_gate_ref_tau_s` in a `--params` file (`RobustParams::DEPRECATED`) and `--acc-gate`.
#[test]
fn deprecated_options_warn_and_change_nothing() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let plain_out = p(d.path(), "plain.csv");
    let o = run_ok(&["run", &log, "-o", &plain_out]);
    assert!(!stderr(&o).contains("deprecated"), "{}", stderr(&o));
    let plain = std::fs::read_to_string(&plain_out).unwrap();
    let file = p(d.path(), "old.toml");
    std::fs::write(&file, "[robust]\nacc_gate_ref_tau_s = 5.0\n").unwrap();
    for (name, args) in [
        ("file", vec!["--params", file.as_str()]),
        ("flag", vec!["--acc-gate"]),
    ] {
        let out = p(d.path(), &format!("{name}.csv"));
        let mut a = vec!["run", log.as_str()];
        a.extend_from_slice(&args);
        a.extend_from_slice(&["-o", &out]);
        let o = run_ok(&a);
        let e = stderr(&o);
        let what = if name == "file" {
            "[robust] acc_gate_ref_tau_s is deprecated"
        } else {
            "--acc-gate is deprecated"
        };
        assert!(e.contains("warning: ") && e.contains(what), "{name}: {e}");
        assert!(std::fs::read_to_string(&out).unwrap() == plain, "{name}");
    }
}

/// What `attitude noise -o` writes is a parameter file: run reads its [robust] section (on the
/// static log itself, the implied bias_sigma_rest_rad_s changes the rest bias estimate) and
/// skips its [gyr] and [acc] figures.
#[test]
fn the_noise_file_is_a_parameter_file() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let still = p(d.path(), "still.csv");
    let mut text = String::from("t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
    let mut rng = attitude::sim::rng::SplitMix64::new(9);
    for k in 0..6000 {
        let n = |r: &mut attitude::sim::rng::SplitMix64, s: f64| s * r.normal();
        text += &format!(
            "{},{},{},{},{},{},{}\n",
            k as f64 / 100.0,
            n(&mut rng, 0.003),
            n(&mut rng, 0.003),
            n(&mut rng, 0.003),
            n(&mut rng, 0.03),
            n(&mut rng, 0.03),
            9.81 + n(&mut rng, 0.03)
        );
    }
    std::fs::write(&still, text).unwrap();
    let noise = p(d.path(), "noise.toml");
    run_ok(&["noise", &still, "-o", &noise]);
    let written = std::fs::read_to_string(&noise).unwrap();
    assert!(written.contains("[gyr]") && written.contains("\nbias_sigma_rest_rad_s = "));
    let plain = est(d.path(), "plain.csv", &[&still]);
    let with = est(d.path(), "noise.csv", &[&still, "--params", &noise]);
    assert!(plain != with, "plain == with");
    run_ok(&[
        "run",
        &log,
        "--offline",
        "--params",
        &noise,
        "-o",
        &p(d.path(), "off.csv"),
    ]);
}

/// Unknown keys and sections, keys outside a section, wrong types, out-of-range values and a
/// missing file: errors naming the file and the key.
#[test]
fn bad_files_are_errors_naming_file_and_key() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let cases = [
        (
            "[robust]\ntau_acc = 4\n",
            vec!["tau_acc", "[robust]", "tau_acc_s"],
        ),
        ("[robsut]\ntau_acc_s = 4\n", vec!["[robsut]", "[robust]"]),
        ("tau_acc_s = 4\n", vec!["tau_acc_s", "outside a section"]),
        ("[mahony]\nkp = \"fast\"\n", vec!["[mahony]", "fast"]),
        ("[robust]\ntau_acc_s = -1.0\n", vec!["tau_acc_s", "> 0"]),
        (
            "[offline]\nvel_sigma_m_s = -1.0\n",
            vec!["[offline] vel_sigma_m_s"],
        ),
        ("[robust\n", vec!["not a TOML file"]),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let f = p(d.path(), &format!("bad{i}.toml"));
        std::fs::write(&f, text).unwrap();
        let offline = text.contains("[offline]");
        let mut args = vec!["run", &log, "--params", &f, "-o", "/dev/null"];
        if offline {
            args.push("--offline");
        }
        let o = run(&args);
        let e = stderr(&o);
        assert!(!o.status.success(), "{text}");
        assert!(e.contains(&format!("bad{i}.toml")), "{text}: {e}");
        for w in want {
            assert!(e.contains(w), "{text}: `{w}` not in {e}");
        }
        assert!(!e.contains("panicked"), "{e}");
    }
    let o = run(&[
        "run",
        &log,
        "--params",
        &p(d.path(), "missing.toml"),
        "-o",
        "/dev/null",
    ]);
    assert!(!o.status.success() && stderr(&o).contains("missing.toml"));
}

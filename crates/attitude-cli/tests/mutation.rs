//! The mutation campaign (docs/robustness.md, "Crafted and truncated logs"): every real log of
//! `../shared/testdata` (PX4 ULog ×3, ArduPilot DataFlash, the ROS 2 bag) and a BROAD trial as
//! CSV.gz, each copied with random damage — byte flips, a cut, a spliced block, a duplicated
//! block, a zeroed page, or several of them — and each copy given to `attitude info`, `run`,
//! `run --offline` and `eval`, one process each. Every process must end with rows or a clear
//! error: exit 0 with its output, or exit 1 with an `error:` message; never a panic (not even
//! one caught by the readers' last guard: the panic message counts), never a signal, never
//! longer than the time bound, never more than the memory bound (peak RSS of the process,
//! from `wait4`; each process also runs under an address-space limit, so that a runaway
//! allocation fails, and is counted, without taking the machine's memory).
//!
//! - `cargo test -p attitude-cli --test mutation`: the short version (2 copies per source,
//!   48 processes), in CI.
//! - The long version (docs/robustness.md has its counts):
//!   `ATTITUDE_MUTATIONS=1700 ATTITUDE_MUTATION_BIN=target/release/attitude
//!   ATTITUDE_MUTATION_REPORT=out/mutation.md cargo test --release -p attitude-cli --test
//!   mutation -- --nocapture` (copies per source; the binary to test, by default the one this
//!   test was built with; a Markdown table of the counts). `ATTITUDE_MUTATION_SEED` changes the
//!   seed (default 24), `ATTITUDE_MUTATION_JOBS` the processes run at once (default 2).
//!
//! Sources missing: skipped with a line, a failure under `ATTITUDE_STRICT`. Linux only (the
//! peak RSS and the time bound come from `wait4`).
#![cfg(target_os = "linux")]

mod common;

use attitude::sim::rng::SplitMix64;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The longest a process may take, s (the slowest unmutated run, the bag's `run --offline` in a
/// debug build, takes a few seconds).
const TIME_BOUND_S: f64 = 120.0;
/// The most memory a process may hold, MiB (unmutated: 5–33 MiB in a release build).
const RSS_BOUND_MIB: u64 = 512;
/// The address space a process gets (`RLIMIT_AS`), GiB: a runaway allocation fails there
/// (and is counted) instead of taking the machine's memory.
const ADDRESS_SPACE_GIB: u64 = 4;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One thing to mutate: a file, or a bag folder (its MCAP file mutated, its metadata kept,
/// or one time in ten its metadata.yaml).
#[derive(Clone)]
struct Source {
    format: &'static str,
    path: PathBuf,
    /// The BROAD trial: `eval` compares the run's estimate with the mutated file as truth.
    csv: bool,
}

fn sources(dir: &Path) -> Vec<Source> {
    let mut out = vec![];
    for (format, rel) in [
        ("PX4 ULog", "px4/sample-small.ulg"),
        ("PX4 ULog", "px4/sample.ulg"),
        ("PX4 ULog", "px4/sitl_with_groundtruth.ulg"),
        ("ArduPilot DataFlash", "ardupilot/test.BIN"),
        ("ROS 2 bag (MCAP)", "ros2/sample_imu_mag"),
    ] {
        if let Some(path) = common::testdata(rel) {
            out.push(Source {
                format,
                path,
                csv: false,
            });
        }
    }
    // A BROAD trial, its first 20 000 rows (70 s at 286 Hz) as CSV.gz: the whole trial is
    // 3–4 s per mutated copy, the reader's paths are the same.
    if let Some(broad) = common::broad_trial("35_disturbed_attached_magnet_4cm") {
        let text = std::io::read_to_string(flate2::read::MultiGzDecoder::new(
            std::fs::File::open(&broad).unwrap(),
        ))
        .unwrap();
        let head: String = text.split_inclusive('\n').take(20_001).collect();
        let p = dir.join("broad35.csv.gz");
        let mut gz = flate2::write::GzEncoder::new(
            std::fs::File::create(&p).unwrap(),
            flate2::Compression::default(),
        );
        gz.write_all(head.as_bytes()).unwrap();
        gz.finish().unwrap();
        out.push(Source {
            format: "CSV.gz (BROAD)",
            path: p,
            csv: true,
        });
    }
    out
}

fn below(rng: &mut SplitMix64, n: usize) -> usize {
    if n == 0 {
        0
    } else {
        (rng.next_u64() % n as u64) as usize
    }
}

/// One kind of damage to `b`, described.
fn damage(b: &mut Vec<u8>, rng: &mut SplitMix64) -> String {
    let n = b.len();
    match below(rng, 5) {
        0 => {
            let k = 1 + below(rng, 8);
            for _ in 0..k {
                let i = below(rng, n);
                b[i] = rng.next_u64() as u8;
            }
            format!("{k} bytes flipped")
        }
        1 => {
            let at = below(rng, n);
            b.truncate(at);
            format!("cut at {at} of {n}")
        }
        2 => {
            let len = (16 + below(rng, 4096)).min(n);
            let (from, to) = (below(rng, n - len + 1), below(rng, n - len + 1));
            let block = b[from..from + len].to_vec();
            b[to..to + len].copy_from_slice(&block);
            format!("{len} bytes from {from} spliced over {to}")
        }
        3 => {
            let len = (16 + below(rng, 4096)).min(n);
            let from = below(rng, n - len + 1);
            let block = b[from..from + len].to_vec();
            let at = below(rng, n + 1);
            b.splice(at..at, block);
            format!("{len} bytes from {from} duplicated at {at}")
        }
        _ => {
            let at = below(rng, n.div_ceil(4096)) * 4096;
            let end = (at + 4096).min(n);
            b[at..end].fill(0);
            format!("page at {at} zeroed")
        }
    }
}

/// Damage: one kind, or two or three in a row (one time in four).
fn mutate(b: &mut Vec<u8>, rng: &mut SplitMix64) -> String {
    let k = if below(rng, 4) == 0 {
        2 + below(rng, 2)
    } else {
        1
    };
    let mut what = vec![];
    for _ in 0..k {
        if b.is_empty() {
            break;
        }
        what.push(damage(b, rng));
    }
    what.join(", ")
}

/// How one process ended.
struct Outcome {
    /// Exit code (`None`: killed by a signal).
    code: Option<i32>,
    timed_out: bool,
    wall_s: f64,
    rss_kib: u64,
    stdout: String,
    stderr: String,
}

/// Runs `bin args` with stdout and stderr to files, killed after [`TIME_BOUND_S`]; the peak
/// RSS from `wait4`.
fn run(bin: &Path, args: &[&str], dir: &Path) -> Outcome {
    let out = dir.join("stdout");
    let err = dir.join("stderr");
    let mut cmd = Command::new(bin);
    // SAFETY: setrlimit is async-signal-safe; the closure allocates nothing.
    unsafe {
        std::os::unix::process::CommandExt::pre_exec(&mut cmd, || {
            let lim = libc::rlimit {
                rlim_cur: ADDRESS_SPACE_GIB << 30,
                rlim_max: ADDRESS_SPACE_GIB << 30,
            };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    let child = cmd
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("run attitude");
    let pid = child.id() as libc::pid_t;
    let start = Instant::now();
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value of the plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let mut timed_out = false;
    loop {
        // SAFETY: `pid` is our child, not yet reaped; the pointers are to live locals.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        assert!(r == 0, "wait4: {}", std::io::Error::last_os_error());
        if start.elapsed().as_secs_f64() > TIME_BOUND_S {
            timed_out = true;
            // SAFETY: signalling our own child; then reaping it.
            unsafe {
                libc::kill(pid, libc::SIGKILL);
                libc::wait4(pid, &mut status, 0, &mut usage);
            }
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    std::mem::forget(child); // reaped above
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Outcome {
        code,
        timed_out,
        wall_s: start.elapsed().as_secs_f64(),
        rss_kib: usage.ru_maxrss as u64,
        stdout: std::fs::read_to_string(&out).unwrap_or_default(),
        stderr: String::from_utf8_lossy(&std::fs::read(&err).unwrap_or_default()).into_owned(),
    }
}

/// The counts of one format.
#[derive(Default)]
struct Tally {
    logs: usize,
    processes: usize,
    rows: usize,
    errors: usize,
    panics: usize,
    hangs: usize,
    over_memory: usize,
    other: usize,
    max_rss_kib: u64,
    max_wall_s: f64,
}

/// What went wrong with one process, if anything (`rows`: whether it ended with its output).
fn judge(o: &Outcome, out_csv: Option<&Path>) -> Result<bool, &'static str> {
    if o.timed_out {
        return Err("hang");
    }
    if o.stderr.contains("panicked at") {
        return Err("panic");
    }
    if o.rss_kib > RSS_BOUND_MIB * 1024 || o.stderr.contains("memory allocation of") {
        return Err("memory");
    }
    match o.code {
        Some(0) => {
            let has_rows = match out_csv {
                Some(p) => std::fs::read_to_string(p).is_ok_and(|t| t.lines().count() >= 2),
                None => !o.stdout.trim().is_empty(),
            };
            if has_rows {
                Ok(true)
            } else {
                Err("exit 0 without output")
            }
        }
        Some(1) => {
            let clear = o
                .stderr
                .lines()
                .any(|l| l.starts_with("error: ") && l.len() > "error: ".len() + 10);
            if clear {
                Ok(false)
            } else {
                Err("exit 1 without a clear error")
            }
        }
        Some(101) => Err("panic"),
        _ => Err("signal or other exit"),
    }
}

#[test]
fn mutated_logs_end_with_rows_or_a_clear_error() {
    let copies: usize = env_or("ATTITUDE_MUTATIONS", 2);
    let seed: u64 = env_or("ATTITUDE_MUTATION_SEED", 24);
    let jobs: usize = env_or("ATTITUDE_MUTATION_JOBS", 2);
    let bin = std::env::var_os("ATTITUDE_MUTATION_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_attitude")));
    let work = std::env::temp_dir().join(format!("attitude-mutation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let srcs = sources(&work);
    if srcs.is_empty() {
        return;
    }
    // The estimate of each unmutated CSV source, for `eval` when the mutated copy's run fails.
    let base_est: Vec<Option<PathBuf>> = srcs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            s.csv.then(|| {
                let est = work.join(format!("base{i}.csv"));
                let o = run(
                    &bin,
                    &["run", s.path.to_str().unwrap(), "-o", est.to_str().unwrap()],
                    &work,
                );
                assert_eq!(o.code, Some(0), "{}: {}", s.path.display(), o.stderr);
                est
            })
        })
        .collect();
    let tasks: Vec<(usize, usize)> = (0..copies)
        .flat_map(|k| (0..srcs.len()).map(move |s| (s, k)))
        .collect();
    let next = AtomicUsize::new(0);
    let tallies: Mutex<BTreeMap<&str, Tally>> = Mutex::new(BTreeMap::new());
    let failures: Mutex<Vec<String>> = Mutex::new(vec![]);
    let started = Instant::now();
    std::thread::scope(|sc| {
        for w in 0..jobs.max(1) {
            let (srcs, base_est, tasks, next, tallies, failures, bin, work, started) = (
                &srcs, &base_est, &tasks, &next, &tallies, &failures, &bin, &work, &started,
            );
            sc.spawn(move || {
                let dir = work.join(format!("w{w}"));
                std::fs::create_dir_all(&dir).unwrap();
                loop {
                    let t = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&(si, k)) = tasks.get(t) else { break };
                    let s = &srcs[si];
                    let mut rng = SplitMix64::new(seed ^ ((si as u64) << 32) ^ k as u64);
                    // The mutated copy (a bag: the folder with its MCAP file or metadata
                    // mutated; the BROAD trial: its gzip bytes, or one time in two its text
                    // before compression).
                    let (input, what) = mutated_copy(s, &dir, &mut rng);
                    let est = dir.join("est.csv");
                    let off = dir.join("off.csv");
                    let inp = input.to_str().unwrap().to_string();
                    let mut cmds: Vec<(&str, Vec<String>, Option<PathBuf>)> = vec![
                        ("info", vec!["info".into(), inp.clone()], None),
                        (
                            "run",
                            vec![
                                "run".into(),
                                inp.clone(),
                                "-o".into(),
                                est.display().to_string(),
                            ],
                            Some(est.clone()),
                        ),
                        (
                            "run --offline",
                            vec![
                                "run".into(),
                                inp.clone(),
                                "--offline".into(),
                                "-o".into(),
                                off.display().to_string(),
                            ],
                            Some(off.clone()),
                        ),
                    ];
                    let mut outcomes = vec![];
                    for (name, args, out_csv) in cmds.drain(..) {
                        let _ = std::fs::remove_file(out_csv.as_deref().unwrap_or(&dir.join("-")));
                        let a: Vec<&str> = args.iter().map(String::as_str).collect();
                        let o = run(bin, &a, &dir);
                        outcomes.push((name, judge(&o, out_csv.as_deref()), o));
                    }
                    // eval: a flight log against its own reference; the CSV's estimate (the
                    // mutated run's when it succeeded) against the mutated file as truth.
                    let eval_args: Vec<String> = if s.csv {
                        let e = if outcomes[1].1 == Ok(true) {
                            est.clone()
                        } else {
                            base_est[si].clone().unwrap()
                        };
                        vec![
                            "eval".into(),
                            e.display().to_string(),
                            "--truth".into(),
                            inp,
                        ]
                    } else {
                        vec!["eval".into(), inp]
                    };
                    let a: Vec<&str> = eval_args.iter().map(String::as_str).collect();
                    let o = run(bin, &a, &dir);
                    outcomes.push(("eval", judge(&o, None), o));
                    let mut tl = tallies.lock().unwrap();
                    let done = tl.values().map(|t| t.logs).sum::<usize>() + 1;
                    if done % 500 == 0 {
                        eprintln!(
                            "{done} of {} mutated logs, {:.0} s",
                            tasks.len(),
                            started.elapsed().as_secs_f64()
                        );
                    }
                    let tally = tl.entry(s.format).or_default();
                    tally.logs += 1;
                    for (name, verdict, o) in &outcomes {
                        tally.processes += 1;
                        tally.max_rss_kib = tally.max_rss_kib.max(o.rss_kib);
                        tally.max_wall_s = tally.max_wall_s.max(o.wall_s);
                        match verdict {
                            Ok(true) => tally.rows += 1,
                            Ok(false) => tally.errors += 1,
                            Err(why) => {
                                match *why {
                                    "panic" => tally.panics += 1,
                                    "hang" => tally.hangs += 1,
                                    "memory" => tally.over_memory += 1,
                                    _ => tally.other += 1,
                                }
                                let keep = work.join(format!("failed-{si}-{k}"));
                                let _ = copy_input(&input, &keep);
                                failures.lock().unwrap().push(format!(
                                    "{} copy {k} ({what}): `attitude {name}`: {why} (exit \
                                     {:?}, {:.1} s, {} KiB), kept as {}\n{}",
                                    s.path.display(),
                                    o.code,
                                    o.wall_s,
                                    o.rss_kib,
                                    keep.display(),
                                    o.stderr.lines().take(6).collect::<Vec<_>>().join("\n")
                                ));
                            }
                        }
                    }
                }
            });
        }
    });
    let tl = tallies.into_inner().unwrap();
    let mut table = String::from(
        "| format | mutated logs | processes | rows | clear errors | panics | hangs | over memory | other | max RSS MiB | max s |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut total = Tally::default();
    for (f, t) in &tl {
        table += &format!(
            "| {f} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.2} |\n",
            t.logs,
            t.processes,
            t.rows,
            t.errors,
            t.panics,
            t.hangs,
            t.over_memory,
            t.other,
            t.max_rss_kib as f64 / 1024.0,
            t.max_wall_s
        );
        total.logs += t.logs;
        total.processes += t.processes;
        total.panics += t.panics;
        total.hangs += t.hangs;
        total.over_memory += t.over_memory;
        total.other += t.other;
    }
    let summary = format!(
        "{table}\n{} mutated logs, {} processes, seed {seed}, {:.0} s ({} at once), {}\n",
        total.logs,
        total.processes,
        started.elapsed().as_secs_f64(),
        jobs,
        bin.display()
    );
    println!("{summary}");
    if let Some(p) = std::env::var_os("ATTITUDE_MUTATION_REPORT") {
        std::fs::write(p, &summary).unwrap();
    }
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} processes failed:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
    std::fs::remove_dir_all(&work).ok();
}

/// A mutated copy of the source in `dir`, and what was done to it.
fn mutated_copy(s: &Source, dir: &Path, rng: &mut SplitMix64) -> (PathBuf, String) {
    if s.path.is_dir() {
        let bag = dir.join("bag");
        let _ = std::fs::remove_dir_all(&bag);
        std::fs::create_dir_all(&bag).unwrap();
        let mut what = String::new();
        for e in std::fs::read_dir(&s.path).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_owned();
            let mut b = std::fs::read(&p).unwrap();
            let is_meta = name == "metadata.yaml";
            let meta_turn = below(rng, 10) == 0;
            if is_meta == meta_turn {
                what = format!("{}: {}", name.to_string_lossy(), mutate(&mut b, rng));
            }
            std::fs::write(bag.join(&name), b).unwrap();
        }
        return (bag, what);
    }
    let mut b = std::fs::read(&s.path).unwrap();
    let what = if s.csv && below(rng, 2) == 0 {
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::MultiGzDecoder::new(&b[..]), &mut text)
            .unwrap();
        let what = format!("text before gzip: {}", mutate(&mut text, rng));
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(&text).unwrap();
        b = gz.finish().unwrap();
        what
    } else {
        mutate(&mut b, rng)
    };
    let name = s.path.file_name().unwrap();
    let p = dir.join(name);
    std::fs::write(&p, b).unwrap();
    (p, what)
}

/// Keeps a failing input (file or bag folder) for replay.
fn copy_input(from: &Path, to: &Path) -> std::io::Result<()> {
    if from.is_dir() {
        std::fs::create_dir_all(to)?;
        for e in std::fs::read_dir(from)? {
            let p = e?.path();
            std::fs::copy(&p, to.join(p.file_name().unwrap()))?;
        }
        Ok(())
    } else {
        std::fs::create_dir_all(to)?;
        std::fs::copy(from, to.join(from.file_name().unwrap())).map(|_| ())
    }
}

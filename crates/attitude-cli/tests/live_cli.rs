//! Live inputs of `attitude run` (`-`, `tcp://`, `udp://`, `--follow`, `--mavlink`) through
//! the one pipeline: the same rows as the file gives, byte for byte; Ctrl-C (SIGINT) and a
//! closed stream end the run with the output complete; a UDP input fed garbage, over-long
//! datagrams and a flood keeps its memory bounded and ends with the valid rows last.

mod common;

use common::{p, run, run_ok, stderr};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn attitude() -> Command {
    Command::new(env!("CARGO_BIN_EXE_attitude"))
}

/// A simulated coning log with a magnetometer (400 rows).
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

fn sigint(child: &Child) {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -INT failed");
}

/// Waits until `path` has `n` lines (or panics after `secs`).
fn wait_lines(path: &str, n: usize, secs: u64) -> Vec<String> {
    let t0 = Instant::now();
    loop {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        if lines.len() >= n && text.ends_with('\n') {
            return lines;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "{path}: {} of {n} lines after {secs} s",
            lines.len()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Reads the child's stderr up to the `listening on udp://ADDR` line.
fn listening(child: &mut Child) -> (String, BufReader<std::process::ChildStderr>) {
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(err.read_line(&mut line).unwrap() > 0, "no listening line");
        if let Some((_, a)) = line.trim().split_once("listening on udp://") {
            return (a.to_string(), err);
        }
    }
}

/// Standard input and a TCP sender give the file's rows byte for byte; the stream's end
/// ends the run cleanly.
#[test]
fn stdin_and_tcp_give_the_files_rows() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let want = String::from_utf8(run_ok(&["run", &log, "-o", "-"]).stdout).unwrap();
    let n_in = std::fs::read_to_string(&log).unwrap().lines().count();
    assert_eq!(want.lines().count(), n_in, "one output row per input row");
    let mut child = attitude()
        .args(["run", "-", "-o", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let text = std::fs::read(&log).unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&text).unwrap());
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        String::from_utf8(o.stdout.clone()).unwrap() == want,
        "stdin differs"
    );
    assert!(
        stderr(&o).contains(&format!("{} rows", n_in - 1)),
        "{}",
        stderr(&o)
    );

    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let text = std::fs::read(&log).unwrap();
    let sender = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        // In pieces that split lines, as a network does.
        for c in text.chunks(37) {
            s.write_all(c).unwrap();
        }
    });
    let out = p(d.path(), "tcp.csv");
    let o = run(&["run", &format!("tcp://{addr}"), "-o", &out]);
    sender.join().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&out).unwrap() == want,
        "tcp differs"
    );
    // Nothing listening: a clear error.
    let o = run(&["run", &format!("tcp://{addr}"), "-o", &out]);
    assert!(!o.status.success() && stderr(&o).contains("cannot connect"));
}

/// `--follow`: the rows already in the file and those appended later come out as they are
/// written; Ctrl-C ends the run with every row.
#[test]
fn follow_a_growing_file_until_ctrl_c() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let want = String::from_utf8(run_ok(&["run", &log, "-o", "-"]).stdout).unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let grow = p(d.path(), "grow.csv");
    std::fs::write(&grow, lines[..200].join("\n") + "\n").unwrap();
    let out = p(d.path(), "follow.csv");
    let child = attitude()
        .args(["run", "--follow", &grow, "-o", &out])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // 199 data rows → 199 output rows, each flushed as it is computed (the file's own
    // path, not a temporary file).
    wait_lines(&out, 200, 30);
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&grow)
        .unwrap();
    f.write_all((lines[200..].join("\n") + "\n").as_bytes())
        .unwrap();
    drop(f);
    wait_lines(&out, 401, 30);
    sigint(&child);
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out).unwrap() == want);
    assert!(stderr(&o).contains("stopped"), "{}", stderr(&o));
}

/// A UDP input left listening: garbage, datagrams over the limit and a few seconds of flood,
/// then valid rows, then SIGINT. The process lives, its peak memory stays under 64 MB, it ends
/// cleanly, and the valid rows come out last, each as a row of the estimate.
#[test]
fn udp_garbage_and_flood_then_valid_rows_then_sigint() {
    let d = tempfile::tempdir().unwrap();
    let log = coning(d.path());
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let out = p(d.path(), "udp.csv");
    let mut child = attitude()
        .args(["run", "udp://127.0.0.1:0", "-o", &out])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (addr, mut err) = listening(&mut child);
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.send_to(lines[0].as_bytes(), &addr).unwrap();
    let mut sent_bad = 0u64;
    for g in [
        &b"\x00\xff garbage \x1b[2J"[..],
        b"1,2,3",
        b"rm -rf /; $(reboot)",
    ] {
        tx.send_to(g, &addr).unwrap();
        sent_bad += 1;
    }
    let big = vec![b'9'; 60_000];
    for _ in 0..5 {
        tx.send_to(&big, &addr).unwrap();
        sent_bad += 1;
    }
    let t0 = Instant::now();
    let flood = b"0.5,1,1,1,1,1,1,1,1,1,x,y,z,w,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n".repeat(100);
    while t0.elapsed() < Duration::from_secs(3) {
        tx.send_to(&flood, &addr).unwrap();
    }
    // Let the flood drain, then the valid rows: the last 100 rows of the log.
    std::thread::sleep(Duration::from_millis(500));
    let valid = &lines[301..];
    for l in valid {
        tx.send_to(l.as_bytes(), &addr).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    let t_last = valid.last().unwrap().split(',').next().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let text = std::fs::read_to_string(&out).unwrap_or_default();
        if text
            .lines()
            .last()
            .is_some_and(|l| l.starts_with(&format!("{t_last},")))
        {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the valid rows did not come out"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    let hwm_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap();
    assert!(hwm_kb < 64 * 1024, "peak memory {hwm_kb} kB");
    sigint(&child);
    let st = child.wait().unwrap();
    let mut rest = String::new();
    err.read_to_string(&mut rest).unwrap();
    assert!(st.success(), "{rest}");
    let got = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = got.lines().skip(1).collect();
    // Every datagram line is a row: the garbage and over-long ones flagged, the valid ones
    // estimated (the first valid row's interval comes from the next), last.
    let tail = &rows[rows.len() - valid.len()..];
    for (r, l) in tail.iter().zip(valid) {
        assert!(r.starts_with(l.split(',').next().unwrap()), "{r} / {l}");
        assert!(!r.contains("row_invalid"), "{r}");
    }
    let flagged = rows[..rows.len() - valid.len()]
        .iter()
        .filter(|r| r.ends_with("row_invalid") || r.contains("row_"))
        .count();
    assert!(
        flagged as u64 >= sent_bad,
        "{flagged} flagged rows, {sent_bad} bad datagrams"
    );
    assert!(
        rest.contains("over the length limit") && rest.contains("stopped"),
        "{rest}"
    );
}

/// Addresses: a host is required (never every interface by default); 0.0.0.0 warns; --mavlink
/// and --offline are refused where they cannot work.
#[test]
fn addresses_and_refusals() {
    for (args, why) in [
        (&["run", "udp://:14550"][..], "give the address"),
        (&["run", "tcp://5760"][..], "give the address"),
        (
            &["run", "-", "--offline"][..],
            "--offline smooths a whole log",
        ),
        (&["run", "x.csv", "--mavlink"][..], "udp://HOST:PORT"),
        (&["run", "-", "--mavlink"][..], "UDP"),
    ] {
        let o = run(&[args, &["-o", "/dev/null"]].concat());
        assert!(
            !o.status.success() && stderr(&o).contains(why),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    let mut child = attitude()
        .args(["run", "udp://0.0.0.0:0", "-o", "/dev/null"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    assert!(first.contains("every interface"), "{first}");
    sigint(&child);
    child.wait().unwrap();
}

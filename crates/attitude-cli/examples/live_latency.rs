//! The latency of a live `attitude run`: a producer writes IMU rows in real time (one every
//! 1/RATE s, each flushed) into `attitude run - -o -` and times each output row from the
//! moment its input row was written to the moment the row is read back from the pipe.
//!
//! ```sh
//! cargo build --release -p attitude-cli
//! cargo run --release -p attitude-cli --example live_latency -- target/release/attitude 200 10
//! ```
//!
//! Arguments: the binary (default `target/release/attitude`), the rate in Hz (default 200),
//! the duration in s (default 10). Prints the median, 99th percentile and maximum latency of
//! rows 2… (the first row waits for the second: its interval is taken from the next row's
//! time), and the first row's.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bin = args
        .get(1)
        .map_or("target/release/attitude", String::as_str);
    let rate_hz: f64 = args
        .get(2)
        .map_or(200.0, |s| s.parse().expect("rate in Hz"));
    let secs: f64 = args
        .get(3)
        .map_or(10.0, |s| s.parse().expect("duration in s"));
    let n = (rate_hz * secs) as usize;
    let mut child = Command::new(bin)
        .args(["run", "-", "-o", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {bin}: {e}"));
    let mut stdin = child.stdin.take().expect("stdin");
    let stdout = child.stdout.take().expect("stdout");
    let start = Instant::now();
    let reader = std::thread::spawn(move || {
        let mut got = Vec::with_capacity(n);
        for line in BufReader::new(stdout).lines().skip(1) {
            line.expect("output line");
            got.push(start.elapsed());
        }
        got
    });
    writeln!(
        stdin,
        "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z"
    )
    .unwrap();
    let mut sent = Vec::with_capacity(n);
    for k in 0..n {
        let due = Duration::from_secs_f64(k as f64 / rate_hz);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        let t = k as f64 / rate_hz;
        // A slow rotation about z with the field and gravity of a level sensor.
        let yaw = 0.3 * t;
        writeln!(
            stdin,
            "{t},0,0,0.3,0,0,9.81,{},{},-40",
            20.0 * yaw.sin(),
            20.0 * yaw.cos()
        )
        .unwrap();
        stdin.flush().unwrap();
        sent.push(start.elapsed());
    }
    drop(stdin);
    let got = reader.join().expect("reader");
    child.wait().expect("attitude run");
    assert_eq!(got.len(), n, "one output row per input row");
    let mut lat: Vec<f64> = (1..n)
        .map(|k| (got[k].saturating_sub(sent[k])).as_secs_f64() * 1e3)
        .collect();
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((lat.len() - 1) as f64 * p).round() as usize];
    println!(
        "{n} rows at {rate_hz} Hz through `{bin} run - -o -`: latency median {:.3} ms, p99 {:.3} ms, \
         max {:.3} ms (rows 2…); first row {:.3} ms (waits for the second row)",
        q(0.5),
        q(0.99),
        lat[lat.len() - 1],
        got[0].saturating_sub(sent[0]).as_secs_f64() * 1e3
    );
}

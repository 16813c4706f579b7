//! Live inputs: standard input, a growing file, UDP datagrams, a TCP stream (CSV lines in
//! FORMAT.md's layout), and MAVLink from a live autopilot over UDP (feature `mavlink`).
//!
//! Every live source becomes one byte stream of CSV lines ([`LiveReader`], a [`Read`]) that the
//! project's one CSV reader reads as it reads a file: the row rules, the unit and column options,
//! the status of every row are the same. MAVLink messages are written as such lines too (the
//! values as shortest round-trip decimals, so the numbers are the messages' bit for bit), so a
//! MAVLink sample takes the same route as a CSV row.
//!
//! **Safe to leave listening.**
//! - `udp://HOST:PORT` listens on exactly that address; an address without a host is an error
//!   (never all interfaces by default); `udp://0.0.0.0:PORT` (or `[::]`) listens on every
//!   interface, and [`LiveSource::listens_on_every_interface`] says so for a warning.
//!   `tcp://HOST:PORT` connects to a sender; nothing listens for TCP.
//! - Framing is bounded: a line longer than [`MAX_LINE_BYTES`] (a stream's or a datagram's) or a
//!   datagram longer than [`MAX_DATAGRAM_BYTES`] is one line [`OVERLONG_LINE`] (a row of one
//!   cell: `row_invalid`), never an allocation of its size: the bytes are dropped as they arrive.
//!   Garbage bytes are cells that are not numbers or rows of the wrong length: flagged rows.
//! - Memory is flat under a flood: lines pass from the reading thread to the estimate through a
//!   queue of at most [`QUEUE_LINES`] lines; when the estimate cannot keep up, the reading
//!   thread waits (a UDP sender's excess is then dropped by the operating system's socket
//!   buffer, before it is read: such datagrams are never seen, so they are not rows).
//! - Nothing a stream says is opened, run or interpreted but as numbers: the lines go to the CSV
//!   reader, the datagrams to the MAVLink decoder, and nothing else.
//!
//! **Ending.** A stream ends at its end (standard input or the TCP connection closed: every row
//! read is in the output), at a dropped connection (said in [`LiveStats::ended_by`]), or when
//! the `stop` flag given to [`open`] is set (Ctrl-C in the CLI): the reader then reports the end
//! of the stream within [`POLL`] and the estimate finishes as at the end of a file.

use anyhow::{bail, Context, Result};
use std::io::Read;
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The longest line taken, bytes (a FORMAT.md row of 20 columns at full precision is about
/// 500 bytes): a longer one becomes one [`OVERLONG_LINE`].
pub const MAX_LINE_BYTES: usize = 4096;
/// The longest datagram taken, bytes: a longer one becomes one [`OVERLONG_LINE`].
pub const MAX_DATAGRAM_BYTES: usize = 8192;
/// Lines queued between the reading thread and the estimate (at most
/// `QUEUE_LINES · MAX_LINE_BYTES` = 4 MiB).
pub const QUEUE_LINES: usize = 1024;
/// How often a waiting reader looks at the stop flag.
pub const POLL: Duration = Duration::from_millis(50);
/// The line that stands for a line or datagram over the limits: one cell, so the CSV reader
/// flags its row `row_invalid` (a row with another number of cells than the header).
pub const OVERLONG_LINE: &[u8] = b"line_too_long\n";

/// Where a live input comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LiveSource {
    /// Standard input (`-`).
    Stdin,
    /// A file that grows (`--follow FILE`): read to its end, then polled for more.
    Follow(PathBuf),
    /// UDP datagrams received on this address (`udp://HOST:PORT`).
    Udp(SocketAddr),
    /// A TCP connection to this address (`tcp://HOST:PORT`).
    Tcp(SocketAddr),
}

/// What a live input carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Protocol {
    /// CSV lines (FORMAT.md's layout; the first line is the header unless `--no-header`).
    #[default]
    Csv,
    /// MAVLink 1 or 2 frames (`--mavlink`, UDP): `HIGHRES_IMU`, `SCALED_IMU`/`2`/`3`, `RAW_IMU`.
    Mavlink,
}

/// `HOST:PORT` of `scheme://HOST:PORT`, resolved; a missing host is an error.
fn socket_addr(s: &str, scheme: &str) -> Result<SocketAddr> {
    let rest = &s[scheme.len() + 3..];
    if rest.starts_with(':') || !rest.contains(':') {
        bail!(
            "{s}: give the address to listen on or connect to, HOST:PORT (e.g. \
             {scheme}://127.0.0.1:14550; {scheme}://0.0.0.0:PORT for every interface)"
        );
    }
    let mut addrs = rest
        .to_socket_addrs()
        .with_context(|| format!("{s}: not an address HOST:PORT"))?;
    addrs
        .next()
        .with_context(|| format!("{s}: the host has no address"))
}

impl LiveSource {
    /// The live source `input` names (`-`, `udp://HOST:PORT`, `tcp://HOST:PORT`, or any path
    /// with `follow`), `None` for a file read once.
    pub fn parse(input: &Path, follow: bool) -> Result<Option<Self>> {
        let s = input.to_string_lossy();
        let live = if s == "-" {
            if follow {
                bail!("--follow takes a file, not standard input");
            }
            LiveSource::Stdin
        } else if s.starts_with("udp://") {
            LiveSource::Udp(socket_addr(&s, "udp")?)
        } else if s.starts_with("tcp://") {
            LiveSource::Tcp(socket_addr(&s, "tcp")?)
        } else if follow {
            LiveSource::Follow(input.to_path_buf())
        } else {
            return Ok(None);
        };
        if follow && !matches!(live, LiveSource::Follow(_)) {
            bail!("--follow takes a file, not {s}");
        }
        Ok(Some(live))
    }

    /// A UDP address of every interface (`0.0.0.0`, `::`): any host that reaches the machine
    /// can feed the estimate.
    pub fn listens_on_every_interface(&self) -> bool {
        matches!(self, LiveSource::Udp(a) if a.ip().is_unspecified())
    }

    /// The source as written on the command line.
    pub fn describe(&self) -> String {
        match self {
            LiveSource::Stdin => "standard input".into(),
            LiveSource::Follow(p) => format!("{} (followed)", p.display()),
            LiveSource::Udp(a) => format!("udp://{a}"),
            LiveSource::Tcp(a) => format!("tcp://{a}"),
        }
    }
}

/// What a live input has seen (for the summary on stderr).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LiveStats {
    /// Lines handed to the CSV reader (the header included).
    pub lines: u64,
    /// Lines over [`MAX_LINE_BYTES`] (each one flagged row).
    pub overlong_lines: u64,
    /// Datagrams received.
    pub datagrams: u64,
    /// Datagrams over [`MAX_DATAGRAM_BYTES`] (each one flagged row).
    pub overlong_datagrams: u64,
    /// MAVLink: IMU messages taken, by name.
    pub mavlink_imu: Vec<(String, u64)>,
    /// MAVLink: valid messages of other kinds, not used (HEARTBEAT, ATTITUDE, …), and IMU
    /// messages of another system, component or IMU instance.
    pub mavlink_ignored: u64,
    /// MAVLink: datagrams without a valid frame (each one flagged row).
    pub mavlink_bad_datagrams: u64,
    /// How the stream ended: `end of stream`, `stopped`, `connection dropped: …`.
    pub ended_by: String,
    /// The address a UDP input listens on (the port the system chose for port 0).
    pub local_addr: Option<SocketAddr>,
}

impl LiveStats {
    /// One line for stderr.
    pub fn describe(&self) -> String {
        let mut s = format!("{} lines", self.lines);
        if self.datagrams > 0 {
            s += &format!(" from {} datagrams", self.datagrams);
        }
        for (name, n) in &self.mavlink_imu {
            s += &format!(", {name} {n}");
        }
        for (what, n) in [
            (
                "lines over the length limit (flagged rows)",
                self.overlong_lines,
            ),
            (
                "datagrams over the length limit (flagged rows)",
                self.overlong_datagrams,
            ),
            ("MAVLink messages not used", self.mavlink_ignored),
            (
                "datagrams without a MAVLink frame (flagged rows)",
                self.mavlink_bad_datagrams,
            ),
        ] {
            if n > 0 {
                s += &format!(", {n} {what}");
            }
        }
        if !self.ended_by.is_empty() {
            s += &format!("; ended: {}", self.ended_by);
        }
        s
    }
}

/// Shared statistics of one live input.
pub type SharedStats = Arc<Mutex<LiveStats>>;

fn stats_mut(s: &SharedStats) -> std::sync::MutexGuard<'_, LiveStats> {
    s.lock().unwrap_or_else(|e| e.into_inner())
}

/// Splits a byte stream into lines of at most [`MAX_LINE_BYTES`] (see the module docs).
#[derive(Debug, Default)]
pub struct LineFramer {
    line: Vec<u8>,
    overlong: bool,
}

impl LineFramer {
    /// Takes `bytes`; each complete line (ended by `\n` or `\r`) goes to `out` with a `\n`, a
    /// line over the limit as [`OVERLONG_LINE`].
    pub fn push(&mut self, bytes: &[u8], out: &mut dyn FnMut(Vec<u8>, bool)) {
        for &b in bytes {
            if b == b'\n' || b == b'\r' {
                self.end_line(out);
            } else if self.overlong {
                continue;
            } else if self.line.len() >= MAX_LINE_BYTES {
                self.overlong = true;
                self.line.clear();
            } else {
                self.line.push(b);
            }
        }
    }

    /// Ends the pending line (at the end of a stream or a datagram), if there is one.
    pub fn flush(&mut self, out: &mut dyn FnMut(Vec<u8>, bool)) {
        if !self.line.is_empty() || self.overlong {
            self.end_line(out);
        }
    }

    fn end_line(&mut self, out: &mut dyn FnMut(Vec<u8>, bool)) {
        if self.overlong {
            out(OVERLONG_LINE.to_vec(), true);
        } else {
            let mut l = std::mem::replace(&mut self.line, Vec::with_capacity(256));
            l.push(b'\n');
            out(l, false);
        }
        self.line.clear();
        self.overlong = false;
    }
}

/// The consumer side of a live input: the lines as one byte stream, ending at the end of the
/// source or when the stop flag is set.
pub struct LiveReader {
    rx: Receiver<Vec<u8>>,
    cur: Vec<u8>,
    pos: usize,
    stop: Arc<AtomicBool>,
    stats: SharedStats,
}

impl Read for LiveReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        while self.pos >= self.cur.len() {
            if self.stop.load(Ordering::Relaxed) {
                let mut s = stats_mut(&self.stats);
                if s.ended_by.is_empty() {
                    s.ended_by = "stopped".into();
                }
                return Ok(0);
            }
            match self.rx.recv_timeout(POLL) {
                Ok(line) => {
                    self.cur = line;
                    self.pos = 0;
                }
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => return Ok(0),
            }
        }
        let n = (self.cur.len() - self.pos).min(buf.len());
        buf[..n].copy_from_slice(&self.cur[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

/// The producer side: framed lines into the bounded queue.
struct Feed {
    tx: SyncSender<Vec<u8>>,
    stats: SharedStats,
    stop: Arc<AtomicBool>,
}

impl Feed {
    /// Queues a line (waits while the queue is full); `false` when the reader is gone.
    fn send(&self, line: Vec<u8>, overlong: bool) -> bool {
        {
            let mut s = stats_mut(&self.stats);
            s.lines += 1;
            if overlong {
                s.overlong_lines += 1;
            }
        }
        self.tx.send(line).is_ok()
    }

    fn end(&self, why: &str) {
        let mut s = stats_mut(&self.stats);
        if s.ended_by.is_empty() {
            s.ended_by = why.into();
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Opens `source`; its lines come out of the returned reader. `stop` ends it (see the module
/// docs). The first message of a CSV stream is the caller's to check (its header).
pub fn open(
    source: &LiveSource,
    protocol: Protocol,
    stop: Arc<AtomicBool>,
) -> Result<(LiveReader, SharedStats)> {
    let (tx, rx) = sync_channel(QUEUE_LINES);
    let stats = SharedStats::default();
    let feed = Feed {
        tx,
        stats: stats.clone(),
        stop: stop.clone(),
    };
    if protocol == Protocol::Mavlink && !matches!(source, LiveSource::Udp(_)) {
        bail!("--mavlink reads UDP datagrams: give udp://HOST:PORT");
    }
    match source {
        LiveSource::Stdin => {
            spawn(move || read_stream(std::io::stdin().lock(), &feed, "end of standard input"))
        }
        LiveSource::Follow(path) => {
            let f = std::fs::File::open(path)
                .with_context(|| format!("cannot open {}", path.display()))?;
            spawn(move || follow(f, &feed))
        }
        LiveSource::Tcp(addr) => {
            let s = TcpStream::connect_timeout(addr, Duration::from_secs(5))
                .with_context(|| format!("cannot connect to tcp://{addr}"))?;
            s.set_read_timeout(Some(POLL))?;
            spawn(move || read_stream(s, &feed, "connection closed by the sender"))
        }
        LiveSource::Udp(addr) => {
            let s =
                UdpSocket::bind(addr).with_context(|| format!("cannot listen on udp://{addr}"))?;
            s.set_read_timeout(Some(POLL))?;
            stats_mut(&stats).local_addr = s.local_addr().ok();
            match protocol {
                Protocol::Csv => spawn(move || read_udp_csv(&s, &feed)),
                #[cfg(feature = "mavlink")]
                Protocol::Mavlink => spawn(move || crate::mav::read_udp(&s, &feed_mav(feed))),
                #[cfg(not(feature = "mavlink"))]
                Protocol::Mavlink => bail!("this build has no MAVLink input (feature `mavlink`)"),
            }
        }
    }
    Ok((
        LiveReader {
            rx,
            cur: Vec::new(),
            pos: 0,
            stop,
            stats: stats.clone(),
        },
        stats,
    ))
}

fn spawn(f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .name("attitude-live-input".into())
        .spawn(f)
        .map(drop)
        .unwrap_or_else(|e| eprintln!("cannot start the input thread: {e}"));
}

/// A byte stream (standard input, TCP): framed until its end, an error, or the stop flag.
fn read_stream(mut r: impl Read, feed: &Feed, at_end: &str) {
    let mut framer = LineFramer::default();
    let mut buf = vec![0u8; 8192];
    let mut alive = true;
    loop {
        if feed.stopped() {
            return feed.end("stopped");
        }
        match r.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => framer.push(&buf[..n], &mut |l, o| alive &= feed.send(l, o)),
            Err(e) if is_retry(&e) => continue,
            Err(e) => {
                framer.flush(&mut |l, o| alive &= feed.send(l, o));
                return feed.end(&format!("connection dropped: {e}"));
            }
        }
        if !alive {
            return;
        }
    }
    framer.flush(&mut |l, o| alive &= feed.send(l, o));
    feed.end(at_end);
}

/// A growing file: read to its end, then polled every [`POLL`] until the stop flag.
fn follow(mut f: std::fs::File, feed: &Feed) {
    let mut framer = LineFramer::default();
    let mut buf = vec![0u8; 8192];
    let mut alive = true;
    while alive {
        if feed.stopped() {
            framer.flush(&mut |l, o| alive &= feed.send(l, o));
            return feed.end("stopped");
        }
        match f.read(&mut buf) {
            Ok(0) => std::thread::sleep(POLL),
            Ok(n) => framer.push(&buf[..n], &mut |l, o| alive &= feed.send(l, o)),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return feed.end(&format!("cannot read the file: {e}")),
        }
    }
}

/// Datagrams of CSV lines: each datagram ends its last line.
fn read_udp_csv(s: &UdpSocket, feed: &Feed) {
    let mut framer = LineFramer::default();
    let mut buf = vec![0u8; 65536];
    let mut alive = true;
    while alive {
        if feed.stopped() {
            return feed.end("stopped");
        }
        match s.recv(&mut buf) {
            Ok(n) => {
                stats_mut(&feed.stats).datagrams += 1;
                if n > MAX_DATAGRAM_BYTES {
                    stats_mut(&feed.stats).overlong_datagrams += 1;
                    alive &= feed.send(OVERLONG_LINE.to_vec(), false);
                } else {
                    framer.push(&buf[..n], &mut |l, o| alive &= feed.send(l, o));
                    framer.flush(&mut |l, o| alive &= feed.send(l, o));
                }
            }
            Err(e) if is_retry(&e) => {}
            Err(e) => return feed.end(&format!("socket error: {e}")),
        }
    }
}

/// The producer handle for the MAVLink decoder (crate-internal).
#[cfg(feature = "mavlink")]
pub(crate) struct MavFeed(Feed);

#[cfg(feature = "mavlink")]
fn feed_mav(f: Feed) -> MavFeed {
    MavFeed(f)
}

#[cfg(feature = "mavlink")]
impl MavFeed {
    pub(crate) fn send(&self, line: Vec<u8>) -> bool {
        self.0.send(line, false)
    }
    pub(crate) fn stats(&self) -> std::sync::MutexGuard<'_, LiveStats> {
        stats_mut(&self.0.stats)
    }
    pub(crate) fn stopped(&self) -> bool {
        self.0.stopped()
    }
    pub(crate) fn end(&self, why: &str) {
        self.0.end(why)
    }
}

/// A socket read that found nothing yet (a timeout, a non-blocking read, a signal): read again
/// (the stop flag is checked between reads).
pub(crate) fn is_retry(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock
            | std::io::ErrorKind::TimedOut
            | std::io::ErrorKind::Interrupted
    )
}

//! The CSV reader (streaming, plain or gzip) and writer (full f64 precision, plain or gzip).

use super::{parse_cols, ColSpec, InputOptions, ProblemCounts, Record, RowProblem};
use anyhow::{anyhow, bail, Context, Result};
use attitude::geo::Geodetic;
use attitude::{rotation::try_quat_from_wxyz, Vec3};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// Opens a file for reading, decompressing gzip when the file starts with the gzip magic bytes
/// (`1f 8b`) or its name ends in `.gz`. A gzip stream cut short (a file that ends mid-stream)
/// gives every complete line before the cut, never a partial one, and then an error saying so
/// ([`open_maybe_gz_salvaging`] ends the text there instead, and notes it).
pub fn open_maybe_gz(path: &Path) -> Result<Box<dyn Read + Send>> {
    open_gz(path, false).map(|(r, _)| r)
}

/// Like [`open_maybe_gz`], but a gzip stream cut short ends the text after its last complete
/// line, and [`GzipCut::note`] then says where the file ends and how many lines were read.
pub fn open_maybe_gz_salvaging(path: &Path) -> Result<(Box<dyn Read + Send>, GzipCut)> {
    open_gz(path, true)
}

fn open_gz(path: &Path, salvage: bool) -> Result<(Box<dyn Read + Send>, GzipCut)> {
    let f = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let file_len = f.metadata().map_or(0, |m| m.len());
    let mut r = BufReader::with_capacity(1 << 16, f);
    let magic = r
        .fill_buf()
        .with_context(|| format!("cannot read {}", path.display()))?;
    let gz = magic.starts_with(&[0x1f, 0x8b])
        || (magic.len() < 2 && path.extension().is_some_and(|e| e == "gz"));
    let cut = GzipCut::default();
    if gz {
        let lines = WholeLines {
            inner: flate2::bufread::MultiGzDecoder::new(r),
            pending: Vec::new(),
            out: Vec::new(),
            out_pos: 0,
            ended: false,
            lines: 0,
            file_len,
            salvage,
            cut: cut.clone(),
        };
        Ok((Box::new(BufReader::with_capacity(1 << 16, lines)), cut))
    } else {
        Ok((Box::new(r), cut))
    }
}

/// Where a gzip stream was cut short, once the reader has met the cut (shared with the reader).
#[derive(Clone, Debug, Default)]
pub struct GzipCut(std::sync::Arc<std::sync::Mutex<Option<String>>>);

impl GzipCut {
    /// The note, if the stream was cut short: where the file ends and the lines read.
    pub fn note(&self) -> Option<String> {
        self.0.lock().map_or(None, |n| n.clone())
    }
}

/// A decompressed stream handed on in whole lines: the bytes after the last `\n` are held until
/// more data or the end of the stream shows they are a complete line. At a cut (the decoder's
/// `UnexpectedEof`: the compressed file ends mid-stream) the held partial line is dropped: with
/// `salvage` the text ends there (the cut noted in [`GzipCut`]), else the cut is an error. A
/// line longer than 1 MiB is not held (it is no CSV row; memory stays bounded).
struct WholeLines<R> {
    inner: R,
    pending: Vec<u8>,
    out: Vec<u8>,
    out_pos: usize,
    ended: bool,
    lines: u64,
    file_len: u64,
    salvage: bool,
    cut: GzipCut,
}

impl<R: Read> Read for WholeLines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            if self.out_pos < self.out.len() {
                let n = buf.len().min(self.out.len() - self.out_pos);
                buf[..n].copy_from_slice(&self.out[self.out_pos..self.out_pos + n]);
                self.out_pos += n;
                return Ok(n);
            }
            if self.ended {
                return Ok(0);
            }
            let mut chunk = [0u8; 1 << 16];
            match self.inner.read(&mut chunk) {
                Ok(0) => {
                    // A last line without its `\n` is complete: the stream ended cleanly.
                    self.out = std::mem::take(&mut self.pending);
                    self.out_pos = 0;
                    self.ended = true;
                }
                Ok(k) => {
                    self.pending.extend_from_slice(&chunk[..k]);
                    let split = match self.pending.iter().rposition(|&b| b == b'\n') {
                        Some(i) => i + 1,
                        None if self.pending.len() > 1 << 20 => self.pending.len(),
                        None => 0,
                    };
                    self.lines += self.pending[..split]
                        .iter()
                        .filter(|&&b| b == b'\n')
                        .count() as u64;
                    self.out = self.pending.drain(..split).collect();
                    self.out_pos = 0;
                }
                Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                    let note =
                        format!(
                        "the gzip stream ends early, at byte {} of the file (a cut file): the {} \
                         complete lines before the cut are read{}",
                        self.file_len,
                        self.lines,
                        if self.pending.is_empty() {
                            String::new()
                        } else {
                            format!(", a partial last line of {} bytes dropped", self.pending.len())
                        }
                    );
                    self.pending.clear();
                    self.ended = true;
                    if !self.salvage {
                        return Err(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, note));
                    }
                    if let Ok(mut n) = self.cut.0.lock() {
                        *n = Some(note);
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }
}

/// Turns every line end into `\n`, and remembers where blank lines are, so that the reader's
/// line numbers are the file's.
///
/// A lone `\r` (classic Mac OS) becomes `\n` and `\r\n` stays one `\n`: the `csv` crate ends a
/// record at any of the three but counts lines by `\n` only, so every record of a `\r`-only file
/// reported line 1 (found by the `csv_reader` fuzz target, fuzz/README.md). Record boundaries
/// are unchanged. The `csv` crate also puts the start of a record that follows blank lines at
/// the first blank line; [`BlankLines::line_of`] corrects that from the runs of blank lines
/// recorded here (one entry per run, dropped once the reader has passed it: constant memory).
pub struct UnixLineEnds<R> {
    inner: R,
    /// The last byte handed out was a `\r` turned into `\n`: a `\n` right after it is dropped.
    after_cr: bool,
    /// Output bytes handed out so far.
    offset: u64,
    /// The last byte handed out was a `\n` (true at the start: a first line can be blank).
    after_lf: bool,
    blanks: BlankLines,
}

/// The runs of blank lines seen by [`UnixLineEnds`]: `(offset of the first blank line's '\n',
/// number of blank lines)`, shared with the reader that asks for line numbers.
#[derive(Clone, Default)]
pub struct BlankLines(std::sync::Arc<std::sync::Mutex<std::collections::VecDeque<(u64, u64)>>>);

impl BlankLines {
    /// The line of the first content of a record that the `csv` crate says starts at `pos`
    /// (its line counts every `\n` before `pos.byte()`; the blank lines from there on are
    /// added). Forgets the runs before `pos`: call with increasing positions.
    pub fn line_of(&self, pos: &::csv::Position) -> u64 {
        let mut runs = self.0.lock().unwrap_or_else(|e| e.into_inner());
        while runs.front().is_some_and(|&(at, _)| at < pos.byte()) {
            runs.pop_front();
        }
        match runs.front() {
            Some(&(at, n)) if at == pos.byte() => pos.line() + n,
            _ => pos.line(),
        }
    }
}

impl<R: Read> UnixLineEnds<R> {
    /// Wraps `inner`.
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            after_cr: false,
            offset: 0,
            after_lf: true,
            blanks: BlankLines::default(),
        }
    }

    /// The blank-line runs, for [`BlankLines::line_of`].
    pub fn blank_lines(&self) -> BlankLines {
        self.blanks.clone()
    }
}

impl<R: Read> Read for UnixLineEnds<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            let n = self.inner.read(buf)?;
            if n == 0 {
                return Ok(0);
            }
            let mut out = 0;
            let mut runs = self.blanks.0.lock().unwrap_or_else(|e| e.into_inner());
            for i in 0..n {
                let b = buf[i];
                if b == b'\n' && self.after_cr {
                    self.after_cr = false;
                    continue;
                }
                self.after_cr = b == b'\r';
                let b = if self.after_cr { b'\n' } else { b };
                if b == b'\n' && self.after_lf {
                    let at = self.offset + out as u64;
                    match runs.back_mut() {
                        Some((start, len)) if *start + *len == at => *len += 1,
                        _ => runs.push_back((at, 1)),
                    }
                }
                self.after_lf = b == b'\n';
                buf[out] = b;
                out += 1;
            }
            drop(runs);
            self.offset += out as u64;
            // A read of a lone "\n" after "\r" leaves nothing: read again rather than report
            // the end of the file.
            if out > 0 {
                return Ok(out);
            }
        }
    }
}

/// A group of columns of [`Record`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    /// gyr_x, gyr_y, gyr_z.
    Gyr,
    /// acc_x, acc_y, acc_z.
    Acc,
    /// mag_x, mag_y, mag_z.
    Mag,
    /// q_w, q_x, q_y, q_z.
    Q,
    /// dth_x, dth_y, dth_z.
    Dth,
    /// movement.
    Movement,
    /// vel_e, vel_n, vel_u (GNSS velocity, ENU, m/s).
    Vel,
    /// vel_sigma_m_s (the receiver's 1σ speed accuracy).
    VelSigma,
    /// lat_deg, lon_deg, alt_m (GNSS position, WGS-84).
    Pos,
    /// airspeed_m_s (true airspeed along body x).
    Airspeed,
    /// gnss_delay_s (the project's extension: the GNSS sample's latency, written by
    /// `attitude simulate flight` and `attitude export`).
    GnssDelay,
}

impl Group {
    /// The group's short name, as in the status names (`gyr` → `gyr_invalid`).
    pub fn as_str(self) -> &'static str {
        match self {
            Group::Gyr => "gyr",
            Group::Acc => "acc",
            Group::Mag => "mag",
            Group::Q => "q",
            Group::Dth => "dth",
            Group::Movement => "movement",
            Group::Vel => "vel",
            Group::VelSigma => "vel_sigma",
            Group::Pos => "pos",
            Group::Airspeed => "airspeed",
            Group::GnssDelay => "gnss_delay",
        }
    }
}

/// Resolved column positions.
#[derive(Clone, Debug, Default)]
struct Cols {
    t: Option<usize>,
    gyr: Option<[usize; 3]>,
    acc: Option<[usize; 3]>,
    mag: Option<[usize; 3]>,
    q: Option<[usize; 4]>,
    dth: Option<[usize; 3]>,
    movement: Option<usize>,
    vel: Option<[usize; 3]>,
    vel_sigma: Option<usize>,
    pos: Option<[usize; 3]>,
    airspeed: Option<usize>,
    gnss_delay: Option<usize>,
}

/// Streams the [`Record`]s of an IMU log, one row at a time (an iterator of `Result<Record>`;
/// after the first error it ends).
///
/// Every data row gives a record (a blank line is not a data row). What is wrong with a row is
/// in [`Record::problems`] and counted in [`RecordReader::problems`]; with
/// [`InputOptions::strict`] the first such problem is an error naming file, line and column
/// instead. Errors that end the stream: the file cannot be read (I/O, a corrupt gzip stream), or
/// a problem in strict mode. A gzip stream cut short (a file that ends mid-stream) is no error:
/// every complete row before the cut is read, and [`ProblemCounts::notes`] says where it ends.
pub struct RecordReader {
    path: PathBuf,
    rdr: ::csv::Reader<Box<dyn Read + Send>>,
    /// Where the blank lines are (line numbers of records after them).
    blank_lines: BlankLines,
    rec: ::csv::ByteRecord,
    cols: Cols,
    header: Vec<String>,
    opts: InputOptions,
    gyr_scale: f64,
    acc_scale: f64,
    mag_scale: f64,
    time_scale: f64,
    index: u64,
    prev: Option<(f64, u64)>,
    /// Cells a row must have: the header's count, or (`--no-header`) the first data row's.
    ncells: Option<usize>,
    problems: ProblemCounts,
    /// Where a gzip stream was cut short (noted in `problems` at the end).
    gzip_cut: GzipCut,
    done: bool,
}

impl std::fmt::Debug for RecordReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordReader")
            .field("path", &self.path)
            .field("cols", &self.cols)
            .finish()
    }
}

fn resolve_one(
    spec: &ColSpec,
    header: &[String],
    no_header: bool,
    path: &Path,
    what: &str,
) -> Result<usize> {
    match spec {
        ColSpec::Index(i) => {
            if !no_header && *i >= header.len() {
                bail!(
                    "{}: {what} column position {i} is beyond the {} columns of the header",
                    path.display(),
                    header.len()
                );
            }
            Ok(*i)
        }
        ColSpec::Name(n) => {
            if no_header {
                bail!(
                    "{}: --no-header needs 0-based column positions, got the name '{n}' for {what}",
                    path.display()
                );
            }
            header.iter().position(|h| h == n).ok_or_else(|| {
                anyhow!(
                    "{}: missing column '{n}' ({what}); the header has: {}",
                    path.display(),
                    header.join(",")
                )
            })
        }
    }
}

/// Resolves a group of `N` columns: explicit specs must all exist; default names are optional
/// as a group (all present, or none — a partial group is an error).
fn resolve_group<const N: usize>(
    flag: &Option<String>,
    defaults: [&str; N],
    header: &[String],
    no_header: bool,
    path: &Path,
    what: &str,
) -> Result<Option<[usize; N]>> {
    let mut out = [0usize; N];
    match flag {
        Some(s) => {
            let specs = parse_cols(s, N).with_context(|| format!("--col-{what}"))?;
            for (o, sp) in out.iter_mut().zip(&specs) {
                *o = resolve_one(sp, header, no_header, path, what)?;
            }
            Ok(Some(out))
        }
        None if no_header => Ok(None),
        None => {
            let found: Vec<Option<usize>> = defaults
                .iter()
                .map(|d| header.iter().position(|h| h == d))
                .collect();
            if found.iter().all(Option::is_none) {
                return Ok(None);
            }
            for (k, f) in found.iter().enumerate() {
                match f {
                    Some(i) => out[k] = *i,
                    None => bail!(
                        "{}: missing column '{}' (the other {what} columns are present); \
                         the header has: {}",
                        path.display(),
                        defaults[k],
                        header.join(",")
                    ),
                }
            }
            Ok(Some(out))
        }
    }
}

impl RecordReader {
    /// Opens `path` (`.csv` or gzip) and resolves the columns from the header and `opts`.
    pub fn open(path: &Path, opts: &InputOptions) -> Result<Self> {
        let (src, gzip_cut) = open_maybe_gz_salvaging(path)?;
        Self::from_source(path, src, gzip_cut, opts)
    }

    /// Reads the CSV lines of `src` (a live input's stream, [`crate::live`]) as [`open`] reads
    /// a file; `path` names it in messages. Blocks until the header line arrives.
    ///
    /// [`open`]: Self::open
    pub fn from_reader(
        path: &Path,
        src: Box<dyn Read + Send>,
        opts: &InputOptions,
    ) -> Result<Self> {
        Self::from_source(path, src, GzipCut::default(), opts)
    }

    fn from_source(
        path: &Path,
        src: Box<dyn Read + Send>,
        gzip_cut: GzipCut,
        opts: &InputOptions,
    ) -> Result<Self> {
        let src = UnixLineEnds::new(src);
        let blank_lines = src.blank_lines();
        let src: Box<dyn Read + Send> = Box::new(src);
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(::csv::Trim::All)
            .from_reader(src);
        let mut rec = ::csv::ByteRecord::new();
        let mut header = Vec::new();
        if !opts.no_header {
            let got = rdr
                .read_byte_record(&mut rec)
                .with_context(|| format!("{}: cannot read the header line", path.display()))?;
            if !got {
                bail!("{}: empty file (no header line)", path.display());
            }
            header = rec
                .iter()
                .map(|c| String::from_utf8_lossy(c).trim().to_string())
                .collect();
            // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first name.
            if let Some(h) = header.first_mut() {
                if let Some(rest) = h.strip_prefix('\u{feff}') {
                    *h = rest.trim().to_string();
                }
            }
        }
        let nh = opts.no_header;
        let t = if opts.rate_hz.is_some() {
            if let Some(r) = opts.rate_hz {
                if !(r.is_finite() && r > 0.0) {
                    bail!("--rate-hz must be a positive number, got {r}");
                }
            }
            None
        } else {
            let spec = match &opts.col_t {
                Some(s) => ColSpec::parse_one(s),
                None if nh => ColSpec::Index(0),
                None => ColSpec::Name("t".into()),
            };
            Some(
                resolve_one(&spec, &header, nh, path, "time").with_context(|| {
                    "no time column: name it with --col-t, or give a fixed --rate-hz"
                })?,
            )
        };
        let gyr = match (&opts.col_gyr, nh) {
            (None, true) => Some([1, 2, 3]),
            _ => resolve_group(
                &opts.col_gyr,
                ["gyr_x", "gyr_y", "gyr_z"],
                &header,
                nh,
                path,
                "gyr",
            )?,
        };
        let acc = match (&opts.col_acc, nh) {
            (None, true) => Some([4, 5, 6]),
            _ => resolve_group(
                &opts.col_acc,
                ["acc_x", "acc_y", "acc_z"],
                &header,
                nh,
                path,
                "acc",
            )?,
        };
        let mag = resolve_group(
            &opts.col_mag,
            ["mag_x", "mag_y", "mag_z"],
            &header,
            nh,
            path,
            "mag",
        )?;
        let q = resolve_group(
            &opts.col_q,
            ["q_w", "q_x", "q_y", "q_z"],
            &header,
            nh,
            path,
            "q",
        )?;
        let dth = resolve_group(
            &opts.col_dth,
            ["dth_x", "dth_y", "dth_z"],
            &header,
            nh,
            path,
            "dth",
        )?;
        let single = |flag: &Option<String>, default: &str, what: &str| -> Result<Option<usize>> {
            match flag {
                Some(s) => Ok(Some(resolve_one(
                    &ColSpec::parse_one(s),
                    &header,
                    nh,
                    path,
                    what,
                )?)),
                None if nh => Ok(None),
                None => Ok(header.iter().position(|h| h == default)),
            }
        };
        let movement = single(&opts.col_movement, "movement", "movement")?;
        let vel = resolve_group(
            &opts.col_vel,
            ["vel_e", "vel_n", "vel_u"],
            &header,
            nh,
            path,
            "vel",
        )?;
        let pos = resolve_group(
            &opts.col_pos,
            ["lat_deg", "lon_deg", "alt_m"],
            &header,
            nh,
            path,
            "pos",
        )?;
        let vel_sigma = single(&opts.col_vel_sigma, "vel_sigma_m_s", "vel-sigma")?;
        let airspeed = single(&opts.col_airspeed, "airspeed_m_s", "airspeed")?;
        let gnss_delay = single(&None, "gnss_delay_s", "gnss-delay")?;
        let ncells = (!opts.no_header).then_some(header.len());
        Ok(Self {
            path: path.to_path_buf(),
            rdr,
            blank_lines,
            rec,
            cols: Cols {
                t,
                gyr,
                acc,
                mag,
                q,
                dth,
                movement,
                vel,
                vel_sigma,
                pos,
                airspeed,
                gnss_delay,
            },
            header,
            gyr_scale: opts.gyr_scale(),
            acc_scale: opts.acc_scale(),
            mag_scale: opts.mag_scale(),
            time_scale: opts.time_scale(),
            ncells,
            opts: opts.clone(),
            index: 0,
            prev: None,
            problems: ProblemCounts::default(),
            gzip_cut,
            done: false,
        })
    }

    /// The file name (for messages).
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// The header names (empty with `--no-header`).
    pub fn header(&self) -> &[String] {
        &self.header
    }
    /// The row problems met so far (after the last row: of the whole file).
    pub fn problems(&self) -> &ProblemCounts {
        &self.problems
    }
    /// The file has gyro columns.
    pub fn has_gyr(&self) -> bool {
        self.cols.gyr.is_some()
    }
    /// The file has accelerometer columns.
    pub fn has_acc(&self) -> bool {
        self.cols.acc.is_some()
    }
    /// The file has magnetometer columns.
    pub fn has_mag(&self) -> bool {
        self.cols.mag.is_some()
    }
    /// The file has ground-truth quaternion columns.
    pub fn has_q(&self) -> bool {
        self.cols.q.is_some()
    }
    /// The file has angle-increment columns.
    pub fn has_dth(&self) -> bool {
        self.cols.dth.is_some()
    }
    /// The file has a movement column.
    pub fn has_movement(&self) -> bool {
        self.cols.movement.is_some()
    }
    /// The file has GNSS velocity or position columns.
    pub fn has_gnss(&self) -> bool {
        self.cols.vel.is_some() || self.cols.pos.is_some()
    }
    /// The file has an airspeed column.
    pub fn has_airspeed(&self) -> bool {
        self.cols.airspeed.is_some()
    }

    /// Stops reading a group of columns (its cells are then neither parsed nor checked, and the
    /// group is `None` in every record). Speeds up commands that need few columns.
    pub fn ignore(&mut self, group: Group) {
        match group {
            Group::Gyr => self.cols.gyr = None,
            Group::Acc => self.cols.acc = None,
            Group::Mag => self.cols.mag = None,
            Group::Q => self.cols.q = None,
            Group::Dth => self.cols.dth = None,
            Group::Movement => self.cols.movement = None,
            Group::Vel => self.cols.vel = None,
            Group::VelSigma => self.cols.vel_sigma = None,
            Group::Pos => self.cols.pos = None,
            Group::Airspeed => self.cols.airspeed = None,
            Group::GnssDelay => self.cols.gnss_delay = None,
        }
    }

    /// Errors unless the quaternion columns are present.
    pub fn require_q(&self) -> Result<()> {
        if !self.has_q() {
            bail!(
                "{}: missing quaternion columns q_w,q_x,q_y,q_z (or --col-q); the header has: {}",
                self.path.display(),
                self.header.join(",")
            );
        }
        Ok(())
    }

    /// The value of cell `i`: `Ok(NaN)` for an empty cell or `NaN`, `Err(text)` for a cell that
    /// is not a number.
    fn cell(&self, i: usize) -> Result<f64, String> {
        let Some(raw) = self.rec.get(i) else {
            return Ok(f64::NAN);
        };
        if raw.is_empty() {
            return Ok(f64::NAN);
        }
        let s = std::str::from_utf8(raw).map_err(|_| String::from_utf8_lossy(raw).into_owned())?;
        s.parse::<f64>().map_err(|_| s.to_string())
    }

    /// The column's name for messages: `3 ('gyr_y')` (1-based, as editors count).
    pub fn column_name(&self, i: usize) -> String {
        match self.header.get(i) {
            Some(h) => format!("{} ('{h}')", i + 1),
            None => format!("{}", i + 1),
        }
    }

    /// `N` cells of a group: `None` when any is missing or not a number (a problem then).
    fn cells<const N: usize>(
        &self,
        c: Option<[usize; N]>,
        group: Group,
        problems: &mut Vec<RowProblem>,
    ) -> Option<[f64; N]> {
        let c = c?;
        let mut v = [0.0; N];
        let mut ok = true;
        for (o, &i) in v.iter_mut().zip(&c) {
            match self.cell(i) {
                Ok(x) => *o = x,
                Err(text) => {
                    ok = false;
                    problems.push(RowProblem::NotANumber {
                        group,
                        column: i,
                        text,
                    });
                }
            }
        }
        (ok && v.iter().all(|x| x.is_finite())).then_some(v)
    }

    /// One optional cell: `None` when the column is absent, the cell empty or NaN, or not a
    /// number (a problem then).
    fn scalar(
        &self,
        c: Option<usize>,
        group: Group,
        problems: &mut Vec<RowProblem>,
    ) -> Option<f64> {
        match self.cell(c?) {
            Ok(v) => v.is_finite().then_some(v),
            Err(text) => {
                problems.push(RowProblem::NotANumber {
                    group,
                    column: c?,
                    text,
                });
                None
            }
        }
    }

    /// The cells of an aiding group (GNSS velocity, position), FORMAT.md's slower sensors: all
    /// empty is no sample in this row; some empty while the others have values is a missing
    /// sample and a problem ([`RowProblem::Incomplete`]).
    fn aiding_cells(
        &self,
        c: Option<[usize; 3]>,
        group: Group,
        problems: &mut Vec<RowProblem>,
    ) -> Option<[f64; 3]> {
        let cols = c?;
        let n0 = problems.len();
        let v = self.cells(c, group, problems);
        if v.is_none() && problems.len() == n0 {
            let finite: Vec<bool> = cols
                .iter()
                .map(|&i| self.cell(i).is_ok_and(f64::is_finite))
                .collect();
            if let Some(k) = finite
                .iter()
                .position(|f| !f)
                .filter(|_| finite.contains(&true))
            {
                problems.push(RowProblem::Incomplete {
                    group,
                    column: cols[k],
                });
            }
        }
        v
    }

    fn vec3(
        &self,
        c: Option<[usize; 3]>,
        scale: f64,
        group: Group,
        problems: &mut Vec<RowProblem>,
    ) -> Option<Vec3<f64>> {
        self.cells(c, group, problems)
            .map(|v| Vec3::new(v[0], v[1], v[2]) * scale)
    }

    fn parse_row(&mut self) -> Record {
        let line = self
            .rec
            .position()
            .map_or(0, |p| self.blank_lines.line_of(p));
        let mut problems = Vec::new();
        let cells = self.rec.len();
        let expected = *self.ncells.get_or_insert(cells);
        let t_s = match self.cols.t {
            None => self.index as f64 / self.opts.rate_hz.unwrap_or(1.0),
            Some(i) => match self.cell(i) {
                Ok(t) if (t * self.time_scale).is_finite() => t * self.time_scale,
                Ok(t) => {
                    if cells == expected {
                        problems.push(RowProblem::TimeMissing {
                            column: i,
                            text: if t.is_nan() {
                                String::new()
                            } else {
                                t.to_string()
                            },
                        });
                    }
                    f64::NAN
                }
                Err(text) => {
                    if cells == expected {
                        problems.push(RowProblem::TimeMissing { column: i, text });
                    }
                    f64::NAN
                }
            },
        };
        let empty = Record {
            line,
            index: self.index,
            t_s,
            gyr_rad_s: None,
            acc_m_s2: None,
            mag: None,
            q: None,
            dth_rad: None,
            movement: None,
            vel_enu_m_s: None,
            vel_sigma_m_s: None,
            pos: None,
            airspeed_m_s: None,
            gnss_delay_s: None,
            problems: Vec::new(),
        };
        self.index += 1;
        if cells != expected {
            // The columns cannot be trusted: no value of the row is used.
            return Record {
                problems: vec![RowProblem::CellCount { cells, expected }],
                ..empty
            };
        }
        if t_s.is_finite() {
            match self.prev {
                Some((pt, pl)) if t_s <= pt => problems.push(RowProblem::TimeNotIncreasing {
                    column: self.cols.t.unwrap_or(0),
                    t_s,
                    prev_t_s: pt,
                    prev_line: pl,
                }),
                _ => self.prev = Some((t_s, line)),
            }
        }
        let q = self
            .cells(self.cols.q, Group::Q, &mut problems)
            .and_then(try_quat_from_wxyz);
        let movement = match self.cols.movement {
            None => None,
            Some(i) => match self.cell(i) {
                Ok(m) => (!m.is_nan()).then_some(m != 0.0),
                Err(text) => {
                    problems.push(RowProblem::NotANumber {
                        group: Group::Movement,
                        column: i,
                        text,
                    });
                    None
                }
            },
        };
        let gyr_rad_s = self.vec3(self.cols.gyr, self.gyr_scale, Group::Gyr, &mut problems);
        let acc_m_s2 = self.vec3(self.cols.acc, self.acc_scale, Group::Acc, &mut problems);
        let mag = self.vec3(self.cols.mag, self.mag_scale, Group::Mag, &mut problems);
        let dth_rad = self.vec3(self.cols.dth, 1.0, Group::Dth, &mut problems);
        let vel_enu_m_s = self
            .aiding_cells(self.cols.vel, Group::Vel, &mut problems)
            .map(|v| Vec3::new(v[0], v[1], v[2]));
        let pos = self
            .aiding_cells(self.cols.pos, Group::Pos, &mut problems)
            .map(|p| Geodetic::new(p[0], p[1], p[2]))
            .filter(|p| {
                let ok = p.is_valid_origin();
                if !ok {
                    problems.push(RowProblem::Incomplete {
                        group: Group::Pos,
                        column: self.cols.pos.map_or(0, |c| c[0]),
                    });
                }
                ok
            });
        let vel_sigma_m_s = self.scalar(self.cols.vel_sigma, Group::VelSigma, &mut problems);
        let airspeed_m_s = self.scalar(self.cols.airspeed, Group::Airspeed, &mut problems);
        let gnss_delay_s = self.scalar(self.cols.gnss_delay, Group::GnssDelay, &mut problems);
        Record {
            gyr_rad_s,
            acc_m_s2,
            mag,
            q,
            dth_rad,
            movement,
            vel_enu_m_s,
            vel_sigma_m_s,
            pos,
            airspeed_m_s,
            gnss_delay_s,
            problems,
            ..empty
        }
    }

    /// The error of `--strict` for the first problem of a record.
    fn strict_error(&self, r: &Record) -> Option<anyhow::Error> {
        let p = r.problems.first()?;
        let col = p.column().map_or(0, |c| c + 1);
        Some(anyhow!(
            "{}:{}:{col}: {} (--strict refuses the file)",
            self.path.display(),
            r.line,
            p.describe(&self.header)
        ))
    }
}

impl ColSpec {
    fn parse_one(s: &str) -> Self {
        ColSpec::parse(s)
    }
}

impl Iterator for RecordReader {
    type Item = Result<Record>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.rdr.read_byte_record(&mut self.rec) {
            Ok(false) => {
                self.done = true;
                self.problems.notes.extend(self.gzip_cut.note());
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(
                    match e.position().map(|p| p.line()).filter(|l| *l > 0) {
                        Some(line) => anyhow!("{}:{line}: {e}", self.path.display()),
                        None => anyhow!(
                            "{}: cannot read the file after data row {}: {e}",
                            self.path.display(),
                            self.index
                        ),
                    },
                ))
            }
            Ok(true) => {
                let r = self.parse_row();
                if self.opts.strict {
                    if let Some(e) = self.strict_error(&r) {
                        self.done = true;
                        return Some(Err(e));
                    }
                }
                self.problems.add(&r);
                Some(Ok(r))
            }
        }
    }
}

enum Sink {
    Plain(BufWriter<File>),
    Gz(flate2::write::GzEncoder<BufWriter<File>>),
    Stdout(BufWriter<std::io::Stdout>),
}

/// Writes a CSV of numbers with full f64 precision (shortest round-trip representation, so a
/// value read back is bit-identical). Gzip (level 1, fast) when the file name ends in `.gz`;
/// `-` is stdout.
///
/// Atomic: the rows go to a temporary file beside the target (`.<name>.tmp-<pid>-<n>`), which
/// [`CsvWriter::finish`] renames to the target. A writer dropped without `finish` (an error
/// on the way) removes its temporary file, so a failed run leaves no file at the output path
/// (a file already there stays as it was).
pub struct CsvWriter {
    sink: Option<Sink>,
    path: PathBuf,
    tmp: Option<PathBuf>,
    line: String,
    ncols: usize,
}

impl std::fmt::Debug for CsvWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter")
            .field("path", &self.path)
            .finish()
    }
}

/// The temporary file beside `path` that [`CsvWriter`] writes before renaming.
pub(crate) fn temp_beside(path: &Path) -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = N.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        // Not finished: remove the partial temporary file.
        self.sink = None;
        if let Some(t) = self.tmp.take() {
            let _ = std::fs::remove_file(t);
        }
    }
}

/// Appends `v` at full precision (the shortest representation that reads back the same `f64`),
/// NaN as `NaN`.
fn push_number(line: &mut String, b: &mut ryu::Buffer, v: f64) {
    if v.is_nan() {
        line.push_str("NaN");
    } else {
        line.push_str(b.format(v));
    }
}

impl CsvWriter {
    /// Creates the (temporary) file for `path` and writes the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        Self::create_as(path, header, true)
    }

    /// Creates `path` itself (not a temporary file renamed at the end) and writes the header:
    /// a live input's output, whose rows are seen in the file as they are flushed
    /// ([`CsvWriter::flush`]); a run that fails leaves the rows written so far.
    pub fn create_live(path: &Path, header: &[&str]) -> Result<Self> {
        Self::create_as(path, header, false)
    }

    fn create_as(path: &Path, header: &[&str], atomic: bool) -> Result<Self> {
        let (sink, tmp) = if path.as_os_str() == "-" {
            (Sink::Stdout(BufWriter::new(std::io::stdout())), None)
        } else {
            if path.is_dir() {
                bail!("cannot create {}: it is a folder", path.display());
            }
            let tmp = if atomic {
                temp_beside(path)
            } else {
                path.to_path_buf()
            };
            let f =
                File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
            let w = BufWriter::with_capacity(1 << 16, f);
            let sink = if path.extension().is_some_and(|e| e == "gz") {
                Sink::Gz(flate2::write::GzEncoder::new(
                    w,
                    flate2::Compression::fast(),
                ))
            } else {
                Sink::Plain(w)
            };
            (sink, atomic.then_some(tmp))
        };
        let mut w = Self {
            sink: Some(sink),
            path: path.to_path_buf(),
            tmp,
            line: String::with_capacity(256),
            ncols: header.len(),
        };
        w.line.push_str(&header.join(","));
        w.line.push('\n');
        w.flush_line()?;
        Ok(w)
    }

    fn out(&mut self) -> Option<&mut dyn Write> {
        match self.sink.as_mut()? {
            Sink::Plain(w) => Some(w),
            Sink::Gz(w) => Some(w),
            Sink::Stdout(w) => Some(w),
        }
    }

    fn flush_line(&mut self) -> Result<()> {
        let line = std::mem::take(&mut self.line);
        let r = match self.out() {
            Some(o) => o.write_all(line.as_bytes()),
            None => Err(std::io::Error::other("writer already finished")),
        };
        self.line = line;
        self.line.clear();
        r.with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Writes one row of numbers (NaN is written as `NaN`, a missing value).
    pub fn write_row(&mut self, values: &[f64]) -> Result<()> {
        debug_assert_eq!(values.len(), self.ncols);
        let mut b = ryu::Buffer::new();
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            push_number(&mut self.line, &mut b, *v);
        }
        self.line.push('\n');
        self.flush_line()
    }

    /// Writes one row whose `None` cells stay empty (FORMAT.md's cells of a slower sensor on rows
    /// without a new sample); a `Some(NaN)` is written as `NaN`.
    pub fn write_row_cells(&mut self, values: &[Option<f64>]) -> Result<()> {
        debug_assert_eq!(values.len(), self.ncols);
        let mut b = ryu::Buffer::new();
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            if let Some(v) = v {
                push_number(&mut self.line, &mut b, *v);
            }
        }
        self.line.push('\n');
        self.flush_line()
    }

    /// Writes one row of numbers followed by one text cell (which must not contain `,` or a
    /// newline; e.g. the `status` column).
    pub fn write_row_text(&mut self, values: &[f64], text: &str) -> Result<()> {
        debug_assert_eq!(values.len() + 1, self.ncols);
        let mut b = ryu::Buffer::new();
        for v in values {
            push_number(&mut self.line, &mut b, *v);
            self.line.push(',');
        }
        self.line.push_str(text);
        self.line.push('\n');
        self.flush_line()
    }

    /// Sends the rows written so far on (to the file, the gzip stream or stdout): what a live
    /// output does after each row. The file still appears at the target only at
    /// [`CsvWriter::finish`]; `-` (stdout) is where a flushed row is seen at once.
    pub fn flush(&mut self) -> Result<()> {
        let r = match self.out() {
            Some(o) => o.flush(),
            None => Err(std::io::Error::other("writer already finished")),
        };
        r.with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Flushes and closes the file (completing the gzip stream) and renames it to the target.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path.clone();
        let r = match self.sink.take() {
            Some(Sink::Plain(w)) => w
                .into_inner()
                .map_err(|e| e.into_error())
                .and_then(|f| f.sync_data()),
            Some(Sink::Stdout(mut w)) => w.flush(),
            Some(Sink::Gz(w)) => w
                .finish()
                .and_then(|w| w.into_inner().map_err(|e| e.into_error()))
                .and_then(|f| f.sync_data()),
            None => Ok(()),
        };
        r.with_context(|| format!("cannot write {}", path.display()))?;
        if let Some(tmp) = self.tmp.take() {
            if let Err(e) = std::fs::rename(&tmp, &path) {
                let _ = std::fs::remove_file(&tmp);
                return Err(e).with_context(|| format!("cannot write {}", path.display()));
            }
        }
        Ok(())
    }
}

//! The CLI never throws a row away (issue 8): every data row of a corrupted log gets an output
//! row with a status that says what was wrong, `--strict` refuses with file:line:column, and a
//! failed run leaves no file at the output path (single file and folder mode).

mod common;

use common::{lines, p, run, run_ok, stderr};
use std::path::{Path, PathBuf};

/// A clean simulated log (t, gyr, acc, mag, q, dth; 100 Hz) as lines, header first.
fn clean_log(dir: &Path, duration_s: &str) -> Vec<String> {
    let f = p(dir, "clean_sim.csv");
    run_ok(&[
        "simulate",
        "coning",
        "--half-angle-deg",
        "15",
        "--freq-hz",
        "0.5",
        "--rate-hz",
        "100",
        "--duration-s",
        duration_s,
        "--mag",
        "-o",
        &f,
    ]);
    let l = lines(&f);
    std::fs::remove_file(&f).unwrap();
    l
}

fn cells(line: &str) -> Vec<String> {
    line.split(',').map(str::to_string).collect()
}

fn save(path: &str, lines: &[String]) {
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// Data rows (0-based) corrupted in `corrupt_log`, and how.
const BAD_CELL: usize = 50; // gyr_y = "abc"   → gyr_invalid
const SHORT_FIRST: usize = 1; // 5 cells only → row_invalid (row 0's dt looks past it)
const DUP_TIME: usize = 80; // t = t of row 79 → dt_invalid
const SHORT: usize = 81; // cells cut → row_invalid
const NO_TIME: usize = 120; // t empty → dt_invalid
const EXTRA: usize = 150; // one cell more → row_invalid

/// The corrupted log, and the reference: the same log with the rejected rows deleted and the
/// bad cell empty (what the row rules say the corrupted log must be equivalent to).
fn corrupt_log(clean: &[String]) -> (Vec<String>, Vec<String>) {
    let mut bad = clean.to_vec();
    let row = |k: usize| k + 1; // line index of data row k
    let mut c = cells(&bad[row(BAD_CELL)]);
    c[2] = "abc".into();
    bad[row(BAD_CELL)] = c.join(",");
    let mut reference = bad.clone();
    let mut c = cells(&reference[row(BAD_CELL)]);
    c[2] = String::new();
    reference[row(BAD_CELL)] = c.join(",");
    bad[row(SHORT_FIRST)] = cells(&bad[row(SHORT_FIRST)])[..5].join(",");
    let t_prev = cells(&bad[row(DUP_TIME - 1)])[0].clone();
    let mut c = cells(&bad[row(DUP_TIME)]);
    c[0] = t_prev;
    bad[row(DUP_TIME)] = c.join(",");
    bad[row(SHORT)] = cells(&bad[row(SHORT)])[..9].join(",");
    let mut c = cells(&bad[row(NO_TIME)]);
    c[0] = String::new();
    bad[row(NO_TIME)] = c.join(",");
    bad[row(EXTRA)] = bad[row(EXTRA)].clone() + ",7";
    for k in [EXTRA, NO_TIME, SHORT, DUP_TIME, SHORT_FIRST] {
        reference.remove(row(k));
    }
    (bad, reference)
}

const REJECTED: [(usize, &str); 5] = [
    (SHORT_FIRST, "row_invalid"),
    (DUP_TIME, "dt_invalid"),
    (SHORT, "row_invalid"),
    (NO_TIME, "dt_invalid"),
    (EXTRA, "row_invalid"),
];

/// `run` (online and `--offline`): one output row per data row; the rejected rows hold the
/// attitude with their status; every other row is bit-identical to a run over the reference
/// file (the rejected rows deleted, the bad cell empty), which is what "state unchanged, the
/// previous valid time kept" means. One stderr summary counts each kind with its lines.
#[test]
fn run_keeps_every_row_and_equals_the_log_without_the_bad_rows() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "2");
    let (bad, reference) = corrupt_log(&clean);
    let (fb, fr) = (p(d.path(), "bad.csv"), p(d.path(), "ref.csv"));
    save(&fb, &bad);
    save(&fr, &reference);
    for offline in [false, true] {
        let (ob, or) = (p(d.path(), "ob.csv"), p(d.path(), "or.csv"));
        let mut args = vec!["run"];
        if offline {
            args.push("--offline");
        }
        let o = run_ok(&[&args[..], &[fb.as_str(), "-o", &ob]].concat());
        run_ok(&[&args[..], &[fr.as_str(), "-o", &or]].concat());
        let (lb, lr) = (lines(&ob), lines(&or));
        assert_eq!(lb.len(), bad.len(), "one output row per data row");
        let q_of = |l: &str| cells(l)[1..5].join(",");
        let status = |l: &str| cells(l).last().cloned().unwrap_or_default();
        for (k, what) in REJECTED {
            assert_eq!(status(&lb[k + 1]), what, "row {k}: {}", lb[k + 1]);
            assert_eq!(q_of(&lb[k + 1]), q_of(&lb[k]), "row {k} holds the attitude");
        }
        assert!(
            status(&lb[BAD_CELL + 1]).contains("gyr_invalid"),
            "{}",
            lb[BAD_CELL + 1]
        );
        // Without the rejected rows: identical to the reference, bit for bit (time included).
        let kept: Vec<&String> = lb
            .iter()
            .enumerate()
            .filter(|(i, _)| *i == 0 || !REJECTED.iter().any(|(k, _)| k + 1 == *i))
            .map(|(_, l)| l)
            .collect();
        assert_eq!(kept.len(), lr.len());
        for (a, b) in kept.iter().zip(&lr) {
            assert_eq!(*a, b, "offline = {offline}");
        }
        let e = stderr(&o);
        assert!(
            e.contains("rows in, ") && e.contains(&format!("{} rows out", bad.len() - 1)),
            "{e}"
        );
        assert!(e.contains("row_invalid 3 (lines 3, 83, 152)"), "{e}");
        assert!(e.contains("dt_invalid 2 (lines 82, 122)"), "{e}");
        assert!(e.contains("gyr_invalid 1 (line 52)"), "{e}");
        assert!(e.contains("6 row(s) with problems, all kept"), "{e}");
    }
}

/// `--strict`: `run`, `integrate`, `eval` (truth and estimate) and `plot` refuse the corrupted
/// log at its first problem, naming file, line and column, and write nothing.
#[test]
fn strict_refuses_with_file_line_and_column_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "2");
    let (bad, _) = corrupt_log(&clean);
    let fb = p(d.path(), "bad.csv");
    let fc = p(d.path(), "clean.csv");
    save(&fb, &bad);
    save(&fc, &clean);
    let out = p(d.path(), "out.csv");
    let png = p(d.path(), "out.png");
    // The first problem: data row 1 (line 3) has 5 cells, the header 17 → column 6.
    let at = format!("{fb}:3:6:");
    let cases: Vec<Vec<&str>> = vec![
        vec!["run", "--strict", &fb, "-o", &out],
        vec!["run", "--strict", "--offline", &fb, "-o", &out],
        vec!["integrate", "--strict", "-m", "rk4", &fb, "-o", &out],
        vec!["eval", "--strict", &fc, "--truth", &fb],
        vec!["eval", "--strict", &fb, "--truth", &fc],
        vec!["plot", "--strict", &fb, "-o", &png],
    ];
    for args in cases {
        let o = run(&args);
        assert!(!o.status.success(), "{args:?} must fail");
        let e = stderr(&o);
        assert!(e.contains(&at), "{args:?}: {e}");
        assert!(
            e.contains("5 cells, the header 17") && e.contains("--strict"),
            "{e}"
        );
        assert!(!e.contains("panicked"), "{e}");
        assert!(
            !Path::new(&out).exists() && !Path::new(&png).exists(),
            "{args:?}"
        );
        let hidden = std::fs::read_dir(d.path())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .starts_with('.')
            })
            .count();
        assert_eq!(hidden, 0, "no temporary file left");
    }
    // Without --strict all of them succeed.
    run_ok(&["integrate", "-m", "rk4", &fb, "-o", &out]);
    run_ok(&["eval", &fc, "--truth", &fb]);
}

/// `integrate`: a rejected row is skipped and the update over it held (its motion is unknown);
/// the rows are accounted for on stderr.
#[test]
fn integrate_holds_over_rejected_rows() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "2");
    let (bad, _) = corrupt_log(&clean);
    let fb = p(d.path(), "bad.csv");
    save(&fb, &bad);
    let out = p(d.path(), "o.csv");
    let o = run_ok(&["integrate", "-m", "rk1", &fb, "-o", &out]);
    let l = lines(&out);
    // rk1: one output row per row with a valid time (the initial attitude, then one update
    // per interval between valid rows).
    assert_eq!(l.len() - 1, bad.len() - 1 - REJECTED.len());
    let e = stderr(&o);
    // Five rejected rows make four held updates (rows 80 and 81 are one gap), plus the two
    // intervals that touch the gyro cell "abc".
    assert!(e.contains("6 update(s) held"), "{e}");
    assert!(
        e.contains("row_invalid 3") && e.contains("dt_invalid 2"),
        "{e}"
    );
    // The attitude does not move over a held update: the output row after row 0 (the gap of
    // row 1) equals the initial attitude.
    assert_eq!(cells(&l[1])[1..5], cells(&l[2])[1..5]);
}

/// `eval`: rejected truth and estimate rows are counted, not evaluated or matched.
#[test]
fn eval_counts_rejected_rows() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "2");
    let (bad, _) = corrupt_log(&clean);
    let (fb, fc) = (p(d.path(), "bad.csv"), p(d.path(), "clean.csv"));
    save(&fb, &bad);
    save(&fc, &clean);
    let o = run_ok(&["eval", &fc, "--truth", &fb, "--csv"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut it = text.lines();
    let h: Vec<&str> = it.next().unwrap().split(',').collect();
    let v: Vec<&str> = it.next().unwrap().split(',').collect();
    let get = |n: &str| v[h.iter().position(|x| *x == n).unwrap()].to_string();
    assert_eq!(get("truth_rows"), "201");
    assert_eq!(get("truth_rejected"), "5");
    assert_eq!(get("estimate_rejected"), "0");
    // The clean file is its own estimate: every accepted truth row is matched exactly.
    let evaluated: u64 = get("evaluated").parse().unwrap();
    // (eval does not parse the gyro columns: the row with gyr_y "abc" is a normal truth row.)
    assert_eq!(evaluated, 201 - 5, "{text}");
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv: 5 row(s) with problems, all kept"),
        "{e}"
    );
}

/// Folder mode: good and corrupted logs succeed by default; a file that cannot be read fails,
/// is listed at the end, and leaves no output; the exit status is non-zero.
#[test]
fn folder_lists_failures_at_the_end_and_leaves_no_partial_output() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "1");
    let (bad, _) = corrupt_log_short(&clean);
    let dir = d.path().join("in");
    std::fs::create_dir(&dir).unwrap();
    save(&p(&dir, "a_good.csv"), &clean);
    save(&p(&dir, "b_corrupt.csv"), &bad);
    // A gzip stream corrupt in the middle: the file cannot be read to its end (a stream cut
    // short is no failure: its complete rows are read, with a note; attitude-io salvage.rs).
    let mut gz = {
        use std::io::Write;
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all((clean.join("\n") + "\n").as_bytes()).unwrap();
        e.finish().unwrap()
    };
    let mid = gz.len() / 2;
    gz[mid..mid + 8].fill(0xFF);
    std::fs::write(dir.join("c_cut.csv.gz"), &gz).unwrap();
    let out = d.path().join("out");
    let o = run(&["run", &dir.to_string_lossy(), "-o", &out.to_string_lossy()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    let tail = &e[e.find("1 of 3 files failed").expect(&e)..];
    assert!(
        tail.contains("c_cut.csv.gz"),
        "failures listed at the end: {e}"
    );
    assert!(
        !tail.contains("a_good") && !tail.contains("b_corrupt"),
        "{e}"
    );
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["a_good.csv", "b_corrupt.csv"],
        "no partial or temporary file"
    );
    assert_eq!(lines(&p(&out, "b_corrupt.csv")).len(), bad.len());
    // --strict: the corrupted log fails too, and its old output stays as it was.
    let before = std::fs::read_to_string(out.join("b_corrupt.csv")).unwrap();
    let o = run(&[
        "run",
        "--strict",
        &dir.to_string_lossy(),
        "-o",
        &out.to_string_lossy(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    let tail = &e[e.find("2 of 3 files failed").expect(&e)..];
    assert!(
        tail.contains("b_corrupt.csv:") && tail.contains("c_cut.csv.gz"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("b_corrupt.csv")).unwrap(),
        before
    );
    // eval over the folders: by default the corrupted truth is scored (c_cut has no estimate);
    // with --strict it fails, listed at the end with file:line:column.
    let (td, ed) = (dir.to_string_lossy(), out.to_string_lossy());
    let o = run(&["eval", "--truth-dir", &td, "--est-dir", &ed]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["eval", "--strict", "--truth-dir", &td, "--est-dir", &ed]);
    assert!(!o.status.success());
    let e = stderr(&o);
    let tail = &e[e.find("1 of 3 trial(s) failed:").expect(&e)..];
    assert!(
        tail.contains("b_corrupt: ") && tail.contains("b_corrupt.csv:4:"),
        "{e}"
    );
}

/// A corrupted copy for 1 s logs (the rows of `corrupt_log` that exist in 101 rows).
fn corrupt_log_short(clean: &[String]) -> (Vec<String>, ()) {
    let mut bad = clean.to_vec();
    bad[3] = cells(&bad[3])[..4].join(",");
    bad[30] = bad[29].clone();
    bad[60] = bad[60].replace(',', ",x");
    (bad, ())
}

/// A seeded xorshift64 generator.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// Issue 8's experiment: 400 copies of a log with a few corrupted lines each (a cell that is not
/// a number, a short or long row, a repeated, missing or earlier time stamp). By default none
/// is refused, every data row has an output row, and `eval --est-dir` scores all 400; with
/// `--strict` all 400 are refused with file:line:column and no output is written.
#[test]
fn four_hundred_corrupted_copies_none_refused_all_rows_accounted() {
    let d = tempfile::tempdir().unwrap();
    let clean = clean_log(d.path(), "1");
    let n_rows = clean.len() - 1;
    let dir = d.path().join("copies");
    std::fs::create_dir(&dir).unwrap();
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    for copy in 0..400 {
        let mut l = clean.clone();
        for _ in 0..3 {
            let k = 1 + rng.below(n_rows);
            let mut c = cells(&l[k]);
            let col = rng.below(c.len());
            l[k] = match rng.below(6) {
                0 => {
                    c[col] = "1.2.3".into();
                    c.join(",")
                }
                1 => c[..col.max(1)].join(","),
                2 => c.join(",") + ",0",
                3 => {
                    c[0] = cells(&l[k - 1])[0].clone();
                    c.join(",")
                }
                4 => {
                    c[0] = String::new();
                    c.join(",")
                }
                _ => {
                    c[0] = "-1".into();
                    c.join(",")
                }
            };
        }
        save(&p(&dir, &format!("copy_{copy:03}.csv")), &l);
    }
    let out = d.path().join("est");
    let o = run_ok(&[
        "run",
        &dir.to_string_lossy(),
        "-o",
        &out.to_string_lossy(),
        "--jobs",
        "2",
    ]);
    assert!(!stderr(&o).contains("failed"), "{}", stderr(&o));
    let outs = std::fs::read_dir(&out).unwrap().count();
    assert_eq!(outs, 400, "no file refused");
    for copy in 0..400 {
        let l = lines(&p(&out, &format!("copy_{copy:03}.csv")));
        assert_eq!(
            l.len() - 1,
            n_rows,
            "copy {copy}: every data row has an output row"
        );
    }
    let o = run_ok(&[
        "eval",
        "--truth-dir",
        &dir.to_string_lossy(),
        "--est-dir",
        &out.to_string_lossy(),
        "--csv",
    ]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let trials = text.lines().filter(|l| l.starts_with("copy_")).count();
    assert_eq!(trials, 400, "every copy is scored");
    assert!(!stderr(&o).contains("no estimate"), "{}", stderr(&o));
    // --strict: every copy is refused, each with file:line:column, nothing written.
    let strict_out = d.path().join("strict");
    let o = run(&[
        "run",
        "--strict",
        &dir.to_string_lossy(),
        "-o",
        &strict_out.to_string_lossy(),
        "--jobs",
        "2",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("400 of 400 files failed"), "{e}");
    let located = e
        .lines()
        .filter(|l| {
            // "  <dir>/copy_NNN.csv: <dir>/copy_NNN.csv:LINE:COL: ..."
            l.split(".csv:").nth(2).is_some_and(|rest| {
                let mut it = rest.split(':');
                let line = it.next().is_some_and(|x| x.parse::<u64>().is_ok());
                let col = it.next().is_some_and(|x| x.parse::<u64>().is_ok());
                line && col
            })
        })
        .count();
    assert_eq!(located, 400, "{e}");
    assert_eq!(std::fs::read_dir(&strict_out).unwrap().count(), 0);
    let _: PathBuf = strict_out;
}

//! The log reader's row rules, the sample reader, the atomic writer and the folder helpers.

use attitude::Vec3;
use attitude_io::{
    log_files, trial_name, AccUnit, CsvWriter, Group, GyrUnit, InputOptions, MagUnit, ProblemKind,
    Record, RecordReader, RowProblem, RowStatus, SampleRows, TimeUnit,
};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    f
}

fn read(f: &Path, o: &InputOptions) -> Vec<Record> {
    RecordReader::open(f, o)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

const HDR: &str = "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";

#[test]
fn bom_extra_columns_blank_lines_and_short_rows() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "bom.csv",
        "\u{feff}t,gyr_x,gyr_y,gyr_z,extra\n0,1,2,3,x\n\n0.5,1,2\n1.0 , 4, 5, 6,y\n",
    );
    let rows = read(&f, &InputOptions::default());
    // The blank line is not a data row; the short row is one (row_invalid, nothing used).
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0].gyr_rad_s, Some(Vec3::new(1.0, 2.0, 3.0)));
    assert!(rows[0].problems.is_empty());
    assert_eq!(rows[1].row_status(), RowStatus::RowInvalid);
    assert_eq!(
        rows[1].problems,
        vec![RowProblem::CellCount {
            cells: 3,
            expected: 5
        }]
    );
    assert_eq!(rows[1].gyr_rad_s, None);
    assert_eq!(rows[1].t_s, 0.5); // the time as read
    assert_eq!(rows[1].line, 4); // the line after the blank one (the csv crate says 3)
    assert_eq!(rows[2].line, 5);
    assert_eq!(rows[2].gyr_rad_s, Some(Vec3::new(4.0, 5.0, 6.0)));
    assert!(rows[0].acc_m_s2.is_none() && rows[0].q.is_none());
}

#[test]
fn units() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "u.csv",
        &format!("{HDR}1000,180,0,-90,0,0,1\n2500,0,0,0,0.5,0,0\n"),
    );
    let o = InputOptions {
        gyr_unit: GyrUnit::DegS,
        acc_unit: AccUnit::G,
        time_unit: TimeUnit::Us,
        ..Default::default()
    };
    let rows = read(&f, &o);
    let pi = std::f64::consts::PI;
    assert!((rows[0].t_s - 1e-3).abs() < 1e-18 && (rows[1].t_s - 2.5e-3).abs() < 1e-18);
    assert!((rows[0].gyr_rad_s.unwrap() - Vec3::new(pi, 0.0, -pi / 2.0)).norm() < 1e-15);
    assert!((rows[0].acc_m_s2.unwrap().z - 9.80665).abs() < 1e-15);
    assert!((rows[1].acc_m_s2.unwrap().x - 0.5 * 9.80665).abs() < 1e-15);
}

/// `--mag-unit`: each unit is read into µT by its exact factor (G = 100 µT, mG = 0.1 µT,
/// mT = 1000 µT, nT = 0.001 µT); the names of the command line map to the units.
#[test]
fn mag_units() {
    let d = tempfile::tempdir().unwrap();
    let hdr = "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
    let f = write(
        d.path(),
        "m.csv",
        &format!("{hdr}0,0,0,0,0,0,9.8,0.2,-0.45,3\n"),
    );
    for (name, unit, to_ut) in [
        ("uT", MagUnit::MicroTesla, 1.0),
        ("µT", MagUnit::MicroTesla, 1.0),
        ("mT", MagUnit::MilliTesla, 1e3),
        ("nT", MagUnit::NanoTesla, 1e-3),
        ("G", MagUnit::Gauss, 100.0),
        ("mG", MagUnit::MilliGauss, 0.1),
    ] {
        assert_eq!(MagUnit::from_name(name), Some(unit));
        let o = InputOptions {
            mag_unit: unit,
            ..Default::default()
        };
        let m = read(&f, &o)[0].mag.unwrap();
        assert_eq!(m, Vec3::new(0.2, -0.45, 3.0) * to_ut, "{name}");
    }
    assert_eq!(read(&f, &InputOptions::default())[0].mag.unwrap().z, 3.0);
    assert_eq!(MagUnit::from_name("gauss"), None);
}

/// One file with every kind of row problem: each row is returned, flagged with the right kind
/// and column, and the other groups of the row are kept.
#[test]
fn every_problem_kind_is_a_flagged_row() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "bad.csv",
        "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,q_w,q_x,q_y,q_z,movement\n\
         0.00,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1\n\
         0.01,0,abc,0,0,0,9.8,1,2,3,1,0,0,0,1\n\
         0.02,0,0,0,0,x,9.8,1,2,3,1,0,0,0,1\n\
         0.03,0,0,0,0,0,9.8,1,2,?,1,0,0,0,1\n\
         0.04,0,0,0,0,0,9.8,1,2,3,1,0,q,0,1\n\
         0.05,0,0,0,0,0,9.8,1,2,3,1,0,0,0,yes\n\
         0.05,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1\n\
         ,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1\n\
         0.07,0,0,0\n\
         0.08,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1,extra\n\
         0.04,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1\n\
         0.09,0,0,0,0,0,9.8,1,2,3,1,0,0,0,1\n",
    );
    let mut r = RecordReader::open(&f, &InputOptions::default()).unwrap();
    let rows: Vec<Record> = r.by_ref().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 12, "every data row is returned");
    let kinds: Vec<Vec<ProblemKind>> = rows
        .iter()
        .map(|r| r.problems.iter().map(RowProblem::kind).collect())
        .collect();
    use ProblemKind::*;
    let want: Vec<Vec<ProblemKind>> = vec![
        vec![],
        vec![CellInvalid(Group::Gyr)],
        vec![CellInvalid(Group::Acc)],
        vec![CellInvalid(Group::Mag)],
        vec![CellInvalid(Group::Q)],
        vec![CellInvalid(Group::Movement)],
        vec![DtInvalid],
        vec![DtInvalid],
        vec![RowInvalid],
        vec![RowInvalid],
        vec![DtInvalid],
        vec![],
    ];
    assert_eq!(kinds, want);
    // The group with the bad cell is missing; the others are kept.
    assert!(rows[1].gyr_rad_s.is_none() && rows[1].acc_m_s2.is_some() && rows[1].mag.is_some());
    assert!(rows[2].acc_m_s2.is_none() && rows[2].gyr_rad_s.is_some());
    assert!(rows[3].mag.is_none() && rows[4].q.is_none() && rows[5].movement.is_none());
    assert_eq!(
        rows[1].problems[0],
        RowProblem::NotANumber {
            group: Group::Gyr,
            column: 2,
            text: "abc".into()
        }
    );
    // Time problems: the repeated 0.05 and the 0.04 after 0.08 compare with the previous
    // *valid* time (0.05 on line 7; the row_invalid 0.08 has no valid time).
    match &rows[6].problems[0] {
        RowProblem::TimeNotIncreasing {
            prev_t_s,
            prev_line,
            ..
        } => assert_eq!((*prev_t_s, *prev_line), (0.05, 7)),
        p => panic!("{p:?}"),
    }
    match &rows[10].problems[0] {
        RowProblem::TimeNotIncreasing {
            t_s,
            prev_t_s,
            prev_line,
            ..
        } => assert_eq!((*t_s, *prev_t_s, *prev_line), (0.04, 0.05, 7)),
        p => panic!("{p:?}"),
    }
    assert!(rows[7].t_s.is_nan());
    assert_eq!(rows[8].problems[0].column(), Some(4)); // the first missing cell
    assert_eq!(rows[9].problems[0].column(), Some(15)); // the first extra cell
    assert_eq!(rows[11].row_status(), RowStatus::Ok);
    // The counts: each kind with its lines.
    let c = r.problems();
    assert_eq!(c.rows, 10);
    assert_eq!(c.count(DtInvalid), 3);
    assert_eq!(c.count(RowInvalid), 2);
    assert_eq!(c.count(CellInvalid(Group::Gyr)), 1);
    assert_eq!(c.kinds[&DtInvalid].1, vec![8, 9, 12]);
    let s = c.describe();
    assert!(s.contains("row_invalid 2 (lines 10, 11)"), "{s}");
    assert!(s.contains("dt_invalid 3 (lines 8, 9, 12)"), "{s}");
    assert!(s.contains("gyr_invalid 1 (line 3)"), "{s}");
}

#[test]
fn empty_and_nan_cells_are_missing_values_not_problems() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "gaps.csv",
        &format!("{HDR}0,0,,0,0,0,9.8\n0.01,NaN,0,0,nan,0,9.8\n"),
    );
    let o = InputOptions {
        strict: true,
        ..Default::default()
    };
    let rows = read(&f, &o);
    assert!(rows.iter().all(|r| r.problems.is_empty()));
    assert!(rows[0].gyr_rad_s.is_none() && rows[1].acc_m_s2.is_none());
}

#[test]
fn the_first_few_lines_are_kept_per_kind() {
    let d = tempfile::tempdir().unwrap();
    let mut text = String::from(HDR);
    for k in 0..20 {
        text += &format!("{},0,bad,0,0,0,9.8\n", k as f64 * 0.01);
    }
    let f = write(d.path(), "many.csv", &text);
    let mut r = RecordReader::open(&f, &InputOptions::default()).unwrap();
    assert_eq!(r.by_ref().count(), 20);
    let c = r.problems();
    assert_eq!(c.count(ProblemKind::CellInvalid(Group::Gyr)), 20);
    assert_eq!(
        c.kinds[&ProblemKind::CellInvalid(Group::Gyr)].1,
        vec![2, 3, 4, 5, 6]
    );
    assert!(
        c.describe().contains("(lines 2, 3, 4, 5, 6, …)"),
        "{}",
        c.describe()
    );
}

/// `--strict`: each kind of problem is an error naming file, line and (1-based) column.
#[test]
fn strict_names_file_line_and_column() {
    let d = tempfile::tempdir().unwrap();
    let ok = "0,0,0,0,0,0,9.8\n";
    let cases = [
        (
            "cell.csv",
            format!("{HDR}{ok}0.01,0,abc,0,0,0,9.8\n"),
            ":3:3:",
            "'abc' is not a number",
        ),
        (
            "short.csv",
            format!("{HDR}{ok}0.01,0,0\n"),
            ":3:4:",
            "3 cells, the header 7",
        ),
        (
            "long.csv",
            format!("{HDR}{ok}0.01,0,0,0,0,0,9.8,1\n"),
            ":3:8:",
            "8 cells",
        ),
        (
            "time.csv",
            format!("{HDR}{ok}{ok}"),
            ":3:1:",
            "not after 0 s on line 2",
        ),
        (
            "notime.csv",
            format!("{HDR}{ok},0,0,0,0,0,9.8\n"),
            ":3:1:",
            "time is missing",
        ),
        (
            "badtime.csv",
            format!("{HDR}{ok}x,0,0,0,0,0,9.8\n"),
            ":3:1:",
            "time 'x'",
        ),
    ];
    let o = InputOptions {
        strict: true,
        ..Default::default()
    };
    for (name, text, at, what) in cases {
        let f = write(d.path(), name, &text);
        let mut r = RecordReader::open(&f, &o).unwrap();
        assert!(r.next().unwrap().is_ok(), "{name}: the clean first row");
        let e = format!("{:#}", r.next().unwrap().unwrap_err());
        assert!(e.contains(&format!("{name}{at}")), "{name}: {e}");
        assert!(e.contains(what), "{name}: {e}");
        assert!(r.next().is_none(), "{name}: the stream ends at the error");
        // Without --strict the same file reads to the end.
        let n = RecordReader::open(&f, &InputOptions::default())
            .unwrap()
            .filter(|x| x.is_ok())
            .count();
        assert_eq!(n, 2, "{name}");
    }
}

#[test]
fn no_header_rows_must_match_the_first_row() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "nh.csv",
        "0,1,2,3,4,5,6\n1,1,2,3\n2,1,2,3,4,5,6\n",
    );
    let o = InputOptions {
        no_header: true,
        ..Default::default()
    };
    let rows = read(&f, &o);
    let st: Vec<RowStatus> = rows.iter().map(Record::row_status).collect();
    assert_eq!(st, [RowStatus::Ok, RowStatus::RowInvalid, RowStatus::Ok]);
}

/// The sample reader: `dt` from the previous valid row, rejected rows NaN, the first row's
/// interval from the next valid row.
#[test]
fn sample_rows_keep_the_previous_valid_time() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        d.path(),
        "s.csv",
        &format!(
            "{HDR}1.0,0,0,0.1,0,0,9.8\n1.0,0,0,0.1,0,0,9.8\n1.3,0,0\n\
             1.5,0,0,0.1,0,x,9.8\n1.6,0,0,0.1,0,0,9.8\n"
        ),
    );
    let (rows, problems) = SampleRows::read_all(&f, &InputOptions::default(), false).unwrap();
    assert_eq!(rows.len(), 5);
    let st: Vec<RowStatus> = rows.iter().map(|r| r.row).collect();
    use RowStatus::*;
    assert_eq!(st, [Ok, DtInvalid, RowInvalid, Ok, Ok]);
    // Row 0 looks ahead past the two rejected rows to t = 1.5.
    assert!((rows[0].sample.dt_s - 0.5).abs() < 1e-12);
    assert!(rows[1].sample.dt_s.is_nan() && rows[2].sample.dt_s.is_nan());
    assert!(rows[2].sample.gyr_rad_s.x.is_nan());
    assert!(
        (rows[3].sample.dt_s - 0.5).abs() < 1e-12,
        "from the previous valid time 1.0"
    );
    assert!(
        rows[3].sample.acc_m_s2.unwrap().y.is_nan(),
        "the bad acc cell is NaN"
    );
    assert_eq!(rows[3].sample.gyr_rad_s, Vec3::new(0.0, 0.0, 0.1));
    assert!((rows[4].sample.dt_s - 0.1).abs() < 1e-12);
    assert_eq!(problems.rows, 3);
    assert_eq!(rows[2].line, 4);
}

#[test]
fn writer_is_atomic() {
    let d = tempfile::tempdir().unwrap();
    for name in ["o.csv", "o.csv.gz"] {
        let out = d.path().join(name);
        let mut w = CsvWriter::create(&out, &["a", "b"]).unwrap();
        w.write_row(&[1.0, f64::NAN]).unwrap();
        assert!(!out.exists(), "nothing at the target before finish");
        drop(w);
        assert!(!out.exists(), "a dropped writer leaves nothing");
        assert_eq!(
            std::fs::read_dir(d.path()).unwrap().count(),
            0,
            "no temporary left"
        );
        let mut w = CsvWriter::create(&out, &["a", "b"]).unwrap();
        w.write_row(&[1.0, f64::NAN]).unwrap();
        w.finish().unwrap();
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        let r = read(
            &out,
            &InputOptions {
                col_t: Some("a".into()),
                ..Default::default()
            },
        );
        assert_eq!(r[0].t_s, 1.0);
        std::fs::remove_file(&out).unwrap();
    }
    // A file already at the target stays as it was when the new run fails.
    let out = d.path().join("keep.csv");
    std::fs::write(&out, "old\n").unwrap();
    let w = CsvWriter::create(&out, &["a"]).unwrap();
    drop(w);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old\n");
}

#[test]
fn folder_listing_and_trial_names() {
    let d = tempfile::tempdir().unwrap();
    for n in ["b.csv.gz", "a.csv", "c.txt", "d.csv.bak"] {
        std::fs::write(d.path().join(n), "").unwrap();
    }
    std::fs::create_dir(d.path().join("e.csv")).unwrap();
    let names: Vec<String> = log_files(d.path())
        .unwrap()
        .iter()
        .map(|p| trial_name(p))
        .collect();
    assert_eq!(names, ["a", "b"]);
    assert_eq!(trial_name(Path::new("x/02_slow.csv.gz")), "02_slow");
    assert_eq!(trial_name(Path::new("x.gz")), "x.gz");
}

/// `\r`-only (classic Mac OS) and mixed line ends: the same rows as with `\n`, each on its own
/// line number, and a `--strict` error names the line of the bad row.
#[test]
fn cr_only_and_mixed_line_ends_count_lines() {
    let d = tempfile::tempdir().unwrap();
    let lf = "t,gyr_x,gyr_y,gyr_z\n0,1,2,3\n0.5,1,2,3\n\n1.0,x,5,6\n1.5,4,5,6\n";
    let variants = [
        ("lf.csv", lf.to_string()),
        ("cr.csv", lf.replace('\n', "\r")),
        ("crlf.csv", lf.replace('\n', "\r\n")),
    ];
    for (name, text) in &variants {
        let f = write(d.path(), name, text);
        let rows = read(&f, &InputOptions::default());
        let lines: Vec<u64> = rows.iter().map(|r| r.line).collect();
        assert_eq!(lines, [2, 3, 5, 6], "{name}");
        assert_eq!(rows[3].gyr_rad_s, Some(Vec3::new(4.0, 5.0, 6.0)), "{name}");
        let strict = InputOptions {
            strict: true,
            ..Default::default()
        };
        let err = RecordReader::open(&f, &strict)
            .unwrap()
            .find_map(Result::err)
            .expect("strict refuses the bad cell");
        assert!(
            err.to_string().contains(&format!("{name}:5")),
            "{name}: {err}"
        );
    }
}

/// A `\r\n` split across two reads is still one line end.
#[test]
fn crlf_split_across_reads_is_one_line_end() {
    use std::io::Read;
    struct OneByte<'a>(&'a [u8]);
    impl Read for OneByte<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            match self.0.split_first() {
                Some((b, rest)) if !buf.is_empty() => {
                    buf[0] = *b;
                    self.0 = rest;
                    Ok(1)
                }
                _ => Ok(0),
            }
        }
    }
    let mut out = String::new();
    attitude_io::csv::UnixLineEnds::new(OneByte(b"a\r\nb\rc\n\r\r\nd"))
        .read_to_string(&mut out)
        .unwrap();
    assert_eq!(out, "a\nb\nc\n\n\nd");
}

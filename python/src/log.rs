//! `attitude.read_log`: the logs the CLI reads, through the `attitude-io` crate (the CLI's own
//! reader), so a log gives the same numbers here as in `attitude run`.

use attitude::rotation::quat_to_wxyz;
use attitude_io::{AccUnit, Group, GyrUnit, InputOptions, RecordReader, SampleRows, TimeUnit};
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A column option: `"a,b,c"`, or a list/tuple of names or 0-based positions.
fn cols(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    let Some(v) = v else { return Ok(None) };
    if v.is_none() {
        return Ok(None);
    }
    if let Ok(s) = v.downcast::<PyString>() {
        return Ok(Some(s.extract::<String>()?));
    }
    if v.is_instance_of::<PyList>()
        || v.is_instance_of::<PyTuple>()
        || v.is_instance_of::<pyo3::types::PyInt>()
    {
        let items: Vec<String> = if let Ok(i) = v.extract::<usize>() {
            vec![i.to_string()]
        } else {
            v.try_iter()?
                .map(|x| x.and_then(|x| x.str().map(|s| s.to_string())))
                .collect::<PyResult<_>>()?
        };
        return Ok(Some(items.join(",")));
    }
    Err(PyValueError::new_err(format!(
        "{name} must be a string \"a,b,c\" or a list of column names or positions"
    )))
}

/// `InputOptions` from `read_log`'s keyword arguments (the CLI's `--col-*`, `--*-unit`,
/// `--rate-hz`, `--no-header` options with `_` for `-`).
fn input_options(kw: Option<&Bound<'_, PyDict>>) -> PyResult<InputOptions> {
    let mut o = InputOptions::default();
    let Some(kw) = kw else { return Ok(o) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        let v = &v;
        match key.as_str() {
            "col_t" => o.col_t = cols(&key, Some(v))?,
            "col_gyr" => o.col_gyr = cols(&key, Some(v))?,
            "col_acc" => o.col_acc = cols(&key, Some(v))?,
            "col_mag" => o.col_mag = cols(&key, Some(v))?,
            "col_q" => o.col_q = cols(&key, Some(v))?,
            "col_dth" => o.col_dth = cols(&key, Some(v))?,
            "col_movement" => o.col_movement = cols(&key, Some(v))?,
            "gyr_unit" => {
                o.gyr_unit = match v.extract::<String>()?.as_str() {
                    "rad/s" => GyrUnit::RadS,
                    "deg/s" => GyrUnit::DegS,
                    u => {
                        return Err(PyValueError::new_err(format!(
                            "gyr_unit must be \"rad/s\" or \"deg/s\", got {u:?}"
                        )))
                    }
                }
            }
            "acc_unit" => {
                o.acc_unit = match v.extract::<String>()?.as_str() {
                    "m/s2" => AccUnit::MS2,
                    "g" => AccUnit::G,
                    u => {
                        return Err(PyValueError::new_err(format!(
                            "acc_unit must be \"m/s2\" or \"g\", got {u:?}"
                        )))
                    }
                }
            }
            "time_unit" => {
                o.time_unit = match v.extract::<String>()?.as_str() {
                    "s" => TimeUnit::S,
                    "ms" => TimeUnit::Ms,
                    "us" => TimeUnit::Us,
                    u => {
                        return Err(PyValueError::new_err(format!(
                            "time_unit must be \"s\", \"ms\" or \"us\", got {u:?}"
                        )))
                    }
                }
            }
            "rate_hz" => o.rate_hz = v.extract()?,
            "no_header" => o.no_header = v.extract()?,
            "strict" => o.strict = v.extract()?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "read_log: unknown option {other:?} (col_t, col_gyr, col_acc, col_mag, col_q, \
                     col_dth, col_movement, gyr_unit, acc_unit, time_unit, rate_hz, no_header, strict)"
                )))
            }
        }
    }
    Ok(o)
}

/// The columns of a log, row by row (NaN where a row has no value).
#[derive(Default)]
struct Columns {
    t: Vec<f64>,
    dt: Vec<f64>,
    row: Vec<&'static str>,
    gyr: Vec<f64>,
    acc: Vec<f64>,
    mag: Vec<f64>,
    q: Vec<f64>,
    dth: Vec<f64>,
    movement: Vec<bool>,
    has: [bool; 6],
}

fn v3(v: Option<&attitude::Vec3<f64>>) -> [f64; 3] {
    v.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z])
}

/// The log as the CLI's filters see it (`attitude_io::SampleRows`: times, `dt`, sensors, the
/// row verdicts), and the truth / increments / movement columns from a second pass of the
/// record reader when the file has them.
fn read(path: &std::path::Path, o: &InputOptions) -> anyhow::Result<Columns> {
    let mut rec = RecordReader::open(path, o)?;
    let mut c = Columns {
        has: [
            rec.has_gyr(),
            rec.has_acc(),
            rec.has_mag(),
            rec.has_q(),
            rec.has_dth(),
            rec.has_movement(),
        ],
        ..Columns::default()
    };
    if c.has[0] {
        for r in SampleRows::open(path, o, false)? {
            let r = r?;
            c.t.push(r.t_s);
            c.dt.push(r.sample.dt_s);
            c.row.push(r.row.as_str().unwrap_or("ok"));
            c.gyr.extend(v3(Some(&r.sample.gyr_rad_s)));
            c.acc.extend(v3(r.sample.acc_m_s2.as_ref()));
            c.mag.extend(v3(r.sample.mag.as_ref()));
        }
    }
    let [_, _, _, has_q, has_dth, has_mov] = c.has;
    if !c.has[0] || has_q || has_dth || has_mov {
        for g in [Group::Gyr, Group::Acc, Group::Mag] {
            rec.ignore(g);
        }
        let mut k = 0;
        for r in rec {
            let r = r?;
            if !c.has[0] {
                c.t.push(r.t_s);
            }
            c.q.extend(r.q.map_or([f64::NAN; 4], |q| quat_to_wxyz(&q)));
            c.dth.extend(v3(r.dth_rad.as_ref()));
            c.movement.push(r.movement == Some(true));
            k += 1;
        }
        if c.has[0] && k != c.t.len() {
            anyhow::bail!(
                "internal error: {} rows, then {k} on the second pass",
                c.t.len()
            );
        }
    }
    Ok(c)
}

/// read_log(path, **column_options)
/// --
///
/// Reads an IMU log with the CLI's reader (`.csv` or `.csv.gz` in FORMAT.md's columns, or any
/// CSV through the column options; what `attitude run` reads). Returns a dict of NumPy arrays:
///
/// - `t` (N,) s (NaN where a row has no valid time); `dt` (N,) s, the time steps the CLI's
///   `run` gives the filters (`attitude_io::SampleRows`: the time since the previous valid
///   row, the first valid row takes the first interval, NaN for a row the reader rejects);
///   `row` (N,) the reader's verdict per row, "ok", "dt_invalid" (time missing or not
///   increasing) or "row_invalid" (wrong number of cells; its values are NaN). `dt` and `row`
///   come with the gyro columns;
/// - `gyr` (N, 3) rad/s, `acc` (N, 3) m/s², `mag` (N, 3) (file unit, µT in FORMAT.md): None
///   when the log has no such columns; rows with an empty or NaN cell are NaN;
/// - `quat` (N, 4) the ground truth `q_nav_body` w, x, y, z (normalized; NaN rows where
///   missing), if present; `movement` (N,) bool (BROAD's mask), if present; `dth` (N, 3) angle
///   increments, rad, if present.
///
/// column_options (the CLI's input options, `-` as `_`): col_t, col_gyr, col_acc, col_mag,
/// col_q (w,x,y,z order), col_dth, col_movement (names or 0-based positions, "a,b,c" or a
/// list), gyr_unit ("rad/s" | "deg/s"), acc_unit ("m/s2" | "g"), time_unit ("s" | "ms" | "us"),
/// rate_hz (ignore the time column: t = k / rate_hz), no_header (bool), strict (bool: the
/// first bad row is an error, as `--strict`).
/// Errors: FileNotFoundError; ValueError for an unreadable log (the CLI's message, with the
/// line). Without `strict`, bad rows are kept and marked as the CLI keeps them: every row of the
/// file is one row of the arrays.
/// The GIL is released while reading.
#[pyfunction]
#[pyo3(signature = (path, **column_options))]
fn read_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    column_options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let o = input_options(column_options)?;
    if !path.exists() {
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: no such file",
            path.display()
        )));
    }
    let c = py
        .detach(|| read(&path, &o))
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    let d = PyDict::new(py);
    let rows = |v: Vec<f64>, w: usize| crate::arrays::out_rows(py, v, w, false);
    let [has_gyr, has_acc, has_mag, has_q, has_dth, has_mov] = c.has;
    d.set_item("t", Array1::from_vec(c.t).into_pyarray(py))?;
    if has_gyr {
        d.set_item("dt", Array1::from_vec(c.dt).into_pyarray(py))?;
        d.set_item("row", c.row)?;
    }
    d.set_item("gyr", has_gyr.then(|| rows(c.gyr, 3)))?;
    d.set_item("acc", has_acc.then(|| rows(c.acc, 3)))?;
    d.set_item("mag", has_mag.then(|| rows(c.mag, 3)))?;
    if has_q {
        d.set_item("quat", rows(c.q, 4))?;
    }
    if has_mov {
        d.set_item("movement", Array1::from_vec(c.movement).into_pyarray(py))?;
    }
    if has_dth {
        d.set_item("dth", rows(c.dth, 3))?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    Ok(())
}

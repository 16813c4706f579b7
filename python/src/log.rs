//! `attitude.read_log`: the logs the CLI reads, through the `attitude-io` crate (the CLI's own
//! reader), so a log gives the same numbers here as in `attitude run`.

use attitude::rotation::quat_to_wxyz;
use attitude_io::log::{detect, AirspeedRow, FlightLog, GnssRow, LogFormat, LogOptions};
use attitude_io::{
    AccUnit, Group, GyrUnit, InputOptions, MagUnit, RecordReader, SampleRows, TimeUnit,
};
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

/// The keywords of `read_log` (the CLI's input options with `_` for `-`, and its flight-log
/// stream selection); `run_log` takes them too.
pub(crate) const OPTION_NAMES: [&str; 25] = [
    "col_t",
    "col_gyr",
    "col_acc",
    "col_mag",
    "col_q",
    "col_dth",
    "col_movement",
    "col_vel",
    "col_pos",
    "col_vel_sigma",
    "col_airspeed",
    "gyr_unit",
    "acc_unit",
    "mag_unit",
    "time_unit",
    "rate_hz",
    "no_header",
    "strict",
    "instance",
    "imu_topic",
    "mag_topic",
    "gnss_topic",
    "vel_topic",
    "airspeed_topic",
    "gnss_delay_s",
];

/// `InputOptions` from `read_log`'s keyword arguments (the CLI's `--col-*`, `--*-unit`,
/// `--rate-hz`, `--no-header` options with `_` for `-`).
pub(crate) fn input_options(kw: Option<&Bound<'_, PyDict>>) -> PyResult<InputOptions> {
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
            "col_vel" => o.col_vel = cols(&key, Some(v))?,
            "col_pos" => o.col_pos = cols(&key, Some(v))?,
            "col_vel_sigma" => o.col_vel_sigma = cols(&key, Some(v))?,
            "col_airspeed" => o.col_airspeed = cols(&key, Some(v))?,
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
            "mag_unit" => {
                let u = v.extract::<String>()?;
                o.mag_unit = MagUnit::from_name(&u).ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "mag_unit must be \"uT\", \"mT\", \"nT\", \"G\" or \"mG\", got {u:?}"
                    ))
                })?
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
            // Flight-log stream selection (the CLI's --instance, --imu-topic, --mag-topic).
            "instance" | "imu_topic" | "mag_topic" | "gnss_topic" | "vel_topic"
            | "airspeed_topic" | "gnss_delay_s" => {}
            other => {
                return Err(PyValueError::new_err(format!(
                    "read_log: unknown option {other:?} ({})",
                    OPTION_NAMES.join(", ")
                )))
            }
        }
    }
    Ok(o)
}

/// The flight-log options (`instance`, `imu_topic`, `mag_topic`) from `read_log`'s keywords.
pub(crate) fn log_options(kw: Option<&Bound<'_, PyDict>>) -> PyResult<LogOptions> {
    let mut o = LogOptions::default();
    let Some(kw) = kw else { return Ok(o) };
    if let Some(v) = kw.get_item("instance")? {
        o.instance = v.extract()?;
    }
    if let Some(v) = kw.get_item("imu_topic")? {
        o.imu_topic = v.extract()?;
    }
    if let Some(v) = kw.get_item("mag_topic")? {
        o.mag_topic = v.extract()?;
    }
    if let Some(v) = kw.get_item("gnss_topic")? {
        o.gnss_topic = v.extract()?;
    }
    if let Some(v) = kw.get_item("vel_topic")? {
        o.vel_topic = v.extract()?;
    }
    if let Some(v) = kw.get_item("airspeed_topic")? {
        o.airspeed_topic = v.extract()?;
    }
    if let Some(v) = kw.get_item("gnss_delay_s")? {
        o.gnss_delay_s = v.extract()?;
    }
    Ok(o)
}

/// GNSS (3D fixes) and airspeed at their own times into `read_log`'s dict (nothing when the
/// log has none): `gnss_t` the time of validity, `gnss_t_arrival` when an onboard filter had
/// it, `vel_enu`, `pos_lla`, `vel_sigma` (NaN where a sample has no velocity, position or
/// accuracy), `gnss_source`; `airspeed_t`, `airspeed`.
fn aiding_items(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    g: &[GnssRow],
    source: Option<String>,
    airspeed: &[AirspeedRow],
) -> PyResult<()> {
    let rows = |v: Vec<f64>, w: usize| crate::arrays::out_rows(py, v, w, false);
    if !g.is_empty() {
        let nan3 = [f64::NAN; 3];
        let vel: Vec<f64> = g
            .iter()
            .flat_map(|r| r.vel_enu_m_s.map_or(nan3, |v| [v.x, v.y, v.z]))
            .collect();
        let pos: Vec<f64> = g
            .iter()
            .flat_map(|r| r.pos.map_or(nan3, |p| [p.lat_deg, p.lon_deg, p.alt_m]))
            .collect();
        let col = |f: &dyn Fn(&GnssRow) -> f64| {
            Array1::from_vec(g.iter().map(f).collect()).into_pyarray(py)
        };
        d.set_item("gnss_t", col(&|r| r.t_s))?;
        d.set_item("gnss_t_arrival", col(&|r| r.t_arrival_s))?;
        d.set_item("vel_enu", rows(vel, 3))?;
        d.set_item("pos_lla", rows(pos, 3))?;
        d.set_item("vel_sigma", col(&|r| r.vel_sigma_m_s.unwrap_or(f64::NAN)))?;
        d.set_item("gnss_source", source)?;
    }
    if !airspeed.is_empty() {
        let at: Vec<f64> = airspeed.iter().map(|r| r.t_s).collect();
        let av: Vec<f64> = airspeed.iter().map(|r| r.airspeed_m_s).collect();
        d.set_item("airspeed_t", Array1::from_vec(at).into_pyarray(py))?;
        d.set_item("airspeed", Array1::from_vec(av).into_pyarray(py))?;
    }
    Ok(())
}

/// A flight log (PX4 ULog, ArduPilot DataFlash, ROS 2 bag) as `read_log`'s dict: the IMU rows
/// as the arrays of a CSV log, the magnetometer both at its own time stamps (`mag_t`,
/// `mag_samples`) and as `mag` on the IMU rows (each sample on the first IMU row at or after
/// it, NaN elsewhere: neither repeated nor interpolated), the reference attitude at its own
/// time stamps, and what the reader found (declination, onboard resets, notes).
fn flight_log_dict<'py>(py: Python<'py>, log: FlightLog) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = |v: Vec<f64>, w: usize| crate::arrays::out_rows(py, v, w, false);
    let n = log.imu.len();
    let t: Vec<f64> = log.imu.iter().map(|r| r.t_s).collect();
    let mut dt = Vec::with_capacity(n);
    for k in 0..n {
        // As the CLI: the first row takes the first interval.
        let j = if k == 0 { 1.min(n - 1) } else { k };
        dt.push(if j == 0 { f64::NAN } else { t[j] - t[j - 1] });
    }
    let gyr: Vec<f64> = log
        .imu
        .iter()
        .flat_map(|r| v3(Some(&r.gyr_rad_s)))
        .collect();
    let acc: Vec<f64> = log.imu.iter().flat_map(|r| v3(Some(&r.acc_m_s2))).collect();
    let mut mag = vec![f64::NAN; 3 * n];
    let mut k = 0;
    for m in &log.mag {
        while k < n && t[k] < m.t_s {
            k += 1;
        }
        if k < n && mag[3 * k].is_nan() {
            mag[3 * k..3 * k + 3].copy_from_slice(&v3(Some(&m.mag_ut)));
        }
    }
    d.set_item("format", format!("{:?}", log.format).to_lowercase())?;
    d.set_item("t", Array1::from_vec(t).into_pyarray(py))?;
    d.set_item("dt", Array1::from_vec(dt).into_pyarray(py))?;
    d.set_item("row", vec!["ok"; n])?;
    d.set_item("gyr", rows(gyr, 3))?;
    d.set_item("acc", rows(acc, 3))?;
    let has_mag = !log.mag.is_empty();
    d.set_item("mag", has_mag.then(|| rows(mag, 3)))?;
    if has_mag {
        let mt: Vec<f64> = log.mag.iter().map(|m| m.t_s).collect();
        let mv: Vec<f64> = log.mag.iter().flat_map(|m| v3(Some(&m.mag_ut))).collect();
        d.set_item("mag_t", Array1::from_vec(mt).into_pyarray(py))?;
        d.set_item("mag_samples", rows(mv, 3))?;
    }
    if let Some(r) = &log.reference {
        let qt: Vec<f64> = r.rows.iter().map(|x| x.t_s).collect();
        let qv: Vec<f64> = r
            .rows
            .iter()
            .flat_map(|x| quat_to_wxyz(&x.q_nav_body))
            .collect();
        d.set_item("quat_t", Array1::from_vec(qt).into_pyarray(py))?;
        d.set_item("quat_ref", rows(qv, 4))?;
        d.set_item("reference", format!("{:?}", r.kind).to_lowercase())?;
        d.set_item("reference_source", &r.source)?;
    }
    aiding_items(py, &d, &log.gnss, log.gnss_source.clone(), &log.airspeed)?;
    d.set_item("declination_rad", log.declination.as_ref().map(|x| x.0))?;
    let resets: Vec<(f64, String, f64)> = log
        .resets
        .iter()
        .map(|e| (e.t_s, e.source.clone(), e.angle_rad))
        .collect();
    d.set_item("resets", resets)?;
    d.set_item("notes", log.notes.clone())?;
    Ok(d)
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
    gnss: Vec<GnssRow>,
    airspeed: Vec<AirspeedRow>,
}

fn v3(v: Option<&attitude::Vec3<f64>>) -> [f64; 3] {
    v.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z])
}

/// The log as the CLI's filters see it (`attitude_io::SampleRows`: times, `dt`, sensors, the
/// row verdicts), and the truth / increments / movement columns from a second pass of the
/// record reader when the file has them.
fn read(path: &std::path::Path, o: &InputOptions, gnss_delay_s: f64) -> anyhow::Result<Columns> {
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
        for r in SampleRows::open(path, o, false)?.with_gnss_delay(gnss_delay_s) {
            let r = r?;
            c.gnss.extend(r.gnss);
            c.airspeed.extend(r.airspeed);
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
/// Reads an IMU log with the CLI's reader: `.csv` or `.csv.gz` in FORMAT.md's columns, or any
/// CSV through the column options, and the flight logs `attitude run` reads (PX4 `.ulg`,
/// ArduPilot DataFlash `.bin`, ROS 2 bags: a folder with `metadata.yaml` or a `.mcap` file),
/// told apart by content. Returns a dict of NumPy arrays:
///
/// - `t` (N,) s (NaN where a row has no valid time); `dt` (N,) s, the time steps the CLI's
///   `run` gives the filters (`attitude_io::SampleRows`: the time since the previous valid
///   row, the first valid row takes the first interval, NaN for a row the reader rejects);
///   `row` (N,) the reader's verdict per row, "ok", "dt_invalid" (time missing or not
///   increasing) or "row_invalid" (wrong number of cells; its values are NaN). `dt` and `row`
///   come with the gyro columns;
/// - `gyr` (N, 3) rad/s, `acc` (N, 3) m/s², `mag` (N, 3) µT (after `mag_unit`): None
///   when the log has no such columns; rows with an empty or NaN cell are NaN;
/// - `quat` (N, 4) the ground truth `q_nav_body` w, x, y, z (normalized; NaN rows where
///   missing), if present; `movement` (N,) bool (BROAD's mask), if present; `dth` (N, 3) angle
///   increments, rad, if present.
///
/// column_options (the CLI's input options, `-` as `_`): col_t, col_gyr, col_acc, col_mag,
/// col_q (w,x,y,z order), col_dth, col_movement (names or 0-based positions, "a,b,c" or a
/// list), gyr_unit ("rad/s" | "deg/s"), acc_unit ("m/s2" | "g"), mag_unit ("uT" | "mT" |
/// "nT" | "G" | "mG"), time_unit ("s" | "ms" | "us"),
/// rate_hz (ignore the time column: t = k / rate_hz), no_header (bool), strict (bool: the
/// first bad row is an error, as `--strict`).
///
/// Flight logs (frames and units converted as the CLI does: body FLU, ENU, µT): `t`, `dt`,
/// `row`, `gyr`, `acc` per IMU sample; `mag` (N, 3) each magnetometer sample on the first IMU
/// row at or after its time stamp (NaN elsewhere), and `mag_t` (M,), `mag_samples` (M, 3) at
/// the magnetometer's own time stamps; the reference attitude (`reference`: "groundtruth" or
/// "onboard") as `quat_t` (K,), `quat_ref` (K, 4) w, x, y, z at its own time stamps;
/// `declination_rad` (None if not logged), `resets` [(t_s, source, angle_rad)] of the onboard
/// estimator, `notes`, `format`; with GNSS (3D fixes only) `gnss_t` (G,) the time of validity,
/// `gnss_t_arrival` (G,), `vel_enu` (G, 3) m/s, `pos_lla` (G, 3) degrees, degrees, m (WGS-84),
/// `vel_sigma` (G,) m/s (NaN where not given), `gnss_source`; with airspeed `airspeed_t` (A,),
/// `airspeed` (A,) m/s. Options: instance, imu_topic, mag_topic, gnss_topic, vel_topic,
/// airspeed_topic, gnss_delay_s (as the CLI's `--instance`, `--imu-topic`, ...).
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
    if !matches!(detect(&path), Ok(LogFormat::Csv)) {
        let lo = log_options(column_options)?;
        let log = py
            .detach(|| FlightLog::open(&path, &lo))
            .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
        return flight_log_dict(py, log);
    }
    let delay = log_options(column_options)?.gnss_delay_s.unwrap_or(0.0);
    if !(delay.is_finite() && (0.0..10.0).contains(&delay)) {
        return Err(PyValueError::new_err(format!(
            "gnss_delay_s must be a latency of 0 to 10 s, got {delay}"
        )));
    }
    let c = py
        .detach(|| read(&path, &o, delay))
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
    let source = (!c.gnss.is_empty()).then(|| "csv".to_string());
    aiding_items(py, &d, &c.gnss, source, &c.airspeed)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    Ok(())
}

//! `attitude.run_log`: `attitude run LOG` in one call, through the CLI's own pipeline
//! (`attitude_io::pipeline`), so the columns equal the CLI's output file bit for bit.

use crate::filters::params_from;
use attitude::rotation::frames::NavFrame;
use attitude_io::calib::Calibration;
use attitude_io::pipeline::{
    self, EstimateRow, FilterName, FilterSpec, Input, InputEdge, OfflineSpec, RowOutcome,
    RunReport, RunSpec, RUN_HEADER,
};
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// run_log(path, filter="robust", *, offline=False, nav="enu", calibration=None, vel_sigma_m_s=None, instance=None, imu_topic=None, mag_topic=None, imu_rotation=None, mag_rotation=None, aiding=True, **options)
/// --
///
/// `attitude run LOG` in one call, the CLI's own pipeline (`attitude_io::pipeline`), so every
/// column equals the CLI's output file bit for bit. LOG: a CSV log (FORMAT.md, or any CSV
/// through the column options) or a flight log (PX4 ULog, ArduPilot DataFlash, ROS 2 bag),
/// told apart by content. On a flight log the robust filter takes the magnetometer as separate
/// updates at its own time stamps (`update_mag(m, dt_mag)`), Mahony and Madgwick take each
/// magnetometer sample with the next IMU row.
///
/// filter: "robust" (= "default"), "mahony" or "madgwick" (`--filter`). offline: the
/// whole-log smoother (`--offline`, robust only; the magnetometer latency measured from the log
/// unless `mag_delay_s` is given); vel_sigma_m_s: its velocity bound in motion, m/s
/// (`--offline-vel-sigma-m-s`; `SmootherParams::vel_sigma_m_s`, docs/offline.md "The velocity
/// bound"). nav: "enu" or "ned" (`--nav`). calibration: a calibration file from `attitude
/// calibrate`, applied to every sample first (`--calibration`). instance, imu_topic,
/// mag_topic: the flight-log stream selection (`--instance`, `--imu-topic`, `--mag-topic`).
/// imu_rotation, mag_rotation: the sensors' mounting in the body (`--imu-rotation`,
/// `--mag-rotation`: "+Y-X+Z" or "roll,pitch,yaw" in degrees; docs/mounting.md), applied after
/// the calibration. aiding: online, the log's GNSS velocity and airspeed aid the filter (the
/// default; `False` is `--no-aiding`; docs/vehicles.md, "GNSS and airspeed aiding").
/// options: `read_log`'s column options (col_t, col_gyr, …, gyr_unit, acc_unit, mag_unit,
/// time_unit, rate_hz, no_header, strict: the CLI's input options) and the keywords of
/// `attitude.Robust` / `Mahony` / `Madgwick` (the CLI's tuning: `use_mag=False` is `--no-mag`,
/// `tau_mag_s=...` `--tau-mag-s`, `mag_delay_s=...` `--mag-delay-s`); defaults equal the
/// CLI's.
///
/// Returns a dict with one (N,) array per column of the CLI's output, N = the input rows (the
/// IMU samples of a flight log): `t`, `q_w`, `q_x`, `q_y`, `q_z`, `roll_deg`, `pitch_deg`,
/// `yaw_deg`, `sigma_tilt_deg`, `sigma_heading_deg` (float64, NaN σ for Mahony and Madgwick)
/// and `status` (uint16 bits; `attitude.Status.text` gives the CLI's text, a row the reader
/// rejected has `dt_invalid`), plus `row` (N,) the reader's verdict ("ok", "dt_invalid",
/// "row_invalid": the CLI writes the last two as the status text), `quat` (N, 4) w, x, y, z,
/// `aid_status` (uint16 per row: the aiding stage's flags, `attitude::filter::aiding::AidStatus`,
/// 0 without GNSS and airspeed; the CLI appends their names to the status text), `aiding` (the
/// CLI's summary line of the GNSS and airspeed samples and what became of them, or None),
/// `mag_status` (uint16, one per separate magnetometer sample online; empty offline and for a
/// CSV), `mag_delay_s` (offline: the latency measured, or None) and `notes` (what the reader
/// reported: a flight log's skipped samples, a CSV's row problems).
/// Errors: FileNotFoundError; ValueError for an unreadable log or a parameter out of range.
/// The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (path, filter = "robust", *, offline = false, nav = "enu", calibration = None, vel_sigma_m_s = None, instance = None, imu_topic = None, mag_topic = None, imu_rotation = None, mag_rotation = None, aiding = true, **options))]
#[allow(clippy::too_many_arguments)]
fn run_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    filter: &str,
    offline: bool,
    nav: &str,
    calibration: Option<PathBuf>,
    vel_sigma_m_s: Option<f64>,
    instance: Option<u32>,
    imu_topic: Option<String>,
    mag_topic: Option<String>,
    imu_rotation: Option<String>,
    mag_rotation: Option<String>,
    aiding: bool,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if !path.exists() {
        return Err(PyFileNotFoundError::new_err(format!(
            "{}: no such file",
            path.display()
        )));
    }
    let nav = match nav {
        "enu" => NavFrame::Enu,
        "ned" => NavFrame::Ned,
        other => {
            return Err(PyValueError::new_err(format!(
                "run_log: nav must be \"enu\" or \"ned\", not {other:?}"
            )))
        }
    };
    // The reader's keywords apart from the filter's.
    let (read_kw, params) = (PyDict::new(py), PyDict::new(py));
    if let Some(kw) = options {
        for (k, v) in kw.iter() {
            let name: String = k.extract()?;
            let to = if crate::log::OPTION_NAMES.contains(&name.as_str()) {
                &read_kw
            } else {
                &params
            };
            to.set_item(k, v)?;
        }
    }
    let csv = crate::log::input_options(Some(&read_kw))?;
    let logs = attitude_io::log::LogOptions {
        instance,
        imu_topic,
        mag_topic,
        ..attitude_io::log::LogOptions::default()
    };
    let mut spec = run_spec(py, filter, offline, vel_sigma_m_s, &params)?;
    if !aiding {
        spec.aiding = None;
    }
    let edge = InputEdge {
        calibration: match &calibration {
            Some(p) => {
                Some(Calibration::load(p).map_err(|e| PyValueError::new_err(format!("{e:#}")))?)
            }
            None => None,
        },
        mountings: attitude_io::pipeline::Mountings::parse(
            imu_rotation.as_deref(),
            mag_rotation.as_deref(),
            ["imu_rotation", "mag_rotation"],
        )
        .map_err(|e| PyValueError::new_err(format!("run_log: {e:#}")))?,
    };
    let run = || -> anyhow::Result<(Vec<EstimateRow>, RunReport, Vec<String>)> {
        let mut input = Input::open(&path, &csv, &logs)?;
        let (rows, report) = pipeline::estimate(&mut input, &edge, &spec)?;
        let notes = match input.flight_log() {
            Some(log) => log.notes.clone(),
            None if report.rows.problems.is_empty() => vec![],
            None => vec![report.rows.problems.describe()],
        };
        Ok((rows, report, notes))
    };
    let (rows, report, notes) = py
        .detach(run)
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    let n = rows.len();
    // The CLI's column names, but the status (an integer array of its own below).
    let columns = &RUN_HEADER[..RUN_HEADER.len() - 1];
    let mut cols: Vec<Vec<f64>> = (0..columns.len()).map(|_| Vec::with_capacity(n)).collect();
    let mut status = Vec::with_capacity(n);
    let mut aid_status = Vec::with_capacity(n);
    let mut verdict = Vec::with_capacity(n);
    let mut quat = Vec::with_capacity(4 * n);
    for r in &rows {
        let values = r.values(nav);
        for (c, v) in cols.iter_mut().zip(values) {
            c.push(v);
        }
        quat.extend_from_slice(&values[1..5]);
        status.push(r.outcome.status().0);
        aid_status.push(r.aid.0);
        verdict.push(match r.outcome {
            RowOutcome::Filter(_) => "ok",
            RowOutcome::Rejected(row) => row.as_str().unwrap_or("ok"),
        });
    }
    let d = PyDict::new(py);
    for (name, c) in columns.iter().zip(cols) {
        d.set_item(*name, Array1::from_vec(c).into_pyarray(py))?;
    }
    d.set_item("status", Array1::from_vec(status).into_pyarray(py))?;
    d.set_item("aid_status", Array1::from_vec(aid_status).into_pyarray(py))?;
    d.set_item("aiding", report.aiding.describe())?;
    d.set_item("row", verdict)?;
    d.set_item("quat", crate::arrays::out_rows(py, quat, 4, false))?;
    let mag_status: Vec<u16> = report.mag_status.iter().map(|s| s.0).collect();
    d.set_item("mag_status", Array1::from_vec(mag_status).into_pyarray(py))?;
    d.set_item("mag_delay_s", report.mag_delay_s)?;
    d.set_item("notes", notes)?;
    Ok(d)
}

/// What `run_log` runs: the named filter with its keywords, and offline the smoother's
/// settings (the CLI's `run_spec`, keyword for flag).
fn run_spec(
    py: Python<'_>,
    filter: &str,
    offline: bool,
    vel_sigma_m_s: Option<f64>,
    params: &Bound<'_, PyDict>,
) -> PyResult<RunSpec> {
    let Some(name) = FilterName::from_name(filter) else {
        return Err(PyValueError::new_err(format!(
            "run_log: filter must be \"robust\", \"default\", \"mahony\" or \"madgwick\", not {filter:?}"
        )));
    };
    // The keywords of the filter's Python class (its parameter struct's serde names).
    let (spec, class) = match name.resolve() {
        FilterName::Mahony => (
            FilterSpec::Mahony(params_from(py, "Mahony", Some(params))?),
            "Mahony",
        ),
        FilterName::Madgwick => (
            FilterSpec::Madgwick(params_from(py, "Madgwick", Some(params))?),
            "Madgwick",
        ),
        _ => (
            FilterSpec::Robust(params_from(py, "Robust", Some(params))?),
            "Robust",
        ),
    };
    spec.validate()
        .map_err(|e| PyValueError::new_err(format!("{class}: {e}")))?;
    if !offline {
        if vel_sigma_m_s.is_some() {
            return Err(PyValueError::new_err(
                "run_log: vel_sigma_m_s is the offline smoother's: give offline=True",
            ));
        }
        return Ok(RunSpec::online(spec));
    }
    let offline = OfflineSpec {
        smoother: crate::offline::smoother_params("run_log", vel_sigma_m_s, Some(params))?,
        measure_mag_delay: !params.contains("mag_delay_s")?,
    };
    RunSpec::offline(spec, offline)
        .map_err(|e| PyValueError::new_err(format!("run_log: offline=True is {e}")))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_log, m)?)?;
    Ok(())
}

//! `attitude.robust_offline` and `attitude.estimate_mag_delay_s`: the CLI's `run --offline`.

use crate::arrays::{imu_samples, quats_out, Dt, In};
use crate::filters::params_from;
use attitude::filter::robust::offline::log_mag_delay_s;
use attitude::filter::robust::RobustParams;
use attitude::filter::smoother::SmootherParams;
use attitude_io::pipeline::{
    self, EstimateRow, Event, FilterSpec, ImuEvent, Input, InputEdge, OfflineSpec, RejectedRow,
    RunSpec,
};
use attitude_io::RowStatus;
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// robust_offline(gyr, acc, mag=None, *, dt, return_sigma=False, vel_sigma_m_s=None, **params)
/// --
///
/// The offline estimator over a whole log, as `attitude run --offline`: the error-state
/// whole-log smoother of docs/offline.md (`attitude::filter::smoother`) with its
/// default parameters, the robust filter's `params` for its online pass. Returns
/// `(quat, status)`, `quat` (N, 4) `q_nav_body` w, x, y, z (ENU), `status` (N,) uint16 (the
/// online pass's flags). With `return_sigma=True`: `(quat, status, sigma_tilt_deg,
/// sigma_heading_deg)`, the smoother's 1σ of inclination and heading per sample, degrees, (N,)
/// each, as the sigma columns of `attitude run --offline`. `vel_sigma_m_s`: the smoother's
/// velocity bound in motion, m/s, as `run --offline --offline-vel-sigma-m-s` (default 0.5, for
/// handheld motion; a vehicle needs about its own speed, docs/offline.md "The velocity bound").
///
/// gyr (N, 3) rad/s, acc (N, 3) m/s² or None, mag (N, 3) or None (NaN rows: no sample), dt in
/// s, a float or (N,). params: the keywords of `attitude.Robust`, and `params_file=PATH` (a
/// parameter file, as `attitude run --offline --params`: its [robust] section under the
/// keywords, its [offline] section for the smoother under `vel_sigma_m_s`). Unless
/// `mag_delay_s` is given,
/// the magnetometer latency is estimated from the log exactly as the CLI does
/// (`attitude::filter::smoother::smooth_log`; `estimate_mag_delay_s` returns it). The CLI's own
/// offline runner (`attitude_io::pipeline::Runner`) does the work. Rows
/// with a NaN `dt` (rows `read_log` marks invalid) are left out of the smoothing and hold the
/// previous row's attitude (and σ; NaN before the first valid row) with status `dt_invalid`,
/// as the CLI does.
/// The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (gyr, acc, mag = None, *, dt, return_sigma = false, vel_sigma_m_s = None, **params))]
// One argument per Python keyword: the signature is the Python API.
#[allow(clippy::too_many_arguments)]
fn robust_offline<'py>(
    py: Python<'py>,
    gyr: In<'py, f64>,
    acc: Option<In<'py, f64>>,
    mag: Option<In<'py, f64>>,
    dt: Dt<'py, f64>,
    return_sigma: bool,
    vel_sigma_m_s: Option<f64>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let smoother = smoother_params("robust_offline", vel_sigma_m_s, params)?;
    let given_delay = match params {
        Some(p) => p.contains("mag_delay_s")?,
        None => false,
    };
    let p: RobustParams<f64> = params_from(py, "robust_offline", params)?;
    let spec = RunSpec::offline(
        FilterSpec::Robust(p),
        OfflineSpec {
            smoother,
            measure_mag_delay: !given_delay,
        },
    )
    .map_err(|e| PyValueError::new_err(format!("robust_offline: {e}")))?;
    spec.validate()
        .map_err(|e| PyValueError::new_err(format!("robust_offline: {e}")))?;
    let samples = imu_samples(&gyr, acc.as_ref(), mag.as_ref(), &dt)?;
    // The rows as the pipeline's events, through the CLI's offline runner: a NaN `dt` is a row
    // the reader rejected, which the smoother does not see and which holds the attitude of the
    // row before it (identity before the first) with the status `dt_invalid`. The rows' times
    // are not needed here. `mag=None` is a log without magnetometer (the filter's `use_mag`
    // stays as given).
    let events: Vec<Event> = samples
        .iter()
        .map(|s| {
            if s.dt_s.is_nan() {
                Event::Rejected(RejectedRow {
                    t_s: f64::NAN,
                    row: RowStatus::DtInvalid,
                })
            } else {
                Event::Imu(ImuEvent {
                    t_s: f64::NAN,
                    sample: *s,
                })
            }
        })
        .collect();
    let run = || -> anyhow::Result<Vec<EstimateRow>> {
        let mut input = Input::from_events(events);
        Ok(pipeline::estimate(&mut input, &InputEdge::default(), &spec)?.0)
    };
    let rows = py
        .detach(run)
        .map_err(|e| PyValueError::new_err(format!("robust_offline: {e:#}")))?;
    let quat: Vec<_> = rows.iter().map(|r| r.q_nav_body).collect();
    let status: Vec<u16> = rows.iter().map(|r| r.outcome.status().0).collect();
    // As `attitude run --offline` writes them (`f64::to_degrees`).
    let (sigma_tilt_deg, sigma_heading_deg): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .map(|r| {
            let (t, h) = r.sigma_rad.unwrap_or((f64::NAN, f64::NAN));
            (t.to_degrees(), h.to_degrees())
        })
        .unzip();
    let mut out = vec![
        quats_out(py, &quat, false),
        Array1::from_vec(status).into_pyarray(py).into_any(),
    ];
    if return_sigma {
        out.push(Array1::from_vec(sigma_tilt_deg).into_pyarray(py).into_any());
        out.push(
            Array1::from_vec(sigma_heading_deg)
                .into_pyarray(py)
                .into_any(),
        );
    }
    PyTuple::new(py, out)
}

/// The smoother's parameters of the offline routes: the `params_file` keyword's `[offline]`
/// section (as `run --params`), then the velocity bound `vel_sigma_m_s`
/// (`--offline-vel-sigma-m-s`), validated; the error names `caller`'s keyword.
pub(crate) fn smoother_params(
    caller: &str,
    vel_sigma_m_s: Option<f64>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<SmootherParams> {
    let mut sp: SmootherParams = match crate::filters::params_file(kwargs)? {
        Some(f) => f
            .get()
            .map_err(|e| PyValueError::new_err(format!("{e:#}")))?,
        None => SmootherParams::default(),
    };
    if let Some(v) = vel_sigma_m_s {
        // Checked here, so that the error names the keyword given (it sets two fields).
        if !(v.is_finite() && v > 0.0) {
            return Err(PyValueError::new_err(format!(
                "{caller}: vel_sigma_m_s must be finite and > 0, got {v}"
            )));
        }
        // A bound given is the bound: no search from the log.
        sp.vel_sigma_m_s = v;
        sp.vel_sigma_max_m_s = v;
    }
    sp.validate().map_err(|e| {
        PyValueError::new_err(format!(
            "{caller}: {} must be {}, got {}",
            e.name, e.requirement, e.value
        ))
    })?;
    Ok(sp)
}

/// estimate_mag_delay_s(gyr, mag, *, dt)
/// --
///
/// The magnetometer latency behind the gyro, s, estimated from the log alone (no truth) as
/// `robust_offline` and `attitude run --offline` do; None when the log shows no clear minimum
/// (too short, no rotation) or has no magnetometer. gyr (N, 3) rad/s, mag (N, 3), dt s.
#[pyfunction]
#[pyo3(signature = (gyr, mag, *, dt))]
fn estimate_mag_delay_s<'py>(
    py: Python<'py>,
    gyr: In<'py, f64>,
    mag: Option<In<'py, f64>>,
    dt: Dt<'py, f64>,
) -> PyResult<Option<f64>> {
    let samples = imu_samples(&gyr, None, mag.as_ref(), &dt)?;
    Ok(py.detach(|| log_mag_delay_s(&samples)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(robust_offline, m)?)?;
    m.add_function(wrap_pyfunction!(estimate_mag_delay_s, m)?)?;
    Ok(())
}

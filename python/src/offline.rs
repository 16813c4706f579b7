//! `attitude.robust_offline` and `attitude.estimate_mag_delay_s`: the CLI's `run --offline`.

use crate::arrays::{imu_samples, quats_out, Dt, In};
use crate::filters::params_from;
use attitude::filter::robust::offline::log_mag_delay_s;
use attitude::filter::robust::RobustParams;
use attitude::filter::smoother::{smooth_log, SmootherParams};
use attitude::filter::Status;
use attitude::Quat;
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
/// (`attitude::filter::smoother::smooth_log`; `estimate_mag_delay_s` returns it). Rows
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
    // The smoother's parameters: the `params_file`'s [offline] section (as `run --params`),
    // then `vel_sigma_m_s`.
    let mut sp: SmootherParams = match crate::filters::params_file(params)? {
        Some(f) => f
            .get()
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("{e:#}")))?,
        None => SmootherParams::default(),
    };
    if let Some(v) = vel_sigma_m_s {
        sp.vel_sigma_m_s = v;
    }
    sp.validate().map_err(|e| {
        PyValueError::new_err(format!(
            "robust_offline: {} must be {}, got {}",
            e.name, e.requirement, e.value
        ))
    })?;
    let given_delay = match params {
        Some(p) => p.contains("mag_delay_s")?,
        None => false,
    };
    let p: RobustParams<f64> = params_from(py, "robust_offline", params)?;
    let samples = imu_samples(&gyr, acc.as_ref(), mag.as_ref(), &dt)?;
    // As `run --offline`: the smoother sees the rows with a time (a NaN `dt` is a row the
    // reader rejected); such a row holds the attitude of the row before it (identity before
    // the first) and has the status `dt_invalid`.
    let kept: Vec<_> = samples
        .iter()
        .filter(|s| !s.dt_s.is_nan())
        .copied()
        .collect();
    let est = py.detach(|| smooth_log(&sp, p, &kept, !given_delay));
    let est = est
        .map_err(|e| PyValueError::new_err(format!("robust_offline: {e}")))?
        .estimate;
    let sigma = est.sigma_tilt_rad.iter().zip(&est.sigma_heading_rad);
    let mut smoothed = est.attitude.iter().zip(&est.status).zip(sigma);
    let mut q = Quat::identity();
    let (mut tilt_deg, mut heading_deg) = (f64::NAN, f64::NAN);
    let mut quat = Vec::with_capacity(samples.len());
    let mut status = Vec::with_capacity(samples.len());
    let mut sigma_tilt_deg = Vec::with_capacity(samples.len());
    let mut sigma_heading_deg = Vec::with_capacity(samples.len());
    for s in &samples {
        let st = if s.dt_s.is_nan() {
            Status::DT_INVALID
        } else {
            match smoothed.next() {
                Some(((q_k, st), (t_k, h_k))) => {
                    q = *q_k;
                    // As `attitude run --offline` writes them (`f64::to_degrees`).
                    (tilt_deg, heading_deg) = (t_k.to_degrees(), h_k.to_degrees());
                    *st
                }
                None => return Err(PyValueError::new_err("internal error: estimate too short")),
            }
        };
        quat.push(q);
        status.push(st.0);
        sigma_tilt_deg.push(tilt_deg);
        sigma_heading_deg.push(heading_deg);
    }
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

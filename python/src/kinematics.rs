//! `attitude.integrate`: gyro-only attitude propagation with any attitude-update method, as
//! `attitude integrate`.

use crate::arrays::{quats_out, valid_quat_rows, vec3_rows, Dt, In};
use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method, UpdateError};
use attitude::{Quat, Vec3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

fn method_of(name: &str, samples: u8) -> PyResult<Method> {
    let mut m: Method = name
        .parse()
        .map_err(|e| PyValueError::new_err(format!("method {name:?}: {e}")))?;
    match &mut m {
        Method::RotVec { samples: n, .. } if name == "rotvec" => {
            if !(1..=4).contains(&samples) {
                return Err(PyValueError::new_err(format!(
                    "samples must be 1..=4 for rotvec, got {samples}"
                )));
            }
            *n = samples;
        }
        Method::RotVec { samples: n, .. } => {
            if samples != 1 && samples != *n {
                return Err(PyValueError::new_err(format!(
                    "method {name:?} has {n} samples per update but samples={samples}"
                )));
            }
        }
        _ => {
            if samples != 1 {
                return Err(PyValueError::new_err(format!(
                    "samples applies to the rotvec method only (method {name:?})"
                )));
            }
        }
    }
    Ok(m)
}

fn finite(v: &Vec3<f64>) -> Option<Vec3<f64>> {
    v.iter().all(|x| x.is_finite()).then_some(*v)
}

/// integrate(method, gyr=None, dth=None, *, dt, q0=None, samples=1)
/// --
///
/// Gyro-only attitude propagation (no correction), as `attitude integrate`. Returns the
/// attitudes `q_nav_body` (M, 4) w, x, y, z: row 0 is `q0`, row j the attitude at input row
/// j·P after j updates of P intervals each (P = 1; 2 for rk4; `samples` for rotvec); rows at the
/// end that do not fill an update are not integrated (M = 1 + (N − 1) // P).
///
/// method: rk1, rk1-normalized, rk2, rk4, exp, euler-angles, dcm, rotvec (with `samples` 1..4
/// intervals per update), or rotvec:N, rotvec:N:optimal, rotvec:N:poly. gyr: (N, 3) body rate,
/// rad/s, at the row times. dth: (N, 3) angle increments, rad, row k over (t[k−1], t[k]] (row 0
/// unused), for the increment methods exp and rotvec (used instead of the rates when given).
/// dt: s, a float or (N,) with dt[k] = t[k] − t[k−1] (dt[0] unused). q0: the initial attitude
/// (4,) w, x, y, z (default identity). A NaN gyro row holds the attitude over its update.
/// ValueError: unknown method, bad shapes, or an Euler-angle singularity (pitch ±90°).
#[pyfunction]
#[pyo3(signature = (method, gyr = None, dth = None, *, dt, q0 = None, samples = 1))]
#[allow(clippy::too_many_arguments)]
fn integrate<'py>(
    py: Python<'py>,
    method: &str,
    gyr: Option<In<'py, f64>>,
    dth: Option<In<'py, f64>>,
    dt: Dt<'py, f64>,
    q0: Option<In<'py, f64>>,
    samples: u8,
) -> PyResult<Bound<'py, PyAny>> {
    let m = method_of(method, samples)?;
    let increment = matches!(m, Method::Exp | Method::RotVec { .. });
    if dth.is_some() && !increment {
        return Err(PyValueError::new_err(format!(
            "dth is used by the increment methods exp and rotvec only, not {method:?}"
        )));
    }
    let gyr = gyr.map(|g| vec3_rows("gyr", &g)).transpose()?;
    let dth = dth.map(|d| vec3_rows("dth", &d)).transpose()?;
    let n = match (&gyr, &dth) {
        (Some(g), Some(d)) if g.len() != d.len() => {
            return Err(PyValueError::new_err(format!(
                "gyr has {} rows but dth has {}",
                g.len(),
                d.len()
            )))
        }
        (Some(g), _) => g.len(),
        (None, Some(d)) => d.len(),
        (None, None) => {
            return Err(PyValueError::new_err(format!(
                "give gyr (rad/s){}",
                if increment { " or dth (rad)" } else { "" }
            )))
        }
    };
    let dt = dt.per_sample(n)?;
    let q0 = match q0 {
        None => Quat::identity(),
        Some(q) => {
            let (q, single) = valid_quat_rows("q0", &q)?;
            match (single, q.first()) {
                (true, Some(q)) => *q,
                _ => return Err(PyValueError::new_err("q0 must have shape (4,)")),
            }
        }
    };
    let mut integ = Integrator::<f64>::new(m, q0)
        .map_err(|e| PyValueError::new_err(format!("method {method:?}: {e}")))?;
    let out = py.detach(move || -> Result<Vec<Quat<f64>>, (usize, UpdateError)> {
        let per = integ.intervals_per_update();
        let mut out = Vec::with_capacity(1 + n.saturating_sub(1) / per);
        out.push(integ.attitude());
        let mut buf: Vec<GyroInterval<f64>> = Vec::with_capacity(per);
        let mut held = false;
        let rate = |k: usize| gyr.as_ref().and_then(|g| finite(&g[k]));
        for k in 1..n {
            let inc = dth.as_ref().and_then(|d| finite(&d[k]));
            let iv = match (rate(k - 1), rate(k), inc) {
                (Some(w0), Some(w1), Some(d)) => Some(GyroInterval {
                    dtheta_rad: Some(d),
                    ..GyroInterval::from_rates(dt[k], w0, w1)
                }),
                (_, _, Some(d)) => Some(GyroInterval::from_increment(dt[k], d)),
                (Some(w0), Some(w1), None) if dth.is_none() => {
                    Some(GyroInterval::from_rates(dt[k], w0, w1))
                }
                _ => None,
            };
            match iv {
                Some(iv) => buf.push(iv),
                None => {
                    held = true;
                    buf.push(GyroInterval::from_rates(
                        dt[k],
                        Vec3::zeros(),
                        Vec3::zeros(),
                    ));
                }
            }
            if buf.len() == per {
                if !held {
                    integ.update(&buf).map_err(|e| (k, e))?;
                }
                held = false;
                out.push(integ.attitude());
                buf.clear();
            }
        }
        Ok(out)
    });
    match out {
        Ok(q) => Ok(quats_out(py, &q, false)),
        Err((k, e)) => Err(PyValueError::new_err(format!(
            "integrate {method}: the update ending at row {k} failed: {e}"
        ))),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(integrate, m)?)?;
    Ok(())
}

//! Conversions between quaternion, rotation matrix, rotation vector and ZYX Euler angles, and
//! between the ENU and NED navigation frames (the core's `rotation` module, row by row).
//!
//! Every function takes one item (e.g. a quaternion of shape (4,)) or N of them ((N, 4)) and
//! returns the same leading shape. Quaternions are w, x, y, z (Hamilton, `q_nav_body`).

use crate::arrays::In;
use attitude::rotation::frames::{self, NavFrame};
use attitude::rotation::{
    dcm_from_quat as dcm_of, quat_from_dcm as quat_of_dcm, quat_from_rotvec as quat_of_rotvec,
    quat_to_wxyz, rotvec_from_quat as rotvec_of, try_quat_from_wxyz, EulerZyx,
};
use attitude::{Mat3, Quat, Vec3};
use numpy::ndarray::ArrayD;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Maps every item of shape `tail_in` of `a` ((*tail_in) or (N, *tail_in)) through `f`, which
/// writes `out_len` values shaped `tail_out`.
fn map_items<'py>(
    py: Python<'py>,
    name: &str,
    a: &In<'py, f64>,
    tail_in: &[usize],
    tail_out: &[usize],
    f: impl Fn(&[f64], &mut Vec<f64>) -> Result<(), String> + Send + Sync,
) -> PyResult<Bound<'py, PyAny>> {
    let v = a.as_array();
    let s = v.shape();
    let single = s == tail_in;
    if !(single || (s.len() == tail_in.len() + 1 && &s[1..] == tail_in)) {
        let t: Vec<String> = tail_in.iter().map(|d| d.to_string()).collect();
        let t = t.join(", ");
        let one = if tail_in.len() == 1 {
            format!("({t},)")
        } else {
            format!("({t})")
        };
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {one} or (N, {t}), got {:?}",
            s
        )));
    }
    let data: Vec<f64> = v.iter().copied().collect();
    let k: usize = tail_in.iter().product();
    let n = if single { 1 } else { s[0] };
    let out = py.detach(|| -> Result<Vec<f64>, String> {
        let mut out = Vec::with_capacity(n * tail_out.iter().product::<usize>());
        for (i, item) in data.chunks_exact(k.max(1)).enumerate() {
            f(item, &mut out).map_err(|e| format!("{name}: item {i}: {e}"))?;
        }
        Ok(out)
    });
    let out = out.map_err(PyValueError::new_err)?;
    let mut shape = if single { vec![] } else { vec![n] };
    shape.extend_from_slice(tail_out);
    let arr =
        ArrayD::from_shape_vec(shape, out).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(arr.into_pyarray(py).into_any())
}

fn quat(c: &[f64]) -> Result<Quat<f64>, String> {
    try_quat_from_wxyz([c[0], c[1], c[2], c[3]])
        .ok_or_else(|| "not a quaternion (non-finite or zero)".into())
}

fn push_q(q: &Quat<f64>, out: &mut Vec<f64>) {
    out.extend_from_slice(&quat_to_wxyz(q));
}

/// dcm_from_quat(q)
/// --
///
/// Rotation matrix `C_nav_body` (3, 3) (or (N, 3, 3)) of `q_nav_body` (4,) or (N, 4), w, x, y, z
/// (normalized first): `v_nav = C · v_body`.
#[pyfunction]
fn dcm_from_quat<'py>(py: Python<'py>, q: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "q", &q, &[4], &[3, 3], |c, out| {
        let m = dcm_of(&quat(c)?);
        for r in 0..3 {
            for k in 0..3 {
                out.push(m[(r, k)]);
            }
        }
        Ok(())
    })
}

/// quat_from_dcm(c)
/// --
///
/// `q_nav_body` (4,) or (N, 4), w, x, y, z with w ≥ 0, from an orthonormal `C_nav_body` (3, 3)
/// or (N, 3, 3) (rows of the matrix as in NumPy).
#[pyfunction]
fn quat_from_dcm<'py>(py: Python<'py>, c: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "c", &c, &[3, 3], &[4], |v, out| {
        if !v.iter().all(|x| x.is_finite()) {
            return Err("non-finite matrix".into());
        }
        let m = Mat3::from_row_slice(v);
        push_q(&quat_of_dcm(&m), out);
        Ok(())
    })
}

/// rotvec_from_quat(q)
/// --
///
/// Rotation vector `φ = angle · axis` (rad, angle in [0, π]) of `q` (4,) or (N, 4), w, x, y, z.
#[pyfunction]
fn rotvec_from_quat<'py>(py: Python<'py>, q: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "q", &q, &[4], &[3], |c, out| {
        out.extend(rotvec_of(&quat(c)?).iter());
        Ok(())
    })
}

/// quat_from_rotvec(phi)
/// --
///
/// The quaternion w, x, y, z of a rotation vector `φ` (3,) or (N, 3), rad: `exp(φ/2)`.
#[pyfunction]
fn quat_from_rotvec<'py>(py: Python<'py>, phi: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "phi", &phi, &[3], &[4], |c, out| {
        if !c.iter().all(|x| x.is_finite()) {
            return Err("non-finite rotation vector".into());
        }
        push_q(&quat_of_rotvec(&Vec3::new(c[0], c[1], c[2])), out);
        Ok(())
    })
}

/// euler_from_quat(q)
/// --
///
/// ZYX Euler angles `[roll, pitch, yaw]`, rad (`C_nav_body = Rz(yaw)·Ry(pitch)·Rx(roll)`), of
/// `q_nav_body` (4,) or (N, 4), w, x, y, z. Shape (3,) or (N, 3).
#[pyfunction]
fn euler_from_quat<'py>(py: Python<'py>, q: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "q", &q, &[4], &[3], |c, out| {
        let e = EulerZyx::from_quat(&quat(c)?);
        out.extend([e.roll_rad, e.pitch_rad, e.yaw_rad]);
        Ok(())
    })
}

/// quat_from_euler(euler)
/// --
///
/// `q_nav_body` w, x, y, z from ZYX Euler angles `[roll, pitch, yaw]`, rad, (3,) or (N, 3).
#[pyfunction]
fn quat_from_euler<'py>(py: Python<'py>, euler: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "euler", &euler, &[3], &[4], |c, out| {
        if !c.iter().all(|x| x.is_finite()) {
            return Err("non-finite angles".into());
        }
        push_q(&EulerZyx::new(c[0], c[1], c[2]).to_quat(), out);
        Ok(())
    })
}

fn frame(name: &str, s: &str) -> PyResult<NavFrame> {
    match s {
        "enu" | "ENU" => Ok(NavFrame::Enu),
        "ned" | "NED" => Ok(NavFrame::Ned),
        _ => Err(PyValueError::new_err(format!(
            "{name} must be \"enu\" or \"ned\", got {s:?}"
        ))),
    }
}

/// convert_nav(q, from_frame="enu", to_frame="ned")
/// --
///
/// Re-expresses attitudes `q_nav_body` (4,) or (N, 4), w, x, y, z, in another navigation
/// frame ("enu": x east, y north, z up; "ned": x north, y east, z down): `q_to_body =
/// q_to_from ⊗ q_from_body`. The body axes are unchanged (see `enu_flu_to_ned_frd`).
#[pyfunction]
#[pyo3(signature = (q, from_frame = "enu", to_frame = "ned"))]
fn convert_nav<'py>(
    py: Python<'py>,
    q: In<'py, f64>,
    from_frame: &str,
    to_frame: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let (a, b) = (
        frame("from_frame", from_frame)?,
        frame("to_frame", to_frame)?,
    );
    map_items(py, "q", &q, &[4], &[4], move |c, out| {
        push_q(&frames::convert_nav(&quat(c)?, a, b), out);
        Ok(())
    })
}

/// convert_nav_vec(v, from_frame="enu", to_frame="ned")
/// --
///
/// Navigation-frame vectors (3,) or (N, 3) in another navigation frame (ENU ↔ NED:
/// `(x, y, z) → (y, x, −z)`).
#[pyfunction]
#[pyo3(signature = (v, from_frame = "enu", to_frame = "ned"))]
fn convert_nav_vec<'py>(
    py: Python<'py>,
    v: In<'py, f64>,
    from_frame: &str,
    to_frame: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let (a, b) = (
        frame("from_frame", from_frame)?,
        frame("to_frame", to_frame)?,
    );
    map_items(py, "v", &v, &[3], &[3], move |c, out| {
        out.extend(frames::convert_nav_vec(&Vec3::new(c[0], c[1], c[2]), a, b).iter());
        Ok(())
    })
}

/// enu_flu_to_ned_frd(q)
/// --
///
/// `q_ned_frd` (what PX4 / ArduPilot report) from `q_enu_flu` (4,) or (N, 4), w, x, y, z.
#[pyfunction]
fn enu_flu_to_ned_frd<'py>(py: Python<'py>, q: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "q", &q, &[4], &[4], |c, out| {
        push_q(&frames::enu_flu_to_ned_frd(&quat(c)?), out);
        Ok(())
    })
}

/// ned_frd_to_enu_flu(q)
/// --
///
/// `q_enu_flu` from `q_ned_frd` (4,) or (N, 4), w, x, y, z.
#[pyfunction]
fn ned_frd_to_enu_flu<'py>(py: Python<'py>, q: In<'py, f64>) -> PyResult<Bound<'py, PyAny>> {
    map_items(py, "q", &q, &[4], &[4], |c, out| {
        push_q(&frames::ned_frd_to_enu_flu(&quat(c)?), out);
        Ok(())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dcm_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_dcm, m)?)?;
    m.add_function(wrap_pyfunction!(rotvec_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_rotvec, m)?)?;
    m.add_function(wrap_pyfunction!(euler_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_euler, m)?)?;
    m.add_function(wrap_pyfunction!(convert_nav, m)?)?;
    m.add_function(wrap_pyfunction!(convert_nav_vec, m)?)?;
    m.add_function(wrap_pyfunction!(enu_flu_to_ned_frd, m)?)?;
    m.add_function(wrap_pyfunction!(ned_frd_to_enu_flu, m)?)?;
    Ok(())
}

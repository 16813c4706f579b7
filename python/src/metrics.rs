//! `attitude.broad_errors`: BROAD's metric over aligned arrays, as `attitude eval`.

use crate::arrays::{quat_rows, quat_rows_unit_kept, In};
use attitude::metrics::{evaluate, EvalMode};
use attitude::Quat;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// broad_errors(quat, quat_true, mask=None, mode="9d")
/// --
///
/// BROAD's error metric (Laidig, Caruso, Cereatti & Seel, Data 2021), as `attitude eval`:
/// returns a dict with `total_rmse_deg`, `heading_rmse_deg`, `inclination_rmse_deg` (degrees,
/// None when no sample was evaluated), `evaluated` (samples), and for 6D
/// `heading_offset_deg`.
///
/// quat, quat_true: (N, 4) `q_nav_body` w, x, y, z of the estimate and the truth, row k at the
/// same time (a NaN or zero row is skipped). `quat` rows are normalized as `attitude eval`
/// normalizes the estimate file's; `quat_true` rows are normalized unless already unit to
/// rounding (as `read_log` returns them: normalized once by the CLI's reader). mask: (N,) bool, the
/// samples to evaluate (BROAD's `movement` column); None: every row. mode: "9d" compares as is;
/// "6d" removes one constant heading offset (the circular mean of the heading errors) first.
#[pyfunction]
#[pyo3(signature = (quat, quat_true, mask = None, mode = "9d"))]
fn broad_errors<'py>(
    py: Python<'py>,
    quat: In<'py, f64>,
    quat_true: In<'py, f64>,
    mask: Option<numpy::PyArrayLike1<'py, bool, numpy::AllowTypeChange>>,
    mode: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let Some(mode) = EvalMode::from_name(mode) else {
        return Err(PyValueError::new_err(format!(
            "mode must be \"9d\" or \"6d\", got {mode:?}"
        )));
    };
    let (est, _) = quat_rows("quat", &quat)?;
    // The truth as `read_log` returns it is already normalized by the CLI's reader; normalizing
    // it again could move it by an ulp, so unit rows are taken as they are.
    let (truth, _) = quat_rows_unit_kept("quat_true", &quat_true)?;
    if est.len() != truth.len() {
        return Err(PyValueError::new_err(format!(
            "quat has {} rows but quat_true has {}",
            est.len(),
            truth.len()
        )));
    }
    let mask: Option<Vec<bool>> = match &mask {
        None => None,
        Some(m) => {
            let v = m.as_array();
            if v.len() != est.len() {
                return Err(PyValueError::new_err(format!(
                    "mask must have shape ({},), got ({},)",
                    est.len(),
                    v.len()
                )));
            }
            Some(v.iter().copied().collect())
        }
    };
    let score = py.detach(|| {
        // The selected rows with both attitudes, aligned; then the one metric.
        let (mut e, mut t): (Vec<Quat<f64>>, Vec<Quat<f64>>) = (vec![], vec![]);
        for (k, pair) in est.iter().zip(&truth).enumerate() {
            if mask.as_ref().is_some_and(|m| !m[k]) {
                continue;
            }
            if let (Some(q_est), Some(q_true)) = pair {
                e.push(*q_est);
                t.push(*q_true);
            }
        }
        evaluate(&e, &t, mode)
    });
    let stats = score.stats;
    let d = PyDict::new(py);
    d.set_item("total_rmse_deg", stats.total.rmse().map(f64::to_degrees))?;
    d.set_item(
        "heading_rmse_deg",
        stats.heading.rmse().map(f64::to_degrees),
    )?;
    d.set_item(
        "inclination_rmse_deg",
        stats.inclination.rmse().map(f64::to_degrees),
    )?;
    d.set_item("evaluated", stats.total.count())?;
    if let Some(o) = score.heading_offset_rad {
        d.set_item("heading_offset_deg", o.to_degrees())?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(broad_errors, m)?)?;
    Ok(())
}

//! `attitude.allan`: the overlapping Allan deviation and its noise terms (the core's
//! `attitude::noise`, as `attitude noise` computes them).

use crate::arrays::In;
use attitude::noise::{
    allan_deviation, cluster_sizes, noise_terms, nominal_interval, uniform_runs, NoiseTerms,
};
use numpy::ndarray::{Array1, Array2};
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// One input array as `(rows, columns, values row-major, was 1-D)`.
fn columns(name: &str, a: &In<'_, f64>) -> PyResult<(usize, usize, Vec<f64>, bool)> {
    let v = a.as_array();
    let s = v.shape().to_vec();
    let data: Vec<f64> = v.iter().copied().collect();
    match s.as_slice() {
        [n] => Ok((*n, 1, data, true)),
        [n, k] if *k >= 1 => Ok((*n, *k, data, false)),
        _ => Err(PyValueError::new_err(format!(
            "{name} must have shape (N,) or (N, K), got {s:?}"
        ))),
    }
}

/// allan(x, dt=None, *, t=None, per_decade=10)
/// --
///
/// The overlapping Allan deviation of a static recording, each column on its own (IEEE Std
/// 952-1997 Annex C; El-Sheimy, Hou & Niu, IEEE TIM 57(1), 2008), and the noise terms read off
/// it, as `attitude noise` computes them (the Rust core's `attitude::noise`; docs/cli.md).
///
/// x: samples, shape (N,) or (N, K) (e.g. a gyro's (N, 3) in rad/s), or a list of such arrays
/// (segments of one sensor: each contributes its own clusters). A row with a non-finite value
/// splits its segment. dt: the sample interval, s; or t: the sample times (N,) of a single
/// array instead, which gives the interval (the median step) and splits the series at gaps (a
/// step outside 0.5–1.5 intervals), as the CLI does. per_decade: cluster sizes per decade.
///
/// Returns a dict: `tau_s`, `cluster_size`, `rel_error` (1σ, 1/√(2(N/m − 1))), `clusters`
/// (M,); `adev` (M,) or (M, K); per column (a float for 1-D input, else (K,)): `white`
/// (the density N of the slope −½ line at 1 s: ARW in rad/s/√Hz, VRW in m/s²/√Hz; NaN when the
/// curve has no such region), `white_rel_error`, `bias_instability` (the minimum / 0.664),
/// `bias_instability_tau_s`, `bias_instability_upper_bound`, `random_walk` (K of the slope +½
/// line at 3 s, rad/s²/√Hz), `random_walk_rel_error`, `random_walk_upper_bound` (True: the curve
/// never rises with slope +½, the value bounds K from above); and `dt_s`, `segments`, `samples`.
#[pyfunction]
#[pyo3(signature = (x, dt = None, *, t = None, per_decade = 10))]
fn allan<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    dt: Option<f64>,
    t: Option<In<'py, f64>>,
    per_decade: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let arrays: Vec<In<'py, f64>> = if x.is_instance_of::<PyList>() || x.is_instance_of::<PyTuple>()
    {
        x.try_iter()?
            .map(|a| a?.extract())
            .collect::<PyResult<_>>()?
    } else {
        vec![x.extract()?]
    };
    if arrays.is_empty() {
        return Err(PyValueError::new_err("x: no samples"));
    }
    let parts: Vec<(usize, usize, Vec<f64>, bool)> = arrays
        .iter()
        .map(|a| columns("x", a))
        .collect::<PyResult<_>>()?;
    let (k, one_d) = (parts[0].1, parts[0].3);
    if parts.iter().any(|p| p.1 != k) {
        return Err(PyValueError::new_err(
            "x: the segments have different numbers of columns",
        ));
    }
    let times: Option<Vec<f64>> = match &t {
        None => None,
        Some(_) if parts.len() > 1 => {
            return Err(PyValueError::new_err(
                "t goes with a single array x, not a list",
            ))
        }
        Some(t) => {
            let v: Vec<f64> = t.as_array().iter().copied().collect();
            if v.len() != parts[0].0 {
                return Err(PyValueError::new_err(format!(
                    "t has {} values but x has {} rows",
                    v.len(),
                    parts[0].0
                )));
            }
            Some(v)
        }
    };
    let dt_s = match (&times, dt) {
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give dt or t, not both")),
        (Some(v), None) => nominal_interval(v)
            .ok_or_else(|| PyValueError::new_err("t: no two increasing times"))?,
        (None, Some(d)) if d.is_finite() && d > 0.0 => d,
        (None, Some(d)) => {
            return Err(PyValueError::new_err(format!(
                "dt must be finite and > 0, got {d}"
            )))
        }
        (None, None) => {
            return Err(PyValueError::new_err(
                "give the sample interval dt or times t",
            ))
        }
    };
    let result = py.detach(|| {
        // Segments: the uniform runs of finite rows of each part.
        let mut segs: Vec<Vec<Vec<f64>>> = vec![Vec::new(); k];
        for (n, _, data, _) in &parts {
            let tt: Vec<f64> = match &times {
                Some(v) => v.clone(),
                None => (0..*n).map(|i| i as f64 * dt_s).collect(),
            };
            let usable: Vec<bool> = (0..*n)
                .map(|i| data[i * k..(i + 1) * k].iter().all(|v| v.is_finite()))
                .collect();
            for (a, b) in uniform_runs(&tt, &usable, dt_s) {
                for (j, seg) in segs.iter_mut().enumerate() {
                    seg.push((a..b).map(|i| data[i * k + j]).collect());
                }
            }
        }
        let longest = segs[0].iter().map(Vec::len).max().unwrap_or(0);
        let sizes = cluster_sizes(longest, per_decade);
        let per_col: Vec<(Vec<attitude::noise::AllanPoint>, NoiseTerms)> = segs
            .iter()
            .map(|s| {
                let refs: Vec<&[f64]> = s.iter().map(Vec::as_slice).collect();
                let c = allan_deviation(&refs, dt_s, &sizes);
                let terms = noise_terms(&c);
                (c, terms)
            })
            .collect();
        let samples: usize = segs[0].iter().map(Vec::len).sum();
        (per_col, segs[0].len(), samples)
    });
    let (per_col, segments, samples) = result;
    let d = PyDict::new(py);
    let c0 = &per_col[0].0;
    let m = c0.len();
    d.set_item(
        "tau_s",
        Array1::from_iter(c0.iter().map(|p| p.tau_s)).into_pyarray(py),
    )?;
    d.set_item(
        "cluster_size",
        Array1::from_iter(c0.iter().map(|p| p.cluster_size as u64)).into_pyarray(py),
    )?;
    d.set_item(
        "rel_error",
        Array1::from_iter(c0.iter().map(|p| p.rel_error)).into_pyarray(py),
    )?;
    d.set_item(
        "clusters",
        Array1::from_iter(c0.iter().map(|p| p.clusters)).into_pyarray(py),
    )?;
    if one_d {
        d.set_item(
            "adev",
            Array1::from_iter(c0.iter().map(|p| p.adev)).into_pyarray(py),
        )?;
    } else {
        let a = Array2::from_shape_fn((m, k), |(i, j)| per_col[j].0[i].adev);
        d.set_item("adev", a.into_pyarray(py))?;
    }
    const NAN: f64 = f64::NAN;
    type Field = (&'static str, fn(&NoiseTerms) -> f64);
    let fields: [Field; 6] = [
        ("white", |t| t.white.map_or(NAN, |s| s.coefficient)),
        ("white_rel_error", |t| t.white.map_or(NAN, |s| s.rel_error)),
        ("bias_instability", |t| {
            t.bias_instability.map_or(NAN, |b| b.bias_instability)
        }),
        ("bias_instability_tau_s", |t| {
            t.bias_instability.map_or(NAN, |b| b.tau_s)
        }),
        ("random_walk", |t| {
            t.random_walk.map_or(NAN, |s| s.coefficient)
        }),
        ("random_walk_rel_error", |t| {
            t.random_walk.map_or(NAN, |s| s.rel_error)
        }),
    ];
    for (name, f) in fields {
        let v: Vec<f64> = per_col.iter().map(|(_, t)| f(t)).collect();
        if one_d {
            d.set_item(name, v[0])?;
        } else {
            d.set_item(name, Array1::from(v).into_pyarray(py))?;
        }
    }
    type Flag = (&'static str, fn(&NoiseTerms) -> bool);
    let flags: [Flag; 2] = [
        ("bias_instability_upper_bound", |t| {
            t.bias_instability.is_some_and(|b| b.upper_bound)
        }),
        ("random_walk_upper_bound", |t| {
            t.random_walk.map_or(true, |s| s.upper_bound)
        }),
    ];
    for (name, f) in flags {
        let v: Vec<bool> = per_col.iter().map(|(_, t)| f(t)).collect();
        if one_d {
            d.set_item(name, v[0])?;
        } else {
            d.set_item(name, Array1::from(v).into_pyarray(py))?;
        }
    }
    d.set_item("dt_s", dt_s)?;
    d.set_item("segments", segments)?;
    d.set_item("samples", samples)?;
    Ok(d)
}

/// Adds `allan` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    Ok(())
}

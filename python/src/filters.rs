//! `attitude.Mahony`, `attitude.Madgwick`, `attitude.Robust`: the Rust filters behind one
//! Python shape (keyword parameters, per-sample and batch updates, picklable state).
//!
//! Keyword arguments → Rust parameters happens in one place for all filters, [`params_from`]:
//! the parameter struct's serde form (its Rust field names) is the set of accepted keywords,
//! missing ones keep the Rust default, and the Rust `validate` has the last word.

use crate::arrays::{flat3, imu_samples, vec3_of, Dt, Float, In};
use attitude::filter::madgwick::{Madgwick, MadgwickParams, MadgwickState};
use attitude::filter::mahony::{Mahony, MahonyParams, MahonyState};
use attitude::filter::robust::{Robust, RobustParams, RobustState};
use attitude::filter::{ImuSample, OrientationFilter, Status};
use attitude::rotation::quat_to_wxyz;
use attitude::Quat;
use attitude::Vec3;
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use serde::{de::DeserializeOwned, Serialize};

/// What the Python classes need of a Rust filter.
pub trait Kind<T: Float>: OrientationFilter<T> + Clone + Send + Sync {
    /// The parameter struct (serde field names = keyword names; a parameter-file section).
    type Params: attitude_io::params::Section + Copy + Send;
    /// The state struct ([`Kind::get_state`] / [`Kind::put_state`]).
    type State: Serialize + DeserializeOwned + Send;
    /// The class name, for messages.
    const NAME: &'static str;
    /// The filter for validated parameters.
    fn build(p: Self::Params) -> Result<Self, String>;
    /// Its parameters.
    fn params_of(&self) -> Self::Params;
    /// Its state.
    fn get_state(&self) -> Self::State;
    /// Restores a state (`Err` when the filter would refuse it).
    fn put_state(&mut self, s: Self::State) -> Result<(), String>;
}

/// `Kind` for Mahony and Madgwick (their `set_state` refuses what the restore policy refuses).
macro_rules! complementary_kind {
    ($f:ident, $p:ident, $s:ident, $name:literal) => {
        impl<T: Float> Kind<T> for $f<T> {
            type Params = $p<T>;
            type State = $s<T>;
            const NAME: &'static str = $name;
            fn build(p: Self::Params) -> Result<Self, String> {
                $f::new(p).map_err(|e| e.to_string())
            }
            fn params_of(&self) -> Self::Params {
                *self.params()
            }
            fn get_state(&self) -> Self::State {
                self.state()
            }
            fn put_state(&mut self, s: Self::State) -> Result<(), String> {
                self.set_state(s).map_err(|e| e.to_string())
            }
        }
    };
}

complementary_kind!(Mahony, MahonyParams, MahonyState, "Mahony");
complementary_kind!(Madgwick, MadgwickParams, MadgwickState, "Madgwick");

impl<T: Float> Kind<T> for Robust<T> {
    type Params = RobustParams<T>;
    type State = RobustState<T>;
    const NAME: &'static str = "Robust";
    fn build(p: Self::Params) -> Result<Self, String> {
        Robust::new(p).map_err(|e| e.to_string())
    }
    fn params_of(&self) -> Self::Params {
        *self.params()
    }
    fn get_state(&self) -> Self::State {
        self.state()
    }
    fn put_state(&mut self, s: Self::State) -> Result<(), String> {
        self.set_state(s).map_err(|e| e.to_string())
    }
}

/// The parameter file of the keyword `params_file` (a path), if given: the CLI's `--params`
/// file (`attitude_io::params`), checked whole.
pub fn params_file(
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Option<attitude_io::params::ParamsFile>> {
    let Some(v) = kwargs
        .map(|k| k.get_item("params_file"))
        .transpose()?
        .flatten()
    else {
        return Ok(None);
    };
    let path: std::path::PathBuf = v.extract()?;
    attitude_io::params::ParamsFile::load(&path)
        .map(Some)
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))
}

/// Rust parameters from Python keyword arguments (see the module docs): unknown names and
/// wrong types are a `ValueError` naming the parameter; so is a value `validate` refuses.
/// `params_file=PATH` starts from the file's section for `P` (as `attitude run --params`) and
/// the other keywords override it.
pub fn params_from<P: attitude_io::params::Section>(
    py: Python<'_>,
    class: &str,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<P> {
    let base: P = match params_file(kwargs)? {
        Some(f) => {
            for w in f.deprecated_in::<P>() {
                warn_deprecated(py, &format!("{class}: {w}"))?;
            }
            f.get::<P>()
                .map_err(|e| PyValueError::new_err(format!("{class}: {e:#}")))?
        }
        None => P::default(),
    };
    let defaults = pythonize::pythonize(py, &base)?;
    let defaults = defaults.downcast_into::<PyDict>()?;
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            if k.extract::<String>().is_ok_and(|k| k == "params_file") {
                continue;
            }
            if !defaults.contains(&k)? {
                let names: Vec<String> = defaults.keys().iter().map(|k| k.to_string()).collect();
                return Err(PyValueError::new_err(format!(
                    "{class}: unknown parameter {}; the parameters are: {}, params_file",
                    k.repr()?,
                    names.join(", ")
                )));
            }
            let name = k.to_string();
            if let Some((_, note)) = P::DEPRECATED.iter().find(|(n, _)| *n == name) {
                warn_deprecated(py, &format!("{class}: {name} is deprecated: {note}"))?;
            }
            defaults.set_item(k, v)?;
        }
    }
    pythonize::depythonize(defaults.as_any())
        .map_err(|e| PyValueError::new_err(format!("{class}: {e}")))
}

/// A `DeprecationWarning` with `msg` (a parameter the core lists as no longer used,
/// [`Section::DEPRECATED`](attitude_io::params::Section::DEPRECATED): still accepted).
fn warn_deprecated(py: Python<'_>, msg: &str) -> PyResult<()> {
    let msg = std::ffi::CString::new(msg).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    PyErr::warn(py, category.as_any(), &msg, 2)
}

/// A filter in `f32` or `f64`.
#[derive(Clone)]
pub enum Dual<A, B> {
    /// Single precision.
    F32(A),
    /// Double precision.
    F64(B),
}

/// `"float32"` or `"float64"` from anything `numpy.dtype` accepts.
pub fn dtype_name(py: Python<'_>, dtype: Option<&Bound<'_, PyAny>>) -> PyResult<&'static str> {
    let Some(d) = dtype else { return Ok("float64") };
    let name: String = py
        .import("numpy")?
        .getattr("dtype")?
        .call1((d,))?
        .getattr("name")?
        .extract()?;
    match name.as_str() {
        "float64" => Ok("float64"),
        "float32" => Ok("float32"),
        other => Err(PyValueError::new_err(format!(
            "dtype must be float64 or float32, got {other}"
        ))),
    }
}

fn build<T: Float, F: Kind<T>>(py: Python<'_>, kw: Option<&Bound<'_, PyDict>>) -> PyResult<F> {
    let p = params_from::<F::Params>(py, F::NAME, kw)?;
    F::build(p).map_err(|e| PyValueError::new_err(format!("{}: {e}", F::NAME)))
}

fn update_one<T: Float, F: Kind<T>>(
    f: &mut F,
    gyr: &Bound<'_, PyAny>,
    acc: Option<&Bound<'_, PyAny>>,
    mag: Option<&Bound<'_, PyAny>>,
    dt: f64,
) -> PyResult<u16> {
    let s = ImuSample {
        dt_s: T::lit(dt),
        gyr_rad_s: vec3_of("gyr", gyr)?,
        acc_m_s2: acc.map(|a| vec3_of("acc", a)).transpose()?,
        mag: mag.map(|m| vec3_of("mag", m)).transpose()?,
    };
    Ok(f.update(&s).0)
}

/// The filter's 1σ of inclination and heading, degrees (NaN when it models none).
fn sigma_deg_of<T: Float, F: Kind<T>>(f: &F) -> (T, T) {
    match f.sigma_tilt_heading_rad() {
        Some((tilt, heading)) => (tilt.to_deg(), heading.to_deg()),
        None => (T::lit(f64::NAN), T::lit(f64::NAN)),
    }
}

/// `update_batch`: `(quat, status)`, and with `return_sigma` also `sigma_tilt_deg`,
/// `sigma_heading_deg` (N,) after each sample.
fn batch<'py, T: Float, F: Kind<T>>(
    py: Python<'py>,
    f: &mut F,
    gyr: &Bound<'py, PyAny>,
    acc: Option<&Bound<'py, PyAny>>,
    mag: Option<&Bound<'py, PyAny>>,
    dt: &Bound<'py, PyAny>,
    return_sigma: bool,
) -> PyResult<Bound<'py, PyTuple>>
where
    Vec<T>: FromPyObject<'py>,
{
    let gyr: In<'py, T> = gyr.extract()?;
    let acc: Option<In<'py, T>> = acc.map(|a| a.extract()).transpose()?;
    let mag: Option<In<'py, T>> = mag.map(|a| a.extract()).transpose()?;
    let dt: Dt<'py, T> = dt.extract()?;
    let g = flat3("gyr", &gyr, None)?;
    let n = g.len() / 3;
    let a = acc.as_ref().map(|a| flat3("acc", a, Some(n))).transpose()?;
    let m = mag.as_ref().map(|m| flat3("mag", m, Some(n))).transpose()?;
    let (dt0, dts) = dt.view(n)?;
    let (g, a, m, dts) = (&*g, a.as_deref(), m.as_deref(), dts.as_deref());
    let mut out_q = vec![T::zero(); 4 * n];
    let mut out_s = vec![0u16; n];
    let mut out_sigma = if return_sigma {
        vec![(T::zero(), T::zero()); n]
    } else {
        vec![]
    };
    py.detach(|| {
        // In chunks through small buffers that stay in cache: no N-sized copy of the input.
        const CHUNK: usize = 256;
        let v3 = |x: &[T], k: usize| Vec3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
        let blank = ImuSample {
            dt_s: T::zero(),
            gyr_rad_s: Vec3::zeros(),
            acc_m_s2: None,
            mag: None,
        };
        let mut buf = [blank; CHUNK];
        let mut qb = [Quat::identity(); CHUNK];
        let mut sb = [Status::empty(); CHUNK];
        for start in (0..n).step_by(CHUNK) {
            let len = CHUNK.min(n - start);
            for (i, s) in buf[..len].iter_mut().enumerate() {
                let k = start + i;
                *s = ImuSample {
                    dt_s: dts.map_or(dt0, |d| d[k]),
                    gyr_rad_s: v3(g, k),
                    acc_m_s2: a.map(|a| v3(a, k)),
                    mag: m.map(|m| v3(m, k)),
                };
            }
            if return_sigma {
                // The σ after each sample: one `update` per sample, which is what
                // `update_batch` does bit for bit (`OrientationFilter::update_batch`).
                for i in 0..len {
                    sb[i] = f.update(&buf[i]);
                    qb[i] = f.attitude();
                    out_sigma[start + i] = sigma_deg_of(f);
                }
            } else {
                f.update_batch(&buf[..len], &mut qb[..len], &mut sb[..len]);
            }
            for i in 0..len {
                out_q[4 * (start + i)..4 * (start + i) + 4].copy_from_slice(&quat_to_wxyz(&qb[i]));
                out_s[start + i] = sb[i].0;
            }
        }
    });
    let mut out = vec![
        crate::arrays::out_rows(py, out_q, 4, false),
        Array1::from_vec(out_s).into_pyarray(py).into_any(),
    ];
    if return_sigma {
        let (tilt, heading): (Vec<T>, Vec<T>) = out_sigma.into_iter().unzip();
        out.push(Array1::from_vec(tilt).into_pyarray(py).into_any());
        out.push(Array1::from_vec(heading).into_pyarray(py).into_any());
    }
    PyTuple::new(py, out)
}

fn state_of<'py, T: Float, F: Kind<T>>(py: Python<'py>, f: &F) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, &f.get_state())?)
}

fn set_state_of<T: Float, F: Kind<T>>(f: &mut F, state: &Bound<'_, PyAny>) -> PyResult<()> {
    let s: F::State = pythonize::depythonize(state).map_err(|e| {
        PyValueError::new_err(format!(
            "{}.set_state: not a {} state: {e}",
            F::NAME,
            F::NAME
        ))
    })?;
    f.put_state(s)
        .map_err(|e| PyValueError::new_err(format!("{}.set_state: {e}", F::NAME)))
}

/// The parameters as a dict, without the deprecated ones (so that `cls(**f.params)` and
/// unpickling do not warn).
fn params_dict<'py, T: Float, F: Kind<T>>(py: Python<'py>, f: &F) -> PyResult<Bound<'py, PyAny>> {
    use attitude_io::params::Section;
    let d = pythonize::pythonize(py, &f.params_of())?;
    if let Ok(dict) = d.downcast::<PyDict>() {
        for (name, _) in <F::Params as Section>::DEPRECATED {
            if dict.contains(*name)? {
                dict.del_item(*name)?;
            }
        }
    }
    Ok(d)
}

fn quat_of<'py, T: Float, F: Kind<T>>(py: Python<'py>, f: &F) -> Bound<'py, PyAny> {
    Array1::from_vec(quat_to_wxyz(&f.attitude()).to_vec())
        .into_pyarray(py)
        .into_any()
}

/// Dispatches `$body` on the precision of `$inner`, binding the filter to `$f`.
macro_rules! on {
    ($inner:expr, $f:ident => $body:expr) => {
        match $inner {
            Dual::F32($f) => $body,
            Dual::F64($f) => $body,
        }
    };
}

macro_rules! filter_class {
    ($py_name:ident, $py_name_str:literal, $rust:ident, $doc:expr, { $($extra:tt)* }) => {
        #[doc = $doc]
        #[pyclass(module = "attitude", name = $py_name_str)]
        #[derive(Clone)]
        pub struct $py_name {
            inner: Dual<$rust<f32>, $rust<f64>>,
        }

        #[pymethods]
        impl $py_name {
            #[new]
            #[pyo3(signature = (*, dtype = None, **params), text_signature = "(*, dtype='float64', **params)")]
            fn new(
                py: Python<'_>,
                dtype: Option<&Bound<'_, PyAny>>,
                params: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<Self> {
                let inner = match dtype_name(py, dtype)? {
                    "float32" => Dual::F32(build::<f32, $rust<f32>>(py, params)?),
                    _ => Dual::F64(build::<f64, $rust<f64>>(py, params)?),
                };
                Ok(Self { inner })
            }

            /// Processes one sample; returns its status (an int with the bits of `attitude.Status`).
            ///
            /// gyr: angular rate, body frame, rad/s (3 floats); acc: specific force, body frame,
            /// m/s² (3 floats, or None); mag: magnetic field, body frame, any unit (3 floats, or
            /// None for 6D); dt: time since the previous sample, s.
            #[pyo3(signature = (gyr, acc, mag = None, *, dt))]
            fn update(
                &mut self,
                gyr: &Bound<'_, PyAny>,
                acc: Option<&Bound<'_, PyAny>>,
                mag: Option<&Bound<'_, PyAny>>,
                dt: f64,
            ) -> PyResult<u16> {
                on!(&mut self.inner, f => update_one(f, gyr, acc, mag, dt))
            }

            /// Processes N samples in one call (the GIL is released meanwhile); bit for bit the
            /// same as N calls of `update`. Returns `(quat, status)`: `quat` (N, 4) `q_nav_body`
            /// as w, x, y, z after each sample (ENU navigation frame), `status` (N,) uint16.
            /// With `return_sigma=True`: `(quat, status, sigma_tilt_deg, sigma_heading_deg)`,
            /// the 1σ of inclination and heading after each sample, degrees, (N,) each (the
            /// `sigma_deg` after each `update`; NaN for a filter without an uncertainty model).
            ///
            /// gyr: (N, 3) rad/s, body frame; acc: (N, 3) m/s² or None; mag: (N, 3) or None for
            /// 6D (NaN rows where there is no magnetometer sample: skipped and flagged
            /// `mag_invalid`); dt: s, a float or (N,) (`dt[k] = t[k] − t[k−1]`).
            #[pyo3(signature = (gyr, acc, mag = None, *, dt, return_sigma = false))]
            fn update_batch<'py>(
                &mut self,
                py: Python<'py>,
                gyr: &Bound<'py, PyAny>,
                acc: Option<&Bound<'py, PyAny>>,
                mag: Option<&Bound<'py, PyAny>>,
                dt: &Bound<'py, PyAny>,
                return_sigma: bool,
            ) -> PyResult<Bound<'py, PyTuple>> {
                on!(&mut self.inner, f => batch(py, f, gyr, acc, mag, dt, return_sigma))
            }

            /// `(sigma_tilt_deg, sigma_heading_deg)`: the filter's 1σ uncertainty of the
            /// inclination (RMS of the horizontal attitude error) and of the heading after the
            /// last update, degrees, as the `sigma_tilt_deg`, `sigma_heading_deg` columns of
            /// `attitude run`. Robust: its error-variance model (`Robust::sigma_tilt_heading_rad`;
            /// in 6D the heading σ grows with time); Mahony and Madgwick model none: (nan, nan).
            #[getter]
            fn sigma_deg(&self) -> (f64, f64) {
                on!(&self.inner, f => {
                    let (tilt, heading) = sigma_deg_of(f);
                    (attitude::Real::to_f64(tilt), attitude::Real::to_f64(heading))
                })
            }

            /// The attitude `q_nav_body` as w, x, y, z (ENU navigation frame), shape (4,).
            #[getter]
            fn quat<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
                on!(&self.inner, f => quat_of(py, f))
            }

            /// Sets the attitude `q_nav_body` (w, x, y, z, normalized); keeps the rest of the state.
            fn set_quat(&mut self, q: [f64; 4]) -> PyResult<()> {
                on!(&mut self.inner, f => {
                    let q = attitude::rotation::try_quat_from_wxyz(q.map(|x| attitude::Real::lit(x)))
                        .ok_or_else(|| PyValueError::new_err("not a quaternion (non-finite or zero)"))?;
                    f.set_attitude(&q);
                    Ok(())
                })
            }

            /// Back to the state right after construction (uninitialized).
            fn reset(&mut self) {
                on!(&mut self.inner, f => f.reset())
            }

            /// The whole filter state as a dict of plain Python values (picklable; quaternions
            /// are stored as nalgebra does, x, y, z, w). `set_state` restores it bit-exactly.
            fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                on!(&self.inner, f => state_of(py, f))
            }

            /// Restores a state from `state()`. ValueError, the filter unchanged, when it is not
            /// one, or holds a NaN, an infinity or a quaternion whose norm is off 1 by more than
            /// 1e-3 (the restore policy of every front end: the core's `attitude::filter` docs,
            /// "Saving and restoring a state").
            fn set_state(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
                on!(&mut self.inner, f => set_state_of(f, state))
            }

            /// The parameters as a dict (Rust names and units).
            #[getter]
            fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                on!(&self.inner, f => params_dict(py, f))
            }

            /// "float64" or "float32".
            #[getter]
            fn dtype(&self) -> &'static str {
                match self.inner {
                    Dual::F32(_) => "float32",
                    Dual::F64(_) => "float64",
                }
            }

            fn __copy__(&self) -> Self {
                self.clone()
            }

            fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
                self.clone()
            }

            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
                let py = slf.py();
                let me = slf.borrow();
                let kw = me.params(py)?;
                let state = me.state(py)?;
                let args = PyTuple::new(py, [me.dtype().into_pyobject(py)?.into_any(), kw, state])?;
                let restore = py.import("attitude")?.getattr("_restore_filter")?;
                PyTuple::new(
                    py,
                    [
                        restore,
                        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])?.into_any(),
                    ],
                )
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                let p = self.params(py)?;
                Ok(format!("attitude.{}(dtype={:?}, **{})", $py_name_str, self.dtype(), p.repr()?))
            }

            $($extra)*
        }
    };
}

/// What the docstrings say of the common keywords (their defaults are appended from Rust).
macro_rules! common_keywords {
    () => {
        concat!(
            "propagation is \"rk1\" | \"rk2\" | \"rk4\" | \"exp\"; acc_rejection_m_s2 and the full\n",
            "scales (gyr_full_scale_rad_s, acc_full_scale_m_s2, mag_full_scale) are None when off.\n",
        )
    };
}

/// The class docstring with its defaults: `intro` (the static text), then every keyword with
/// its Rust default as `.params` gives it (deprecated ones left out), so that the defaults are
/// written once, in Rust. Set on the classes at import ([`set_docs`]).
fn doc_with_defaults<P: attitude_io::params::Section>(
    py: Python<'_>,
    intro: &str,
) -> PyResult<String> {
    let d = pythonize::pythonize(py, &P::default())?;
    let d = d.downcast_into::<PyDict>()?;
    let mut items = Vec::new();
    for (k, v) in d.iter() {
        let k = k.to_string();
        if P::DEPRECATED.iter().any(|(n, _)| *n == k) {
            continue;
        }
        items.push(format!("{k}={}", v.repr()?));
    }
    let mut out = format!(
        "{}\n\nDefaults (from the Rust defaults):\n",
        intro.trim_end()
    );
    let mut line = String::new();
    for it in items {
        if !line.is_empty() && line.len() + it.len() + 2 > 88 {
            out.push_str(line.trim_end());
            out.push('\n');
            line.clear();
        }
        line.push_str(&it);
        line.push_str(", ");
    }
    out.push_str(line.trim_end_matches([',', ' ']));
    out.push('\n');
    Ok(out)
}

/// Appends the defaults of `P` to the docstring of the class `name` of `m`.
fn set_doc<P: attitude_io::params::Section>(m: &Bound<'_, PyModule>, name: &str) -> PyResult<()> {
    let cls = m.getattr(name)?;
    let intro: String = cls.getattr("__doc__")?.extract()?;
    cls.setattr("__doc__", doc_with_defaults::<P>(m.py(), &intro)?)
}

/// Appends the defaults to the docstrings of `Mahony`, `Madgwick` and `Robust` in `m`.
pub fn set_docs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    set_doc::<MahonyParams<f64>>(m, "Mahony")?;
    set_doc::<MadgwickParams<f64>>(m, "Madgwick")?;
    set_doc::<RobustParams<f64>>(m, "Robust")
}

filter_class!(
    PyMahony,
    "Mahony",
    Mahony,
    concat!(
        "Mahony's PI complementary filter (Mahony, Hamel & Pflimlin, IEEE TAC 53(5), 2008), the\n",
        "tutorial's: attitude q_nav_body (ENU) from gyro, accelerometer and optional magnetometer.\n\n",
        "Keywords: the fields of attitude::filter::MahonyParams (kp, 1/s; ki, 1/s²; mag_weight;\n",
        "bias_limit_rad_s; init_kp, 1/s) and of CommonParams, shared by every filter.\n",
        common_keywords!(),
        "`attitude.Mahony().params` lists every parameter with its value; the defaults follow.\n",
        "dtype: float64 (default) or float32: the precision of the state and the outputs."
    ),
    {}
);
filter_class!(
    PyMadgwick,
    "Madgwick",
    Madgwick,
    concat!(
        "Madgwick's gradient-descent filter (Madgwick, Harrison & Vaidyanathan, ICORR 2011),\n",
        "heading-only magnetometer gradient: attitude q_nav_body (ENU).\n\n",
        "Keywords: the fields of attitude::filter::MadgwickParams (beta_rad_s, init_beta_rad_s)\n",
        "and of CommonParams, shared by every filter.\n",
        common_keywords!(),
        "`attitude.Madgwick().params` lists every parameter with its value; the defaults follow.\n",
        "dtype: float64 (default) or float32: the precision of the state and the outputs."
    ),
    {}
);
filter_class!(
    PyRobust,
    "Robust",
    Robust,
    concat!(
        "The project's filter (the CLI's default): gyro-bias Kalman filter with rest detection,\n",
        "accelerometer low-pass in an almost-inertial frame, heading-only magnetometer correction\n",
        "with disturbance rejection (docs/robust_filter.md). Attitude q_nav_body (ENU).\n\n",
        "Keywords: the fields of attitude::filter::robust::RobustParams (units in the names;\n",
        "mag_delay_s is the prior of the online latency estimate, mag_delay_sigma_s = 0 keeps it\n",
        "fixed) and of CommonParams, shared by every filter.\n",
        common_keywords!(),
        "`attitude.Robust().params` lists every parameter with its value; the defaults follow.\n",
        "dtype: float64 (default) or float32: the precision of the state and the outputs."
    ),
    {
    /// The gyro bias estimate, rad/s, body frame, shape (3,).
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        on!(&self.inner, f => Array1::from_vec(f.bias_rad_s().iter().copied().collect()).into_pyarray(py).into_any())
    }

    /// The standard deviation of each bias component, rad/s, shape (3,) (square roots of the
    /// covariance's diagonal).
    #[getter]
    fn bias_std<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        on!(&self.inner, f => Array1::from_vec(f.bias_std_rad_s().iter().copied().collect()).into_pyarray(py).into_any())
    }

    /// The gyro's scale-factor error per body axis and its 1σ, two arrays of shape (3,)
    /// (dimensionless; `ω_i = (1 + k_i)·(ω_m − b)_i`, estimated in motion; the prior
    /// `gyr_scale_error_sigma`, 0 = off).
    #[getter]
    fn gyr_scale_error<'py>(&self, py: Python<'py>) -> (Bound<'py, PyAny>, Bound<'py, PyAny>) {
        on!(&self.inner, f => {
            let (k, sd) = f.gyr_scale_error();
            let v = |x: attitude::Vec3<_>| Array1::from_vec(x.iter().copied().collect()).into_pyarray(py).into_any();
            (v(k), v(sd))
        })
    }

    /// The magnetometer latency that the compensation uses, s: the online estimate
    /// (`mag_delay_sigma_s > 0`, the default; the prior `mag_delay_s` until the first one), else
    /// `mag_delay_s`.
    #[getter]
    fn mag_delay_s(&self) -> f64 {
        on!(&self.inner, f => attitude::Real::to_f64(f.mag_delay_s()))
    }

    /// The covariance of the bias estimate, (rad/s)², shape (3, 3).
    #[getter]
    fn bias_covariance<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        on!(&self.inner, f => {
            let p = f.bias_covariance();
            let flat: Vec<_> = (0..3).flat_map(|r| (0..3).map(move |c| p[(r, c)])).collect();
            crate::arrays::out_rows(py, flat, 3, false)
        })
    }
    }
);

/// Samples already converted to Rust, with output buffers (for the speed benchmark only: it
/// times the Rust `update_batch` alone, in the same process as the Python calls).
#[pyclass(module = "attitude._attitude", name = "_Samples")]
pub struct PySamples {
    samples: Vec<ImuSample<f64>>,
    q: Vec<Quat<f64>>,
    st: Vec<Status>,
}

/// `_prepare_samples(gyr, acc, mag, dt)`: the inputs of `update_batch`, converted once.
#[pyfunction]
#[pyo3(signature = (gyr, acc, mag, dt))]
pub fn _prepare_samples<'py>(
    gyr: In<'py, f64>,
    acc: Option<In<'py, f64>>,
    mag: Option<In<'py, f64>>,
    dt: Dt<'py, f64>,
) -> PyResult<PySamples> {
    let samples = imu_samples(&gyr, acc.as_ref(), mag.as_ref(), &dt)?;
    let n = samples.len();
    Ok(PySamples {
        samples,
        q: vec![Quat::identity(); n],
        st: vec![Status::empty(); n],
    })
}

/// `_rust_update_batch(name, samples)`: a default-parameter filter ("robust", "mahony",
/// "madgwick", "default") over prepared samples: only the Rust `update_batch`, nothing
/// converted.
#[pyfunction]
pub fn _rust_update_batch(py: Python<'_>, name: &str, s: &mut PySamples) -> PyResult<()> {
    let name = attitude_io::pipeline::FilterName::from_name(name)
        .ok_or_else(|| PyValueError::new_err(format!("unknown filter {name:?}")))?;
    let mut f = attitude_io::pipeline::FilterSpec::<f64>::default_for(name)
        .build()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let PySamples { samples, q, st } = s;
    py.detach(|| std::hint::black_box(f.update_batch(samples, q, st)));
    Ok(())
}

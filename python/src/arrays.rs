//! NumPy in and out: shape checks with a clear `ValueError`, rows of 3-vectors and quaternions.

use attitude::filter::ImuSample;
use attitude::rotation::{quat_to_wxyz, try_quat_from_wxyz};
use attitude::{Quat, Real, Vec3};
use numpy::ndarray::{Array1, Array2, ArrayViewD};
use numpy::{AllowTypeChange, Element, IntoPyArray, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::borrow::Cow;

/// A float the package computes in (`f32` or `f64`).
pub trait Float:
    Real + Element + Send + Sync + serde::Serialize + serde::de::DeserializeOwned
{
    /// Radians to degrees in this precision: `f32::to_degrees` / `f64::to_degrees`, the
    /// conversion the CLI's `sigma_*_deg` columns use (so float64 results equal them bit for bit).
    fn to_deg(self) -> Self;
}
impl Float for f32 {
    fn to_deg(self) -> Self {
        self.to_degrees()
    }
}
impl Float for f64 {
    fn to_deg(self) -> Self {
        self.to_degrees()
    }
}

/// An input array converted to `T` (zero-copy when it already is a `T` array).
pub type In<'py, T> = PyArrayLikeDyn<'py, T, AllowTypeChange>;

fn shape_str(s: &[usize]) -> String {
    let inner: Vec<String> = s.iter().map(|d| d.to_string()).collect();
    if inner.len() == 1 {
        format!("({},)", inner[0])
    } else {
        format!("({})", inner.join(", "))
    }
}

/// The rows of an `(N, width)` array, or of a single `(width,)` row (then `single` is true).
pub struct Rows<T> {
    /// The values, row-major.
    pub data: Vec<T>,
    /// The input was one row of shape `(width,)`.
    pub single: bool,
}

/// Reads `a` as rows of `width` values: shape `(N, width)`, or `(width,)` when `allow_single`.
pub fn rows<T: Float>(
    name: &str,
    a: &ArrayViewD<'_, T>,
    width: usize,
    allow_single: bool,
) -> PyResult<Rows<T>> {
    let s = a.shape();
    let single = allow_single && s == [width];
    if !(single || (s.len() == 2 && s[1] == width)) {
        let want = if allow_single {
            format!("({width},) or (N, {width})")
        } else {
            format!("(N, {width})")
        };
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {want}, got {}",
            shape_str(s)
        )));
    }
    let data: Vec<T> = match a.as_slice() {
        Some(sl) => sl.to_vec(),
        None => a.iter().copied().collect(),
    };
    Ok(Rows { data, single })
}

/// `(N, 3)` rows as vectors.
pub fn vec3_rows<T: Float>(name: &str, a: &In<'_, T>) -> PyResult<Vec<Vec3<T>>> {
    let r = rows(name, &a.as_array(), 3, false)?;
    Ok(r.data
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect())
}

/// Checks that an optional `(N, 3)` array has `n` rows.
pub fn opt_vec3_rows<T: Float>(
    name: &str,
    a: Option<&In<'_, T>>,
    n: usize,
) -> PyResult<Option<Vec<Vec3<T>>>> {
    let Some(a) = a else { return Ok(None) };
    let v = vec3_rows(name, a)?;
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} has {} rows but gyr has {n}",
            v.len()
        )));
    }
    Ok(Some(v))
}

/// A time step: one float for every sample, or one per sample (`(N,)`).
pub enum Dt<'py, T: Float> {
    /// The same `dt` for every sample, s.
    Scalar(f64),
    /// One `dt` per sample, s.
    Array(In<'py, T>),
}

impl<'py, T: Float> FromPyObject<'py> for Dt<'py, T>
where
    Vec<T>: FromPyObject<'py>,
{
    fn extract_bound(ob: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(x) = ob.extract::<f64>() {
            return Ok(Dt::Scalar(x));
        }
        ob.extract::<In<'py, T>>().map(Dt::Array).map_err(|_| {
            PyValueError::new_err("dt must be a float or an array of shape (N,), in seconds")
        })
    }
}

impl<T: Float> Dt<'_, T> {
    /// The per-sample time steps for `n` samples.
    pub fn per_sample(&self, n: usize) -> PyResult<Vec<T>> {
        match self {
            Dt::Scalar(x) => Ok(vec![T::lit(*x); n]),
            Dt::Array(a) => {
                let v = a.as_array();
                if v.shape() != [n] {
                    return Err(PyValueError::new_err(format!(
                        "dt must be a float or an array of shape ({n},), got shape {}",
                        shape_str(v.shape())
                    )));
                }
                Ok(match v.as_slice() {
                    Some(sl) => sl.to_vec(),
                    None => v.iter().copied().collect(),
                })
            }
        }
    }

    /// The time steps for `n` samples without copying a contiguous array: `(scalar, None)` or
    /// `(_, Some(per-sample slice))`.
    pub fn view(&self, n: usize) -> PyResult<(T, Option<Cow<'_, [T]>>)> {
        match self {
            Dt::Scalar(x) => Ok((T::lit(*x), None)),
            Dt::Array(a) => {
                if a.as_array().shape() == [n] {
                    if let Ok(sl) = a.as_slice() {
                        return Ok((T::zero(), Some(Cow::Borrowed(sl))));
                    }
                }
                Ok((T::zero(), Some(Cow::Owned(self.per_sample(n)?))))
            }
        }
    }
}

/// The values of an `(N, 3)` array, row-major, without a copy when it is contiguous; `n`: the
/// rows it must have.
pub fn flat3<'a, T: Float>(
    name: &str,
    a: &'a In<'_, T>,
    n: Option<usize>,
) -> PyResult<Cow<'a, [T]>> {
    let v = a.as_array();
    let s = v.shape();
    if !(s.len() == 2 && s[1] == 3) {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (N, 3), got {}",
            shape_str(s)
        )));
    }
    if let Some(n) = n {
        if s[0] != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {} rows but gyr has {n}",
                s[0]
            )));
        }
    }
    Ok(match a.as_slice() {
        Ok(sl) => Cow::Borrowed(sl),
        Err(_) => Cow::Owned(v.iter().copied().collect()),
    })
}

/// Filter samples from `gyr` `(N, 3)` rad/s, `acc` `(N, 3)` m/s² (optional), `mag` `(N, 3)`
/// (optional; NaN rows where there is no sample) and `dt` (float or `(N,)`), s.
pub fn imu_samples<T: Float>(
    gyr: &In<'_, T>,
    acc: Option<&In<'_, T>>,
    mag: Option<&In<'_, T>>,
    dt: &Dt<'_, T>,
) -> PyResult<Vec<ImuSample<T>>> {
    let gyr = vec3_rows("gyr", gyr)?;
    let n = gyr.len();
    let acc = opt_vec3_rows("acc", acc, n)?;
    let mag = opt_vec3_rows("mag", mag, n)?;
    let dt = dt.per_sample(n)?;
    Ok((0..n)
        .map(|k| ImuSample {
            dt_s: dt[k],
            gyr_rad_s: gyr[k],
            acc_m_s2: acc.as_ref().map(|a| a[k]),
            mag: mag.as_ref().map(|m| m[k]),
        })
        .collect())
}

/// Three floats from any sequence (one sample's vector).
pub fn vec3_of<T: Float>(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec3<T>> {
    // Fast path: a float64 NumPy row (what a loop over an (N, 3) array yields), read in place.
    if let Ok(a) = v.downcast::<numpy::PyArray1<f64>>() {
        if let Ok(r) = numpy::PyArrayMethods::try_readonly(a) {
            if let Ok(&[x, y, z]) = r.as_slice() {
                return Ok(Vec3::new(T::lit(x), T::lit(y), T::lit(z)));
            }
        }
    }
    let a: [f64; 3] = v
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a sequence of 3 floats")))?;
    Ok(Vec3::new(T::lit(a[0]), T::lit(a[1]), T::lit(a[2])))
}

/// Quaternions as an `(N, 4)` (or `(4,)` when `single`) array, `w, x, y, z`.
pub fn quats_out<'py, T: Float>(py: Python<'py>, q: &[Quat<T>], single: bool) -> Bound<'py, PyAny> {
    let flat: Vec<T> = q.iter().flat_map(quat_to_wxyz).collect();
    out_rows(py, flat, 4, single)
}

/// Rows of `width` values as an `(N, width)` (or `(width,)` when `single`) array.
pub fn out_rows<T: Float>(
    py: Python<'_>,
    flat: Vec<T>,
    width: usize,
    single: bool,
) -> Bound<'_, PyAny> {
    if single {
        Array1::from_vec(flat).into_pyarray(py).into_any()
    } else {
        let n = flat.len() / width;
        // The length is n·width by construction.
        match Array2::from_shape_vec((n, width), flat) {
            Ok(a) => a.into_pyarray(py).into_any(),
            Err(_) => Array1::<T>::zeros(0).into_pyarray(py).into_any(),
        }
    }
}

/// `w, x, y, z` rows as unit quaternions (each normalized; `None` for a non-finite or near-zero
/// row, as the CLI's readers do).
pub fn quat_rows<T: Float>(name: &str, a: &In<'_, T>) -> PyResult<(Vec<Option<Quat<T>>>, bool)> {
    let r = rows(name, &a.as_array(), 4, true)?;
    let q = r
        .data
        .chunks_exact(4)
        .map(|c| try_quat_from_wxyz([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok((q, r.single))
}

/// `w, x, y, z` rows that must all be valid quaternions.
pub fn valid_quat_rows<T: Float>(name: &str, a: &In<'_, T>) -> PyResult<(Vec<Quat<T>>, bool)> {
    let (q, single) = quat_rows(name, a)?;
    let mut out = Vec::with_capacity(q.len());
    for (i, x) in q.into_iter().enumerate() {
        out.push(x.ok_or_else(|| {
            PyValueError::new_err(format!(
                "{name}: row {i} is not a quaternion (non-finite or zero)"
            ))
        })?);
    }
    Ok((out, single))
}

/// Like [`quat_rows`], but a row whose squared norm is 1 to within 8 ulp is taken as it is
/// (normalizing a unit quaternion again can change its last bit).
pub fn quat_rows_unit_kept<T: Float>(
    name: &str,
    a: &In<'_, T>,
) -> PyResult<(Vec<Option<Quat<T>>>, bool)> {
    let r = rows(name, &a.as_array(), 4, true)?;
    let tol = T::lit(8.0) * T::eps();
    let q = r
        .data
        .chunks_exact(4)
        .map(|c| {
            let n2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3];
            if (n2 - T::one()).abs() <= tol {
                Some(Quat::new_unchecked(attitude::nalgebra::Quaternion::new(
                    c[0], c[1], c[2], c[3],
                )))
            } else {
                try_quat_from_wxyz([c[0], c[1], c[2], c[3]])
            }
        })
        .collect();
    Ok((q, r.single))
}

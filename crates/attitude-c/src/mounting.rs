//! The sensor mounting of `attitude::rotation::mounting` (the CLI's `--imu-rotation` /
//! `--mag-rotation`, docs/mounting.md) for C: parse a name (`+Y-X+Z`, one of the 24 right-angle
//! alignments) or `roll,pitch,yaw` in degrees once, then turn each sensor vector into the body's
//! axes, `v_body = C_body_sensor · v_sensor`, before `*_update`.

use core::ffi::{c_char, CStr};

use attitude::rotation::mounting::{AxisAlignment, Mounting};
use attitude::{Mat3, Real, Vec3};

use crate::api::{ATT_ERR_MOUNTING, ATT_ERR_NULL, ATT_ERR_VALUE, ATT_OK};
use crate::object::{read_n, write_n};

/// How a sensor sits in the body (filled by `att_mounting_parse` or `att_mounting_from_axes`).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct AttMounting {
    /// 1: a right-angle alignment, applied exactly (`v_body[i] = ±v_sensor[axis[i]]`, no
    /// rounding); 0: a rotation, applied as `c_body_sensor · v_sensor`.
    pub aligned: i32,
    /// For body axis `i`: the sensor axis (0 = x, 1 = y, 2 = z) it points along (alignment).
    pub axis: [u8; 3],
    /// For body axis `i`: 1 when it points along the negative sensor axis (alignment).
    pub negative: [u8; 3],
    /// `C_body_sensor`, row-major (both kinds; the alignment's entries are 0 and ±1).
    pub c_body_sensor: [f64; 9],
}

fn to_c(m: &Mounting<f64>) -> AttMounting {
    let c = m.matrix();
    let mut out = AttMounting {
        aligned: 0,
        axis: [0, 1, 2],
        negative: [0; 3],
        c_body_sensor: [0.0; 9],
    };
    for i in 0..3 {
        for j in 0..3 {
            out.c_body_sensor[3 * i + j] = c[(i, j)];
        }
    }
    if let Mounting::Aligned(a) = m {
        out.aligned = 1;
        for i in 0..3 {
            let (k, neg) = a.body_axis(i);
            out.axis[i] = k as u8;
            out.negative[i] = neg as u8;
        }
    }
    out
}

/// The mounting of a C value, checked (an alignment must be one of the 24, a matrix finite).
fn from_c(m: &AttMounting) -> Result<Mounting<f64>, i32> {
    let c = Mat3::from_fn(|i, j| m.c_body_sensor[3 * i + j]);
    match m.aligned {
        1 => {
            let mut a = Mat3::<f64>::zeros();
            for i in 0..3 {
                let k = m.axis[i] as usize;
                if k > 2 || m.negative[i] > 1 {
                    return Err(ATT_ERR_VALUE);
                }
                a[(i, k)] = if m.negative[i] == 1 { -1.0 } else { 1.0 };
            }
            AxisAlignment::from_matrix(&a)
                .map(Mounting::Aligned)
                .map_err(|_| ATT_ERR_VALUE)
        }
        0 if m.c_body_sensor.iter().all(|x| x.is_finite()) => Ok(Mounting::Rotated {
            roll_pitch_yaw_deg: [f64::NAN; 3],
            c_body_sensor: c,
        }),
        _ => Err(ATT_ERR_VALUE),
    }
}

/// Parses a mounting: where body x, y, z point in the sensor's axes (`"+Y-X+Z"`: body x =
/// sensor +Y, body y = sensor −X, body z = sensor +Z; any of the 24 names of docs/mounting.md),
/// or `"roll,pitch,yaw"` in degrees (the sensor frame in the body, `C_body_sensor =
/// Rz(ψ)·Ry(θ)·Rx(φ)`; multiples of 90° give the exact alignment). `text` is a NUL-terminated
/// string. Returns `ATT_OK`, `ATT_ERR_NULL`, or `ATT_ERR_MOUNTING` (`*out` unchanged).
#[no_mangle]
pub unsafe extern "C" fn att_mounting_parse(text: *const c_char, out: *mut AttMounting) -> i32 {
    if text.is_null() || out.is_null() {
        return ATT_ERR_NULL;
    }
    let Ok(s) = CStr::from_ptr(text).to_str() else {
        return ATT_ERR_MOUNTING;
    };
    match Mounting::<f64>::parse(s) {
        Ok(m) => {
            out.write_unaligned(to_c(&m));
            ATT_OK
        }
        Err(_) => ATT_ERR_MOUNTING,
    }
}

unsafe fn apply<T: Real>(m: *const AttMounting, v_sensor: *const T, v_body: *mut T) -> i32 {
    if m.is_null() || v_body.is_null() {
        return ATT_ERR_NULL;
    }
    let v = match read_n::<T, 3>(v_sensor) {
        Ok(v) => Vec3::from(v),
        Err(e) => return e,
    };
    let w = match from_c(&m.read_unaligned()) {
        Ok(Mounting::Aligned(a)) => a.apply(&v),
        Ok(Mounting::Rotated { c_body_sensor, .. }) => c_body_sensor.map(T::lit) * v,
        Err(e) => return e,
    };
    write_n::<T, 3>(v_body, [w[0], w[1], w[2]])
}

/// `v_body = C_body_sensor · v_sensor` in double precision (exact for an alignment: each
/// component is ± one input component). `v_sensor` and `v_body` may be the same array.
/// Returns `ATT_OK`, `ATT_ERR_NULL`, or `ATT_ERR_VALUE` (a mounting not made by
/// `att_mounting_parse`: an alignment that is not one of the 24, a non-finite matrix).
#[no_mangle]
pub unsafe extern "C" fn att_mounting_apply_f64(
    mounting: *const AttMounting,
    v_sensor: *const f64,
    v_body: *mut f64,
) -> i32 {
    apply(mounting, v_sensor, v_body)
}

/// `v_body = C_body_sensor · v_sensor` in single precision (a rotation's matrix rounded to
/// float first); as `att_mounting_apply_f64`.
#[no_mangle]
pub unsafe extern "C" fn att_mounting_apply_f32(
    mounting: *const AttMounting,
    v_sensor: *const f32,
    v_body: *mut f32,
) -> i32 {
    apply(mounting, v_sensor, v_body)
}

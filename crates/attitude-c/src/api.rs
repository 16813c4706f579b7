//! The functions, constants and object types of `include/attitude.h`.
//!
//! Each filter function is a one-line call into the generic bodies of `object.rs`; cbindgen reads
//! this file, so the items here are plain (non-generic, non-macro) `extern "C"` functions.

use attitude::filter::madgwick::Madgwick;
use attitude::filter::mahony::Mahony;
use attitude::filter::robust::Robust;
use attitude::filter::Status;
use attitude::kinematics::{AttitudeUpdate, ConingFamily, GyroInterval, Integrator, Method};
use attitude::rotation::quat_to_wxyz;
use attitude::{Real, Vec3};

use crate::object::{self, code, get, get_mut, put, read_quat, write_n, Storage};
use crate::settings::*;

/// Success.
pub const ATT_OK: i32 = 0;
/// A required pointer was `NULL`.
pub const ATT_ERR_NULL: i32 = -1;
/// A setting is out of its documented range (the object was not initialized).
pub const ATT_ERR_PARAM: i32 = -2;
/// The object was never initialized by its `*_init` (or belongs to another filter/precision).
pub const ATT_ERR_NOT_INITIALIZED: i32 = -3;
/// The object is not aligned to `ATT_OBJECT_ALIGN` bytes.
pub const ATT_ERR_ALIGNMENT: i32 = -4;
/// The buffer is shorter than the saved state (`ATT_*_STATE_SIZE`).
pub const ATT_ERR_BUFFER_TOO_SMALL: i32 = -5;
/// The bytes are not a valid saved state of this filter, precision and format version.
pub const ATT_ERR_STATE: i32 = -6;
/// A value is not finite or out of range (e.g. a zero quaternion).
pub const ATT_ERR_VALUE: i32 = -7;
/// A kinematics update failed: wrong number of intervals, non-finite data or `dt <= 0`, or the
/// Euler-angle equation reached its singularity (pitch ±90°); the attitude is unchanged.
pub const ATT_ERR_UPDATE: i32 = -8;
/// `att_mounting_parse`: the text is not a mounting (not three signed axes nor `roll,pitch,yaw`,
/// an axis named twice, a mirror image such as `+X+Y-Z`, or an angle that is not finite).
pub const ATT_ERR_MOUNTING: i32 = -9;

/// Status bit: the gyro propagated the attitude.
pub const ATT_STATUS_GYR_USED: i32 = 1 << 0;
/// Status bit: the accelerometer corrected the attitude.
pub const ATT_STATUS_ACC_USED: i32 = 1 << 1;
/// Status bit: the magnetometer corrected the heading.
pub const ATT_STATUS_MAG_USED: i32 = 1 << 2;
/// Status bit: gyro NaN/infinite, not used for this sample: the robust filter extrapolates the
/// last valid rate, Mahony and Madgwick hold the attitude.
pub const ATT_STATUS_GYR_INVALID: i32 = 1 << 3;
/// Status bit: accelerometer NaN/infinite, skipped.
pub const ATT_STATUS_ACC_INVALID: i32 = 1 << 4;
/// Status bit: accelerometer (near) zero, skipped.
pub const ATT_STATUS_ACC_ZERO: i32 = 1 << 5;
/// Status bit: accelerometer rejected as linear acceleration: its norm too far from gravity
/// (`acc_rejection_m_s2`, off by default), or, in the robust filter, the accelerometer gate
/// (sustained linear acceleration the gyro does not confirm; `acc_gate`, on by default).
pub const ATT_STATUS_ACC_REJECTED: i32 = 1 << 6;
/// Status bit: magnetometer NaN/infinite, skipped.
pub const ATT_STATUS_MAG_INVALID: i32 = 1 << 7;
/// Status bit: magnetometer (near) zero or parallel to gravity, skipped.
pub const ATT_STATUS_MAG_ZERO: i32 = 1 << 8;
/// Status bit: magnetometer judged disturbed, rejected.
pub const ATT_STATUS_MAG_REJECTED: i32 = 1 << 9;
/// Status bit: `dt` NaN, below 1 µs or above the largest step (1 s; the robust filter's
/// `max_dt_s`): the whole sample rejected, state unchanged.
pub const ATT_STATUS_DT_INVALID: i32 = 1 << 10;
/// Status bit: this sample initialized the attitude.
pub const ATT_STATUS_INITIALIZED: i32 = 1 << 11;
/// Status bit: rest detected (gyro and accelerometer steady; the robust filter learns the gyro
/// bias then). Set by the robust filter only.
pub const ATT_STATUS_REST: i32 = 1 << 12;
/// Status bit: gyro reading at or beyond its full scale: the rate is unknown, the last valid
/// rate is extrapolated and a recovery starts (`ATT_STATUS_RECOVERING`).
pub const ATT_STATUS_GYR_SATURATED: i32 = 1 << 13;
/// Status bit: accelerometer (or magnetometer) reading at or beyond its full scale: not used.
pub const ATT_STATUS_ACC_SATURATED: i32 = 1 << 14;
/// Status bit: recovering from an event that made the attitude uncertain (a clipped gyro, a
/// data gap): the accelerometer and magnetometer correct with raised gains.
pub const ATT_STATUS_RECOVERING: i32 = 1 << 15;

// The status bits are the core's `Status` flags (checked at compile time; literals so that
// cbindgen can write them).
const _: () = {
    assert!(ATT_STATUS_GYR_USED == Status::GYR_USED.0 as i32);
    assert!(ATT_STATUS_ACC_USED == Status::ACC_USED.0 as i32);
    assert!(ATT_STATUS_MAG_USED == Status::MAG_USED.0 as i32);
    assert!(ATT_STATUS_GYR_INVALID == Status::GYR_INVALID.0 as i32);
    assert!(ATT_STATUS_ACC_INVALID == Status::ACC_INVALID.0 as i32);
    assert!(ATT_STATUS_ACC_ZERO == Status::ACC_ZERO.0 as i32);
    assert!(ATT_STATUS_ACC_REJECTED == Status::ACC_REJECTED.0 as i32);
    assert!(ATT_STATUS_MAG_INVALID == Status::MAG_INVALID.0 as i32);
    assert!(ATT_STATUS_MAG_ZERO == Status::MAG_ZERO.0 as i32);
    assert!(ATT_STATUS_MAG_REJECTED == Status::MAG_REJECTED.0 as i32);
    assert!(ATT_STATUS_DT_INVALID == Status::DT_INVALID.0 as i32);
    assert!(ATT_STATUS_INITIALIZED == Status::INITIALIZED.0 as i32);
    assert!(ATT_STATUS_REST == Status::REST.0 as i32);
    assert!(ATT_STATUS_GYR_SATURATED == Status::GYR_SATURATED.0 as i32);
    assert!(ATT_STATUS_ACC_SATURATED == Status::ACC_SATURATED.0 as i32);
    assert!(ATT_STATUS_RECOVERING == Status::RECOVERING.0 as i32);
};

/// Alignment of every object type, bytes (they are arrays of `uint64_t`).
pub const ATT_OBJECT_ALIGN: usize = 8;
/// Version of the saved-state byte format (bytes 4-5 of a saved state, little-endian).
pub const ATT_STATE_VERSION: u16 = 7;

/// Size of `AttRobustF32`, bytes.
pub const ATT_ROBUST_F32_SIZE: usize = 1408;
/// Size of `AttRobustF64`, bytes.
pub const ATT_ROBUST_F64_SIZE: usize = 2688;
/// Size of `AttMahonyF32`, bytes.
pub const ATT_MAHONY_F32_SIZE: usize = 192;
/// Size of `AttMahonyF64`, bytes.
pub const ATT_MAHONY_F64_SIZE: usize = 352;
/// Size of `AttMadgwickF32`, bytes.
pub const ATT_MADGWICK_F32_SIZE: usize = 160;
/// Size of `AttMadgwickF64`, bytes.
pub const ATT_MADGWICK_F64_SIZE: usize = 288;
/// Size of `AttIntegratorF32`, bytes.
pub const ATT_INTEGRATOR_F32_SIZE: usize = 256;
/// Size of `AttIntegratorF64`, bytes.
pub const ATT_INTEGRATOR_F64_SIZE: usize = 256;

/// Bytes of a saved `AttRobustF32` state.
pub const ATT_ROBUST_F32_STATE_SIZE: usize = 953;
/// Bytes of a saved `AttRobustF64` state.
pub const ATT_ROBUST_F64_STATE_SIZE: usize = 1833;
/// Bytes of a saved `AttMahonyF32` state.
pub const ATT_MAHONY_F32_STATE_SIZE: usize = 58;
/// Bytes of a saved `AttMahonyF64` state.
pub const ATT_MAHONY_F64_STATE_SIZE: usize = 106;
/// Bytes of a saved `AttMadgwickF32` state.
pub const ATT_MADGWICK_F32_STATE_SIZE: usize = 46;
/// Bytes of a saved `AttMadgwickF64` state.
pub const ATT_MADGWICK_F64_STATE_SIZE: usize = 82;

/// The robust filter, single precision (caller-allocated; initialize with `att_robust_f32_init`).
#[repr(C)]
pub struct AttRobustF32 {
    /// Opaque storage.
    pub opaque: [u64; 176],
}
/// The robust filter, double precision.
#[repr(C)]
pub struct AttRobustF64 {
    /// Opaque storage.
    pub opaque: [u64; 336],
}
/// Mahony's filter, single precision.
#[repr(C)]
pub struct AttMahonyF32 {
    /// Opaque storage.
    pub opaque: [u64; 24],
}
/// Mahony's filter, double precision.
#[repr(C)]
pub struct AttMahonyF64 {
    /// Opaque storage.
    pub opaque: [u64; 44],
}
/// Madgwick's filter, single precision.
#[repr(C)]
pub struct AttMadgwickF32 {
    /// Opaque storage.
    pub opaque: [u64; 20],
}
/// Madgwick's filter, double precision.
#[repr(C)]
pub struct AttMadgwickF64 {
    /// Opaque storage.
    pub opaque: [u64; 36],
}
/// A gyro-only attitude integrator (one of the attitude-update methods), single precision.
#[repr(C)]
pub struct AttIntegratorF32 {
    /// Opaque storage.
    pub opaque: [u64; 32],
}
/// A gyro-only attitude integrator, double precision.
#[repr(C)]
pub struct AttIntegratorF64 {
    /// Opaque storage.
    pub opaque: [u64; 32],
}

// The object types are exactly their size constants (the header declares both).
const _: () = {
    use core::mem::size_of;
    assert!(size_of::<AttRobustF32>() == ATT_ROBUST_F32_SIZE);
    assert!(size_of::<AttRobustF64>() == ATT_ROBUST_F64_SIZE);
    assert!(size_of::<AttMahonyF32>() == ATT_MAHONY_F32_SIZE);
    assert!(size_of::<AttMahonyF64>() == ATT_MAHONY_F64_SIZE);
    assert!(size_of::<AttMadgwickF32>() == ATT_MADGWICK_F32_SIZE);
    assert!(size_of::<AttMadgwickF64>() == ATT_MADGWICK_F64_SIZE);
    assert!(size_of::<AttIntegratorF32>() == ATT_INTEGRATOR_F32_SIZE);
    assert!(size_of::<AttIntegratorF64>() == ATT_INTEGRATOR_F64_SIZE);
};

unsafe fn fill<S: Copy>(out: *mut S, value: S) -> i32 {
    if out.is_null() {
        return ATT_ERR_NULL;
    }
    out.write_unaligned(value);
    ATT_OK
}

/// `*_init`: validates the settings (`make` gives `None` when they are refused), then places the
/// filter in the object.
unsafe fn init<S: Storage, C: Copy>(
    obj: *mut S,
    settings: *const C,
    make: impl FnOnce(&C) -> Option<S::Inner>,
) -> i32 {
    if obj.is_null() || settings.is_null() {
        return ATT_ERR_NULL;
    }
    let s = settings.read_unaligned();
    match make(&s) {
        Some(f) => put(obj, f),
        None => ATT_ERR_PARAM,
    }
}

/// Fills `*settings` with the defaults of the robust filter (float).
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_default_settings(
    settings: *mut AttRobustSettingsF32,
) -> i32 {
    fill(settings, default_robust::<f32>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_init(
    filter: *mut AttRobustF32,
    settings: *const AttRobustSettingsF32,
) -> i32 {
    init(filter, settings, |s| {
        robust_params(s).and_then(|p| Robust::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_update(
    filter: *mut AttRobustF32,
    gyr_rad_s: *const f32,
    acc_m_s2: *const f32,
    mag: *const f32,
    dt_s: f32,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_get_quaternion(
    filter: *const AttRobustF32,
    q_wxyz: *mut f32,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_get_euler(
    filter: *const AttRobustF32,
    rpy_rad: *mut f32,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_set_quaternion(
    filter: *mut AttRobustF32,
    q_wxyz: *const f32,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_robust_f32_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_reset(filter: *mut AttRobustF32) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_ROBUST_F32_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_save_state(
    filter: *const AttRobustF32,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_robust_f32_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_restore_state(
    filter: *mut AttRobustF32,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// Fills `*settings` with the defaults of the robust filter (double).
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_default_settings(
    settings: *mut AttRobustSettingsF64,
) -> i32 {
    fill(settings, default_robust::<f64>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_init(
    filter: *mut AttRobustF64,
    settings: *const AttRobustSettingsF64,
) -> i32 {
    init(filter, settings, |s| {
        robust_params(s).and_then(|p| Robust::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_update(
    filter: *mut AttRobustF64,
    gyr_rad_s: *const f64,
    acc_m_s2: *const f64,
    mag: *const f64,
    dt_s: f64,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_get_quaternion(
    filter: *const AttRobustF64,
    q_wxyz: *mut f64,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_get_euler(
    filter: *const AttRobustF64,
    rpy_rad: *mut f64,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_set_quaternion(
    filter: *mut AttRobustF64,
    q_wxyz: *const f64,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_robust_f64_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_reset(filter: *mut AttRobustF64) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_ROBUST_F64_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_save_state(
    filter: *const AttRobustF64,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_robust_f64_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_restore_state(
    filter: *mut AttRobustF64,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// Fills `*settings` with the defaults of the mahony filter (float).
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_default_settings(
    settings: *mut AttMahonySettingsF32,
) -> i32 {
    fill(settings, default_mahony::<f32>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_init(
    filter: *mut AttMahonyF32,
    settings: *const AttMahonySettingsF32,
) -> i32 {
    init(filter, settings, |s| {
        mahony_params(s).and_then(|p| Mahony::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_update(
    filter: *mut AttMahonyF32,
    gyr_rad_s: *const f32,
    acc_m_s2: *const f32,
    mag: *const f32,
    dt_s: f32,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_get_quaternion(
    filter: *const AttMahonyF32,
    q_wxyz: *mut f32,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_get_euler(
    filter: *const AttMahonyF32,
    rpy_rad: *mut f32,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_set_quaternion(
    filter: *mut AttMahonyF32,
    q_wxyz: *const f32,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_mahony_f32_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_reset(filter: *mut AttMahonyF32) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_MAHONY_F32_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_save_state(
    filter: *const AttMahonyF32,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_mahony_f32_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_restore_state(
    filter: *mut AttMahonyF32,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// Fills `*settings` with the defaults of the mahony filter (double).
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_default_settings(
    settings: *mut AttMahonySettingsF64,
) -> i32 {
    fill(settings, default_mahony::<f64>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_init(
    filter: *mut AttMahonyF64,
    settings: *const AttMahonySettingsF64,
) -> i32 {
    init(filter, settings, |s| {
        mahony_params(s).and_then(|p| Mahony::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_update(
    filter: *mut AttMahonyF64,
    gyr_rad_s: *const f64,
    acc_m_s2: *const f64,
    mag: *const f64,
    dt_s: f64,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_get_quaternion(
    filter: *const AttMahonyF64,
    q_wxyz: *mut f64,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_get_euler(
    filter: *const AttMahonyF64,
    rpy_rad: *mut f64,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_set_quaternion(
    filter: *mut AttMahonyF64,
    q_wxyz: *const f64,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_mahony_f64_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_reset(filter: *mut AttMahonyF64) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_MAHONY_F64_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_save_state(
    filter: *const AttMahonyF64,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_mahony_f64_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_restore_state(
    filter: *mut AttMahonyF64,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// Fills `*settings` with the defaults of the madgwick filter (float).
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_default_settings(
    settings: *mut AttMadgwickSettingsF32,
) -> i32 {
    fill(settings, default_madgwick::<f32>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_init(
    filter: *mut AttMadgwickF32,
    settings: *const AttMadgwickSettingsF32,
) -> i32 {
    init(filter, settings, |s| {
        madgwick_params(s).and_then(|p| Madgwick::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_update(
    filter: *mut AttMadgwickF32,
    gyr_rad_s: *const f32,
    acc_m_s2: *const f32,
    mag: *const f32,
    dt_s: f32,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_get_quaternion(
    filter: *const AttMadgwickF32,
    q_wxyz: *mut f32,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_get_euler(
    filter: *const AttMadgwickF32,
    rpy_rad: *mut f32,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_set_quaternion(
    filter: *mut AttMadgwickF32,
    q_wxyz: *const f32,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_madgwick_f32_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_reset(filter: *mut AttMadgwickF32) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_MADGWICK_F32_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_save_state(
    filter: *const AttMadgwickF32,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_madgwick_f32_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f32_restore_state(
    filter: *mut AttMadgwickF32,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// Fills `*settings` with the defaults of the madgwick filter (double).
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_default_settings(
    settings: *mut AttMadgwickSettingsF64,
) -> i32 {
    fill(settings, default_madgwick::<f64>())
}

/// Initializes `*filter` (any previous content is overwritten) after validating `*settings`:
/// `ATT_ERR_PARAM` (and `*filter` untouched) when a setting is out of range.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_init(
    filter: *mut AttMadgwickF64,
    settings: *const AttMadgwickSettingsF64,
) -> i32 {
    init(filter, settings, |s| {
        madgwick_params(s).and_then(|p| Madgwick::new(p).ok())
    })
}

/// One sample: gyro (required), accelerometer and magnetometer (`NULL` = no sample) and the time
/// since the previous sample. Returns the `ATT_STATUS_*` bits (`>= 0`) or a negative error.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_update(
    filter: *mut AttMadgwickF64,
    gyr_rad_s: *const f64,
    acc_m_s2: *const f64,
    mag: *const f64,
    dt_s: f64,
) -> i32 {
    object::update(filter, gyr_rad_s, acc_m_s2, mag, dt_s)
}

/// The attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_get_quaternion(
    filter: *const AttMadgwickF64,
    q_wxyz: *mut f64,
) -> i32 {
    object::quaternion(filter, q_wxyz)
}

/// The attitude as ZYX Euler angles `roll, pitch, yaw`, rad.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_get_euler(
    filter: *const AttMadgwickF64,
    rpy_rad: *mut f64,
) -> i32 {
    object::euler(filter, rpy_rad)
}

/// Sets the attitude from `w, x, y, z` (normalized here; `ATT_ERR_VALUE` when not finite or
/// near zero). The rest of the state (bias) is kept.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_set_quaternion(
    filter: *mut AttMadgwickF64,
    q_wxyz: *const f64,
) -> i32 {
    object::set_quaternion(filter, q_wxyz)
}

/// Back to the state right after `att_madgwick_f64_init` (settings kept).
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_reset(filter: *mut AttMadgwickF64) -> i32 {
    object::reset(filter)
}

/// Saves the state as `ATT_MADGWICK_F64_STATE_SIZE` plain bytes into `buf` (`len` bytes;
/// `ATT_ERR_BUFFER_TOO_SMALL` when shorter); `*written` (may be `NULL`) gets the byte count.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_save_state(
    filter: *const AttMadgwickF64,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> i32 {
    object::save(filter, buf, len, written)
}

/// Restores a state saved by `att_madgwick_f64_save_state` into an object initialized with the same
/// settings; the filter then continues bit for bit as the saved one. `ATT_ERR_STATE` (object
/// unchanged) when `buf` is not a valid saved state of this filter and precision.
#[no_mangle]
pub unsafe extern "C" fn att_madgwick_f64_restore_state(
    filter: *mut AttMadgwickF64,
    buf: *const u8,
    len: usize,
) -> i32 {
    object::restore(filter, buf, len)
}

/// The robust filter's gyro bias estimate (measured − true rate), body frame, rad/s.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_get_bias(
    filter: *const AttRobustF32,
    bias_rad_s: *mut f32,
) -> i32 {
    code(get(filter).map(|s| write_n(bias_rad_s, s.filter().bias_rad_s().into())))
}

/// The robust filter's gyro bias estimate, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_get_bias(
    filter: *const AttRobustF64,
    bias_rad_s: *mut f64,
) -> i32 {
    code(get(filter).map(|s| write_n(bias_rad_s, s.filter().bias_rad_s().into())))
}

/// Standard deviation of each component of the robust filter's bias estimate, rad/s.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_get_bias_std(
    filter: *const AttRobustF32,
    std_rad_s: *mut f32,
) -> i32 {
    code(get(filter).map(|s| write_n(std_rad_s, s.filter().bias_std_rad_s().into())))
}

/// Standard deviation of each component of the robust filter's bias estimate, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_get_bias_std(
    filter: *const AttRobustF64,
    std_rad_s: *mut f64,
) -> i32 {
    code(get(filter).map(|s| write_n(std_rad_s, s.filter().bias_std_rad_s().into())))
}

/// `*_get_sigma`: both outputs or neither (`ATT_ERR_NULL` when either pointer is null).
unsafe fn sigma<S, T>(obj: *const S, sigma_tilt_rad: *mut T, sigma_heading_rad: *mut T) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Robust<T>>,
{
    code(get(obj).map(|s| {
        if sigma_tilt_rad.is_null() || sigma_heading_rad.is_null() {
            return ATT_ERR_NULL;
        }
        let (tilt, heading) = s.filter().sigma_tilt_heading_rad();
        sigma_tilt_rad.write_unaligned(tilt);
        sigma_heading_rad.write_unaligned(heading);
        ATT_OK
    }))
}

/// The robust filter's 1σ uncertainty after the last update, in radians like every angle of
/// this API: `*sigma_tilt_rad` of the inclination (the RMS of the horizontal attitude error),
/// `*sigma_heading_rad` of the heading. They come from the filter's error-variance model
/// (docs/robust_filter.md, "Uncertainty"; the core's `Robust::sigma_tilt_heading_rad`): each
/// correction with gain `k` maps a variance `P` to `(1 − k)²·P + k²·R` (`R` the measurement's
/// noise variance per sample), and the gyro propagation adds its noise and bias variance, so
/// without a magnetometer (6D) the heading σ grows with time. These are the
/// `sigma_tilt_deg`, `sigma_heading_deg` columns of `attitude run`, in radians.
/// `ATT_ERR_NULL` (nothing written) when any pointer is `NULL`.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_get_sigma(
    filter: *const AttRobustF32,
    sigma_tilt_rad: *mut f32,
    sigma_heading_rad: *mut f32,
) -> i32 {
    sigma(filter, sigma_tilt_rad, sigma_heading_rad)
}

/// The robust filter's 1σ inclination and heading uncertainty, rad, double precision (see
/// `att_robust_f32_get_sigma`).
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_get_sigma(
    filter: *const AttRobustF64,
    sigma_tilt_rad: *mut f64,
    sigma_heading_rad: *mut f64,
) -> i32 {
    sigma(filter, sigma_tilt_rad, sigma_heading_rad)
}

/// Mahony's integral term: the gyro bias estimate, body frame, rad/s.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f32_get_bias(
    filter: *const AttMahonyF32,
    bias_rad_s: *mut f32,
) -> i32 {
    code(get(filter).map(|s| write_n(bias_rad_s, s.filter().gyr_bias_rad_s().into())))
}

/// Mahony's gyro bias estimate, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_mahony_f64_get_bias(
    filter: *const AttMahonyF64,
    bias_rad_s: *mut f64,
) -> i32 {
    code(get(filter).map(|s| write_n(bias_rad_s, s.filter().gyr_bias_rad_s().into())))
}

/// `att_integrator_*_init` method: first-order Runge-Kutta, not normalized (the tutorial's update).
pub const ATT_METHOD_RK1: u32 = 0;
/// Method: first-order Runge-Kutta, normalized after every step.
pub const ATT_METHOD_RK1_NORMALIZED: u32 = 1;
/// Method: second-order Runge-Kutta (Heun).
pub const ATT_METHOD_RK2: u32 = 2;
/// Method: fourth-order Runge-Kutta (two intervals per update).
pub const ATT_METHOD_RK4: u32 = 3;
/// Method: exponential map of the trapezoidal angle increment.
pub const ATT_METHOD_EXP: u32 = 4;
/// Method: Euler-angle differential equation (singular at pitch ±90°).
pub const ATT_METHOD_EULER_ANGLES: u32 = 5;
/// Method: direction-cosine-matrix differential equation.
pub const ATT_METHOD_DCM: u32 = 6;
/// Method: rotation vector with coning compensation, coning-optimal coefficients
/// (`samples` 1-4 intervals per update).
pub const ATT_METHOD_ROTVEC_OPTIMAL: u32 = 7;
/// Method: rotation vector, polynomial-fit coefficients (`samples` 3 or 4).
pub const ATT_METHOD_ROTVEC_POLY: u32 = 8;

/// Gyro data over one sample interval, body frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttGyroInterval<T> {
    /// Length of the interval, s (> 0).
    pub dt_s: T,
    /// Angular rate at the start of the interval, rad/s.
    pub w_start_rad_s: [T; 3],
    /// Angular rate at the end of the interval, rad/s.
    pub w_end_rad_s: [T; 3],
    /// `true`: `dtheta_rad` is the IMU's angle increment over the interval (used instead of the
    /// trapezoid of the rates).
    pub has_dtheta: bool,
    /// Angle increment ∫ω dt, rad (when `has_dtheta`).
    pub dtheta_rad: [T; 3],
}

/// A single-precision gyro interval.
pub type AttGyroIntervalF32 = AttGyroInterval<f32>;
/// A double-precision gyro interval.
pub type AttGyroIntervalF64 = AttGyroInterval<f64>;

fn method(code: u32, samples: u32) -> Option<Method> {
    let n = u8::try_from(samples).ok().filter(|n| (1..=4).contains(n));
    Some(match code {
        ATT_METHOD_RK1 => Method::Rk1,
        ATT_METHOD_RK1_NORMALIZED => Method::Rk1Normalized,
        ATT_METHOD_RK2 => Method::Rk2,
        ATT_METHOD_RK4 => Method::Rk4,
        ATT_METHOD_EXP => Method::Exp,
        ATT_METHOD_EULER_ANGLES => Method::EulerAngles,
        ATT_METHOD_DCM => Method::Dcm,
        ATT_METHOD_ROTVEC_OPTIMAL => Method::RotVec {
            samples: n?,
            family: ConingFamily::ConingOptimal,
        },
        ATT_METHOD_ROTVEC_POLY if n? >= 3 => Method::RotVec {
            samples: n?,
            family: ConingFamily::PolynomialFit,
        },
        _ => return None,
    })
}

unsafe fn integrator_init<S, T>(
    obj: *mut S,
    method_code: u32,
    samples: u32,
    q0_wxyz: *const T,
) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Integrator<T>>,
{
    let q0 = match read_quat(q0_wxyz) {
        Ok(q) => q,
        Err(e) => return e,
    };
    match method(method_code, samples).map(|m| Integrator::new(m, q0)) {
        Some(Ok(integrator)) => put(obj, integrator),
        _ => ATT_ERR_PARAM,
    }
}

/// The intervals (at most 4) in the core's form.
unsafe fn integrator_update<S, T>(
    obj: *mut S,
    intervals: *const AttGyroInterval<T>,
    n: usize,
) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Integrator<T>>,
{
    let slot = match get_mut(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    if intervals.is_null() {
        return ATT_ERR_NULL;
    }
    if n > 4 {
        return ATT_ERR_UPDATE;
    }
    let mut iv = [GyroInterval::from_rates(T::zero(), Vec3::zeros(), Vec3::zeros()); 4];
    for (k, dst) in iv.iter_mut().enumerate().take(n) {
        let c = intervals.add(k).read_unaligned();
        *dst = GyroInterval {
            dt_s: c.dt_s,
            w_start_rad_s: Vec3::from(c.w_start_rad_s),
            w_end_rad_s: Vec3::from(c.w_end_rad_s),
            dtheta_rad: c.has_dtheta.then(|| Vec3::from(c.dtheta_rad)),
        };
    }
    match iv.get(..n).map(|s| slot.filter_mut().update(s)) {
        Some(Ok(())) => ATT_OK,
        _ => ATT_ERR_UPDATE,
    }
}

unsafe fn integrator_quaternion<S, T>(obj: *const S, q_wxyz: *mut T) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Integrator<T>>,
{
    code(get(obj).map(|s| write_n(q_wxyz, quat_to_wxyz(&s.filter().attitude()))))
}

unsafe fn integrator_set_quaternion<S, T>(obj: *mut S, q_wxyz: *const T) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Integrator<T>>,
{
    code(get_mut(obj).and_then(|slot| {
        slot.filter_mut().set_attitude(&read_quat(q_wxyz)?);
        Ok(ATT_OK)
    }))
}

unsafe fn integrator_intervals<S, T>(obj: *const S) -> i32
where
    T: Real,
    S: Storage<T = T, Inner = Integrator<T>>,
{
    code(get(obj).map(|s| s.filter().intervals_per_update() as i32))
}

/// Initializes a gyro-only integrator: `method` is an `ATT_METHOD_*`, `samples` the intervals
/// per update of the rotation-vector methods (ignored by the others), `q0_wxyz` the start.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f32_init(
    obj: *mut AttIntegratorF32,
    method: u32,
    samples: u32,
    q0_wxyz: *const f32,
) -> i32 {
    integrator_init(obj, method, samples, q0_wxyz)
}

/// Initializes a gyro-only integrator, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f64_init(
    obj: *mut AttIntegratorF64,
    method: u32,
    samples: u32,
    q0_wxyz: *const f64,
) -> i32 {
    integrator_init(obj, method, samples, q0_wxyz)
}

/// How many consecutive intervals one `att_integrator_f32_update` consumes (or a negative error).
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f32_intervals_per_update(
    obj: *const AttIntegratorF32,
) -> i32 {
    integrator_intervals(obj)
}

/// How many consecutive intervals one `att_integrator_f64_update` consumes (or a negative error).
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f64_intervals_per_update(
    obj: *const AttIntegratorF64,
) -> i32 {
    integrator_intervals(obj)
}

/// Advances over `n` intervals (exactly `*_intervals_per_update`); `ATT_ERR_UPDATE` otherwise.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f32_update(
    obj: *mut AttIntegratorF32,
    intervals: *const AttGyroIntervalF32,
    n: usize,
) -> i32 {
    integrator_update(obj, intervals, n)
}

/// Advances over `n` intervals, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f64_update(
    obj: *mut AttIntegratorF64,
    intervals: *const AttGyroIntervalF64,
    n: usize,
) -> i32 {
    integrator_update(obj, intervals, n)
}

/// The integrated attitude `q_nav_body` as `w, x, y, z`.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f32_get_quaternion(
    obj: *const AttIntegratorF32,
    q_wxyz: *mut f32,
) -> i32 {
    integrator_quaternion(obj, q_wxyz)
}

/// The integrated attitude, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f64_get_quaternion(
    obj: *const AttIntegratorF64,
    q_wxyz: *mut f64,
) -> i32 {
    integrator_quaternion(obj, q_wxyz)
}

/// Sets the attitude (and clears the method's history).
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f32_set_quaternion(
    obj: *mut AttIntegratorF32,
    q_wxyz: *const f32,
) -> i32 {
    integrator_set_quaternion(obj, q_wxyz)
}

/// Sets the attitude, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_integrator_f64_set_quaternion(
    obj: *mut AttIntegratorF64,
    q_wxyz: *const f64,
) -> i32 {
    integrator_set_quaternion(obj, q_wxyz)
}

//! GNSS velocity and airspeed for the robust filter, fed as the receiver delivers them: a
//! caller-allocated `AttAidingF32` / `AttAidingF64` beside the filter's object, holding the
//! core's [`attitude::filter::aiding::Aiding`] stage and its clock.
//!
//! ```c
//! att_aiding_f32_init(&aid, 0.0f);                              // once
//! att_robust_f32_update_aided(&f, &aid, gyr, acc, mag, dt, &aid_status);  // every IMU sample
//! att_aiding_f32_push_gnss(&aid, age_s, vel_enu, sigma);        // when a fix arrives
//! att_aiding_f32_push_airspeed(&aid, age_s, tas);               // when airspeed arrives
//! ```
//!
//! `att_robust_*_update_aided` runs [`Aiding::update_robust`]: the filter's gyro step, the
//! stage's correction of the specific force (`f_body − C_nav_bodyᵀ·ā_nav`, the GNSS velocity's
//! mean acceleration matched at its time of validity; or the centripetal term `ω × (V, 0, 0)`
//! from the airspeed; the equations and their sources are in the core's `filter/aiding.rs`),
//! then the accelerometer and magnetometer steps. Before the first push it is the filter's own
//! update, the same bits as `att_robust_*_update` (tested in `tests/aiding.rs`).
//!
//! The clock: the stage's time is the sum of the `dt` of the samples given to
//! `att_robust_*_update_aided` (from 0 at `att_aiding_*_init`); a push's `age_s` is the age of
//! its measurement at the last such sample, i.e. its time of validity is that time minus `age_s`.
//! A GNSS receiver's age is its latency (PX4's `EKF2_GPS_DELAY`, about 0.1–0.2 s) plus the time
//! since the last IMU sample; passing the latency alone is off by less than one IMU interval.
//! The object is separate so that a filter without GNSS keeps its size; it is not part of the
//! filter's saved state (after `att_robust_*_restore_state`, `att_aiding_*_reset`).

use attitude::filter::aiding::{AidStatus, Aiding, AidingParams};
use attitude::filter::robust::Robust;
use attitude::filter::{ImuSample, Status};
use attitude::{Real, Vec3};

use crate::api::{AttRobustF32, AttRobustF64};
use crate::api::{ATT_ERR_PARAM, ATT_ERR_VALUE, ATT_OBJECT_ALIGN, ATT_OK};
use crate::object::{get_mut, put, read_n, Slot, Storage};

/// Size of `AttAidingF32`, bytes (5 768 used on x86-64, the core's 192-slot history; the rest
/// is room for the stage to grow without changing the header).
pub const ATT_AIDING_F32_SIZE: usize = 6144;
/// Size of `AttAidingF64`, bytes.
pub const ATT_AIDING_F64_SIZE: usize = 12288;

/// GNSS and airspeed aiding of the robust filter, single precision (caller-allocated;
/// initialize with `att_aiding_f32_init`).
#[repr(C)]
pub struct AttAidingF32 {
    /// Opaque storage.
    pub opaque: [u64; 768],
}
/// GNSS and airspeed aiding of the robust filter, double precision.
#[repr(C)]
pub struct AttAidingF64 {
    /// Opaque storage.
    pub opaque: [u64; 1536],
}

/// Aid status bit: the specific force was corrected with a GNSS reference.
pub const ATT_AID_GNSS_USED: i32 = 1 << 0;
/// Aid status bit: a GNSS fix was matched at its time of validity during this sample.
pub const ATT_AID_GNSS_UPDATE: i32 = 1 << 1;
/// Aid status bit: the centripetal term from airspeed was removed.
pub const ATT_AID_AIRSPEED_USED: i32 = 1 << 2;
/// Aid status bit: the GNSS reference is older than its maximum age (1 s): an outage.
pub const ATT_AID_GNSS_STALE: i32 = 1 << 3;
/// Aid status bit: a fix failed the jump gate and was not used.
pub const ATT_AID_GNSS_REJECTED: i32 = 1 << 4;
/// Aid status bit: after repeated rejections the GNSS history restarted from the current fix.
pub const ATT_AID_GNSS_RESET: i32 = 1 << 5;
/// Aid status bit: the online check says the GNSS delay (the ages given) is off.
pub const ATT_AID_GNSS_DELAY_SUSPECT: i32 = 1 << 6;
/// Aid status bit: a fix was non-finite or not later than the previous one: not used.
pub const ATT_AID_GNSS_INVALID: i32 = 1 << 7;
/// Aid status bit: a fix was older than the stage's history (about 1.9 s): not used.
pub const ATT_AID_GNSS_HISTORY_SHORT: i32 = 1 << 8;
/// Aid status bit: the first GNSS-corrected sample after an outage (the filter is re-levelled
/// when it is more than 3° off).
pub const ATT_AID_GNSS_RESUMED: i32 = 1 << 9;

const _: () = {
    assert!(ATT_AID_GNSS_USED == AidStatus::GNSS_USED.0 as i32);
    assert!(ATT_AID_GNSS_UPDATE == AidStatus::GNSS_UPDATE.0 as i32);
    assert!(ATT_AID_AIRSPEED_USED == AidStatus::AIRSPEED_USED.0 as i32);
    assert!(ATT_AID_GNSS_STALE == AidStatus::GNSS_STALE.0 as i32);
    assert!(ATT_AID_GNSS_REJECTED == AidStatus::GNSS_REJECTED.0 as i32);
    assert!(ATT_AID_GNSS_RESET == AidStatus::GNSS_RESET.0 as i32);
    assert!(ATT_AID_GNSS_DELAY_SUSPECT == AidStatus::GNSS_DELAY_SUSPECT.0 as i32);
    assert!(ATT_AID_GNSS_INVALID == AidStatus::GNSS_INVALID.0 as i32);
    assert!(ATT_AID_GNSS_HISTORY_SHORT == AidStatus::GNSS_HISTORY_SHORT.0 as i32);
    assert!(ATT_AID_GNSS_RESUMED == AidStatus::GNSS_RESUMED.0 as i32);
};

/// What lives in an `AttAiding*`: the stage and its clock.
pub(crate) struct Aided<T: Real> {
    aiding: Aiding<T>,
    /// The time of the last sample given to `att_robust_*_update_aided`, s (from 0).
    t_s: T,
}

impl Storage for AttAidingF32 {
    const KIND: u32 = 9;
    type T = f32;
    type Inner = Aided<f32>;
}
impl Storage for AttAidingF64 {
    const KIND: u32 = 10;
    type T = f64;
    type Inner = Aided<f64>;
}
const _: () = {
    use core::mem::{align_of, size_of};
    assert!(size_of::<Slot<Aided<f32>>>() <= size_of::<AttAidingF32>());
    assert!(size_of::<Slot<Aided<f64>>>() <= size_of::<AttAidingF64>());
    assert!(align_of::<Slot<Aided<f32>>>() <= ATT_OBJECT_ALIGN);
    assert!(align_of::<Slot<Aided<f64>>>() <= ATT_OBJECT_ALIGN);
    assert!(align_of::<AttAidingF32>() == ATT_OBJECT_ALIGN);
    assert!(align_of::<AttAidingF64>() == ATT_OBJECT_ALIGN);
    assert!(size_of::<AttAidingF32>() == ATT_AIDING_F32_SIZE);
    assert!(size_of::<AttAidingF64>() == ATT_AIDING_F64_SIZE);
};

unsafe fn init<A, T>(obj: *mut A, nav_from_enu_yaw_rad: T) -> i32
where
    T: Real,
    A: Storage<T = T, Inner = Aided<T>>,
{
    let p = AidingParams {
        nav_from_enu_yaw_rad,
        ..AidingParams::default()
    };
    match Aiding::new(p) {
        Ok(aiding) => put(
            obj,
            Aided {
                aiding,
                t_s: T::zero(),
            },
        ),
        Err(_) => ATT_ERR_PARAM,
    }
}

/// The time of validity of a measurement `age_s` old at the stage's clock, or `ATT_ERR_VALUE`.
fn valid_at<T: Real>(a: &Aided<T>, age_s: T) -> Result<T, i32> {
    if age_s.is_finite_val() && age_s >= T::zero() {
        Ok(a.t_s - age_s)
    } else {
        Err(ATT_ERR_VALUE)
    }
}

unsafe fn push_gnss<A, T>(obj: *mut A, age_s: T, vel_enu_m_s: *const T, sigma_m_s: T) -> i32
where
    T: Real,
    A: Storage<T = T, Inner = Aided<T>>,
{
    let slot = match get_mut(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let v = match read_n::<T, 3>(vel_enu_m_s) {
        Ok(v) => Vec3::from(v),
        Err(e) => return e,
    };
    let a = slot.filter_mut();
    match valid_at(a, age_s) {
        Ok(t) => {
            // A non-finite velocity is the stage's to flag (ATT_AID_GNSS_INVALID).
            a.aiding.push_gnss(t, &v, sigma_m_s);
            ATT_OK
        }
        Err(e) => e,
    }
}

unsafe fn push_airspeed<A, T>(obj: *mut A, age_s: T, airspeed_m_s: T) -> i32
where
    T: Real,
    A: Storage<T = T, Inner = Aided<T>>,
{
    let slot = match get_mut(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    if !(airspeed_m_s.is_finite_val() && airspeed_m_s >= T::zero()) {
        return ATT_ERR_VALUE;
    }
    let a = slot.filter_mut();
    match valid_at(a, age_s) {
        Ok(t) => {
            a.aiding.push_airspeed(t, airspeed_m_s);
            ATT_OK
        }
        Err(e) => e,
    }
}

unsafe fn reset<A, T>(obj: *mut A) -> i32
where
    T: Real,
    A: Storage<T = T, Inner = Aided<T>>,
{
    match get_mut(obj) {
        Ok(slot) => {
            let a = slot.filter_mut();
            a.aiding.reset();
            a.t_s = T::zero();
            ATT_OK
        }
        Err(e) => e,
    }
}

unsafe fn update_aided<R, A, T>(
    filter: *mut R,
    aiding: *mut A,
    gyr_rad_s: *const T,
    acc_m_s2: *const T,
    mag: *const T,
    dt_s: T,
    aid_status: *mut i32,
) -> i32
where
    T: Real,
    R: Storage<T = T, Inner = Robust<T>>,
    A: Storage<T = T, Inner = Aided<T>>,
{
    let f = match get_mut(filter) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let a = match get_mut(aiding) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let gyr = match read_n::<T, 3>(gyr_rad_s) {
        Ok(g) => Vec3::from(g),
        Err(e) => return e,
    };
    let opt = |p: *const T| read_n::<T, 3>(p).ok().map(Vec3::from);
    let sample = ImuSample {
        dt_s,
        gyr_rad_s: gyr,
        acc_m_s2: opt(acc_m_s2),
        mag: opt(mag),
    };
    let a = a.filter_mut();
    let t_s = a.t_s + dt_s;
    let (st, aid) = a.aiding.update_robust(f.filter_mut(), t_s, &sample);
    if !st.contains(Status::DT_INVALID) {
        a.t_s = t_s;
    }
    if !aid_status.is_null() {
        aid_status.write_unaligned(i32::from(aid.0));
    }
    i32::from(st.0)
}

/// Initializes `*aiding` (any previous content is overwritten): empty, its clock at 0.
/// `nav_from_enu_yaw_rad`: the yaw of the filter's navigation frame from ENU, rad — 0 when the
/// filter's heading is against true north (its `declination_rad` set), the declination (east
/// positive) when it is against magnetic north; the GNSS velocity (ENU) is turned by it.
/// `ATT_ERR_PARAM` when it is not finite.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f32_init(
    aiding: *mut AttAidingF32,
    nav_from_enu_yaw_rad: f32,
) -> i32 {
    init(aiding, nav_from_enu_yaw_rad)
}

/// A GNSS velocity fix as it arrives: `age_s` (≥ 0) before the last sample given to
/// `att_robust_f32_update_aided` (the receiver's latency), `vel_enu_m_s` east, north, up in m/s,
/// `sigma_m_s` its 1σ speed accuracy (≤ 0 or not finite: 0.1 m/s). `ATT_ERR_VALUE` for an age
/// that is negative or not finite; a non-finite velocity is flagged `ATT_AID_GNSS_INVALID` by
/// the next update.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f32_push_gnss(
    aiding: *mut AttAidingF32,
    age_s: f32,
    vel_enu_m_s: *const f32,
    sigma_m_s: f32,
) -> i32 {
    push_gnss(aiding, age_s, vel_enu_m_s, sigma_m_s)
}

/// A true-airspeed sample (along body x, m/s, ≥ 0), `age_s` (≥ 0) before the last sample given
/// to `att_robust_f32_update_aided`. `ATT_ERR_VALUE` for a bad value or age.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f32_push_airspeed(
    aiding: *mut AttAidingF32,
    age_s: f32,
    airspeed_m_s: f32,
) -> i32 {
    push_airspeed(aiding, age_s, airspeed_m_s)
}

/// Back to the state right after `att_aiding_f32_init` (its yaw kept; the clock at 0).
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f32_reset(aiding: *mut AttAidingF32) -> i32 {
    reset(aiding)
}

/// `att_robust_f32_update` with the aiding between its gyro and accelerometer steps: the same
/// arguments, the same `ATT_STATUS_*` return, and `*aid_status` (may be `NULL`) the
/// `ATT_AID_*` bits. Before any push the result is bit for bit `att_robust_f32_update`'s.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f32_update_aided(
    filter: *mut AttRobustF32,
    aiding: *mut AttAidingF32,
    gyr_rad_s: *const f32,
    acc_m_s2: *const f32,
    mag: *const f32,
    dt_s: f32,
    aid_status: *mut i32,
) -> i32 {
    update_aided(filter, aiding, gyr_rad_s, acc_m_s2, mag, dt_s, aid_status)
}

/// `att_aiding_f32_init`, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f64_init(
    aiding: *mut AttAidingF64,
    nav_from_enu_yaw_rad: f64,
) -> i32 {
    init(aiding, nav_from_enu_yaw_rad)
}

/// `att_aiding_f32_push_gnss`, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f64_push_gnss(
    aiding: *mut AttAidingF64,
    age_s: f64,
    vel_enu_m_s: *const f64,
    sigma_m_s: f64,
) -> i32 {
    push_gnss(aiding, age_s, vel_enu_m_s, sigma_m_s)
}

/// `att_aiding_f32_push_airspeed`, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f64_push_airspeed(
    aiding: *mut AttAidingF64,
    age_s: f64,
    airspeed_m_s: f64,
) -> i32 {
    push_airspeed(aiding, age_s, airspeed_m_s)
}

/// `att_aiding_f32_reset`, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_aiding_f64_reset(aiding: *mut AttAidingF64) -> i32 {
    reset(aiding)
}

/// `att_robust_f32_update_aided`, double precision.
#[no_mangle]
pub unsafe extern "C" fn att_robust_f64_update_aided(
    filter: *mut AttRobustF64,
    aiding: *mut AttAidingF64,
    gyr_rad_s: *const f64,
    acc_m_s2: *const f64,
    mag: *const f64,
    dt_s: f64,
    aid_status: *mut i32,
) -> i32 {
    update_aided(filter, aiding, gyr_rad_s, acc_m_s2, mag, dt_s, aid_status)
}

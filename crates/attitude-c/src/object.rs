//! The caller-allocated objects: how a filter lives inside an `AttXxx` storage array, and the
//! generic bodies of the C functions (the `extern "C"` functions in `api.rs` are one-line calls
//! into these, because cbindgen reads only plain, non-generic `extern "C"` items).

use core::mem::{align_of, size_of};
use core::ptr::addr_of;

use attitude::filter::madgwick::{Madgwick, MadgwickState};
use attitude::filter::mahony::{Mahony, MahonyState};
use attitude::filter::robust::{Robust, RobustState};
use attitude::filter::{ImuSample, OrientationFilter};
use attitude::kinematics::Integrator;
use attitude::rotation::{quat_to_wxyz, try_quat_from_wxyz, EulerZyx};
use attitude::{Quat, Real, Vec3};

use crate::api::*;
use crate::state::{self, SavedState};

/// Marks an initialized object ("ATT1"); anything else in the first word means "not initialized".
const MAGIC: u32 = 0x4154_5431;

/// The layout inside a storage array: a header the API checks on every call, then the filter.
#[repr(C)]
pub(crate) struct Slot<F> {
    magic: u32,
    kind: u32,
    filter: F,
}

impl<F> Slot<F> {
    pub(crate) fn filter(&self) -> &F {
        &self.filter
    }
    pub(crate) fn filter_mut(&mut self) -> &mut F {
        &mut self.filter
    }
}

/// A C object type and what it holds.
pub(crate) trait Storage {
    /// Distinguishes the object types (a Mahony object passed to a Robust function is refused).
    const KIND: u32;
    /// The scalar type of the filter.
    type T: state::Scalar;
    /// What lives in the storage.
    type Inner;
}

macro_rules! storage {
    ($obj:ty, $kind:expr, $t:ty, $inner:ty) => {
        impl Storage for $obj {
            const KIND: u32 = $kind;
            type T = $t;
            type Inner = $inner;
        }
        // The header's size constant must hold the filter on every target this is compiled for.
        const _: () = assert!(size_of::<Slot<$inner>>() <= size_of::<$obj>());
        const _: () = assert!(align_of::<Slot<$inner>>() <= ATT_OBJECT_ALIGN);
        const _: () = assert!(align_of::<$obj>() == ATT_OBJECT_ALIGN);
    };
}

storage!(AttRobustF32, 1, f32, Robust<f32>);
storage!(AttRobustF64, 2, f64, Robust<f64>);
storage!(AttMahonyF32, 3, f32, Mahony<f32>);
storage!(AttMahonyF64, 4, f64, Mahony<f64>);
storage!(AttMadgwickF32, 5, f32, Madgwick<f32>);
storage!(AttMadgwickF64, 6, f64, Madgwick<f64>);
storage!(AttIntegratorF32, 7, f32, Integrator<f32>);
storage!(AttIntegratorF64, 8, f64, Integrator<f64>);

/// The header of `obj` when it is non-null, aligned and initialized as a `S`.
unsafe fn check<S: Storage>(obj: *const S) -> Result<*const Slot<S::Inner>, i32> {
    if obj.is_null() {
        return Err(ATT_ERR_NULL);
    }
    if (obj as usize) % ATT_OBJECT_ALIGN != 0 {
        return Err(ATT_ERR_ALIGNMENT);
    }
    let slot = obj as *const Slot<S::Inner>;
    // Plain integer reads: any bit pattern the caller's memory holds is a valid u32.
    let (magic, kind) = (
        addr_of!((*slot).magic).read(),
        addr_of!((*slot).kind).read(),
    );
    if magic != MAGIC || kind != S::KIND {
        return Err(ATT_ERR_NOT_INITIALIZED);
    }
    Ok(slot)
}

pub(crate) unsafe fn get<'a, S: Storage>(obj: *const S) -> Result<&'a Slot<S::Inner>, i32> {
    check(obj).map(|s| &*s)
}

pub(crate) unsafe fn get_mut<'a, S: Storage>(obj: *mut S) -> Result<&'a mut Slot<S::Inner>, i32> {
    check(obj as *const S).map(|s| &mut *(s as *mut Slot<S::Inner>))
}

/// Writes a new object into `obj` (null and alignment checked; the old content is ignored).
pub(crate) unsafe fn put<S: Storage>(obj: *mut S, inner: S::Inner) -> i32 {
    if obj.is_null() {
        return ATT_ERR_NULL;
    }
    if (obj as usize) % ATT_OBJECT_ALIGN != 0 {
        return ATT_ERR_ALIGNMENT;
    }
    let slot = obj as *mut Slot<S::Inner>;
    slot.write(Slot {
        magic: MAGIC,
        kind: S::KIND,
        filter: inner,
    });
    ATT_OK
}

/// Turns `Result<i32, i32>` (both arms already C return values) into the C return value.
pub(crate) fn code(r: Result<i32, i32>) -> i32 {
    match r {
        Ok(c) | Err(c) => c,
    }
}

/// Reads `N` scalars from a C array (unaligned reads: any address the caller gives works).
pub(crate) unsafe fn read_n<T: Copy, const N: usize>(p: *const T) -> Result<[T; N], i32> {
    if p.is_null() {
        Err(ATT_ERR_NULL)
    } else {
        Ok((p as *const [T; N]).read_unaligned())
    }
}

/// Writes `N` scalars to a C array.
pub(crate) unsafe fn write_n<T: Copy, const N: usize>(p: *mut T, v: [T; N]) -> i32 {
    if p.is_null() {
        ATT_ERR_NULL
    } else {
        (p as *mut [T; N]).write_unaligned(v);
        ATT_OK
    }
}

unsafe fn opt_vec<T: Real>(p: *const T) -> Option<Vec3<T>> {
    read_n::<T, 3>(p).ok().map(Vec3::from)
}

/// The orientation filters behind the C objects, with their saved state.
pub(crate) trait CFilter<T: Real>: OrientationFilter<T> {
    type State: SavedState<T>;
    fn get_state(&self) -> Self::State;
    /// The core's `set_state` (the restore policy: `Err`, the filter unchanged, for a refused
    /// state).
    fn put_state(&mut self, s: Self::State) -> Result<(), attitude::StateError>;
}

impl<T: Real> CFilter<T> for Robust<T> {
    type State = RobustState<T>;
    fn get_state(&self) -> Self::State {
        self.state()
    }
    fn put_state(&mut self, s: Self::State) -> Result<(), attitude::StateError> {
        self.set_state(s)
    }
}

impl<T: Real> CFilter<T> for Mahony<T> {
    type State = MahonyState<T>;
    fn get_state(&self) -> Self::State {
        self.state()
    }
    fn put_state(&mut self, s: Self::State) -> Result<(), attitude::StateError> {
        self.set_state(s)
    }
}

impl<T: Real> CFilter<T> for Madgwick<T> {
    type State = MadgwickState<T>;
    fn get_state(&self) -> Self::State {
        self.state()
    }
    fn put_state(&mut self, s: Self::State) -> Result<(), attitude::StateError> {
        self.set_state(s)
    }
}

/// `*_update`: the status bits, or a negative code (null object or gyro: nothing changes).
pub(crate) unsafe fn update<S>(
    obj: *mut S,
    gyr_rad_s: *const S::T,
    acc_m_s2: *const S::T,
    mag: *const S::T,
    dt_s: S::T,
) -> i32
where
    S: Storage,
    S::Inner: CFilter<S::T>,
{
    let slot = match get_mut(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let gyr = match read_n::<S::T, 3>(gyr_rad_s) {
        Ok(g) => Vec3::from(g),
        Err(e) => return e,
    };
    let sample = ImuSample {
        dt_s,
        gyr_rad_s: gyr,
        acc_m_s2: opt_vec(acc_m_s2),
        mag: opt_vec(mag),
    };
    i32::from(slot.filter.update(&sample).0)
}

pub(crate) unsafe fn quaternion<S>(obj: *const S, q_wxyz: *mut S::T) -> i32
where
    S: Storage,
    S::Inner: OrientationFilter<S::T>,
{
    code(get(obj).map(|s| write_n(q_wxyz, quat_to_wxyz(&s.filter.attitude()))))
}

pub(crate) unsafe fn euler<S>(obj: *const S, rpy_rad: *mut S::T) -> i32
where
    S: Storage,
    S::Inner: OrientationFilter<S::T>,
{
    code(get(obj).map(|s| {
        let e = EulerZyx::from_quat(&s.filter.attitude());
        write_n(rpy_rad, [e.roll_rad, e.pitch_rad, e.yaw_rad])
    }))
}

/// A quaternion `w, x, y, z` from C, normalized: `ATT_ERR_NULL`, or `ATT_ERR_VALUE` when a
/// component is not finite or the norm is near zero.
pub(crate) unsafe fn read_quat<T: Real>(q_wxyz: *const T) -> Result<Quat<T>, i32> {
    try_quat_from_wxyz(read_n::<T, 4>(q_wxyz)?).ok_or(ATT_ERR_VALUE)
}

pub(crate) unsafe fn set_quaternion<S>(obj: *mut S, q_wxyz: *const S::T) -> i32
where
    S: Storage,
    S::Inner: OrientationFilter<S::T>,
{
    code(get_mut(obj).and_then(|slot| {
        slot.filter.set_attitude(&read_quat(q_wxyz)?);
        Ok(ATT_OK)
    }))
}

pub(crate) unsafe fn reset<S>(obj: *mut S) -> i32
where
    S: Storage,
    S::Inner: OrientationFilter<S::T>,
{
    code(get_mut(obj).map(|s| {
        s.filter.reset();
        ATT_OK
    }))
}

/// `*_save_state`: writes the state into `buf` (`len` bytes), the byte count into `*written`.
pub(crate) unsafe fn save<S>(obj: *const S, buf: *mut u8, len: usize, written: *mut usize) -> i32
where
    S: Storage,
    S::Inner: CFilter<S::T>,
{
    let slot = match get(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    if buf.is_null() {
        return ATT_ERR_NULL;
    }
    let out = core::slice::from_raw_parts_mut(buf, len);
    match state::save(&slot.filter.get_state(), S::KIND, out) {
        Ok(n) => {
            if !written.is_null() {
                written.write_unaligned(n);
            }
            ATT_OK
        }
        Err(e) => e,
    }
}

/// `*_restore_state`: the object continues exactly as the one that saved `buf` (its settings are
/// kept: a state is restored into an object initialized with the settings it was saved from).
/// A buffer that [`state::restore`] refuses (header, length, flags, a non-finite scalar, a
/// quaternion off unit), or a state the core's restore policy refuses, is `ATT_ERR_STATE` and
/// leaves the object unchanged.
pub(crate) unsafe fn restore<S>(obj: *mut S, buf: *const u8, len: usize) -> i32
where
    S: Storage,
    S::Inner: CFilter<S::T>,
{
    let slot = match get_mut(obj) {
        Ok(s) => s,
        Err(e) => return e,
    };
    if buf.is_null() {
        return ATT_ERR_NULL;
    }
    let bytes = core::slice::from_raw_parts(buf, len);
    let mut s = slot.filter.get_state();
    match state::restore(&mut s, S::KIND, bytes) {
        Ok(()) => match slot.filter.put_state(s) {
            Ok(()) => ATT_OK,
            Err(_) => ATT_ERR_STATE,
        },
        Err(e) => e,
    }
}

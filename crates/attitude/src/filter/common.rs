//! Building blocks shared by the filters: input validation, initialization from one
//! accelerometer (+ magnetometer) sample, the acceleration-rejection gate, the heading error, and
//! attitude propagation with a corrected rate.
//!
//! Everything here is allocation-free, never panics and never returns NaN: invalid input gives
//! `None` (or a flag), so a filter can skip that sensor for the sample.
//!
//! # Validation rules (Mahony, Madgwick and the bank)
//!
//! These are the rules of the complementary filters ([`super::complementary`]) and of
//! [`super::multi`]. [`Robust`](super::robust::Robust) applies the same `dt` rule with its own
//! bound ([`dt_is_valid_up_to`] `max_dt_s`), the same zero thresholds ([`ACC_ZERO_M_S2`] of the
//! specific force, [`MAG_MIN_HORIZONTAL`] of the field in the frame `E'`) and the same
//! acceleration gate, and adds plausibility bounds ([`RobustParams`](super::robust::RobustParams):
//! gyro norm `≤ max_gyr_rad_s`, accelerometer norm `≤ max_acc_m_s2`, else `*_INVALID`).
//!
//! | input | rejected when | flag | effect |
//! |---|---|---|---|
//! | `dt_s` | NaN, ±inf, `<` [`MIN_DT_S`] or `>` [`DT_MAX_S`] | `DT_INVALID` | whole sample ignored, state untouched |
//! | gyro | any component NaN/inf | `GYR_INVALID` | attitude held for this sample |
//! | acc | any component NaN/inf | `ACC_INVALID` | no tilt correction |
//! | acc | `‖a‖ <` [`ACC_ZERO_M_S2`] | `ACC_ZERO` | no tilt correction |
//! | acc | `|‖a‖ − g| > threshold` | `ACC_REJECTED` | no tilt correction (linear acceleration) |
//! | mag | any component NaN/inf | `MAG_INVALID` | no heading correction |
//! | mag | largest component `<` [`MAG_ZERO`] or horizontal part `<` [`MAG_MIN_HORIZONTAL`]·‖m‖ | `MAG_ZERO` | no heading correction |

use super::Status;
use crate::{Quat, Real, Vec3};
use nalgebra::Quaternion;

/// Largest accepted time step of Mahony, Madgwick and the bank, seconds (Robust's and the
/// smoother's is `RobustParams::max_dt_s`, default the same). A longer gap (a logging pause, a
/// wrapped timestamp) is not an integration step: the sample is rejected with
/// [`Status::DT_INVALID`].
pub const DT_MAX_S: f64 = 1.0;

/// Smallest accepted time step of every filter, seconds (no IMU samples at more than 1 MHz; a
/// shorter step is a duplicated or mis-stamped row).
pub const MIN_DT_S: f64 = 1e-6;

/// Accelerometer norms below this (m/s², about 0.01 g) count as zero, in every filter: free
/// fall or a dead sensor; the direction of so small a vector is the sensor's noise, not gravity.
pub const ACC_ZERO_M_S2: f64 = 0.1;

/// Magnetometer vectors whose largest component is below this (any unit) count as zero.
pub const MAG_ZERO: f64 = 1e-30;

/// A magnetometer reading whose horizontal part (in the navigation frame) is below this fraction
/// of its norm has no usable heading (the field is within 3° of the vertical: near a magnetic
/// pole, or a disturbance), in every filter: it is skipped with [`Status::MAG_ZERO`]. sin 3°.
pub const MAG_MIN_HORIZONTAL: f64 = 0.052;

/// `true` when `dt_s` is a usable time step of Mahony, Madgwick and the bank:
/// [`dt_is_valid_up_to`] `DT_MAX_S`.
///
/// ```
/// use attitude::filter::common::dt_is_valid;
/// assert!(dt_is_valid(0.01_f64));
/// assert!(!dt_is_valid(0.0_f64) && !dt_is_valid(f64::NAN) && !dt_is_valid(2.0_f64));
/// assert!(!dt_is_valid(1e-9_f64)); // below MIN_DT_S
/// ```
#[inline]
pub fn dt_is_valid<T: Real>(dt_s: T) -> bool {
    dt_is_valid_up_to(dt_s, T::lit(DT_MAX_S))
}

/// The one valid-`dt` rule of every filter and of the smoother: finite, `≥` [`MIN_DT_S`] and
/// `≤ max_dt_s` (a finite bound: [`DT_MAX_S`], or Robust's `max_dt_s`). Otherwise the sample is
/// `DT_INVALID`: ignored whole, the state untouched.
#[inline]
pub fn dt_is_valid_up_to<T: Real>(dt_s: T, max_dt_s: T) -> bool {
    // NaN fails both comparisons and +inf the second, so no separate finiteness test.
    dt_s >= T::lit(MIN_DT_S) && dt_s <= max_dt_s
}

/// `true` when every component is finite.
#[inline]
pub fn is_finite3<T: Real>(v: &Vec3<T>) -> bool {
    v.x.is_finite_val() && v.y.is_finite_val() && v.z.is_finite_val()
}

/// The direction and norm of `v`, computed without overflow or underflow (scaled by the largest
/// component first, so `1e30` and `1e-30` work in `f32` too). `None` for a non-finite or zero
/// vector. The norm may be `+inf` when the true norm exceeds the type's range.
///
/// ```
/// use attitude::{Vec3, filter::common::unit_and_norm};
/// let (u, n) = unit_and_norm(&Vec3::new(3.0e30_f32, 0.0, 4.0e30)).unwrap();
/// assert!((u - Vec3::new(0.6, 0.0, 0.8)).norm() < 1e-6 && (n - 5.0e30).abs() < 1e24);
/// assert!(unit_and_norm(&Vec3::<f64>::zeros()).is_none());
/// ```
#[inline]
pub fn unit_and_norm<T: Real>(v: &Vec3<T>) -> Option<(Vec3<T>, T)> {
    // Fast path: the squared norm is in a range where squaring neither overflows nor loses
    // precision to underflow (a NaN or an infinity fails the test), so `v/‖v‖` directly is
    // exact to rounding. One square root and one division.
    let n2 = v.x * v.x + v.y * v.y + v.z * v.z;
    if n2 >= T::lit(SAFE_NORM2_MIN) && n2 <= T::lit(SAFE_NORM2_MAX) {
        let n = n2.sqrt_ieee();
        let r = T::one() / n;
        return Some((Vec3::new(v.x * r, v.y * r, v.z * r), n));
    }
    unit_and_norm_scaled(v)
}

/// Squared norms in `[SAFE_NORM2_MIN, SAFE_NORM2_MAX]` are computed without overflow and without
/// significant underflow in `f32` and `f64` (`f32` normals reach 1.2e-38, its max is 3.4e38).
const SAFE_NORM2_MIN: f64 = 1e-20;
/// See [`SAFE_NORM2_MIN`].
const SAFE_NORM2_MAX: f64 = 1e20;

/// [`unit_and_norm`] by scaling with the largest component first (any finite input).
#[cold]
fn unit_and_norm_scaled<T: Real>(v: &Vec3<T>) -> Option<(Vec3<T>, T)> {
    if !is_finite3(v) {
        return None;
    }
    let m = v.x.abs().max(v.y.abs()).max(v.z.abs());
    if m <= T::zero() {
        return None;
    }
    let u = v / m;
    let n = u.norm(); // in [1, √3]
    let unit = u / n;
    if !is_finite3(&unit) {
        return None;
    }
    Some((unit, m * n))
}

/// A unit quaternion from `q` (any norm), robust to huge and tiny components; `None` when a
/// component is not finite or all are zero.
#[inline(always)]
pub fn try_unit_quat<T: Real>(q: &Quaternion<T>) -> Option<Quat<T>> {
    // Fast path (see `unit_and_norm`): one square root and one division.
    let n2 = q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k;
    if n2 >= T::lit(SAFE_NORM2_MIN) && n2 <= T::lit(SAFE_NORM2_MAX) {
        let r = T::one() / n2.sqrt_ieee();
        return Some(Quat::new_unchecked(Quaternion::new(
            q.w * r,
            q.i * r,
            q.j * r,
            q.k * r,
        )));
    }
    try_unit_quat_scaled(q)
}

/// [`try_unit_quat`] for a state being restored: a quaternion that is already unit to rounding
/// (`|‖q‖² − 1| ≤ 16ε`, as every attitude a filter produces is) is kept bit for bit, so that
/// `set_state(state())` is exact; anything else is normalized as by [`try_unit_quat`].
///
/// ```
/// use attitude::{Quat, nalgebra::Quaternion, filter::common::restored_unit_quat};
/// let q = Quat::new_normalize(Quaternion::new(0.3_f64, -0.2, 0.9, 0.1));
/// assert_eq!(restored_unit_quat(q.as_ref()).unwrap().coords, q.coords);
/// assert!(restored_unit_quat(&Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)).is_none());
/// ```
#[inline]
pub fn restored_unit_quat<T: Real>(q: &Quaternion<T>) -> Option<Quat<T>> {
    let n2 = q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k;
    if (n2 - T::one()).abs() <= T::lit(16.0) * T::eps() {
        return Some(Quat::new_unchecked(*q));
    }
    try_unit_quat(q)
}

/// The restore policy's tolerance (the module docs of [`crate::filter`], "Saving and restoring
/// a state"): a saved quaternion whose norm is off 1 by more than this is not a rotation, and
/// the state is refused.
pub const RESTORE_UNIT_TOL: f64 = 1e-3;

/// `q` as saved when its norm is within [`RESTORE_UNIT_TOL`] of 1; `None` (the state is refused)
/// otherwise, or when a component is not finite.
///
/// ```
/// use attitude::{nalgebra::Quaternion, filter::common::saved_unit_quat};
/// assert!(saved_unit_quat(&Quaternion::new(1.0005_f64, 0.0, 0.0, 0.0)).is_some());
/// assert!(saved_unit_quat(&Quaternion::new(0.99_f64, 0.0, 0.0, 0.0)).is_none());
/// assert!(saved_unit_quat(&Quaternion::new(f64::NAN, 0.0, 0.0, 1.0)).is_none());
/// ```
#[inline]
pub fn saved_unit_quat<T: Real>(q: &Quaternion<T>) -> Option<Quat<T>> {
    let n = (q.w * q.w + q.i * q.i + q.j * q.j + q.k * q.k).sqrt();
    // NaN fails the comparison.
    if (n - T::one()).abs() <= T::lit(RESTORE_UNIT_TOL) {
        Some(Quat::new_unchecked(*q))
    } else {
        None
    }
}

/// [`try_unit_quat`] by scaling with the largest component first.
#[cold]
fn try_unit_quat_scaled<T: Real>(q: &Quaternion<T>) -> Option<Quat<T>> {
    let c = q.coords;
    if !c.iter().all(|x| x.is_finite_val()) {
        return None;
    }
    let m = c.iter().fold(T::zero(), |a, x| a.max(x.abs()));
    if m <= T::zero() {
        return None;
    }
    let u = Quat::new_normalize(q / m);
    if u.coords.iter().all(|x| x.is_finite_val()) {
        Some(u)
    } else {
        None
    }
}

/// Checks an accelerometer sample and returns its direction when it may correct the tilt.
///
/// `gravity_m_s2` is the expected norm at rest; `rejection_m_s2` the gate half-width (`None`:
/// no gate). Returns the unit specific-force direction (body frame) or `None` with the reason in
/// the status (`ACC_INVALID`, `ACC_ZERO`, `ACC_REJECTED`). A missing sample gives no flag.
///
/// ```text
/// rejected  ⇔  | ‖a‖ − g | > threshold
/// ```
///
/// ```
/// use attitude::{Vec3, filter::{Status, common::check_acc}};
/// let (u, st) = check_acc(Some(&Vec3::new(0.0_f64, 0.0, 9.81)), 9.81, Some(2.0));
/// assert!(u.is_some() && st == Status::empty());
/// let (u, st) = check_acc(Some(&Vec3::new(0.0_f64, 0.0, 15.0)), 9.81, Some(2.0));
/// assert!(u.is_none() && st.contains(Status::ACC_REJECTED));
/// ```
#[inline]
pub fn check_acc<T: Real>(
    acc_m_s2: Option<&Vec3<T>>,
    gravity_m_s2: T,
    rejection_m_s2: Option<T>,
) -> (Option<Vec3<T>>, Status) {
    let Some(a) = acc_m_s2 else {
        return (None, Status::empty());
    };
    match unit_and_norm(a) {
        None if !is_finite3(a) => (None, Status::ACC_INVALID),
        None => (None, Status::ACC_ZERO),
        Some((_, n)) if n < T::lit(ACC_ZERO_M_S2) => (None, Status::ACC_ZERO),
        Some((u, n)) => match rejection_m_s2 {
            // `n` is finite or +inf here, never NaN.
            Some(thr) if (n - gravity_m_s2).abs() > thr => (None, Status::ACC_REJECTED),
            _ => (Some(u), Status::empty()),
        },
    }
}

/// Checks a magnetometer sample and returns its direction (body frame) when it is usable:
/// `None` with `MAG_INVALID` (NaN/inf) or `MAG_ZERO` (zero vector). Whether it has a horizontal
/// part is checked later, against the attitude ([`heading_error`]). A missing sample gives no flag.
#[inline]
pub fn check_mag<T: Real>(mag: Option<&Vec3<T>>) -> (Option<Vec3<T>>, Status) {
    let Some(m) = mag else {
        return (None, Status::empty());
    };
    match unit_and_norm(m) {
        // (`unit_and_norm`'s fast path implies a largest component above 1e-11.)
        Some((u, _)) if m.amax() >= T::lit(MAG_ZERO) => (Some(u), Status::empty()),
        _ if !is_finite3(m) => (None, Status::MAG_INVALID),
        _ => (None, Status::MAG_ZERO),
    }
}

/// The tilt-only attitude (yaw 0) whose up axis seen in the body is `acc_unit`:
///
/// ```text
/// φ = atan2(a_y, a_z),   θ = atan2(−a_x, √(a_y² + a_z²)),   ψ = 0
/// ```
/// (the third row of `C_nav_body = Ry(θ)·Rx(φ)` is `(−sin θ, cos θ sin φ, cos θ cos φ)`).
/// Valid at every tilt, including upside down and pitch ±90°.
///
/// ```
/// use attitude::{Vec3, rotation::{EulerZyx, up_in_body}, filter::common::attitude_from_acc};
/// let truth = EulerZyx::new(0.5_f64, -0.3, 0.0).to_quat();
/// let q = attitude_from_acc(&up_in_body(&truth));
/// assert!(attitude::rotation::error_angle(&q, &truth) < 1e-12);
/// ```
pub fn attitude_from_acc<T: Real>(acc_unit: &Vec3<T>) -> Quat<T> {
    let roll = acc_unit.y.atan2(acc_unit.z);
    let pitch = (-acc_unit.x).atan2((acc_unit.y * acc_unit.y + acc_unit.z * acc_unit.z).sqrt());
    crate::rotation::EulerZyx::new(roll, pitch, T::zero()).to_quat()
}

/// The horizontal direction of magnetic north in the navigation frame (ENU):
/// `(sin δ, cos δ, 0)`, `δ` the declination (east positive, radians). With `δ = 0` the navigation
/// y axis *is* magnetic north; with the local declination it is true north.
#[inline]
pub fn mag_north_nav<T: Real>(declination_rad: T) -> Vec3<T> {
    let (s, c) = declination_rad.sin_cos();
    Vec3::new(s, c, T::zero())
}

/// The heading error of `q_nav_body` against one magnetometer direction, as `(sin α, cos α)`,
/// `α` the rotation about the navigation up axis that brings the measured horizontal field onto
/// magnetic north:
///
/// ```text
/// h = q ⊗ m̂ ⊗ q*   (field in the nav frame),   ĥ = (h_x, h_y, 0)/‖(h_x, h_y)‖
/// r̂ = (sin δ, cos δ, 0),   sin α = (ĥ × r̂)·ẑ,   cos α = ĥ·r̂
/// ```
/// `None` when the horizontal part is below [`MAG_MIN_HORIZONTAL`] (no heading information).
/// Only the horizontal part enters, so the result does not depend on the field's dip and a
/// correction about `ẑ` built from it cannot tilt the attitude.
pub fn heading_error<T: Real>(
    q_nav_body: &Quat<T>,
    mag_unit: &Vec3<T>,
    declination_rad: T,
) -> Option<(T, T)> {
    heading_error_to(q_nav_body, mag_unit, &mag_north_nav(declination_rad))
}

/// [`heading_error`] with the north direction `r̂ = (sin δ, cos δ, 0)` given
/// ([`mag_north_nav`]), so a filter computes `sin δ, cos δ` once, not per sample.
#[inline]
pub fn heading_error_to<T: Real>(
    q_nav_body: &Quat<T>,
    mag_unit: &Vec3<T>,
    north_nav: &Vec3<T>,
) -> Option<(T, T)> {
    heading_error_of(&(q_nav_body * mag_unit), north_nav)
}

/// [`heading_error_to`] of the field already in the navigation frame, `h = q ⊗ m̂ ⊗ q*`.
#[inline]
pub fn heading_error_of<T: Real>(h: &Vec3<T>, north_nav: &Vec3<T>) -> Option<(T, T)> {
    let hn = (h.x * h.x + h.y * h.y).sqrt();
    // `h` is finite (unit `m`, unit `q`), so `hn` is never NaN.
    if hn < T::lit(MAG_MIN_HORIZONTAL) {
        return None;
    }
    let inv = T::one() / hn;
    let (hx, hy) = (h.x * inv, h.y * inv);
    let r = north_nav;
    Some((hx * r.y - hy * r.x, hx * r.x + hy * r.y))
}

/// `q_nav_body` rotated about the navigation up axis so that the magnetometer's horizontal
/// component points to magnetic north (declination `δ`): `Rz(α) ⊗ q`, `α` from
/// [`heading_error`]. The tilt is unchanged. `None` when the field has no horizontal part.
///
/// ```
/// use attitude::{Vec3, rotation::EulerZyx, filter::common::with_heading_from_mag};
/// // Body yawed 40° (nose 40° left of north): the field appears rotated by −40° in the body.
/// let truth = EulerZyx::new(0.2_f64, 0.1, 40f64.to_radians()).to_quat();
/// let m_nav = Vec3::new(0.0, 0.36, -0.93);
/// let m_body = truth.inverse() * m_nav;
/// let start = EulerZyx::new(0.2_f64, 0.1, 0.0).to_quat();
/// let q = with_heading_from_mag(&start, &m_body.normalize(), 0.0).unwrap();
/// assert!(attitude::rotation::error_angle(&q, &truth) < 1e-12);
/// ```
pub fn with_heading_from_mag<T: Real>(
    q_nav_body: &Quat<T>,
    mag_unit: &Vec3<T>,
    declination_rad: T,
) -> Option<Quat<T>> {
    let (s, c) = heading_error(q_nav_body, mag_unit, declination_rad)?;
    let alpha = s.atan2(c);
    let rz = Quat::from_axis_angle(&Vec3::z_axis(), alpha);
    try_unit_quat(&(rz * q_nav_body).into_inner())
}

/// The filters' initialization from the first valid accelerometer (+ magnetometer) sample:
/// the attitude, whether the heading was set, and the flags (`INITIALIZED | ACC_USED`, plus
/// `MAG_USED` or `MAG_ZERO` when a field was given). Out of line: it runs once.
#[cold]
#[inline(never)]
pub(crate) fn initialize<T: Real>(
    acc_unit: &Vec3<T>,
    mag_unit: Option<&Vec3<T>>,
    declination_rad: T,
) -> (Quat<T>, bool, Status) {
    let q = attitude_from_acc(acc_unit);
    let st = Status::INITIALIZED | Status::ACC_USED;
    match mag_unit.map(|m| with_heading_from_mag(&q, m, declination_rad)) {
        Some(Some(qh)) => (qh, true, st | Status::MAG_USED),
        Some(None) => (q, false, st | Status::MAG_ZERO),
        None => (q, false, st),
    }
}

/// The first usable field after a tilt-only start snaps the heading: the new attitude and
/// `MAG_USED | INITIALIZED`, or `None` and `MAG_ZERO`. Out of line: it runs once.
#[cold]
#[inline(never)]
pub(crate) fn snap_heading<T: Real>(
    q_nav_body: &Quat<T>,
    mag_unit: &Vec3<T>,
    declination_rad: T,
) -> (Option<Quat<T>>, Status) {
    match with_heading_from_mag(q_nav_body, mag_unit, declination_rad) {
        Some(q) => (Some(q), Status::MAG_USED | Status::INITIALIZED),
        None => (None, Status::MAG_ZERO),
    }
}

/// The attitude from one accelerometer and one magnetometer sample (TRIAD-like: tilt from
/// gravity, then heading from the field's horizontal component). `None` when the field is
/// parallel to gravity.
///
/// ```
/// use attitude::{Vec3, rotation::{EulerZyx, up_in_body, error_angle}, filter::common::attitude_from_acc_mag};
/// let truth = EulerZyx::new(-0.4_f64, 0.7, -2.0).to_quat();
/// let m_body = truth.inverse() * Vec3::new(0.0, 0.36, -0.93);
/// let q = attitude_from_acc_mag(&up_in_body(&truth), &m_body.normalize(), 0.0).unwrap();
/// assert!(error_angle(&q, &truth) < 1e-12);
/// ```
pub fn attitude_from_acc_mag<T: Real>(
    acc_unit: &Vec3<T>,
    mag_unit: &Vec3<T>,
    declination_rad: T,
) -> Option<Quat<T>> {
    with_heading_from_mag(&attitude_from_acc(acc_unit), mag_unit, declination_rad)
}

/// How a filter propagates its attitude with the corrected body rate `ω_c`, held constant over
/// the step (the filters evaluate their correction once per sample).
///
/// | method | update | local error for constant `ω_c` | cost |
/// |---|---|---|---|
/// | `Rk1` | `q + T·½q⊗ω_c` ([`crate::kinematics::rk1_step`]) | `O(T²)` | 1 quaternion product |
/// | `Rk2` | Heun ([`crate::kinematics::rk2_step`]) | `O(T³)` | 2 products |
/// | `Rk4` | classical RK4 ([`crate::kinematics::rk4_step`]) | `O(T⁵)` | 4 products |
/// | `Exp` | `q ⊗ exp(ω_c·T)` ([`crate::kinematics::exp_step`]) | exact | 1 product + sin/cos |
///
/// All are normalized afterwards. `Exp` is the default: for the constant-rate model every filter
/// here uses, it is the exact solution, at about the cost of `Rk2`, and it keeps unit norm by
/// construction (the others drift off the unit sphere by their local error before normalizing).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Propagation {
    /// First-order Runge-Kutta (the tutorial's method, as a simultaneous update).
    Rk1,
    /// Second-order Runge-Kutta (Heun).
    Rk2,
    /// Fourth-order Runge-Kutta.
    Rk4,
    /// Exponential map, exact for a constant rate (default).
    #[default]
    Exp,
}

/// Propagates `q_nav_body` over `dt_s` with the constant body rate `w_body_rad_s` and normalizes.
/// `None` when the result is not finite (an absurdly large rate); the caller then holds the attitude.
///
/// ```
/// use attitude::{Quat, Vec3, filter::common::{propagate, Propagation}};
/// let w = Vec3::new(0.0_f64, 0.0, 1.0);
/// let q = propagate(&Quat::identity(), &w, 0.5, Propagation::Exp).unwrap();
/// assert!((q.angle() - 0.5).abs() < 1e-15);
/// ```
///
/// Always inlined (the dispatch on a constant method folds away in the filters' update;
/// out of line it cost ≈ 30 instructions per call, docs/performance.md).
#[inline(always)]
pub fn propagate<T: Real>(
    q_nav_body: &Quat<T>,
    w_body_rad_s: &Vec3<T>,
    dt_s: T,
    method: Propagation,
) -> Option<Quat<T>> {
    match method {
        Propagation::Exp => exp_propagate(q_nav_body, &(w_body_rad_s * dt_s)),
        // The tutorial's method, inline (same expression as before, so the same bits).
        Propagation::Rk1 => try_unit_quat(&crate::kinematics::rk1_step(
            q_nav_body.as_ref(),
            w_body_rad_s,
            dt_s,
        )),
        _ => propagate_rk(q_nav_body, w_body_rad_s, dt_s, method),
    }
}

/// The higher Runge-Kutta cases of [`propagate`] (kept out of line: `Exp` is the default).
#[inline(never)]
fn propagate_rk<T: Real>(
    q_nav_body: &Quat<T>,
    w: &Vec3<T>,
    dt_s: T,
    method: Propagation,
) -> Option<Quat<T>> {
    use crate::kinematics::{rk2_step, rk4_step};
    let q = q_nav_body.as_ref();
    let out = match method {
        Propagation::Rk2 => rk2_step(q, w, w, dt_s),
        _ => rk4_step(q, w, w, w, dt_s),
    };
    try_unit_quat(&out)
}

/// `normalize(q ⊗ exp(Δθ))` ([`crate::kinematics::exp_step`]) in one pass: the exponential is
/// not normalized on its own (the product is), see [`exp_coefficients`] and [`mul_exp_raw`].
/// `None` when `Δθ` is not finite.
#[inline]
pub fn exp_propagate<T: Real>(q_nav_body: &Quat<T>, dtheta: &Vec3<T>) -> Option<Quat<T>> {
    let (c, k) = exp_coefficients(dtheta)?;
    try_unit_quat(&mul_exp_raw(q_nav_body, dtheta, c, k))
}

/// `(cos(θ/2), sin(θ/2)/θ)` for the rotation vector `Δθ` (`θ = |Δθ|`), so that
/// `exp(Δθ) = (c, k·Δθ)`; `None` when `Δθ` is not finite (or its norm overflows).
///
/// For `θ < 0.01` rad the series `c = 1 − θ²/8 + θ⁴/384`, `k = ½ − θ²/48 + θ⁴/3840`
/// (truncation error `< θ⁶/3e5`, below `f64` rounding) needs no square root and no
/// trigonometric function; larger angles use `sin`/`cos`.
#[inline]
pub fn exp_coefficients<T: Real>(dtheta: &Vec3<T>) -> Option<(T, T)> {
    let t2 = dtheta.x * dtheta.x + dtheta.y * dtheta.y + dtheta.z * dtheta.z;
    if t2 < T::lit(1e-4) {
        // Written so the θ⁴ term is formed beside the θ² term (shorter dependency chain).
        let t4 = t2 * t2;
        Some((
            (T::one() - t2 * T::lit(1.0 / 8.0)) + t4 * T::lit(1.0 / 384.0),
            (T::lit(0.5) - t2 * T::lit(1.0 / 48.0)) + t4 * T::lit(1.0 / 3840.0),
        ))
    } else if t2.is_finite_val() {
        Some(exp_coefficients_trig(t2))
    } else {
        None // NaN or an infinite component (or an overflowing norm)
    }
}

/// `q ⊗ (c, k·Δθ)` (Hamilton product, not normalized) as `c·q + k·(q ⊗ [0, Δθ])`, so the
/// product with `Δθ` is formed while `c` and `k` are still being computed.
#[inline]
pub fn mul_exp_raw<T: Real>(q: &Quat<T>, dtheta: &Vec3<T>, c: T, k: T) -> Quaternion<T> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (dx, dy, dz) = (dtheta.x, dtheta.y, dtheta.z);
    // q ⊗ [0, Δθ]
    let rw = -(x * dx + y * dy + z * dz);
    let rx = w * dx + (y * dz - z * dy);
    let ry = w * dy + (z * dx - x * dz);
    let rz = w * dz + (x * dy - y * dx);
    Quaternion::new(
        c * w + k * rw,
        c * x + k * rx,
        c * y + k * ry,
        c * z + k * rz,
    )
}

/// `(cos(θ/2), sin(θ/2)/θ)` from `θ²` by the trigonometric functions (large angles).
#[cold]
fn exp_coefficients_trig<T: Real>(t2: T) -> (T, T) {
    let theta = t2.sqrt_ieee();
    let (s, c) = (theta * T::lit(0.5)).sin_cos();
    (c, s / theta)
}

/// Clamps every component of `v` to `[−limit, limit]` (a box; `limit ≥ 0`).
#[inline]
pub fn clamp_box<T: Real>(v: &Vec3<T>, limit: T) -> Vec3<T> {
    v.map(|x| {
        if x > limit {
            limit
        } else if x < -limit {
            -limit
        } else {
            x
        }
    })
}

/// Checks that a parameter is finite and `≥ min`.
pub(crate) fn check_ge<T: Real>(
    name: &'static str,
    v: T,
    min: f64,
    requirement: &'static str,
) -> Result<(), crate::ParamError> {
    if v.is_finite_val() && v >= T::lit(min) {
        Ok(())
    } else {
        Err(crate::ParamError::new(name, v.to_f64(), requirement))
    }
}

/// Checks that a parameter is finite and within `[lo, hi]`.
pub(crate) fn check_within<T: Real>(
    name: &'static str,
    v: T,
    (lo, hi): (f64, f64),
    requirement: &'static str,
) -> Result<(), crate::ParamError> {
    if v.is_finite_val() && v >= T::lit(lo) && v <= T::lit(hi) {
        Ok(())
    } else {
        Err(crate::ParamError::new(name, v.to_f64(), requirement))
    }
}

/// Checks that a parameter is finite and `> min`.
pub(crate) fn check_gt<T: Real>(
    name: &'static str,
    v: T,
    min: f64,
    requirement: &'static str,
) -> Result<(), crate::ParamError> {
    if v.is_finite_val() && v > T::lit(min) {
        Ok(())
    } else {
        Err(crate::ParamError::new(name, v.to_f64(), requirement))
    }
}

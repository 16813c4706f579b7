//! The update skeleton that Mahony's and Madgwick's filters share: both are complementary
//! filters `q̇ = ½ q ⊗ (ω_pred + ω_corr)` that differ only in the corrective rate `ω_corr`
//! (and Mahony's gyro-bias estimate inside `ω_pred`). Each filter supplies a [`Correction`];
//! [`update`] does the rest, in this order (a [`Complementary`] filter is that pair):
//!
//! 1. `dt` check (`DT_INVALID`: whole sample ignored), gyro, accelerometer and magnetometer
//!    checks ([`super::common`]; the magnetometer only when `use_mag`);
//! 2. initialization from the first valid accelerometer (+ magnetometer) sample (no propagation
//!    on that sample; `common::initialize`);
//! 3. an invalid gyro holds the attitude; so does a saturated one (at or beyond
//!    [`CommonParams::limits`], `GYR_SATURATED`), which also starts a recovery: the
//!    fast-convergence gains for [`CommonParams::recovery_time_s`] (`RECOVERING`). A saturated
//!    accelerometer or magnetometer is not used (`ACC_SATURATED`);
//! 4. the gyro prediction `q⁻ = propagate(q, ω_pred, T)` (left unnormalized for the default
//!    `Exp`: its norm is 1 to rounding and the corrections are homogeneous in it), at which the
//!    correction is evaluated (see [`super::mahony`], "Discretization");
//! 5. `q ← propagate(q, ω_pred + ω_corr, T)` when `ω_corr ≠ 0`, else `q ← normalize(q⁻)`
//!    (the fallback if the corrected step is not finite);
//! 6. the heading snap: the first usable field after a tilt-only start sets the heading
//!    (`common::snap_heading`);
//! 7. the time since initialization advances (it drives the fast-convergence phase,
//!    [`CommonParams::init_period_s`]; saturates at 10⁹ s).
//!
//! The magnetometer enters the correction only once the heading exists (step 6 comes first).

use super::common::{self, Propagation};
use super::{CommonParams, ImuSample, Status};
use crate::{ParamError, Quat, Real, StateError, Vec3};

/// The state the skeleton keeps: the attitude, whether tilt and heading are initialized, and
/// the time since initialization. [`MadgwickState`](super::MadgwickState) is this type;
/// [`MahonyState`](super::MahonyState) adds the gyro bias.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ComplementaryState<T: Real> {
    /// Attitude `q_nav_body` (ENU).
    pub q_nav_body: Quat<T>,
    /// The attitude has been initialized (from the accelerometer or by `set_attitude`).
    pub initialized: bool,
    /// The heading has been initialized (from the magnetometer or by `set_attitude`).
    pub heading_initialized: bool,
    /// Time since initialization, s (drives the fast-convergence phase; saturates).
    pub time_since_init_s: T,
    /// Remaining time of a recovery after a saturated gyro, s (0: none; fast gains while > 0).
    pub recovery_s: T,
    /// The last valid gyro sample, rad/s (extrapolated over a saturated one).
    pub last_gyr_rad_s: Vec3<T>,
}

impl<T: Real> Default for ComplementaryState<T> {
    fn default() -> Self {
        Self {
            q_nav_body: Quat::identity(),
            initialized: false,
            heading_initialized: false,
            time_since_init_s: T::zero(),
            recovery_s: T::zero(),
            last_gyr_rad_s: Vec3::zeros(),
        }
    }
}

impl<T: Real> ComplementaryState<T> {
    /// The state with its invariants restored: a non-finite or zero attitude becomes identity
    /// and uninitialized (tilt and heading), a non-finite or negative time becomes 0. An
    /// attitude that is unit to rounding is kept bit for bit, so restoring a saved state is exact.
    pub fn sanitized(self) -> Self {
        let mut s = self;
        match common::restored_unit_quat(s.q_nav_body.as_ref()) {
            Some(q) => s.q_nav_body = q,
            None => {
                s.q_nav_body = Quat::identity();
                s.initialized = false;
                s.heading_initialized = false;
            }
        }
        if !(s.time_since_init_s.is_finite_val() && s.time_since_init_s >= T::zero()) {
            s.time_since_init_s = T::zero();
        }
        if !(s.recovery_s.is_finite_val() && s.recovery_s >= T::zero()) {
            s.recovery_s = T::zero();
        }
        if !common::is_finite3(&s.last_gyr_rad_s) {
            s.last_gyr_rad_s = Vec3::zeros();
        }
        s
    }

    /// The restore policy ([`crate::filter`], "Saving and restoring a state") for this state:
    /// refused when a number is not finite or the attitude is not a rotation (norm off 1 by
    /// more than [`common::RESTORE_UNIT_TOL`]); else [`Self::sanitized`] (an attitude unit to
    /// rounding kept bit for bit, one off by more renormalized; a negative timer zeroed).
    pub fn restorable(self) -> Result<Self, StateError> {
        let q = &self.q_nav_body;
        let finite = [q.w, q.i, q.j, q.k, self.time_since_init_s, self.recovery_s]
            .iter()
            .all(|c| c.is_finite_val())
            && common::is_finite3(&self.last_gyr_rad_s);
        if !finite {
            return Err(StateError::NON_FINITE);
        }
        if common::saved_unit_quat(q.as_ref()).is_none() {
            return Err(StateError::NOT_A_ROTATION);
        }
        Ok(self.sanitized())
    }

    /// Sets the attitude and marks tilt and heading initialized (no automatic initialization
    /// follows; the fast-convergence phase restarts). A non-finite or zero quaternion is ignored.
    pub fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        if let Some(q) = common::try_unit_quat(q_nav_body.as_ref()) {
            self.q_nav_body = q;
            self.initialized = true;
            self.heading_initialized = true;
            self.time_since_init_s = T::zero();
        }
    }
}

/// What the correction sees of one sample: the gyro prediction and the aiding directions that
/// may correct.
#[derive(Clone, Copy, Debug)]
pub struct Aiding<'a, T> {
    /// The gyro prediction `q⁻` (unnormalized for `Exp`, norm 1 to rounding).
    pub q_pred: &'a Quat<T>,
    /// The unit specific-force direction, body frame (`None`: no tilt correction this sample).
    pub acc_unit: Option<&'a Vec3<T>>,
    /// The unit field direction, body frame (`None`: no heading correction this sample).
    pub mag_unit: Option<&'a Vec3<T>>,
    /// `(sin δ, cos δ, 0)`, magnetic north in the navigation frame ([`common::mag_north_nav`]).
    pub north_nav: &'a Vec3<T>,
    /// The time step, s (valid).
    pub dt_s: T,
    /// The fast-convergence phase is on ([`CommonParams::init_period_s`]).
    pub fast: bool,
}

/// What a complementary filter adds to the skeleton, implemented by its parameter type: the
/// rate its prediction uses and its correction, plus any state of its own (`Extra`).
pub trait Correction<T: Real>: Copy + core::fmt::Debug + PartialEq {
    /// The filter's own state beside [`ComplementaryState`] (Mahony: the gyro bias).
    type Extra: Copy + core::fmt::Debug + PartialEq + Default;
    /// The common block of these parameters.
    fn common(&self) -> &CommonParams<T>;
    /// Validates all parameters (the common block first).
    fn check(&self) -> Result<(), ParamError>;
    /// The body rate of the gyro prediction, `ω_pred`: `ω − b̂` for a filter that estimates
    /// the gyro bias `b̂`, `ω` otherwise.
    fn predicted_rate(&self, extra: &Self::Extra, gyr_rad_s: &Vec3<T>) -> Vec3<T>;
    /// The corrective body rate `ω_corr`, rad/s, evaluated at the prediction. Sets `ACC_USED`,
    /// `MAG_USED` or `MAG_ZERO` in `st` for what it used; may update `extra`.
    fn correction(&self, extra: &mut Self::Extra, x: &Aiding<'_, T>, st: &mut Status) -> Vec3<T>;
}

/// A complementary filter: the skeleton ([`update`]) with the correction of `P`
/// ([`Mahony`](super::Mahony) = `Complementary<T, MahonyParams<T>>`,
/// [`Madgwick`](super::Madgwick) = `Complementary<T, MadgwickParams<T>>`).
#[derive(Clone, Debug)]
pub struct Complementary<T: Real, P: Correction<T>> {
    params: P,
    state: ComplementaryState<T>,
    extra: P::Extra,
    /// `(sin δ, cos δ, 0)` from `params.common().declination_rad` ([`common::mag_north_nav`]),
    /// computed when the parameters are set instead of on every sample.
    north_nav: Vec3<T>,
}

impl<T: Real, P: Correction<T>> Complementary<T, P> {
    /// A filter with validated parameters, uninitialized (the first valid accelerometer sample
    /// sets the attitude).
    ///
    /// ```
    /// use attitude::filter::{Mahony, MahonyParams, Madgwick, MadgwickParams};
    /// let f = Mahony::<f32>::new(MahonyParams::default()).unwrap();
    /// assert!(!f.state().core.initialized);
    /// assert!(Mahony::<f32>::new(MahonyParams { ki: f32::NAN, ..Default::default() }).is_err());
    /// let g = Madgwick::<f64>::new(MadgwickParams { beta_rad_s: 0.12, ..Default::default() }).unwrap();
    /// assert_eq!(g.params().beta_rad_s, 0.12);
    /// ```
    pub fn new(params: P) -> Result<Self, ParamError> {
        params.check()?;
        Ok(Self {
            params,
            state: ComplementaryState::default(),
            extra: P::Extra::default(),
            north_nav: common::mag_north_nav(params.common().declination_rad),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &P {
        &self.params
    }

    /// Replaces the parameters (validated first; the state is kept).
    pub fn set_params(&mut self, params: P) -> Result<(), ParamError> {
        params.check()?;
        self.params = params;
        self.north_nav = common::mag_north_nav(params.common().declination_rad);
        Ok(())
    }

    /// `(sin δ, cos δ, 0)` of the declination.
    pub(crate) fn north_nav(&self) -> &Vec3<T> {
        &self.north_nav
    }

    /// The skeleton's part of the state and the filter's own part.
    pub(crate) fn parts(&self) -> (&ComplementaryState<T>, &P::Extra) {
        (&self.state, &self.extra)
    }

    /// Sets both parts as given (the caller keeps them valid).
    pub(crate) fn set_parts(&mut self, state: ComplementaryState<T>, extra: P::Extra) {
        self.state = state;
        self.extra = extra;
    }
}

impl<T: Real, P: Correction<T>> super::OrientationFilter<T> for Complementary<T, P> {
    fn update(&mut self, sample: &ImuSample<T>) -> Status {
        let Self {
            params,
            state,
            extra,
            north_nav,
        } = self;
        update(state, params, extra, north_nav, sample)
    }

    fn attitude(&self) -> Quat<T> {
        self.state.q_nav_body
    }

    /// [`ComplementaryState::set_attitude`]; the filter's own state (Mahony's bias) is kept.
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        self.state.set_attitude(q_nav_body);
    }

    fn reset(&mut self) {
        self.state = ComplementaryState::default();
        self.extra = P::Extra::default();
    }
}

/// The sensors of one sample as checked before any use: whether the gyro is finite and whether
/// it is clipped, and the accelerometer and magnetometer directions that may be used (`None`:
/// skipped, the reason in the status).
struct Checked<T: Real> {
    gyr_ok: bool,
    gyr_saturated: bool,
    acc: Option<Vec3<T>>,
    mag: Option<Vec3<T>>,
}

/// Checks the sample's sensors against the common parameters (finite, full scale, zero,
/// rejection) and keeps a finite, unclipped gyro reading as the last valid rate. A saturated
/// accelerometer or magnetometer row is not used (`ACC_SATURATED`).
///
/// Always inlined into [`update`] (out of line, its result went through memory).
#[inline(always)]
fn check_sensors<T: Real>(
    s: &mut ComplementaryState<T>,
    p: &CommonParams<T>,
    sample: &ImuSample<T>,
) -> (Status, Checked<T>) {
    let mut st = Status::empty();
    let gyr_ok = common::is_finite3(&sample.gyr_rad_s);
    let gyr_saturated = gyr_ok && p.limits.gyr_saturated(&sample.gyr_rad_s);
    if !gyr_ok {
        st |= Status::GYR_INVALID;
    } else if !gyr_saturated {
        s.last_gyr_rad_s = sample.gyr_rad_s;
    }
    let acc_raw = match sample.acc_m_s2 {
        // (Saturation first: the finiteness test only matters for a row beyond full scale.)
        Some(a) if p.limits.acc_saturated(&a) && common::is_finite3(&a) => {
            st |= Status::ACC_SATURATED;
            None
        }
        a => a,
    };
    let (acc, fa) = common::check_acc(acc_raw.as_ref(), p.gravity_m_s2, p.acc_rejection_m_s2);
    st |= fa;
    let (mag, fm) = match (p.use_mag, sample.mag.as_ref()) {
        (true, Some(m)) if p.limits.mag_saturated(m) && common::is_finite3(m) => {
            (None, Status::ACC_SATURATED)
        }
        (true, Some(m)) => common::check_mag(Some(m)),
        _ => (None, Status::empty()),
    };
    st |= fm;
    let checked = Checked {
        gyr_ok,
        gyr_saturated,
        acc,
        mag,
    };
    (st, checked)
}

/// The step of a clipped (or glitched) gyro: the rate is unknown, so the previous valid rate is
/// extrapolated over this step, and the attitude is then uncertain by an unknown amount: recover
/// with the fast-convergence gains for `recovery_time_s` (Fusion's angular-rate recovery,
/// Madgwick et al., xioTechnologies Fusion README, "Angular rate recovery"). The aiding sensors
/// were checked (their flags say what they held) but do not correct this step.
fn extrapolate_clipped<T: Real, P: Correction<T>>(
    s: &mut ComplementaryState<T>,
    law: &P,
    extra: &P::Extra,
    dt: T,
) -> Status {
    let p = law.common();
    s.recovery_s = p.recovery_time_s;
    if s.initialized {
        let w = law.predicted_rate(extra, &s.last_gyr_rad_s);
        if let Some(q) = common::propagate(&s.q_nav_body, &w, dt, p.propagation) {
            s.q_nav_body = q;
        }
    }
    Status::GYR_SATURATED | Status::RECOVERING
}

/// One sample of a complementary filter (the steps in the [module docs](self)). Never panics;
/// the attitude stays a finite unit quaternion.
pub fn update<T: Real, P: Correction<T>>(
    s: &mut ComplementaryState<T>,
    law: &P,
    extra: &mut P::Extra,
    north_nav: &Vec3<T>,
    sample: &ImuSample<T>,
) -> Status {
    let p = law.common();
    let dt = sample.dt_s;
    if !common::dt_is_valid(dt) {
        return Status::DT_INVALID;
    }
    let (mut st, c) = check_sensors(s, p, sample);
    let Checked {
        gyr_ok,
        gyr_saturated,
        acc,
        mag,
    } = c;
    if gyr_saturated {
        return st | extrapolate_clipped(s, law, extra, dt);
    }
    if s.recovery_s > T::zero() {
        st |= Status::RECOVERING;
    }

    // Initialization: the attitude at this sample's time, so no propagation on this sample.
    if !s.initialized {
        if let Some(a) = acc {
            let (q, heading, fi) = common::initialize(&a, mag.as_ref(), p.declination_rad);
            s.q_nav_body = q;
            s.heading_initialized = heading;
            s.initialized = true;
            s.time_since_init_s = T::zero();
            return st | fi;
        }
    }
    if !gyr_ok {
        return st; // attitude held
    }

    let mag_c = if s.heading_initialized && s.initialized {
        mag
    } else {
        None
    };
    let acc_c = if s.initialized { acc } else { None };
    let w = law.predicted_rate(extra, &sample.gyr_rad_s);
    let q = s.q_nav_body;
    let q_pred = match p.propagation {
        Propagation::Exp => {
            let th = w * dt;
            let Some((c, k)) = common::exp_coefficients(&th) else {
                return st | Status::GYR_INVALID; // absurd rate: attitude held
            };
            Quat::new_unchecked(common::mul_exp_raw(&q, &th, c, k))
        }
        method => match common::propagate(&q, &w, dt, method) {
            Some(qp) => qp,
            None => return st | Status::GYR_INVALID,
        },
    };
    let fast = s.time_since_init_s < p.init_period_s || s.recovery_s > T::zero();
    let aiding = Aiding {
        q_pred: &q_pred,
        acc_unit: acc_c.as_ref(),
        mag_unit: mag_c.as_ref(),
        north_nav,
        dt_s: dt,
        fast,
    };
    let w_corr = law.correction(extra, &aiding, &mut st);
    let mut q_new = None;
    if w_corr != Vec3::zeros() {
        q_new = common::propagate(&q, &(w + w_corr), dt, p.propagation);
    }
    // (`q_pred` is finite and of norm 1 to rounding, so this never falls back to `q`.)
    s.q_nav_body = q_new
        .or_else(|| common::try_unit_quat(q_pred.quaternion()))
        .unwrap_or(q);
    st |= Status::GYR_USED;

    if s.initialized && !s.heading_initialized {
        if let Some(m) = mag {
            let (q, fh) = common::snap_heading(&s.q_nav_body, &m, p.declination_rad);
            if let Some(q) = q {
                s.q_nav_body = q;
                s.heading_initialized = true;
            }
            st |= fh;
        }
    }
    if s.recovery_s > T::zero() {
        s.recovery_s = (s.recovery_s - dt).max(T::zero());
    }
    if s.initialized {
        let t = s.time_since_init_s + dt;
        if t.is_finite_val() && t < T::lit(1e9) {
            s.time_since_init_s = t;
        }
    }
    st
}

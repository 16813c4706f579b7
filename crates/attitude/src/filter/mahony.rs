//! Mahony's explicit complementary filter (PI feedback of the vector error), 6D and 9D.
//!
//! R. Mahony, T. Hamel, J.-M. Pflimlin, *Nonlinear complementary filters on the special
//! orthogonal group*, IEEE Trans. Automatic Control 53(5):1203–1218, 2008,
//! doi:10.1109/TAC.2008.923738 — the "explicit complementary filter with bias correction",
//! eq. (32)–(33) (there with `R̂ = C_nav_body`, `v̂ᵢ = R̂ᵀv₀ᵢ`). It is the seed's filter
//! (`shared/seed/`, Kp = 2.0, Ki = 0.001 per sample), with its slips fixed.
//!
//! # Update law (one sample, `T = dt_s`)
//!
//! ```text
//! â   = a / ‖a‖                                  measured up direction, body frame
//! v̂   = up_in_body(q) = (2(xz − wy), 2(yz + wx), w² − x² − y² + z²)   (third row of C_nav_body)
//! e_a = â × v̂                                    (seed step 3; Mahony eq. (32) ω_mes term)
//! e_m = |m_h|²·sin α · v̂                        heading only (9D, see below)
//! e   = e_a + k_m·e_m
//! b̂  ← clamp(b̂ − Ki·e·T, ±b_max)                 gyro-bias estimate (Mahony eq. (33)), anti-windup box
//! ω_c = ω − b̂ + Kp·e                            (seed step 5, with b_seed = −b̂)
//! q   ← normalize(propagate(q, ω_c, T))          Exp by default (exact for constant ω_c)
//! ```
//!
//! The integral is `∫ Ki·e dt` (CONVENTIONS.md, slip 4): the seed adds `Ki_seed·e` per sample,
//! which is `Ki = Ki_seed · f_s` in this form (`f_s` the sample rate in Hz). The seed's
//! `Ki_seed = 0.001` is `Ki = 0.1 s⁻²` at 100 Hz (the default here), `0.2857 s⁻²` at BROAD's
//! 285.714 Hz, `0.5 s⁻²` at 500 Hz; [`MahonyParams::from_seed`] does the conversion.
//!
//! # Discretization
//!
//! `v̂` and the heading error are evaluated at the gyro prediction `q⁻ = propagate(q_{k−1}, ω − b̂, T)`,
//! the attitude at the time the accelerometer and magnetometer sample was taken; then
//! `q_k = propagate(q_{k−1}, ω_c, T)`. The seed (and the usual C implementations) evaluate them
//! at `q_{k−1}`, which compares the estimate with a measurement one sample newer: the filter then
//! settles about one sample behind the truth (measured during development on a 0.94 rad/s
//! constant-rate rotation at 100 Hz, 9D, default gains: 0.55° steady error; with the prediction
//! the error is at rounding level, asserted in `tests/filter_static.rs`). The extra
//! propagation is skipped when no sensor corrects. As `T → 0` both forms are Mahony's
//! continuous-time filter.
//!
//! # Heading-only magnetometer correction
//!
//! Mahony's paper feeds the magnetometer through the same cross product as the accelerometer,
//! which lets a magnetic disturbance tilt the attitude. Here only the horizontal component of the
//! measured field in the navigation frame is used: `α` is the angle about the nav up axis from
//! that component to magnetic north ([`super::common::heading_error`]) and the correction
//! `e_m = |m_h|²·sin α · v̂` (`m_h` the horizontal part of the unit field in the nav frame,
//! `|m_h| = cos(dip)`) is a rotation about the (estimated) vertical, so the magnetometer can change
//! the heading and nothing else. The factor `|m_h|²` makes it exactly the vertical component of
//! the paper's `m̂ × m̂_ref` (with the reference `m̂_ref` built from the measured dip, as usual):
//! the heading gain is Mahony's, `Kp·cos²(dip)` (≈ 0.26 s⁻¹ at a 69° dip), and only the tilting
//! horizontal components are dropped. Without the factor the heading loop would be `1/cos²(dip)`
//! times faster than the paper's (≈ 8× at 69°), and noisier: on the 30 BROAD trials the 9D
//! total RMSE with `--ki 0.001` was 14.58° without it (docs/accuracy.md history). Without a declination the heading is referenced to magnetic north
//! (ENU y axis = magnetic north); with `declination_rad` set, to true north.
//!
//! # Closed loop (small errors, one axis)
//!
//! The error dynamics are `ë + Kp·ė + Ki·e = 0`: with Kp = 2 s⁻¹ and Ki = 0.1 s⁻² the poles are at
//! −0.05 s⁻¹ and −1.95 s⁻¹ (attitude time constant ≈ 0.5 s, bias learning ≈ 20 s).

use super::common::{self, Propagation};
use super::{ImuSample, OrientationFilter, Status};
use crate::{ParamError, Quat, Real, Vec3};

/// Tuning of [`Mahony`] (independent of the sample rate). All fields are public; check them with
/// [`MahonyParams::validate`] (the constructor does).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct MahonyParams<T> {
    /// Proportional gain `Kp`, s⁻¹ (rad/s of correction per unit vector error `‖e‖ = sin(angle)`).
    /// Larger: faster convergence to the accelerometer, more noise and acceleration leak-through.
    /// Default 2.0 (the seed's). `≥ 0`.
    pub kp: T,
    /// Integral gain `Ki`, s⁻² (bias rate of change per unit error). 0 turns bias learning off.
    /// Default 0.1 = the seed's 0.001 per sample at 100 Hz (`Ki = Ki_seed · f_s`). `≥ 0`.
    pub ki: T,
    /// Weight `k_m` of the heading (magnetometer) error relative to the tilt error (Mahony's
    /// `k_i` weights). Dimensionless, default 1.0. `≥ 0`.
    pub mag_weight: T,
    /// Use the magnetometer when a sample carries one (9D). `false` forces 6D. Default `true`.
    pub use_mag: bool,
    /// Magnetic declination δ, radians, east positive. 0 (default): the nav y axis is magnetic
    /// north. The local declination: the nav y axis is true north. Finite.
    pub declination_rad: T,
    /// Expected specific-force norm at rest, m/s². Default 9.81. `> 0`.
    pub gravity_m_s2: T,
    /// Acceleration-rejection gate: the accelerometer is ignored (`ACC_REJECTED`) when
    /// `|‖a‖ − g| >` this, m/s² (e.g. `Some(2.0)`, ≈ 0.2 g). `> 0` when set.
    /// Default `None` (never rejected, as in the seed and the papers): a norm gate without a
    /// recovery timeout can shut the accelerometer out for seconds during sustained motion, and
    /// the attitude then drifts on the gyro alone. Measured on the 30 BROAD trials
    /// (`bash bench/accuracy.sh`, docs/accuracy.md): with `Some(2.0)` Mahony's mean 9D total
    /// RMSE was 25.0° against 16.0° without it, Madgwick's 7.7° against 5.0°.
    pub acc_rejection_m_s2: Option<T>,
    /// Anti-windup: each component of the bias estimate is clamped to `±bias_limit_rad_s`, rad/s.
    /// Default 0.1745 (10°/s, above a MEMS gyro's turn-on bias). `≥ 0`.
    pub bias_limit_rad_s: T,
    /// Fast initial convergence: `Kp` used for the first `init_period_s` seconds after
    /// initialization (bias learning is frozen meanwhile), s⁻¹. Default 10.0. `≥ 0`.
    pub init_kp: T,
    /// Length of the fast-convergence phase, s. Default 0.0 (off: the attitude is already
    /// initialized from the first accelerometer sample). `≥ 0`.
    pub init_period_s: T,
    /// How the attitude is propagated with the corrected rate. Default [`Propagation::Exp`].
    pub propagation: Propagation,
}

impl<T: Real> Default for MahonyParams<T> {
    fn default() -> Self {
        Self {
            kp: T::lit(2.0),
            ki: T::lit(0.1),
            mag_weight: T::one(),
            use_mag: true,
            declination_rad: T::zero(),
            gravity_m_s2: T::lit(9.81),
            acc_rejection_m_s2: None,
            bias_limit_rad_s: T::lit(0.1745),
            init_kp: T::lit(10.0),
            init_period_s: T::zero(),
            propagation: Propagation::Exp,
        }
    }
}

impl<T: Real> MahonyParams<T> {
    /// The seed's tuning at a sample rate: `Kp = 2.0 s⁻¹`, `Ki = 0.001 · rate_hz s⁻²`
    /// (the seed adds `0.001·e` per sample), everything else default.
    ///
    /// ```
    /// use attitude::filter::mahony::MahonyParams;
    /// let p = MahonyParams::<f64>::from_seed(285.714);
    /// assert!((p.ki - 0.285714).abs() < 1e-12 && p.kp == 2.0);
    /// ```
    pub fn from_seed(rate_hz: T) -> Self {
        Self {
            kp: T::lit(2.0),
            ki: Self::ki_from_per_sample(T::lit(0.001), rate_hz),
            ..Self::default()
        }
    }

    /// Converts a per-sample integral gain (`b += Ki_seed·e` each sample) to `Ki` in s⁻²:
    /// `Ki = Ki_seed · rate_hz`.
    pub fn ki_from_per_sample(ki_per_sample: T, rate_hz: T) -> T {
        ki_per_sample * rate_hz
    }

    /// Checks every field's range (see the field docs).
    ///
    /// ```
    /// use attitude::filter::mahony::MahonyParams;
    /// assert!(MahonyParams::<f32>::default().validate().is_ok());
    /// let bad = MahonyParams { kp: -1.0_f32, ..Default::default() };
    /// assert_eq!(bad.validate().unwrap_err().name, "kp");
    /// ```
    pub fn validate(&self) -> Result<(), ParamError> {
        common::check_ge("kp", self.kp, 0.0, "finite and >= 0")?;
        common::check_ge("ki", self.ki, 0.0, "finite and >= 0")?;
        common::check_ge("mag_weight", self.mag_weight, 0.0, "finite and >= 0")?;
        if !self.declination_rad.is_finite_val() {
            return Err(ParamError::new(
                "declination_rad",
                self.declination_rad.to_f64(),
                "finite",
            ));
        }
        common::check_gt("gravity_m_s2", self.gravity_m_s2, 0.0, "finite and > 0")?;
        if let Some(t) = self.acc_rejection_m_s2 {
            common::check_gt("acc_rejection_m_s2", t, 0.0, "finite and > 0 (or None)")?;
        }
        common::check_ge(
            "bias_limit_rad_s",
            self.bias_limit_rad_s,
            0.0,
            "finite and >= 0",
        )?;
        common::check_ge("init_kp", self.init_kp, 0.0, "finite and >= 0")?;
        common::check_ge("init_period_s", self.init_period_s, 0.0, "finite and >= 0")?;
        Ok(())
    }
}

/// Everything of [`Mahony`] that changes per sample; [`Mahony::state`] / [`Mahony::set_state`]
/// round-trip it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MahonyState<T: Real> {
    /// Attitude `q_nav_body` (ENU).
    pub q_nav_body: Quat<T>,
    /// Estimated gyro bias `b̂` (measured rate − true rate), body frame, rad/s.
    pub gyr_bias_rad_s: Vec3<T>,
    /// The attitude has been initialized (from the accelerometer or by `set_attitude`).
    pub initialized: bool,
    /// The heading has been initialized (from the magnetometer or by `set_attitude`).
    pub heading_initialized: bool,
    /// Time since initialization, s (drives the fast-convergence phase; saturates).
    pub time_since_init_s: T,
}

impl<T: Real> Default for MahonyState<T> {
    fn default() -> Self {
        Self {
            q_nav_body: Quat::identity(),
            gyr_bias_rad_s: Vec3::zeros(),
            initialized: false,
            heading_initialized: false,
            time_since_init_s: T::zero(),
        }
    }
}

/// Mahony's PI complementary filter (see the [module docs](self) for the equations).
///
/// ```
/// use attitude::{Vec3, filter::{ImuSample, OrientationFilter, Status, mahony::{Mahony, MahonyParams}}};
/// let mut f = Mahony::<f64>::new(MahonyParams::default()).unwrap();
/// let s = ImuSample {
///     dt_s: 0.01,
///     gyr_rad_s: Vec3::zeros(),
///     acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)),
///     mag: Some(Vec3::new(0.0, 20.0, -40.0)),
/// };
/// let st = f.update(&s);
/// assert!(st.contains(Status::INITIALIZED | Status::ACC_USED | Status::MAG_USED));
/// assert!(f.attitude().angle() < 1e-12); // level, facing magnetic north
/// ```
#[derive(Clone, Debug)]
pub struct Mahony<T: Real> {
    params: MahonyParams<T>,
    state: MahonyState<T>,
    /// `(sin δ, cos δ, 0)` from `params.declination_rad` ([`common::mag_north_nav`]), computed
    /// when the parameters are set instead of on every sample.
    north_nav: Vec3<T>,
}

impl<T: Real> Mahony<T> {
    /// A filter with validated parameters, uninitialized (the first valid accelerometer sample
    /// sets the attitude).
    ///
    /// ```
    /// use attitude::filter::mahony::{Mahony, MahonyParams};
    /// let f = Mahony::<f32>::new(MahonyParams::default()).unwrap();
    /// assert!(!f.state().initialized);
    /// assert!(Mahony::<f32>::new(MahonyParams { ki: f32::NAN, ..Default::default() }).is_err());
    /// ```
    pub fn new(params: MahonyParams<T>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            state: MahonyState::default(),
            north_nav: common::mag_north_nav(params.declination_rad),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MahonyParams<T> {
        &self.params
    }

    /// Replaces the parameters (validated first; the state is kept).
    pub fn set_params(&mut self, params: MahonyParams<T>) -> Result<(), ParamError> {
        params.validate()?;
        self.params = params;
        self.north_nav = common::mag_north_nav(params.declination_rad);
        Ok(())
    }

    /// The full state.
    pub fn state(&self) -> MahonyState<T> {
        self.state
    }

    /// The state, unchecked (for [`super::multi`], which keeps it valid).
    pub(crate) fn state_mut(&mut self) -> &mut MahonyState<T> {
        &mut self.state
    }

    /// `(sin δ, cos δ, 0)` of the declination.
    pub(crate) fn north_nav(&self) -> &Vec3<T> {
        &self.north_nav
    }

    /// Restores a state from [`Self::state`]. Non-finite parts are replaced so the invariants
    /// hold: a non-finite or zero attitude → identity and uninitialized; a non-finite bias → 0;
    /// the bias is clamped to the anti-windup box.
    pub fn set_state(&mut self, state: MahonyState<T>) {
        let mut s = state;
        match common::try_unit_quat(s.q_nav_body.as_ref()) {
            Some(q) => s.q_nav_body = q,
            None => {
                s.q_nav_body = Quat::identity();
                s.initialized = false;
                s.heading_initialized = false;
            }
        }
        if !common::is_finite3(&s.gyr_bias_rad_s) {
            s.gyr_bias_rad_s = Vec3::zeros();
        }
        s.gyr_bias_rad_s = common::clamp_box(&s.gyr_bias_rad_s, self.params.bias_limit_rad_s);
        if !(s.time_since_init_s.is_finite_val() && s.time_since_init_s >= T::zero()) {
            s.time_since_init_s = T::zero();
        }
        self.state = s;
    }

    /// The estimated gyro bias `b̂` (measured − true rate), body frame, rad/s.
    pub fn gyr_bias_rad_s(&self) -> Vec3<T> {
        self.state.gyr_bias_rad_s
    }

    /// The vector error `e` at attitude `q` for one sample's directions.
    fn error(
        p: &MahonyParams<T>,
        north_nav: &Vec3<T>,
        q: &Quat<T>,
        acc: Option<&Vec3<T>>,
        mag: Option<&Vec3<T>>,
        st: &mut Status,
    ) -> Vec3<T> {
        let v_hat = crate::rotation::up_in_body(q);
        let mut e = Vec3::zeros();
        if let Some(a) = acc {
            e += a.cross(&v_hat);
            st.insert(Status::ACC_USED);
        }
        if let Some(m) = mag {
            // Weighted |m_h|²: the vertical component of Mahony's m̂ × m̂_ref (see the module
            // docs), so the heading gain is the paper's.
            let h = q * m;
            match common::heading_error_of(&h, north_nav) {
                Some((sin_a, _)) => {
                    let hn2 = h.x * h.x + h.y * h.y;
                    e += v_hat * (sin_a * hn2 * p.mag_weight);
                    st.insert(Status::MAG_USED);
                }
                None => st.insert(Status::MAG_ZERO),
            }
        }
        e
    }
}

impl<T: Real> OrientationFilter<T> for Mahony<T> {
    fn update(&mut self, sample: &ImuSample<T>) -> Status {
        let p = &self.params;
        let dt = sample.dt_s;
        if !common::dt_is_valid(dt) {
            return Status::DT_INVALID;
        }
        let mut st = Status::empty();
        let gyr_ok = common::is_finite3(&sample.gyr_rad_s);
        if !gyr_ok {
            st |= Status::GYR_INVALID;
        }
        let (acc, fa) = common::check_acc(
            sample.acc_m_s2.as_ref(),
            p.gravity_m_s2,
            p.acc_rejection_m_s2,
        );
        st |= fa;
        let (mag, fm) = match (p.use_mag, sample.mag.as_ref()) {
            (true, Some(m)) => common::check_mag(Some(m)),
            _ => (None, Status::empty()),
        };
        st |= fm;

        // Initialization from the first valid accelerometer (+ magnetometer) sample: the attitude
        // at this sample's time, so no propagation on this sample.
        if !self.state.initialized {
            if let Some(a) = acc {
                let (q, heading, fi) = common::initialize(&a, mag.as_ref(), p.declination_rad);
                self.state.q_nav_body = q;
                self.state.heading_initialized = heading;
                self.state.initialized = true;
                self.state.time_since_init_s = T::zero();
                return st | fi;
            }
        }
        if !gyr_ok {
            return st; // attitude held
        }

        // Tilt and heading error, evaluated at the gyro prediction for this sample's time (see
        // "Discretization" in the module docs). The magnetometer only corrects once the heading
        // exists; the first valid field after a tilt-only start snaps the heading instead.
        let mag_for_error = if self.state.heading_initialized && self.state.initialized {
            mag
        } else {
            None
        };
        let acc_for_error = if self.state.initialized { acc } else { None };
        let w_gyr = sample.gyr_rad_s - self.state.gyr_bias_rad_s;
        let q = self.state.q_nav_body;
        // The prediction is left unnormalized (its norm is 1 to rounding, and the errors below
        // are homogeneous in it); it is normalized only if it becomes the new attitude.
        let q_pred = match p.propagation {
            Propagation::Exp => {
                let th = w_gyr * dt;
                let Some((c, k)) = common::exp_coefficients(&th) else {
                    return st | Status::GYR_INVALID; // absurd rate: attitude held
                };
                Quat::new_unchecked(common::mul_exp_raw(&q, &th, c, k))
            }
            method => match common::propagate(&q, &w_gyr, dt, method) {
                Some(qp) => qp,
                None => return st | Status::GYR_INVALID,
            },
        };
        let e = Self::error(
            p,
            &self.north_nav,
            &q_pred,
            acc_for_error.as_ref(),
            mag_for_error.as_ref(),
            &mut st,
        );

        let fast = self.state.time_since_init_s < p.init_period_s;
        let kp = if fast { p.init_kp } else { p.kp };
        let mut q_new = None;
        if st.contains(Status::ACC_USED) || st.contains(Status::MAG_USED) {
            if !fast {
                let b = self.state.gyr_bias_rad_s - e * (p.ki * dt);
                self.state.gyr_bias_rad_s = common::clamp_box(&b, p.bias_limit_rad_s);
            }
            let corr = e * kp;
            if corr != Vec3::zeros() {
                // ω_c = ω − b̂ + Kp·e, with b̂ before this sample's integral update (eq. (32)).
                let w_c = w_gyr + corr;
                q_new = common::propagate(&q, &w_c, dt, p.propagation);
            }
        }
        // (`q_pred` is finite and of norm 1 to rounding, so this never falls back to `q`.)
        let q_new = q_new
            .or_else(|| common::try_unit_quat(q_pred.quaternion()))
            .unwrap_or(q);
        self.state.q_nav_body = q_new;
        st |= Status::GYR_USED;

        if self.state.initialized && !self.state.heading_initialized {
            if let Some(m) = mag {
                let (q, fh) = common::snap_heading(&self.state.q_nav_body, &m, p.declination_rad);
                if let Some(q) = q {
                    self.state.q_nav_body = q;
                    self.state.heading_initialized = true;
                }
                st |= fh;
            }
        }
        if self.state.initialized {
            let t = self.state.time_since_init_s + dt;
            if t.is_finite_val() && t < T::lit(1e9) {
                self.state.time_since_init_s = t;
            }
        }
        st
    }

    fn attitude(&self) -> Quat<T> {
        self.state.q_nav_body
    }

    /// Sets the attitude and marks tilt and heading initialized (no automatic initialization
    /// follows); the bias estimate is kept. A non-finite quaternion is ignored.
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        if let Some(q) = common::try_unit_quat(q_nav_body.as_ref()) {
            self.state.q_nav_body = q;
            self.state.initialized = true;
            self.state.heading_initialized = true;
            self.state.time_since_init_s = T::zero();
        }
    }

    fn reset(&mut self) {
        self.state = MahonyState::default();
    }
}

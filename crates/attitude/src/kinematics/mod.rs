//! Attitude-update methods: propagate `q_nav_body` over one update from gyro data.
//!
//! All methods solve the same kinematics (CONVENTIONS.md):
//!
//! ```text
//! dq/dt = ½ q ⊗ [0, ω_body] = Ω_b(ω)·q,
//!          ⎡ 0  −ωx −ωy −ωz ⎤
//! Ω_b = ½ ⎢ ωx  0   ωz −ωy ⎥
//!          ⎢ ωy −ωz  0   ωx ⎥
//!          ⎣ ωz  ωy −ωx  0  ⎦
//! ```
//!
//! Gyro data arrives as [`GyroInterval`]s: the interval `[t_k, t_{k+1}]` with the body rate at both
//! ends and, when the IMU delivers it, the angle increment `Δθ = ∫ω dt` over it. Rate methods use
//! the rates; increment methods use `Δθ` (formed from the rates by the trapezoid rule when absent).
//!
//! Every method implements [`AttitudeUpdate`]; [`Method`] names them at run time.

use crate::{Quat, Real, Vec3};

pub mod coning;
pub mod dcm_ode;
pub mod euler_ode;
pub mod quat_exp;
pub mod quat_rk;
pub mod rotvec;

pub use coning::{ConingCoefficients, ConingFamily};
pub use dcm_ode::DcmOde;
pub use euler_ode::EulerOde;
pub use quat_exp::ExpMap;
pub use quat_rk::{Rk1, Rk2, Rk4};
pub use rotvec::RotVec;

/// Gyro data over one sample interval `[t_k, t_{k+1}]` (body frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroInterval<T> {
    /// Length of the interval, seconds (> 0).
    pub dt_s: T,
    /// Body angular rate at `t_k`, rad/s.
    pub w_start_rad_s: Vec3<T>,
    /// Body angular rate at `t_{k+1}`, rad/s.
    pub w_end_rad_s: Vec3<T>,
    /// Angle increment `∫ω dt` over the interval, rad, when the IMU delivers it.
    pub dtheta_rad: Option<Vec3<T>>,
}

impl<T: Real> GyroInterval<T> {
    /// An interval from rate samples at its two ends.
    pub fn from_rates(dt_s: T, w_start_rad_s: Vec3<T>, w_end_rad_s: Vec3<T>) -> Self {
        Self {
            dt_s,
            w_start_rad_s,
            w_end_rad_s,
            dtheta_rad: None,
        }
    }

    /// An interval from an angle increment; the rate is taken as constant, `Δθ/dt`, over it.
    pub fn from_increment(dt_s: T, dtheta_rad: Vec3<T>) -> Self {
        let w = dtheta_rad / dt_s;
        Self {
            dt_s,
            w_start_rad_s: w,
            w_end_rad_s: w,
            dtheta_rad: Some(dtheta_rad),
        }
    }

    /// The angle increment: the delivered `Δθ`, or the trapezoid rule
    /// `(ω_start + ω_end)/2 · dt` (second-order accurate) when only rates are known.
    pub fn increment(&self) -> Vec3<T> {
        match self.dtheta_rad {
            Some(d) => d,
            None => (self.w_start_rad_s + self.w_end_rad_s) * (self.dt_s * T::lit(0.5)),
        }
    }
}

/// Why an update did not advance the attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum UpdateError {
    /// The method needs a different number of intervals per update.
    WrongIntervalCount {
        /// Intervals the method consumes per update.
        expected: usize,
        /// Intervals given.
        got: usize,
    },
    /// The Euler-angle equation is singular: `|cos θ|` fell below the method's threshold.
    EulerSingularity {
        /// The pitch at which the update stopped, radians.
        pitch_rad: f64,
    },
    /// A non-finite or non-positive `dt_s`, or a non-finite rate or increment.
    InvalidInput,
}

impl core::fmt::Display for UpdateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::WrongIntervalCount { expected, got } => {
                write!(
                    f,
                    "method needs {expected} gyro intervals per update, got {got}"
                )
            }
            Self::EulerSingularity { pitch_rad } => write!(
                f,
                "Euler-angle equation singular at pitch {:.3}° (cos θ ≈ 0: gimbal lock)",
                pitch_rad.to_degrees()
            ),
            Self::InvalidInput => write!(f, "non-finite gyro data or dt <= 0"),
        }
    }
}

impl core::error::Error for UpdateError {}

/// Propagate an attitude over one update from gyro data.
pub trait AttitudeUpdate<T: Real> {
    /// How many consecutive [`GyroInterval`]s one update consumes.
    fn intervals_per_update(&self) -> usize;
    /// The current attitude `q_nav_body` (normalized for output, whatever the method's state).
    fn attitude(&self) -> Quat<T>;
    /// Sets the attitude (and resets any internal history).
    fn set_attitude(&mut self, q_nav_body: &Quat<T>);
    /// Advances over `intervals` (exactly [`Self::intervals_per_update`] of them).
    /// On error the state is unchanged.
    fn update(&mut self, intervals: &[GyroInterval<T>]) -> Result<(), UpdateError>;
}

/// `q ⊗ exp(Δθ)`: the exact update for a constant rate, `Δθ = ω·dt` (rad, body frame).
///
/// ```
/// use attitude::{Quat, Vec3, kinematics::exp_step};
/// let q = exp_step(&Quat::<f64>::identity(), &Vec3::new(0.0, 0.0, core::f64::consts::PI));
/// assert!((q.angle() - core::f64::consts::PI).abs() < 1e-15);
/// ```
pub fn exp_step<T: Real>(q_nav_body: &Quat<T>, dtheta_body_rad: &Vec3<T>) -> Quat<T> {
    q_nav_body * crate::rotation::quat_from_rotvec(dtheta_body_rad)
}

/// The quaternion derivative `dq/dt = ½ q ⊗ [0, ω]` (`q` need not be unit).
#[inline(always)]
pub fn quat_derivative<T: Real>(
    q: &nalgebra::Quaternion<T>,
    w_body_rad_s: &Vec3<T>,
) -> nalgebra::Quaternion<T> {
    // nalgebra's Hamilton product `q ⊗ (0, ω)` written out term for term in its order,
    // zero terms included (`x·0 + y` can differ from `y` in the sign of an exact zero), so the
    // result is bit for bit the same; written out it inlines (nalgebra's operator did not).
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (wx, wy, wz) = (w_body_rad_s.x, w_body_rad_s.y, w_body_rad_s.z);
    let o = T::zero();
    let half = T::lit(0.5);
    nalgebra::Quaternion::new(
        (w * o - x * wx - y * wy - z * wz) * half,
        (w * wx + x * o + y * wz - z * wy) * half,
        (w * wy - x * wz + y * o + z * wx) * half,
        (w * wz + x * wy - y * wx + z * o) * half,
    )
}

/// First-order Runge-Kutta (explicit Euler) step, the tutorial's update as a *simultaneous* update
/// from the old `q` (the tutorial's C code updates in place; CONVENTIONS.md, slip 2):
///
/// ```text
/// q(t+T) = q(t) + T·Ω_b(ω(t))·q(t)          local error O(T²), global O(T)
/// ```
/// Not normalized.
#[inline(always)]
pub fn rk1_step<T: Real>(
    q: &nalgebra::Quaternion<T>,
    w_body_rad_s: &Vec3<T>,
    dt_s: T,
) -> nalgebra::Quaternion<T> {
    q + quat_derivative(q, w_body_rad_s) * dt_s
}

/// Second-order Runge-Kutta (Heun) step from the rates at both ends of the step:
///
/// ```text
/// k1 = f(q, ω₀),  k2 = f(q + T·k1, ω₁),  q(t+T) = q + T/2·(k1 + k2)     global error O(T²)
/// ```
/// Not normalized.
#[inline]
pub fn rk2_step<T: Real>(
    q: &nalgebra::Quaternion<T>,
    w0: &Vec3<T>,
    w1: &Vec3<T>,
    dt_s: T,
) -> nalgebra::Quaternion<T> {
    let k1 = quat_derivative(q, w0);
    let k2 = quat_derivative(&(q + k1 * dt_s), w1);
    q + (k1 + k2) * (dt_s * T::lit(0.5))
}

/// Classical fourth-order Runge-Kutta step with the rate at the start, middle and end of the step
/// (on sampled rates the middle one must be a real sample: averaging the end rates loses the
/// fourth order):
///
/// ```text
/// k1 = f(q, ω₀)   k2 = f(q + T/2·k1, ω½)   k3 = f(q + T/2·k2, ω½)   k4 = f(q + T·k3, ω₁)
/// q(t+T) = q + T/6·(k1 + 2k2 + 2k3 + k4)                              global error O(T⁴)
/// ```
/// Not normalized.
#[inline]
pub fn rk4_step<T: Real>(
    q: &nalgebra::Quaternion<T>,
    w0: &Vec3<T>,
    w_mid: &Vec3<T>,
    w1: &Vec3<T>,
    dt_s: T,
) -> nalgebra::Quaternion<T> {
    let half = T::lit(0.5);
    let k1 = quat_derivative(q, w0);
    let k2 = quat_derivative(&(q + k1 * (dt_s * half)), w_mid);
    let k3 = quat_derivative(&(q + k2 * (dt_s * half)), w_mid);
    let k4 = quat_derivative(&(q + k3 * dt_s), w1);
    q + (k1 + (k2 + k3) * T::lit(2.0) + k4) * (dt_s / T::lit(6.0))
}

/// Checks the interval count and that every `dt_s` is finite and positive and every rate and
/// increment finite.
pub(crate) fn check<T: Real>(
    intervals: &[GyroInterval<T>],
    expected: usize,
) -> Result<(), UpdateError> {
    if intervals.len() != expected {
        return Err(UpdateError::WrongIntervalCount {
            expected,
            got: intervals.len(),
        });
    }
    let fin = |v: &Vec3<T>| v.iter().all(|c| c.is_finite_val());
    for iv in intervals {
        let ok = iv.dt_s.is_finite_val()
            && iv.dt_s > T::zero()
            && fin(&iv.w_start_rad_s)
            && fin(&iv.w_end_rad_s)
            && iv.dtheta_rad.as_ref().map_or(true, fin);
        if !ok {
            return Err(UpdateError::InvalidInput);
        }
    }
    Ok(())
}

/// [`check`] for a method that takes exactly `N` intervals, returning them as an array so the
/// method destructures it instead of indexing (no bounds check, no panic path).
#[inline]
pub(crate) fn checked<T: Real, const N: usize>(
    intervals: &[GyroInterval<T>],
) -> Result<&[GyroInterval<T>; N], UpdateError> {
    check(intervals, N)?;
    intervals
        .try_into()
        .map_err(|_| UpdateError::WrongIntervalCount {
            expected: N,
            got: intervals.len(),
        })
}

/// A raw quaternion as a unit one, or `InvalidInput` if it is not finite or (near) zero.
pub(crate) fn renormalized_raw<T: Real>(
    q: &nalgebra::Quaternion<T>,
) -> Result<Quat<T>, UpdateError> {
    let q = finite_raw(*q)?;
    Quat::try_new(q, T::eps()).ok_or(UpdateError::InvalidInput)
}

/// A unit quaternion renormalized (removes accumulated rounding).
pub(crate) fn renormalized<T: Real>(q: &Quat<T>) -> Result<Quat<T>, UpdateError> {
    renormalized_raw(q.quaternion())
}

/// The quaternion if all its components are finite.
pub(crate) fn finite_raw<T: Real>(
    q: nalgebra::Quaternion<T>,
) -> Result<nalgebra::Quaternion<T>, UpdateError> {
    if q.coords.iter().all(|c| c.is_finite_val()) {
        Ok(q)
    } else {
        Err(UpdateError::InvalidInput)
    }
}

/// An attitude-update method chosen at run time (the CLI's `--method`).
///
/// Names (`FromStr`/`Display`): `rk1`, `rk1-normalized`, `rk2`, `rk4`, `exp`, `euler-angles`,
/// `dcm`, `rotvec`. `rotvec` alone is the 2-sample algorithm; `rotvec:N` (N = 1..4) and
/// `rotvec:N:optimal` / `rotvec:N:poly` choose the sample count and [`ConingFamily`].
/// `Display` writes rotation-vector methods in the full `rotvec:N:family` form.
///
/// ```
/// use attitude::kinematics::{Method, ConingFamily};
/// let m: Method = "rotvec:3:poly".parse().unwrap();
/// assert_eq!(m, Method::RotVec { samples: 3, family: ConingFamily::PolynomialFit });
/// assert_eq!(m.to_string().parse::<Method>().unwrap(), m);
/// assert_eq!("rk4".parse::<Method>().unwrap(), Method::Rk4);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// [`Rk1`] without normalization (the tutorial's update).
    Rk1,
    /// [`Rk1`] normalized after every step.
    Rk1Normalized,
    /// [`Rk2`] (Heun).
    Rk2,
    /// [`Rk4`] (two intervals per update).
    Rk4,
    /// [`ExpMap`].
    Exp,
    /// [`EulerOde`].
    EulerAngles,
    /// [`DcmOde`].
    Dcm,
    /// [`RotVec`] with `samples` (1..=4) intervals per update.
    RotVec {
        /// Intervals per update, 1..=4.
        samples: u8,
        /// Coefficient family.
        family: ConingFamily,
    },
}

impl Method {
    /// Every method (rotation vector with N = 1..4, both families for N ≥ 3).
    pub const ALL: [Method; 13] = [
        Method::Rk1,
        Method::Rk1Normalized,
        Method::Rk2,
        Method::Rk4,
        Method::Exp,
        Method::EulerAngles,
        Method::Dcm,
        Method::RotVec {
            samples: 1,
            family: ConingFamily::ConingOptimal,
        },
        Method::RotVec {
            samples: 2,
            family: ConingFamily::ConingOptimal,
        },
        Method::RotVec {
            samples: 3,
            family: ConingFamily::ConingOptimal,
        },
        Method::RotVec {
            samples: 3,
            family: ConingFamily::PolynomialFit,
        },
        Method::RotVec {
            samples: 4,
            family: ConingFamily::ConingOptimal,
        },
        Method::RotVec {
            samples: 4,
            family: ConingFamily::PolynomialFit,
        },
    ];

    /// `true` for the methods whose update is a function of the angle increments `Δθ` alone
    /// ([`GyroInterval::increment`]): `exp`, `dcm` and `rotvec`. They use a delivered `Δθ`
    /// (the `dth_*` columns) when there is one; the Runge-Kutta and Euler-angle methods use the
    /// rates at the interval ends.
    ///
    /// ```
    /// use attitude::kinematics::Method;
    /// assert!(Method::Dcm.uses_increment() && Method::Exp.uses_increment());
    /// assert!(!Method::Rk2.uses_increment());
    /// ```
    pub fn uses_increment(&self) -> bool {
        matches!(self, Method::Exp | Method::Dcm | Method::RotVec { .. })
    }
}

/// A method name that [`Method::from_str`](core::str::FromStr::from_str) does not know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownMethod;

impl core::fmt::Display for UnknownMethod {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(
            "unknown method (expected rk1, rk1-normalized, rk2, rk4, exp, euler-angles, dcm, \
             rotvec, rotvec:N or rotvec:N:optimal|poly with N = 1..4)",
        )
    }
}

impl core::error::Error for UnknownMethod {}

impl core::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "rk1" => Method::Rk1,
            "rk1-normalized" => Method::Rk1Normalized,
            "rk2" => Method::Rk2,
            "rk4" => Method::Rk4,
            "exp" => Method::Exp,
            "euler-angles" => Method::EulerAngles,
            "dcm" => Method::Dcm,
            "rotvec" => Method::RotVec {
                samples: 2,
                family: ConingFamily::ConingOptimal,
            },
            _ => {
                let rest = s.strip_prefix("rotvec:").ok_or(UnknownMethod)?;
                let (n, fam) = match rest.split_once(':') {
                    Some((n, f)) => (n, Some(f)),
                    None => (rest, None),
                };
                let samples: u8 = n.parse().map_err(|_| UnknownMethod)?;
                let family = match fam {
                    None | Some("optimal") => ConingFamily::ConingOptimal,
                    Some("poly") => ConingFamily::PolynomialFit,
                    Some(_) => return Err(UnknownMethod),
                };
                ConingCoefficients::new(samples, family).ok_or(UnknownMethod)?;
                Method::RotVec { samples, family }
            }
        })
    }
}

impl core::fmt::Display for Method {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Method::Rk1 => f.write_str("rk1"),
            Method::Rk1Normalized => f.write_str("rk1-normalized"),
            Method::Rk2 => f.write_str("rk2"),
            Method::Rk4 => f.write_str("rk4"),
            Method::Exp => f.write_str("exp"),
            Method::EulerAngles => f.write_str("euler-angles"),
            Method::Dcm => f.write_str("dcm"),
            Method::RotVec { samples, family } => write!(f, "rotvec:{samples}:{}", family.name()),
        }
    }
}

/// Any of the methods, chosen at run time, without allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator<T: Real> {
    /// [`Rk1`] (either normalization setting).
    Rk1(Rk1<T>),
    /// [`Rk2`].
    Rk2(Rk2<T>),
    /// [`Rk4`].
    Rk4(Rk4<T>),
    /// [`ExpMap`].
    Exp(ExpMap<T>),
    /// [`EulerOde`].
    EulerAngles(EulerOde<T>),
    /// [`DcmOde`].
    Dcm(DcmOde<T>),
    /// [`RotVec`].
    RotVec(RotVec<T>),
}

impl<T: Real> Integrator<T> {
    /// The integrator for `method` starting at `q0`; [`UnknownMethod`] for a `RotVec` whose
    /// sample count is outside 1..=4 (the only `Method` values without an integrator).
    ///
    /// ```
    /// use attitude::{Quat, kinematics::{ConingFamily, Integrator, Method}};
    /// assert!(Integrator::<f64>::new(Method::Dcm, Quat::identity()).is_ok());
    /// let bad = Method::RotVec { samples: 5, family: ConingFamily::ConingOptimal };
    /// assert!(Integrator::<f64>::new(bad, Quat::identity()).is_err());
    /// ```
    pub fn new(method: Method, q0: Quat<T>) -> Result<Self, UnknownMethod> {
        Ok(match method {
            Method::Rk1 => Self::Rk1(Rk1::new(q0, false)),
            Method::Rk1Normalized => Self::Rk1(Rk1::new(q0, true)),
            Method::Rk2 => Self::Rk2(Rk2::new(q0)),
            Method::Rk4 => Self::Rk4(Rk4::new(q0)),
            Method::Exp => Self::Exp(ExpMap::new(q0)),
            Method::EulerAngles => Self::EulerAngles(EulerOde::new(q0)),
            Method::Dcm => Self::Dcm(DcmOde::new(q0)),
            Method::RotVec { samples, family } => {
                Self::RotVec(RotVec::new(q0, samples, family).ok_or(UnknownMethod)?)
            }
        })
    }

    fn inner(&self) -> &dyn AttitudeUpdate<T> {
        match self {
            Self::Rk1(m) => m,
            Self::Rk2(m) => m,
            Self::Rk4(m) => m,
            Self::Exp(m) => m,
            Self::EulerAngles(m) => m,
            Self::Dcm(m) => m,
            Self::RotVec(m) => m,
        }
    }

    fn inner_mut(&mut self) -> &mut dyn AttitudeUpdate<T> {
        match self {
            Self::Rk1(m) => m,
            Self::Rk2(m) => m,
            Self::Rk4(m) => m,
            Self::Exp(m) => m,
            Self::EulerAngles(m) => m,
            Self::Dcm(m) => m,
            Self::RotVec(m) => m,
        }
    }
}

impl<T: Real> AttitudeUpdate<T> for Integrator<T> {
    fn intervals_per_update(&self) -> usize {
        self.inner().intervals_per_update()
    }
    fn attitude(&self) -> Quat<T> {
        self.inner().attitude()
    }
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        self.inner_mut().set_attitude(q_nav_body)
    }
    fn update(&mut self, intervals: &[GyroInterval<T>]) -> Result<(), UpdateError> {
        self.inner_mut().update(intervals)
    }
}

//! Madgwick's gradient-descent orientation filter, 6D (IMU) and 9D (MARG).
//!
//! S. O. H. Madgwick, A. J. L. Harrison, R. Vaidyanathan, *Estimation of IMU and MARG orientation
//! using a gradient descent algorithm*, IEEE Int. Conf. on Rehabilitation Robotics (ICORR), 2011,
//! doi:10.1109/ICORR.2011.5975346; and S. O. H. Madgwick, *An efficient orientation filter for
//! inertial and inertial/magnetic sensor arrays*, report, University of Bristol, 2010
//! (eq. numbers below are the report's).
//!
//! # Frames: the paper's and ours
//!
//! The paper's `ˢₑq` rotates earth vectors into the sensor frame by `ˢv = ˢₑq* ⊗ ᴱv ⊗ ˢₑq`
//! and obeys `ˢₑq̇ = ½ ˢₑq ⊗ ˢω` (eq. 11–12): the same algebra as our `q_nav_body`
//! (`v_body = q* ⊗ v_nav ⊗ q`, `q̇ = ½ q ⊗ ω_body`), so no conjugation is needed. The earth frame
//! differs: the paper takes gravity on `ẑ` and the earth field as `(b_x, 0, b_z)` — x towards
//! magnetic north, z up, i.e. **NWU**. Ours is **ENU** with y = magnetic north, so the reference
//! field becomes `(0, b_y, b_z)` (rotated by the declination when one is set) and the gravity
//! objective keeps `ẑ` (the accelerometer measures specific force, up):
//!
//! ```text
//! f(q, d, s) = q* ⊗ d ⊗ q − s = Cᵀ(q)·d − s                           (report eq. 25)
//! f_g = f(q, ẑ, â)                                                     (eq. 26–27, ENU same)
//! h   = q ⊗ m̂ ⊗ q*,   d_b = ‖(h_x, h_y)‖·(sin δ, cos δ, 0) + (0, 0, h_z)   (eq. 45–46, ENU y north)
//! f_b = f(q, d_b, m̂)
//! ∇f  = Jᵀ(q, d)·f(q, d, s),  J = ∂(Cᵀd)/∂(w, x, y, z)                   (eq. 20, 28–31 for general d)
//! ```
//!
//! `d_b` is built exactly from the normalized `h`: the original C code's `_2bx`/`_2bz`
//! variables hold `b` but are used as if they held `2b` (dlaidig/broad issue #1); that factor-2
//! slip is not reproduced.
//!
//! # Update (one sample, `T = dt_s`)
//!
//! ```text
//! q̇_ε  = −β · ∇f / ‖∇f‖                                           (eq. 43–44)
//! q     ← normalize(q + (½ q ⊗ ω + q̇_ε)·T)
//! ```
//! implemented as a corrected body rate: the tangent part of `∇f` maps to the body-rate gradient
//! `g = ½·vec(q* ⊗ ∇f)`, and `ω_c = ω − 2β·g/‖g‖`, propagated with [`Propagation`](super::Propagation) (Exp by default).
//! This differs from the paper's step in four documented ways:
//! - **gradient at the prediction.** `∇f` is evaluated at the gyro prediction
//!   `q⁻ = propagate(q_{k−1}, ω, T)` (the attitude at the measurement's time), not at `q_{k−1}`;
//!   the latter settles one sample behind the truth during rotation (see [`super::mahony`],
//!   "Discretization").
//! - **no overshoot.** The step `2β·T` is limited to `‖g‖` (the first-order distance to the
//!   minimum, rad), so at convergence the normalized step does not dither by `±2β·T` around it
//!   (with noise-free data the paper's step never settles; at exactly zero gradient the original
//!   C code divides by zero). Identical to the paper whenever `2β·T < ‖g‖`.
//! - **normalization of the rotational part only.** The paper's algebraic form of `Cᵀd` (with
//!   `1 − 2(y² + z²)` diagonals) gives `∇f` a radial component that only changes `‖q‖`, which the
//!   final normalization removes; but it enters `‖∇f‖`, so the paper's effective correction rate
//!   varies with the tilt. Here `‖q̇_ε‖ = β` always (β is exactly the convergence rate of the
//!   quaternion, rad/s, as the paper intends). Published β tunings therefore transfer only
//!   approximately.
//! - **heading-only magnetometer.** The paper's `f_b` gradient has tilt components (`d_b × h` is
//!   not vertical when the field is disturbed), so a magnetic disturbance tilts the attitude. Its
//!   body-rate gradient is projected on the estimated vertical `v̂`: `g_b ← (g_b·v̂)·v̂`, so the
//!   magnetometer changes the heading only.
//!
//! The exact identity `½·vec(q* ⊗ Jᵀf_g) = v̂ × â` (a unit test checks it) shows the 6D filter is
//! Mahony's proportional law with a normalized error and gain 2β.
//! The update evaluates the body-rate gradients in that closed form, `(Cᵀ(q)·d) × s` (`v̂ × â`
//! for gravity), which equals the paper's `½·vec(q* ⊗ Jᵀf)` for a unit `q` and costs about a
//! fifth of it; [`gradient`] keeps the paper's form for reference, and the tests check the two
//! agree.

use super::common;
use super::complementary::{Aiding, Complementary, ComplementaryState, Correction};
use super::{CommonParams, Status};
use crate::{ParamError, Quat, Real, StateError, Vec3};
use nalgebra::Quaternion;

/// Tuning of [`Madgwick`]. Check with [`MadgwickParams::validate`] (the constructor does).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct MadgwickParams<T> {
    /// β, rad/s: the rate at which the gradient step moves the quaternion (`‖q̇_ε‖`), i.e. half
    /// the body-rate correction. Larger: faster convergence, more noise. Default 0.1 (a common
    /// choice; the paper suggests `√(3/4)·ω̃` for gyro error ω̃; the BROAD benchmark's tuned value
    /// for its implementation is 0.12). `≥ 0`.
    pub beta_rad_s: T,
    /// β used for the first `common.init_period_s` seconds after initialization, rad/s.
    /// Default 2.5. `≥ 0`.
    pub init_beta_rad_s: T,
    /// The options every filter has (magnetometer use, declination, gravity, acceleration
    /// gate, fast-convergence period, propagation, sensor limits).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub common: CommonParams<T>,
}

impl<T: Real> MadgwickParams<T> {
    /// Checks every field's range: the common block ([`CommonParams::validate`]), then the
    /// gains (see the field docs).
    ///
    /// ```
    /// use attitude::filter::madgwick::MadgwickParams;
    /// assert!(MadgwickParams::<f64>::default().validate().is_ok());
    /// let bad = MadgwickParams { beta_rad_s: f64::INFINITY, ..Default::default() };
    /// assert_eq!(bad.validate().unwrap_err().name, "beta_rad_s");
    /// ```
    pub fn validate(&self) -> Result<(), ParamError> {
        self.common.validate()?;
        common::check_ge("beta_rad_s", self.beta_rad_s, 0.0, "finite and >= 0")?;
        common::check_ge(
            "init_beta_rad_s",
            self.init_beta_rad_s,
            0.0,
            "finite and >= 0",
        )?;
        Ok(())
    }
}

impl<T: Real> Default for MadgwickParams<T> {
    fn default() -> Self {
        Self {
            beta_rad_s: T::lit(0.1),
            init_beta_rad_s: T::lit(2.5),
            common: CommonParams::default(),
        }
    }
}

/// Everything of [`Madgwick`] that changes per sample: exactly the skeleton's state.
pub type MadgwickState<T> = ComplementaryState<T>;

/// The paper's gradient `∇f = Jᵀ·f` of `f(q) = Cᵀ(q)·d − s` over the quaternion components
/// `(w, x, y, z)` (report eq. 20, 25, 28–31 for a general reference `d`), with the paper's
/// algebraic form of `Cᵀd` (unit `q` assumed):
///
/// ```text
/// f₁ = (1 − 2(y²+z²))d_x + 2(xy + wz)d_y + 2(xz − wy)d_z − s_x
/// f₂ = 2(xy − wz)d_x + (1 − 2(x²+z²))d_y + 2(yz + wx)d_z − s_y
/// f₃ = 2(xz + wy)d_x + 2(yz − wx)d_y + (1 − 2(x²+y²))d_z − s_z
/// ```
/// Returned as a quaternion `(w, x, y, z)` of partial derivatives.
pub fn gradient<T: Real>(q: &Quat<T>, d: &Vec3<T>, s: &Vec3<T>) -> Quaternion<T> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let two = T::lit(2.0);
    let four = T::lit(4.0);
    let one = T::one();
    let f1 = (one - two * (y * y + z * z)) * d.x
        + two * (x * y + w * z) * d.y
        + two * (x * z - w * y) * d.z
        - s.x;
    let f2 = two * (x * y - w * z) * d.x
        + (one - two * (x * x + z * z)) * d.y
        + two * (y * z + w * x) * d.z
        - s.y;
    let f3 = two * (x * z + w * y) * d.x
        + two * (y * z - w * x) * d.y
        + (one - two * (x * x + y * y)) * d.z
        - s.z;
    // Rows of J: ∂f_i/∂(w, x, y, z).
    let j1 = [
        two * (z * d.y - y * d.z),
        two * (y * d.y + z * d.z),
        -four * y * d.x + two * (x * d.y - w * d.z),
        -four * z * d.x + two * (w * d.y + x * d.z),
    ];
    let j2 = [
        two * (x * d.z - z * d.x),
        two * (y * d.x + w * d.z) - four * x * d.y,
        two * (x * d.x + z * d.z),
        two * (y * d.z - w * d.x) - four * z * d.y,
    ];
    let j3 = [
        two * (y * d.x - x * d.y),
        two * (z * d.x - w * d.y) - four * x * d.z,
        two * (w * d.x + z * d.y) - four * y * d.z,
        two * (x * d.x + y * d.y),
    ];
    let g = |k: usize| j1[k] * f1 + j2[k] * f2 + j3[k] * f3;
    Quaternion::new(g(0), g(1), g(2), g(3))
}

/// The body-rate form of a quaternion gradient: `½·vec(q* ⊗ ∇f)` (the radial part drops out).
/// The filter uses its closed form (see `MadgwickParams::correction`); the tests check the two agree.
#[cfg(test)]
fn body_gradient<T: Real>(q: &Quat<T>, grad: &Quaternion<T>) -> Vec3<T> {
    (q.quaternion().conjugate() * grad).imag() * T::lit(0.5)
}

/// Madgwick's gradient-descent filter (see the [module docs](self)).
///
/// ```
/// use attitude::{Vec3, filter::{ImuSample, OrientationFilter, Status, madgwick::{Madgwick, MadgwickParams}}};
/// let mut f = Madgwick::<f32>::new(MadgwickParams::default()).unwrap();
/// let s = ImuSample { dt_s: 0.01, gyr_rad_s: Vec3::zeros(), acc_m_s2: Some(Vec3::new(0.0, 0.0, 9.81)), mag: None };
/// assert!(f.update(&s).contains(Status::INITIALIZED));
/// assert!(f.update(&s).contains(Status::GYR_USED | Status::ACC_USED));
/// assert!(f.attitude().angle() < 1e-6);
/// ```
pub type Madgwick<T> = Complementary<T, MadgwickParams<T>>;

impl<T: Real> Madgwick<T> {
    /// The full state.
    pub fn state(&self) -> MadgwickState<T> {
        *self.parts().0
    }

    /// Restores a state from [`Self::state`] under the restore policy ([`crate::filter`],
    /// "Saving and restoring a state"): refused (`Err`, the filter unchanged) when a number is
    /// not finite or the attitude is not a rotation ([`ComplementaryState::restorable`]).
    pub fn set_state(&mut self, state: MadgwickState<T>) -> Result<(), StateError> {
        self.set_parts(state.restorable()?, ());
        Ok(())
    }
}

/// Madgwick's correction for the [skeleton](super::complementary): the normalized gradient step (no
/// state of its own).
impl<T: Real> Correction<T> for MadgwickParams<T> {
    type Extra = ();

    fn common(&self) -> &CommonParams<T> {
        &self.common
    }

    fn check(&self) -> Result<(), ParamError> {
        self.validate()
    }

    /// `ω` (Madgwick's filter estimates no bias).
    #[inline]
    fn predicted_rate(&self, _: &(), gyr_rad_s: &Vec3<T>) -> Vec3<T> {
        *gyr_rad_s
    }

    /// The corrective body rate `−min(2β, ‖g‖/T)·g/‖g‖` at the prediction (zero when the
    /// gradient vanishes); β is `init_beta_rad_s` in the fast phase.
    #[inline]
    fn correction(&self, _: &mut (), x: &Aiding<'_, T>, st: &mut Status) -> Vec3<T> {
        let (q, dt) = (x.q_pred, x.dt_s);
        let beta = if x.fast {
            self.init_beta_rad_s
        } else {
            self.beta_rad_s
        };
        // The body-rate gradients in closed form: for a unit `q`,
        // `½·vec(q* ⊗ Jᵀ(q, d)·f(q, d, s)) = (Cᵀ(q)·d) × s` exactly (so `v̂ × â` for gravity).
        // `gradient` + `body_gradient` compute the same thing the paper's way (about 110 more
        // flops); the unit tests `gradient_matches_cross_product` pin the identity.
        let v_hat = crate::rotation::up_in_body(q);
        let mut g = Vec3::zeros();
        if let Some(a) = x.acc_unit {
            g += v_hat.cross(a);
            st.insert(Status::ACC_USED);
        }
        if let Some(m) = x.mag_unit {
            let h = q * m;
            let hn = (h.x * h.x + h.y * h.y).sqrt_ieee();
            if hn >= T::lit(common::MAG_MIN_HORIZONTAL) {
                let d_b = x.north_nav * hn + Vec3::new(T::zero(), T::zero(), h.z);
                let g_b = q.inverse_transform_vector(&d_b).cross(m);
                g += v_hat * g_b.dot(&v_hat);
                st.insert(Status::MAG_USED);
            } else {
                st.insert(Status::MAG_ZERO);
            }
        }
        // −min(2β, ‖g‖/T)·g/‖g‖ = −g·min(2β/‖g‖, 1/T): one square root and one division.
        let full = T::lit(2.0) * beta;
        match common::unit_and_norm(&g) {
            Some((u, n)) => {
                if full * dt > n {
                    -g / dt
                } else {
                    -u * full
                }
            }
            None => Vec3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{up_in_body, EulerZyx};

    /// The paper-form gradient, mapped to body rates, equals the exact `v̂ × â` (checks J).
    #[test]
    fn gradient_matches_cross_product() {
        let q = EulerZyx::new(0.7_f64, -0.4, 2.1).to_quat();
        let a = Vec3::new(0.3, -0.5, 0.8).normalize();
        let g = body_gradient(&q, &gradient(&q, &Vec3::z(), &a));
        let expect = up_in_body(&q).cross(&a);
        assert!((g - expect).norm() < 1e-14, "{g} vs {expect}");
        // General reference: body gradient of ½|Cᵀd − s|² is (Cᵀd) × s.
        let d = Vec3::new(0.2, 0.5, -0.8);
        let s = Vec3::new(-0.1, 0.9, 0.3);
        let g = body_gradient(&q, &gradient(&q, &d, &s));
        let expect = (q.inverse() * d).cross(&s);
        assert!((g - expect).norm() < 1e-14, "{g} vs {expect}");
    }

    /// Finite differences of ½|f|² over the quaternion components confirm J (rows and signs).
    #[test]
    fn gradient_matches_finite_differences() {
        let q = EulerZyx::new(-0.3_f64, 0.9, -1.2).to_quat();
        let d = Vec3::new(0.1, 0.4, -0.9);
        let s = Vec3::new(0.5, 0.1, 0.6);
        let cost = |c: [f64; 4]| {
            let (w, x, y, z) = (c[0], c[1], c[2], c[3]);
            let f1 = (1.0 - 2.0 * (y * y + z * z)) * d.x
                + 2.0 * (x * y + w * z) * d.y
                + 2.0 * (x * z - w * y) * d.z
                - s.x;
            let f2 = 2.0 * (x * y - w * z) * d.x
                + (1.0 - 2.0 * (x * x + z * z)) * d.y
                + 2.0 * (y * z + w * x) * d.z
                - s.y;
            let f3 = 2.0 * (x * z + w * y) * d.x
                + 2.0 * (y * z - w * x) * d.y
                + (1.0 - 2.0 * (x * x + y * y)) * d.z
                - s.z;
            0.5 * (f1 * f1 + f2 * f2 + f3 * f3)
        };
        let c0 = [q.w, q.i, q.j, q.k];
        let g = gradient(&q, &d, &s);
        let g = [g.w, g.i, g.j, g.k];
        for k in 0..4 {
            let (mut cp, mut cm) = (c0, c0);
            cp[k] += 1e-6;
            cm[k] -= 1e-6;
            let fd = (cost(cp) - cost(cm)) / 2e-6;
            assert!((fd - g[k]).abs() < 1e-8, "component {k}: {fd} vs {}", g[k]);
        }
    }
}

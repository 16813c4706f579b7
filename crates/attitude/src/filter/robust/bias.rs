//! The Kalman filter of the gyro's bias and scale-factor error (body frame).
//!
//! **Model** (Brown & Hwang, *Introduction to Random Signals and Applied Kalman Filtering*,
//! random-walk bias model): the bias `b` is a random walk, `P += σ_rw²·dt·I` per gyro sample
//! (each variance capped at `σ_init²`); the scale-factor error per body axis `k`
//! (`ω_i = (1 + k_i)·(ω_m − b)_i`) is a constant with prior `σ_k`. The joint covariance of their
//! errors `(e_b, e_k)` is the 6×6 `P₆` ([`BiasFilter::joint_cov`]).
//!
//! **Measurements**, each a rate or an angle against the estimate before the update:
//! - at **rest** ([`rest`](super::rest)): the low-passed gyro `ω_lp = b` with noise `σ_rest`
//!   ([`BiasFilter::rest_update`]);
//! - in **motion**: the inclination correction, in blocks ([`motion`](super::motion));
//! - optionally the heading correction while the field is undisturbed
//!   ([`mag`](super::mag), `mag_bias_estimation`).
//!
//! Measurement noise is specified as a 1 s average and scaled with `dt` (`R = σ²·1 s/dt` for a
//! rate measurement), so the information per second — and the filter's behaviour — does not
//! depend on the sampling rate. The updates are sequential scalar updates (equivalent to the
//! joint update for a diagonal `R`), so no matrix is inverted ([`BiasFilter::update`]).

use super::{vec_ok, Mat6, RobustParams, Vec6};
use crate::filter::common::{self, is_finite3};
use crate::{Mat3, Real, Vec3};

/// The scale-factor estimate is clipped to this many prior σ (a larger error is a fault of the
/// calibration, not an error to track).
const GYR_SCALE_CLIP_SIGMAS: f64 = 5.0;

/// The estimates of the gyro's bias and scale-factor error and their covariances (part of
/// [`RobustState`](super::RobustState)).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BiasFilter<T: Real> {
    /// Gyro bias estimate, rad/s (body frame).
    pub bias_rad_s: Vec3<T>,
    /// Covariance of the gyro bias estimate, (rad/s)².
    pub bias_p: Mat3<T>,
    /// The gyro's scale-factor errors per body axis `k` (`ω_i = (1 + k_i)·(ω_m − b)_i`).
    pub gyr_scale_error: Vec3<T>,
    /// Covariance of `k`.
    pub gyr_scale_p: Mat3<T>,
    /// Covariance of the bias (rows) and `k` (columns), rad/s.
    pub gyr_scale_bias_cov: Mat3<T>,
}

impl<T: Real> BiasFilter<T> {
    /// Zero bias with covariance `σ_init²·I`, zero scale-factor error with variance `σ_k²·I`.
    pub fn initial(bias_sigma_init_rad_s: T, gyr_scale_error_sigma: T) -> Self {
        Self {
            bias_rad_s: Vec3::zeros(),
            bias_p: Mat3::identity() * (bias_sigma_init_rad_s * bias_sigma_init_rad_s),
            gyr_scale_error: Vec3::zeros(),
            gyr_scale_p: Mat3::identity() * (gyr_scale_error_sigma * gyr_scale_error_sigma),
            gyr_scale_bias_cov: Mat3::zeros(),
        }
    }

    /// `true` when every float is finite.
    pub fn is_finite(&self) -> bool {
        is_finite3(&self.bias_rad_s)
            && self.bias_p.iter().all(|c| c.is_finite_val())
            && is_finite3(&self.gyr_scale_error)
            && self.gyr_scale_p.iter().all(|c| c.is_finite_val())
            && self.gyr_scale_bias_cov.iter().all(|c| c.is_finite_val())
    }

    /// The bounds of the bias estimate (`bias_clip_rad_s`) and of the scale-factor estimate
    /// (`GYR_SCALE_CLIP_SIGMAS` prior σ).
    pub fn clip_limits(p: &RobustParams<T>) -> (T, T) {
        (
            p.bias_clip_rad_s,
            p.gyr_scale_error_sigma * T::lit(GYR_SCALE_CLIP_SIGMAS),
        )
    }

    /// Clips both estimates to [`Self::clip_limits`] (a restored state).
    pub fn clip(&mut self, p: &RobustParams<T>) {
        let (clip, k_clip) = Self::clip_limits(p);
        self.bias_rad_s = common::clamp_box(&self.bias_rad_s, clip);
        self.gyr_scale_error = common::clamp_box(&self.gyr_scale_error, k_clip);
    }

    /// The joint covariance of the bias error and the scale-factor errors `(e_b, e_k)`.
    pub fn joint_cov(&self) -> Mat6<T> {
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.bias_p);
        m.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&self.gyr_scale_bias_cov);
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.gyr_scale_bias_cov.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.gyr_scale_p);
        m
    }

    /// The random-walk prediction over one gyro step: `P_b += q·I` (`q = σ_rw²·dt`), each
    /// bias variance then kept at most `max_var` (its row and column scaled down).
    #[inline]
    pub fn predict(&mut self, q: T, max_var: T) {
        for i in 0..3 {
            self.bias_p[(i, i)] += q;
        }
        limit_covariance(&mut self.bias_p, &mut self.gyr_scale_bias_cov, max_var);
    }

    /// The rest measurement `ω_lp = b` (the rest detector's low-passed gyro), noise
    /// `σ_rest²·1 s/dt` per axis.
    #[inline]
    pub fn rest_update(&mut self, p: &RobustParams<T>, gyr_lp_rad_s: &Vec3<T>, dt_s: T) {
        let r = p.bias_sigma_rest_rad_s * p.bias_sigma_rest_rad_s / dt_s;
        let e = gyr_lp_rad_s - self.bias_rad_s;
        let z = T::zero();
        let hs = [Vec3::x(), Vec3::y(), Vec3::z()].map(|h| Vec6::new(h.x, h.y, h.z, z, z, z));
        self.update(p, &hs, &[e.x, e.y, e.z], r, None, None);
    }

    /// Sequential scalar Kalman updates of the bias and the scale-factor error with
    /// measurements `z_i = h_iᵀ·(e_b, e_k) + v`, `v ~ N(0, r)`, where `(e_b, e_k)` is the error
    /// of the estimate *before* this call (`h_i = (h_b, 0)` for a measurement of the bias alone;
    /// with the scale-factor variance 0 the bias update is the 3-state one). With
    /// `keep_axis = Some(u)` (unit) the bias part of the gain is projected so that the bias
    /// component along `u` is not changed (in the spirit of observability-constrained filters,
    /// e.g. Hesch et al., *Consistency analysis and improvement of vision-aided inertial
    /// navigation*, IEEE T-RO 30(1), 2014, for the unobservable yaw of VINS), and the covariance
    /// follows by the Joseph form. `ph0`: `P·h₀` if the caller has formed it with the current
    /// `P` (the same product, so the same bits). The estimates are kept within
    /// [`Self::clip_limits`] of `params`. Each call site has its own `N`, so inlining it
    /// duplicates no code.
    #[inline(always)]
    pub fn update<const N: usize>(
        &mut self,
        params: &RobustParams<T>,
        hs: &[Vec6<T>; N],
        zs: &[T; N],
        r: T,
        keep_axis: Option<Vec3<T>>,
        ph0: Option<Vec6<T>>,
    ) {
        let mut p = self.joint_cov();
        let mut delta = Vec6::zeros();
        for (i, (h, z)) in hs.iter().zip(zs).enumerate() {
            let ph = match ph0 {
                Some(ph) if i == 0 => ph,
                _ => p * h,
            };
            let sv = h.dot(&ph) + r;
            if !(sv > T::zero() && sv.is_finite_val()) {
                continue;
            }
            let innov = *z - h.dot(&delta);
            match keep_axis {
                None => {
                    let k = ph / sv;
                    delta += k * innov;
                    // The upper triangle of `P −= k·phᵀ` (symmetric; mirrored below).
                    for j in 0..6 {
                        for i in 0..=j {
                            p[(i, j)] -= k[i] * ph[j];
                        }
                    }
                }
                Some(u) => {
                    // Gain projected off `u` (its bias part); Joseph form, valid for any gain,
                    // expanded for the symmetric P (hᵀP = phᵀ) into a rank-2 update, three outer
                    // products instead of two matrix products:
                    // (I − k hᵀ) P (I − k hᵀ)ᵀ + r k kᵀ = P − k phᵀ − ph kᵀ + (hᵀph + r) k kᵀ.
                    let mut k = ph / sv;
                    let along = u.x * k[0] + u.y * k[1] + u.z * k[2];
                    for j in 0..3 {
                        k[j] -= u[j] * along;
                    }
                    delta += k * innov;
                    // Entry by entry in the order of `P += k·kᵀ·sv − k·phᵀ − (k·phᵀ)ᵀ`, the
                    // upper triangle (symmetric; mirrored below).
                    for j in 0..6 {
                        for i in 0..=j {
                            p[(i, j)] += k[i] * k[j] * sv - k[i] * ph[j] - k[j] * ph[i];
                        }
                    }
                }
            }
            // The upper triangle mirrored (the updates keep only it; the next row's `P·h`
            // reads the whole matrix).
            for j in 0..6 {
                for i in 0..j {
                    p[(j, i)] = p[(i, j)];
                }
            }
        }
        self.store(params, p, &delta);
    }

    /// Takes the covariance `p` after an update (its variances kept positive, a used-up
    /// scale-factor variance zeroed with its row and column) and adds `delta` to the estimates
    /// where the result is finite, clipped to [`Self::clip_limits`].
    #[inline(always)]
    fn store(&mut self, params: &RobustParams<T>, mut p: Mat6<T>, delta: &Vec6<T>) {
        for i in 0..3 {
            if !(p[(i, i)] > T::zero()) {
                p[(i, i)] = T::eps() * T::eps();
            }
        }
        for i in 3..6 {
            if !(p[(i, i)] > T::zero()) {
                // No scale-factor estimate (σ_k = 0), or its variance used up: nothing to move.
                for j in 0..6 {
                    p[(i, j)] = T::zero();
                    p[(j, i)] = T::zero();
                }
            }
        }
        self.bias_p = p.fixed_view::<3, 3>(0, 0).into_owned();
        self.gyr_scale_bias_cov = p.fixed_view::<3, 3>(0, 3).into_owned();
        self.gyr_scale_p = p.fixed_view::<3, 3>(3, 3).into_owned();
        let (b_clip, k_clip) = Self::clip_limits(params);
        let b = self.bias_rad_s + Vec3::new(delta[0], delta[1], delta[2]);
        if vec_ok(&b) {
            self.bias_rad_s = common::clamp_box(&b, b_clip);
        }
        let k = self.gyr_scale_error + Vec3::new(delta[3], delta[4], delta[5]);
        if vec_ok(&k) {
            self.gyr_scale_error = common::clamp_box(&k, k_clip);
        }
    }
}

/// Keeps each bias variance at most `max` by scaling its row and column, and the bias's
/// covariance with the scale-factor error `cross` with it (`D·P·D` with `D` diagonal stays
/// positive semi-definite).
fn limit_covariance<T: Real>(p: &mut Mat3<T>, cross: &mut Mat3<T>, max: T) {
    for i in 0..3 {
        let v = p[(i, i)];
        if v > max {
            let f = (max / v).sqrt_ieee();
            for j in 0..3 {
                p[(i, j)] *= f;
                p[(j, i)] *= f;
            }
            for j in 0..3 {
                cross[(i, j)] *= f;
            }
        }
    }
}

//! The heading `δ` from the magnetometer: latency compensation, disturbance rejection, the
//! reference field, and the correction.
//!
//! **Heading**: the magnetometer, rotated into `E'`, corrects only the rotation about the
//! vertical (first-order, time constant `τ_mag`), so a magnetic disturbance can never tilt
//! (Laidig & Seel 2023, Sec. 3). The first samples set it (a running mean); during a
//! [`recovery`](super::recovery) the time constant is `tau_mag_recovery_s`.
//!
//! **Magnetic disturbances**: the field's norm and dip (in `E'`, so independent of the heading)
//! are low-pass filtered (`mag_current_tau_s`) and compared with a reference learned from the
//! undisturbed field (`mag_ref_tau_s`). Outside `mag_norm_th` / `mag_dip_th_rad` the
//! magnetometer is rejected (`MAG_REJECTED`; heading from the gyro alone); it is used again
//! after `mag_min_undisturbed_time_s` back inside, with a raised gain for a time proportional to
//! the disturbance. A *steady* different field observed for `mag_new_time_s` while the body
//! rotates faster than `mag_new_min_gyr_rad_s` becomes the new reference (a field fixed to the
//! body would change its norm and dip as the body rotates; a homogeneous one does not).
//!
//! **Magnetometer latency** (`mag_delay_s`): each magnetometer sample is rotated forward by the
//! bias-corrected rate over the latency, `m ← exp(−ω̂·d)·m`; the latency can be measured from a
//! log without ground truth (`offline::estimate_mag_delay_s`, feature `alloc`), and by default
//! it is estimated online ([`mag_delay`](super::mag_delay): `ṁ = −ω(t − d) × m` as a
//! regression, `mag_delay_s` its prior mean, `mag_delay_sigma_s` its prior 1σ).
//!
//! **Vertical bias** (`mag_bias_estimation`, off by default): the heading correction measures
//! the vertical component of the bias error while the field is undisturbed
//! ([`bias`](super::bias)).

use super::coeffs::Coefficients;
use super::{ramp, sat_inc, vec_ok, wrap_pi, Robust, RobustParams, Vec6, TIME_MAX_S};
use crate::filter::common::{is_finite3, MAG_MIN_HORIZONTAL};
use crate::filter::Status;
use crate::real::norm;
use crate::rotation::quat_from_rotvec;
use crate::{Real, Vec3};

/// The magnetometer part of [`RobustState`](super::RobustState): heading initialization and
/// disturbance detection.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagState<T: Real> {
    /// The heading has been set from a first magnetometer sample.
    pub heading_initialized: bool,
    /// Samples in the current-field low-pass (saturating).
    pub cur_n: u32,
    /// Low-pass field norm (magnetometer units).
    pub cur_norm: T,
    /// Low-pass dip angle, rad (positive: field points below the horizon).
    pub cur_dip_rad: T,
    /// Reference norm of the undisturbed field.
    pub ref_norm: T,
    /// Reference dip of the undisturbed field, rad.
    pub ref_dip_rad: T,
    /// Samples in the reference mean (saturating).
    pub ref_n: u32,
    /// The reference has held for `mag_new_first_time_s` (or was accepted as a new reference).
    pub ref_confirmed: bool,
    /// The field is judged disturbed (rejected).
    pub disturbed: bool,
    /// Time the field has been within the thresholds, s.
    pub undisturbed_time_s: T,
    /// Remaining fast-recovery budget: grows by `dt` while disturbed, shrinks by
    /// `factor·dt` while the raised gain is used, s.
    pub rejection_time_s: T,
    /// Candidate new reference norm.
    pub cand_norm: T,
    /// Candidate new reference dip, rad.
    pub cand_dip_rad: T,
    /// Samples in the candidate mean (saturating).
    pub cand_n: u32,
    /// Time the candidate has been steady while rotating, s.
    pub cand_time_s: T,
    /// Time since the previous magnetometer sample given to [`OrientationFilter::update`]
    /// (rows without one add their `dt`; at most `max_dt_s`), s.
    ///
    /// [`OrientationFilter::update`]: crate::filter::OrientationFilter::update
    pub since_s: T,
    /// Time the field has been judged disturbed without a break, s.
    pub rejected_for_s: T,
    /// The heading innovation `ψ` low-passed like the gate's short-term mean (`acc_gate_tau_s`):
    /// the recovery's heading residual (a single sample's is the magnetometer's noise), rad.
    pub psi_lp_rad: T,
    /// The heading error's sensitivity to the bias error, `w_b` in `ε = w_b·e_b + w_k·e_k`: the
    /// vertical in the body frame integrated over the gyro steps, decayed by `1 − k` at each
    /// heading correction (`mag_bias_estimation`), s.
    pub w_b: Vec3<T>,
    /// Its sensitivity to the scale-factor error, `w_k` (`−u∘(ω_m − b)` integrated), rad.
    pub w_k: Vec3<T>,
}

impl<T: Real> Default for MagState<T> {
    fn default() -> Self {
        let z = T::zero();
        Self {
            heading_initialized: false,
            cur_n: 0,
            cur_norm: z,
            cur_dip_rad: z,
            ref_norm: z,
            ref_dip_rad: z,
            ref_n: 0,
            ref_confirmed: false,
            disturbed: false,
            undisturbed_time_s: z,
            rejection_time_s: z,
            cand_norm: z,
            cand_dip_rad: z,
            cand_n: 0,
            cand_time_s: z,
            since_s: z,
            rejected_for_s: z,
            psi_lp_rad: z,
            w_b: Vec3::zeros(),
            w_k: Vec3::zeros(),
        }
    }
}

impl<T: Real> MagState<T> {
    /// `true` when every float is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.cur_norm,
            self.cur_dip_rad,
            self.ref_norm,
            self.ref_dip_rad,
            self.undisturbed_time_s,
            self.rejection_time_s,
            self.cand_norm,
            self.cand_dip_rad,
            self.cand_time_s,
            self.since_s,
            self.rejected_for_s,
            self.psi_lp_rad,
        ]
        .iter()
        .all(|c| c.is_finite_val())
            && is_finite3(&self.w_b)
            && is_finite3(&self.w_k)
    }

    /// The first sample: the reference and the candidate start at the current field.
    fn init_reference(&mut self) {
        self.ref_norm = self.cur_norm;
        self.ref_dip_rad = self.cur_dip_rad;
        self.ref_n = 1;
        self.cand_norm = self.cur_norm;
        self.cand_dip_rad = self.cur_dip_rad;
        self.cand_n = 1;
    }

    /// Disturbance rejection for one sample (after the current field's low-pass): follows the
    /// candidate for a new reference (a field steady in norm and dip; its time counts while the
    /// body turns faster than `mag_new_min_gyr_rad_s`, `rate_rad_s`), judges the field against
    /// the reference, accepts a long steady disturbance as the new reference, and follows the
    /// undisturbed field with the reference. `None` when the field is disturbed (rejected);
    /// else the heading gain, `gain` raised to `k_mag_fast` while the fast-recovery budget
    /// lasts.
    #[allow(clippy::too_many_arguments)]
    fn reject_disturbance(
        &mut self,
        p: &RobustParams<T>,
        c: &Coefficients<T>,
        rate_rad_s: T,
        sigma_tilt_rad: T,
        dt_s: T,
        mut gain: T,
    ) -> Option<T> {
        // The dip is seen through the estimate's own inclination, so the dip test is widened
        // by the inclination's 1σ (the RMS of the tilt error, at least its component in the
        // field's vertical plane, which is what moves the dip): a tilt error of the filter's own
        // (an unlearned bias at start-up, running) is not a magnetic disturbance.
        let dip_th = p.mag_dip_th_rad + sigma_tilt_rad;
        let within = |n_ref: T, dip_ref: T, n: T, d: T| {
            (n - n_ref).abs() < p.mag_norm_th * n_ref && (d - dip_ref).abs() < dip_th
        };
        // Candidate for a new reference: a field steady in norm and dip.
        if within(
            self.cand_norm,
            self.cand_dip_rad,
            self.cur_norm,
            self.cur_dip_rad,
        ) {
            self.cand_n = sat_inc(self.cand_n);
            let k = ramp(c.k_mag_ref, self.cand_n);
            self.cand_norm += (self.cur_norm - self.cand_norm) * k;
            self.cand_dip_rad += (self.cur_dip_rad - self.cand_dip_rad) * k;
            if !self.ref_confirmed || rate_rad_s > p.mag_new_min_gyr_rad_s {
                self.cand_time_s = (self.cand_time_s + dt_s).min(T::lit(TIME_MAX_S));
            }
        } else {
            self.cand_norm = self.cur_norm;
            self.cand_dip_rad = self.cur_dip_rad;
            self.cand_n = 1;
            self.cand_time_s = T::zero();
        }

        if within(
            self.ref_norm,
            self.ref_dip_rad,
            self.cur_norm,
            self.cur_dip_rad,
        ) {
            self.undisturbed_time_s = (self.undisturbed_time_s + dt_s).min(T::lit(TIME_MAX_S));
            if self.undisturbed_time_s >= p.mag_min_undisturbed_time_s {
                self.disturbed = false;
            }
            if self.undisturbed_time_s >= p.mag_new_first_time_s {
                self.ref_confirmed = true;
            }
        } else {
            self.disturbed = true;
            self.undisturbed_time_s = T::zero();
        }

        let new_time = if self.ref_confirmed {
            p.mag_new_time_s
        } else {
            p.mag_new_first_time_s
        };
        if self.disturbed && self.cand_time_s >= new_time {
            // A long steady disturbance: accept it as the new reference.
            self.ref_norm = self.cand_norm;
            self.ref_dip_rad = self.cand_dip_rad;
            self.ref_n = self.cand_n;
            self.ref_confirmed = true;
            self.disturbed = false;
            self.undisturbed_time_s = p.mag_min_undisturbed_time_s;
        }

        if self.disturbed {
            self.rejection_time_s = (self.rejection_time_s + dt_s).min(T::lit(TIME_MAX_S));
            self.rejected_for_s = (self.rejected_for_s + dt_s).min(T::lit(TIME_MAX_S));
            if self.rejected_for_s < p.mag_max_rejection_s {
                return None;
            }
            // Rejected for `mag_max_rejection_s`: re-learn the reference from the field as it is
            // (a building's field is not the one outdoors; a phone's own calibration can jump),
            // and use it meanwhile at the reduced gain of VQF's long disturbances (Laidig &
            // Seel 2023, Sec. 3.4: `k/mag_rejection_factor` after its `magMaxRejectionTime`).
            // The reference comes within the thresholds of a steady field in about
            // `mag_ref_tau_s·ln(deviation/threshold)`; a field that keeps changing (a magnet
            // that moves with the body) keeps it re-learning, and is used at the reduced gain.
            self.ref_n = sat_inc(self.ref_n);
            let k = ramp(c.k_mag_ref, self.ref_n);
            self.ref_norm += (self.cur_norm - self.ref_norm) * k;
            self.ref_dip_rad += (self.cur_dip_rad - self.ref_dip_rad) * k;
            // Only a field steady in the earth frame is used: its dip and norm stay near their
            // re-learnt mean while the body turns; a field fixed to the body (a magnet carried
            // with it) swings in dip as the body rotates and stays rejected.
            let (rn, rd) = (self.ref_norm, self.ref_dip_rad);
            if within(rn, rd, self.cur_norm, self.cur_dip_rad)
                && rate_rad_s > p.mag_new_min_gyr_rad_s
            {
                return Some(gain / p.mag_rejection_factor);
            }
            return None;
        }
        self.rejected_for_s = T::zero();
        self.ref_n = sat_inc(self.ref_n);
        let k = ramp(c.k_mag_ref, self.ref_n);
        self.ref_norm += (self.cur_norm - self.ref_norm) * k;
        self.ref_dip_rad += (self.cur_dip_rad - self.ref_dip_rad) * k;
        if self.rejection_time_s > T::zero() {
            gain = gain.max(c.k_mag_fast);
            self.rejection_time_s =
                (self.rejection_time_s - dt_s * p.mag_rejection_factor).max(T::zero());
        }
        Some(gain)
    }
}

impl<T: Real> Robust<T> {
    /// [`Self::update_mag`] after its `dt` check.
    pub(super) fn mag_step(&mut self, mag: &Vec3<T>, dt_s: T) -> Status {
        if !vec_ok(mag) {
            return Status::MAG_INVALID;
        }
        if self.params.common.limits.mag_saturated(mag) {
            return Status::ACC_SATURATED;
        }
        let norm = norm(mag);
        if !(norm > T::zero()) {
            return Status::MAG_ZERO;
        }
        if !self.state.acc_initialized {
            return Status::empty();
        }
        let delay_s = self.mag_delay_s();
        let p = &self.params;
        self.coeffs.for_mag(p, dt_s);
        let c = &self.coeffs;
        let s = &mut self.state;

        // Latency compensation, then the field in E' (heading-free): norm, dip, azimuth.
        let raw_mag = *mag;
        let mag = if delay_s != T::zero() {
            rotate_by_small_rotvec(&(s.last_w_rad_s * (-delay_s)), mag)
        } else {
            *mag
        };
        let m = (s.q_e1_i * s.q_i_b) * mag;
        let horiz = (m.x * m.x + m.y * m.y).sqrt_ieee();
        if !(horiz > norm * T::lit(MAG_MIN_HORIZONTAL)) {
            return Status::MAG_ZERO;
        }
        let dip = (-m.z).atan2(horiz);
        // Heading error after the current correction δ: rotating by ψ about z brings the
        // horizontal field of Rz(δ)·m_E' to magnetic north (+y, or azimuth `declination_rad`
        // east of it): ψ = atan2(m_x, m_y) − declination of that vector.
        let (sd, cd) = s.delta_rad.sin_cos_small(); // δ is wrapped to (−π, π]
        let mx = cd * m.x - sd * m.y;
        let my = sd * m.x + cd * m.y;
        let psi = if p.common.declination_rad == T::zero() {
            mx.atan2(my)
        } else {
            // North is `(sin δ, cos δ, 0)`: bring the field's azimuth to δ.
            wrap_pi(mx.atan2(my) - p.common.declination_rad)
        };

        let ms = &mut s.mag;
        ms.cur_n = sat_inc(ms.cur_n);
        let k = ramp(c.k_mag_cur, ms.cur_n);
        ms.cur_norm += (norm - ms.cur_norm) * k;
        ms.cur_dip_rad += (dip - ms.cur_dip_rad) * k;

        if !ms.heading_initialized {
            ms.heading_initialized = true;
            s.delta_rad = wrap_pi(s.delta_rad + psi);
            ms.init_reference();
            s.unc.init_heading();
            return Status::MAG_USED | Status::INITIALIZED;
        }

        // Start-up: the heading follows the running mean of the first samples.
        let mut gain = ramp(c.k_mag, ms.cur_n);
        if p.mag_dist_rejection {
            let sigma_tilt = s.unc.sigma_tilt_rad();
            match ms.reject_disturbance(p, c, s.last_rate_rad_s, sigma_tilt, dt_s, gain) {
                Some(g) => gain = g,
                None => {
                    s.mag_delay.break_chain();
                    return Status::MAG_REJECTED;
                }
            }
            if ms.disturbed {
                // Re-learning the reference (flagged: used, and still judged disturbed).
                return self.correct_heading(&raw_mag, psi, gain, dt_s) | Status::MAG_REJECTED;
            }
        }
        self.correct_heading(&raw_mag, psi, gain, dt_s)
    }

    /// The heading correction `δ += k·ψ` (`k` raised to `k_mag_rec` during a recovery), after
    /// the vertical bias measurement ([`vertical_bias_update`], `mag_bias_estimation`, not at
    /// rest, in a recovery or while the gain is raised), and the online latency estimate's
    /// sample (`raw_mag`).
    #[inline]
    fn correct_heading(&mut self, raw_mag: &Vec3<T>, psi: T, mut gain: T, dt_s: T) -> Status {
        let p = &self.params;
        let s = &mut self.state;
        let mut status = Status::empty();
        let recovering = s.recovery.is_active();
        let k_lp = (dt_s / p.acc_gate_tau_s).min(T::one());
        s.mag.psi_lp_rad += (psi - s.mag.psi_lp_rad) * k_lp;
        if recovering || s.recovery.heading_open {
            gain = gain.max(self.coeffs.k_mag_rec);
            let resid = s.mag.psi_lp_rad.abs();
            if recovering {
                status |= Status::RECOVERING;
                s.recovery.extend(p, resid);
            }
            if !(resid > p.recovery_end_rad) {
                s.recovery.heading_open = false;
            }
        }
        let mut psi = psi;
        if p.mag_bias_estimation
            && !s.rest.at_rest
            && !s.mag.disturbed
            && s.recovery.allows_learning(p)
            && gain <= self.coeffs.k_mag
        {
            psi = vertical_bias_update(s, p, psi, dt_s);
        }
        let step = psi * gain;
        s.delta_rad = wrap_pi(s.delta_rad + step);
        s.unc.correct_heading(gain, dt_s);
        // The correction removes the share `k` of the error the bias built.
        let keep = T::one() - gain;
        s.mag.w_b *= keep;
        s.mag.w_k *= keep;
        status |= Status::MAG_USED;
        if p.mag_delay_sigma_s > T::zero() {
            // An undisturbed field in motion (at rest `ω̇ × m` carries no information).
            if !s.rest.at_rest && !recovering && !s.mag.disturbed {
                let prior = (p.mag_delay_s, p.mag_delay_sigma_s);
                s.mag_delay.add(raw_mag, &s.last_w_rad_s, dt_s, prior);
            } else {
                s.mag_delay.break_chain();
            }
        }

        status
    }
}

/// `v` rotated by the rotation vector `φ` (`exp(φ)·v`) for the latency compensation: to first
/// order, `v + φ×v`, for `θ = |φ| < 0.1` rad, else exactly through the quaternion. The first
/// order turns `v` by `atan θ` instead of `θ` (an error below `θ³/3`, 3·10⁻⁴ rad = 0.02°, against
/// a magnetometer's degree of heading noise) and lengthens it by `√(1 + θ²)`, which nothing
/// downstream sees (the field's norm is taken before, its dip and azimuth are ratios). The
/// compensation's angles are `|ω|·d`, a few hundredths of a radian: one cross product instead of
/// a sine, a square root and a quaternion product.
#[inline]
fn rotate_by_small_rotvec<T: Real>(phi: &Vec3<T>, v: &Vec3<T>) -> Vec3<T> {
    if phi.norm_squared() < T::lit(0.01) {
        v + phi.cross(v)
    } else {
        quat_from_rotvec(phi) * v
    }
}

/// The vertical bias from the heading: returns the heading innovation `ψ` left after it.
///
/// A bias error `e_b` (and a scale-factor error `e_k`) turns the estimate about the vertical
/// at `u·(e_b − e_k∘(ω_m − b))` (`u` the vertical in the body frame), and each heading
/// correction removes the share `k` of the heading error `ε` built so far. So `ε = w·e` with the
/// sensitivity `w = (w_b, w_k)` that the gyro step integrates (`w_b += u·dt`,
/// `w_k −= u∘(ω_m − b)·dt`) and each correction decays (`w ← (1 − k)·w`): the innovation
/// `−ψ = ε` is a measurement of the bias error with `h = w`, noise `σ_ψ²·2τ_ψ/dt` (the heading
/// error as white-equivalent, `mag_bias_heading_sigma_rad`, `mag_bias_heading_tau_s`), one
/// scalar update of the bias filter ([`BiasFilter::update`](super::bias::BiasFilter::update)).
/// The heading error that the old bias built is then known too: `δ −= w·Δx` removes it, so that
/// `ε = w·e` holds again for the corrected bias (the joint update of heading and bias that a
/// Kalman filter over both would make; without it the next samples would measure the same error
/// again and the loop would overshoot). This is Mahony's integral term (Mahony, Hamel &
/// Pflimlin, IEEE TAC 53(5), 2008) with the gain of a Kalman filter: fast while the bias is
/// uncertain, slow once it is known; the inclination sees only the horizontal components, the
/// magnetometer the vertical one.
#[inline]
fn vertical_bias_update<T: Real>(
    s: &mut super::RobustState<T>,
    p: &RobustParams<T>,
    psi: T,
    dt_s: T,
) -> T {
    let sig = p.mag_bias_heading_sigma_rad;
    let r = sig * sig * T::lit(2.0) * p.mag_bias_heading_tau_s / dt_s;
    let (wb, wk) = (s.mag.w_b, s.mag.w_k);
    let h = Vec6::new(wb.x, wb.y, wb.z, wk.x, wk.y, wk.z);
    let (b0, k0) = (s.bias.bias_rad_s, s.bias.gyr_scale_error);
    s.bias.update(p, &[h], &[-psi], r, None, None);
    let d_eps = wb.dot(&(s.bias.bias_rad_s - b0)) + wk.dot(&(s.bias.gyr_scale_error - k0));
    s.delta_rad = wrap_pi(s.delta_rad - d_eps);
    psi + d_eps
}

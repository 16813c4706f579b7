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
use crate::filter::common::MAG_MIN_HORIZONTAL;
use crate::filter::Status;
use crate::real::norm;
use crate::rotation::quat_from_rotvec;
use crate::{Real, Vec3};

/// The magnetometer part of [`RobustState`](super::RobustState): heading initialization and
/// disturbance detection.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagState<T> {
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
        ]
        .iter()
        .all(|c| c.is_finite_val())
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
    fn reject_disturbance(
        &mut self,
        p: &RobustParams<T>,
        c: &Coefficients<T>,
        rate_rad_s: T,
        dt_s: T,
        mut gain: T,
    ) -> Option<T> {
        let within = |n_ref: T, dip_ref: T, n: T, d: T| {
            (n - n_ref).abs() < p.mag_norm_th * n_ref && (d - dip_ref).abs() < p.mag_dip_th_rad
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
            return None;
        }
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
            match ms.reject_disturbance(p, c, s.last_rate_rad_s, dt_s, gain) {
                Some(g) => gain = g,
                None => {
                    s.mag_delay.break_chain();
                    return Status::MAG_REJECTED;
                }
            }
        }
        self.correct_heading(&raw_mag, psi, gain, dt_s)
    }

    /// The heading correction `δ += k·ψ` (`k` raised to `k_mag_rec` during a recovery), the
    /// online latency estimate's sample (`raw_mag`) and the vertical bias measurement
    /// `−Δδ = dt·[C_E'B]_z·e_b` (`mag_bias_estimation`).
    #[inline]
    fn correct_heading(&mut self, raw_mag: &Vec3<T>, psi: T, mut gain: T, dt_s: T) -> Status {
        let p = &self.params;
        let s = &mut self.state;
        let mut status = Status::empty();
        let recovering = s.recovery.is_active();
        if recovering {
            gain = gain.max(self.coeffs.k_mag_rec);
            status |= Status::RECOVERING;
            s.recovery.extend(p, psi.abs());
        }
        let step = psi * gain;
        s.delta_rad = wrap_pi(s.delta_rad + step);
        s.unc.correct_heading(gain, dt_s);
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

        if p.mag_bias_estimation && !s.rest.at_rest && !recovering {
            // −Δδ = dt·[C_E'B]_z·e_b (the vertical row is heading-independent).
            let r_e1_b = (s.q_e1_i * s.q_i_b).to_rotation_matrix().into_inner();
            let c2 = r_e1_b.row(2).transpose();
            let cw = c2.component_mul(&s.last_w_m_rad_s);
            let h = Vec6::new(c2.x, c2.y, c2.z, -cw.x, -cw.y, -cw.z) * dt_s;
            let sig = p.bias_sigma_mag_rad_s;
            s.bias
                .update(p, &[h], &[-step], sig * sig * dt_s, None, None);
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

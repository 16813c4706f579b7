//! Per-sample gains derived from [`RobustParams`] and `dt`, cached while `dt` repeats.

use super::RobustParams;
use crate::Real;

/// `k = 1 − exp(−dt/τ)`: the exact gain of a first-order low-pass `x += k·(u − x)` for an input
/// held constant over `dt` (zero-order hold), so the filter's time constant is `τ` whatever the
/// sampling rate.
#[inline]
pub fn gain_from_tau<T: Real>(dt_s: T, tau_s: T) -> T {
    T::one() - (-dt_s / tau_s).exp()
}

/// The transition matrix over `dt` of a second-order Butterworth low-pass whose DC group delay
/// is `τ` (cutoff `ω_c = √2/τ`), as `[Φ₁₁ − 1, Φ₁₂, Φ₂₁, Φ₂₂ − 1]` for the state
/// `(y − u, ẏ)` with the input `u` held over the step (exact zero-order-hold discretization):
///
/// ```text
/// ÿ = ω_c²·(u − y) − √2·ω_c·ẏ,   poles −a ± i·a,  a = ω_c/√2 = 1/τ
/// Φ = e^{−aT}·[ cos aT + sin aT,   sin(aT)/a ;  −2a·sin aT,   cos aT − sin aT ]
/// ```
/// Computed in `f64` (with series for `Φ − I` at small `aT`), so that the `f32` filter keeps
/// its cutoff: `Φ₁₁ − 1 ≈ −(aT)²` is ~10⁻⁶ at typical rates and would lose half its digits if
/// formed by subtraction in `f32`.
pub fn butterworth_phi(dt_s: f64, tau_s: f64) -> [f64; 4] {
    let a = 1.0 / tau_s;
    let x = a * dt_s;
    let (s, c) = nalgebra::ComplexField::sin_cos(x);
    let e = nalgebra::ComplexField::exp(-x);
    let (m11, m22) = if x < 1e-2 {
        // e^{−x}(cos x ± sin x) − 1 by their Taylor series (error < x⁷).
        let x2 = x * x;
        let x4 = x2 * x2;
        (
            -x2 + 2.0 / 3.0 * x2 * x - x4 / 6.0 + x4 * x2 / 90.0,
            -2.0 * x + x2 - x4 / 6.0 + x4 * x / 15.0 - x4 * x2 / 90.0,
        )
    } else {
        (e * (c + s) - 1.0, e * (c - s) - 1.0)
    };
    [m11, e * s / a, -2.0 * a * e * s, m22]
}

/// One step of the Butterworth low-pass in increment form, element by element: with
/// `e = y − u`, `y += Φ₁₁−1·e + Φ₁₂·ẏ` and `ẏ += Φ₂₁·e + Φ₂₂−1·ẏ`
/// (`phi` = [`butterworth_phi`]; the same operations as the vector expressions, in one pass over
/// the elements).
#[inline]
pub fn butterworth_step<T: Real>(y: &mut [T], y_rate: &mut [T], u: &[T], phi: &[T; 4]) {
    for ((y, v), u) in y.iter_mut().zip(y_rate.iter_mut()).zip(u) {
        let e = *y - *u;
        let v0 = *v;
        *y += e * phi[0] + v0 * phi[1];
        *v += e * phi[2] + v0 * phi[3];
    }
}

/// Gains for one sensor's last `dt`; recomputed only when `dt` changes (bit-exactly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients<T> {
    /// `dt` of the cached gyro gains (0 = none cached).
    pub gyr_dt_s: T,
    /// Rest-detection low-pass gain for the gyro.
    pub k_rest_gyr: T,
    /// Bias process-noise variance added per gyro step, (rad/s)².
    pub bias_q: T,
    /// Gain of the gate's low-pass of the rotation-induced specific force (`τ_gate`).
    pub k_gate_gyr: T,
    /// `dt` of the cached accelerometer gains.
    pub acc_dt_s: T,
    /// Accelerometer Butterworth low-pass, exact discretization: `Φ₁₁ − 1`.
    pub acc_phi11m1: T,
    /// `Φ₁₂`, s.
    pub acc_phi12: T,
    /// `Φ₂₁`, 1/s.
    pub acc_phi21: T,
    /// `Φ₂₂ − 1`.
    pub acc_phi22m1: T,
    /// Rest-detection low-pass gain for the accelerometer.
    pub k_rest_acc: T,
    /// `dt` of the cached rest-time accelerometer gains.
    pub acc_rest_dt_s: T,
    /// The rest-time Butterworth transition matrix (`τ_acc_rest`), as `[Φ₁₁ − 1, Φ₁₂, Φ₂₁, Φ₂₂ − 1]`.
    pub acc_rest_phi: [T; 4],
    /// `dt` of the cached recovery gains.
    pub acc_rec_dt_s: T,
    /// The recovery Butterworth transition matrix (`τ_acc_recovery`).
    pub acc_rec_phi: [T; 4],
    /// Gain of the accelerometer gate's short-term mean.
    pub k_acc_gate: T,
    /// Duration of the motion block `blk_phi` is for, s.
    pub blk_dt_s: T,
    /// Time constant `blk_phi` is for, s.
    pub blk_tau_s: T,
    /// Butterworth transition of the last motion block (`[Φ₁₁ − 1, Φ₁₂, Φ₂₁, Φ₂₂ − 1]`).
    pub blk_phi: [T; 4],

    /// Heading-correction gain during a recovery.
    pub k_mag_rec: T,
    /// `dt` of the cached magnetometer gains.
    pub mag_dt_s: T,
    /// Heading-correction gain.
    pub k_mag: T,
    /// Heading-correction gain right after a disturbance (time constant `τ_mag/factor`).
    pub k_mag_fast: T,
    /// Low-pass gain of the current norm/dip.
    pub k_mag_cur: T,
    /// Low-pass gain of the reference norm/dip.
    pub k_mag_ref: T,
}

impl<T: Real> Default for Coefficients<T> {
    fn default() -> Self {
        let z = T::zero();
        Self {
            gyr_dt_s: z,
            k_rest_gyr: z,
            bias_q: z,
            k_gate_gyr: z,
            acc_dt_s: z,
            acc_phi11m1: z,
            acc_phi12: z,
            acc_phi21: z,
            acc_phi22m1: z,
            k_rest_acc: z,
            acc_rest_dt_s: z,
            acc_rest_phi: [z; 4],
            acc_rec_dt_s: z,
            acc_rec_phi: [z; 4],
            k_acc_gate: z,
            blk_dt_s: z,
            blk_tau_s: z,
            blk_phi: [z; 4],
            k_mag_rec: z,
            mag_dt_s: z,
            k_mag: z,
            k_mag_fast: z,
            k_mag_cur: z,
            k_mag_ref: z,
        }
    }
}

impl<T: Real> Coefficients<T> {
    /// Makes the gyro gains match `dt_s`.
    pub fn for_gyr(&mut self, p: &RobustParams<T>, dt_s: T) {
        if self.gyr_dt_s != dt_s {
            self.gyr_dt_s = dt_s;
            self.k_rest_gyr = gain_from_tau(dt_s, p.rest_filter_tau_s);
            let s = p.bias_rw_rad_s_sqrt_s;
            self.bias_q = s * s * dt_s;
            self.k_gate_gyr = gain_from_tau(dt_s, p.acc_gate_tau_s);
        }
    }

    /// Makes the accelerometer gains match `dt_s`.
    pub fn for_acc(&mut self, p: &RobustParams<T>, dt_s: T) {
        if self.acc_dt_s != dt_s {
            self.acc_dt_s = dt_s;
            self.k_rest_acc = gain_from_tau(dt_s, p.rest_filter_tau_s);
            self.k_acc_gate = gain_from_tau(dt_s, p.acc_gate_tau_s);

            let phi = butterworth_phi(dt_s.to_f64(), p.tau_acc_s.to_f64());
            self.acc_phi11m1 = T::lit(phi[0]);
            self.acc_phi12 = T::lit(phi[1]);
            self.acc_phi21 = T::lit(phi[2]);
            self.acc_phi22m1 = T::lit(phi[3]);
        }
    }

    /// Makes the rest-time accelerometer gains match `dt_s`.
    pub fn for_acc_rest(&mut self, p: &RobustParams<T>, dt_s: T) {
        if self.acc_rest_dt_s != dt_s {
            self.acc_rest_dt_s = dt_s;
            let phi = butterworth_phi(dt_s.to_f64(), p.tau_acc_rest_s.to_f64());
            self.acc_rest_phi = phi.map(T::lit);
        }
    }

    /// Makes the recovery accelerometer gains match `dt_s`.
    pub fn for_acc_recovery(&mut self, p: &RobustParams<T>, dt_s: T) {
        if self.acc_rec_dt_s != dt_s {
            self.acc_rec_dt_s = dt_s;
            let phi = butterworth_phi(dt_s.to_f64(), p.tau_acc_recovery_s.to_f64());
            self.acc_rec_phi = phi.map(T::lit);
        }
    }

    /// The Butterworth transition of a motion block of `dt_s` with time constant `tau_s`
    /// (cached while both repeat).
    pub fn block_phi(&mut self, dt_s: T, tau_s: T) -> [T; 4] {
        if self.blk_dt_s != dt_s || self.blk_tau_s != tau_s {
            self.blk_dt_s = dt_s;
            self.blk_tau_s = tau_s;
            self.blk_phi = butterworth_phi(dt_s.to_f64(), tau_s.to_f64()).map(T::lit);
        }
        self.blk_phi
    }

    /// Makes the magnetometer gains match `dt_s`.
    pub fn for_mag(&mut self, p: &RobustParams<T>, dt_s: T) {
        if self.mag_dt_s != dt_s {
            self.mag_dt_s = dt_s;
            self.k_mag = gain_from_tau(dt_s, p.tau_mag_s);
            self.k_mag_fast = gain_from_tau(dt_s, p.tau_mag_s / p.mag_rejection_factor);
            self.k_mag_cur = gain_from_tau(dt_s, p.mag_current_tau_s);
            self.k_mag_rec = gain_from_tau(dt_s, p.tau_mag_recovery_s);
            self.k_mag_ref = gain_from_tau(dt_s, p.mag_ref_tau_s);
        }
    }
}

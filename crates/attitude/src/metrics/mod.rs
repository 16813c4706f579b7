//! Attitude-error metrics against a ground truth: BROAD's per-sample errors, streaming
//! statistics and the evaluation of a whole estimate (`no_std`, allocation-free).
//!
//! # The metric (BROAD, Laidig et al. 2021, `example_code/broad_utils.py`)
//!
//! For an estimate `q_est` and a ground truth `q_gt` (both `q_nav_body`, body → reference frame,
//! reference z up), the error quaternion is taken in the **reference frame**:
//!
//! ```text
//! e = q_est ⊗ q_gt⁻¹                          (normalized)
//! total       = 2·acos(clip(|e_w|, 0, 1))
//! heading     = 2·atan(|e_z / e_w|)           rotation about the vertical
//! inclination = 2·acos(clip(√(e_w² + e_z²), 0, 1))   the remaining tilt
//! ```
//!
//! [`attitude_errors`] evaluates exactly these quantities, through the identities
//! `acos(|w|) = atan2(|v|, |w|)` and `acos(√(w² + z²)) = atan2(√(x² + y²), √(w² + z²))`, which hold
//! for a unit quaternion and stay accurate for tiny errors (`acos` near 1 loses half the digits:
//! in f64 it cannot resolve an error below ~1e-8 rad). `e_w = 0` gives heading π, as `atan(∞)`
//! does. The per-trial figure is the RMSE over the evaluated samples (BROAD: those with
//! `movement = 1` and a finite ground truth); [`ErrorStats`] accumulates it in one pass.
//!
//! # Heading offset (6D evaluation)
//!
//! Without a magnetometer the heading of an estimate is arbitrary. A constant heading offset `δ`
//! applied in the reference frame, `q_est' = R_z(−δ) ⊗ q_est`, turns `e` into `R_z(−δ) ⊗ e`:
//! the pair `(e_w, e_z)` rotates by `−δ/2`, so each sample's signed heading error
//! `ψ = 2·atan2(e_z, e_w)` becomes `ψ − δ` and `e_w² + e_z²` (hence the inclination error) is
//! unchanged. [`HeadingOffset`] estimates `δ` as the **circular mean** of the per-sample `ψ`,
//! `δ = atan2(Σ sin ψ, Σ cos ψ)` (the `δ` minimising `Σ (1 − cos(ψ − δ))`), and
//! [`remove_heading_offset`] applies it. BROAD itself defines no 6D procedure.
//!
//! [`evaluate`] scores a whole estimate against a reference, 9D or 6D ([`EvalMode`]): the one
//! evaluation loop of the project (`attitude eval`, Python's `broad_errors`, the benches).
//!
//! ```
//! use attitude::{Quat, Vec3, metrics::attitude_errors};
//! let gt = Quat::from_axis_angle(&Vec3::x_axis(), 0.3_f64);
//! // A pure heading error of 10° (about the reference vertical).
//! let est = Quat::from_axis_angle(&Vec3::z_axis(), 10f64.to_radians()) * gt;
//! let e = attitude_errors(&est, &gt);
//! assert!((e.total_rad.to_degrees() - 10.0).abs() < 1e-12);
//! assert!((e.heading_rad.to_degrees() - 10.0).abs() < 1e-12);
//! assert!(e.inclination_rad.abs() < 1e-12);
//! ```

use crate::{Quat, Real, Vec3};
use nalgebra::Quaternion;

/// The per-sample errors of one estimate against the truth, radians, each in `[0, π]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeError<T> {
    /// Total error angle.
    pub total_rad: T,
    /// Heading error: the rotation about the reference frame's vertical axis.
    pub heading_rad: T,
    /// Inclination (tilt) error: what remains beside the heading part.
    pub inclination_rad: T,
}

/// The error quaternion in the reference frame, `e = q_est ⊗ q_gt⁻¹`.
pub fn error_quat<T: Real>(q_est: &Quat<T>, q_gt: &Quat<T>) -> Quat<T> {
    q_est * q_gt.inverse()
}

/// BROAD's total, heading and inclination errors of `e = q_est ⊗ q_gt⁻¹` (see the module docs).
pub fn attitude_errors<T: Real>(q_est: &Quat<T>, q_gt: &Quat<T>) -> AttitudeError<T> {
    errors_of_error_quat(&error_quat(q_est, q_gt))
}

/// The three errors of a given (unit) error quaternion `e` in the reference frame.
pub fn errors_of_error_quat<T: Real>(e: &Quat<T>) -> AttitudeError<T> {
    let two = T::lit(2.0);
    let (w, x, y, z) = (e.w.abs(), e.i, e.j, e.k);
    let v = Vec3::new(x, y, z).norm();
    let wz = (w * w + z * z).sqrt();
    let xy = (x * x + y * y).sqrt();
    AttitudeError {
        total_rad: two * v.atan2(w),
        heading_rad: two * z.abs().atan2(w),
        inclination_rad: two * xy.atan2(wz),
    }
}

/// The signed heading part of `e`, `ψ = 2·atan2(e_z, e_w)`, wrapped to `(−π, π]`: the angle of
/// the twist of `e` about the reference vertical.
pub fn signed_heading<T: Real>(e: &Quat<T>) -> T {
    let (w, z) = if e.w < T::zero() {
        (-e.w, -e.k)
    } else {
        (e.w, e.k)
    };
    T::lit(2.0) * z.atan2(w)
}

/// `R_z(−δ) ⊗ e`: the error quaternion after removing a heading offset `δ` (radians) from the
/// estimate, `q_est' = R_z(−δ) ⊗ q_est`.
pub fn remove_heading_offset<T: Real>(e: &Quat<T>, offset_rad: T) -> Quat<T> {
    let half = -offset_rad * T::lit(0.5);
    let (s, c) = half.sin_cos();
    let r = Quat::new_unchecked(Quaternion::new(c, T::zero(), T::zero(), s));
    r * e
}

/// Streaming estimate of a constant heading offset: the circular mean of the per-sample signed
/// heading errors [`signed_heading`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeadingOffset<T> {
    sum_sin: T,
    sum_cos: T,
    count: u64,
}

impl<T: Real> HeadingOffset<T> {
    /// An empty estimator.
    pub fn new() -> Self {
        Self {
            sum_sin: T::zero(),
            sum_cos: T::zero(),
            count: 0,
        }
    }
    /// Adds one sample's error quaternion `e = q_est ⊗ q_gt⁻¹` (non-finite ones are ignored).
    pub fn push(&mut self, e: &Quat<T>) {
        let psi = signed_heading(e);
        if psi.is_finite_val() {
            let (s, c) = psi.sin_cos();
            self.sum_sin += s;
            self.sum_cos += c;
            self.count += 1;
        }
    }
    /// Samples used.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// `δ = atan2(Σ sin ψ, Σ cos ψ)` in `(−π, π]`, radians; 0 without samples.
    pub fn offset_rad(&self) -> T {
        if self.count == 0 {
            T::zero()
        } else {
            self.sum_sin.atan2(self.sum_cos)
        }
    }
}

/// Streaming statistics of one error series: count, RMSE, mean, maximum and the last value.
/// Non-finite values are not added; they are counted in [`ErrorStats::skipped`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats<T> {
    count: u64,
    skipped: u64,
    sum: T,
    sum_sq: T,
    max: T,
    last: T,
}

impl<T: Real> ErrorStats<T> {
    /// Empty statistics.
    pub fn new() -> Self {
        Self {
            count: 0,
            skipped: 0,
            sum: T::zero(),
            sum_sq: T::zero(),
            max: T::zero(),
            last: T::zero(),
        }
    }
    /// Adds one value (skipped when NaN or infinite).
    pub fn push(&mut self, x: T) {
        if !x.is_finite_val() {
            self.skipped += 1;
            return;
        }
        if self.count == 0 || x > self.max {
            self.max = x;
        }
        self.count += 1;
        self.sum += x;
        self.sum_sq += x * x;
        self.last = x;
    }
    /// Values added.
    pub fn count(&self) -> u64 {
        self.count
    }
    /// Non-finite values that were not added.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
    /// `√(Σx²/n)`; `None` without values.
    pub fn rmse(&self) -> Option<T> {
        self.nonempty().map(|n| (self.sum_sq / n).sqrt())
    }
    /// `Σx/n`; `None` without values.
    pub fn mean(&self) -> Option<T> {
        self.nonempty().map(|n| self.sum / n)
    }
    /// The largest value; `None` without values.
    pub fn max(&self) -> Option<T> {
        self.nonempty().map(|_| self.max)
    }
    /// The last value added; `None` without values.
    pub fn last(&self) -> Option<T> {
        self.nonempty().map(|_| self.last)
    }
    fn nonempty(&self) -> Option<T> {
        // u64 → T through f64 (exact below 2^53 samples).
        (self.count > 0).then(|| T::lit(self.count as f64))
    }
}

/// [`ErrorStats`] of the three BROAD errors together.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AttitudeErrorStats<T> {
    /// Total error statistics, radians.
    pub total: ErrorStats<T>,
    /// Heading error statistics, radians.
    pub heading: ErrorStats<T>,
    /// Inclination error statistics, radians.
    pub inclination: ErrorStats<T>,
}

impl<T: Real> AttitudeErrorStats<T> {
    /// Empty statistics.
    pub fn new() -> Self {
        Self {
            total: ErrorStats::new(),
            heading: ErrorStats::new(),
            inclination: ErrorStats::new(),
        }
    }
    /// Adds one sample's errors.
    pub fn push(&mut self, e: &AttitudeError<T>) {
        self.total.push(e.total_rad);
        self.heading.push(e.heading_rad);
        self.inclination.push(e.inclination_rad);
    }
}

/// How an estimate is scored: BROAD's 9D metric as is, or 6D with one constant heading offset
/// removed first (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EvalMode {
    /// With magnetometer: the heading compared as is.
    #[default]
    NineD,
    /// Without magnetometer: one constant heading offset ([`HeadingOffset`]) removed first.
    SixD,
}

impl EvalMode {
    /// `"9d"` or `"6d"`, as the CLI's `--mode` and Python's `mode=` write it.
    pub fn as_str(self) -> &'static str {
        match self {
            EvalMode::NineD => "9d",
            EvalMode::SixD => "6d",
        }
    }

    /// The mode named `"9d"` or `"6d"`; `None` for any other name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "9d" => Some(EvalMode::NineD),
            "6d" => Some(EvalMode::SixD),
            _ => None,
        }
    }
}

/// The score of an estimate against a reference ([`evaluate`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Evaluation<T> {
    /// How it was scored.
    pub mode: EvalMode,
    /// Total, heading and inclination statistics over the evaluated samples, radians (in 6D
    /// after the heading offset was removed).
    pub stats: AttitudeErrorStats<T>,
    /// 6D: the heading offset `δ` removed, radians; `None` in 9D.
    pub heading_offset_rad: Option<T>,
}

impl<T: Real> Evaluation<T> {
    /// Samples that entered the statistics.
    pub fn evaluated(&self) -> u64 {
        self.stats.total.count()
    }
}

/// BROAD's metric over aligned samples: `estimate[k]` against `reference[k]` (both
/// `q_nav_body`), for the samples the caller selected (time matching, movement mask and missing
/// values are the caller's; pairs beyond the shorter slice are not used). 9D: the errors of
/// `e_k = q_est ⊗ q_ref⁻¹` as is; 6D: the heading offset `δ` = circular mean of the signed
/// heading errors ([`HeadingOffset`]) is removed from every `e_k` first
/// ([`remove_heading_offset`]), which leaves the inclination unchanged. Non-finite errors are
/// not added (counted in [`ErrorStats::skipped`]). No allocation: in 6D the slices are read
/// twice, once for `δ` and once for the statistics.
///
/// The one evaluation of the project: `attitude eval` (files and flight logs), Python's
/// `broad_errors` and the benches call it.
pub fn evaluate<T: Real>(
    estimate: &[Quat<T>],
    reference: &[Quat<T>],
    mode: EvalMode,
) -> Evaluation<T> {
    let errors = || {
        estimate
            .iter()
            .zip(reference)
            .map(|(q_est, q_ref)| error_quat(q_est, q_ref))
    };
    let heading_offset_rad = match mode {
        EvalMode::NineD => None,
        EvalMode::SixD => {
            let mut h = HeadingOffset::new();
            for e in errors() {
                h.push(&e);
            }
            Some(h.offset_rad())
        }
    };
    let mut stats = AttitudeErrorStats::new();
    for e in errors() {
        let e = match heading_offset_rad {
            Some(d) => remove_heading_offset(&e, d),
            None => e,
        };
        stats.push(&errors_of_error_quat(&e));
    }
    Evaluation {
        mode,
        stats,
        heading_offset_rad,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    /// BROAD's formulas written literally (acos form), for comparison.
    fn broad_literal(est: &Quat<f64>, gt: &Quat<f64>) -> [f64; 3] {
        let e = est * gt.inverse();
        let (w, z) = (e.w, e.k);
        [
            2.0 * w.abs().clamp(0.0, 1.0).acos(),
            2.0 * (z / w).abs().atan(),
            2.0 * (w * w + z * z).sqrt().clamp(0.0, 1.0).acos(),
        ]
    }

    #[test]
    fn pure_heading_error() {
        let gt = Quat::<f64>::from_euler_angles(0.2, -0.4, 1.0);
        let est = Quat::from_axis_angle(&Vec3::z_axis(), deg(25.0)) * gt;
        let e = attitude_errors(&est, &gt);
        assert!((e.total_rad - deg(25.0)).abs() < 1e-12);
        assert!((e.heading_rad - deg(25.0)).abs() < 1e-12);
        assert!(e.inclination_rad.abs() < 1e-12);
    }

    #[test]
    fn pure_tilt_error() {
        let gt = Quat::<f64>::from_euler_angles(0.1, 0.3, -2.0);
        let axis = nalgebra::Unit::new_normalize(Vec3::new(1.0, -2.0, 0.0));
        let est = Quat::from_axis_angle(&axis, deg(7.0)) * gt;
        let e = attitude_errors(&est, &gt);
        assert!((e.total_rad - deg(7.0)).abs() < 1e-12);
        assert!(e.heading_rad.abs() < 1e-12);
        assert!((e.inclination_rad - deg(7.0)).abs() < 1e-12);
    }

    #[test]
    fn hand_computed_mixed_error() {
        // e = (w, x, y, z) = (0.8, 0.36, 0.48, 0): no z part, so heading 0 and
        // inclination = total = 2·acos(0.8).
        let e = Quat::<f64>::new_normalize(Quaternion::new(0.8, 0.36, 0.48, 0.0));
        let r = errors_of_error_quat(&e);
        assert!((r.total_rad - 2.0 * 0.8f64.acos()).abs() < 1e-12);
        assert!(r.heading_rad.abs() < 1e-15);
        assert!((r.inclination_rad - r.total_rad).abs() < 1e-12);
        // e = (0.5, 0.5, 0.5, 0.5): total 2·acos(0.5) = 120°, heading 2·atan(1) = 90°,
        // inclination 2·acos(√0.5) = 90°.
        let e = Quat::<f64>::new_normalize(Quaternion::new(0.5, 0.5, 0.5, 0.5));
        let r = errors_of_error_quat(&e);
        assert!((r.total_rad.to_degrees() - 120.0).abs() < 1e-12);
        assert!((r.heading_rad.to_degrees() - 90.0).abs() < 1e-12);
        assert!((r.inclination_rad.to_degrees() - 90.0).abs() < 1e-12);
        // Sign of e does not matter.
        let r2 = errors_of_error_quat(&Quat::new_normalize(Quaternion::new(
            -0.5, -0.5, -0.5, -0.5,
        )));
        assert!((r2.total_rad - r.total_rad).abs() < 1e-15);
        assert!((r2.heading_rad - r.heading_rad).abs() < 1e-15);
    }

    #[test]
    fn matches_broad_literal_formulas() {
        let mut s = 1u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let a = Quat::from_euler_angles(rnd() * PI, rnd() * 1.5, rnd() * PI);
            let b = Quat::from_euler_angles(rnd() * PI, rnd() * 1.5, rnd() * PI);
            let e = attitude_errors(&a, &b);
            let l = broad_literal(&a, &b);
            assert!((e.total_rad - l[0]).abs() < 1e-7);
            assert!((e.heading_rad - l[1]).abs() < 1e-7);
            assert!((e.inclination_rad - l[2]).abs() < 1e-7);
        }
    }

    #[test]
    fn tiny_errors_resolved() {
        let gt = Quat::<f64>::from_euler_angles(0.2, 0.1, 0.3);
        let est = Quat::from_axis_angle(&Vec3::x_axis(), 1e-11) * gt;
        let e = attitude_errors(&est, &gt);
        assert!((e.total_rad - 1e-11).abs() < 1e-15);
    }

    #[test]
    fn heading_offset_removed() {
        let mut off = HeadingOffset::new();
        let mut es = [Quat::identity(); 3];
        for (k, e) in es.iter_mut().enumerate() {
            let gt = Quat::from_euler_angles(0.1 * k as f64, 0.2, 0.3 * k as f64);
            let tilt = Quat::from_axis_angle(&Vec3::y_axis(), deg(1.0 + k as f64));
            let est = Quat::from_axis_angle(&Vec3::z_axis(), deg(170.0)) * tilt * gt;
            *e = error_quat(&est, &gt);
            off.push(e);
        }
        // The per-sample headings differ slightly (tilt ⊗ twist ≠ twist ⊗ tilt decomposition),
        // but the offset is close to 170°.
        assert!((off.offset_rad().to_degrees() - 170.0).abs() < 0.1);
        for e in &es {
            let before = errors_of_error_quat(e);
            let after = errors_of_error_quat(&remove_heading_offset(e, off.offset_rad()));
            assert!((before.inclination_rad - after.inclination_rad).abs() < 1e-12);
            assert!(after.heading_rad < deg(0.1));
        }
    }

    #[test]
    fn offset_wraps_across_pi() {
        let mut off = HeadingOffset::new();
        for d in [179.0, -179.0] {
            off.push(&Quat::from_axis_angle(&Vec3::z_axis(), deg(d)));
        }
        assert!((off.offset_rad().abs() - PI).abs() < 1e-12);
    }

    /// 9D sees a constant heading error as it is; 6D removes it exactly and keeps the tilt.
    #[test]
    fn evaluate_9d_and_6d() {
        let reference: [Quat<f64>; 3] =
            core::array::from_fn(|k| Quat::from_euler_angles(0.1 * k as f64, -0.2, 0.7 * k as f64));
        let tilt = Quat::from_axis_angle(&Vec3::x_axis(), deg(2.0));
        let estimate = reference.map(|r| Quat::from_axis_angle(&Vec3::z_axis(), deg(30.0)) * r);
        let nine = evaluate(&estimate, &reference, EvalMode::NineD);
        assert_eq!(nine.evaluated(), 3);
        assert_eq!(nine.heading_offset_rad, None);
        assert!((nine.stats.heading.rmse().unwrap() - deg(30.0)).abs() < 1e-12);
        let six = evaluate(&estimate, &reference, EvalMode::SixD);
        assert!((six.heading_offset_rad.unwrap() - deg(30.0)).abs() < 1e-12);
        assert!(six.stats.total.rmse().unwrap() < 1e-12);
        let tilted = estimate.map(|q| tilt * q);
        let a = evaluate(&tilted, &reference, EvalMode::NineD)
            .stats
            .inclination;
        let b = evaluate(&tilted, &reference, EvalMode::SixD)
            .stats
            .inclination;
        assert!((a.rmse().unwrap() - deg(2.0)).abs() < 1e-9);
        assert!((a.rmse().unwrap() - b.rmse().unwrap()).abs() < 1e-12);
        assert_eq!(
            EvalMode::from_name(EvalMode::SixD.as_str()),
            Some(EvalMode::SixD)
        );
        assert_eq!(EvalMode::from_name("3d"), None);
        assert_eq!(evaluate::<f64>(&[], &[], EvalMode::SixD).evaluated(), 0);
    }

    #[test]
    fn stats() {
        let mut s = ErrorStats::<f64>::new();
        assert_eq!(s.rmse(), None);
        for x in [3.0, f64::NAN, 4.0, 0.0] {
            s.push(x);
        }
        assert_eq!(s.count(), 3);
        assert_eq!(s.skipped(), 1);
        assert!((s.rmse().unwrap() - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!((s.mean().unwrap() - 7.0 / 3.0).abs() < 1e-15);
        assert_eq!(s.max(), Some(4.0));
        assert_eq!(s.last(), Some(0.0));
    }
}

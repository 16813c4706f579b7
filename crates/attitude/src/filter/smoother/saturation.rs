//! Clipped samples: which body axes of a sample's accelerometer or gyro reading are at the
//! sensor's full scale, and the uncertainty that leaves in the smoother's inputs.
//!
//! A sensor that clips reports a lower bound of the magnitude on the clipped axis, not the
//! value (`filter::limits`): a ±2 g phone accelerometer reads 2 g during a 4 g foot strike. In
//! the smoother the specific force and the rate are *inputs* of the propagation (`model.rs`), so
//! a clipped axis is an unknown input: the reading stays the nominal input (the other axes are
//! exact, the clipped one is the nearest value the sensor can give), and the unknown excess
//! `e_j` along the clipped body axis `j` becomes process noise along its navigation-frame
//! direction `c_j = C e_j`:
//!
//! ```text
//! Q_vv += σ_f²·w_n·dt·c_j c_jᵀ   (accelerometer axis j clipped)
//! Q_θθ += σ_ω²·w_n·dt·c_j c_jᵀ   (gyro axis j clipped)
//! w_n = min((2n − 1)·dt, τ_e)
//! ```
//!
//! with `σ` the full scale (the excess of a clipped reading is of the order of the range itself:
//! a 4 g impact on a 2 g part) and `n` the sample's position in its run of clipped samples on that
//! axis. The excess is one unknown over a short run: its error after `n` samples has the variance
//! `(n·dt·σ)²`, of which sample `n` adds `(2n − 1)·(dt·σ)²`; beyond `τ_e/2` (an impact's duration,
//! [`EXCESS_TAU_S`]) it is white-equivalent over `τ_e`, `σ²·τ_e·dt` per sample (`q = σ²·τ` for a
//! process of variance `σ²` correlated over `τ`, as the smoother's other rate-dependent terms).
//! The velocity bound then takes up the lost velocity, and a clipped accelerometer row tells
//! nothing about the inclination along its clipped axis; the attitude after a clipped gyro is
//! re-learned from the inclination and the magnetometer.
//!
//! Which rows are clipped is the online filter's verdict (its `ACC_SATURATED` / `GYR_SATURATED`
//! flags: the range given in `CommonParams::limits`, or its detection of a pinned reading), so the
//! two estimators agree on what a clipped row is. A flagged row's clipped axes are those at the
//! range (`SensorLimits`, [`SATURATION_FRACTION`]) or, for a range detected from the data, those
//! at the log's extreme on that axis and side (a clipping sensor reports its largest code). A
//! flagged row with no such axis (the flag of a saturated magnetometer) leaves the
//! accelerometer's input as it is.

use crate::filter::limits::SATURATION_FRACTION;
use crate::filter::{ImuSample, SensorLimits, Status};
use crate::Vec3;
use alloc::vec::Vec;

/// The smallest magnitude a clipped accelerometer reading can have, m/s²: 1.5 g (no
/// accelerometer's range is below ±2 g).
const ACC_CLIP_FLOOR_M_S2: f64 = 1.5 * 9.80665;
/// The smallest magnitude a clipped gyro reading can have, rad/s: 100 °/s (no gyro's range is
/// below ±125 °/s).
const GYR_CLIP_FLOOR_RAD_S: f64 = 100.0 * core::f64::consts::PI / 180.0;

/// The correlation time of a clipped reading's excess, s: an impact's or a foot strike's
/// duration (tens of milliseconds) to a fast turn's.
pub(super) const EXCESS_TAU_S: f64 = 0.1;

/// One sample's clipped axes (bit `j` for body axis `j`) and, per axis, its position in the run
/// of consecutive clipped samples on that axis (1 for the first).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Clipped {
    pub acc_axes: u8,
    pub acc_run: [u32; 3],
    pub gyr_axes: u8,
    pub gyr_run: [u32; 3],
}

/// What the smoother knows of the log's clipped samples: per sample (empty when none is
/// clipped) and the full scales that set the excess's size.
#[derive(Clone, Debug, Default)]
pub(super) struct Saturation {
    per_sample: Vec<Clipped>,
    /// The accelerometer's full scale, m/s² (the given range, else the largest clipped reading).
    pub acc_full_scale_m_s2: f64,
    /// The gyro's full scale, rad/s.
    pub gyr_full_scale_rad_s: f64,
}

impl Saturation {
    /// Sample `k`'s clipped axes (none when the log has no clipped sample).
    #[inline]
    pub fn at(&self, k: usize) -> Clipped {
        self.per_sample.get(k).copied().unwrap_or_default()
    }

    /// The clipped samples of a log, from the online filter's verdicts `status` (one per
    /// sample) and the sensors' ranges `limits`.
    pub fn of_log(
        samples: &[ImuSample<f64>],
        status: &[Status],
        limits: &SensorLimits<f64>,
    ) -> Self {
        let flagged = |st: &Status, bit: Status| st.contains(bit);
        let any_acc = status.iter().any(|s| flagged(s, Status::ACC_SATURATED));
        let any_gyr = status.iter().any(|s| flagged(s, Status::GYR_SATURATED));
        let mut out = Saturation::default();
        if !(any_acc || any_gyr) {
            return out;
        }
        let acc = |s: &ImuSample<f64>| s.acc_m_s2.filter(|a| a.iter().all(|c| c.is_finite()));
        let acc_ext = extremes(samples.iter().filter_map(acc));
        let gyr_ext = extremes(
            samples
                .iter()
                .map(|s| s.gyr_rad_s)
                .filter(|g| g.iter().all(|c| c.is_finite())),
        );
        let mut prev = Clipped::default();
        out.per_sample = samples
            .iter()
            .zip(status)
            .map(|(s, st)| {
                let mut c = Clipped::default();
                if let (true, Some(a)) = (flagged(st, Status::ACC_SATURATED), acc(s)) {
                    let fs = limits.acc_full_scale_m_s2;
                    c.acc_axes = clipped_axes(&a, &acc_ext, fs, ACC_CLIP_FLOOR_M_S2);
                }
                if flagged(st, Status::GYR_SATURATED) {
                    let fs = limits.gyr_full_scale_rad_s;
                    c.gyr_axes = clipped_axes(&s.gyr_rad_s, &gyr_ext, fs, GYR_CLIP_FLOOR_RAD_S);
                }
                for j in 0..3 {
                    let bit = 1u8 << j;
                    c.acc_run[j] = run(c.acc_axes & bit != 0, prev.acc_run[j]);
                    c.gyr_run[j] = run(c.gyr_axes & bit != 0, prev.gyr_run[j]);
                }
                prev = c;
                c
            })
            .collect();
        let largest = |ext: &[f64; 6], axes: fn(&Clipped) -> u8, given: Option<f64>| {
            given.unwrap_or_else(|| {
                let used = out.per_sample.iter().fold(0u8, |m, c| m | axes(c));
                (0..6)
                    .filter(|i| used & (1 << (i / 2)) != 0)
                    .map(|i| ext[i])
                    .fold(0.0, f64::max)
            })
        };
        out.acc_full_scale_m_s2 = largest(&acc_ext, |c| c.acc_axes, limits.acc_full_scale_m_s2);
        out.gyr_full_scale_rad_s = largest(&gyr_ext, |c| c.gyr_axes, limits.gyr_full_scale_rad_s);
        out
    }
}

/// The position in a run of clipped samples: `prev + 1` while clipped, 0 otherwise.
fn run(clipped: bool, prev: u32) -> u32 {
    if clipped {
        prev.saturating_add(1)
    } else {
        0
    }
}

/// The largest magnitude per axis and side (`+x, −x, +y, −y, +z, −z`).
fn extremes(v: impl Iterator<Item = Vec3<f64>>) -> [f64; 6] {
    let mut e = [0.0f64; 6];
    for x in v {
        for j in 0..3 {
            let i = 2 * j + usize::from(x[j] < 0.0);
            e[i] = e[i].max(x[j].abs());
        }
    }
    e
}

/// The axes of a flagged reading `v` that are clipped: at the range `full_scale`
/// (`≥ SATURATION_FRACTION ×`), or at the log's extreme on that axis and side (`ext`) beyond
/// `floor` (the smallest range of such sensors: an axis that only sits at its largest value
/// of a calm log is not clipped).
fn clipped_axes(v: &Vec3<f64>, ext: &[f64; 6], full_scale: Option<f64>, floor: f64) -> u8 {
    let mut axes = 0u8;
    for j in 0..3 {
        let a = v[j].abs();
        let at_range = full_scale.is_some_and(|fs| a >= fs * SATURATION_FRACTION);
        let at_extreme = a >= floor && a >= ext[2 * j + usize::from(v[j] < 0.0)];
        if at_range || at_extreme {
            axes |= 1 << j;
        }
    }
    axes
}

/// The process noise a clipped input adds for one sample of `dt_s`: `σ²·w_n·dt·Σ_j c_j c_jᵀ`
/// over the clipped axes `axes` (their runs `runs`), `c_j` the column `j` of `c` (the body axis
/// in the navigation frame), `σ` the full scale (module documentation). Adds to `q`.
pub(super) fn add_excess_noise(
    q: &mut [[f64; 3]; 3],
    axes: u8,
    runs: &[u32; 3],
    c: &crate::Mat3<f64>,
    full_scale: f64,
    dt_s: f64,
) {
    for j in 0..3 {
        if axes & (1 << j) == 0 {
            continue;
        }
        let n = f64::from(runs[j].max(1));
        let w = ((2.0 * n - 1.0) * dt_s).min(EXCESS_TAU_S);
        let s = full_scale * full_scale * w * dt_s;
        for r in 0..3 {
            for col in 0..3 {
                q[r][col] += s * c[(r, j)] * c[(col, j)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(acc: [f64; 3], gyr: [f64; 3]) -> ImuSample<f64> {
        ImuSample {
            dt_s: 0.005,
            gyr_rad_s: Vec3::from(gyr),
            acc_m_s2: Some(Vec3::from(acc)),
            mag: None,
        }
    }

    #[test]
    fn flagged_rows_get_their_clipped_axes_and_runs() {
        let pinned = -19.545;
        let s = [
            sample([1.0, 9.0, 2.0], [0.1, 0.0, 0.0]),
            sample([pinned, 9.0, 2.0], [0.1, 0.0, 0.0]),
            sample([pinned, 19.7, 2.0], [0.1, 0.0, 0.0]),
            sample([pinned, 9.0, 2.0], [0.1, 0.0, 0.0]),
            sample([-3.0, 9.0, 2.0], [0.1, 0.0, 40.0]),
            // Flagged (a saturated magnetometer shares the bit) with no clipped axis.
            sample([-3.0, 9.0, 2.0], [0.1, 0.0, 0.0]),
        ];
        let a = Status::ACC_SATURATED;
        let st = [Status::empty(), a, a, a, Status::GYR_SATURATED, a];
        // No range given for the accelerometer: its axes from the log's extremes (x pinned at
        // −19.545, y at +19.7 once); the gyro's from its range (2000 °/s = 34.9 rad/s).
        let limits = SensorLimits {
            acc_full_scale_m_s2: None,
            ..SensorLimits::default()
        };
        let sat = Saturation::of_log(&s, &st, &limits);
        let axes: Vec<u8> = (0..6).map(|k| sat.at(k).acc_axes).collect();
        assert_eq!(axes, [0, 0b001, 0b011, 0b001, 0, 0]);
        let runs: Vec<u32> = (0..6).map(|k| sat.at(k).acc_run[0]).collect();
        assert_eq!(runs, [0, 1, 2, 3, 0, 0]);
        assert_eq!(sat.at(4).gyr_axes, 0b100);
        assert_eq!(sat.at(4).gyr_run, [0, 0, 1]);
        assert_eq!(sat.acc_full_scale_m_s2, 19.7);
        assert_eq!(
            sat.gyr_full_scale_rad_s,
            limits.gyr_full_scale_rad_s.unwrap()
        );
        // Nothing flagged: no per-sample record at all.
        let none = Saturation::of_log(&s, &[Status::empty(); 6], &limits);
        assert!(none.per_sample.is_empty());
        assert_eq!(none.at(3), Clipped::default());
    }

    #[test]
    fn the_excess_of_a_run_grows_as_one_unknown_then_as_white_noise() {
        let c = crate::Mat3::identity();
        let dt = 0.005;
        // The first n samples of a run on x add up to (n·dt·σ)² on x alone.
        let mut q = [[0.0; 3]; 3];
        for n in 1..=8 {
            add_excess_noise(&mut q, 0b001, &[n, 0, 0], &c, 2.0, dt);
        }
        assert!((q[0][0] - (8.0 * dt * 2.0f64).powi(2)).abs() < 1e-15);
        assert_eq!((q[1][1], q[2][2], q[0][1]), (0.0, 0.0, 0.0));
        // Long into a run: σ²·τ_e·dt per sample.
        let mut q = [[0.0; 3]; 3];
        add_excess_noise(&mut q, 0b010, &[0, 1_000, 0], &c, 2.0, dt);
        assert!((q[1][1] - 4.0 * EXCESS_TAU_S * dt).abs() < 1e-15);
    }
}

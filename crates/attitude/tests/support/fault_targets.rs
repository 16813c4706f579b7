//! The targets a filter is held to on each fault scenario of [`attitude::sim::faults`] (issue
//! 8's: time windows in true time with error limits), and the evaluation against them. Test
//! policy, kept out of the `no_std` product code: the tests (`filter_faults.rs`, as
//! `#[path = "support/fault_targets.rs"] mod fault_targets`) and `attitude-bench`'s
//! `robustness` (the table of docs/robustness.md) include this one file.

// Each includer uses a part of it.
#![allow(dead_code)]

use attitude::sim::faults::{
    Scenario, FAULT_TIME_S, GAP_LEN_S, SPIN_HOLD_S, SPIN_RAMP_S, SPIN_START_S,
};
use attitude::{Quat, Real};

/// The end of every open window (beyond every scenario).
const END: f64 = 1e9;

/// The errors a [`Check`] bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Total attitude error angle.
    Total,
    /// Inclination (tilt) error.
    Inclination,
    /// Heading error.
    Heading,
}

/// One target: the largest `quantity` error over rows with true time in `[from_s, to_s)` must be
/// below `limit_deg`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Check {
    /// Window start (true time), s.
    pub from_s: f64,
    /// Window end (true time), s.
    pub to_s: f64,
    /// What is bounded.
    pub quantity: Quantity,
    /// The limit, degrees.
    pub limit_deg: f64,
    /// Short label for tables.
    pub label: &'static str,
}

const fn check(from_s: f64, to_s: f64, q: Quantity, limit_deg: f64, label: &'static str) -> Check {
    Check {
        from_s,
        to_s,
        quantity: q,
        limit_deg,
        label,
    }
}

/// The targets of `scenario` (9D, default filter): issue 8's, as time windows (true time) with
/// error limits.
pub fn checks(scenario: &Scenario) -> &'static [Check] {
    use Quantity::*;
    const FEW: &[Check] = &[
        check(3.0, END, Total, 2.0, "total from 3 s"),
        check(3.0, END, Inclination, 1.0, "incl from 3 s"),
    ];
    const BURST: &[Check] = &[
        check(3.0, END, Total, 2.0, "total from 3 s"),
        check(3.0, END, Inclination, 1.0, "incl from 3 s"),
        check(FAULT_TIME_S + 1.0, END, Total, 2.0, "total 1 s after"),
    ];
    const GAP_END: f64 = FAULT_TIME_S + GAP_LEN_S;
    const ACC_B: &[Check] = &[
        check(3.0, END, Inclination, 3.0, "incl"),
        check(13.0, 20.0, Inclination, 1.5, "incl 3 s after #1"),
        check(23.0, 30.0, Inclination, 1.5, "incl 3 s after #2"),
        check(33.0, END, Inclination, 1.5, "incl 3 s after #3"),
        check(3.0, END, Heading, 5.0, "heading"),
    ];
    const SPIN_STOP: f64 = SPIN_START_S + 2.0 * SPIN_RAMP_S + SPIN_HOLD_S;
    const CLEAN: &[Check] = &[
        check(3.0, END, Total, 2.0, "total from 3 s"),
        check(3.0, END, Inclination, 1.0, "incl from 3 s"),
    ];
    const JITTER: &[Check] = &[check(3.0, END, Total, 1.0, "total from 3 s")];
    const GAP: &[Check] = &[
        check(3.0, END, Total, 3.0, "total"),
        check(3.0, END, Inclination, 2.5, "incl"),
        check(GAP_END + 2.25, END, Total, 1.0, "total 2.25 s after"),
    ];
    const NORM_G: &[Check] = &[
        check(3.0, END, Total, 4.0, "total"),
        check(3.0, END, Heading, 5.0, "heading"),
    ];
    const SPIN: &[Check] = &[
        check(3.0, END, Total, 1.5, "total"),
        check(SPIN_STOP, END, Inclination, 0.5, "incl after stop"),
    ];
    const FLIP_CHECKS: &[Check] = &[
        check(3.0, FAULT_TIME_S, Total, 2.0, "total before"),
        check(FAULT_TIME_S + 3.0, END, Total, 2.0, "total 3 s after"),
    ];
    const CONING: &[Check] = &[
        check(3.0, END, Inclination, 1.0, "incl from 3 s"),
        check(3.0, END, Total, 2.0, "total from 3 s"),
    ];
    const STATIC: &[Check] = &[
        check(10.0, END, Inclination, 0.5, "incl after 10 s"),
        check(30.0, END, Total, 2.0, "total after 30 s"),
    ];
    match scenario {
        Scenario::GyrOverrangeBurst => BURST,
        s if s.is_few_sample() => FEW,
        Scenario::Clean | Scenario::MagMissing => CLEAN,
        Scenario::JitterDrop => JITTER,
        Scenario::Gap => GAP,
        Scenario::AccBursts => ACC_B,
        Scenario::AccBurstNormG => NORM_G,
        Scenario::FastSpin => SPIN,
        Scenario::GyrClippedFlip => FLIP_CHECKS,
        Scenario::ConingVibration => CONING,
        Scenario::StaticBias => STATIC,
        _ => &[],
    }
}

/// Most checks a scenario has ([`checks`]).
pub const MAX_CHECKS: usize = 5;

/// The largest error seen in each of a scenario's [`Check`] windows, degrees (in the order of
/// [`checks`]; unused entries 0). A non-finite estimate counts as 180°.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Worst {
    /// Per check, the largest error in its window, degrees.
    pub deg: [f64; MAX_CHECKS],
    /// Number of checks.
    pub n: usize,
}

impl Worst {
    /// Empty: every window's maximum 0.
    pub fn new(scenario: &Scenario) -> Self {
        Self {
            deg: [0.0; MAX_CHECKS],
            n: checks(scenario).len().min(MAX_CHECKS),
        }
    }

    /// Adds one row: its true time, the truth and the estimate.
    pub fn push<T: Real>(
        &mut self,
        scenario: &Scenario,
        t_true_s: f64,
        truth: &Quat<T>,
        est: &Quat<T>,
    ) {
        let e = attitude::metrics::attitude_errors(est, truth);
        for (c, w) in checks(scenario).iter().zip(self.deg.iter_mut()) {
            if t_true_s < c.from_s || t_true_s >= c.to_s {
                continue;
            }
            let v = match c.quantity {
                Quantity::Total => e.total_rad,
                Quantity::Inclination => e.inclination_rad,
                Quantity::Heading => e.heading_rad,
            }
            .to_f64()
            .to_degrees();
            let v = if v.is_finite() { v } else { 180.0 };
            if v > *w {
                *w = v;
            }
        }
    }

    /// Every check below its limit.
    pub fn passed(&self, scenario: &Scenario) -> bool {
        checks(scenario)
            .iter()
            .zip(self.deg.iter())
            .all(|(c, w)| *w < c.limit_deg)
    }
}

/// Runs a filter over a scenario's rows as `attitude run` does (`dt` from the time stamps; a
/// NaN stamp gives a NaN `dt` and the previous valid stamp is kept; the first row's `dt` is the
/// nominal step) and returns the worst errors of its checks. `use_mag: false` is 6D (then the
/// heading checks compare an arbitrary heading; use them in 9D).
pub fn evaluate<T: Real, F: attitude::filter::OrientationFilter<T> + ?Sized>(
    filter: &mut F,
    scenario: &Scenario,
    rate_hz: f64,
    use_mag: bool,
) -> Worst {
    let mut worst = Worst::new(scenario);
    let mut t_prev: Option<T> = None;
    for r in scenario.rows::<T>(rate_hz) {
        let dt_s = match t_prev {
            Some(tp) => r.t_s - tp,
            None => T::lit(1.0 / rate_hz),
        };
        if r.t_s.is_finite_val() {
            t_prev = Some(r.t_s);
        }
        let sample = attitude::filter::ImuSample {
            dt_s,
            gyr_rad_s: r.gyr_rad_s,
            acc_m_s2: Some(r.acc_m_s2),
            mag: if use_mag { Some(r.mag_ut) } else { None },
        };
        filter.update(&sample);
        worst.push(
            scenario,
            r.t_true_s.to_f64(),
            &r.q_nav_body,
            &filter.attitude(),
        );
    }
    worst
}

//! Smooth changes of a scalar over time: the quintic smooth step and sums of steps, the building
//! blocks of every simulated trajectory.

use crate::ParamError;
use alloc::vec::Vec;

/// The quintic smooth step on `u = (t − t0)/T`: its value `s(u) = 10u³ − 15u⁴ + 6u⁵` and its first
/// and second time derivatives (per unit change). `s` goes from 0 to 1 with zero rate and zero
/// second derivative at both ends, so a sum of steps is twice continuously differentiable.
pub fn step(t: f64, t0: f64, dur: f64) -> (f64, f64, f64) {
    if t <= t0 {
        return (0.0, 0.0, 0.0);
    }
    if t >= t0 + dur {
        return (1.0, 0.0, 0.0);
    }
    let u = (t - t0) / dur;
    let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / dur;
    let dds = (60.0 * u - 180.0 * u * u + 120.0 * u * u * u) / (dur * dur);
    (s, ds, dds)
}

/// `∫_{−∞}^{t} s dt'` of the quintic step: `T·u⁴(5/2 − 3u + u²)` during the step, `T/2 + (t − t0 − T)`
/// after it (the integral of `s` over the step is `T/2`).
pub fn step_integral(t: f64, t0: f64, dur: f64) -> f64 {
    if t <= t0 {
        return 0.0;
    }
    if t >= t0 + dur {
        return 0.5 * dur + (t - t0 - dur);
    }
    let u = (t - t0) / dur;
    dur * u * u * u * u * (2.5 + u * (-3.0 + u))
}

/// A smooth change of a quantity by `delta` over `[t_start_s, t_start_s + duration_s]` along the
/// quintic step ([`step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ramp {
    /// Start time, s.
    pub t_start_s: f64,
    /// Duration, s (> 0).
    pub duration_s: f64,
    /// Change of the quantity over the ramp (its unit is the quantity's).
    pub delta: f64,
}

impl Ramp {
    /// A ramp of `delta` from `t_start_s` over `duration_s`.
    pub const fn new(t_start_s: f64, duration_s: f64, delta: f64) -> Self {
        Self {
            t_start_s,
            duration_s,
            delta,
        }
    }

    /// `Err` unless the times and the change are finite and the duration is positive.
    pub fn validate(&self, name: &'static str) -> Result<(), ParamError> {
        if !(self.t_start_s.is_finite() && self.delta.is_finite()) {
            return Err(ParamError::new(
                name,
                if self.t_start_s.is_finite() {
                    self.delta
                } else {
                    self.t_start_s
                },
                "finite start time and change",
            ));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(ParamError::new(
                name,
                self.duration_s,
                "a ramp duration finite and > 0",
            ));
        }
        Ok(())
    }
}

/// A scalar of time: an initial value plus a sum of [`Ramp`]s. Its value and first two
/// derivatives ([`Profile::at`]) and its time integral ([`Profile::integral`]) are closed form.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Profile {
    /// Value before every ramp.
    pub initial: f64,
    /// The changes (they add up and may overlap).
    pub ramps: Vec<Ramp>,
}

impl Profile {
    /// A profile with value `initial` and no ramp.
    pub const fn constant(initial: f64) -> Self {
        Self {
            initial,
            ramps: Vec::new(),
        }
    }

    /// Adds a ramp of `delta` over `[t_start_s, t_start_s + duration_s]`.
    pub fn ramp(mut self, t_start_s: f64, duration_s: f64, delta: f64) -> Self {
        self.ramps.push(Ramp::new(t_start_s, duration_s, delta));
        self
    }

    /// Adds a pulse: up by `delta` over `ramp_s` from `t_start_s`, held, and back down by `delta`
    /// over `ramp_s` ending at `t_start_s + duration_s` (so the whole pulse lasts `duration_s`).
    pub fn pulse(self, t_start_s: f64, duration_s: f64, ramp_s: f64, delta: f64) -> Self {
        self.ramp(t_start_s, ramp_s, delta)
            .ramp(t_start_s + duration_s - ramp_s, ramp_s, -delta)
    }

    /// The value and its first and second time derivatives at `t_s`.
    pub fn at(&self, t_s: f64) -> (f64, f64, f64) {
        let mut v = (self.initial, 0.0, 0.0);
        for r in &self.ramps {
            let (s, ds, dds) = step(t_s, r.t_start_s, r.duration_s);
            v.0 += r.delta * s;
            v.1 += r.delta * ds;
            v.2 += r.delta * dds;
        }
        v
    }

    /// `∫_0^{t} value dt'` (for `t ≥ 0`; ramps that start before 0 count from 0 on).
    pub fn integral(&self, t_s: f64) -> f64 {
        let mut x = self.initial * t_s;
        for r in &self.ramps {
            x += r.delta
                * (step_integral(t_s, r.t_start_s, r.duration_s)
                    - step_integral(0.0, r.t_start_s, r.duration_s));
        }
        x
    }

    /// `Err` for a non-finite initial value or an invalid ramp.
    pub fn validate(&self, name: &'static str) -> Result<(), ParamError> {
        if !self.initial.is_finite() {
            return Err(ParamError::new(name, self.initial, "finite"));
        }
        self.ramps.iter().try_for_each(|r| r.validate(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The derivatives of `step` and the integral match central differences of each other.
    #[test]
    fn step_derivatives_and_integral_agree() {
        let h = 1e-5;
        for i in 0..200 {
            let t = -0.5 + 0.0173 * i as f64;
            let (_, ds, dds) = step(t, 0.3, 2.0);
            let (sp, dsp, _) = step(t + h, 0.3, 2.0);
            let (sm, dsm, _) = step(t - h, 0.3, 2.0);
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 1e-8);
            assert!(((dsp - dsm) / (2.0 * h) - dds).abs() < 1e-6);
            let di = (step_integral(t + h, 0.3, 2.0) - step_integral(t - h, 0.3, 2.0)) / (2.0 * h);
            assert!((di - step(t, 0.3, 2.0).0).abs() < 1e-8);
        }
        let p = Profile::constant(2.0).pulse(1.0, 5.0, 1.0, 3.0);
        // ∫_0^10 = 20 + 3·(5 − 1) (the pulse's area: its hold plus two half ramps).
        assert!((p.integral(10.0) - (20.0 + 12.0)).abs() < 1e-12);
        assert_eq!(p.at(3.0).0, 5.0);
        assert_eq!(p.at(7.0), (2.0, 0.0, 0.0));
    }
}

//! Aiding of the specific force: the body's known acceleration, from GNSS velocity or from
//! airspeed, removed before any filter's inclination correction (`no_std`, no allocation, f32
//! and f64).
//!
//! Every filter of the crate takes the accelerometer's specific force `f_body` as a measurement
//! of the vertical, assuming that on average the body does not accelerate. In flight that is
//! wrong for minutes: a coordinated turn at 20 m/s and 0.2 rad/s has a centripetal acceleration of
//! 4 m/s² that turns with the aircraft, and the filters sit 21° off the vertical (issue 26). This
//! stage sits between the sensors and a filter's update: per IMU sample it returns the specific
//! force with the known acceleration removed, `f_body − C_nav_bodyᵀ·a_nav`, which the filter then
//! takes as its accelerometer sample. Without GNSS and airspeed it returns `f_body` unchanged
//! (the same bits).
//!
//! # GNSS velocity, at its time of validity
//!
//! A GNSS velocity `v_k` is valid at `t_k` (its time of validity) and arrives `delay` later. The
//! mean acceleration over a window `[t_j, t_k]` between two fixes is exact:
//! `ā_nav = (v_k − v_j)/(t_k − t_j)`. The stage keeps the specific force of the last
//! [`HISTORY_SLOTS`] slots (≥ [`AidingParams::slot_s`] each) in a fixed ring, rotated into its own
//! gyro-only strapdown frame `S` (`q_S_B ← q_S_B ⊗ exp(ω·dt)`, inertial up to the gyro error over
//! the ≈ 1 s the history spans), integrated by the trapezoidal rule; the mean over the **same**
//! window is
//!
//! ```text
//! f̄_S = 1/(t_k − t_j) ∫ q_S_B(τ)·f_body(τ) dτ = C_S_nav·(ā_nav + g ẑ)        (S inertial)
//! ```
//!
//! so that, at any later IMU sample `t` (the fix has arrived; its age does not matter), the
//! corrected specific force
//!
//! ```text
//! f_corr(t) = q_S_B(t)⁻¹·f̄_S − Ĉ_nav_body(t)ᵀ·ā_nav  =  C_nav_body(t)ᵀ·g ẑ + (C − Ĉ)ᵀ·ā_nav
//! ```
//!
//! is the gravity seen in the current body plus a term that vanishes when the filter's attitude
//! `Ĉ` is right: the delay and the window length drop out exactly, however the acceleration
//! turns in between (a turn's centripetal acceleration turns at the turn rate; subtracting the
//! delayed `ā_nav` from the *current* `f_body` would leave `|a|·ω·(delay + window/2)`, 0.7° in
//! the reference turn). The current accelerometer sample does not enter: its noise and vibration
//! are averaged over the window. What is left: the heading error `ψ` of `Ĉ` turns `ā_nav`, an
//! inclination error of about `ψ·|ā|/g` (the stage needs the filter's heading: 9D, or
//! [`AidingParams::nav_from_enu_yaw_rad`]); the gyro error over the window and the delay (pass
//! the bias-corrected rate); a wrong delay, `|da/dt|·δ`.
//!
//! The windows: the newest earlier fix at least [`AidingParams::window_s`] before `t_k` (the first
//! fixes: the oldest that the history covers). Noise: `σ_ā = √(σ_k² + σ_j²)/(t_k − t_j)` per axis
//! (0.28 m/s² for 0.1 m/s and 0.5 s), then averaged by the filter's own low-pass.
//!
//! This is PX4 `attitude_estimator_q`'s idea (it subtracts the GNSS-velocity derivative from
//! the accelerometer before its tilt correction, at the fix's arrival) and ArduPilot DCM's
//! (`drift_correction` compares the GNSS velocity change with the integral of the rotated
//! accelerometer over the GNSS interval), implemented here from the equations above with the
//! window matched at the time of validity; Groves, *Principles of GNSS, Inertial, and Multisensor
//! Integrated Navigation Systems*, 2nd ed. (2013), Sec. 5.4 (the specific force in the
//! navigation frame) and Sec. 14.1.5 (processing a measurement at its time of validity). No code
//! of either was copied.
//!
//! # Airspeed (no GNSS)
//!
//! With the true airspeed `V` along body x and no sideslip or angle of attack (coordinated
//! flight, body x along the air-relative velocity, constant wind), `v_body = (V, 0, 0)` and
//!
//! ```text
//! a_body = dv_body/dt + ω × v_body = (V̇, 0, 0) + (0, ω_z·V, −ω_y·V)
//! ```
//!
//! The centripetal term `ω × (V, 0, 0)` is removed ([`Aiding::correct`]); `V̇` is not (it
//! would need a derivative of a noisy airspeed; a speed change still tilts the estimate as
//! today). ArduPilot DCM's idea (airspeed × yaw rate for the centripetal acceleration without
//! GNSS), implemented from this equation. An angle of attack `α` leaves `|ω|·V·sin α`.
//!
//! # Faults, flagged per sample ([`AidStatus`])
//!
//! - **Outage**: a GNSS reference older than [`AidingParams::max_age_s`] (since its time of
//!   validity) is not used: `GNSS_STALE`, then airspeed if fresh, else `f_body` unchanged.
//! - **Jumps and outliers**: the innovation `r_k = Ĉ·q_S_B⁻¹·f̄_S − ā_nav` (gravity plus the
//!   filter's tilt error times g) changes little between two references; a change beyond
//!   `gate_sigma·√(σ_ā,k² + σ_ā,k−1²) + gate_floor_m_s2` rejects the fix (`GNSS_REJECTED`, not
//!   used as a window end). After `reset_after` rejections in a row the GNSS history restarts
//!   from the current fix (`GNSS_RESET`): a persistent step is then accepted.
//! - **Wrong delay**: a delay off by `δ` makes `r_k ≈ b + (dā/dt)·δ`. A least-squares fit of
//!   the high-passed `r_k` on the IMU's own `dā/dt` (the change of `f̄` between references),
//!   with a forgetting time [`AidingParams::delay_check_tau_s`], estimates `δ`
//!   ([`Aiding::delay_error_s`]); `GNSS_DELAY_SUSPECT` when `|δ̂|` exceeds
//!   [`AidingParams::delay_tolerance_s`] and three of its standard deviations.
//! - Non-finite or out-of-order fixes: `GNSS_INVALID`, not used. A fix whose window the IMU
//!   history does not cover: `GNSS_HISTORY_SHORT`.
//!
//! Status bits are their own `u16` ([`AidStatus`]); the filter's [`super::Status`] is unchanged.

// `!(x > y)` is deliberate throughout: it is also true when `x` is NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{ImuSample, OrientationFilter, Robust, Status};
use crate::rotation::quat_from_rotvec;
use crate::{ParamError, Quat, Real, Vec3};

/// Slots of the specific-force history (each ≥ [`AidingParams::slot_s`]; with the default 10 ms,
/// ≥ 1.92 s: window plus delay must fit).
pub const HISTORY_SLOTS: usize = 192;
/// GNSS fixes kept for the windows (enough for a 1 s window at up to 25 Hz).
const FIXES: usize = 32;
/// The tilt error, seen in the first GNSS-corrected sample after an outage, beyond which
/// [`Aiding::update_robust`] re-levels the filter (3°): after minutes of a turn without GNSS the
/// filter is 20° off, and its accelerometer gate would take the corrected specific force for a
/// disturbance.
pub const RELEVEL_RAD: f64 = 0.052_359_877_559_829_89;
/// Fixes that may wait for the IMU to reach their time of validity.
const PENDING: usize = 4;

/// `Rz(yaw)`: the rotation from ENU into a navigation frame turned by `yaw_rad` about the
/// vertical (`a_nav = Rz(yaw)·a_enu`, [`AidingParams::nav_from_enu_yaw_rad`]).
pub fn nav_from_enu<T: Real>(yaw_rad: T) -> Quat<T> {
    let (sh, ch) = (yaw_rad * T::lit(0.5)).sin_cos();
    Quat::new_unchecked(nalgebra::Quaternion::new(ch, T::zero(), T::zero(), sh))
}

/// A receiver's reported 1σ speed accuracy, m/s, as the stage takes it: a non-positive or
/// non-finite σ (none reported) is 0.1 m/s.
pub fn gnss_sigma_m_s<T: Real>(sigma_m_s: T) -> T {
    if sigma_m_s.is_finite_val() && sigma_m_s > T::zero() {
        sigma_m_s
    } else {
        T::lit(0.1)
    }
}

/// The parameters of [`Aiding`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(default, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct AidingParams<T> {
    /// GNSS differencing window, s (> 0): the acceleration is the mean over at least this much
    /// (1 s: 0.14 m/s² of noise per reference for 0.1 m/s fixes; the window is matched, so its
    /// length costs no lag, only the history's memory).
    pub window_s: T,
    /// Shortest slot of the specific-force history, s (> 0): [`HISTORY_SLOTS`] × this is the
    /// longest window plus delay the stage can match (10 ms: 1.92 s).
    pub slot_s: T,
    /// A GNSS reference older than this (now minus its time of validity) is not used, s (> 0;
    /// 1 s: with 10 Hz fixes and a 0.1 s delay, about eight fixes missed; the fallback takes
    /// over within a second of an outage).
    pub max_age_s: T,
    /// The yaw of the filter's navigation frame from ENU, rad: `a_nav = Rz(yaw)·a_enu`. 0 when
    /// the filter's heading is referenced to true north (its declination given); the
    /// declination (east positive) when it references magnetic north.
    pub nav_from_enu_yaw_rad: T,
    /// Jump gate: change of the innovation between references, in its σ (> 0; 5).
    pub gate_sigma: T,
    /// Jump gate floor, m/s² (≥ 0; 1 m/s²: a 1 m/s step over the 1 s window).
    pub gate_floor_m_s2: T,
    /// Rejections in a row after which the GNSS history restarts (≥ 1; 3).
    pub reset_after: u32,
    /// Airspeed older than this is not used, s (> 0; 0.5).
    pub airspeed_max_age_s: T,
    /// Forgetting time of the delay check, s (> 0; 20 s).
    pub delay_check_tau_s: T,
    /// Delay error above which `GNSS_DELAY_SUSPECT` is set, s (> 0; 0.05 s).
    pub delay_tolerance_s: T,
    /// The span of the changes of acceleration the yaw estimate compares, s (> 0; 2 s).
    pub yaw_span_s: T,
    /// Forgetting time of the yaw estimate, s (> 0; 10 s).
    pub yaw_tau_s: T,
    /// Weight of the prior "the filter's heading is right" in the yaw estimate, (m/s²)²
    /// (≥ 0; 20: about 2 s of a 0.2 rad/s turn at 20 m/s). 0: the filter's heading is
    /// arbitrary (6D); GNSS is then used only once the turns and accelerations have shown the
    /// yaw (`yaw_min_info_m2_s4`).
    pub yaw_prior_m2_s4: T,
    /// Information (`|Σ Δa_nav × Δf_nav|` and `·`) the yaw estimate needs before GNSS is used
    /// without a prior, (m/s²)² (> 0; 10). The yaw's σ is about `σ_Δa·√n_w/√I` (`σ_Δa ≈
    /// √2·σ_ā`, ≈ 0.2 m/s² for 0.1 m/s fixes over the 1 s window; `n_w ≈ 10` pairs share a
    /// window's noise): 11° at 10 (m/s²)². A yaw error `ψ` leaves `2·sin(ψ/2)` of the
    /// acceleration's tilt (0.19 at 11°), so aiding beats none long before the yaw is exact.
    pub yaw_min_info_m2_s4: T,
}

impl<T: Real> Default for AidingParams<T> {
    fn default() -> Self {
        Self {
            window_s: T::lit(1.0),
            slot_s: T::lit(0.01),
            max_age_s: T::lit(1.0),
            nav_from_enu_yaw_rad: T::zero(),
            gate_sigma: T::lit(5.0),
            gate_floor_m_s2: T::lit(1.0),
            reset_after: 3,
            airspeed_max_age_s: T::lit(0.5),
            delay_check_tau_s: T::lit(20.0),
            delay_tolerance_s: T::lit(0.05),
            yaw_span_s: T::lit(2.0),
            yaw_tau_s: T::lit(10.0),
            yaw_prior_m2_s4: T::lit(20.0),
            yaw_min_info_m2_s4: T::lit(10.0),
        }
    }
}

impl<T: Real> AidingParams<T> {
    /// Checks every field (finite, the signs above).
    pub fn validate(&self) -> Result<(), ParamError> {
        let pos = [
            (self.window_s, "window_s"),
            (self.slot_s, "slot_s"),
            (self.max_age_s, "max_age_s"),
            (self.gate_sigma, "gate_sigma"),
            (self.airspeed_max_age_s, "airspeed_max_age_s"),
            (self.delay_check_tau_s, "delay_check_tau_s"),
            (self.delay_tolerance_s, "delay_tolerance_s"),
            (self.yaw_span_s, "yaw_span_s"),
            (self.yaw_tau_s, "yaw_tau_s"),
            (self.yaw_min_info_m2_s4, "yaw_min_info_m2_s4"),
        ];
        for (x, name) in pos {
            if !(x.is_finite_val() && x > T::zero()) {
                return Err(ParamError::new(name, x.to_f64(), "finite and > 0"));
            }
        }
        for (x, name) in [
            (self.gate_floor_m_s2, "gate_floor_m_s2"),
            (self.yaw_prior_m2_s4, "yaw_prior_m2_s4"),
        ] {
            if !(x.is_finite_val() && x >= T::zero()) {
                return Err(ParamError::new(name, x.to_f64(), "finite and >= 0"));
            }
        }
        if !self.nav_from_enu_yaw_rad.is_finite_val() {
            return Err(ParamError::new(
                "nav_from_enu_yaw_rad",
                self.nav_from_enu_yaw_rad.to_f64(),
                "finite",
            ));
        }
        if self.reset_after == 0 {
            return Err(ParamError::new("reset_after", 0.0, ">= 1"));
        }
        Ok(())
    }
}

/// What the aiding stage did with one sample: its own set of flags (the filter's
/// [`super::Status`] stays as it is).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AidStatus(pub u16);

impl AidStatus {
    /// The specific force was corrected with a GNSS reference.
    pub const GNSS_USED: AidStatus = AidStatus(1 << 0);
    /// A GNSS fix was matched at its time of validity during this sample (a new reference).
    pub const GNSS_UPDATE: AidStatus = AidStatus(1 << 1);
    /// The centripetal term from airspeed was removed.
    pub const AIRSPEED_USED: AidStatus = AidStatus(1 << 2);
    /// GNSS was used before but the reference is older than `max_age_s` (an outage).
    pub const GNSS_STALE: AidStatus = AidStatus(1 << 3);
    /// A fix failed the jump gate and was not used.
    pub const GNSS_REJECTED: AidStatus = AidStatus(1 << 4);
    /// After `reset_after` rejections the GNSS history restarted from the current fix.
    pub const GNSS_RESET: AidStatus = AidStatus(1 << 5);
    /// The online delay check says the GNSS delay is off by more than `delay_tolerance_s`.
    pub const GNSS_DELAY_SUSPECT: AidStatus = AidStatus(1 << 6);
    /// A fix was non-finite, or not later than the previous one: not used.
    pub const GNSS_INVALID: AidStatus = AidStatus(1 << 7);
    /// A fix's window reached before the IMU history (delay plus window too long): not used.
    pub const GNSS_HISTORY_SHORT: AidStatus = AidStatus(1 << 8);

    /// The first GNSS-corrected sample after an outage ([`Aiding::update_robust`] re-levels the
    /// filter on it when its tilt is off by more than [`RELEVEL_RAD`]).
    pub const GNSS_RESUMED: AidStatus = AidStatus(1 << 9);

    const NAMES: [(AidStatus, &'static str); 10] = [
        (Self::GNSS_USED, "gnss"),
        (Self::GNSS_UPDATE, "gnss_update"),
        (Self::AIRSPEED_USED, "airspeed"),
        (Self::GNSS_STALE, "gnss_stale"),
        (Self::GNSS_REJECTED, "gnss_rejected"),
        (Self::GNSS_RESET, "gnss_reset"),
        (Self::GNSS_DELAY_SUSPECT, "gnss_delay_suspect"),
        (Self::GNSS_INVALID, "gnss_invalid"),
        (Self::GNSS_HISTORY_SHORT, "gnss_history_short"),
        (Self::GNSS_RESUMED, "gnss_resumed"),
    ];

    /// No flag set.
    pub const fn empty() -> AidStatus {
        AidStatus(0)
    }
    /// `true` when every flag of `other` is set.
    pub const fn contains(self, other: AidStatus) -> bool {
        self.0 & other.0 == other.0
    }
    /// Sets the flags of `other`.
    pub fn insert(&mut self, other: AidStatus) {
        self.0 |= other.0;
    }
}

impl core::ops::BitOr for AidStatus {
    type Output = AidStatus;
    fn bitor(self, rhs: AidStatus) -> AidStatus {
        AidStatus(self.0 | rhs.0)
    }
}

impl core::ops::BitOrAssign for AidStatus {
    fn bitor_assign(&mut self, rhs: AidStatus) {
        self.0 |= rhs.0;
    }
}

/// The flags' names joined by `|` (`none` when empty), as [`super::Status`] prints.
impl core::fmt::Display for AidStatus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        super::write_flag_names(f, &Self::NAMES, |flag| self.contains(flag))
    }
}

/// One slot of the history: `∫ q_S_B·f_body dτ` over `(t0_s, t1_s]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Slot<T: Real> {
    t0_s: T,
    t1_s: T,
    int_s: Vec3<T>,
}

/// A GNSS velocity fix at its time of validity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Fix<T: Real> {
    t_s: T,
    vel_enu_m_s: Vec3<T>,
    sigma_m_s: T,
}

/// The current GNSS reference: the matched window's means.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Reference<T: Real> {
    /// Time of validity of the window's newer fix, s.
    t_valid_s: T,
    /// Mid-time of the window, s.
    t_mid_s: T,
    /// `f̄_S`, m/s².
    f_s: Vec3<T>,
    /// `ā` in the filter's navigation frame, m/s².
    a_nav: Vec3<T>,
    /// Per-axis 1σ of `ā`, m/s².
    sigma_a: T,
    /// The innovation `r = Ĉ·q_S_B⁻¹·f̄_S − ā`, m/s².
    resid: Vec3<T>,
}

/// The aiding stage (see the [module documentation](self)). Per IMU sample, in time order:
/// [`Self::push_gnss`] / [`Self::push_airspeed`] for what arrived, then [`Self::correct`], whose
/// result is the filter's accelerometer sample.
#[derive(Clone, Debug)]
pub struct Aiding<T: Real> {
    p: AidingParams<T>,
    /// `q_S_B`: the stage's gyro-only strapdown.
    q_s_b: Quat<T>,
    /// Time of the last IMU sample, s.
    t_s: Option<T>,
    /// The last IMU sample's specific force in `S` (the trapezoid's left end).
    f_prev_s: Vec3<T>,
    slots: [Slot<T>; HISTORY_SLOTS],
    /// Index of the next slot to write; `n_slots` filled.
    slot_head: usize,
    n_slots: usize,
    /// The slot being filled.
    open: Slot<T>,
    fixes: [Fix<T>; FIXES],
    fix_head: usize,
    n_fixes: usize,
    pending: [Option<Fix<T>>; PENDING],
    /// Time of validity of the last fix taken in (accepted, rejected or restarted), s.
    t_last_fix_s: Option<T>,
    reference: Option<Reference<T>>,
    rejections: u32,
    /// `(time, airspeed)` of the newest airspeed sample.
    airspeed: Option<(T, T)>,
    /// Delay check: high-passed innovation mean, `Σ r·j`, `Σ j·j`, `Σ |r|²`, weight.
    resid_mean: Vec3<T>,
    s_rj: T,
    s_jj: T,
    s_rr: T,
    s_w: T,
    /// Flags raised between [`Self::correct`] calls (by [`Self::push_gnss`]).
    carried: AidStatus,
    /// The last references: `(t_valid, f̄_S, ā_enu)`, for the yaw estimate.
    past: [(T, Vec3<T>, Vec3<T>); FIXES],
    past_head: usize,
    n_past: usize,
    /// The reference was stale at the last [`Self::correct`] (an outage is ending).
    was_stale: bool,
    /// Yaw estimate: `Σ (Δa × Δf)_z`, `Σ Δa·Δf` (horizontal, forgetting `yaw_tau_s`).
    yaw_cross: T,
    yaw_dot: T,
    /// The estimate without a prior has once had `yaw_min_info_m2_s4`: from then on its angle
    /// is used while the forgetting shrinks the sums in calm flight (the angle of decayed sums
    /// is the same angle).
    yaw_known: bool,
}

impl<T: Real> Aiding<T> {
    /// A stage with the given parameters (validated), empty.
    pub fn new(params: AidingParams<T>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            p: params,
            q_s_b: Quat::identity(),
            t_s: None,
            f_prev_s: Vec3::zeros(),
            slots: [Slot::default(); HISTORY_SLOTS],
            slot_head: 0,
            n_slots: 0,
            open: Slot::default(),
            fixes: [Fix::default(); FIXES],
            fix_head: 0,
            n_fixes: 0,
            pending: [None; PENDING],
            t_last_fix_s: None,
            reference: None,
            rejections: 0,
            airspeed: None,
            resid_mean: Vec3::zeros(),
            s_rj: T::zero(),
            s_jj: T::zero(),
            s_rr: T::zero(),
            s_w: T::zero(),
            carried: AidStatus::empty(),
            past: [(T::zero(), Vec3::zeros(), Vec3::zeros()); FIXES],
            past_head: 0,
            n_past: 0,
            was_stale: false,
            yaw_cross: T::zero(),
            yaw_dot: T::zero(),
            yaw_known: false,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AidingParams<T> {
        &self.p
    }

    /// Back to the state right after construction.
    pub fn reset(&mut self) {
        if let Ok(s) = Self::new(self.p) {
            *self = s;
        }
    }

    /// A GNSS velocity fix: valid at `t_valid_s` (the receiver's time of validity, on the IMU's
    /// clock: the arrival time minus the receiver's delay), ENU, m/s, with its 1σ per axis
    /// (the receiver's speed accuracy; a non-positive or non-finite σ is taken as 0.1 m/s).
    /// Call it when the fix arrives; it is matched at the first [`Self::correct`] whose time is
    /// at or after `t_valid_s`.
    pub fn push_gnss(&mut self, t_valid_s: T, vel_enu_m_s: &Vec3<T>, sigma_m_s: T) {
        let sigma = gnss_sigma_m_s(sigma_m_s);
        if !(t_valid_s.is_finite_val() && vel_enu_m_s.norm_squared().is_finite_val()) {
            self.carried |= AidStatus::GNSS_INVALID;
            return;
        }
        let fix = Fix {
            t_s: t_valid_s,
            vel_enu_m_s: *vel_enu_m_s,
            sigma_m_s: sigma,
        };
        if let Some(slot) = self.pending.iter_mut().find(|s| s.is_none()) {
            *slot = Some(fix);
            return;
        }
        // Full: the oldest waiting fix makes room (time order is kept by `take_pending`).
        if let Some(oldest) = self.pending.iter_mut().min_by(|a, b| {
            let ta = a.map_or(T::zero(), |f| f.t_s);
            let tb = b.map_or(T::zero(), |f| f.t_s);
            ta.partial_cmp(&tb).unwrap_or(core::cmp::Ordering::Equal)
        }) {
            *oldest = Some(fix);
        }
        self.carried |= AidStatus::GNSS_INVALID;
    }

    /// A true-airspeed sample at `t_s`, m/s (along body x). Non-finite or negative: ignored.
    pub fn push_airspeed(&mut self, t_s: T, airspeed_m_s: T) {
        if t_s.is_finite_val() && airspeed_m_s.is_finite_val() && airspeed_m_s >= T::zero() {
            self.airspeed = Some((t_s, airspeed_m_s));
        }
    }

    /// The delay error the online check estimates, s (positive: the fixes are older than the
    /// delay says), once it has seen any change of acceleration.
    pub fn delay_error_s(&self) -> Option<T> {
        (self.s_jj > T::zero()).then(|| self.s_rj / self.s_jj)
    }

    /// One IMU sample at `t_s`: gyro `gyr_rad_s` (bias-corrected where the filter estimates the
    /// bias) held over the `dt_s` before it, specific force `acc_m_s2`, both body frame; and
    /// the filter's attitude `q_nav_body` at `t_s` (after its gyro step, or its last estimate).
    /// Returns the specific force the filter should take and what was done. Never panics; a
    /// sample with a non-finite value or `dt_s` leaves the history as it was and returns
    /// `acc_m_s2` unchanged.
    pub fn correct(
        &mut self,
        t_s: T,
        gyr_rad_s: &Vec3<T>,
        acc_m_s2: &Vec3<T>,
        dt_s: T,
        q_nav_body: &Quat<T>,
    ) -> (Vec3<T>, AidStatus) {
        let mut st = core::mem::take(&mut self.carried);
        let finite = t_s.is_finite_val()
            && dt_s.is_finite_val()
            && dt_s > T::zero()
            && gyr_rad_s.norm_squared().is_finite_val()
            && acc_m_s2.norm_squared().is_finite_val()
            && q_nav_body.as_ref().norm_squared().is_finite_val();
        if !finite || self.t_s.is_some_and(|t| !(t_s > t)) {
            return (*acc_m_s2, st);
        }
        self.record(t_s, gyr_rad_s, acc_m_s2, dt_s);
        st |= self.take_pending(t_s, q_nav_body);

        if let Some(r) = &self.reference {
            if t_s - r.t_valid_s <= self.p.max_age_s {
                let f = self.q_s_b.inverse_transform_vector(&r.f_s)
                    - q_nav_body.inverse_transform_vector(&r.a_nav);
                if self.delay_suspect() {
                    st |= AidStatus::GNSS_DELAY_SUSPECT;
                }
                if core::mem::take(&mut self.was_stale) {
                    st |= AidStatus::GNSS_RESUMED;
                }
                return (f, st | AidStatus::GNSS_USED);
            }
            self.was_stale = true;
            st |= AidStatus::GNSS_STALE;
        }
        if let Some((ta, v)) = self.airspeed {
            if t_s - ta <= self.p.airspeed_max_age_s {
                let centripetal = gyr_rad_s.cross(&Vec3::new(v, T::zero(), T::zero()));
                return (acc_m_s2 - centripetal, st | AidStatus::AIRSPEED_USED);
            }
        }
        (*acc_m_s2, st)
    }

    /// Propagates `q_S_B` and adds the sample to the history (trapezoid over `(t − dt, t]`).
    fn record(&mut self, t_s: T, gyr_rad_s: &Vec3<T>, acc_m_s2: &Vec3<T>, dt_s: T) {
        let first = self.t_s.is_none();
        self.q_s_b = crate::real::normalize_quat(
            (self.q_s_b * quat_from_rotvec(&(gyr_rad_s * dt_s))).into_inner(),
        );
        let f_s = self.q_s_b * acc_m_s2;
        let t0 = match self.t_s {
            // A gap longer than the history: start over.
            Some(t) if t_s - t <= self.p.slot_s * T::lit_u32(HISTORY_SLOTS as u32) => t,
            _ => {
                self.n_slots = 0;
                self.open = Slot {
                    t0_s: t_s,
                    t1_s: t_s,
                    int_s: Vec3::zeros(),
                };
                self.t_s = Some(t_s);
                self.f_prev_s = f_s;
                if !first {
                    self.clear_gnss();
                }
                return;
            }
        };
        let half = T::lit(0.5);
        self.open.int_s += (self.f_prev_s + f_s) * (half * (t_s - t0));
        self.open.t1_s = t_s;
        self.f_prev_s = f_s;
        self.t_s = Some(t_s);
        // (A relative tolerance: sample times are rounded, and a slot meant to hold one sample
        // must not take two.)
        if self.open.t1_s - self.open.t0_s >= self.p.slot_s * T::lit(0.995) {
            self.slots[self.slot_head] = self.open;
            self.slot_head = (self.slot_head + 1) % HISTORY_SLOTS;
            self.n_slots = (self.n_slots + 1).min(HISTORY_SLOTS);
            self.open = Slot {
                t0_s: t_s,
                t1_s: t_s,
                int_s: Vec3::zeros(),
            };
        }
    }

    /// The earliest time the history covers, s.
    fn history_start_s(&self) -> T {
        if self.n_slots == 0 {
            return self.open.t0_s;
        }
        let oldest = (self.slot_head + HISTORY_SLOTS - self.n_slots) % HISTORY_SLOTS;
        self.slots[oldest].t0_s
    }

    /// `∫ f_S dτ` over `[a, b]` from the slots (uniform within a slot).
    fn integral(&self, a: T, b: T) -> Vec3<T> {
        let mut sum = Vec3::zeros();
        let mut add = |s: &Slot<T>| {
            let len = s.t1_s - s.t0_s;
            let lo = if s.t0_s > a { s.t0_s } else { a };
            let hi = if s.t1_s < b { s.t1_s } else { b };
            if hi > lo && len > T::zero() {
                sum += s.int_s * ((hi - lo) / len);
            }
        };
        for i in 0..self.n_slots {
            add(&self.slots[(self.slot_head + HISTORY_SLOTS - 1 - i) % HISTORY_SLOTS]);
        }
        add(&self.open);
        sum
    }

    /// Matches every waiting fix valid at or before `t_s`, oldest first.
    fn take_pending(&mut self, t_s: T, q_nav_body: &Quat<T>) -> AidStatus {
        let mut st = AidStatus::empty();
        loop {
            let mut best: Option<usize> = None;
            for (i, f) in self.pending.iter().enumerate() {
                if let Some(f) = f {
                    let older = match best.and_then(|b| self.pending[b]) {
                        Some(b) => f.t_s < b.t_s,
                        None => true,
                    };
                    if f.t_s <= t_s && older {
                        best = Some(i);
                    }
                }
            }
            let Some(i) = best else {
                return st;
            };
            if let Some(fix) = self.pending[i].take() {
                st |= self.match_fix(&fix, q_nav_body);
            }
        }
    }

    /// Forgets the GNSS fixes and the reference (a restart or a gap in the IMU history).
    fn clear_gnss(&mut self) {
        self.n_fixes = 0;
        self.n_past = 0;
        self.reference = None;
        self.rejections = 0;
    }

    fn store_fix(&mut self, fix: &Fix<T>) {
        self.fixes[self.fix_head] = *fix;
        self.fix_head = (self.fix_head + 1) % FIXES;
        self.n_fixes = (self.n_fixes + 1).min(FIXES);
    }

    /// The window partner of a fix at `t_k`: the newest stored fix at least `window_s` earlier
    /// that the history covers; while the history is shorter than the window (after a gap), the
    /// oldest it covers; `None` otherwise (start-up: wait for a full window).
    fn partner(&self, t_k: T) -> Option<Fix<T>> {
        let start = self.history_start_s();
        let mut oldest_covered = None;
        for i in 0..self.n_fixes {
            let f = self.fixes[(self.fix_head + FIXES - 1 - i) % FIXES];
            if f.t_s < start {
                break;
            }
            if t_k - f.t_s >= self.p.window_s * T::lit(0.995) {
                return Some(f);
            }
            oldest_covered = Some(f);
        }
        if t_k - start < self.p.window_s {
            return None;
        }
        oldest_covered.filter(|_| self.n_slots == HISTORY_SLOTS)
    }

    /// One fix at its time of validity (the IMU history has reached it).
    fn match_fix(&mut self, fix: &Fix<T>, q_nav_body: &Quat<T>) -> AidStatus {
        if self.t_last_fix_s.is_some_and(|t| !(fix.t_s > t)) {
            return AidStatus::GNSS_INVALID;
        }
        self.t_last_fix_s = Some(fix.t_s);
        if fix.t_s < self.history_start_s() {
            self.store_fix(fix);
            return AidStatus::GNSS_HISTORY_SHORT;
        }
        let Some(j) = self.partner(fix.t_s) else {
            self.store_fix(fix);
            return AidStatus::empty();
        };
        let w = fix.t_s - j.t_s;
        if !(w > T::zero()) {
            return AidStatus::GNSS_INVALID;
        }
        let a_enu = (fix.vel_enu_m_s - j.vel_enu_m_s) / w;
        let f_s = self.integral(j.t_s, fix.t_s) / w;
        let sigma_a = (fix.sigma_m_s * fix.sigma_m_s + j.sigma_m_s * j.sigma_m_s).sqrt() / w;
        // In the filter's navigation frame, with today's attitude.
        let f_nav = q_nav_body * self.q_s_b.inverse_transform_vector(&f_s);
        let rot = |yaw: T, v: &Vec3<T>| nav_from_enu(yaw) * v;
        let t_mid = (fix.t_s + j.t_s) * T::lit(0.5);
        let prev = self
            .reference
            .filter(|r| fix.t_s - r.t_valid_s <= self.p.max_age_s);
        if let (Some(yaw), Some(prev)) = (self.nav_from_enu_yaw_rad(), prev) {
            // The jump gate: the innovation changes little from one reference to the next.
            let d = f_nav - rot(yaw, &a_enu) - prev.resid;
            let gate = self.p.gate_sigma * (sigma_a * sigma_a + prev.sigma_a * prev.sigma_a).sqrt()
                + self.p.gate_floor_m_s2;
            if !(d.norm() <= gate) {
                self.rejections += 1;
                if self.rejections >= self.p.reset_after {
                    self.clear_gnss();
                    self.store_fix(fix);
                    return AidStatus::GNSS_REJECTED | AidStatus::GNSS_RESET;
                }
                return AidStatus::GNSS_REJECTED;
            }
        }
        let Some(yaw) = self.update_yaw(fix.t_s, &f_s, &a_enu, q_nav_body) else {
            // No heading yet (6D, no turn seen): the reference is not usable.
            self.store_fix(fix);
            return AidStatus::empty();
        };
        let a_nav = rot(yaw, &a_enu);
        let resid = f_nav - a_nav;
        self.update_delay_check(q_nav_body, yaw);
        self.rejections = 0;
        self.store_fix(fix);
        self.reference = Some(Reference {
            t_valid_s: fix.t_s,
            t_mid_s: t_mid,
            f_s,
            a_nav,
            sigma_a,
            resid,
        });
        AidStatus::GNSS_UPDATE
    }

    /// The yaw of the filter's navigation frame from ENU that the stage uses, rad
    /// (`nav_from_enu_yaw_rad` plus the estimate; `None` before a 6D estimate has had the
    /// information it needs).
    pub fn nav_from_enu_yaw_rad(&self) -> Option<T> {
        let prior = self.p.yaw_prior_m2_s4;
        let (c, d) = (self.yaw_cross, self.yaw_dot + prior);
        if prior == T::zero() && !self.yaw_known && !self.yaw_informed() {
            return None;
        }
        Some(self.p.nav_from_enu_yaw_rad + c.atan2(d))
    }

    /// `true` when the yaw sums (without the prior) hold `yaw_min_info_m2_s4`.
    fn yaw_informed(&self) -> bool {
        let (c, d) = (self.yaw_cross, self.yaw_dot);
        (c * c + d * d).sqrt() >= self.p.yaw_min_info_m2_s4
    }

    /// Adds the reference `(t, f̄_S, ā_enu)` to the yaw estimate and returns the yaw to use.
    ///
    /// Between two references `yaw_span_s` apart the gravity cancels:
    /// `Δf_nav = Ĉ·q_S_B⁻¹·(f̄_S,k − f̄_S,m) = R_err·Δā`, whose horizontal part is `Δā_h`
    /// turned by the filter's heading error (a tilt error only tilts `Δā`: second order). The
    /// yaw is the angle that best turns the `Δā_h` onto the `Δf_h`,
    /// `atan2(Σ (Δā × Δf)_z, Σ Δā·Δf + prior)` (the least-squares rotation in the plane, each
    /// pair weighted by its size, a prior pulling to the filter's own heading), with the
    /// forgetting `yaw_tau_s`. It removes the heading error's part of the inclination error
    /// (`ψ·|ā|/g`), the loop that otherwise ties the filter's tilt to its magnetometer heading
    /// (a tilt error turns the tilt-compensated field by `tan(dip)` times as much).
    fn update_yaw(
        &mut self,
        t: T,
        f_s: &Vec3<T>,
        a_enu: &Vec3<T>,
        q_nav_body: &Quat<T>,
    ) -> Option<T> {
        let rz = nav_from_enu(self.p.nav_from_enu_yaw_rad);
        let mut pair = None;
        for i in 0..self.n_past {
            let (tm, fm, am) = self.past[(self.past_head + FIXES - 1 - i) % FIXES];
            if t - tm >= self.p.yaw_span_s {
                pair = Some((fm, am));
                break;
            }
        }
        if let Some((fm, am)) = pair {
            let to_nav = |v: &Vec3<T>| q_nav_body * self.q_s_b.inverse_transform_vector(v);
            let df = to_nav(f_s) - to_nav(&fm);
            let da = rz * (a_enu - am);
            let gap = t - self.past[(self.past_head + FIXES - 1) % FIXES].0;
            let keep = T::one() - (gap / self.p.yaw_tau_s).min(T::one());
            self.yaw_cross = self.yaw_cross * keep + (da.x * df.y - da.y * df.x);
            self.yaw_dot = self.yaw_dot * keep + (da.x * df.x + da.y * df.y);
        }
        self.past[self.past_head] = (t, *f_s, *a_enu);
        self.past_head = (self.past_head + 1) % FIXES;
        self.n_past = (self.n_past + 1).min(FIXES);
        self.yaw_known |= self.yaw_informed();
        self.nav_from_enu_yaw_rad()
    }

    /// The delay check on the references `m` (one window before the newest `k`) and `mm` (one
    /// window before `m`): the innovation of `m` regressed on the IMU's `dā/dt` across it,
    /// `(f_nav,k − f_nav,mm)/(t_k − t_mm)`. The three windows do not overlap, so the noise of
    /// `r_m` and of the slope are independent (with overlapping windows the accelerometer's
    /// own noise would bias `δ̂` by about half the GNSS interval).
    fn update_delay_check(&mut self, q_nav_body: &Quat<T>, yaw: T) {
        let w = self.p.window_s;
        let at = |i: usize| self.past[(self.past_head + FIXES - 1 - i) % FIXES];
        if self.n_past == 0 {
            return;
        }
        let (tk, fk, _) = at(0);
        let find = |t_ref: T, from: usize| {
            (from..self.n_past).find(|&i| t_ref - at(i).0 >= w - T::lit(1e-6))
        };
        let Some(im) = find(tk, 1) else { return };
        let (tm, fm, am) = at(im);
        let Some(imm) = find(tm, im + 1) else { return };
        let (tmm, fmm, _) = at(imm);
        let to_nav = |v: &Vec3<T>| q_nav_body * self.q_s_b.inverse_transform_vector(v);
        let rz = nav_from_enu(yaw);
        let resid = to_nav(&fm) - rz * am;
        let jerk = (to_nav(&fk) - to_nav(&fmm)) / (tk - tmm);
        let gap = tk - at(1).0;
        let k = (gap / self.p.delay_check_tau_s).min(T::one());
        if self.s_w == T::zero() {
            self.resid_mean = resid;
        }
        let keep = T::one() - k;
        self.resid_mean += (resid - self.resid_mean) * k;
        let r = resid - self.resid_mean;
        self.s_rj = self.s_rj * keep + r.dot(&jerk);
        self.s_jj = self.s_jj * keep + jerk.norm_squared();
        self.s_rr = self.s_rr * keep + r.norm_squared() / T::lit(3.0);
        self.s_w = self.s_w * keep + T::one();
    }

    /// `|δ̂|` beyond the tolerance and three of its standard deviations.
    fn delay_suspect(&self) -> bool {
        let Some(d) = self.delay_error_s() else {
            return false;
        };
        // σ_δ² = σ_r²/Σ j²; σ_r² the mean variance of the innovations.
        let var_r = if self.s_w > T::zero() {
            self.s_rr / self.s_w
        } else {
            return false;
        };
        let sd = (var_r / self.s_jj).sqrt();
        // Enough excitation: a mean square jerk of at least (0.5 m/s³)² (a 0.2 rad/s turn at
        // 20 m/s has 0.8 m/s³); below it the slope is the sensors' noise.
        let excited = self.s_jj >= T::lit(0.25) * self.s_w;
        excited && d.abs() > self.p.delay_tolerance_s && d.abs() > T::lit(3.0) * sd
    }
}

impl<T: Real> Aiding<T> {
    /// `true` once any GNSS fix or airspeed sample was pushed: until then [`Self::update_robust`]
    /// is [`Robust`]'s own update.
    pub fn has_inputs(&self) -> bool {
        self.t_last_fix_s.is_some()
            || self.airspeed.is_some()
            || self.pending.iter().any(|p| p.is_some())
    }

    /// One IMU sample at `t_s` through the robust filter with this stage between its gyro and
    /// accelerometer steps: [`Robust::update_gyr`], then [`Self::correct`] with the filter's
    /// attitude after the gyro step and its bias-corrected rate, then [`Robust::update_acc`] with
    /// the corrected specific force and [`Robust::update_mag`] (when the filter uses the
    /// magnetometer). Before any aiding input it is exactly `robust.update(sample)` (the same
    /// bits), and the stage still records the IMU history.
    pub fn update_robust(
        &mut self,
        robust: &mut Robust<T>,
        t_s: T,
        sample: &ImuSample<T>,
    ) -> (Status, AidStatus) {
        let (st, aid, _) = self.update_robust_with_force(robust, t_s, sample);
        (st, aid)
    }

    /// [`Self::update_robust`], also returning the specific force the filter took (the
    /// corrected one once an aiding input has come, else the sample's own; `None` without an
    /// accelerometer sample or with an invalid `dt`): the offline smoother's input on a log
    /// with GNSS.
    pub fn update_robust_with_force(
        &mut self,
        robust: &mut Robust<T>,
        t_s: T,
        sample: &ImuSample<T>,
    ) -> (Status, AidStatus, Option<Vec3<T>>) {
        if !self.has_inputs() {
            let st = robust.update(sample);
            let mut aid = AidStatus::empty();
            if let (false, Some(a)) = (st.contains(Status::DT_INVALID), &sample.acc_m_s2) {
                let w = sample.gyr_rad_s - robust.bias_rad_s();
                // Only flags can come out (a non-finite fix pushed before any valid one).
                aid = self.correct(t_s, &w, a, sample.dt_s, &robust.attitude()).1;
            }
            return (st, aid, sample.acc_m_s2);
        }
        let mut st = robust.update_gyr(&sample.gyr_rad_s, sample.dt_s);
        if st.contains(Status::DT_INVALID) {
            return (st, AidStatus::empty(), None);
        }
        let mut aid = AidStatus::empty();
        let mut force = None;
        if let Some(a) = &sample.acc_m_s2 {
            let w = sample.gyr_rad_s - robust.bias_rad_s();
            let q = robust.attitude();
            let (f, s) = self.correct(t_s, &w, a, sample.dt_s, &q);
            aid = s;
            if s.contains(AidStatus::GNSS_RESUMED) {
                relevel(robust, &q, &f);
            }
            st |= robust.update_acc(&f, sample.dt_s);
            force = Some(f);
        }
        if let (true, Some(m)) = (robust.params().common.use_mag, &sample.mag) {
            st |= robust.update_mag(m, sample.dt_s);
        }
        (st, aid, force)
    }
}

/// Turns `q_nav_body` by the smallest rotation that makes `q·f_body` vertical, if that is more
/// than [`RELEVEL_RAD`], and sets it on the filter ([`OrientationFilter::set_attitude`]: the
/// heading and the bias are kept).
fn relevel<T: Real>(robust: &mut Robust<T>, q_nav_body: &Quat<T>, f_body: &Vec3<T>) {
    let f_nav = q_nav_body * f_body;
    let n = f_nav.norm();
    if !(n > T::lit(1.0)) {
        return;
    }
    let u = f_nav / n;
    let horiz = (u.x * u.x + u.y * u.y).sqrt();
    let angle = horiz.atan2(u.z);
    if !(angle > T::lit(RELEVEL_RAD)) || !(horiz > T::eps()) {
        return;
    }
    let corr = quat_from_rotvec(&(Vec3::new(u.y, -u.x, T::zero()) * (angle / horiz)));
    robust.set_attitude(&(corr * q_nav_body));
}

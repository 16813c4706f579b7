//! Many independent IMUs at once: `N` Mahony filters (one per IMU, same parameters) updated
//! together, stored as a structure of arrays so that the compiler vectorizes the update across
//! filters (SSE/AVX/NEON lanes; no `unsafe`, no nightly SIMD).
//!
//! [`MahonyBank::update`] computes exactly what `N` [`Mahony`] filters would, with every
//! operation in the same order, so the results are **bit for bit** those of the scalar filter
//! (the tests check attitudes, biases and statuses). The lane kernel has no branches: invalid
//! input in a lane (NaN, zero vector, rejected acceleration, bad `dt`) is handled with masks and
//! selects. The few situations that need code the vector kernel does not have run the scalar
//! filter for that lane afterwards, from the lane's unchanged state:
//!
//! - the lane is not initialized yet, or its heading is about to be snapped from the first field;
//! - a rotation of more than 0.01 rad in one sample (the exponential's `sin`/`cos` branch);
//! - a vector with a squared norm outside `[1e-20, 1e20]` (the scaled normalization);
//! - a propagation other than [`Propagation::Exp`] (then every lane runs the scalar filter);
//! - a gyro, accelerometer or magnetometer sample at or beyond full scale
//!   ([`CommonParams::limits`](super::CommonParams)), and every sample of the lane's recovery
//!   after a saturated gyro (`RECOVERING`): the scalar filter flags, extrapolates and recovers
//!   exactly as [`Mahony`] does, with the lane's recovery timer and last valid rate kept here.
//!
//! In steady state none of these happen and the whole bank is the vector kernel.
//!
//! A lane whose accelerometer (or magnetometer) sample is missing takes NaN there: the filter
//! behaves exactly as with a missing sample, and the status says `ACC_INVALID` (`MAG_INVALID`)
//! instead of nothing. Without any magnetometer, pass `mag: None` (6D for every lane).
//!
//! ```
//! use attitude::filter::{Status, MahonyParams, multi::{MahonyBank, BankSamples}};
//! let mut bank = MahonyBank::<f32, 8>::new(MahonyParams::default()).unwrap();
//! let s = BankSamples {
//!     dt_s: [0.01; 8],
//!     gyr_rad_s: [[0.0; 8]; 3],
//!     acc_m_s2: [[0.0; 8], [0.0; 8], [9.81; 8]],
//!     mag: None,
//! };
//! let mut st = [Status::empty(); 8];
//! bank.update(&s, &mut st); // initializes every lane (scalar path, once)
//! bank.update(&s, &mut st); // the vector kernel
//! assert!(st.iter().all(|s| s.contains(Status::GYR_USED | Status::ACC_USED)));
//! assert!(bank.attitude(3).unwrap().angle() < 1e-6);
//! ```

use super::common::{self, Propagation};
use super::mahony::{Mahony, MahonyParams, MahonyState};
use super::ComplementaryState;
use super::{ImuSample, OrientationFilter, Status};
use crate::{ParamError, Quat, Real, StateError, Vec3};
use nalgebra::Quaternion;

/// One sample for each of the `N` filters, structure of arrays (index `[axis][lane]`), body
/// frame, SI units as in [`ImuSample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BankSamples<T, const N: usize> {
    /// Time since the previous sample, s, per lane.
    pub dt_s: [T; N],
    /// Angular rate, rad/s: `gyr_rad_s[axis][lane]`.
    pub gyr_rad_s: [[T; N]; 3],
    /// Specific force, m/s²: `acc_m_s2[axis][lane]` (NaN in a lane without a sample).
    pub acc_m_s2: [[T; N]; 3],
    /// Magnetic field (any consistent unit) for every lane, or `None` (6D).
    pub mag: Option<[[T; N]; 3]>,
}

impl<T: Real, const N: usize> BankSamples<T, N> {
    /// Lane `i` as an [`ImuSample`] (`None` past the last lane).
    pub fn lane(&self, i: usize) -> Option<ImuSample<T>> {
        let v = |a: &[[T; N]; 3]| Some(Vec3::new(*a[0].get(i)?, *a[1].get(i)?, *a[2].get(i)?));
        Some(ImuSample {
            dt_s: *self.dt_s.get(i)?,
            gyr_rad_s: v(&self.gyr_rad_s)?,
            acc_m_s2: v(&self.acc_m_s2),
            mag: self.mag.as_ref().and_then(v),
        })
    }
}

/// `N` Mahony filters with the same parameters, one per IMU, stored as a structure of arrays.
/// See the [module docs](self). `N` is best a multiple of the SIMD width (8 or 16 for `f32`).
#[derive(Clone, Debug)]
pub struct MahonyBank<T: Real, const N: usize> {
    /// The parameters (and the scalar filter used for the rare lanes; its own state is unused).
    scalar: Mahony<T>,
    q: [[T; N]; 4], // w, x, y, z
    bias: [[T; N]; 3],
    time_since_init_s: [T; N],
    /// Seconds of recovery left after a saturated gyro sample (`RECOVERING` while > 0).
    recovery_s: [T; N],
    /// The last valid, unsaturated gyro rate (rad/s), extrapolated over a saturated sample.
    last_gyr: [[T; N]; 3],
    initialized: [bool; N],
    heading_initialized: [bool; N],
}

impl<T: Real, const N: usize> MahonyBank<T, N> {
    /// `N` filters with validated parameters, all uninitialized.
    pub fn new(params: MahonyParams<T>) -> Result<Self, ParamError> {
        let scalar = Mahony::new(params)?;
        let s = MahonyState::<T>::default();
        Ok(Self {
            scalar,
            q: [
                [s.core.q_nav_body.w; N],
                [s.core.q_nav_body.i; N],
                [s.core.q_nav_body.j; N],
                [s.core.q_nav_body.k; N],
            ],
            bias: [[T::zero(); N]; 3],
            time_since_init_s: [T::zero(); N],
            recovery_s: [T::zero(); N],
            last_gyr: [[T::zero(); N]; 3],
            initialized: [false; N],
            heading_initialized: [false; N],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MahonyParams<T> {
        self.scalar.params()
    }

    /// The state of filter `i` (`None` past the last lane).
    pub fn state(&self, i: usize) -> Option<MahonyState<T>> {
        let g = |a: &[T; N]| a.get(i).copied();
        Some(MahonyState {
            core: ComplementaryState {
                q_nav_body: Quat::new_unchecked(Quaternion::new(
                    g(&self.q[0])?,
                    g(&self.q[1])?,
                    g(&self.q[2])?,
                    g(&self.q[3])?,
                )),
                initialized: *self.initialized.get(i)?,
                heading_initialized: *self.heading_initialized.get(i)?,
                time_since_init_s: g(&self.time_since_init_s)?,
                recovery_s: g(&self.recovery_s)?,
                last_gyr_rad_s: Vec3::new(
                    g(&self.last_gyr[0])?,
                    g(&self.last_gyr[1])?,
                    g(&self.last_gyr[2])?,
                ),
            },
            gyr_bias_rad_s: Vec3::new(g(&self.bias[0])?, g(&self.bias[1])?, g(&self.bias[2])?),
        })
    }

    /// Restores filter `i`'s state under the restore policy, as [`Mahony::set_state`] does
    /// (`Err` and lane `i` unchanged for a refused state); ignored past the last lane.
    pub fn set_state(&mut self, i: usize, state: MahonyState<T>) -> Result<(), StateError> {
        let mut f = self.scalar.clone();
        f.set_state(state)?;
        self.put(i, &f.state());
        Ok(())
    }

    /// The attitude `q_nav_body` of filter `i` (`None` past the last lane).
    pub fn attitude(&self, i: usize) -> Option<Quat<T>> {
        self.state(i).map(|s| s.core.q_nav_body)
    }

    /// Every filter back to its state after construction.
    pub fn reset(&mut self) {
        let s = MahonyState::<T>::default();
        for i in 0..N {
            self.put(i, &s);
        }
    }

    fn put(&mut self, i: usize, s: &MahonyState<T>) {
        let (c, b) = (&s.core, &s.gyr_bias_rad_s);
        let q = c.q_nav_body;
        let [qw, qx, qy, qz] = &mut self.q;
        let [bx, by, bz] = &mut self.bias;
        let [gx, gy, gz] = &mut self.last_gyr;
        let w = &c.last_gyr_rad_s;
        let vals = [
            (qw, q.w),
            (qx, q.i),
            (qy, q.j),
            (qz, q.k),
            (bx, b.x),
            (by, b.y),
            (bz, b.z),
            (&mut self.time_since_init_s, c.time_since_init_s),
            (&mut self.recovery_s, c.recovery_s),
            (gx, w.x),
            (gy, w.y),
            (gz, w.z),
        ];
        for (a, v) in vals {
            if let Some(x) = a.get_mut(i) {
                *x = v;
            }
        }
        if let Some(x) = self.initialized.get_mut(i) {
            *x = c.initialized;
        }
        if let Some(x) = self.heading_initialized.get_mut(i) {
            *x = c.heading_initialized;
        }
    }

    /// Processes one sample per filter and writes each filter's [`Status`]; the same as
    /// [`Mahony::update`] on every lane, bit for bit. Never allocates or panics.
    pub fn update(&mut self, samples: &BankSamples<T, N>, status: &mut [Status; N]) {
        let k = Consts::new(self.scalar.params(), self.scalar.north_nav());
        self.step(&k, samples, status);
    }

    /// Processes a stretch of samples (`samples[j]` one sample per filter) and writes every
    /// filter's attitude `q_nav_body` and [`Status`] after each of them to `out_q[j]` and
    /// `out_status[j]`; the same as [`Self::update`] per sample, bit for bit (the kernel
    /// constants are derived from the parameters once per call instead of once per sample).
    /// Processes `n = min` of the three lengths and returns `n`; never allocates or panics.
    ///
    /// ```
    /// use attitude::filter::{Status, MahonyParams, multi::{MahonyBank, BankSamples}};
    /// use attitude::Quat;
    /// let mut bank = MahonyBank::<f32, 4>::new(MahonyParams::default()).unwrap();
    /// let s = BankSamples {
    ///     dt_s: [0.01; 4],
    ///     gyr_rad_s: [[0.0; 4]; 3],
    ///     acc_m_s2: [[0.0; 4], [0.0; 4], [9.81; 4]],
    ///     mag: None,
    /// };
    /// let (mut q, mut st) = ([[Quat::identity(); 4]; 3], [[Status::empty(); 4]; 3]);
    /// assert_eq!(bank.update_batch(&[s; 3], &mut q, &mut st), 3);
    /// assert!(st[0][1].contains(Status::INITIALIZED) && st[2][1].contains(Status::ACC_USED));
    /// ```
    pub fn update_batch(
        &mut self,
        samples: &[BankSamples<T, N>],
        out_q: &mut [[Quat<T>; N]],
        out_status: &mut [[Status; N]],
    ) -> usize {
        let k = Consts::new(self.scalar.params(), self.scalar.north_nav());
        let mut n = 0;
        for ((s, q), st) in samples
            .iter()
            .zip(out_q.iter_mut())
            .zip(out_status.iter_mut())
        {
            self.step(&k, s, st);
            for (i, qi) in q.iter_mut().enumerate() {
                if let Some(a) = self.attitude(i) {
                    *qi = a;
                }
            }
            n += 1;
        }
        n
    }

    /// One sample per filter with the kernel constants `k` of the current parameters.
    #[inline(always)]
    fn step(&mut self, k: &Consts<T>, samples: &BankSamples<T, N>, status: &mut [Status; N]) {
        let p = *self.scalar.params();
        let mut scalar = [p.common.propagation != Propagation::Exp; N];
        if p.common.propagation == Propagation::Exp {
            match (&samples.mag, p.common.use_mag) {
                (Some(m), true) => self.kernel::<true>(k, samples, m, status, &mut scalar),
                _ => {
                    let m = &samples.acc_m_s2; // unused by the 6D kernel
                    self.kernel::<false>(k, samples, m, status, &mut scalar)
                }
            }
        }
        // The rare lanes: the scalar filter from the lane's unchanged state.
        for (i, (&need, st)) in scalar.iter().zip(status.iter_mut()).enumerate() {
            if need {
                if let (Some(state), Some(s)) = (self.state(i), samples.lane(i)) {
                    let mut f = self.scalar.clone();
                    f.set_state_unchecked(state);
                    *st = f.update(&s);
                    self.put(i, &f.state());
                }
            }
        }
    }

    /// The vector kernel over all lanes (see [`lane`]).
    #[inline(always)]
    fn kernel<const MAG: bool>(
        &mut self,
        k: &Consts<T>,
        s: &BankSamples<T, N>,
        mag: &[[T; N]; 3],
        status: &mut [Status; N],
        scalar: &mut [bool; N],
    ) {
        // One lane per iteration, written so that the loop vectorizer runs several lanes per
        // instruction (`lane` is branch-free; `i < N`, the arrays' length, so no bounds checks).
        let mut keep = [false; N];
        for i in 0..N {
            let q = [self.q[0][i], self.q[1][i], self.q[2][i], self.q[3][i]];
            let b = [self.bias[0][i], self.bias[1][i], self.bias[2][i]];
            let tsi = self.time_since_init_s[i];
            let g = [s.gyr_rad_s[0][i], s.gyr_rad_s[1][i], s.gyr_rad_s[2][i]];
            let r = lane::<T, MAG>(
                k,
                q,
                b,
                tsi,
                self.recovery_s[i],
                self.initialized[i],
                self.heading_initialized[i],
                s.dt_s[i],
                g,
                [s.acc_m_s2[0][i], s.acc_m_s2[1][i], s.acc_m_s2[2][i]],
                [mag[0][i], mag[1][i], mag[2][i]],
            );
            let c = r.commit;
            self.q[0][i] = sel(c, r.q[0], q[0]);
            self.q[1][i] = sel(c, r.q[1], q[1]);
            self.q[2][i] = sel(c, r.q[2], q[2]);
            self.q[3][i] = sel(c, r.q[3], q[3]);
            self.bias[0][i] = sel(c, r.bias[0], b[0]);
            self.bias[1][i] = sel(c, r.bias[1], b[1]);
            self.bias[2][i] = sel(c, r.bias[2], b[2]);
            self.time_since_init_s[i] = sel(c, r.time_since_init_s, tsi);
            keep[i] = r.gyr_kept;
            status[i] = Status(r.status);
            scalar[i] = r.scalar;
        }
        // The scalar filter keeps every valid, unsaturated rate (even with the attitude held);
        // the scalar lanes get theirs from it. (A loop of its own: in the kernel loop these
        // stores stopped the vectorizer.)
        for (ax, last) in self.last_gyr.iter_mut().enumerate() {
            for ((l, &g), &k) in last.iter_mut().zip(&s.gyr_rad_s[ax]).zip(&keep) {
                *l = sel(k, g, *l);
            }
        }
    }
}

/// Parameters as the kernel uses them.
struct Consts<T> {
    /// `SensorLimits` thresholds (`SATURATION_FRACTION × full scale`; infinite when off).
    gyr_lim: T,
    acc_lim: T,
    mag_lim: T,
    gravity: T,
    gate: bool,
    gate_m_s2: T,
    kp: T,
    init_kp: T,
    ki: T,
    init_period_s: T,
    bias_limit: T,
    mag_weight: T,
    north_x: T,
    north_y: T,
}

impl<T: Real> Consts<T> {
    fn new(p: &MahonyParams<T>, north: &Vec3<T>) -> Self {
        let lim = |fs: Option<T>| {
            fs.map_or(T::lit(f64::INFINITY), |fs| {
                fs * T::lit(super::limits::SATURATION_FRACTION)
            })
        };
        let l = &p.common.limits;
        Self {
            gyr_lim: lim(l.gyr_full_scale_rad_s),
            acc_lim: lim(l.acc_full_scale_m_s2),
            mag_lim: lim(l.mag_full_scale),
            gravity: p.common.gravity_m_s2,
            gate: p.common.acc_rejection_m_s2.is_some(),
            gate_m_s2: p.common.acc_rejection_m_s2.unwrap_or(T::zero()),
            kp: p.kp,
            init_kp: p.init_kp,
            ki: p.ki,
            init_period_s: p.common.init_period_s,
            bias_limit: p.bias_limit_rad_s,
            mag_weight: p.mag_weight,
            north_x: north.x,
            north_y: north.y,
        }
    }
}

/// The result of the kernel for one lane.
struct Lane<T> {
    q: [T; 4],
    bias: [T; 3],
    time_since_init_s: T,
    /// The gyro sample becomes the lane's last valid rate (kernel lanes only).
    gyr_kept: bool,
    status: u16,
    /// The new state is valid (otherwise the lane keeps its state).
    commit: bool,
    /// The lane needs the scalar filter (see the module docs).
    scalar: bool,
}

/// `a` where `m`, else `b`: a select, not a branch, once inlined into the lane loop.
#[inline(always)]
fn sel<X>(m: bool, a: X, b: X) -> X {
    if m {
        a
    } else {
        b
    }
}

/// `flag` where `m`, else no flag.
#[inline(always)]
fn bit(m: bool, flag: Status) -> u16 {
    sel(m, flag.0, 0)
}

#[inline(always)]
fn finite3<T: Real>(v: &[T; 3]) -> bool {
    v[0].is_finite_val() & v[1].is_finite_val() & v[2].is_finite_val()
}

/// Unit vector and squared norm in the order of [`common::unit_and_norm`]'s fast path, and
/// whether that path applies.
#[inline(always)]
fn unit3<T: Real>(v: &[T; 3]) -> ([T; 3], T, bool) {
    let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let safe = (n2 >= T::lit(1e-20)) & (n2 <= T::lit(1e20));
    let r = T::one() / n2.sqrt();
    ([v[0] * r, v[1] * r, v[2] * r], n2, safe)
}

/// [`common::exp_coefficients`]' series branch `(c, k, θ², in the series range)`.
#[inline(always)]
fn exp_series<T: Real>(th: &[T; 3]) -> (T, T, T, bool) {
    let t2 = th[0] * th[0] + th[1] * th[1] + th[2] * th[2];
    let t4 = t2 * t2;
    let c = (T::one() - t2 * T::lit(1.0 / 8.0)) + t4 * T::lit(1.0 / 384.0);
    let k = (T::lit(0.5) - t2 * T::lit(1.0 / 48.0)) + t4 * T::lit(1.0 / 3840.0);
    (c, k, t2, t2 < T::lit(1e-4))
}

/// [`common::mul_exp_raw`].
#[inline(always)]
fn mul_exp<T: Real>(q: &[T; 4], d: &[T; 3], c: T, k: T) -> [T; 4] {
    let [w, x, y, z] = *q;
    let [dx, dy, dz] = *d;
    let rw = -(x * dx + y * dy + z * dz);
    let rx = w * dx + (y * dz - z * dy);
    let ry = w * dy + (z * dx - x * dz);
    let rz = w * dz + (x * dy - y * dx);
    [
        c * w + k * rw,
        c * x + k * rx,
        c * y + k * ry,
        c * z + k * rz,
    ]
}

/// [`common::try_unit_quat`]'s fast path (its range always holds for a product of unit
/// quaternions).
#[inline(always)]
fn normalized<T: Real>(q: &[T; 4]) -> [T; 4] {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let r = T::one() / n2.sqrt();
    [q[0] * r, q[1] * r, q[2] * r, q[3] * r]
}

/// nalgebra's `a.cross(&b)`.
#[inline(always)]
fn cross<T: Real>(a: &[T; 3], b: &[T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// One lane of [`Mahony::update`] with `Propagation::Exp`, branch-free, operation for operation
/// as the scalar code (so the results are bit-identical); `scalar` flags what it cannot do.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lane<T: Real, const MAG: bool>(
    k: &Consts<T>,
    q: [T; 4],
    b: [T; 3],
    tsi: T,
    recovery_s: T,
    init: bool,
    head: bool,
    dt: T,
    g: [T; 3],
    a: [T; 3],
    m: [T; 3],
) -> Lane<T> {
    let zero = T::zero();
    let two = T::lit(2.0);
    // common::dt_is_valid, lane by lane.
    let dt_ok = (dt >= T::lit(common::MIN_DT_S)) & (dt <= T::lit(common::DT_MAX_S));
    let gyr_ok = finite3(&g);

    // Accelerometer (common::check_acc).
    let (au, an2, a_safe) = unit3(&a);
    let an = an2.sqrt();
    let a_fin = finite3(&a);
    let a_tiny = a_fin & !a_safe & (an2 < T::lit(1e-20));
    let a_zero = a_tiny | (a_safe & (an < T::lit(common::ACC_ZERO_M_S2)));
    let a_rej = a_safe & !a_zero & k.gate & ((an - k.gravity).abs() > k.gate_m_s2);
    let acc_ok = a_safe & !a_zero & !a_rej;
    let mut scalar = a_fin & !a_safe & !a_tiny; // huge: the scaled path
                                                // Sensor limits and the recovery after a saturated gyro: the scalar filter's job.
                                                // (|x| ≥ lim as two compares: `abs` may be a libm call that stops the vectorizer.)
    let beyond = |v: &[T; 3], lim: T| {
        let out = |x: T| (x >= lim) | (x <= -lim);
        out(v[0]) | out(v[1]) | out(v[2])
    };
    scalar |= (gyr_ok & beyond(&g, k.gyr_lim)) | (a_fin & beyond(&a, k.acc_lim));
    scalar |= recovery_s > zero;
    let mut st = bit(!gyr_ok, Status::GYR_INVALID)
        | bit(!a_fin, Status::ACC_INVALID)
        | bit(a_zero, Status::ACC_ZERO)
        | bit(a_rej, Status::ACC_REJECTED);

    // Magnetometer (common::check_mag).
    let (mu, _, m_safe) = unit3(&m);
    let mag_ok = MAG & m_safe;
    if MAG {
        let m_fin = finite3(&m);
        let m_zero = m_fin & !m_safe & (m[0] == zero) & (m[1] == zero) & (m[2] == zero);
        scalar |= m_fin & !m_safe & !m_zero; // tiny or huge but not zero: the scaled path
        scalar |= m_fin & beyond(&m, k.mag_lim);
        st |= bit(!m_fin, Status::MAG_INVALID) | bit(m_zero, Status::MAG_ZERO);
        scalar |= init & !head & m_safe; // heading snap
    }
    scalar |= !init; // initialization

    // Gyro prediction (left unnormalized, as in Mahony::update).
    let w = [g[0] - b[0], g[1] - b[1], g[2] - b[2]];
    let th = [w[0] * dt, w[1] * dt, w[2] * dt];
    let (c1, k1, t2, small) = exp_series(&th);
    let t2_fin = t2.is_finite_val();
    scalar |= gyr_ok & !small & t2_fin; // sin/cos branch
    let pred_bad = gyr_ok & !t2_fin;
    st |= bit(pred_bad, Status::GYR_INVALID);
    let qp = mul_exp(&q, &th, c1, k1);

    // Vector error at the prediction (Mahony::error).
    let [pw, px, py, pz] = qp;
    let v = [
        two * (px * pz - pw * py),
        two * (py * pz + pw * px),
        pw * pw - px * px - py * py + pz * pz,
    ];
    let acc_e = init & acc_ok;
    let ca = cross(&au, &v);
    let mut e = [
        sel(acc_e, zero + ca[0], zero),
        sel(acc_e, zero + ca[1], zero),
        sel(acc_e, zero + ca[2], zero),
    ];
    let mut mag_used = false;
    let mut post = bit(acc_e, Status::ACC_USED); // flags only a propagated sample carries
    if MAG {
        // h = q ⊗ m̂ ⊗ q* as nalgebra computes it: t = 2(v × m), h = (t·w + v × t) + m.
        let qv = [px, py, pz];
        let t0 = cross(&qv, &mu);
        let t = [t0[0] * two, t0[1] * two, t0[2] * two];
        let ct = cross(&qv, &t);
        let h = [t[0] * pw + ct[0] + mu[0], t[1] * pw + ct[1] + mu[1]];
        let hn2 = h[0] * h[0] + h[1] * h[1];
        let hn = hn2.sqrt();
        let mag_e = init & head & mag_ok;
        let hn_ok = hn >= T::lit(common::MAG_MIN_HORIZONTAL); // (never NaN where `mag_e`)
        let inv = T::one() / hn;
        let (hx, hy) = (h[0] * inv, h[1] * inv);
        let sin_a = hx * k.north_y - hy * k.north_x;
        mag_used = mag_e & hn_ok;
        let f = sin_a * hn2 * k.mag_weight; // |m_h|²-weighted, as the scalar filter
        e = [
            sel(mag_used, e[0] + v[0] * f, e[0]),
            sel(mag_used, e[1] + v[1] * f, e[1]),
            sel(mag_used, e[2] + v[2] * f, e[2]),
        ];
        post |= bit(mag_used, Status::MAG_USED) | bit(mag_e & !hn_ok, Status::MAG_ZERO);
    }

    // Bias and correction.
    let fast = tsi < k.init_period_s;
    let kp = sel(fast, k.init_kp, k.kp);
    let used = acc_e | mag_used;
    let kidt = k.ki * dt;
    let lim = k.bias_limit;
    let clamp = |x: T| sel(x > lim, lim, sel(x < -lim, -lim, x));
    let upd_b = used & !fast;
    let nb = [
        sel(upd_b, clamp(b[0] - e[0] * kidt), b[0]),
        sel(upd_b, clamp(b[1] - e[1] * kidt), b[1]),
        sel(upd_b, clamp(b[2] - e[2] * kidt), b[2]),
    ];
    let corr = [e[0] * kp, e[1] * kp, e[2] * kp];
    let corr_nz = (corr[0] != zero) | (corr[1] != zero) | (corr[2] != zero);
    let wc = [w[0] + corr[0], w[1] + corr[1], w[2] + corr[2]];
    let thc = [wc[0] * dt, wc[1] * dt, wc[2] * dt];
    let (c2, k2, t2c, small_c) = exp_series(&thc);
    let do_c = used & corr_nz;
    let t2c_fin = t2c.is_finite_val();
    scalar |= do_c & !small_c & t2c_fin;
    let qc = normalized(&mul_exp(&q, &thc, c2, k2));
    let qpn = normalized(&qp);
    let use_c = do_c & t2c_fin;
    let qn = [
        sel(use_c, qc[0], qpn[0]),
        sel(use_c, qc[1], qpn[1]),
        sel(use_c, qc[2], qpn[2]),
        sel(use_c, qc[3], qpn[3]),
    ];
    let t = tsi + dt;
    let tsi_n = sel(init & t.is_finite_val() & (t < T::lit(1e9)), t, tsi);

    let ok = dt_ok & gyr_ok & !pred_bad;
    st |= sel(ok, post | Status::GYR_USED.0, 0);
    let scalar = dt_ok & scalar;
    Lane {
        q: qn,
        bias: nb,
        time_since_init_s: tsi_n,
        gyr_kept: dt_ok & gyr_ok & !scalar,
        status: sel(dt_ok, st, Status::DT_INVALID.0),
        commit: ok & !scalar,
        scalar,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_past_the_end_are_none() {
        let b = MahonyBank::<f64, 4>::new(MahonyParams::default()).unwrap();
        assert!(b.state(4).is_none() && b.attitude(3).is_some());
    }
}

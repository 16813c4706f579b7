//! The conformance suite: every filter — `Mahony`, `Madgwick`, `Robust` and the lanes of
//! `MahonyBank` — in f32 and f64, in several configurations each, goes through the same generic
//! checks (the `conformance!` macro instantiates them per filter and precision), on arbitrary
//! floats (proptest: NaN, ±inf, huge, tiny, zero and ordinary values in every sensor and in `dt`)
//! and on the seeded fault-laden input of `support/imu.rs`:
//!
//! 1. **invariants**: after every sample the attitude (every lane's) is a finite unit quaternion
//!    and the filter's own invariants hold (bias finite and inside its box, state finite);
//! 2. **invalid dt**: a sample whose `dt` is NaN, ±0, negative, ±inf or 1e9 s returns exactly
//!    `DT_INVALID` and leaves the state bit for bit unchanged, at every point of a stream;
//! 3. **no allocation** in `update`, `update_batch`, `reset`, `set_attitude`, state save/restore
//!    (a counting global allocator, `support/alloc_count.rs`);
//! 4. **batch = per sample**, bit for bit (attitudes, statuses, final state), with the batch cut
//!    into uneven chunks. `MahonyBank::update_batch` really overrides the per-sample path (the
//!    bank adapter below goes through it), so this check can fail: see
//!    `bank_batch_is_its_own_path`;
//! 5. **split and restore**: the state saved at any sample and restored into a freshly built
//!    filter continues exactly as the unsplit run, bit for bit;
//! 6. **reset** returns to the state right after construction, and the run after a reset equals
//!    a fresh filter's;
//! 7. **garbage `set_attitude`** (NaN, inf, zero, huge quaternions) never breaks the invariants.
//!
//! The offline smoother (`robust::offline::estimate_offline`) allocates by design and has no
//! state to split; what applies to it is checked in `offline_smoother_conforms`: one finite unit
//! attitude and a finite bias per input sample, and `DT_INVALID` exactly where the online filter
//! says so.

use attitude::filter::multi::{BankSamples, MahonyBank};
use attitude::filter::robust::{Robust, RobustParams, RobustState};
use attitude::filter::{
    ImuSample, Madgwick, MadgwickParams, MadgwickState, Mahony, MahonyParams, MahonyState,
    OrientationFilter, Propagation, Status,
};
use attitude::{nalgebra, Quat, Real, Vec3};
use proptest::prelude::*;
use std::fmt::Debug;
use std::hint::black_box;

#[path = "support/imu.rs"]
mod imu;

#[path = "support/alloc_count.rs"]
mod alloc_count;
use alloc_count::allocations;

// ---------------------------------------------------------------------------------------------
// The subjects: what the suite needs from a filter beyond `OrientationFilter`.

trait Subject<T: Real>: OrientationFilter<T> + Clone {
    /// The filter's full state, as its own API saves it.
    type Saved: Copy + Debug;
    /// The filter keeps its attitude on a sample with an invalid gyro (no other sensor
    /// corrects it on that sample).
    const HOLDS_ON_GYR_INVALID: bool;
    fn save(&self) -> Self::Saved;
    fn restore(&mut self, s: &Self::Saved);
    /// Every attitude the subject holds (one per lane).
    fn lanes(&self) -> Vec<Quat<T>> {
        vec![self.attitude()]
    }
    /// The filter's own invariants beyond a finite unit attitude.
    fn invariants(&self) -> Result<(), String>;
}

fn bias_in_box<T: Real>(s: &MahonyState<T>, limit: T) -> Result<(), String> {
    let ok = s
        .gyr_bias_rad_s
        .iter()
        .all(|b| b.is_finite_val() && b.abs() <= limit)
        && s.time_since_init_s.is_finite_val();
    ok.then_some(())
        .ok_or_else(|| format!("bias or time outside its range: {s:?}"))
}

impl<T: Real> Subject<T> for Mahony<T> {
    type Saved = MahonyState<T>;
    const HOLDS_ON_GYR_INVALID: bool = true;
    fn save(&self) -> Self::Saved {
        self.state()
    }
    fn restore(&mut self, s: &Self::Saved) {
        self.set_state(*s)
    }
    fn invariants(&self) -> Result<(), String> {
        bias_in_box(&self.state(), self.params().bias_limit_rad_s)
    }
}

impl<T: Real> Subject<T> for Madgwick<T> {
    type Saved = MadgwickState<T>;
    const HOLDS_ON_GYR_INVALID: bool = true;
    fn save(&self) -> Self::Saved {
        self.state()
    }
    fn restore(&mut self, s: &Self::Saved) {
        self.set_state(*s)
    }
    fn invariants(&self) -> Result<(), String> {
        let s = self.state();
        s.time_since_init_s
            .is_finite_val()
            .then_some(())
            .ok_or_else(|| format!("non-finite time: {s:?}"))
    }
}

impl<T: Real> Subject<T> for Robust<T> {
    type Saved = RobustState<T>;
    // The accelerometer and magnetometer still correct on a sample with an invalid gyro.
    const HOLDS_ON_GYR_INVALID: bool = false;
    fn save(&self) -> Self::Saved {
        self.state()
    }
    fn restore(&mut self, s: &Self::Saved) {
        self.set_state(s)
    }
    fn invariants(&self) -> Result<(), String> {
        let s = self.state();
        s.is_finite()
            .then_some(())
            .ok_or_else(|| format!("non-finite state: {s:?}"))
    }
}

/// `MahonyBank` as a filter: every sample goes to all `N` lanes, each lane seeing it in its own
/// body frame — lane `i` turns the three sensors by a proper rotation (a cyclic permutation of
/// the axes by `i mod 3`, then for lanes 3–5 a half turn about x) — and lane 6 without the
/// accelerometer, lane 7 without the magnetometer (NaN, as the bank takes a missing sample), so
/// that lanes initialize and take the scalar fallback at different samples. The status and
/// attitude are lane 0's; the invariants are checked on every lane. `update_batch` goes through
/// `MahonyBank::update_batch`, a path of its own.
#[derive(Clone, Debug)]
struct BankLanes<T: Real, const N: usize>(MahonyBank<T, N>);

const LANES: usize = 8;
type Bank<T> = BankLanes<T, LANES>;

fn lane_vec<T: Real>(i: usize, v: &Vec3<T>) -> Vec3<T> {
    let r = i % 3;
    let p = Vec3::new(v[r % 3], v[(r + 1) % 3], v[(r + 2) % 3]);
    if (3..6).contains(&i) {
        Vec3::new(p.x, -p.y, -p.z)
    } else {
        p
    }
}

fn to_bank<T: Real, const N: usize>(s: &ImuSample<T>) -> BankSamples<T, N> {
    let nan = T::lit(f64::NAN);
    let mut b = BankSamples {
        dt_s: [s.dt_s; N],
        gyr_rad_s: [[T::zero(); N]; 3],
        acc_m_s2: [[nan; N]; 3],
        mag: s.mag.map(|_| [[nan; N]; 3]),
    };
    for i in 0..N {
        let g = lane_vec(i, &s.gyr_rad_s);
        let a = s.acc_m_s2.filter(|_| i != 6).map(|a| lane_vec(i, &a));
        let m = s.mag.filter(|_| i != 7).map(|m| lane_vec(i, &m));
        for ax in 0..3 {
            b.gyr_rad_s[ax][i] = g[ax];
            if let Some(a) = a {
                b.acc_m_s2[ax][i] = a[ax];
            }
            if let (Some(bm), Some(m)) = (b.mag.as_mut(), m) {
                bm[ax][i] = m[ax];
            }
        }
    }
    b
}

impl<T: Real, const N: usize> OrientationFilter<T> for BankLanes<T, N> {
    fn update(&mut self, sample: &ImuSample<T>) -> Status {
        let mut st = [Status::empty(); N];
        self.0.update(&to_bank(sample), &mut st);
        st[0]
    }
    fn attitude(&self) -> Quat<T> {
        self.0.attitude(0).unwrap()
    }
    fn set_attitude(&mut self, q_nav_body: &Quat<T>) {
        // The bank has no `set_attitude`: the scalar filter's, lane by lane.
        let mut f = Mahony::new(*self.0.params()).unwrap();
        for i in 0..N {
            f.set_state(self.0.state(i).unwrap());
            f.set_attitude(q_nav_body);
            self.0.set_state(i, f.state());
        }
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn update_batch(
        &mut self,
        samples: &[ImuSample<T>],
        out_q: &mut [Quat<T>],
        out_status: &mut [Status],
    ) -> usize {
        const CHUNK: usize = 16;
        let n = samples.len().min(out_q.len()).min(out_status.len());
        if n == 0 {
            return 0;
        }
        let mut b = [to_bank::<T, N>(&samples[0]); CHUNK];
        let mut q = [[Quat::identity(); N]; CHUNK];
        let mut st = [[Status::empty(); N]; CHUNK];
        for ((s, oq), ost) in samples[..n]
            .chunks(CHUNK)
            .zip(out_q.chunks_mut(CHUNK))
            .zip(out_status.chunks_mut(CHUNK))
        {
            for (bj, sj) in b.iter_mut().zip(s) {
                *bj = to_bank(sj);
            }
            let m = s.len();
            assert_eq!(self.0.update_batch(&b[..m], &mut q[..m], &mut st[..m]), m);
            for j in 0..m {
                oq[j] = q[j][0];
                ost[j] = st[j][0];
            }
        }
        n
    }
}

impl<T: Real, const N: usize> Subject<T> for BankLanes<T, N> {
    type Saved = [MahonyState<T>; N];
    const HOLDS_ON_GYR_INVALID: bool = true;
    fn save(&self) -> Self::Saved {
        core::array::from_fn(|i| self.0.state(i).unwrap())
    }
    fn restore(&mut self, s: &Self::Saved) {
        for (i, s) in s.iter().enumerate() {
            self.0.set_state(i, *s);
        }
    }
    fn lanes(&self) -> Vec<Quat<T>> {
        (0..N).map(|i| self.0.attitude(i).unwrap()).collect()
    }
    fn invariants(&self) -> Result<(), String> {
        let lim = self.0.params().bias_limit_rad_s;
        self.save().iter().try_for_each(|s| bias_in_box(s, lim))
    }
}

// ---------------------------------------------------------------------------------------------
// The configurations each filter runs in (`c` from proptest or a loop).

const PROPAGATIONS: [Propagation; 4] = [
    Propagation::Exp,
    Propagation::Rk1,
    Propagation::Rk2,
    Propagation::Rk4,
];

fn mahony<T: Real>(c: u8) -> Mahony<T> {
    let base = MahonyParams {
        propagation: PROPAGATIONS[c as usize % 4],
        ..Default::default()
    };
    let p = match c / 4 % 3 {
        // a large integral gain, to exercise the anti-windup box
        0 => MahonyParams {
            ki: T::lit(5.0),
            init_period_s: T::lit(0.05),
            ..base
        },
        // 6D, no rejection gate
        1 => MahonyParams {
            use_mag: false,
            acc_rejection_m_s2: None,
            init_period_s: T::lit(0.05),
            ..base
        },
        _ => base,
    };
    Mahony::new(p).unwrap()
}

fn madgwick<T: Real>(c: u8) -> Madgwick<T> {
    let base = MadgwickParams {
        propagation: PROPAGATIONS[c as usize % 4],
        init_period_s: T::lit(0.05),
        ..Default::default()
    };
    let p = match c / 4 % 2 {
        0 => base,
        _ => MadgwickParams {
            use_mag: false,
            acc_rejection_m_s2: None,
            ..base
        },
    };
    Madgwick::new(p).unwrap()
}

fn robust<T: Real>(c: u8) -> Robust<T> {
    let d = RobustParams::<T>::default();
    let p = match c % 3 {
        0 => d,
        // every optional estimator on, with a magnetometer latency
        1 => RobustParams {
            mag_bias_estimation: true,
            mag_delay_s: T::lit(0.02),
            ..d
        },
        // every optional estimator off
        _ => RobustParams {
            motion_bias_estimation: false,
            rest_bias_estimation: false,
            mag_dist_rejection: false,
            ..d
        },
    };
    Robust::new(p).unwrap()
}

fn bank<T: Real>(c: u8) -> Bank<T> {
    // Exp runs the vector kernel; any other propagation every lane's scalar filter.
    let p = MahonyParams {
        propagation: [Propagation::Exp, Propagation::Rk4][c as usize % 2],
        use_mag: c / 2 % 2 == 0,
        ki: T::lit(0.5),
        init_period_s: T::lit(0.05),
        ..Default::default()
    };
    BankLanes(MahonyBank::new(p).unwrap())
}

// ---------------------------------------------------------------------------------------------
// The checks, generic over the filter.

/// The `dt` values every filter must reject.
fn invalid_dts<T: Real>() -> [T; 7] {
    [
        f64::NAN,
        0.0,
        -0.0,
        -0.01,
        f64::NEG_INFINITY,
        f64::INFINITY,
        1e9,
    ]
    .map(T::lit)
}

fn bits<T: Real>(q: &Quat<T>) -> [u64; 4] {
    [q.w, q.i, q.j, q.k].map(|c| c.to_f64().to_bits())
}

/// The saved state as text: Rust prints floats so that they parse back to the same bits (and
/// `-0` as `-0.0`), so equal text is a bit-exact state (the invariants exclude NaN).
fn snapshot<T: Real, F: Subject<T>>(f: &F) -> String {
    format!("{:?}", f.save())
}

fn unit_tol<T: Real>() -> f64 {
    100.0 * T::eps().to_f64()
}

fn assert_invariants<T: Real, F: Subject<T>>(f: &F, after: &dyn Debug) {
    for (i, q) in f.lanes().iter().enumerate() {
        assert!(
            q.coords.iter().all(|c| c.is_finite_val()),
            "lane {i}: non-finite attitude {q:?} after {after:?}"
        );
        let n = q.coords.norm().to_f64();
        assert!(
            (n - 1.0).abs() <= unit_tol::<T>(),
            "lane {i}: |q| = {n} after {after:?}"
        );
    }
    if let Err(e) = f.invariants() {
        panic!("{e} after {after:?}");
    }
}

/// Checks 1 and 2 along a stream: invariants after every sample, `DT_INVALID` exactly for the
/// invalid `dt` values and then an unchanged state; after every sample one of the invalid `dt`
/// values (in turn) is also tried on a copy of it.
fn check_stream<T: Real, F: Subject<T>>(f: &mut F, input: &[ImuSample<T>]) {
    let mut before = (bits(&f.attitude()), snapshot(f));
    for (k, s) in input.iter().enumerate() {
        let st = f.update(s);
        assert_invariants(f, s);
        // NaN, ≤ 0, infinite or ≥ 1e9 s: every filter must reject it.
        let must_reject =
            !(s.dt_s > T::zero()) || !s.dt_s.is_finite_val() || s.dt_s.to_f64() >= 1e9;
        assert!(
            !must_reject || st.contains(Status::DT_INVALID),
            "{st} for {s:?}"
        );
        let here = (bits(&f.attitude()), snapshot(f));
        if st.contains(Status::DT_INVALID) {
            assert_eq!(st, Status::DT_INVALID, "for {s:?}");
            assert_eq!(here, before, "state changed on {s:?}");
        } else if F::HOLDS_ON_GYR_INVALID
            && st.contains(Status::GYR_INVALID)
            && !st.contains(Status::INITIALIZED)
        {
            assert_eq!(here.0, before.0, "gyro invalid: attitude moved on {s:?}");
        }
        let bad = ImuSample {
            dt_s: invalid_dts::<T>()[k % 7],
            ..*s
        };
        assert_eq!(f.update(&bad), Status::DT_INVALID, "for {bad:?}");
        assert_eq!(
            (bits(&f.attitude()), snapshot(f)),
            here,
            "state changed on {bad:?}"
        );
        before = here;
    }
}

/// Per-sample outputs of a fresh filter on `input`.
fn run<T: Real, F: Subject<T>>(f: &mut F, input: &[ImuSample<T>]) -> Vec<(Status, [u64; 4])> {
    input
        .iter()
        .map(|s| {
            let st = f.update(s);
            (st, bits(&f.attitude()))
        })
        .collect()
}

/// Check 3: nothing in the per-sample API allocates.
fn check_no_alloc<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    let mut f = make();
    let mut q = vec![Quat::identity(); input.len()];
    let mut st = vec![Status::empty(); input.len()];
    let garbage = Quat::new_unchecked(nalgebra::Quaternion::new(
        T::lit(f64::NAN),
        T::zero(),
        T::lit(f64::INFINITY),
        T::zero(),
    ));
    let n = allocations(|| {
        for s in input {
            black_box(f.update(black_box(s)));
        }
        let saved = black_box(f.save());
        f.reset();
        black_box(f.update_batch(input, &mut q, &mut st));
        f.set_attitude(&Quat::identity());
        f.set_attitude(&garbage);
        f.restore(&saved);
        black_box(f.attitude());
    });
    assert_eq!(n, 0, "{n} allocations");
}

/// Check 4: `update_batch` over uneven chunks equals per-sample `update`, bit for bit.
fn check_batch<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    let mut a = make();
    let want = run(&mut a, input);
    let mut b = make();
    let mut got = vec![];
    let mut rest = input;
    for len in [1, 2, 3, 5, 8, 13, 21, 34, 55, 89].iter().cycle() {
        if rest.is_empty() {
            break;
        }
        let (chunk, tail) = rest.split_at((*len).min(rest.len()));
        let mut q = vec![Quat::identity(); chunk.len()];
        let mut st = vec![Status::empty(); chunk.len()];
        assert_eq!(b.update_batch(chunk, &mut q, &mut st), chunk.len());
        got.extend(st.into_iter().zip(q.iter().map(bits)));
        rest = tail;
    }
    for (k, (w, g)) in want.iter().zip(&got).enumerate() {
        assert_eq!(w, g, "batch differs at sample {k}: {:?}", input[k]);
    }
    assert_eq!(want.len(), got.len());
    assert_eq!(snapshot(&a), snapshot(&b), "final state");
}

/// Check 5: the state saved at a split point, restored into a fresh filter, continues bit-exactly.
fn check_split<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    let mut whole = make();
    let want = run(&mut whole, input);
    let n = input.len();
    for split in [1, n / 2, n.saturating_sub(1)] {
        let split = split.min(n);
        let mut a = make();
        run(&mut a, &input[..split]);
        let mut b = make();
        b.restore(&a.save());
        assert_eq!(
            snapshot(&b),
            snapshot(&a),
            "restore is not exact at {split}"
        );
        let got = run(&mut b, &input[split..]);
        for (k, (w, g)) in want[split..].iter().zip(&got).enumerate() {
            assert_eq!(w, g, "split {split}: differs at sample {}", split + k);
        }
        assert_eq!(snapshot(&b), snapshot(&whole), "split {split}: final state");
    }
}

/// Check 6: reset is the state after construction, and behaves like it.
fn check_reset<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    let mut f = make();
    let want = run(&mut f, input);
    f.set_attitude(&Quat::from_euler_angles(
        T::lit(0.3),
        T::lit(-0.2),
        T::one(),
    ));
    f.reset();
    assert_eq!(
        snapshot(&f),
        snapshot(&make()),
        "reset is not the initial state"
    );
    assert_eq!(run(&mut f, input), want, "the run after reset differs");
}

/// Check 7: `set_attitude` with anything, mid-stream, keeps the invariants.
fn check_set_attitude<T: Real, F: Subject<T>>(
    make: &dyn Fn() -> F,
    input: &[ImuSample<T>],
    q: [T; 4],
) {
    let mut f = make();
    let (head, tail) = input.split_at(input.len() / 2);
    run(&mut f, head);
    let q = Quat::new_unchecked(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    f.set_attitude(&q);
    assert_invariants(&f, &q);
    check_stream(&mut f, tail);
}

fn check_all<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    check_stream(&mut make(), input);
    check_no_alloc(make, input);
    check_batch(make, input);
    check_split(make, input);
    check_reset(make, input);
}

// ---------------------------------------------------------------------------------------------
// Arbitrary input.

macro_rules! float_strategy {
    ($name:ident, $t:ty, $any:path) => {
        /// Any float, weighted towards the troublesome ones.
        fn $name() -> BoxedStrategy<$t> {
            prop_oneof![
                6 => -12.0 as $t..12.0 as $t,
                2 => $any,
                1 => Just(0.0 as $t),
                1 => Just(-0.0 as $t),
                1 => Just(<$t>::NAN),
                1 => Just(<$t>::INFINITY),
                1 => Just(<$t>::NEG_INFINITY),
                1 => Just(<$t>::MAX),
                1 => Just(<$t>::MIN),
                1 => Just(1e30 as $t),
                1 => Just(<$t>::MIN_POSITIVE),
                1 => Just(-1e-30 as $t),
                1 => Just(<$t>::EPSILON),
            ]
            .boxed()
        }
    };
}
float_strategy!(any_f64, f64, prop::num::f64::ANY);
float_strategy!(any_f32, f32, prop::num::f32::ANY);

fn vec3<T: Real>(s: BoxedStrategy<T>) -> impl Strategy<Value = Vec3<T>> + Clone {
    (s.clone(), s.clone(), s).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Streams of 1–40 samples: `dt` mostly plausible, sometimes an invalid value, sometimes any
/// float; every sensor sometimes arbitrary, the accelerometer and magnetometer often plausible
/// (so that the filters initialize and correct) and sometimes missing.
fn samples<T: Real>(s: BoxedStrategy<T>) -> impl Strategy<Value = Vec<ImuSample<T>>> {
    let dt = prop_oneof![
        6 => (1..200u32).prop_map(|k| T::lit(k as f64 * 1e-3)),
        1 => (0..7usize).prop_map(|k| invalid_dts::<T>()[k]),
        2 => s.clone(),
    ];
    let gyr = prop_oneof![
        2 => vec3(s.clone()),
        2 => (-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z).map(T::lit)),
    ];
    let acc = prop_oneof![
        3 => vec3(s.clone()).prop_map(Some),
        3 => (-3.0..3.0f64, -3.0..3.0f64).prop_map(|(x, y)| Some(Vec3::new(x, y, 9.5).map(T::lit))),
        1 => Just(None),
    ];
    let mag = prop_oneof![
        2 => vec3(s).prop_map(Some),
        2 => (-5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, z)| Some(Vec3::new(x, 20.0, z - 40.0).map(T::lit))),
        1 => Just(None),
    ];
    prop::collection::vec(
        (dt, gyr, acc, mag).prop_map(|(dt_s, gyr_rad_s, acc_m_s2, mag)| ImuSample {
            dt_s,
            gyr_rad_s,
            acc_m_s2,
            mag,
        }),
        1..40,
    )
}

/// One test module per filter and precision: the proptests of every check and a test on the
/// fault-laden input in every configuration.
macro_rules! conformance {
    ($module:ident, $t:ty, $floats:ident, $make:ident, $configs:expr) => {
        mod $module {
            use super::*;

            proptest! {
                #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

                #[test]
                fn invariants_and_invalid_dt(input in samples::<$t>($floats()), c in 0..$configs) {
                    check_stream(&mut $make::<$t>(c), &input);
                }

                #[test]
                fn no_allocation(input in samples::<$t>($floats()), c in 0..$configs) {
                    check_no_alloc(&|| $make::<$t>(c), &input);
                }

                #[test]
                fn batch_equals_per_sample(input in samples::<$t>($floats()), c in 0..$configs) {
                    check_batch(&|| $make::<$t>(c), &input);
                }

                #[test]
                fn split_and_restore_is_exact(input in samples::<$t>($floats()), c in 0..$configs) {
                    check_split(&|| $make::<$t>(c), &input);
                }

                #[test]
                fn reset_is_initial(input in samples::<$t>($floats()), c in 0..$configs) {
                    check_reset(&|| $make::<$t>(c), &input);
                }

                #[test]
                fn set_attitude_garbage_keeps_invariants(
                    input in samples::<$t>($floats()),
                    q in prop::array::uniform4($floats()),
                    c in 0..$configs,
                ) {
                    check_set_attitude(&|| $make::<$t>(c), &input, q);
                }
            }

            #[test]
            fn fault_laden_input_every_configuration() {
                let input = imu::faulty_extreme::<$t>();
                for c in 0..$configs {
                    check_all(&|| $make::<$t>(c), &input);
                }
            }
        }
    };
}

conformance!(mahony_f64, f64, any_f64, mahony, 12u8);
conformance!(mahony_f32, f32, any_f32, mahony, 12u8);
conformance!(madgwick_f64, f64, any_f64, madgwick, 8u8);
conformance!(madgwick_f32, f32, any_f32, madgwick, 8u8);
conformance!(robust_f64, f64, any_f64, robust, 3u8);
conformance!(robust_f32, f32, any_f32, robust, 3u8);
conformance!(bank_f64, f64, any_f64, bank, 4u8);
conformance!(bank_f32, f32, any_f32, bank, 4u8);

// ---------------------------------------------------------------------------------------------
// What is particular to one filter.

/// The bank's batch is a path of its own, so the batch check above tests something: its
/// per-lane outputs after each sample equal `update` followed by `attitude`, for every lane (the
/// adapter compares lane 0 only).
#[test]
fn bank_batch_is_its_own_path() {
    let input = imu::faulty_extreme::<f32>();
    for c in [0, 2] {
        // the vector kernel, 9D and 6D
        let (mut a, mut b) = (bank::<f32>(c).0, bank::<f32>(c).0);
        let batch: Vec<BankSamples<f32, LANES>> = input.iter().map(to_bank).collect();
        let mut q = vec![[Quat::identity(); LANES]; batch.len()];
        let mut st = vec![[Status::empty(); LANES]; batch.len()];
        assert_eq!(b.update_batch(&batch, &mut q, &mut st), batch.len());
        for (k, s) in batch.iter().enumerate() {
            let mut want = [Status::empty(); LANES];
            a.update(s, &mut want);
            assert_eq!(want, st[k], "statuses at {k}");
            for (i, qi) in q[k].iter().enumerate() {
                assert_eq!(bits(&a.attitude(i).unwrap()), bits(qi), "lane {i} at {k}");
            }
        }
    }
}

#[test]
fn batch_stops_at_the_shortest_slice() {
    let data = imu::faulty::<f64>();
    let mut f = mahony::<f64>(0);
    let mut q = vec![Quat::identity(); 10];
    let mut st = vec![Status::empty(); 7];
    assert_eq!(f.update_batch(&data, &mut q, &mut st), 7);
    assert_eq!(q[7], Quat::identity());
    assert_eq!(f.update_batch(&[], &mut q, &mut st), 0);
    let mut b = bank::<f64>(0);
    assert_eq!(b.update_batch(&data, &mut q, &mut st), 7);
    let mut qb = vec![[Quat::identity(); LANES]; 3];
    let mut stb = vec![[Status::empty(); LANES]; 5];
    let bs: Vec<_> = data[..9].iter().map(to_bank).collect();
    assert_eq!(b.0.update_batch(&bs, &mut qb, &mut stb), 3);
}

/// `Mahony::set_state` sanitizes what it is given: any state, however broken, leaves a filter
/// whose invariants hold.
#[test]
fn mahony_set_state_garbage_is_sanitized() {
    proptest!(|(q in prop::array::uniform4(any_f64()), b in vec3(any_f64()), t in any_f64())| {
        let mut f = mahony::<f64>(0);
        let mut s = f.state();
        s.q_nav_body = Quat::new_unchecked(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        s.gyr_bias_rad_s = b;
        s.time_since_init_s = t;
        f.set_state(s);
        assert_invariants(&f, &s);
    });
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// The offline smoother: one finite unit attitude and a finite bias per input sample, and
    /// `DT_INVALID` exactly where the online filter reports it.
    #[test]
    fn offline_smoother_conforms(input in samples::<f64>(any_f64()), c in 0..3u8) {
        use attitude::filter::robust::offline::estimate_offline;
        let f = robust::<f64>(c);
        let est = estimate_offline(*f.params(), &input).unwrap();
        prop_assert_eq!(est.attitude.len(), input.len());
        prop_assert_eq!(est.bias_rad_s.len(), input.len());
        prop_assert_eq!(est.status.len(), input.len());
        let mut online = f.clone();
        for (k, s) in input.iter().enumerate() {
            let q = est.attitude[k];
            prop_assert!(q.coords.iter().all(|c| c.is_finite()), "{q:?} at {k}");
            prop_assert!((q.coords.norm() - 1.0).abs() < 1e-12, "{q:?} at {k}");
            prop_assert!(est.bias_rad_s[k].iter().all(|c| c.is_finite()));
            let dt_invalid = online.update(s) == Status::DT_INVALID;
            prop_assert_eq!(est.status[k] == Status::DT_INVALID, dt_invalid, "at {}", k);
        }
    }
}

/// The fault-laden input reaches the robust filter's rest state (so that split, restore and
/// reset are checked with it set).
#[test]
fn fault_laden_input_reaches_rest() {
    let mut f = robust::<f64>(0);
    let rest = imu::faulty_extreme::<f64>()
        .iter()
        .filter(|s| f.update(s).contains(Status::REST))
        .count();
    assert!(rest > 0);
}

//! The conformance checks every filter goes through, generic over the filter: used by the
//! proptests of `tests/conformance.rs` and by the fuzz target `fuzz/fuzz_targets/filter_update.rs`
//! (both include this file with `#[path]`; the includer also includes `alloc_count.rs` as its
//! sibling module `alloc_count`). See `conformance.rs` for what each check asserts.
#![allow(dead_code)]

use super::alloc_count::allocations;
use attitude::filter::multi::{BankSamples, MahonyBank};
use attitude::filter::robust::{Robust, RobustParams, RobustState};
use attitude::filter::{
    CommonParams, ImuSample, Madgwick, MadgwickParams, MadgwickState, Mahony, MahonyParams,
    MahonyState, OrientationFilter, Propagation, Status,
};
use attitude::{nalgebra, Quat, Real, Vec3};
use std::fmt::Debug;
use std::hint::black_box;

// ---------------------------------------------------------------------------------------------
// The subjects: what the suite needs from a filter beyond `OrientationFilter`.

pub trait Subject<T: Real>: OrientationFilter<T> + Clone {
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

pub fn bias_in_box<T: Real>(s: &MahonyState<T>, limit: T) -> Result<(), String> {
    let ok = s
        .gyr_bias_rad_s
        .iter()
        .all(|b| b.is_finite_val() && b.abs() <= limit)
        && s.core.time_since_init_s.is_finite_val();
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
        self.set_state(*s).expect("a saved state is restored")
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
        self.set_state(*s).expect("a saved state is restored")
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
        self.set_state(*s).expect("a saved state is restored")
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
pub struct BankLanes<T: Real, const N: usize>(pub MahonyBank<T, N>);

pub const LANES: usize = 8;
pub type Bank<T> = BankLanes<T, LANES>;

pub fn lane_vec<T: Real>(i: usize, v: &Vec3<T>) -> Vec3<T> {
    let r = i % 3;
    let p = Vec3::new(v[r % 3], v[(r + 1) % 3], v[(r + 2) % 3]);
    if (3..6).contains(&i) {
        Vec3::new(p.x, -p.y, -p.z)
    } else {
        p
    }
}

pub fn to_bank<T: Real, const N: usize>(s: &ImuSample<T>) -> BankSamples<T, N> {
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
            f.set_state(self.0.state(i).unwrap()).unwrap();
            f.set_attitude(q_nav_body);
            self.0.set_state(i, f.state()).unwrap();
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
            self.0.set_state(i, *s).expect("a saved state is restored");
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

pub const PROPAGATIONS: [Propagation; 4] = [
    Propagation::Exp,
    Propagation::Rk1,
    Propagation::Rk2,
    Propagation::Rk4,
];

/// The options every filter shares, by configuration number: the propagation `c mod 4`; then
/// 9D with an acceleration gate and a fast-convergence phase, 6D without a gate, or the defaults.
pub fn common<T: Real>(c: u8) -> CommonParams<T> {
    let d = CommonParams {
        propagation: PROPAGATIONS[c as usize % 4],
        ..Default::default()
    };
    match c / 4 % 3 {
        0 => CommonParams {
            acc_rejection_m_s2: Some(T::lit(2.0)),
            init_period_s: T::lit(0.05),
            ..d
        },
        1 => CommonParams {
            use_mag: false,
            init_period_s: T::lit(0.05),
            ..d
        },
        _ => d,
    }
}

pub fn mahony<T: Real>(c: u8) -> Mahony<T> {
    Mahony::new(MahonyParams {
        common: common(c),
        ki: if c % 3 == 0 {
            T::lit(5.0) // a large integral gain, to exercise the anti-windup box
        } else {
            MahonyParams::<T>::default().ki
        },
        ..Default::default()
    })
    .unwrap()
}

pub fn madgwick<T: Real>(c: u8) -> Madgwick<T> {
    Madgwick::new(MadgwickParams {
        common: common(c),
        ..Default::default()
    })
    .unwrap()
}

/// The robust filter: `c mod 3` picks the optional estimators (defaults, all on with a
/// magnetometer latency, all off — the accelerometer gate too); `c / 3` the shared options of
/// [`common`] (the robust filter ignores the propagation).
pub fn robust<T: Real>(c: u8) -> Robust<T> {
    let d = RobustParams::<T> {
        common: common(c / 3 * 4),
        ..Default::default()
    };
    let p = match c % 3 {
        0 => d,
        1 => RobustParams {
            mag_bias_estimation: true,
            mag_delay_s: T::lit(0.02),
            ..d
        },
        _ => RobustParams {
            motion_bias_estimation: false,
            rest_bias_estimation: false,
            mag_dist_rejection: false,
            acc_gate: false,
            ..d
        },
    };
    Robust::new(p).unwrap()
}

pub fn bank<T: Real>(c: u8) -> Bank<T> {
    // Exp runs the vector kernel; any other propagation every lane's scalar filter.
    let p = MahonyParams {
        common: CommonParams {
            propagation: [Propagation::Exp, Propagation::Rk4][c as usize % 2],
            use_mag: c / 2 % 2 == 0,
            acc_rejection_m_s2: Some(T::lit(2.0)),
            init_period_s: T::lit(0.05),
            ..Default::default()
        },
        ki: T::lit(0.5),
        ..Default::default()
    };
    BankLanes(MahonyBank::new(p).unwrap())
}

// ---------------------------------------------------------------------------------------------
// The checks, generic over the filter.

/// The `dt` values every filter must reject.
pub fn invalid_dts<T: Real>() -> [T; 7] {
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

pub fn bits<T: Real>(q: &Quat<T>) -> [u64; 4] {
    [q.w, q.i, q.j, q.k].map(|c| c.to_f64().to_bits())
}

/// The saved state as text: Rust prints floats so that they parse back to the same bits (and
/// `-0` as `-0.0`), so equal text is a bit-exact state (the invariants exclude NaN).
pub fn snapshot<T: Real, F: Subject<T>>(f: &F) -> String {
    format!("{:?}", f.save())
}

pub fn unit_tol<T: Real>() -> f64 {
    100.0 * T::eps().to_f64()
}

pub fn assert_invariants<T: Real, F: Subject<T>>(f: &F, after: &dyn Debug) {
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
pub fn check_stream<T: Real, F: Subject<T>>(f: &mut F, input: &[ImuSample<T>]) {
    let mut before = (bits(&f.attitude()), snapshot(f));
    for (k, s) in input.iter().enumerate() {
        let st = f.update(s);
        assert_invariants(f, s);
        // NaN, ≤ 0, infinite or ≥ 1e9 s: every filter must reject it.
        let must_reject =
            !s.dt_s.is_finite_val() || s.dt_s.to_f64() <= 0.0 || s.dt_s.to_f64() >= 1e9;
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
pub fn run<T: Real, F: Subject<T>>(f: &mut F, input: &[ImuSample<T>]) -> Vec<(Status, [u64; 4])> {
    input
        .iter()
        .map(|s| {
            let st = f.update(s);
            (st, bits(&f.attitude()))
        })
        .collect()
}

/// Check 3: nothing in the per-sample API allocates.
pub fn check_no_alloc<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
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
pub fn check_batch<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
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
pub fn check_split<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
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
pub fn check_reset<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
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
pub fn check_set_attitude<T: Real, F: Subject<T>>(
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

pub fn check_all<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, input: &[ImuSample<T>]) {
    check_stream(&mut make(), input);
    check_no_alloc(make, input);
    check_batch(make, input);
    check_split(make, input);
    check_reset(make, input);
}

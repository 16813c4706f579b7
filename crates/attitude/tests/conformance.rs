//! The conformance suite: every filter — `Mahony`, `Madgwick`, `Robust` and the lanes of
//! `MahonyBank` — in f32 and f64, in several configurations each, goes through the same generic
//! checks (the `conformance!` macro instantiates them per filter and precision), on arbitrary
//! floats (proptest: NaN, ±inf, huge, tiny, zero and ordinary values in every sensor and in `dt`)
//! and on the seeded fault-laden input of `support/imu.rs`. The subjects and the checks are in
//! `support/conform.rs` (the fuzz target `fuzz/fuzz_targets/filter_update.rs` runs the same
//! checks on fuzzer-chosen input):
//!
//! 1. **invariants**: after every sample the attitude (every lane's) is a finite unit quaternion
//!    and the filter's own invariants hold (bias finite and inside its box, state finite);
//! 2. **invalid dt**: a sample whose `dt` is NaN, ±0, negative, ±inf or 1e9 s returns exactly
//!    `DT_INVALID` and leaves the state bit for bit unchanged, at every point of a stream;
//! 3. **no allocation** in `update`, `update_batch`, `reset`, `set_attitude`, state save/restore
//!    (a counting global allocator, `support/alloc_count.rs`);
//! 4. **batch = per sample**, bit for bit (attitudes, statuses, final state), with the batch cut
//!    into uneven chunks. `MahonyBank::update_batch` really overrides the per-sample path (the
//!    bank adapter `BankLanes` goes through it), so this check can fail: see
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

use attitude::filter::multi::BankSamples;
use attitude::filter::{ImuSample, OrientationFilter, Status};
use attitude::{nalgebra, Quat, Real, Vec3};
use proptest::prelude::*;

#[path = "support/imu.rs"]
mod imu;

#[path = "support/alloc_count.rs"]
mod alloc_count;

/// The subjects (filters as the suite sees them) and the checks.
#[path = "support/conform.rs"]
mod conform;
use conform::*;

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

            /// Every configuration through the invariants and the batch; the first four (which
            /// differ in propagation or estimators) also through split, reset and allocation
            /// (the proptests take every configuration through every check).
            #[test]
            fn fault_laden_input_every_configuration() {
                let input = imu::faulty_extreme::<$t>();
                for c in 0..$configs {
                    let make = || $make::<$t>(c);
                    if c < 4 {
                        check_all(&make, &input);
                    } else {
                        check_stream(&mut make(), &input);
                        check_batch(&make, &input);
                    }
                }
            }
        }
    };
}

conformance!(mahony_f64, f64, any_f64, mahony, 12u8);
conformance!(mahony_f32, f32, any_f32, mahony, 12u8);
conformance!(madgwick_f64, f64, any_f64, madgwick, 12u8);
conformance!(madgwick_f32, f32, any_f32, madgwick, 12u8);
conformance!(robust_f64, f64, any_f64, robust, 9u8);
conformance!(robust_f32, f32, any_f32, robust, 9u8);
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

/// `Mahony::set_state` under the restore policy (`attitude::filter`, "Saving and restoring a
/// state"): any state, however broken, is refused when a number is not finite or the attitude's
/// norm is off 1 by more than 1e-3 (the filter then unchanged), and otherwise restored into a
/// filter whose invariants hold.
#[test]
fn mahony_set_state_garbage_is_refused_or_restored() {
    proptest!(|(q in prop::array::uniform4(any_f64()), b in vec3(any_f64()), t in any_f64())| {
        let mut f = mahony::<f64>(0);
        let before = f.state();
        let mut s = f.state();
        s.core.q_nav_body = Quat::new_unchecked(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
        s.gyr_bias_rad_s = b;
        s.core.time_since_init_s = t;
        let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        let finite = q.iter().chain(b.iter()).chain([&t]).all(|c| c.is_finite());
        let refused = !finite || (norm - 1.0).abs() > 1e-3;
        match f.set_state(s) {
            Ok(()) => {
                prop_assert!(!refused, "restored: {s:?}");
                assert_invariants(&f, &s);
            }
            Err(_) => {
                prop_assert!(refused, "refused: {s:?}");
                prop_assert_eq!(f.state(), before);
            }
        }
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

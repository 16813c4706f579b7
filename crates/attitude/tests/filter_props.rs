//! Property tests: arbitrary floats (NaN, ±inf, huge, tiny, zero, ordinary) fed to every filter
//! in f32 and f64, with every propagation method. Whatever the input: no panic, the attitude is a
//! finite unit quaternion after every sample, the bias stays finite and inside its box, and a
//! sample with an invalid `dt` changes nothing.

use attitude::filter::CommonParams;
use attitude::filter::{
    ImuSample, Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Propagation,
    Status,
};
use attitude::{Real, Vec3};
use proptest::prelude::*;

macro_rules! float_strategy {
    ($name:ident, $t:ty, $any:path) => {
        fn $name() -> impl Strategy<Value = $t> + Clone {
            prop_oneof![
                6 => -12.0 as $t..12.0 as $t,
                2 => $any,
                1 => Just(0.0 as $t),
                1 => Just(<$t>::NAN),
                1 => Just(<$t>::INFINITY),
                1 => Just(<$t>::NEG_INFINITY),
                1 => Just(<$t>::MAX),
                1 => Just(1e30 as $t),
                1 => Just(<$t>::MIN_POSITIVE),
                1 => Just(-1e-30 as $t),
            ]
        }
    };
}
float_strategy!(any_f64, f64, prop::num::f64::ANY);
float_strategy!(any_f32, f32, prop::num::f32::ANY);

fn vec3<T: Real>(s: impl Strategy<Value = T> + Clone) -> impl Strategy<Value = Vec3<T>> {
    (s.clone(), s.clone(), s).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn samples<T: Real>(
    s: impl Strategy<Value = T> + Clone + 'static,
) -> impl Strategy<Value = Vec<ImuSample<T>>> {
    // dt: mostly plausible, sometimes arbitrary.
    let dt = prop_oneof![
        4 => (1..200u32).prop_map(|k| T::lit(k as f64 * 1e-3)),
        1 => s.clone(),
    ];
    let acc = prop_oneof![
        4 => vec3(s.clone()).prop_map(Some),
        // a near-gravity reading so the filters initialize and correct
        3 => (-3.0..3.0f64, -3.0..3.0f64).prop_map(|(x, y)| Some(Vec3::new(x, y, 9.5).map(T::lit))),
        1 => Just(None),
    ];
    let mag = prop_oneof![3 => vec3(s.clone()).prop_map(Some), 1 => Just(None)];
    prop::collection::vec(
        (dt, vec3(s), acc, mag).prop_map(|(dt_s, gyr_rad_s, acc_m_s2, mag)| ImuSample {
            dt_s,
            gyr_rad_s,
            acc_m_s2,
            mag,
        }),
        1..30,
    )
}

fn propagation() -> impl Strategy<Value = Propagation> {
    prop_oneof![
        Just(Propagation::Rk1),
        Just(Propagation::Rk2),
        Just(Propagation::Rk4),
        Just(Propagation::Exp)
    ]
}

fn check<T: Real>(f: &mut dyn OrientationFilter<T>, input: &[ImuSample<T>], tol: f64) {
    for s in input {
        let before = f.attitude();
        let st = f.update(s);
        let q = f.attitude();
        assert!(
            q.coords.iter().all(|c| c.is_finite_val()),
            "non-finite attitude {q:?} after {s:?}"
        );
        let n = q.coords.norm().to_f64();
        assert!((n - 1.0).abs() < tol, "norm {n} after {s:?}");
        if st.contains(Status::DT_INVALID) {
            assert_eq!(st, Status::DT_INVALID);
            assert_eq!(q, before);
        }
        if st.contains(Status::GYR_INVALID) && !st.contains(Status::INITIALIZED) {
            assert_eq!(q, before, "gyro invalid must hold the attitude");
        }
    }
}

fn mahony_check<T: Real>(input: &[ImuSample<T>], prop: Propagation, tol: f64) {
    let p = MahonyParams {
        ki: T::lit(5.0), // large, to exercise the anti-windup box
        common: CommonParams {
            init_period_s: T::lit(0.05),
            propagation: prop,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut f = Mahony::new(p).unwrap();
    check(&mut f, input, tol);
    let b = f.gyr_bias_rad_s();
    assert!(b
        .iter()
        .all(|x| x.is_finite_val() && x.abs() <= p.bias_limit_rad_s));
    // The same input with 6D forced and no rejection gate.
    let mut f = Mahony::new(MahonyParams {
        common: CommonParams {
            use_mag: false,
            acc_rejection_m_s2: None,
            ..p.common
        },
        ..p
    })
    .unwrap();
    check(&mut f, input, tol);
}

fn madgwick_check<T: Real>(input: &[ImuSample<T>], prop: Propagation, tol: f64) {
    let p = MadgwickParams {
        common: CommonParams {
            propagation: prop,
            init_period_s: T::lit(0.05),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut f = Madgwick::new(p).unwrap();
    check(&mut f, input, tol);
    let mut f = Madgwick::new(MadgwickParams {
        common: CommonParams {
            use_mag: false,
            acc_rejection_m_s2: None,
            ..p.common
        },
        ..p
    })
    .unwrap();
    check(&mut f, input, tol);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn mahony_f64_never_nan(input in samples(any_f64()), prop in propagation()) {
        mahony_check(&input, prop, 1e-12);
    }

    #[test]
    fn mahony_f32_never_nan(input in samples(any_f32()), prop in propagation()) {
        mahony_check(&input, prop, 1e-5);
    }

    #[test]
    fn madgwick_f64_never_nan(input in samples(any_f64()), prop in propagation()) {
        madgwick_check(&input, prop, 1e-12);
    }

    #[test]
    fn madgwick_f32_never_nan(input in samples(any_f32()), prop in propagation()) {
        madgwick_check(&input, prop, 1e-5);
    }

    /// Setting a garbage attitude or state can't break the invariant either.
    #[test]
    fn set_attitude_garbage_is_ignored(w in any_f64(), x in any_f64(), y in any_f64(), z in any_f64()) {
        let q = attitude::Quat::new_unchecked(attitude::nalgebra::Quaternion::new(w, x, y, z));
        let mut f = Mahony::<f64>::new(MahonyParams::default()).unwrap();
        f.set_attitude(&q);
        let mut s = f.state();
        s.core.q_nav_body = q;
        s.gyr_bias_rad_s = Vec3::new(x, y, z);
        f.set_state(s);
        let a = f.attitude();
        prop_assert!(a.coords.iter().all(|c| c.is_finite()));
        prop_assert!((a.coords.norm() - 1.0).abs() < 1e-12);
        prop_assert!(f.gyr_bias_rad_s().iter().all(|c| c.is_finite()));
    }
}

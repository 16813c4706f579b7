//! The 24 right-angle mountings (`rotation::mounting`): distinct proper rotations, a group,
//! names ↔ matrices, exact application; roll/pitch/yaw against independent rotations.

use attitude::rotation::mounting::{AxisAlignment, Mounting, MountingError};
use attitude::rotation::EulerZyx;
use attitude::{Mat3, Vec3};
use proptest::prelude::*;
use std::collections::HashSet;

fn all() -> [AxisAlignment; 24] {
    AxisAlignment::all()
}

/// Each of the 24 is a proper rotation (orthogonal, determinant +1, integer entries), and no two
/// are the same; together with the 24 mirror images they are all 48 signed permutations.
#[test]
fn the_24_are_distinct_proper_rotations() {
    let mut seen = HashSet::new();
    for a in all() {
        let m: Mat3<f64> = a.matrix();
        assert_eq!(m.transpose() * m, Mat3::identity(), "{a}");
        assert_eq!(m.determinant(), 1.0, "{a}");
        assert!(m.iter().all(|&x| x == 0.0 || x == 1.0 || x == -1.0));
        assert!(seen.insert(a), "{a} twice");
    }
    assert_eq!(seen.len(), 24);
    // Every signed permutation by name: 24 accepted (exactly `all()`), 24 mirrors refused.
    let (mut ok, mut mirror) = (0, 0);
    for p in ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"] {
        for bits in 0..8 {
            let name: String = p
                .chars()
                .enumerate()
                .map(|(i, c)| format!("{}{c}", if bits >> i & 1 == 1 { '-' } else { '+' }))
                .collect();
            match AxisAlignment::from_name(&name) {
                Ok(a) => {
                    assert!(seen.contains(&a));
                    ok += 1;
                }
                Err(MountingError::Mirror) => mirror += 1,
                Err(e) => panic!("{name}: {e}"),
            }
        }
    }
    assert_eq!((ok, mirror), (24, 24));
}

/// The group closes: the composition of any two is one of the 24 and equals the matrix
/// product; every element has its inverse (the transpose) in the set; the identity is neutral.
#[test]
fn the_group_closes() {
    let set: HashSet<AxisAlignment> = all().into_iter().collect();
    for a in all() {
        let inv = a.inverse();
        assert!(set.contains(&inv));
        assert_eq!(inv.matrix::<f64>(), a.matrix::<f64>().transpose());
        assert_eq!(a.compose(&inv), AxisAlignment::IDENTITY);
        assert_eq!(AxisAlignment::IDENTITY.compose(&a), a);
        for b in all() {
            let c = a.compose(&b);
            assert!(set.contains(&c), "{a} ∘ {b}");
            assert_eq!(c.matrix::<f64>(), a.matrix::<f64>() * b.matrix::<f64>());
        }
    }
}

/// Name → alignment → name, and matrix → alignment → matrix, round-trip for all 24; the name
/// says where each body axis points (`+Y-X+Z`: body x = sensor y, body y = −sensor x).
#[test]
fn names_and_matrices_round_trip() {
    for a in all() {
        let name = a.to_string();
        assert_eq!(AxisAlignment::from_name(&name), Ok(a));
        assert_eq!(AxisAlignment::from_name(&name.to_lowercase()), Ok(a));
        let fusion: String = name.replace('+', "P").replace('-', "N");
        assert_eq!(AxisAlignment::from_name(&fusion), Ok(a), "{fusion}");
        assert_eq!(AxisAlignment::from_matrix(&a.matrix::<f64>()), Ok(a));
        for i in 0..3 {
            let (axis, neg) = a.body_axis(i);
            let mut e = Vec3::<f64>::zeros();
            e[axis] = 1.0;
            let want = if neg { -1.0 } else { 1.0 };
            assert_eq!(a.apply(&e)[i], want, "{name}: body {i}");
        }
    }
    let a = AxisAlignment::from_name("+Y-X+Z").unwrap();
    assert_eq!(
        a.apply(&Vec3::new(1.0, 2.0, 3.0)),
        Vec3::new(2.0, -1.0, 3.0)
    );
    for bad in ["", "+X+Y", "+X+Y+Z+", "*X+Y+Z", "+X+Y+W", "+X+X+Z", "XYZ"] {
        assert!(AxisAlignment::from_name(bad).is_err(), "{bad}");
    }
    assert_eq!(
        AxisAlignment::from_name("+X+X+Z"),
        Err(MountingError::RepeatedAxis)
    );
    let reflection = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0));
    assert_eq!(
        AxisAlignment::from_matrix(&reflection),
        Err(MountingError::Mirror)
    );
    let half = Mat3::from_diagonal(&Vec3::new(1.0, 0.5, 1.0));
    assert_eq!(
        AxisAlignment::from_matrix(&half),
        Err(MountingError::NotRightAngle)
    );
}

/// Every roll, pitch and yaw that are multiples of 90° give an exact alignment whose matrix is
/// `Rz(ψ)·Ry(θ)·Rx(φ)` (from nalgebra's rotations, to rounding); the 4·4·4 combinations reach
/// all 24 alignments.
#[test]
fn quarter_turn_angles_are_the_exact_alignments() {
    let mut reached = HashSet::new();
    for r in [-90.0, 0.0, 90.0, 180.0] {
        for p in [-90.0, 0.0, 90.0, 180.0] {
            for y in [-180.0, -90.0, 0.0, 90.0, 270.0] {
                let m = Mounting::<f64>::from_roll_pitch_yaw_deg(r, p, y).unwrap();
                let Mounting::Aligned(a) = m else {
                    panic!("{r},{p},{y} is not exact")
                };
                let truth =
                    EulerZyx::new(f64::to_radians(r), f64::to_radians(p), f64::to_radians(y));
                let c = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), truth.yaw_rad)
                    * nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), truth.pitch_rad)
                    * nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), truth.roll_rad);
                assert!(
                    (a.matrix::<f64>() - c.matrix()).amax() < 1e-15,
                    "{r},{p},{y}"
                );
                reached.insert(a);
            }
        }
    }
    assert_eq!(reached.len(), 24);
    assert_eq!(
        Mounting::<f64>::parse("0,0,90"),
        Ok(Mounting::Aligned(
            AxisAlignment::from_name("-Y+X+Z").unwrap()
        ))
    );
    assert_eq!(
        Mounting::<f64>::parse(" 180 , 0 , 0 "),
        Mounting::parse("+X-Y-Z")
    );
    assert!(Mounting::<f64>::parse("+X+Y+Z").unwrap().is_identity());
    assert_eq!(
        Mounting::<f64>::parse("0,nan,0"),
        Err(MountingError::NotFinite)
    );
    for bad in ["0,0", "0,0,0,0", "a,b,c", "1e400,0,0"] {
        assert!(Mounting::<f64>::parse(bad).is_err(), "{bad}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// An alignment changes no bit but signs: each output component is ± one input component,
    /// for any floats (NaN and infinities included), and equals the matrix product where that
    /// is exact (finite inputs).
    #[test]
    fn alignment_is_exact(k in 0usize..24, x in any::<f64>(), y in any::<f64>(), z in any::<f64>()) {
        let a = all()[k];
        let v = Vec3::new(x, y, z);
        let out = a.apply(&v);
        for i in 0..3 {
            let (axis, neg) = a.body_axis(i);
            let want = if neg { -v[axis] } else { v[axis] };
            prop_assert_eq!(out[i].to_bits(), want.to_bits());
        }
        if v.iter().all(|c| c.is_finite()) {
            prop_assert_eq!(a.matrix::<f64>() * v, out);
        }
        // Undone by the inverse, bit for bit.
        let back = a.inverse().apply(&out);
        for i in 0..3 {
            prop_assert_eq!(back[i].to_bits(), v[i].to_bits());
        }
        // The same in f32 (the firmware precision).
        let vf = Vec3::new(x as f32, y as f32, z as f32);
        let of = a.apply(&vf);
        for i in 0..3 {
            let (axis, neg) = a.body_axis(i);
            let want = if neg { -vf[axis] } else { vf[axis] };
            prop_assert_eq!(of[i].to_bits(), want.to_bits());
        }
    }

    /// Any roll, pitch and yaw: the mounting rotates as the ZYX Euler quaternion does, and its
    /// matrix is orthonormal with determinant +1.
    #[test]
    fn angles_rotate_as_euler(r in -180.0..180.0f64, p in -90.0..90.0f64, y in -180.0..180.0f64,
                              vx in -10.0..10.0f64, vy in -10.0..10.0f64, vz in -10.0..10.0f64) {
        let m = Mounting::<f64>::from_roll_pitch_yaw_deg(r, p, y).unwrap();
        let q = EulerZyx::new(r.to_radians(), p.to_radians(), y.to_radians()).to_quat();
        let v = Vec3::new(vx, vy, vz);
        prop_assert!((m.apply(&v) - q * v).norm() < 1e-12 * (1.0 + v.norm()));
        let c = m.matrix();
        prop_assert!((c.transpose() * c - Mat3::identity()).amax() < 1e-14);
        prop_assert!((c.determinant() - 1.0).abs() < 1e-14);
    }
}

/// The simplest roll, pitch, yaw in quarter turns that give `a` (fewest non-zero angles, then
/// the smallest), pitch within ±90°.
fn simplest_angles(a: &AxisAlignment) -> [i32; 3] {
    let mut best: Option<(i32, [i32; 3])> = None;
    for r in [0i32, 90, -90, 180] {
        for p in [0i32, 90, -90] {
            for y in [0i32, 90, -90, 180] {
                let m = Mounting::<f64>::from_roll_pitch_yaw_deg(r as f64, p as f64, y as f64);
                if m != Ok(Mounting::Aligned(*a)) {
                    continue;
                }
                let nonzero = [r, p, y].iter().filter(|x| **x != 0).count() as i32;
                let score = nonzero * 1000 + r.abs() + p.abs() + y.abs();
                if best.map_or(true, |(s, _)| score < s) {
                    best = Some((score, [r, p, y]));
                }
            }
        }
    }
    best.expect("every alignment has quarter-turn angles").1
}

/// docs/mounting.md's table is the one this module gives: for each of the 24, where the body
/// axes point in sensor axes (the name), where the sensor axes point in body axes (the
/// inverse's name) and the simplest quarter-turn roll, pitch, yaw.
#[test]
fn the_doc_table_is_the_module() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/mounting.md");
    let doc = std::fs::read_to_string(path).unwrap();
    let mut table = String::new();
    for a in all() {
        let [r, p, y] = simplest_angles(&a);
        let inv = a.inverse().to_string();
        table += &format!(
            "| `{a}` | {} | {} | `{r},{p},{y}` |\n",
            inv.get(0..2).unwrap(),
            [2, 4].map(|k| inv.get(k..k + 2).unwrap()).join(" | ")
        );
    }
    assert!(
        doc.contains(&table),
        "docs/mounting.md should hold:\n{table}"
    );
}

//! `att_mounting_*` against the core: each of the 24 alignment names parses to the core's
//! alignment and turns vectors bit for bit as `AxisAlignment::apply` does (in f64 and f32); roll,
//! pitch, yaw give the core's `Mounting` matrix.

use std::ffi::CString;

use attitude::rotation::mounting::{AxisAlignment, Mounting};
use attitude::Vec3;
use attitude_c::*;

fn parse(s: &str) -> (i32, AttMounting) {
    let c = CString::new(s).unwrap();
    let mut m = AttMounting {
        aligned: -1,
        axis: [9; 3],
        negative: [9; 3],
        c_body_sensor: [0.0; 9],
    };
    let rc = unsafe { att_mounting_parse(c.as_ptr(), &mut m) };
    (rc, m)
}

#[test]
fn the_24_alignments_match_the_core_bit_for_bit() {
    let v = [0.1f64, -2.0e-7, 12345.678];
    let vf = [0.1f32, -2.0e-7, 12345.678];
    for a in AxisAlignment::all() {
        let (rc, m) = parse(&a.to_string());
        assert_eq!(rc, ATT_OK, "{a}");
        assert_eq!(m.aligned, 1);
        let want = a.apply(&Vec3::from(v));
        let mut w = [0.0f64; 3];
        assert_eq!(
            unsafe { att_mounting_apply_f64(&m, v.as_ptr(), w.as_mut_ptr()) },
            ATT_OK
        );
        for i in 0..3 {
            assert_eq!(w[i].to_bits(), want[i].to_bits(), "{a} [{i}]");
        }
        let want = a.apply(&Vec3::from(vf));
        let mut w = [0.0f32; 3];
        assert_eq!(
            unsafe { att_mounting_apply_f32(&m, vf.as_ptr(), w.as_mut_ptr()) },
            ATT_OK
        );
        for i in 0..3 {
            assert_eq!(w[i].to_bits(), want[i].to_bits(), "{a} [{i}] f32");
        }
        // The matrix given beside the axes is the alignment's.
        let c = a.matrix::<f64>();
        for i in 0..9 {
            assert_eq!(m.c_body_sensor[i], c[(i / 3, i % 3)]);
        }
    }
}

#[test]
fn angles_give_the_core_rotation() {
    let v = [0.3f64, -0.4, 0.5];
    for s in ["10,20,30", "-45.5,0,170", "0,0,10"] {
        let (rc, m) = parse(s);
        assert_eq!(rc, ATT_OK);
        assert_eq!(m.aligned, 0);
        let want = Mounting::<f64>::parse(s).unwrap().apply(&Vec3::from(v));
        let mut w = [0.0; 3];
        assert_eq!(
            unsafe { att_mounting_apply_f64(&m, v.as_ptr(), w.as_mut_ptr()) },
            ATT_OK
        );
        for i in 0..3 {
            assert_eq!(w[i].to_bits(), want[i].to_bits(), "{s} [{i}]");
        }
    }
    for bad in ["+X+Y-Z", "", "1,2,3,4", "inf,0,0", "+x+y+z+"] {
        assert_eq!(parse(bad).0, ATT_ERR_MOUNTING, "{bad}");
    }
}

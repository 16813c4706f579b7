//! Optimization guard: the filters' outputs on a fixed, fault-laden input equal those recorded
//! in `tests/data/filter_golden.txt` to rounding (f64: 1e-10 rad, f32: 2e-5 rad), and every
//! sample's status is identical.
//!
//! The fixture was written by the implementation before the speed work (issue 5); rewrite it
//! only for an intended change of results: `ATTITUDE_BLESS=1 cargo test -p attitude --test filter_golden`.

use attitude::filter::CommonParams;
use attitude::filter::{
    Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Propagation,
};
use attitude::rotation::error_angle;
use attitude::{nalgebra, Quat, Real};
use std::fmt::Write as _;

#[path = "support/imu.rs"]
mod imu;

const EVERY: usize = 25;

type Make<T> = fn(bool, Propagation) -> Box<dyn OrientationFilter<T>>;

fn mahony<T: Real + 'static>(nine: bool, prop: Propagation) -> Box<dyn OrientationFilter<T>> {
    Box::new(
        Mahony::new(MahonyParams {
            ki: T::lit(0.5),
            common: CommonParams {
                use_mag: nine,
                propagation: prop,
                init_period_s: T::lit(0.5),
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap(),
    )
}

fn madgwick<T: Real + 'static>(nine: bool, prop: Propagation) -> Box<dyn OrientationFilter<T>> {
    Box::new(
        Madgwick::new(MadgwickParams {
            common: CommonParams {
                use_mag: nine,
                propagation: prop,
                init_period_s: T::lit(0.5),
                ..Default::default()
            },
            ..Default::default()
        })
        .unwrap(),
    )
}

/// One line per recorded sample: `name k status w x y z`, plus a final status checksum line.
fn record<T: Real + 'static>(prec: &str, out: &mut String) {
    let data = imu::faulty::<T>();
    let filters: [(&str, Make<T>); 2] = [("mahony", mahony::<T>), ("madgwick", madgwick::<T>)];
    for (fname, make) in filters {
        for nine in [false, true] {
            for (pname, prop) in [("exp", Propagation::Exp), ("rk2", Propagation::Rk2)] {
                let name = format!("{fname}-{prec}-{}-{pname}", if nine { "9d" } else { "6d" });
                let mut f = make(nine, prop);
                let mut sum = 0u64;
                for (k, s) in data.iter().enumerate() {
                    let st = f.update(s);
                    sum = sum.wrapping_mul(31).wrapping_add(st.0 as u64);
                    if k % EVERY == EVERY - 1 {
                        let q = f.attitude();
                        writeln!(
                            out,
                            "{name} {k} {} {:e} {:e} {:e} {:e}",
                            st.0,
                            q.w.to_f64(),
                            q.i.to_f64(),
                            q.j.to_f64(),
                            q.k.to_f64()
                        )
                        .unwrap();
                    }
                }
                writeln!(out, "{name} status_checksum {sum}").unwrap();
            }
        }
    }
}

#[test]
fn filters_match_the_recorded_outputs() {
    let mut now = String::new();
    record::<f64>("f64", &mut now);
    record::<f32>("f32", &mut now);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/filter_golden.txt");
    if std::env::var_os("ATTITUDE_BLESS").is_some() {
        std::fs::write(path, &now).unwrap();
        return;
    }
    let want = std::fs::read_to_string(path).unwrap();
    let (a, b): (Vec<&str>, Vec<&str>) = (now.lines().collect(), want.lines().collect());
    assert_eq!(a.len(), b.len());
    let mut worst = [(0.0f64, String::new()), (0.0f64, String::new())];
    for (x, y) in a.iter().zip(&b) {
        let (fx, fy): (Vec<&str>, Vec<&str>) = (x.split(' ').collect(), y.split(' ').collect());
        assert_eq!(
            fx[..3],
            fy[..3],
            "name, sample or status differs: {x} vs {y}"
        );
        if fx[1] == "status_checksum" {
            continue;
        }
        let q = |f: &[&str]| {
            let v: Vec<f64> = f[3..7].iter().map(|s| s.parse().unwrap()).collect();
            Quat::new_normalize(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]))
        };
        let err = error_angle(&q(&fx), &q(&fy));
        let tol = if fx[0].contains("f32") { 2e-5 } else { 1e-10 };
        assert!(err < tol, "{x} vs {y}: {err:e} rad");
        let w = &mut worst[usize::from(fx[0].contains("f32"))];
        if err > w.0 {
            *w = (err, x.to_string());
        }
    }
    for (e, at) in worst {
        eprintln!("worst deviation {e:e} rad at {at}");
    }
}

//! `update_batch` equals per-sample `update` bit for bit (attitudes and statuses), for both
//! filters, f32 and f64, 6D and 9D, on the fault-laden input; and it stops at the shortest slice.

use attitude::filter::CommonParams;
use attitude::filter::{Madgwick, MadgwickParams, Mahony, MahonyParams, OrientationFilter, Status};
use attitude::{Quat, Real};

#[path = "support/imu.rs"]
mod imu;

fn same<T: Real, F: OrientationFilter<T> + Clone>(f: F) {
    let data = imu::faulty::<T>();
    let (mut a, mut b) = (f.clone(), f);
    let mut q = vec![Quat::identity(); data.len()];
    let mut st = vec![Status::empty(); data.len()];
    assert_eq!(b.update_batch(&data, &mut q, &mut st), data.len());
    for (k, s) in data.iter().enumerate() {
        let s1 = a.update(s);
        let q1 = a.attitude();
        assert_eq!(s1, st[k], "status at {k}");
        let bits = |q: &Quat<T>| q.coords.map(|c| c.to_f64().to_bits());
        assert_eq!(bits(&q1), bits(&q[k]), "attitude at {k}");
    }
}

#[test]
fn batch_equals_per_sample_updates() {
    for use_mag in [false, true] {
        same::<f32, _>(
            Mahony::new(MahonyParams {
                common: CommonParams {
                    use_mag,
                    ..Default::default()
                },
                ..Default::default()
            })
            .unwrap(),
        );
        same::<f64, _>(
            Mahony::new(MahonyParams {
                common: CommonParams {
                    use_mag,
                    ..Default::default()
                },
                ..Default::default()
            })
            .unwrap(),
        );
        same::<f32, _>(
            Madgwick::new(MadgwickParams {
                common: CommonParams {
                    use_mag,
                    ..Default::default()
                },
                ..Default::default()
            })
            .unwrap(),
        );
        same::<f64, _>(
            Madgwick::new(MadgwickParams {
                common: CommonParams {
                    use_mag,
                    ..Default::default()
                },
                ..Default::default()
            })
            .unwrap(),
        );
    }
}

#[test]
fn batch_stops_at_the_shortest_slice() {
    let data = imu::faulty::<f64>();
    let mut f = Mahony::<f64>::new(MahonyParams::default()).unwrap();
    let mut q = vec![Quat::identity(); 10];
    let mut st = vec![Status::empty(); 7];
    assert_eq!(f.update_batch(&data, &mut q, &mut st), 7);
    assert_eq!(q[7], Quat::identity());
    assert_eq!(f.update_batch(&[], &mut q, &mut st), 0);
}

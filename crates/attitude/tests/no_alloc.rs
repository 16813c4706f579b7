//! No kinematics update allocates: a counting global allocator (per thread) around every
//! attitude-update method, over intervals from the fault-laden input (NaNs, infinities, zero
//! vectors, bad time steps). The filters' and the bank's no-allocation checks are in the
//! conformance suite (`conformance.rs`).

use attitude::kinematics::{AttitudeUpdate, GyroInterval, Integrator, Method};
use attitude::{Quat, Vec3};

#[path = "support/imu.rs"]
mod imu;

#[path = "support/alloc_count.rs"]
mod alloc_count;
use alloc_count::allocations;

#[test]
fn kinematics_updates_do_not_allocate() {
    let data = imu::faulty_extreme::<f64>();
    let mut ivs: Vec<GyroInterval<f64>> = data
        .windows(2)
        .map(|w| GyroInterval::from_rates(w[1].dt_s, w[0].gyr_rad_s, w[1].gyr_rad_s))
        .collect();
    // Some delivered increments, including a NaN one.
    ivs[10].dtheta_rad = Some(Vec3::new(0.01, 0.0, 0.0));
    ivs[11].dtheta_rad = Some(Vec3::new(f64::NAN, 0.0, 0.0));
    for method in Method::ALL {
        let mut m = Integrator::<f64>::new(method, Quat::identity()).unwrap();
        let k = m.intervals_per_update();
        let n = allocations(|| {
            for chunk in ivs.chunks(k) {
                let _ = std::hint::black_box(m.update(chunk)); // errors are fine, allocating is not
            }
            let _ = m.update(&[]);
        });
        assert_eq!(n, 0, "{method} allocated");
    }
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
}

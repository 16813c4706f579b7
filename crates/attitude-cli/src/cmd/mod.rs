//! The subcommands.

pub mod bench;
pub mod calibrate;
pub mod demo;
pub mod eval;
pub mod export;
pub mod info;
pub mod integrate;
pub mod logs;
pub mod plot;
pub mod run;
pub mod simulate;

/// Formats `[w, x, y, z]` and ZYX Euler angles (degrees) of `q` as output values.
pub(crate) fn quat_row(t_s: f64, q: &attitude::Quat<f64>) -> [f64; 8] {
    let [w, x, y, z] = attitude::rotation::quat_to_wxyz(q);
    let [r, p, yaw] = attitude::rotation::EulerZyx::from_quat(q).to_degrees();
    [t_s, w, x, y, z, r, p, yaw]
}

/// The columns of an attitude output file.
pub const ATTITUDE_HEADER: [&str; 8] = [
    "t",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

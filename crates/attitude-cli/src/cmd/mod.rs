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
    // The first eight columns of `attitude run`'s rows (one implementation, in attitude-io).
    let r = crate::io::log::estimate::run_row(t_s, q, None);
    [r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]]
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

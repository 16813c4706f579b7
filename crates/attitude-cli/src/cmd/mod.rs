//! The subcommands.

pub mod bench;
pub mod calibrate;
pub mod demo;
pub mod eval;
pub mod export;
pub mod info;
pub mod integrate;
pub mod noise;
pub mod plot;
pub mod run;
pub mod simulate;

/// Formats `[w, x, y, z]` and ZYX Euler angles (degrees) of `q` as output values.
pub(crate) fn quat_row(t_s: f64, q: &attitude::Quat<f64>) -> [f64; 8] {
    // The first eight columns of `attitude run`'s rows (one implementation, in attitude-io).
    let r = crate::io::pipeline::run_row(t_s, q, None);
    [r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]]
}

/// The columns of an attitude output file: the first eight of `attitude run`'s
/// ([`run::RUN_HEADER`]), the values of [`quat_row`].
pub const ATTITUDE_HEADER: [&str; 8] = {
    let h = run::RUN_HEADER;
    [h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7]]
};

//! The native module `attitude._attitude` of the Python package `attitude`: the Rust library
//! (`crates/attitude`) behind NumPy arrays. Every computation is the Rust library's own code,
//! so results equal the Rust library's and the CLI's bit for bit in float64; this crate only
//! converts arrays, checks shapes (a `ValueError`, never a crash) and releases the GIL around
//! loops over samples.

mod arrays;
mod filters;
mod kinematics;
mod log;
mod metrics;
mod noise;
mod offline;
mod rotation;
mod runlog;

use attitude::filter::Status;
use pyo3::prelude::*;

/// The status bits: `(Rust constant name, text in the CLI's status column, bit value)`.
const STATUS_BITS: [(&str, Status); 16] = [
    ("GYR_USED", Status::GYR_USED),
    ("ACC_USED", Status::ACC_USED),
    ("MAG_USED", Status::MAG_USED),
    ("GYR_INVALID", Status::GYR_INVALID),
    ("ACC_INVALID", Status::ACC_INVALID),
    ("ACC_ZERO", Status::ACC_ZERO),
    ("ACC_REJECTED", Status::ACC_REJECTED),
    ("MAG_INVALID", Status::MAG_INVALID),
    ("MAG_ZERO", Status::MAG_ZERO),
    ("MAG_REJECTED", Status::MAG_REJECTED),
    ("DT_INVALID", Status::DT_INVALID),
    ("INITIALIZED", Status::INITIALIZED),
    ("REST", Status::REST),
    ("GYR_SATURATED", Status::GYR_SATURATED),
    ("ACC_SATURATED", Status::ACC_SATURATED),
    ("RECOVERING", Status::RECOVERING),
];

/// The status bits as `[(constant name, CLI text, value)]`, from the Rust `Status`.
#[pyfunction]
fn status_bits() -> Vec<(&'static str, String, u16)> {
    STATUS_BITS
        .iter()
        .map(|(n, s)| (*n, s.to_string(), s.0))
        .collect()
}

/// The CLI's text for one status value (flag names joined by `|`, `none` when empty).
#[pyfunction]
fn status_text(status: u16) -> String {
    Status(status).to_string()
}

#[pymodule]
fn _attitude(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<filters::PyMahony>()?;
    m.add_class::<filters::PyMadgwick>()?;
    m.add_class::<filters::PyRobust>()?;
    filters::set_docs(m)?;
    m.add_class::<filters::PySamples>()?;
    m.add_function(wrap_pyfunction!(filters::_prepare_samples, m)?)?;
    m.add_function(wrap_pyfunction!(filters::_rust_update_batch, m)?)?;
    m.add_function(wrap_pyfunction!(status_bits, m)?)?;
    m.add_function(wrap_pyfunction!(status_text, m)?)?;
    offline::register(m)?;
    kinematics::register(m)?;
    metrics::register(m)?;
    noise::register(m)?;
    rotation::register(m)?;
    log::register(m)?;
    runlog::register(m)?;
    Ok(())
}

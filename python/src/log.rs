//! `attitude.read_log`: every log format the CLI reads (through `attitude-io`).

use pyo3::prelude::*;

pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

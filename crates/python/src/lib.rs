//! PyO3 bindings of indoorgnss-core: the extension module `indoorgnss._core`.
//!
//! Only numpy arrays and plain values cross this boundary; each function releases the GIL while
//! the core works. One file per core module.

use pyo3::prelude::*;

mod acquisition;
mod arrays;
mod block;
mod codes;
mod samples;
mod sim;
mod synth;
mod tracking;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    codes::register(m)?;
    samples::register(m)?;
    synth::register(m)?;
    sim::register(m)?;
    acquisition::register(m)?;
    tracking::register(m)?;
    block::register(m)?;
    Ok(())
}

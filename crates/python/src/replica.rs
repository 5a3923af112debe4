//! Bindings of indoorgnss_core::replica.
use indoorgnss_core::replica;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use crate::codes::checked_code;
use crate::errors::{check_size, configuration_error};

/// sample_code(prn, fs_hz, code_phase_chips, code_rate_cps, count) -> float32 array: sample n holds
/// the chip at code phase code_phase_chips + n·code_rate_cps/fs_hz. The GIL is released meanwhile.
#[pyfunction]
fn sample_code(
    py: Python<'_>,
    prn: u8,
    fs_hz: f64,
    code_phase_chips: f64,
    code_rate_cps: f64,
    count: usize,
) -> PyResult<Bound<'_, PyArray1<f32>>> {
    let code = checked_code(prn)?;
    if !(fs_hz > 0.0 && fs_hz.is_finite()) {
        return Err(configuration_error(format!(
            "the sampling rate must be positive, not {fs_hz}"
        )));
    }
    if !code_phase_chips.is_finite() || !code_rate_cps.is_finite() {
        return Err(configuration_error(format!(
            "the code phase and rate must be finite, not {code_phase_chips} chips and {code_rate_cps} chips/s"
        )));
    }
    check_size("sample_code", count)?;
    let sampled =
        py.detach(|| replica::sample_code(&code, fs_hz, code_phase_chips, code_rate_cps, count));
    Ok(sampled.into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sample_code, m)?)?;
    Ok(())
}

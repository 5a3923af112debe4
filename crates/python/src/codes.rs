//! Bindings of indoorgnss_core::codes and ::replica.
use indoorgnss_core::{codes, replica};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// ca_code(prn) -> int8 array of the 1023 ±1 chips of the PRN's C/A code (IS-GPS-200 Table 3-I).
#[pyfunction]
fn ca_code(py: Python<'_>, prn: u8) -> PyResult<Bound<'_, PyArray1<i8>>> {
    let code = codes::ca_code(prn)
        .ok_or_else(|| PyValueError::new_err(format!("PRN {prn} has no C/A code (1 to 37)")))?;
    Ok(code.to_vec().into_pyarray(py))
}

/// sample_code(prn, fs_hz, code_phase_chips, code_rate_cps, count) -> float32 array: sample n holds
/// the chip at code phase code_phase_chips + n·code_rate_cps/fs_hz.
#[pyfunction]
fn sample_code(
    py: Python<'_>,
    prn: u8,
    fs_hz: f64,
    code_phase_chips: f64,
    code_rate_cps: f64,
    count: usize,
) -> PyResult<Bound<'_, PyArray1<f32>>> {
    let code = codes::ca_code(prn)
        .ok_or_else(|| PyValueError::new_err(format!("PRN {prn} has no C/A code (1 to 37)")))?;
    if !(fs_hz > 0.0) {
        return Err(PyValueError::new_err(format!(
            "the sampling rate must be positive, not {fs_hz}"
        )));
    }
    let sampled =
        py.detach(|| replica::sample_code(&code, fs_hz, code_phase_chips, code_rate_cps, count));
    Ok(sampled.into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ca_code, m)?)?;
    m.add_function(wrap_pyfunction!(sample_code, m)?)?;
    Ok(())
}

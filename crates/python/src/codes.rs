//! Bindings of indoorgnss_core::codes.
use indoorgnss_core::codes;
use indoorgnss_core::constants::CA_CODE_LENGTH;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use crate::errors::configuration_error;

/// The C/A code of `prn`, or a `ConfigurationError` for a PRN without one.
pub fn checked_code(prn: u8) -> PyResult<[i8; CA_CODE_LENGTH]> {
    codes::ca_code(prn)
        .ok_or_else(|| configuration_error(format!("PRN {prn} has no C/A code (1 to 37)")))
}

/// ca_code(prn) -> int8 array of the 1023 ±1 chips of the PRN's C/A code (IS-GPS-200 Table 3-I).
#[pyfunction]
fn ca_code(py: Python<'_>, prn: u8) -> PyResult<Bound<'_, PyArray1<i8>>> {
    Ok(checked_code(prn)?.to_vec().into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(ca_code, m)?)?;
    Ok(())
}

//! Bindings of indoorgnss_core::synth (the test-signal generator).
use indoorgnss_core::synth::{synthesize, ToneSatellite, ToneSignalConfig};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// synthesize_tone(prn, doppler_hz, code_phase_chips, cn0_dbhz, carrier_phase_rad, with_data, fs_hz,
/// if_hz, noise_sigma, seed, first_sample, count) -> complex64 array of C/A signals in white noise
/// (one array element per satellite in each of the first six arguments).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn synthesize_tone<'py>(
    py: Python<'py>,
    prn: PyReadonlyArray1<'py, u8>,
    doppler_hz: PyReadonlyArray1<'py, f64>,
    code_phase_chips: PyReadonlyArray1<'py, f64>,
    cn0_dbhz: PyReadonlyArray1<'py, f64>,
    carrier_phase_rad: PyReadonlyArray1<'py, f64>,
    with_data: PyReadonlyArray1<'py, bool>,
    fs_hz: f64,
    if_hz: f64,
    noise_sigma: f64,
    seed: u64,
    first_sample: u64,
    count: usize,
) -> PyResult<Bound<'py, PyArray1<Complex32>>> {
    let columns = [
        prn.len()?,
        doppler_hz.len()?,
        code_phase_chips.len()?,
        cn0_dbhz.len()?,
        carrier_phase_rad.len()?,
        with_data.len()?,
    ];
    if columns.iter().any(|&n| n != columns[0]) {
        return Err(PyValueError::new_err(format!(
            "satellite columns differ in length: {columns:?}"
        )));
    }
    let satellites: Vec<ToneSatellite> = (0..columns[0])
        .map(|i| ToneSatellite {
            prn: prn.as_array()[i],
            doppler_hz: doppler_hz.as_array()[i],
            code_phase_chips: code_phase_chips.as_array()[i],
            cn0_dbhz: cn0_dbhz.as_array()[i],
            carrier_phase_rad: carrier_phase_rad.as_array()[i],
            with_data: with_data.as_array()[i],
        })
        .collect();
    let config = ToneSignalConfig {
        fs_hz,
        if_hz,
        noise_sigma,
        seed,
    };
    let samples = py
        .detach(|| synthesize(&satellites, &config, first_sample, count))
        .map_err(PyValueError::new_err)?;
    Ok(samples.into_pyarray(py))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(synthesize_tone, m)?)?;
    Ok(())
}

//! Bindings of indoorgnss_core::acquisition.
use indoorgnss_core::acquisition::{self, detection, AcquisitionConfig, SearchSpace};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// acquire(samples, fs_hz, if_hz, prn, doppler_center_hz, doppler_halfwidth_hz, code_center_chips,
/// code_halfwidth_chips, coherent_ms, noncoherent, doppler_step_hz, false_alarm_probability,
/// keep_surface, threads) -> list of dicts, one per search space (one array element per space in prn to
/// code_halfwidth_chips; a NaN code centre searches every code delay; a NaN step is 1/(2·T_coh);
/// threads 0 uses every core).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn acquire<'py>(
    py: Python<'py>,
    samples: PyReadonlyArray1<'py, Complex32>,
    fs_hz: f64,
    if_hz: f64,
    prn: PyReadonlyArray1<'py, u8>,
    doppler_center_hz: PyReadonlyArray1<'py, f64>,
    doppler_halfwidth_hz: PyReadonlyArray1<'py, f64>,
    code_center_chips: PyReadonlyArray1<'py, f64>,
    code_halfwidth_chips: PyReadonlyArray1<'py, f64>,
    coherent_ms: usize,
    noncoherent: usize,
    doppler_step_hz: f64,
    false_alarm_probability: f64,
    keep_surface: bool,
    threads: usize,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let n = prn.len()?;
    let lengths = [
        doppler_center_hz.len()?,
        doppler_halfwidth_hz.len()?,
        code_center_chips.len()?,
        code_halfwidth_chips.len()?,
    ];
    if lengths.iter().any(|&l| l != n) {
        return Err(PyValueError::new_err(format!(
            "search-space columns differ in length: {n} PRNs, {lengths:?}"
        )));
    }
    let spaces: Vec<SearchSpace> = (0..n)
        .map(|i| {
            let centre = code_center_chips.as_array()[i];
            SearchSpace {
                prn: prn.as_array()[i],
                doppler_center_hz: doppler_center_hz.as_array()[i],
                doppler_halfwidth_hz: doppler_halfwidth_hz.as_array()[i],
                code_center_chips: if centre.is_nan() { None } else { Some(centre) },
                code_halfwidth_chips: code_halfwidth_chips.as_array()[i],
            }
        })
        .collect();
    let config = AcquisitionConfig {
        coherent_ms,
        noncoherent,
        doppler_step_hz: if doppler_step_hz.is_nan() {
            None
        } else {
            Some(doppler_step_hz)
        },
        false_alarm_probability,
        keep_surface,
        threads,
    };
    let samples = crate::arrays::contiguous(&samples);
    let slice = &samples[..];
    let results = py
        .detach(|| acquisition::acquire(slice, fs_hz, if_hz, &spaces, &config))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    results
        .into_iter()
        .map(|r| {
            let d = PyDict::new(py);
            d.set_item("prn", r.prn)?;
            d.set_item("detected", r.detected)?;
            d.set_item("doppler_hz", r.doppler_hz)?;
            d.set_item("code_phase_chips", r.code_phase_chips)?;
            d.set_item("code_phase_samples", r.code_phase_samples)?;
            d.set_item("cn0_dbhz", r.cn0_dbhz)?;
            d.set_item("metric", r.metric)?;
            d.set_item("threshold", r.threshold)?;
            d.set_item("noise_floor", r.noise_floor)?;
            d.set_item("effective_noncoherent", r.effective_noncoherent)?;
            d.set_item("cells", r.cells)?;
            d.set_item(
                "doppler_bins_hz",
                r.doppler_bins_hz.clone().into_pyarray(py),
            )?;
            d.set_item("samples_per_code", r.samples_per_code)?;
            if !r.surface.is_empty() {
                let rows = r.doppler_bins_hz.len();
                let surface = r
                    .surface
                    .into_pyarray(py)
                    .reshape([rows, r.samples_per_code])?;
                d.set_item("surface", surface)?;
            }
            Ok(d)
        })
        .collect()
}

/// metric_threshold(false_alarm_probability, cells, noncoherent) -> the threshold on the
/// peak-to-noise-floor metric (Gamma(K,1)/K law of the noise cells, per-cell probability from the
/// search's false-alarm probability).
#[pyfunction]
fn metric_threshold(false_alarm_probability: f64, cells: usize, noncoherent: f64) -> f64 {
    detection::metric_threshold(false_alarm_probability, cells, noncoherent)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(acquire, m)?)?;
    m.add_function(wrap_pyfunction!(metric_threshold, m)?)?;
    Ok(())
}

//! Bindings of indoorgnss_core::acquisition.
use indoorgnss_core::acquisition::{self, detection, AcquisitionConfig, SearchSpace};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{check_columns, check_equal_lengths, column};
use crate::errors::configuration_error;
use crate::records::with_defaults;

/// The search spaces from their columns (one array element per space).
fn spaces_from_columns(spaces: &Bound<'_, PyDict>) -> PyResult<Vec<SearchSpace>> {
    const TABLE: &str = "search space";
    check_columns(
        spaces,
        TABLE,
        &[
            "prn",
            "doppler_center_hz",
            "doppler_halfwidth_hz",
            "code_center_chips",
            "code_halfwidth_chips",
        ],
    )?;
    let prn = column::<u8>(spaces, TABLE, "prn")?;
    let doppler_center_hz = column::<f64>(spaces, TABLE, "doppler_center_hz")?;
    let doppler_halfwidth_hz = column::<f64>(spaces, TABLE, "doppler_halfwidth_hz")?;
    let code_center_chips = column::<f64>(spaces, TABLE, "code_center_chips")?;
    let code_halfwidth_chips = column::<f64>(spaces, TABLE, "code_halfwidth_chips")?;
    let n = check_equal_lengths(
        TABLE,
        &[
            ("prn", prn.len()),
            ("doppler_center_hz", doppler_center_hz.len()),
            ("doppler_halfwidth_hz", doppler_halfwidth_hz.len()),
            ("code_center_chips", code_center_chips.len()),
            ("code_halfwidth_chips", code_halfwidth_chips.len()),
        ],
    )?;
    Ok((0..n)
        .map(|i| SearchSpace {
            prn: prn[i],
            doppler_center_hz: doppler_center_hz[i],
            doppler_halfwidth_hz: doppler_halfwidth_hz[i],
            code_center_chips: Some(code_center_chips[i]).filter(|c| !c.is_nan()),
            code_halfwidth_chips: code_halfwidth_chips[i],
        })
        .collect())
}

/// acquire(samples, fs_hz, if_hz, spaces, config=None) -> list of dicts, one per search space.
///
/// `spaces` is a dict of equal-length columns prn (uint8), doppler_center_hz, doppler_halfwidth_hz,
/// code_center_chips (NaN searches every code delay) and code_halfwidth_chips (float64); `config` a
/// dict of AcquisitionConfig fields (`config_fields("acquisition")`; missing fields take the
/// defaults; doppler_step_hz None is 1/(2·T_coh), threads 0 uses every core). Each result dict holds
/// prn, detected, doppler_hz, code_phase_chips, code_phase_samples, cn0_dbhz, metric, threshold,
/// noise_floor, effective_noncoherent, cells, doppler_bins_hz (array), samples_per_code and, with
/// keep_surface, surface (Doppler bins × code delays). The GIL is released during the search.
#[pyfunction]
#[pyo3(signature = (samples, fs_hz, if_hz, spaces, config=None))]
fn acquire<'py>(
    py: Python<'py>,
    samples: PyReadonlyArray1<'py, Complex32>,
    fs_hz: f64,
    if_hz: f64,
    spaces: &Bound<'py, PyDict>,
    config: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let spaces = spaces_from_columns(spaces)?;
    let config: AcquisitionConfig = with_defaults(config)?;
    let samples = crate::arrays::contiguous(&samples);
    let slice = &samples[..];
    let results = py
        .detach(|| acquisition::acquire(slice, fs_hz, if_hz, &spaces, &config))
        .map_err(configuration_error)?;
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
fn metric_threshold(false_alarm_probability: f64, cells: usize, noncoherent: f64) -> PyResult<f64> {
    if !(false_alarm_probability > 0.0 && false_alarm_probability < 1.0) {
        return Err(configuration_error(format!(
            "the false-alarm probability must be between 0 and 1, not {false_alarm_probability}"
        )));
    }
    if cells == 0 || !(noncoherent > 0.0 && noncoherent.is_finite()) {
        return Err(configuration_error(format!(
            "a threshold needs at least one cell and a positive number of non-coherent sums, not {cells} and {noncoherent}"
        )));
    }
    Ok(detection::metric_threshold(
        false_alarm_probability,
        cells,
        noncoherent,
    ))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(acquire, m)?)?;
    m.add_function(wrap_pyfunction!(metric_threshold, m)?)?;
    Ok(())
}

//! Bindings of indoorgnss_core::tracking: the `TrackingChannel` class and the loop-design helpers.
use indoorgnss_core::tracking::loop_filter::{self, CarrierLoopDesign};
use indoorgnss_core::tracking::{self as core_tracking, TrackingConfig};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::configuration_error;
use crate::records::with_defaults;

/// TrackingChannel(prn, fs_hz, if_hz, initial_doppler_hz, initial_code_phase_chips, config=None):
/// one tracking channel (config: dict of TrackingConfig fields, see `config_fields("tracking")`;
/// missing fields take the defaults). `process(samples, first_sample_index)` returns a dict of numpy
/// arrays, one entry per output field, one element per integration. Bad parameters raise
/// `indoorgnss.errors.ConfigurationError`.
#[pyclass(name = "TrackingChannel", module = "indoorgnss._core")]
struct PyTrackingChannel {
    inner: core_tracking::TrackingChannel,
}

#[pymethods]
impl PyTrackingChannel {
    #[new]
    #[pyo3(signature = (prn, fs_hz, if_hz, initial_doppler_hz, initial_code_phase_chips, config=None))]
    fn new(
        prn: u8,
        fs_hz: f64,
        if_hz: f64,
        initial_doppler_hz: f64,
        initial_code_phase_chips: f64,
        config: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config: TrackingConfig = with_defaults(config)?;
        let inner = core_tracking::TrackingChannel::new(
            prn,
            fs_hz,
            if_hz,
            initial_doppler_hz,
            initial_code_phase_chips,
            config,
        )
        .map_err(configuration_error)?;
        Ok(PyTrackingChannel { inner })
    }

    /// process(samples, first_sample_index) -> dict of arrays, one element per integration completed
    /// in the complex64 `samples` (stream indices first_sample_index..; blocks must be contiguous).
    /// The GIL is released while the channel runs.
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        samples: PyReadonlyArray1<'py, Complex32>,
        first_sample_index: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let samples = crate::arrays::contiguous(&samples);
        let slice = &samples[..];
        let inner = &mut self.inner;
        let records = py
            .detach(|| inner.process(slice, first_sample_index))
            .map_err(configuration_error)?;
        let d = PyDict::new(py);
        macro_rules! column {
            ($name:literal, $f:expr) => {
                d.set_item(
                    $name,
                    records.iter().map($f).collect::<Vec<_>>().into_pyarray(py),
                )?
            };
        }
        column!("epoch_sample", |r| r.epoch_sample);
        column!("code_phase_chips", |r| r.code_phase_chips);
        column!("code_rate_cps", |r| r.code_rate_cps);
        column!("carrier_cycles", |r| r.carrier_cycles);
        column!("doppler_hz", |r| r.doppler_hz);
        column!("prompt_i", |r| r.prompt_i);
        column!("prompt_q", |r| r.prompt_q);
        column!("early_power", |r| r.early_power);
        column!("late_power", |r| r.late_power);
        column!("pli", |r| r.pli);
        column!("fli", |r| r.fli);
        column!("pli_compensated", |r| r.pli_compensated);
        column!("fli_compensated", |r| r.fli_compensated);
        column!("cn0_dbhz", |r| r.cn0_dbhz);
        column!("state", |r| r.state as u8);
        column!("bit_sync", |r| r.bit_sync);
        column!("integration_ms", |r| r.integration_ms);
        column!("ms_index", |r| r.ms_index);
        column!("phase_error_cycles", |r| r.phase_error_cycles);
        column!("freq_error_hz", |r| r.freq_error_hz);
        column!("code_error_chips", |r| r.code_error_chips);
        Ok(d)
    }

    /// reacquire(doppler_hz, code_delay_chips, reference_sample): restart in pull-in from an
    /// (assisted) acquisition made on samples starting at stream index `reference_sample`.
    fn reacquire(
        &mut self,
        doppler_hz: f64,
        code_delay_chips: f64,
        reference_sample: u64,
    ) -> PyResult<()> {
        self.inner
            .reacquire(doppler_hz, code_delay_chips, reference_sample)
            .map_err(configuration_error)
    }

    /// The current state: 0 pull-in, 1 FLL, 2 FLL+PLL, 3 PLL, 4 lost.
    #[getter]
    fn state(&self) -> u8 {
        self.inner.state() as u8
    }
}

/// The carrier loop of a PLL of `pll_order` and `pll_bandwidth_hz` integrating `integration_s`,
/// checked.
fn design(pll_order: u8, pll_bandwidth_hz: f64, integration_s: f64) -> PyResult<CarrierLoopDesign> {
    if !(1..=3).contains(&pll_order) {
        return Err(configuration_error(format!(
            "pll_order must be 1 to 3, not {pll_order}"
        )));
    }
    if !(pll_bandwidth_hz > 0.0 && pll_bandwidth_hz.is_finite()) {
        return Err(configuration_error(format!(
            "pll_bandwidth_hz must be positive, not {pll_bandwidth_hz}"
        )));
    }
    if !(integration_s > 0.0 && integration_s <= 1.0) {
        return Err(configuration_error(format!(
            "integration_s must be in (0, 1] s, not {integration_s}"
        )));
    }
    Ok(CarrierLoopDesign {
        pll_order,
        pll_bn_hz: pll_bandwidth_hz,
        fll_order: 2,
        fll_bn_hz: 0.0,
    })
}

/// pll_doppler_bandwidth(pll_order, pll_bandwidth_hz, integration_s) -> B_d of thesis Eq 3-6, Hz.
#[pyfunction]
fn pll_doppler_bandwidth(
    py: Python<'_>,
    pll_order: u8,
    pll_bandwidth_hz: f64,
    integration_s: f64,
) -> PyResult<f64> {
    let design = design(pll_order, pll_bandwidth_hz, integration_s)?;
    Ok(py.detach(|| loop_filter::doppler_bandwidth(&design, integration_s)))
}

/// doppler_std_eq_3_5_hz(bd_hz, integration_s, cn0_dbhz) -> thesis Eq 3-5 in Hz.
#[pyfunction]
fn doppler_std_eq_3_5_hz(bd_hz: f64, integration_s: f64, cn0_dbhz: f64) -> PyResult<f64> {
    if !(bd_hz >= 0.0 && integration_s > 0.0 && bd_hz.is_finite() && integration_s.is_finite()) {
        return Err(configuration_error(format!(
            "Eq 3-5 needs a finite B_d ≥ 0 and T > 0, not {bd_hz} Hz and {integration_s} s"
        )));
    }
    Ok(loop_filter::doppler_std_eq_3_5_hz(
        bd_hz,
        integration_s,
        cn0_dbhz,
    ))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrackingChannel>()?;
    m.add_function(wrap_pyfunction!(pll_doppler_bandwidth, m)?)?;
    m.add_function(wrap_pyfunction!(doppler_std_eq_3_5_hz, m)?)?;
    Ok(())
}

//! Bindings of indoorgnss_core::tracking: the `TrackingChannel` class and the loop-design helpers.
use indoorgnss_core::tracking::loop_filter::{self, CarrierLoopDesign};
use indoorgnss_core::tracking::{self as core_tracking, DllDiscriminator, TrackingConfig};
use num_complex::Complex32;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn config_from_dict(d: Option<&Bound<'_, PyDict>>) -> PyResult<TrackingConfig> {
    let mut c = TrackingConfig::default();
    let Some(d) = d else { return Ok(c) };
    for (key, value) in d.iter() {
        let k: String = key.extract()?;
        macro_rules! set {
            ($field:ident) => {
                c.$field = value.extract().map_err(|_| {
                    PyValueError::new_err(format!("tracking config {}: wrong type", k))
                })?
            };
        }
        match k.as_str() {
            "fll_order" => set!(fll_order),
            "fll_bandwidth_hz" => set!(fll_bandwidth_hz),
            "pll_order" => set!(pll_order),
            "pll_bandwidth_hz" => set!(pll_bandwidth_hz),
            "dll_order" => set!(dll_order),
            "dll_bandwidth_hz" => set!(dll_bandwidth_hz),
            "pullin_fll_bandwidth_hz" => set!(pullin_fll_bandwidth_hz),
            "fll_assist_bandwidth_hz" => set!(fll_assist_bandwidth_hz),
            "pullin_dll_bandwidth_hz" => set!(pullin_dll_bandwidth_hz),
            "pullin_ms" => set!(pullin_ms),
            "fll_min_ms" => set!(fll_min_ms),
            "fll_lock_hold_ms" => set!(fll_lock_hold_ms),
            "fll_timeout_ms" => set!(fll_timeout_ms),
            "fli_lock_threshold" => set!(fli_lock_threshold),
            "fli_loss_threshold" => set!(fli_loss_threshold),
            "pli_lock_threshold" => set!(pli_lock_threshold),
            "pli_loss_threshold" => set!(pli_loss_threshold),
            "pll_lock_hold_ms" => set!(pll_lock_hold_ms),
            "loss_hold_ms" => set!(loss_hold_ms),
            "cn0_lost_dbhz" => set!(cn0_lost_dbhz),
            "lost_hold_ms" => set!(lost_hold_ms),
            "correlator_offset_chips" => set!(correlator_offset_chips),
            "coherent_ms" => set!(coherent_ms),
            "bit_sync_bits" => set!(bit_sync_bits),
            "costas" => set!(costas),
            "indicator_time_ms" => set!(indicator_time_ms),
            "cn0_window_ms" => set!(cn0_window_ms),
            "dll_discriminator" => {
                let s: String = value.extract()?;
                c.dll_discriminator = match s.as_str() {
                    "envelope" => DllDiscriminator::Envelope,
                    "power" => DllDiscriminator::Power,
                    _ => {
                        return Err(PyValueError::new_err(format!(
                            "dll_discriminator must be 'envelope' or 'power', not {s:?}"
                        )))
                    }
                }
            }
            _ => {
                return Err(PyKeyError::new_err(format!(
                    "unknown tracking config field {k:?}"
                )))
            }
        }
    }
    Ok(c)
}

/// TrackingChannel(prn, fs_hz, if_hz, initial_doppler_hz, initial_code_phase_chips, config=None):
/// one tracking channel (config: dict of TrackingConfig fields). `process(samples, first_sample_index)`
/// returns a dict of numpy arrays, one entry per output field, one element per integration.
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
        let config = config_from_dict(config)?;
        let inner = core_tracking::TrackingChannel::new(
            prn,
            fs_hz,
            if_hz,
            initial_doppler_hz,
            initial_code_phase_chips,
            config,
        )
        .map_err(PyValueError::new_err)?;
        Ok(PyTrackingChannel { inner })
    }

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
            .map_err(PyValueError::new_err)?;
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
    fn reacquire(&mut self, doppler_hz: f64, code_delay_chips: f64, reference_sample: u64) {
        self.inner
            .reacquire(doppler_hz, code_delay_chips, reference_sample);
    }

    /// predict(sample) -> (code_delay_chips, doppler_hz) at stream index `sample`.
    fn predict(&self, sample: u64) -> (f64, f64) {
        self.inner.predict(sample)
    }

    #[getter]
    fn prn(&self) -> u8 {
        self.inner.prn()
    }

    /// The current state: 0 pull-in, 1 FLL, 2 FLL+PLL, 3 PLL, 4 lost.
    #[getter]
    fn state(&self) -> u8 {
        self.inner.state() as u8
    }

    #[getter]
    fn bit_synced(&self) -> bool {
        self.inner.bit_synced()
    }

    #[getter]
    fn doppler_hz(&self) -> f64 {
        self.inner.doppler_hz()
    }
}

/// tracking_default_config() -> dict of the Rust TrackingConfig defaults.
#[pyfunction]
fn tracking_default_config(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let c = TrackingConfig::default();
    let d = PyDict::new(py);
    d.set_item("fll_order", c.fll_order)?;
    d.set_item("fll_bandwidth_hz", c.fll_bandwidth_hz)?;
    d.set_item("pll_order", c.pll_order)?;
    d.set_item("pll_bandwidth_hz", c.pll_bandwidth_hz)?;
    d.set_item("dll_order", c.dll_order)?;
    d.set_item("dll_bandwidth_hz", c.dll_bandwidth_hz)?;
    d.set_item("fll_assist_bandwidth_hz", c.fll_assist_bandwidth_hz)?;
    d.set_item("pullin_fll_bandwidth_hz", c.pullin_fll_bandwidth_hz)?;
    d.set_item("pullin_dll_bandwidth_hz", c.pullin_dll_bandwidth_hz)?;
    d.set_item("pullin_ms", c.pullin_ms)?;
    d.set_item("fll_min_ms", c.fll_min_ms)?;
    d.set_item("fll_lock_hold_ms", c.fll_lock_hold_ms)?;
    d.set_item("fll_timeout_ms", c.fll_timeout_ms)?;
    d.set_item("fli_lock_threshold", c.fli_lock_threshold)?;
    d.set_item("fli_loss_threshold", c.fli_loss_threshold)?;
    d.set_item("pli_lock_threshold", c.pli_lock_threshold)?;
    d.set_item("pli_loss_threshold", c.pli_loss_threshold)?;
    d.set_item("pll_lock_hold_ms", c.pll_lock_hold_ms)?;
    d.set_item("loss_hold_ms", c.loss_hold_ms)?;
    d.set_item("cn0_lost_dbhz", c.cn0_lost_dbhz)?;
    d.set_item("lost_hold_ms", c.lost_hold_ms)?;
    d.set_item("correlator_offset_chips", c.correlator_offset_chips)?;
    d.set_item("coherent_ms", c.coherent_ms)?;
    d.set_item("bit_sync_bits", c.bit_sync_bits)?;
    d.set_item("costas", c.costas)?;
    d.set_item("dll_discriminator", "envelope")?;
    d.set_item("indicator_time_ms", c.indicator_time_ms)?;
    d.set_item("cn0_window_ms", c.cn0_window_ms)?;
    Ok(d)
}

fn design(pll_order: u8, pll_bandwidth_hz: f64) -> CarrierLoopDesign {
    CarrierLoopDesign {
        pll_order,
        pll_bn_hz: pll_bandwidth_hz,
        fll_order: 2,
        fll_bn_hz: 0.0,
    }
}

/// pll_noise_bandwidth(pll_order, pll_bandwidth_hz, integration_s) -> the measured one-sided noise
/// bandwidth (Hz) of the discrete closed PLL as the channel runs it (inf when unstable).
#[pyfunction]
fn pll_noise_bandwidth(pll_order: u8, pll_bandwidth_hz: f64, integration_s: f64) -> f64 {
    loop_filter::noise_bandwidth(&design(pll_order, pll_bandwidth_hz), integration_s)
}

/// pll_doppler_bandwidth(pll_order, pll_bandwidth_hz, integration_s) -> B_d of thesis Eq 3-6, Hz.
#[pyfunction]
fn pll_doppler_bandwidth(pll_order: u8, pll_bandwidth_hz: f64, integration_s: f64) -> f64 {
    loop_filter::doppler_bandwidth(&design(pll_order, pll_bandwidth_hz), integration_s)
}

/// doppler_std_eq_3_5_hz(bd_hz, integration_s, cn0_dbhz) -> thesis Eq 3-5 in Hz.
#[pyfunction]
fn doppler_std_eq_3_5_hz(bd_hz: f64, integration_s: f64, cn0_dbhz: f64) -> f64 {
    loop_filter::doppler_std_eq_3_5_hz(bd_hz, integration_s, cn0_dbhz)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrackingChannel>()?;
    m.add_function(wrap_pyfunction!(tracking_default_config, m)?)?;
    m.add_function(wrap_pyfunction!(pll_noise_bandwidth, m)?)?;
    m.add_function(wrap_pyfunction!(pll_doppler_bandwidth, m)?)?;
    m.add_function(wrap_pyfunction!(doppler_std_eq_3_5_hz, m)?)?;
    Ok(())
}
